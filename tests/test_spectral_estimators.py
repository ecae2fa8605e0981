"""Estimators: exactness, Fairman-Brill PCA, weighted -> unweighted, batched == per-sample, model files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from appear_cli.colorimetry import Grid, delta_e_xyz, weighting_matrix, xyz_to_lab
from appear_cli.errors import AppearError
from appear_cli.spectral import ESTIMATORS, METHOD_ORDER, demo_training_set, fit_estimator, load_estimator
from appear_cli.spectral.base import pca_affine, pca_basis
from appear_cli.spectral.burns import smoothest_reflectance
from appear_cli.spectral.estimators import TERMS, polynomial_terms
from appear_cli.spectral.weighted import colorimetric_weights, wpca_solve, wpi_solve

GRID = Grid(380, 730, 10)
LINEAR_LS = ["pi", "wiener", "pca", "wpca", "wpi", "poly2", "poly3"]


@pytest.fixture(scope="module")
def ces():
    return demo_training_set(GRID)


@pytest.fixture(scope="module")
def test_xyz():
    """XYZ of smooth random reflectances (independent of the training set), D50 / 2 deg, Y = 100."""
    rng = np.random.default_rng(7)
    wl = GRID.wavelengths
    R = np.clip(0.5 + sum(rng.normal(0, 0.15, (60, 1)) * np.cos(k * np.pi * (wl - 380) / 350) for k in range(4)),
                0.02, 0.95)
    return R @ weighting_matrix(GRID, "D50", "2")


def test_registry_has_every_method():
    assert list(ESTIMATORS) == list(METHOD_ORDER) == ["pi", "wiener", "pca", "wpca", "wpi", "poly2", "poly3",
                                                      "waypoint", "burns"]


@pytest.mark.parametrize("method", LINEAR_LS + ["waypoint", "burns"])
@pytest.mark.parametrize("illuminant", ["D50", "A"])
def test_source_xyz_reproduced_exactly(ces, test_xyz, method, illuminant):
    W = weighting_matrix(GRID, illuminant, "2")
    xyz = test_xyz / weighting_matrix(GRID, "D50", "2").sum(0) * W.sum(0)  # same relative colours
    est = fit_estimator(method, ces, illuminant=illuminant)
    R = est.predict(xyz)
    de = delta_e_xyz(R @ W, xyz, W.sum(0), "de00")
    assert de.max() < 1e-6, (method, de.max())


def test_polynomial_terms_follow_table_2_1():
    t = np.array([2.0, 3.0, 5.0])
    X, Y, Z = t
    expect3 = [1, X, Y, Z, X * Y, X * Z, Y * Z, X * X, Y * Y, Z * Z, X * Y * Y, X * Z * Z, X * X * Y, X * X * Z,
               Y * Y * Z, Y * Z * Z, X * Y * Z, X ** 3, Y ** 3, Z ** 3]
    assert np.allclose(polynomial_terms(t, 3), expect3)
    assert np.allclose(polynomial_terms(t, 2), expect3[:10])
    assert len(TERMS[2]) == 10 and len(TERMS[3]) == 20


def test_pca_fairman_brill_hand_example():
    """Four bands, a hand-made observer A, and a training set with known mean and basis.

    Spectra V0 + V c lie in a 3-D affine space; PCA recovers it, and eq. 2.8 gives back
    C = (A^T V)^-1 (T - A^T V0) exactly, so any spectrum of that space is recovered.
    """
    V0 = np.array([0.4, 0.5, 0.45, 0.3])
    Vtrue = np.linalg.qr(np.array([[1, 0, 0], [1, 1, 0], [0, 1, 1], [0, 0, 1.0]]))[0]
    C = np.array([[0.1, 0, 0], [-0.1, 0, 0], [0, 0.05, 0], [0, -0.05, 0], [0, 0, 0.02], [0, 0, -0.02]])
    R = V0 + C @ Vtrue.T
    A = np.array([[0.2, 0.0, 0.9], [0.5, 0.3, 0.4], [0.9, 0.8, 0.0], [0.4, 0.5, 0.0]])
    m0, V = pca_basis(R, 3)
    assert np.allclose(m0, V0)
    # the recovered directions span the true ones
    assert np.allclose(V @ (V.T @ Vtrue), Vtrue)
    B, b = pca_affine(m0, V, A)
    target = V0 + np.array([0.03, -0.01, 0.015]) @ Vtrue.T
    assert np.allclose(B @ (A.T @ target) + b, target)
    # and by hand: eq. 2.8 then eq. 2.7
    Chand = np.linalg.inv(A.T @ V) @ (A.T @ target - A.T @ V0)
    assert np.allclose(V0 + V @ Chand, target)


def test_pi_and_wiener_agree_with_closed_forms(ces):
    R = ces.reflectance
    A = weighting_matrix(GRID, "D50", "2")
    T = R @ A
    M_pi = R.T @ T @ np.linalg.inv(T.T @ T)  # eq. 2.4 (n x 3)
    mu = R.T @ R / len(R)
    M_w = mu @ A @ np.linalg.inv(A.T @ mu @ A)  # eq. 2.5
    assert np.allclose(fit_estimator("pi", ces).export()["matrix"], M_pi)
    assert np.allclose(fit_estimator("wiener", ces).export()["matrix"], M_w)


def test_weighted_methods_reduce_to_unweighted(ces, test_xyz):
    R = ces.reflectance
    A = weighting_matrix(GRID, "D50", "2")
    T = R @ A
    ones = np.full((len(test_xyz), len(R)), 3.7)  # equal weights, any value
    pi = fit_estimator("pi", ces).predict(test_xyz)
    pca = fit_estimator("pca", ces).predict(test_xyz)
    assert np.allclose(wpi_solve(test_xyz, T, R, ones), pi, atol=1e-10)
    # the seed's r' = r W: weights all 1 give pca; a common scale c moves the mean to c V0
    assert np.allclose(wpca_solve(test_xyz, A, R, np.ones_like(ones)), pca, atol=1e-9)
    assert not np.allclose(wpca_solve(test_xyz, A, R, ones), pca, atol=1e-3)
    # weights=mean1: any equal weights give pca
    assert np.allclose(wpca_solve(test_xyz, A, R, ones, weights="mean1"), pca, atol=1e-9)


def test_wpi_batched_equals_eq_2_4_per_sample(ces, test_xyz):
    est = fit_estimator("wpi", ces)
    R, A = ces.reflectance, est.A
    T = R @ A
    lab_T = xyz_to_lab(T, A.sum(0))
    batched = est.predict(test_xyz[:5])
    for i in range(5):
        dE = np.linalg.norm(lab_T - xyz_to_lab(test_xyz[i], A.sum(0)), axis=1)
        Wd = np.diag(1.0 / (dE + 0.01))  # eq. 2.9
        Tp, rp = (T.T @ Wd), (R.T @ Wd)  # T' = T W, r' = r W (column convention)
        M = rp @ Tp.T @ np.linalg.inv(Tp @ Tp.T)  # eq. 2.4
        assert np.allclose(batched[i], M @ test_xyz[i], atol=1e-10)


@pytest.mark.parametrize("form", ["seed", "mean1"])
def test_wpca_batched_equals_per_sample(ces, test_xyz, form):
    est = fit_estimator("wpca", ces, **({} if form == "seed" else {"weights": form}))
    R, A = ces.reflectance, est.A
    lab_T = xyz_to_lab(R @ A, A.sum(0))
    batched = est.predict(test_xyz[:4])
    for i in range(4):
        w = 1.0 / (np.linalg.norm(lab_T - xyz_to_lab(test_xyz[i], A.sum(0)), axis=1) + 0.01)  # eq. 2.9
        if form == "mean1":
            w = w / w.mean()
        rw = (R.T @ np.diag(w)).T  # r' = r W (column convention), then eq. 2.6-2.8 on r'
        V0, V = pca_basis(rw, 3)
        B, b = pca_affine(V0, V, A)
        assert np.allclose(batched[i], B @ test_xyz[i] + b, atol=1e-9)


def test_wpca_weights_option_and_old_model_files(ces, test_xyz):
    seed = fit_estimator("wpca", ces)
    mean1 = fit_estimator("wpca", ces, weights="mean1")
    assert seed.to_model()["data"]["weights"] == "seed" and mean1.to_model()["data"]["weights"] == "mean1"
    a, b = seed.predict(test_xyz[:6]), mean1.predict(test_xyz[:6])
    assert np.abs(a - b).max() > 1e-3  # the two forms differ (the mean enters the estimate)
    assert np.allclose(load_estimator(seed.to_model()).predict(test_xyz[:6]), a, atol=1e-12)
    old = mean1.to_model()
    del old["data"]["weights"]
    old["options"] = {}  # a model file written before the option existed: fitted as mean1
    assert np.allclose(load_estimator(old).predict(test_xyz[:6]), b, atol=1e-12)
    with pytest.raises(AppearError, match="weights must be one of seed, mean1"):
        fit_estimator("wpca", ces, weights="mean2")


def test_colorimetric_weights_eq_2_9():
    lt = np.array([[50.0, 0, 0]])
    lr = np.array([[50.0, 0, 0], [53.0, 4.0, 0]])
    assert np.allclose(colorimetric_weights(lt, lr), [[1 / 0.01, 1 / 5.01]])


@pytest.mark.parametrize("method", METHOD_ORDER)
def test_model_file_round_trip(ces, test_xyz, method, tmp_path):
    est = fit_estimator(method, ces)
    model = json.loads(json.dumps(est.to_model()))
    assert model["format"] == "appear-spectral-model" and model["version"] == 1
    assert model["training"]["n"] == 99 and len(model["training"]["digest"]) == 64
    again = load_estimator(model)
    assert np.allclose(again.predict(test_xyz), est.predict(test_xyz), atol=1e-12)


@pytest.mark.parametrize("method", ["pi", "wiener", "pca", "poly2", "poly3"])
def test_export_reproduces_predict(ces, test_xyz, method):
    est = fit_estimator(method, ces)
    ex = est.export()
    x = ex["xyz_scale"] * (test_xyz / 100.0)
    if ex["kind"] == "affine":
        R = x @ np.asarray(ex["matrix"]).T + np.asarray(ex["offset"])
    else:
        assert ex["terms"] == TERMS[ex["order"]]
        R = polynomial_terms(x, ex["order"]) @ np.asarray(ex["matrix"]).T
    assert np.allclose(R, est.predict(test_xyz), atol=1e-10)


@pytest.mark.parametrize("method", ["wpi", "wpca", "burns", "waypoint"])
def test_function_kind_exports(ces, method):
    assert fit_estimator(method, ces).export()["kind"] == "function"


def test_burns_is_the_smoothest_solution(ces):
    """Compare Newton's LLSS/LHTSS with scipy's SLSQP on the same constrained problem."""
    from scipy.optimize import minimize

    A = weighting_matrix(GRID, "D50", "2") / 100.0
    t = ces.reflectance[10] @ A
    for variant, f in (("llss", np.exp), ("lhtss", lambda z: (np.tanh(z) + 1) / 2)):
        R, ok = smoothest_reflectance(t[None, :], A, variant)
        assert ok.all()
        z_newton = np.log(R[0]) if variant == "llss" else np.arctanh(2 * R[0] - 1)
        res = minimize(lambda z: np.sum(np.diff(z) ** 2), np.zeros(GRID.n), method="SLSQP",
                       constraints={"type": "eq", "fun": lambda z: f(z) @ A - t}, options={"ftol": 1e-14, "maxiter": 500})
        assert res.success
        assert np.sum(np.diff(z_newton) ** 2) <= res.fun + 1e-8
        assert np.allclose(R[0], f(res.x), atol=2e-3)


def test_burns_white_falls_back_to_llss():
    from appear_cli.spectral.burns import Burns

    est = Burns(GRID, "D50", "2").fit(np.full((2, GRID.n), 0.5))
    R = est.predict(est.white[None, :])
    assert np.allclose(R, 1.0, atol=1e-9)
    assert est.last_report["llss_fallback"] == 1


def test_waypoint_uses_hue_planes(ces, test_xyz):
    est = fit_estimator("waypoint", ces, planes=12)
    assert 2 <= est.hue.size <= 12 and np.all(np.diff(est.hue) >= 0)
    assert np.allclose(est.rho.min(axis=1), 0) and np.allclose(est.rho.max(axis=1), 1)
    # a non-selective (grey) XYZ is reproduced by the non-selective reflectance alone
    grey = est.predict(0.4 * est.white[None, :])
    assert np.allclose(grey, 0.4, atol=1e-9)


def test_bad_options_and_models():
    with pytest.raises(AppearError, match="unknown option"):
        fit_estimator("pi", np.full((5, GRID.n), 0.5), GRID, bogus=1)
    with pytest.raises(AppearError, match="unknown spectral estimation method"):
        fit_estimator("nope", np.full((5, GRID.n), 0.5), GRID)
    with pytest.raises(AppearError, match="format"):
        load_estimator({"format": "x"})
    model = fit_estimator("pi", np.random.default_rng(0).uniform(0, 1, (9, GRID.n)), GRID).to_model()
    model["data"]["matrix"] = model["data"]["matrix"][:-1]
    with pytest.raises(AppearError, match="shape"):
        load_estimator(model)


def test_predict_keeps_leading_shape(ces, test_xyz):
    est = fit_estimator("poly3", ces)
    img = test_xyz[:12].reshape(3, 4, 3)
    assert est.predict(img).shape == (3, 4, GRID.n)
    assert np.allclose(est.predict(img).reshape(12, -1), est.predict(test_xyz[:12]))


def test_spd_file_illuminant_travels_in_the_model(ces, test_xyz, tmp_path):
    from appear_cli.colorimetry import get_illuminant

    d65 = get_illuminant("D65")
    spd = tmp_path / "my_light.csv"
    spd.write_text("nm,value\n" + "\n".join(f"{360 + i},{v:.6f}" for i, v in enumerate(d65.values)) + "\n")
    est = fit_estimator("poly3", ces, illuminant=str(spd))
    model = json.loads(json.dumps(est.to_model()))
    spd.unlink()  # the model must not need the file any more
    again = load_estimator(model)
    assert np.allclose(again.A, weighting_matrix(GRID, "D65", "2"), atol=1e-5)
    assert np.allclose(again.predict(test_xyz), est.predict(test_xyz))


def test_burns_outside_the_spectral_locus_is_nan_and_counted(ces):
    est = fit_estimator("burns", ces)
    R = est.predict(np.array([[-1.0, 2.0, 3.0], [30.0, 30.0, 30.0]]))
    assert np.isnan(R[0]).all() and np.isfinite(R[1]).all()
    assert est.last_report["not_converged"] == 1


@pytest.mark.parametrize("method", ["pi", "wiener", "pca", "poly2", "poly3"])
def test_degenerate_training_sets_are_user_errors(method):
    flat = np.full((25, GRID.n), 0.5)  # one colour repeated: rank 1
    with pytest.raises(AppearError, match="degenerate|at least"):
        fit_estimator(method, flat, GRID)


def test_weighted_e_must_be_positive(ces):
    with pytest.raises(AppearError, match="positive"):
        fit_estimator("wpi", ces, e=0)
