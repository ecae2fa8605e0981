"""Each metric against a hand calculation or an independent computation."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.colorimetry import Grid, weighting_matrix
from appear_cli.errors import AppearError
from appear_cli.spectral import metrics as M

GRID = Grid(380, 730, 10)
WL = GRID.wavelengths


@pytest.fixture(scope="module")
def pair():
    ref = 0.3 + 0.2 * np.sin(WL / 40.0)[None, :] * np.array([[1.0], [0.5], [-0.8]])
    est = ref + 0.02 * np.cos(WL / 25.0)[None, :] * np.array([[1.0], [-1.0], [0.3]])
    return ref, est


def test_rmse_nrmsd_gfc_by_hand():
    r = np.array([[0.1, 0.2, 0.3, 0.4]])
    e = np.array([[0.1, 0.25, 0.3, 0.3]])
    rm = np.sqrt((0.05 ** 2 + 0.1 ** 2) / 4)
    assert M.rmse(r, e)[0] == pytest.approx(rm)
    assert M.nrmsd(r, e)[0] == pytest.approx(rm / 0.3)
    gfc = (0.01 + 0.05 + 0.09 + 0.12) / np.sqrt(0.3) / np.sqrt(0.01 + 0.0625 + 0.09 + 0.09)
    assert M.gfc(r, e)[0] == pytest.approx(gfc)


def test_si_by_hand():
    r = np.array([0.0, 0.1, 0.3, 0.3, 0.1])  # second differences 0.1, -0.2, -0.2
    assert M.si(r[None, :])[0] == pytest.approx(0.2)
    assert M.delta_si(r[None, :], np.zeros((1, 5)))[0] == pytest.approx(0.2)


def test_colour_differences_against_colour_science(pair):
    import colour

    ref, est = pair
    for ill in ("D50", "F11"):
        W = weighting_matrix(GRID, ill, "2")
        wp = colour.XYZ_to_xy(W.sum(0))
        lab_r = colour.XYZ_to_Lab(ref @ W / W.sum(0)[1], wp)
        lab_e = colour.XYZ_to_Lab(est @ W / W.sum(0)[1], wp)
        assert np.allclose(M.colour_difference(ref, est, GRID, ill, "2", "deab"), np.linalg.norm(lab_r - lab_e, axis=1))
        assert np.allclose(M.colour_difference(ref, est, GRID, ill, "2", "de00"),
                           colour.delta_E(lab_r, lab_e, method="CIE 2000"))


def test_delta_m_is_the_quadrature_sum(pair):
    ref, est = pair
    a = M.colour_difference(ref, est, GRID, "D50", "2", "deab")
    b = M.colour_difference(ref, est, GRID, "A", "2", "deab")
    assert np.allclose(M.delta_m(ref, est, GRID, "D50", "A"), np.hypot(a, b))


def test_de_ipt_against_colour_science(pair):
    import colour

    ref, est = pair
    W = weighting_matrix(GRID, "D65", "2")  # IPT's own white: CAT16 is then (nearly) the identity
    d = M.de_ipt(ref, est, GRID, "D65", "2")
    ipt = lambda R: colour.XYZ_to_IPT(R @ W / W.sum(0)[1])  # noqa: E731
    assert np.allclose(d, np.linalg.norm(ipt(ref) - ipt(est), axis=1), rtol=5e-3)


def test_cii_of_a_non_selective_grey_is_zero():
    grey = np.full((1, GRID.n), 0.4)
    for ill in ("A", "F11", "D65"):
        assert M.cii(grey, GRID, "D50", ill)[0] == pytest.approx(0.0, abs=1e-9)


def test_cii_against_colour_science_cat16(pair):
    import colour

    ref, _ = pair
    Ws, Wt = weighting_matrix(GRID, "D50", "2"), weighting_matrix(GRID, "A", "2")
    cc = colour.chromatic_adaptation(ref @ Ws, Ws.sum(0), Wt.sum(0), method="Von Kries", transform="CAT16")
    wp = colour.XYZ_to_xy(Wt.sum(0))
    expect = colour.delta_E(colour.XYZ_to_Lab(cc / Wt.sum(0)[1], wp),
                            colour.XYZ_to_Lab(ref @ Wt / Wt.sum(0)[1], wp), method="CIE 2000")
    assert np.allclose(M.cii(ref, GRID, "D50", "A"), expect)


def test_sci_weights_by_finite_differences(pair):
    import colour

    ref, _ = pair
    W = weighting_matrix(GRID, "D50", "2")
    wp = colour.XYZ_to_xy(W.sum(0))
    lab = lambda R: colour.XYZ_to_Lab(R @ W / W.sum(0)[1], wp)  # noqa: E731
    w = M.sci_weights(ref, GRID, "D50", "2")
    h = 1e-6
    for s in range(ref.shape[0]):
        fd = np.empty(GRID.n)
        for k in range(GRID.n):
            up, dn = ref[s].copy(), ref[s].copy()
            up[k] += h
            dn[k] -= h
            fd[k] = np.linalg.norm((lab(up) - lab(dn)) / (2 * h))
        assert np.allclose(w[s], fd, rtol=1e-5, atol=1e-8)


def test_sci_sum(pair):
    ref, est = pair
    w = M.sci_weights(ref, GRID)
    assert np.allclose(M.sci(ref, est, GRID), (w * np.abs(ref - est)).sum(1))


def test_ci_on_a_constructed_pair():
    """Two greys, 0.40 and 0.41: every CI component by hand.

    RMSE = 0.01; both are flat, so dSI = 0 and both are colour constant (dCII = 0); under any
    illuminant a grey has a* = b* = 0 and L* = 116 R^(1/3) - 16, so each dM = sqrt(2) dL*.
    """
    ref = np.full((1, GRID.n), 0.4)
    est = ref + 0.01
    total, parts = M.ci(ref, est, GRID, parts=True)
    assert parts["rmse"][0] == pytest.approx(0.01)
    assert parts["delta_si"][0] == pytest.approx(0.0, abs=1e-12)
    # both are greys: colour inconstancy zero for both
    assert parts["delta_cii_D65"][0] == pytest.approx(0.0, abs=1e-9)
    dL = 116 * (0.41 ** (1 / 3) - 0.40 ** (1 / 3))
    hand = 10 * 0.01 + 4 * np.sqrt(2) * dL
    assert total[0] == pytest.approx(hand)
    # adjustable weights: drop everything but RMSE
    only = M.ci(ref, est, GRID, weights={"delta_m": {}, "delta_cii": {}, "delta_si": 0, "rmse": 1})
    assert only[0] == pytest.approx(0.01)
    with pytest.raises(AppearError):
        M.ci(ref, est, GRID, weights={"bogus": 1})


def test_identical_spectra_score_zero(pair):
    ref, _ = pair
    out = M.all_metrics(ref, ref, GRID)
    for k, v in out.items():
        if k == "gfc":
            assert np.allclose(v, 1)
        elif not k.startswith(("si_", "cii_")):
            assert np.allclose(v, 0, atol=1e-9), k


def _lab_by_hand(xyz, white):
    """CIE 1976 L*a*b* written out (CIE 15), independent of colorimetry.xyz_to_lab."""
    t = xyz / white
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])], axis=1)


def test_delta_r_by_hand():
    r = np.array([[0.1, 0.2, 0.3, 0.4]])
    e = np.array([[0.1, 0.25, 0.3, 0.3]])
    assert M.delta_r(r, e)[0] == pytest.approx((0.05 + 0.1) / 4)


def test_metamerism_index_by_hand(pair):
    """ISO 18314-4: the sample under the test illuminant corrected by std_r / spl_r (XYZ,
    multiplicative), then dE00 to the standard under the test illuminant."""
    import colour

    ref, est = pair
    Wr, Wt = weighting_matrix(GRID, "D50", "2"), weighting_matrix(GRID, "A", "2")
    corrected = (est @ Wt) * (ref @ Wr) / (est @ Wr)
    white = Wt.sum(0)
    hand = colour.delta_E(_lab_by_hand(ref @ Wt, white), _lab_by_hand(corrected, white), method="CIE 2000")
    mi = M.metamerism_index(ref, est, GRID, "D50", "A", "2")
    assert np.allclose(mi, hand, atol=1e-9)
    assert (mi > 0.01).all() and not np.allclose(mi, M.colour_difference(ref, est, GRID, "A", "2", "de00"))


def test_metamerism_index_scaling_reproduces_colour_science_example():
    """colour-science's documented XYZ_to_metamerism_index example (Y = 1 data, 10 degree A white,
    dE*ab, multiplicative: 3.7906989) through our Y = 100 wrapper."""
    import colour

    std_r, std_t = np.array([[7.6576, 10.7116, 5.0731]]), np.array([[8.96442, 10.1878, 1.6663]])
    spl_r, spl_t = np.array([[7.6933, 10.5616, 5.54474]]), np.array([[8.56438, 10.0324, 1.9315]])
    xy = colour.CCS_ILLUMINANTS["CIE 1964 10 Degree Standard Observer"]["A"]
    white = colour.xy_to_XYZ(xy) * 100
    mi = M._metamerism_index(std_r, spl_r, std_t, spl_t, white, "Multiplicative", "CIE 1976")
    assert mi[0] == pytest.approx(3.7906989, abs=1e-6)


def test_matched_pairs_metamerism_index_is_the_test_difference(pair):
    """A pair matching under the reference illuminant needs no correction: MI = dE00 under the test."""
    from appear_cli.spectral import demo_training_set, fit_estimator

    ref, _ = pair
    est = fit_estimator("pi", demo_training_set(GRID))
    matched = est.predict(ref @ weighting_matrix(GRID, "D50", "2"))
    assert np.allclose(M.metamerism_index(ref, matched, GRID, "D50", "F11"),
                       M.colour_difference(ref, matched, GRID, "F11", "2", "de00"), atol=1e-9)


def test_deviate_observer_table_and_weights():
    """CIE 80's deviations (spot values of the published table); the deviate observer's weights
    reproduce colour-science's ASTM E308 integration with the 10 degree functions plus the
    deviations as the CMFs."""
    import colour

    from appear_cli.colorimetry import DEVIATE_OBSERVER
    from appear_cli.spectral.deviate import deviation_functions

    wl, dev = deviation_functions()
    assert wl[0] == 380 and wl[-1] == 780 and len(wl) == 81
    assert dev[wl == 420][0].tolist() == [-0.0276, -0.0021, -0.1140]
    assert dev[wl == 590][0].tolist() == [-0.0656, -0.0196, -0.0009]
    assert (dev[wl >= 720] == 0).all()
    cmfs10 = colour.MSDS_CMFS["CIE 1964 10 Degree Standard Observer"]
    wl1 = np.arange(360, 781)
    base = np.stack([np.interp(wl1, cmfs10.wavelengths, cmfs10.values[:, i]) for i in range(3)], axis=1)
    deviate = base + np.stack([np.interp(wl1, wl, dev[:, i], 0, 0) for i in range(3)], axis=1)
    cmfs = colour.MultiSpectralDistributions(deviate, wl1)
    ill = colour.SDS_ILLUMINANTS["D65"]
    W = weighting_matrix(GRID, "D65", DEVIATE_OBSERVER)
    r = 0.3 + 0.2 * np.sin(WL / 40.0)
    with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
        xyz = colour.sd_to_XYZ(colour.SpectralDistribution(r, WL), cmfs, ill, method="ASTM E308")
    assert np.allclose(r @ W, xyz, atol=2e-3)
    assert not np.allclose(W, weighting_matrix(GRID, "D65", "10"), atol=1e-3)


def test_observer_metamerism_index_by_hand(pair):
    """CIE 80: reference observer 10 degree, test the deviate observer, correction std_r / spl_r,
    CIELAB dE*ab under the deviate observer's white."""
    from appear_cli.colorimetry import DEVIATE_OBSERVER

    ref, est = pair
    Wr, Wt = weighting_matrix(GRID, "D50", "10"), weighting_matrix(GRID, "D50", DEVIATE_OBSERVER)
    corrected = (est @ Wt) * (ref @ Wr) / (est @ Wr)
    white = Wt.sum(0)
    hand = np.linalg.norm(_lab_by_hand(ref @ Wt, white) - _lab_by_hand(corrected, white), axis=1)
    got = M.observer_metamerism_index(ref, est, GRID, "D50")
    assert np.allclose(got, hand, atol=1e-9) and (got > 1e-4).all()
    assert np.allclose(M.all_metrics(ref, est, GRID)["mi_obs"], got)
