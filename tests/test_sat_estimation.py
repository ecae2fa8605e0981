"""Spectral estimation as a SAT, Burns' estimate and Burns' CAT."""

import numpy as np
import pytest

from appear_cli.colorimetry import DEFAULT_GRID, delta_e_xyz, reflectance_to_xyz, weighting_matrix, white_xyz
from appear_cli.errors import AppearError
from appear_cli.sat import make_sat, sensor_adjust, white_viewing
from appear_cli.sat.burns import burns_cat, reconstruct_spd
from tests.conftest import shared_path
from tests.test_sat_helpers import linear_model_set


@pytest.mark.parametrize("method", ["se-pi", "se-wiener", "se-pca", "se-poly2", "se-poly3", "se-wpi"])
@pytest.mark.parametrize("src,dst", [("A", "D65"), ("F11", "LED-V1")])
def test_linear_estimators_are_exact_on_a_three_dimensional_linear_model(method, src, dst):
    R = linear_model_set()
    xyz_src = reflectance_to_xyz(R, DEFAULT_GRID, src)
    ref = reflectance_to_xyz(R, DEFAULT_GRID, dst)
    pred = sensor_adjust(xyz_src, src, dst, method, training=R)
    assert float(delta_e_xyz(pred, ref, white_xyz(dst)).max()) < 1e-6


def test_se_wpi_reproduces_its_own_training_samples_under_the_destination():
    sset = _munsell()
    R = sset.reflectance[::4]
    for src, dst in [("A", "D65"), ("F11", "D65"), ("D50", "LED-V1")]:
        pred = sensor_adjust(reflectance_to_xyz(R, sset.grid, src), src, dst, "se-wpi", training=R)
        de = delta_e_xyz(pred, reflectance_to_xyz(R, sset.grid, dst), white_xyz(dst))
        assert float(de.max()) < 0.05, (src, dst, float(de.max()))


def test_spectral_sats_need_spds_and_training():
    sat = make_sat("se-wpi")
    green = white_viewing("green", [75.3, 100, 51.8])
    assert "white point" in sat.unavailable(white_viewing("D65", [95, 100, 109]), green)
    with pytest.raises(AppearError, match="training"):
        sensor_adjust([[20, 20, 20]], "A", "D65", "se-wpi")
    with pytest.raises(AppearError, match="unknown spectral estimator"):
        make_sat("se-nope")


def test_burns_estimate_is_exact_for_smoothest_reflectances():
    # Reflectances that are themselves Burns' LHTSS solutions (data from known parameters):
    # re-estimating them from their source XYZ gives them back, so the destination XYZ is exact.
    from appear_cli.spectral.burns import smoothest_reflectance

    A_src = weighting_matrix(DEFAULT_GRID, "A") / 100
    xyz = linear_model_set(12, seed=5) @ A_src  # inside the object-colour solid
    R, ok = smoothest_reflectance(xyz, A_src, "lhtss")
    assert ok.all()
    pred = sensor_adjust(100 * xyz, "A", "D65", "burns")
    ref = reflectance_to_xyz(R, DEFAULT_GRID, "D65")
    assert float(delta_e_xyz(pred, ref, white_xyz("D65")).max()) < 1e-5


def test_burns_cat_reconstructs_whites_and_scales_luminance():
    ws = np.array([109.85, 100.0, 35.58])
    S = reconstruct_spd(ws, DEFAULT_GRID)
    assert S.min() > 0
    np.testing.assert_allclose(S @ weighting_matrix(DEFAULT_GRID, "E"), ws, rtol=1e-8)
    wd = white_xyz("D65")
    xyz = np.array([[30.0, 25.0, 8.0], [5.0, 6.0, 2.0], [60.0, 55.0, 20.0]])
    out = burns_cat(xyz, ws, wd, DEFAULT_GRID)
    # luminance scaling: relative luminance of the source is kept
    np.testing.assert_allclose(out[:, 1] / wd[1], xyz[:, 1] / ws[1], rtol=1e-9)
    np.testing.assert_allclose(burns_cat(ws, ws, wd, DEFAULT_GRID), wd, rtol=1e-7)
    # the identity when source and destination whites agree
    np.testing.assert_allclose(burns_cat(xyz, ws, ws, DEFAULT_GRID), xyz, rtol=1e-7)


def _munsell():
    from appear_cli.io.spectra import read_spectra

    return read_spectra(shared_path("data", "spectra", "munsell_uef_matt", "munsell_uef_matt_1269_380-780_5nm.csv"))
