"""Emitted profiles run through the project's engine equal the Python math they encode.

For every kind, thousands of inputs (and, for the BRDF kinds, a grid of environment values)
go through ``load_profile(...).transform(TAG).apply(x, env)`` and are compared with an
independent computation: the spectral estimator's own ``predict``, colour-science's weighting
via ``appear_cli.colorimetry``, the BRDF area's ``model.evaluate``, scipy's multilinear grid
interpolation for CLUTs, and numpy's ``interp`` for the slope adjustment.

Tolerance: 1e-6 relative to max(1, |value|) (the engine computes in float32, as the reference
CMM does), on the same float32 inputs; the polynomial B2A3 is compared relative to the size of
its terms' sum, the float32 error bound of the matrix product. The normal variant is held to
1e-5 (float32 light and view directions from zenith/azimuth, see TOL_NORMAL).
"""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.iccmax.emit import build_context, make_profile
from tests import golden

mpe = pytest.importorskip("appear_cli.iccmax.mpe")
if not hasattr(mpe, "parse_mpe"):
    pytest.skip("the engine (appear_cli.iccmax.mpe.parse_mpe) is not available yet", allow_module_level=True)

TOL = 1e-6
TOL_MODEL: dict = {}
#: the normal variant builds L and V from zenith/azimuth with float32 sin/cos and normalises N:
#: about 1e-7 of direction error, which a narrow lobe amplifies by tan^2(delta)/m^2 (8e-6 seen at m = 0.01)
TOL_NORMAL = 1e-5


def _transform(tmp_path, xml: str, sig: str, name: str = "p.xml"):
    from appear_cli.iccmax.profile import load_profile

    path = tmp_path / name
    path.write_text(xml, encoding="utf-8")
    return load_profile(path).transform(sig)


def _close(got, ref, tol=TOL, scale=None):
    got = np.asarray(got, dtype=float)
    ref = np.asarray(ref, dtype=float)
    assert got.shape == ref.shape
    s = np.maximum(1.0, np.abs(ref)) if scale is None else np.maximum(1.0, scale)
    err = np.abs(got - ref) / s
    assert np.all(np.isfinite(got) == np.isfinite(ref))
    fin = np.isfinite(ref)
    worst = float(err[fin].max()) if fin.any() else 0.0
    assert worst <= tol, f"max scaled error {worst:.3g} > {tol:g}"
    return worst


# --------------------------------------------------------------------------- spectral

def _xyz_inputs(est, n=3000, seed=7):
    from appear_cli.iccmax.emit.spectral import check_colours

    R = check_colours(est.grid, n, seed)
    return R, (R @ est.A) / 100.0


@pytest.fixture(scope="module")
def training():
    from appear_cli.spectral import demo_training_set

    return demo_training_set()


@pytest.mark.parametrize("method,ill,obs", [("pi", "D50", "2"), ("wiener", "D50", "2"), ("pca", "D65", "10"),
                                            ("poly2", "D50", "2"), ("poly3", "A", "2")])
def test_spectral_b2a3_and_a2b3(tmp_path, training, method, ill, obs):
    from appear_cli.colorimetry import reflectance_to_xyz
    from appear_cli.iccmax.emit.spectral import polynomial_terms
    from appear_cli.spectral import fit_estimator

    est = fit_estimator(method, training, illuminant=ill, observer=obs)
    xml = make_profile("spectral", est.to_model(), {})
    R, xyz = _xyz_inputs(est)
    got = _transform(tmp_path, xml, "B2A3").apply(xyz.astype(np.float32))
    ref = est.predict(100.0 * xyz)
    if est.export()["kind"] == "polynomial":
        ex = est.export()
        M = np.asarray(ex["matrix"]) * 100.0 ** np.array([0 if t == "1" else len(t) for t in ex["terms"]])
        scale = np.abs(polynomial_terms(xyz, ex["terms"])) @ np.abs(M).T
        _close(got, ref, TOL, scale)
    else:
        _close(got, ref)
    got = _transform(tmp_path, xml, "A2B3", "q.xml").apply(R.astype(np.float32))
    _close(got, reflectance_to_xyz(R, est.grid, est.illuminant, est.observer) / 100.0)


def test_spectral_clut_kind(tmp_path):
    from scipy.interpolate import RegularGridInterpolator

    model = golden.load_model("spectral-wpi-d50")
    ctx = build_context("spectral", model, {"clut_points": 9})
    xml = make_profile("spectral", model, {"clut_points": 9})
    b2a = ctx["b2a"]
    g = b2a["grid"][0]
    axis = np.linspace(0, 1, g)
    table = np.asarray(b2a["table"]).reshape(g, g, g, -1)
    interp = RegularGridInterpolator((axis, axis, axis), table)
    white = np.asarray(ctx["tail"]["white"])
    rng = np.random.default_rng(3)
    xyz = rng.uniform(0, 1, (4000, 3)) * white
    got = _transform(tmp_path, xml, "B2A3").apply(xyz.astype(np.float32))
    _close(got, interp(np.clip(xyz / white, 0, 1)))
    assert np.isfinite(b2a["max_error"]) and b2a["n_check"] == 2000


# --------------------------------------------------------------------------- BRDF

#: Parameter ranges per model: the fitting bounds' roughness down to 0.01, exponents to 5000.
RANGES = {
    "ward": [(0.02, 0.9)] * 3 + [(0.0, 0.5), (0.01, 0.5)],
    "ct5": [(0.02, 0.9)] * 3 + [(0.0, 0.5), (0.01, 0.5)],
    "ct7": [(0.02, 0.9)] * 3 + [(0.0, 0.5), (0.01, 0.5), (0.0, 1.0), (1.0, 8.0)],
    "ct9": [(0.02, 0.9)] * 3 + [(0.0, 0.5), (0.01, 0.5), (0.0, 1.0), (1.0, 8.0), (0.0, 0.3), (0.01, 0.8)],
    "blinn-phong": [(0.02, 0.9)] * 3 + [(0.0, 1.0), (1.0, 5000.0)],
    "lafortune": [(0.02, 0.9)] * 3 + [(0.0, 0.5), (-1.0, -0.5), (0.5, 1.0), (1.0, 5000.0)],
}


def _params(model, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.array([r[0] for r in RANGES[model]])
    hi = np.array([r[1] for r in RANGES[model]])
    return lo + rng.uniform(size=(n, len(lo))) * (hi - lo)


@pytest.mark.parametrize("form", ["fit", "listing"])
@pytest.mark.parametrize("model", sorted(RANGES))
def test_mvis_flat_over_env_grid(tmp_path, model, form):
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis

    white = golden.ARTICLE_VI_WHITE if form == "listing" else golden.D50
    xml = make_profile("brdf-mvis", golden.brdf_fit_file(model, white), {"form": form})
    chain = _transform(tmp_path, xml, "M2B0")
    brdf = get_model(model)
    P = _params(model, 60, seed=11).astype(np.float32).astype(float)
    tol = TOL_MODEL.get(model, TOL)
    n = 0
    for ti in (0.0, 15.0, 30.0, 45.0, 60.0, 75.0):
        for tr in np.arange(-60.0, 85.0, 10.0):
            got = chain.apply(P.astype(np.float32), env={"tI": ti, "tR": tr})
            ref = reference_mvis(brdf, P, white, form, theta_i=ti, theta_r=tr)
            _close(got, ref, tol)
            n += len(P)
    assert n >= 5000
    # unset variables take Listing B.3's defaults, tI = 0 and tR = 45
    _close(chain.apply(P.astype(np.float32)), reference_mvis(brdf, P, white, form, theta_i=0.0, theta_r=45.0), tol)


@pytest.mark.parametrize("model", sorted(RANGES))
def test_mvis_normal_over_env_grid(tmp_path, model):
    from appear_cli.brdf.geometry import vectors_3d
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis

    xml = make_profile("brdf-mvis-normal", golden.brdf_fit_file(model, golden.D50), {})
    chain = _transform(tmp_path, xml, "M2B0")
    brdf = get_model(model)
    rng = np.random.default_rng(5)
    P = _params(model, 40, seed=12)
    tol = TOL_MODEL.get(model, TOL_NORMAL)
    N = rng.normal(size=(40, 3))
    N[:, 2] = np.abs(N[:, 2]) + 0.3
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    x = np.concatenate([P, N], axis=1).astype(np.float32)
    Nf = x[:, -3:].astype(float)
    Nf /= np.linalg.norm(Nf, axis=1, keepdims=True)
    n = 0
    for lz in (0.0, 30.0, 60.0):
        for la in (0.0, 120.0, 180.0):
            for vz in (0.0, 45.0, 70.0):
                for va in (0.0, 90.0, 200.0):
                    L, V = vectors_3d(lz, la, vz, va)
                    got = chain.apply(x, env={"lZ": lz, "lA": la, "vZ": vz, "vA": va})
                    ref = reference_mvis(brdf, x[:, :-3].astype(float), golden.D50, "fit",
                                         L=np.broadcast_to(L, Nf.shape), V=np.broadcast_to(V, Nf.shape), N=Nf)
                    _close(got, ref, tol)
                    n += len(x)
    assert n >= 3000
    # defaults: the flat in-plane geometry tI = 0, tR = 45 for an upright normal
    up = np.concatenate([P, np.tile([0.0, 0.0, 1.0], (len(P), 1))], axis=1).astype(np.float32)
    _close(chain.apply(up), reference_mvis(brdf, up[:, :-3].astype(float), golden.D50, "fit",
                                           theta_i=0.0, theta_r=45.0), tol)


def test_mid_passes_channels_and_names_the_encoding(tmp_path):
    from appear_cli.iccmax.profile import load_profile

    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 3, (3000, 8)).astype(np.float32)
    for encoding, first in (("raw", "Rd_X"), ("unit", "Rd_X[0,2]")):
        xml = make_profile("brdf-mid", golden.brdf_fit_file("ward", golden.D50),
                           {"normal": True, "encoding": encoding})
        _close(_transform(tmp_path, xml, "A2M0", f"{encoding}.xml").apply(x), x)
        prof = load_profile(tmp_path / f"{encoding}.xml")
        assert prof.channel_names()[0] == first and prof.header.mcs_needs_subset


@pytest.mark.parametrize("model", ["ct7", "lafortune"])
def test_mvis_unit_encoding_decodes(tmp_path, model):
    """Unit-encoded MCS channels (value - lo) / (hi - lo) are decoded by the MVIS itself."""
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import channel_ranges, reference_mvis

    brdf = get_model(model)
    names, lo, hi = channel_ranges(brdf, True)
    P = _params(model, 60, seed=13)
    N = np.tile([0.1, -0.2, 0.97], (len(P), 1))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    d = ((np.c_[P, N] - lo) / (hi - lo)).astype(np.float32)
    values = lo + d.astype(float) * (hi - lo)
    xml = make_profile("brdf-mvis-normal", golden.brdf_fit_file(model, golden.D50), {"encoding": "unit"})
    got = _transform(tmp_path, xml, "M2B0").apply(d, env={"lZ": 30.0, "lA": 180.0, "vZ": 20.0, "vA": 10.0})
    from appear_cli.brdf.geometry import vectors_3d

    L, V = vectors_3d(30.0, 180.0, 20.0, 10.0)
    Nf = values[:, -3:] / np.linalg.norm(values[:, -3:], axis=1, keepdims=True)
    ref = reference_mvis(brdf, values[:, :-3], golden.D50, "fit", L=np.broadcast_to(L, Nf.shape),
                         V=np.broadcast_to(V, Nf.shape), N=Nf)
    _close(got, ref, 1e-5)   # the decode lo + d (hi - lo) rounds in float32 (alpha, n up to 1e5)


# --------------------------------------------------------------------------- brdf-interp

def _primaries_file():
    fit = golden.brdf_fit_file("ward", golden.D50)
    rng = np.random.default_rng(9)
    for i, name in enumerate("WCMYRGBK"):
        xyz = rng.uniform(5, 90, 3)
        fit["samples"][name] = {"values": [float(v) for v in np.r_[xyz / 100, 0.05, 0.2]],
                                "xyz_045": [float(v) for v in xyz]}
    return fit


def _smooth(xyz):
    """A stand-in interpolator with a known closed form (Y = 100 in, 5 parameters out)."""
    u = np.asarray(xyz, float) / 100.0
    return np.stack([u[:, 0] ** 2, np.sqrt(np.abs(u[:, 1])), u[:, 2], 0.05 + 0.1 * u[:, 1] * u[:, 2],
                     0.1 + 0.2 * np.sin(u[:, 0])], axis=1)


SLOPES = {"format": "appear-slopes", "version": 1, "geometry": "0:45", "slopes_deg": [0, 15, 30, 45, 60],
          "white": [[88, 91, 76], [84, 86, 73], [79, 81, 68], [71, 73, 61], [60, 62, 52]],
          "black": [[3.1, 3.2, 2.9], [3.6, 3.8, 3.4], [4.4, 4.6, 4.1], [5.5, 5.8, 5.1], [7.0, 7.3, 6.6]]}


@pytest.mark.parametrize("with_slope", [False, True])
def test_interp_clut_and_slope_adjustment(tmp_path, with_slope):
    from scipy.interpolate import RegularGridInterpolator

    from appear_cli.iccmax.emit.interp import interp_context
    from appear_cli.iccmax.emit import _options
    from appear_cli.iccmax.templates import render

    opts = _options({"clut_points": 9, **({"slopes": SLOPES} if with_slope else {})})
    ctx = interp_context(_primaries_file(), opts, interpolator=_smooth)
    xml = render("brdf-interp.xml.j2", ctx)
    chain = _transform(tmp_path, xml, "A2M0")
    g = 9
    axis = np.linspace(0, 1, g)
    table = np.asarray(ctx["table"]).reshape(g, g, g, -1)
    np.testing.assert_allclose(table[g - 1, 0, 4], _smooth(100 * np.array([[1.0, 0, 0.5]]) * golden.D50)[0])
    interp = RegularGridInterpolator((axis, axis, axis), table)
    rng = np.random.default_rng(4)
    xyz = rng.uniform(0.02, 0.9, (4000, 3))
    white = np.array(golden.D50)
    if with_slope:
        slope = rng.uniform(-5, 70, 4000)   # beyond the measured range clamps
        s = np.clip(slope, 0, 60)
        K = np.array(SLOPES["black"]) / 100
        W = np.array(SLOPES["white"]) / 100
        Ks = np.stack([np.interp(s, SLOPES["slopes_deg"], K[:, c]) for c in range(3)], 1)
        Ws = np.stack([np.interp(s, SLOPES["slopes_deg"], W[:, c]) for c in range(3)], 1)
        adj = Ks + (xyz - K[0]) * (Ws - Ks) / (W[0] - K[0])
        got = chain.apply(np.c_[xyz, slope / 90.0].astype(np.float32))
        _close(got, interp(np.clip(adj / white, 0, 1)))
    else:
        got = chain.apply(xyz.astype(np.float32))
        _close(got, interp(np.clip(xyz / white, 0, 1)))


@pytest.mark.parametrize("with_slope", [False, True])
@pytest.mark.parametrize("model", ["ward", "ct5"])
def test_interp_calc_is_the_article5_algorithm(tmp_path, model, with_slope):
    """The exact encoding: the BRDF area's Article V interpolation (and Article VIII slope
    adjustment) as the reference, on in-gamut mixtures and on arbitrary XYZ."""
    from appear_cli.brdf.interpolate import interpolate_parameters
    from appear_cli.brdf.slope import adjust_for_slope
    from appear_cli.iccmax.emit.interp import mixtures

    fit = golden.primaries_file(model)
    opts = {"slopes": golden.SLOPES} if with_slope else {}
    xml = make_profile("brdf-interp", fit, opts)
    assert "<CLutElement" not in xml
    chain = _transform(tmp_path, xml, "A2M0")
    rng = np.random.default_rng(21)
    xyz = np.r_[mixtures(np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]), 3000, 77),
                rng.uniform(0.5, 95.0, (2000, 3))]                     # Y = 100
    x32 = (xyz / 100.0).astype(np.float32)
    if with_slope:
        slope = rng.uniform(-10, 70, len(xyz))
        s32 = (slope / 90.0).astype(np.float32)
        got = chain.apply(np.c_[x32, s32])
        ref = interpolate_parameters(fit, adjust_for_slope(100.0 * x32.astype(float), 90.0 * s32.astype(float),
                                                           golden.SLOPES))
    else:
        got = chain.apply(x32)
        ref = interpolate_parameters(fit, 100.0 * x32.astype(float))
    _close(got, ref)


@pytest.mark.parametrize("model", ["ward", "ct5"])
def test_interp_clut_with_the_article5_algorithm_and_slopes(tmp_path, model):
    """The CLUT encoding: engine = scipy trilinear on the CLUT of the adjusted XYZ; the CLUT
    holds the algorithm at its nodes and the stated error is the real one."""
    from scipy.interpolate import RegularGridInterpolator

    from appear_cli.brdf.interpolate import interpolate_parameters
    from appear_cli.brdf.slope import adjust_for_slope
    from appear_cli.iccmax.emit.interp import mixtures

    fit = golden.primaries_file(model)
    g = 9
    opts = {"clut_points": g, "slopes": golden.SLOPES, "interp_encoding": "clut"}
    ctx = build_context("brdf-interp", fit, opts)
    chain = _transform(tmp_path, make_profile("brdf-interp", fit, opts), "A2M0")
    axis = np.linspace(0, 1, g)
    interp = RegularGridInterpolator((axis,) * 3, np.asarray(ctx["table"]).reshape(g, g, g, -1))
    white = np.array(golden.D50)
    xyz = mixtures(np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]), 3000, 77)  # Y = 100
    slope = np.random.default_rng(8).uniform(-10, 70, len(xyz))
    adj = adjust_for_slope(xyz, slope, golden.SLOPES)
    got = chain.apply(np.c_[xyz / 100.0, slope / 90.0].astype(np.float32))
    _close(got, interp(np.clip(adj / (100 * white), 0, 1)))
    node = np.array([[0.5, 0.25, 0.75]])
    np.testing.assert_allclose(interp(node)[0], interpolate_parameters(fit, 100 * node * white)[0], atol=1e-12)
    direct = interpolate_parameters(fit, adj)
    stated = np.asarray(ctx["report"]["clut_max_error"])
    assert stated.shape == (len(fit["parameters"]),) and np.all(stated >= 0)
    seen = np.abs(interp(np.clip(adj / (100 * white), 0, 1)) - direct).max(axis=0)
    assert np.all(seen <= 3 * stated + 1e-9)   # another sample of the same in-gamut distribution


def test_spectral_clut_fills_unreachable_nodes(tmp_path, training):
    """Burns' log-space method has no answer at unrealisable corners (X = Y = 0 < Z): those
    nodes are filled (counted) and the profile stays finite and equal to its table."""
    from scipy.interpolate import RegularGridInterpolator

    from appear_cli.spectral import fit_estimator

    est = fit_estimator("burns", training)
    ctx = build_context("spectral", est.to_model(), {"clut_points": 5})
    assert ctx["report"]["clut_filled_nodes"] > 0
    table = np.asarray(ctx["b2a"]["table"])
    assert np.all(np.isfinite(table))
    xml = make_profile("spectral", est.to_model(), {"clut_points": 5})
    axis = np.linspace(0, 1, 5)
    interp = RegularGridInterpolator((axis,) * 3, table.reshape(5, 5, 5, -1))
    magnitude = RegularGridInterpolator((axis,) * 3, np.abs(table).reshape(5, 5, 5, -1))
    white = np.asarray(ctx["tail"]["white"])
    xyz = np.random.default_rng(4).uniform(0, 1, (2000, 3)) * white
    # relative to the interpolated corner magnitudes; 1e-5: this table is steep (corner values
    # up to about 950 next to 0.1), so the float32 rounding of the inputs themselves shows
    _close(_transform(tmp_path, xml, "B2A3").apply(xyz.astype(np.float32)), interp(xyz / white),
           1e-5, magnitude(xyz / white))
