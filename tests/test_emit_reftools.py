"""Cross-check with the ICC reference tools, when they are present locally (DEVELOPERS.md).

``iccFromXml`` must accept every golden profile, and ``iccApplyNamedCmm`` (the reference CMM,
float32 like our engine) must give what the Python math gives: spectral A2B3 and B2A3 (matrix,
polynomial calculator, CLUT), every MVIS model in both forms over environment values, the
normal variant, and the brdf-interp MID (the Article V program, with and without slopes, and
its CLUT form) chained into an MVIS profile through the multiplex connection space.
The tools are looked for in ``$APPEAR_ICC_TOOLS``, else on ``PATH``; the tests skip
when they are absent (nothing in the project depends on them).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from appear_cli.fileio import write_text
from appear_cli.iccmax.emit import build_context, make_profile
from tests import golden, reftools


def _from_xml(xml_path: Path, icc_path: Path) -> subprocess.CompletedProcess:
    return reftools.icc_from_xml(xml_path, icc_path)


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_iccfromxml_accepts_golden_profiles(tmp_path, case):
    out = tmp_path / f"{case}.icc"
    res = _from_xml(golden.golden_path(case), out)
    assert res.returncode == 0 and out.exists() and out.stat().st_size > 128, res.stdout + res.stderr


def _icc(tmp_path, xml: str, name: str) -> Path:
    src = tmp_path / f"{name}.xml"
    write_text(src, xml)
    out = tmp_path / f"{name}.icc"
    res = _from_xml(src, out)
    assert res.returncode == 0 and out.exists(), res.stdout + res.stderr
    return out


def _apply(tmp_path, space: str, rows, chain, n_out: int) -> np.ndarray:
    """``iccApplyNamedCmm`` on ``rows`` through ``chain`` = ``[(icc_path, intent, env), ...]``."""
    return reftools.apply_named_cmm(tmp_path, space, rows, chain, n_out)


def _close(got, ref, tol):
    err = np.abs(np.asarray(got) - np.asarray(ref)) / np.maximum(1.0, np.abs(ref))
    if os.environ.get("APPEAR_SHOW_ERRORS"):
        print(f"max scaled difference {err.max():.2g}")
    assert err.max() <= tol, f"max scaled difference {err.max():.3g} > {tol:g}"


# ----------------------------------------------------------------------------- spectral

@pytest.mark.parametrize("stem", ["spectral-pi-d50", "spectral-pca-d65", "spectral-poly3-d50"])
def test_reference_cmm_spectral(tmp_path, stem):
    from appear_cli.colorimetry import reflectance_to_xyz
    from appear_cli.iccmax.emit.spectral import check_colours
    from appear_cli.spectral import load_estimator

    model = golden.load_model(stem)
    est = load_estimator(model)
    icc = _icc(tmp_path, make_profile("spectral", model, {}), "p")
    space = f"nc{est.grid.n:04X}"
    R = check_colours(est.grid, 200, 1)
    got = _apply(tmp_path, space, R, [(icc, 3, None)], 3)
    _close(got, reflectance_to_xyz(R, est.grid, est.illuminant, est.observer) / 100.0, 1e-5)
    xyz = R @ est.A / 100.0
    got = _apply(tmp_path, "XYZ ", xyz, [(icc, 3, None)], est.grid.n)
    ref = est.predict(100.0 * xyz)
    tol = 1e-4 if est.export()["kind"] == "polynomial" else 1e-5   # float32 sum of the terms
    _close(got, ref, tol)


def test_reference_cmm_spectral_clut(tmp_path):
    from scipy.interpolate import RegularGridInterpolator

    model = golden.load_model("spectral-wpi-d50")
    ctx = build_context("spectral", model, {"clut_points": 5})
    icc = _icc(tmp_path, make_profile("spectral", model, {"clut_points": 5}), "p")
    g = 5
    axis = np.linspace(0, 1, g)
    interp = RegularGridInterpolator((axis,) * 3, np.asarray(ctx["b2a"]["table"]).reshape(g, g, g, -1))
    white = np.asarray(ctx["tail"]["white"])
    xyz = np.random.default_rng(3).uniform(0.02, 0.98, (200, 3)) * white
    got = _apply(tmp_path, "XYZ ", xyz, [(icc, 3, None)], 36)
    _close(got, interp(xyz / white), 1e-5)


# ----------------------------------------------------------------------------- BRDF

def _params(model: str, n: int, seed: int) -> np.ndarray:
    from tests.test_emit_engine import RANGES

    rng = np.random.default_rng(seed)
    lo = np.array([r[0] for r in RANGES[model]])
    hi = np.array([r[1] for r in RANGES[model]])
    return (lo + rng.uniform(size=(n, len(lo))) * (hi - lo)).astype(np.float32).astype(float)


def test_reference_cmm_clips_mcs_values(tmp_path):
    """What the unit encoding is for: the reference clips multiplex channel values to [0, 1]
    (a Cook-Torrance-7 Fresnel exponent p of 5 renders as p = 1)."""
    icc = _icc(tmp_path, make_profile("brdf-mvis", golden.brdf_fit_file("ct7", golden.D50), {}), "m")
    rows = [[0.5, 0.4, 0.3, 0.2, 0.2, 0.5, 5.0], [0.5, 0.4, 0.3, 0.2, 0.2, 0.5, 1.0]]
    got = _apply(tmp_path, "mc0007", rows, [(icc, 80, {"tI": 30, "tR": 20})], 3)
    np.testing.assert_array_equal(got[0], got[1])


def _unit(brdf, x):
    from appear_cli.iccmax.emit.brdf import channel_ranges

    _, lo, hi = channel_ranges(brdf, x.shape[1] > brdf.n_parameters)
    d = ((x - lo) / (hi - lo)).astype(np.float32).astype(float)
    return d, lo + d * (hi - lo)


@pytest.mark.parametrize("form", ["fit", "listing"])
@pytest.mark.parametrize("model,encoding", [("ward", "raw"), ("ct5", "raw"), ("ward", "unit"), ("ct5", "unit"),
                                            ("ct7", "unit"), ("ct9", "unit"), ("blinn-phong", "unit"),
                                            ("lafortune", "unit")])
def test_reference_cmm_mvis(tmp_path, model, encoding, form):
    """Raw channels reach the reference only inside [0, 1] (ward, ct5 here: it clips MCS
    values); unit-encoded channels reach every parameter range."""
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis

    brdf = get_model(model)
    white = golden.ARTICLE_VI_WHITE if form == "listing" else golden.D50
    icc = _icc(tmp_path, make_profile("brdf-mvis", golden.brdf_fit_file(model, white),
                                      {"form": form, "encoding": encoding}), "m")
    P = _params(model, 40, 3)
    data, P = _unit(brdf, P) if encoding == "unit" else (P, P)
    space = f"mc{P.shape[1]:04X}"
    tol = 1e-5
    for ti, tr in ((0.0, 45.0), (30.0, 20.0), (40.0, -10.0), (60.0, 62.0), (15.0, 75.0)):
        env = {"tI": ti, "tR": tr}
        if (ti, tr) == (0.0, 45.0):
            env = {}                       # Listing B.3's defaults
        got = _apply(tmp_path, space, data, [(icc, 80, env)], 3)
        _close(got, reference_mvis(brdf, P, white, form, theta_i=ti, theta_r=tr), tol)


@pytest.mark.parametrize("model", ["ward", "ct5", "lafortune"])
def test_reference_cmm_mvis_normal(tmp_path, model):
    from appear_cli.brdf.geometry import vectors_3d
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis

    icc = _icc(tmp_path, make_profile("brdf-mvis-normal", golden.brdf_fit_file(model, golden.D50),
                                      {"encoding": "unit"}), "n")
    P = _params(model, 40, 4)
    rng = np.random.default_rng(5)
    N = rng.normal(size=(40, 3))
    N[:, 2] = np.abs(N[:, 2]) + 0.3
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    data, x = _unit(get_model(model), np.c_[P, N])
    Nf = x[:, -3:] / np.linalg.norm(x[:, -3:], axis=1, keepdims=True)
    for lz, la, vz, va in ((30.0, 180.0, 20.0, 0.0), (50.0, 90.0, 10.0, 300.0), (20.0, 10.0, 60.0, 200.0)):
        got = _apply(tmp_path, f"mc{x.shape[1]:04X}", data,
                     [(icc, 80, {"lZ": lz, "lA": la, "vZ": vz, "vA": va})], 3)
        L, V = vectors_3d(lz, la, vz, va)
        ref = reference_mvis(get_model(model), x[:, :-3], golden.D50, "fit",
                             L=np.broadcast_to(L, Nf.shape), V=np.broadcast_to(V, Nf.shape), N=Nf)
        _close(got, ref, 1e-5)


@pytest.mark.parametrize("encoding,with_slope", [("calc", False), ("calc", True), ("clut", False)])
def test_reference_cmm_interp_into_mvis(tmp_path, encoding, with_slope):
    """XYZ at 0:45 -> the brdf-interp MID -> MCS -> the ct5 MVIS at 30:25, all in the reference."""
    from scipy.interpolate import RegularGridInterpolator

    from appear_cli.brdf.interpolate import interpolate_parameters
    from appear_cli.brdf.models import get_model
    from appear_cli.brdf.slope import adjust_for_slope
    from appear_cli.iccmax.emit.brdf import reference_mvis
    from appear_cli.iccmax.emit.interp import mixtures

    fit = golden.primaries_file("ct5")
    opts = {"interp_encoding": encoding, "clut_points": 9}
    if with_slope:
        opts["slopes"] = golden.SLOPES
    mid = _icc(tmp_path, make_profile("brdf-interp", fit, opts), "mid")
    mvis = _icc(tmp_path, make_profile("brdf-mvis", fit, {}), "mvis")
    xyz = mixtures(np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]), 150, 12) / 100.0
    xyz = xyz.astype(np.float32).astype(float)
    if with_slope:
        s = np.random.default_rng(2).uniform(0, 1, len(xyz)).astype(np.float32).astype(float)
        got = _apply(tmp_path, "nc0004", np.c_[xyz, s], [(mid, 80, None), (mvis, 80, {"tI": 30, "tR": 25})], 3)
        xyz = adjust_for_slope(100 * xyz, 90 * s, golden.SLOPES) / 100.0
    else:
        got = _apply(tmp_path, "XYZ ", xyz, [(mid, 80, None), (mvis, 80, {"tI": 30, "tR": 25})], 3)
    if encoding == "calc":
        params = interpolate_parameters(fit, 100.0 * xyz)
    else:
        ctx = build_context("brdf-interp", fit, opts)
        axis = np.linspace(0, 1, 9)
        interp = RegularGridInterpolator((axis,) * 3, np.asarray(ctx["table"]).reshape(9, 9, 9, -1))
        params = interp(np.clip(xyz / np.array(golden.D50), 0, 1))
    ref = reference_mvis(get_model("ct5"), params, golden.D50, "fit", theta_i=30.0, theta_r=25.0)
    _close(got, ref, 1e-5)
