"""Emitted profiles through ``appear apply`` (the project's CMM) on TIFF images.

MID -> MVIS-normal (multiplex connection space, channels matched by name, env per profile)
on an appearance image equals the BRDF model; the spectral profile's B2A3 (reverse) on an XYZ
image equals the estimator. Tolerances as tests/test_emit_engine.py (float32 engine).
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.fileio import write_text
from appear_cli.iccmax.emit import make_profile
from tests import golden

pytest.importorskip("appear_cli.iccmax.cmm")
pytest.importorskip("appear_cli.io.tiff")


def _apply(*args):
    res = CliRunner().invoke(main, ["apply", *map(str, args), "--quiet"])
    assert res.exit_code == 0, res.output
    return res


@pytest.mark.parametrize("encoding", ["raw", "unit"])
def test_mid_to_mvis_normal_through_apply(tmp_path, encoding):
    """The CMM clips a MID's device values to [0, 1] (as the reference does): ``raw`` images
    must hold values in [0, 1] (here: normals in the positive octant); ``unit`` images hold
    ``(value - lo) / (hi - lo)`` (MID and MVIS both unit-encoded) and reach any parameter range
    and any normal."""
    from appear_cli.brdf.geometry import vectors_3d
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis
    from appear_cli.io.tiff import open_tiff, write_tiff

    rng = np.random.default_rng(0)
    h, w = 12, 20
    P = np.concatenate([rng.uniform(0.05, 0.9, (h, w, 3)), rng.uniform(0, 0.5, (h, w, 1)),
                        rng.uniform(0.05, 0.5, (h, w, 1))], -1)
    N = rng.normal(size=(h, w, 3))
    if encoding == "raw":
        N = np.abs(N)
    N[..., 2] = np.abs(N[..., 2]) + 0.3
    N /= np.linalg.norm(N, axis=-1, keepdims=True)
    values = np.concatenate([P, N], -1).astype(np.float32)
    model = get_model("ward")
    if encoding == "unit":
        b = np.array(list(model.bounds) + [(-1.0, 1.0)] * 3)
        stored = ((values - b[:, 0]) / (b[:, 1] - b[:, 0])).astype(np.float32)
        values = (b[:, 0] + stored.astype(float) * (b[:, 1] - b[:, 0])).astype(np.float32)
    else:
        stored = values
    write_tiff(tmp_path / "app.tif", stored)
    fit = golden.brdf_fit_file("ward", golden.D50)
    write_text(tmp_path / "mid.xml", make_profile("brdf-mid", fit, {"normal": True, "encoding": encoding}))
    write_text(tmp_path / "mvis.xml", make_profile("brdf-mvis-normal", fit, {"encoding": encoding}))
    for env in ({"lZ": 30, "lA": 180, "vZ": 20, "vA": 0}, {"lZ": 50, "lA": 90, "vZ": 10, "vA": 300}):
        flags = [x for k, v in env.items() for x in ("-e", f"{k}={v}")]
        _apply(tmp_path / "mid.xml", *flags, tmp_path / "mvis.xml", tmp_path / "app.tif", tmp_path / "out.tif")
        with open_tiff(tmp_path / "out.tif") as r:
            got = r.read().astype(float)
        L, V = vectors_3d(env["lZ"], env["lA"], env["vZ"], env["vA"])
        Nf = values[..., 5:].astype(float)
        Nf /= np.linalg.norm(Nf, axis=-1, keepdims=True)
        ref = reference_mvis(model, values[..., :5].astype(float), golden.D50, "fit",
                             L=np.broadcast_to(L, Nf.shape), V=np.broadcast_to(V, Nf.shape), N=Nf)
        err = np.abs(got - ref) / np.maximum(1.0, np.abs(ref))
        assert err.max() <= 1e-5, err.max()


def test_spectral_reverse_through_apply(tmp_path):
    from appear_cli.io.tiff import open_tiff, write_tiff
    from appear_cli.spectral import load_estimator

    model = golden.load_model("spectral-pca-d65")
    est = load_estimator(model)
    write_text(tmp_path / "p.xml", make_profile("spectral", model, {}))
    from appear_cli.iccmax.emit.spectral import check_colours

    R = check_colours(est.grid, 240, 2).reshape(12, 20, -1)
    xyz = (R @ est.A / 100.0).astype(np.float32)
    write_tiff(tmp_path / "xyz.tif", xyz)
    _apply(tmp_path / "p.xml", tmp_path / "xyz.tif", tmp_path / "refl.tif", "--reverse")
    with open_tiff(tmp_path / "refl.tif") as r:
        got = r.read().astype(float)
    ref = est.predict(100.0 * xyz.astype(float))
    assert got.shape == ref.shape
    assert np.abs(got - ref).max() <= 1e-5


def test_xyz_to_brdf_to_rendering_through_apply(tmp_path):
    """The seed's Fig. 5.1 workflow: a 0:45 XYZ image -> brdf-interp MID (Article V in the
    profile) -> MVIS (Listing B.3 geometry) -> XYZ at the geometry given at run time."""
    from appear_cli.brdf.interpolate import interpolate_parameters
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis
    from appear_cli.iccmax.emit.interp import mixtures
    from appear_cli.io.tiff import open_tiff, write_tiff

    fit = golden.primaries_file("ct5")
    xyz = mixtures(np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]), 240, 3)
    img = (xyz / 100.0).reshape(12, 20, 3).astype(np.float32)
    write_tiff(tmp_path / "xyz.tif", img)
    write_text(tmp_path / "aib.xml", make_profile("brdf-interp", fit, {}))
    write_text(tmp_path / "mvis.xml", make_profile("brdf-mvis", fit, {}))
    _apply(tmp_path / "aib.xml", "-e", "tI=30", "-e", "tR=25", tmp_path / "mvis.xml",
           tmp_path / "xyz.tif", tmp_path / "out.tif")
    with open_tiff(tmp_path / "out.tif") as r:
        got = r.read().astype(float).reshape(-1, 3)
    params = interpolate_parameters(fit, 100.0 * img.reshape(-1, 3).astype(float))
    ref = reference_mvis(get_model("ct5"), params, golden.D50, "fit", theta_i=30.0, theta_r=25.0)
    err = np.abs(got - ref) / np.maximum(1.0, np.abs(ref))
    assert err.max() <= 1e-5, err.max()


def test_flat_mid_into_normal_mvis_takes_the_default_normal(tmp_path):
    """The MVIS-normal profile's mdv tag gives Nx, Ny, Nz = 0, 0, 1 to a MID without normals."""
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis
    from appear_cli.io.tiff import open_tiff, write_tiff

    rng = np.random.default_rng(6)
    P = np.concatenate([rng.uniform(0.05, 0.9, (6, 10, 3)), rng.uniform(0, 0.5, (6, 10, 1)),
                        rng.uniform(0.05, 0.5, (6, 10, 1))], -1).astype(np.float32)
    write_tiff(tmp_path / "p.tif", P)
    fit = golden.brdf_fit_file("ct5", golden.D50)
    write_text(tmp_path / "mid.xml", make_profile("brdf-mid", fit, {}))
    write_text(tmp_path / "mvis.xml", make_profile("brdf-mvis-normal", fit, {}))
    _apply(tmp_path / "mid.xml", "-e", "lZ=30", "-e", "lA=180", "-e", "vZ=20", "-e", "vA=0",
           tmp_path / "mvis.xml", tmp_path / "p.tif", tmp_path / "out.tif")
    with open_tiff(tmp_path / "out.tif") as r:
        got = r.read().astype(float)
    ref = reference_mvis(get_model("ct5"), P.astype(float), golden.D50, "fit", theta_i=30.0, theta_r=20.0)
    err = np.abs(got - ref) / np.maximum(1.0, np.abs(ref))
    assert err.max() <= 1e-5, err.max()
