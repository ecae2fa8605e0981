"""Soft-proof inputs from known parameters, shared by the soft-proof tests: the 8 synthetic
primaries' fit file with their true parameters, a slopes file, and a colour / height TIFF
pair made of them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from appear_cli.io.tiff import write_tiff


def primaries_fit(model="ward"):
    """A fit file of the 8 synthetic primaries with their true parameters (no fitting needed)."""
    from appear_cli.brdf.geometry import inplane_vectors
    from appear_cli.brdf.models import get_model
    from appear_cli.brdf.synthetic import generate
    from appear_cli.colorimetry import white_xyz

    ss = generate(model, illuminant="D50", observer="2")
    mdl = get_model(model)
    white = white_xyz("D50", "2") / 100.0
    L45, V45 = inplane_vectors(45.0, 0.0)
    samples = {}
    for k, name in enumerate(ss.names):
        p = ss.params[k]
        samples[name] = {"values": [float(v) for v in p],
                         "xyz_045": [float(v) for v in 100 * mdl.evaluate(p, L45, V45, None, white)]}
    return {"format": "appear-brdf-fit", "version": 1, "model": mdl.name,
            "parameters": list(mdl.parameters), "convention": "guide", "illuminant": "D50",
            "observer": "2", "white": [float(v) for v in white], "samples": samples}


def slopes_file(fit):
    """A slopes file whose white and black drift linearly with the slope angle."""
    W = np.asarray(fit["samples"]["W"]["xyz_045"])
    K = np.asarray(fit["samples"]["K"]["xyz_045"])
    ang = [0, 15, 30, 45, 60]
    return {"format": "appear-slopes", "version": 1, "geometry": "0:45", "slopes_deg": ang,
            "white": [list(W * (1 - 0.001 * a)) for a in ang],
            "black": [list(K + (W - K) * 0.001 * a) for a in ang]}


def write_proof_inputs(folder: Path, height: np.ndarray, seed: int) -> dict:
    """Write ``prim.json`` (:func:`primaries_fit`), ``slopes.json``, ``c.tif`` (float32 XYZ,
    Y = 1: each pixel one of the primaries' 0:45 colours, drawn with ``seed``) and ``h.tif``
    (``height`` as float32, the colour image's shape) into ``folder``; returns the fit."""
    fit = primaries_fit()
    (folder / "prim.json").write_text(json.dumps(fit))
    (folder / "slopes.json").write_text(json.dumps(slopes_file(fit)))
    rng = np.random.default_rng(seed)
    xyz = np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]) / 100.0
    write_tiff(folder / "c.tif", xyz[rng.integers(0, len(xyz), size=height.shape)].astype(np.float32))
    write_tiff(folder / "h.tif", np.asarray(height).astype(np.float32))
    return fit
