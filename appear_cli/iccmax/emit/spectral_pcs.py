"""Context of the ``spectral-pcs`` profile kind: an input profile whose PCS is spectral (issue #16).

iccMAX's spectral workflow (seed Articles I and VI) connects profiles through a spectral PCS:
the header names a reflectance spectral PCS (``rsNNNN``) and its range, and the D2Bx / B2Dx
tags map the data to and from it. For colorimetric images (XYZ data, Y = 1, relative to the
estimation illuminant's white):

* ``D2B0`` XYZ (Y = 1) -> reflectance on the model's grid: the estimator, in the encodings of
  the ``spectral`` kind's B2A3 (:func:`appear_cli.iccmax.emit.spectral.b2a_context`: affine,
  polynomial calculator, or a CLUT sampled from ``predict``);
* ``B2D0`` reflectance -> XYZ (Y = 1): the ASTM E308 weighting matrix / 100 (as the
  ``spectral`` kind's A2B3);
* ``A2B0`` / ``B2A0``: identity matrices, the colorimetric connection (XYZ data is already PCS
  XYZ) a CMM uses when it does not take the spectral PCS;
* ``svcn``: the estimation illuminant and observer (spectralViewingConditions).
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.emit.common import header_context, tail_context
from appear_cli.iccmax.emit.spectral import (DEFAULT_CLUT_POINTS, b2a_report, b2a_context, model_estimator,
                                             svc_context)


#: Data colour spaces of the kind: the option ``data_space`` (kind ``spectral-pcs-lab`` sets ``lab``).
DATA_SPACES = {"xyz": "XYZ ", "lab": "Lab "}


def spectral_pcs_lab_context(model: dict, options: dict, estimator=None) -> dict:
    """``spectral-pcs`` for Lab data (CIELAB in real units relative to the estimation white).

    Parameters
    ----------
    model, options, estimator
        As :func:`spectral_pcs_context` (``data_space`` is set to ``"lab"``).

    Returns
    -------
    context : dict
        :func:`spectral_pcs_context` of the Lab variant.
    """
    return spectral_pcs_context(model, dict(options, data_space="lab"), estimator)


def spectral_pcs_context(model: dict, options: dict, estimator=None) -> dict:
    """The template context of a spectral-PCS input profile for a model file (``appear fit-spectral``).

    Parameters
    ----------
    model, options, estimator
        As :func:`appear_cli.iccmax.emit.spectral.spectral_context`; ``options["data_space"]``:
        ``"xyz"`` (default; XYZ, Y = 1) or ``"lab"`` (CIELAB, L* 0-100, relative to the
        estimation illuminant's white).

    Returns
    -------
    context : dict
        For ``spectral-pcs.xml.j2`` (D2B0, B2D0, A2B0, B2A0, svcn), with ``report``.

    Raises
    ------
    AppearError
        A grid without whole-nm steps, an unknown data space, or a bad model file.

    Notes
    -----
    With Lab data the PCS is Lab, D2B0 starts with a calculator taking Lab to XYZ (CIE 15's
    inverse, linear below 6/29) and B2D0 ends with one taking XYZ to Lab (cube root, linear
    below (6/29)^3).
    """
    from appear_cli.errors import AppearError
    from appear_cli.iccmax.templates import sig_count

    where, estimator = model_estimator(model, options, estimator)
    grid = estimator.grid
    if float(grid.step) != int(grid.step):
        raise AppearError(f"{where}: a spectral PCS range needs whole-nm steps, the grid is {grid}")
    W = np.asarray(estimator.A, dtype=float)  # (n, 3), Y = 100
    white = W.sum(axis=0) / 100.0
    points = int(options.get("clut_points") or DEFAULT_CLUT_POINTS)
    d2b = b2a_context(estimator.export(), grid.n, white, estimator.predict, points, where, grid, W)
    data_key = str(options.get("data_space") or "xyz").lower()
    if data_key not in DATA_SPACES:
        raise AppearError(f"spectral-pcs: data space {data_key!r}; use {' or '.join(DATA_SPACES)}")
    space = DATA_SPACES[data_key]
    method = str(model["method"])
    ill_label = str(model["illuminant"])
    obs = "1931 2" if estimator.observer == "2" else "1964 10"
    desc = options.get("description") or (
        f"Spectral PCS input profile ({method}, {d2b['kind']} encoding): {space.strip()} to a reflectance spectral "
        f"PCS {grid} nm and back; illuminant {ill_label}, CIE {obs} degree observer")
    header = header_context("scnr", space, space, white, options["date"], intent="Perceptual")
    header.update(spectral_pcs=sig_count("rs", grid.n), start=_nm(grid.start), end=_nm(grid.stop), steps=grid.n)
    return {
        "header": header,
        "description": desc,
        "n_bands": grid.n,
        "method": method,
        "illuminant_label": ill_label,
        "observer_label": f"{estimator.observer} degree observer",
        "identity": np.eye(3),
        "lab": space == "Lab ",
        "white": [float(v) for v in white],
        "b2d": {"matrix": W.T / 100.0},
        "d2b": d2b,
        "svc": svc_context(grid, estimator.illuminant, estimator.observer),
        "tail": tail_context(white, options["copyright"]),
        "report": dict(b2a_report(d2b, method), spectral_pcs=header["spectral_pcs"], range=str(grid), data_space=space.strip()),
    }


def _nm(v) -> str:
    v = float(v)
    return str(int(v)) if v.is_integer() else f"{v:g}"
