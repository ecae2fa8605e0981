"""BRDF models against closed forms, reciprocity, energy bounds and the Ngan et al. 2005 fits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from appear_cli.brdf.geometry import inplane_vectors, vectors_3d
from appear_cli.brdf.models import MODELS, get_model
from appear_cli.errors import AppearError

W = np.array([0.9642, 1.0, 0.8249])
RD = np.array([0.3, 0.4, 0.2])


def _p(*spec):
    return np.array(list(RD) + list(spec), dtype=float)


# --- closed forms at chosen angles, written out by hand from the formulas -----------------

def test_ward_closed_form():
    ks, m = 0.07, 0.12
    p = _p(ks, m)
    # mirror geometry (30, 30): delta = 0
    rf = get_model("ward").evaluate_inplane(p, 30.0, 30.0, W)
    expect = RD + ks * W / (4 * m * m * math.cos(math.radians(30)))
    np.testing.assert_allclose(rf, expect, rtol=1e-12)
    # (45, 15): delta = -15 degrees
    d = math.radians(15.0)
    spec = ks * math.exp(-math.tan(d) ** 2 / m ** 2) / (4 * m * m * math.sqrt(math.cos(math.radians(45)) * math.cos(math.radians(15))))
    np.testing.assert_allclose(get_model("ward").evaluate_inplane(p, 45.0, 15.0, W), RD + spec * W, rtol=1e-12)


def test_ct5_closed_form():
    ks, m = 0.2, 0.25
    p = _p(ks, m)
    ti, tr = 40.0, 20.0
    d = math.radians((tr - ti) / 2)
    ci, cr = math.cos(math.radians(ti)), math.cos(math.radians(tr))
    vh = math.cos(math.radians((ti + tr) / 2))   # half the angle between L and V
    D = math.exp(-(math.tan(d) / m) ** 2) / (m * m * math.cos(d) ** 4)
    G = min(1.0, 2 * math.cos(d) * cr / vh, 2 * math.cos(d) * ci / vh)
    expect = (1 - ks) * RD + ks * W * D * G / (ci * cr)
    np.testing.assert_allclose(get_model("ct5").evaluate_inplane(p, ti, tr, W), expect, rtol=1e-12)


def test_ct5_shadowing_active_at_grazing():
    # at (80, 80) G = 2 cos(delta) cos(80) / cos(80) ... = min(1, 2*1*cr/vh) with vh = cos 80 -> 1
    # and at (60, -20) the masking term is below 1
    ti, tr = 70.0, -10.0
    d = math.radians((tr - ti) / 2)
    ci, cr = math.cos(math.radians(ti)), math.cos(math.radians(tr))
    vh = math.cos(math.radians((ti + tr) / 2))
    G = min(1.0, 2 * math.cos(d) * cr / vh, 2 * math.cos(d) * ci / vh)
    assert G < 1.0
    ks, m = 0.3, 0.5
    D = math.exp(-(math.tan(d) / m) ** 2) / (m * m * math.cos(d) ** 4)
    expect = (1 - ks) * RD + ks * W * D * G / (ci * cr)
    np.testing.assert_allclose(get_model("ct5").evaluate_inplane(_p(ks, m), ti, tr, W), expect, rtol=1e-12)


def test_ct7_reduces_to_ct5_and_schlick():
    p5 = _p(0.2, 0.2)
    p7 = _p(0.2, 0.2, 1.0, 5.0)  # F0 = 1 -> F = 1
    g = np.array([[0, 0], [30, 25], [45, 45], [60, -20]], float)
    np.testing.assert_allclose(get_model("ct7").evaluate_inplane(p7, g[:, 0], g[:, 1], W),
                               get_model("ct5").evaluate_inplane(p5, g[:, 0], g[:, 1], W), rtol=1e-12)
    # F0 = 0.04, p = 5 at the mirror geometry (60, 60): v.h = cos 60 = 0.5
    p7 = _p(0.2, 0.2, 0.04, 5.0)
    F = 0.04 + 0.96 * 0.5 ** 5
    spec5 = get_model("ct5").evaluate_inplane(p5, 60, 60, W) - 0.8 * RD
    spec7 = get_model("ct7").evaluate_inplane(p7, 60, 60, W) - 0.8 * RD
    np.testing.assert_allclose(spec7, F * spec5, rtol=1e-12)


def test_ct9_reduces_to_ct7():
    p7 = _p(0.2, 0.2, 0.3, 4.0)
    p9 = _p(0.2, 0.2, 0.3, 4.0, 0.0, 0.5)
    g = np.array([[0, 5], [30, 25], [45, 45], [60, -20]], float)
    np.testing.assert_allclose(get_model("ct9").evaluate_inplane(p9, g[:, 0], g[:, 1], W),
                               get_model("ct7").evaluate_inplane(p7, g[:, 0], g[:, 1], W), rtol=1e-12)


def test_blinn_phong_closed_form():
    ks, a = 0.5, 40.0
    rf = get_model("blinn-phong").evaluate_inplane(_p(ks, a), 20.0, 50.0, W)
    expect = RD + math.pi * ks * math.cos(math.radians(15.0)) ** a * W
    np.testing.assert_allclose(rf, expect, rtol=1e-12)


def test_lafortune_closed_form():
    ks, cxy, cz, n = 0.1, -0.9, 0.8, 30.0
    ti, tr = 30.0, 10.0
    L, V = inplane_vectors(ti, tr)
    s = cxy * (L[0] * V[0] + L[1] * V[1]) + cz * L[2] * V[2]
    expect = RD + ks * W * (n + 2) / 2 * (s / 0.9) ** n
    np.testing.assert_allclose(get_model("lafortune").evaluate_inplane(_p(ks, cxy, cz, n), ti, tr, W),
                               expect, rtol=1e-12)
    # the classic mirror lobe Cxy = -1, Cz = 1 is cos(theta_r - theta_i)^n
    rf = get_model("lafortune").evaluate_inplane(_p(ks, -1.0, 1.0, n), ti, tr, W)
    np.testing.assert_allclose(rf, RD + ks * W * (n + 2) / 2 * math.cos(math.radians(20)) ** n, rtol=1e-12)


@pytest.mark.parametrize("name", list(MODELS))
def test_shadowed_and_grazing_are_zero(name):
    model = get_model(name)
    p = np.array(model.start)
    rf = model.evaluate_inplane(p, np.array([30.0, 95.0, 90.0, 0.0]), np.array([90.0, 10.0, 10.0, -90.0]), W)
    assert np.all(rf == 0.0)
    # a normal turned away from the light
    L, V = inplane_vectors(30.0, 30.0)
    rf = model.evaluate(p, L, V, N=np.array([0.0, 0.0, -1.0]), white=W)
    assert np.all(rf == 0.0)


@pytest.mark.parametrize("name", list(MODELS))
def test_helmholtz_reciprocity(name):
    model = get_model(name)
    rng = np.random.default_rng(3)
    lo = np.array([b[0] for b in model.bounds])
    hi = np.array([b[1] for b in model.bounds])
    hi = np.minimum(hi, np.where(np.isin(model.parameters, ("alpha", "n")), 200.0, hi))
    lo = np.where(np.isin(model.parameters, ("m", "m2")), 0.05, lo)
    P = lo + (hi - lo) * rng.random((50, model.n_parameters))
    ti, tr = rng.uniform(0, 85, 50), rng.uniform(0, 85, 50)
    pi_, pr = rng.uniform(0, 360, 50), rng.uniform(0, 360, 50)
    L, V = vectors_3d(ti, pi_, tr, pr)
    np.testing.assert_allclose(model.evaluate(P, L, V, white=W), model.evaluate(P, V, L, white=W), rtol=1e-10)


@pytest.mark.parametrize("name", list(MODELS))
def test_rotated_normal_equals_rotated_frame(name):
    """Evaluating with a tilted normal equals rotating L, V into the normal's frame."""
    model = get_model(name)
    p = np.array(model.start)
    a = math.radians(20.0)
    R = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    L, V = inplane_vectors(np.array([10.0, 30.0, 40.0]), np.array([5.0, 35.0, -10.0]))
    N = R @ np.array([0, 0, 1.0])
    np.testing.assert_allclose(model.evaluate(p, L @ R.T, V @ R.T, N=N, white=W),
                               model.evaluate(p, L, V, white=W), rtol=1e-10, atol=1e-12)


def _albedo(model, p, theta_i, n=400):
    """Directional-hemispherical reflectance: (1/pi) integral of rf cos(theta_r) d omega."""
    t = (np.arange(n) + 0.5) * (math.pi / 2) / n
    ph = (np.arange(2 * n) + 0.5) * (2 * math.pi) / (2 * n)
    T, P = np.meshgrid(t, ph, indexing="ij")
    V = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    ti = math.radians(theta_i)
    L = np.array([-math.sin(ti), 0.0, math.cos(ti)])
    rf = model.evaluate(p, L, V, white=np.ones(3))[..., 1]
    dw = (math.pi / 2 / n) * (2 * math.pi / (2 * n)) * np.sin(T)
    return float((rf * np.cos(T) * dw).sum() / math.pi)


def test_energy_diffuse_and_ward_lobe():
    # diffuse only: albedo = Rd exactly (the reflectance factor of a Lambertian is Rd)
    p = np.array([0.4, 0.4, 0.4, 0.0, 0.1])
    assert _albedo(get_model("ward"), p, 0.0) == pytest.approx(0.4, rel=1e-4)
    # Ward's lobe is normalised for small m: specular albedo ~ ks at normal incidence
    p = np.array([0.0, 0.0, 0.0, 0.5, 0.08])
    assert _albedo(get_model("ward"), p, 0.0, n=800) == pytest.approx(0.5, rel=0.02)


@pytest.mark.parametrize("name", ["ct5", "ct7", "ct9", "lafortune"])
def test_energy_bound(name):
    """Physically plausible parameters (Rd <= 1 - specular weight) never reflect more than received."""
    model = get_model(name)
    p = np.array(model.start, dtype=float)
    p[:3] = 0.6
    for ti in (0.0, 30.0, 60.0):
        a = _albedo(model, p, ti)
        assert 0.3 < a <= 1.0, (name, ti, a)


def test_blinn_phong_lobe_integral_in_half_angle_domain():
    """The view-domain albedo equals the same integral done over half vectors.

    At normal incidence theta_v = 2 theta_h and d omega_v = 4 (v.h) d omega_h with v.h = cos theta_h,
    so int f cos(theta_v) d omega_v = 8 pi ks int_0^{pi/4} cos^(a+1) t cos(2t) sin t dt; with
    ks = (a + 2)/(2 pi) (Ngan et al.'s normalisation, of the half-vector distribution) it is near 4.
    """
    a = 400.0
    ks = (a + 2) / (2 * math.pi)
    t = (np.arange(200000) + 0.5) * (math.pi / 4) / 200000
    ref = 8 * math.pi * ks * float((np.cos(t) ** (a + 1) * np.cos(2 * t) * np.sin(t)).sum() * (math.pi / 4) / 200000)
    p = np.array([0, 0, 0, ks, a])
    assert _albedo(get_model("blinn-phong"), p, 0.0, n=800) == pytest.approx(ref, rel=5e-3)
    assert 3.8 < ref < 4.0


def test_vectorised_shapes_and_blocks():
    model = get_model("ct7")
    rng = np.random.default_rng(0)
    P = np.array(model.start) * rng.uniform(0.8, 1.2, (70000, 7))
    L, V = inplane_vectors(30.0, 20.0)
    big = model.evaluate(P, L, V, white=W)  # blocked path
    small = np.concatenate([model.evaluate(P[i:i + 1000], L, V, white=W) for i in range(0, 70000, 1000)])
    np.testing.assert_array_equal(big, small)
    # image-shaped params with one geometry, and one param set over many geometries
    img = P[:600].reshape(20, 30, 7)
    assert model.evaluate(img, L, V, white=W).shape == (20, 30, 3)
    th = np.linspace(-30, 65, 20)
    assert model.evaluate_inplane(np.array(model.start), 30.0, th, W).shape == (20, 3)


def test_bad_parameter_count():
    with pytest.raises(AppearError, match="5 parameters"):
        get_model("ward").evaluate_inplane(np.zeros(4), 0, 0)
    with pytest.raises(AppearError, match="unknown BRDF model"):
        get_model("nope")


# --- Ngan, Durand & Matusik 2005 fits (BRDFLab 0.8.2 data) ----------------------------------
#
# Those fits were made for (BRDFLab's shader, ORIGIN.md of the data):
#   Lambertian lobe f = rho_d (the scaling factor itself, in 1/sr: no 1/pi),
#   Ward        f = rho_s exp(-tan^2 h / a^2) / (4 pi a^2 sqrt(cos i cos o))   (the paper's form;
#               BRDFLab's analyticModels/Ward.xml has the 1/(4 pi a^2) inside exp(), a known bug),
#   BlinnPhong  f = rho_s (n + 2)/(2 pi) cos^n h,
#   Lafortune   f = rho_s (n + 2)/(2 pi) max(0, Cxy (ux vx + uy vy) + Cz uz vz)^n / max(|Cxy|, |Cz|)^n.
# Our parameters: Rd_c = pi rho_d,c; Ward ks W_c = rho_s,c, m = a; Blinn-Phong ks W_c =
# rho_s,c (n + 2)/(2 pi), alpha = n; Lafortune ks W_c = rho_s,c with the same Cxy, Cz, n.

def _ngan_fits(path):
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    root = parse_xml_file(path)
    out = {}
    for fit in root.findall("Fitting"):
        name = fit.find("Material/Name").text.strip()
        params = fit.find("Material/Parameters")
        sf = [np.array([float(e.get(f"channel{c}")) for c in range(3)]) for e in params.findall("ScalingFactors")]
        lobes = [(lobe.find("Model").text.strip(), {k: float(v) for k, v in lobe.find("Parameters").attrib.items()})
                 for lobe in params.findall("Lobe")]
        out[name] = (sf, lobes)
    return out


def _ours(name, sf, lobes):
    """Our model and parameters (with W carrying the per-channel specular scale) for a Ngan fit."""
    rd, rs = math.pi * sf[0], sf[1]
    lp = lobes[1][1]
    if name == "Ngan-Ward":
        return "ward", np.r_[rd, 1.0, lp["ax"]], rs
    if name == "Ngan-BlinnPhong":
        n = lp["Exponent"]
        return "blinn-phong", np.r_[rd, 1.0, n], rs * (n + 2) / (2 * math.pi)
    n = lp["Exponent"]
    return "lafortune", np.r_[rd, 1.0, lp["Cxy"], lp["Cz"], n], rs


def _brdflab(name, sf, lobes, L, V):
    """The formula of the fit, transcribed from BRDFLab's shader (per channel, 1/sr)."""
    lp = lobes[1][1]
    H = (L + V) / np.linalg.norm(L + V, axis=-1, keepdims=True)
    ci, co, ch = L[..., 2], V[..., 2], H[..., 2]
    if name == "Ngan-Ward":
        a = lp["ax"]
        tan2 = (1 - ch ** 2) / ch ** 2
        lobe = np.exp(-tan2 / a ** 2) / (4 * math.pi * a ** 2 * np.sqrt(ci * co))
    elif name == "Ngan-BlinnPhong":
        n = lp["Exponent"]
        lobe = ch ** n * (n + 2) * 0.159155 * 2 * math.pi / (2 * math.pi)  # shader: (n+2) * 1/(2 pi)
        lobe = ch ** n * (n + 2) / (2 * math.pi)
    else:
        cxy, cz, n = lp["Cxy"], lp["Cz"], lp["Exponent"]
        dotp = cxy * (L[..., 0] * V[..., 0] + L[..., 1] * V[..., 1]) + cz * L[..., 2] * V[..., 2]
        # written (dotp / max|C|)^n: the same number, without the underflow of max|C|^n
        lobe = (np.maximum(0, dotp) / max(abs(cxy), abs(cz))) ** n * (n + 2) / (2 * math.pi)
    return sf[0] + sf[1] * lobe[..., None]


NGAN = ("Ngan-Ward", "Ngan-BlinnPhong", "Ngan-Lafortune")


@pytest.mark.parametrize("material", ["aluminium", "black-soft-plastic", "blue-metallic-paint", "green-plastic",
                                      "maroon-plastic", "orange-paint", "pink-plastic", "white-diffuse-bball"])
def test_ngan_fits_evaluate_as_published(material):
    from tests.conftest import shared_path

    fits = _ngan_fits(shared_path("data", "brdf", "brdflab_fits", "brdfs", f"MERL-{material}.xml"))
    rng = np.random.default_rng(11)
    ti, tr = rng.uniform(0, 80, 300), rng.uniform(0, 80, 300)
    L, V = vectors_3d(ti, rng.uniform(0, 360, 300), tr, rng.uniform(0, 360, 300))
    # and geometries at and near the mirror direction, where the sharp lobes live
    Lm, Vm = inplane_vectors(np.repeat([10.0, 30.0, 60.0], 5), np.tile([-1.0, -0.3, 0.0, 0.3, 1.0], 3)
                             + np.repeat([10.0, 30.0, 60.0], 5))
    L, V = np.vstack([L, Lm]), np.vstack([V, Vm])
    for name in NGAN:
        sf, lobes = fits[name]
        model, p, W = _ours(name, sf, lobes)
        ours = get_model(model).evaluate(p, L, V, white=W) / math.pi   # f_r = rf / pi
        np.testing.assert_allclose(ours, _brdflab(name, sf, lobes, L, V), rtol=1e-9, atol=1e-300)


def test_ngan_fits_agree_with_each_other():
    """Three models fitted to the same measured BRDF reflect about the same energy, read with the
    normalisations above; reading them without (n + 2)/(2 pi) or max(|C|)^n breaks that."""
    from tests.conftest import shared_path

    fits = _ngan_fits(shared_path("data", "brdf", "brdflab_fits", "brdfs", "MERL-blue-metallic-paint.xml"))
    spec = {}
    for name in NGAN:
        sf, lobes = fits[name]
        model, p, W = _ours(name, sf, lobes)
        p = p.copy()
        p[:3] = 0.0
        spec[name] = np.array([_albedo(get_model(model), p, ti) for ti in (0.0, 30.0)]) * W[1]
    vals = np.array(list(spec.values()))
    assert vals.max(0).max() / vals.min(0).min() < 2.5, spec
    # the total (diffuse pi rho_d + specular) albedo agrees more closely: the models split a
    # broad lobe differently between their diffuse and specular terms
    total = vals + np.array([[math.pi * fits[n][0][0][1]] for n in NGAN])
    assert (total.max(0) / total.min(0)).max() < 1.75, total
    # Blinn-Phong read without its (n + 2)/(2 pi) falls far outside that band
    n_bp = fits["Ngan-BlinnPhong"][1][1][1]["Exponent"]
    wrong = vals[1] / ((n_bp + 2) / (2 * math.pi))
    assert (vals[0] / wrong).min() > 4.0
    # wrong readings are far off
    sf, lobes = fits["Ngan-BlinnPhong"]
    n = lobes[1][1]["Exponent"]
    assert (n + 2) / (2 * math.pi) > 5
    sf, lobes = fits["Ngan-Lafortune"]
    lp = lobes[1][1]
    assert max(abs(lp["Cxy"]), lp["Cz"]) ** lp["Exponent"] < 1e-2


# --- the blocked fast path of evaluate against a plain formula and the general path ------

def _plain_rf(name, P, L, V, N, Wt):
    """The docs/brdf.md table written out per pixel with plain numpy (H normalised explicitly)."""
    ci, cr = N @ L, N @ V
    H = (L + V) / np.linalg.norm(L + V)
    ch, vh = N @ H, V @ H
    tan2 = (1 - ch ** 2) / ch ** 2
    q = [P[:, k] for k in range(P.shape[1])]

    def D(m):
        return np.exp(-tan2 / m ** 2) / (m ** 2 * ch ** 4)

    G = np.minimum(1, np.minimum(2 * ch * cr / vh, 2 * ch * ci / vh))
    if name == "ward":
        kd, spec = 1.0, q[3] * np.exp(-tan2 / q[4] ** 2) / (4 * q[4] ** 2 * np.sqrt(ci * cr))
    elif name == "ct5":
        kd, spec = 1 - q[3], q[3] * D(q[4]) * G / (ci * cr)
    elif name in ("ct7", "ct9"):
        F = q[5] + (1 - q[5]) * (1 - vh) ** q[6]
        if name == "ct7":
            kd, spec = 1 - q[3], q[3] * F * D(q[4]) * G / (ci * cr)
        else:
            kd, spec = (1 - q[3]) * (1 - q[7]), F * G * (q[3] * D(q[4]) + q[7] * D(q[8])) / (ci * cr)
    elif name == "blinn-phong":
        kd, spec = 1.0, math.pi * q[3] * ch ** q[4]
    else:
        s = q[4] * (L @ V - ci * cr) + q[5] * ci * cr
        kd, spec = 1.0, q[3] * (q[6] + 2) / 2 * (np.maximum(s, 0) / np.maximum(abs(q[4]), abs(q[5]))) ** q[6]
    rf = np.asarray(kd)[..., None] * P[:, :3] + spec[:, None] * Wt
    return np.where(((ci > 1e-6) & (cr > 1e-6))[:, None], rf, 0.0)


def _pixels(model, n, seed):
    """Per-pixel parameters inside the bounds (glossy enough to matter) and tilted unit normals,
    about a tenth of them turned away from the light or the viewer."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in model.bounds])
    hi = np.array([b[1] for b in model.bounds])
    hi = np.minimum(hi, np.where(np.isin(model.parameters, ("alpha", "n")), 300.0, hi))
    lo = np.where(np.isin(model.parameters, ("m", "m2")), 0.05, lo)
    P = lo + (hi - lo) * rng.random((n, model.n_parameters))
    N = rng.normal(0.0, 0.8, (n, 3))
    N[:, 2] = 1.0
    return P, N / np.linalg.norm(N, axis=1, keepdims=True)


@pytest.mark.parametrize("name", list(MODELS))
def test_blocked_evaluation_matches_plain_formula(name):
    """Per-pixel parameters and normals over several blocks (not a multiple of the block size)."""
    from appear_cli.brdf import models

    model = get_model(name)
    n = 2 * models._BLOCK + 123
    P, N = _pixels(model, n, 11)
    L, V = vectors_3d(55.0, 180.0, 40.0, 30.0)
    rf = model.evaluate(P, L, V, N, W)
    with np.errstate(all="ignore"):
        ref = _plain_rf(name, P, L, V, N, W)
    shadowed = ~((N @ L > 1e-6) & (N @ V > 1e-6))
    assert 0.03 < shadowed.mean() < 0.3
    assert np.all(rf[shadowed] == 0.0) and np.all(rf[~shadowed, 1] > 0.0)
    np.testing.assert_allclose(rf, ref, rtol=1e-10, atol=1e-300)


@pytest.mark.parametrize("name", list(MODELS))
def test_blocked_and_broadcast_paths_agree_bitwise(name):
    """The flat blocks (single L, V as scalars, per-pixel N) give exactly what the general
    broadcasting path gives ((1, 3) vectors), image-shaped inputs the same as flat ones."""
    model = get_model(name)
    P, N = _pixels(model, 20000, 12)
    L, V = vectors_3d(50.0, 180.0, 10.0, 0.0)
    flat = model.evaluate(P, L, V, N, W)
    general = model.evaluate(P, L[None], V[None], N, W[None])
    np.testing.assert_array_equal(flat, general)
    img = model.evaluate(P.reshape(100, 200, -1), L, V, N.reshape(100, 200, 3), W)
    np.testing.assert_array_equal(img.reshape(-1, 3), flat)
    # a crop of the image (not contiguous: blocked along its rows, no copy of the whole input)
    crop = model.evaluate(P.reshape(100, 200, -1)[:, 50:150], L, V, N.reshape(100, 200, 3)[:, 50:150], W)
    np.testing.assert_array_equal(crop, img[:, 50:150])
    # one parameter set at a time over the same normals: the same values
    one = np.stack([model.evaluate(P[k], L, V, N[k], W) for k in range(0, 20000, 997)])
    np.testing.assert_allclose(one, flat[::997], rtol=1e-13, atol=1e-300)


@pytest.mark.parametrize("name", list(MODELS))
def test_default_normal_is_plus_z(name):
    model = get_model(name)
    P, _ = _pixels(model, 3000, 13)
    L, V = vectors_3d(np.linspace(0, 85, 3000), 180.0, np.linspace(-80, 80, 3000) % 90, 25.0)
    z = np.array([0.0, 0.0, 1.0])
    np.testing.assert_array_equal(model.evaluate(P, L, V, None, W), model.evaluate(P, L, V, z, W))
    np.testing.assert_array_equal(model.evaluate(P, L[7], V[7], None, W), model.evaluate(P, L[7], V[7], z, W))


def test_every_model_carries_its_example_specular_parameters():
    """A new model is one registry entry: the synthetic data read its substrate from the model."""
    from appear_cli.brdf.models import MODELS
    from appear_cli.brdf.synthetic import primary_specular

    for name, m in MODELS.items():
        assert len(m.example_specular) == m.n_parameters - 3, name
        lo = np.array([b[0] for b in m.bounds[3:]])
        hi = np.array([b[1] for b in m.bounds[3:]])
        spec = primary_specular(name)
        assert spec.shape == (8, m.n_parameters - 3)
        assert np.all(spec >= lo) and np.all(spec <= hi), name


def test_cli_model_choices_are_the_registry():
    """The click choices of the BRDF commands are read from MODELS, not copied."""
    from appear_cli.brdf.models import MODELS
    from appear_cli.cli import main

    for cmd in ("synth-gonio", "fit-brdf"):
        opt = next(p for p in main.commands[cmd].params if p.name == "model")
        assert tuple(opt.type.choices) == tuple(MODELS)
