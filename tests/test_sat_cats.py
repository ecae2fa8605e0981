"""CATs equal colour-science's (and the closed forms of eq. 2.10-2.15)."""

import numpy as np
import pytest

import colour

from appear_cli.colorimetry import white_xyz
from appear_cli.sat import cat16_two_step, cat_matrix, sensor_adjust

PAIRS = [("A", "D65"), ("F11", "D65"), ("D50", "LED-V1"), ("D65", "A")]
COLOUR_NAMES = {"bradford": "Bradford", "cat02": "CAT02", "cat16": "CAT16"}


def _xyz(n=25, seed=0):
    return np.random.default_rng(seed).uniform(2.0, 90.0, size=(n, 3))


@pytest.mark.parametrize("src,dst", PAIRS)
@pytest.mark.parametrize("method", ["bradford", "cat02", "cat16"])
def test_von_kries_cats_equal_colour_science(method, src, dst):
    xyz = _xyz()
    ws, wd = white_xyz(src), white_xyz(dst)
    ours = sensor_adjust(xyz, src, dst, method)
    ref = 100 * colour.chromatic_adaptation(xyz / 100, ws / 100, wd / 100, method="Von Kries",
                                            transform=COLOUR_NAMES[method])
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("src,dst", PAIRS)
def test_two_step_cat16_equals_colour_science(src, dst):
    xyz = _xyz()
    ws, wd = white_xyz(src), white_xyz(dst)
    ours = sensor_adjust(xyz, src, dst, "cat16-2step")
    ref = colour.adaptation.chromatic_adaptation_Zhai2018(xyz, ws, wd, D_b=1, D_d=1,
                                                          XYZ_wo=[100, 100, 100], transform="CAT16")
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-10)


def test_linear_bradford_is_the_closed_form_of_eq_2_10_2_11():
    M = np.array([[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]])
    ws, wd = white_xyz("A"), white_xyz("D65")
    expected = np.linalg.inv(M) @ np.diag((M @ wd) / (M @ ws)) @ M
    np.testing.assert_allclose(cat_matrix(ws, wd, "bradford"), expected, rtol=1e-9, atol=1e-12)


def test_cat16_matrix_of_eq_2_14_and_two_step_reduces_to_one_step_at_full_adaptation():
    M = np.array([[0.401288, 0.650173, -0.051461], [-0.250268, 1.204414, 0.045854],
                  [-0.002079, 0.048952, 0.953127]])
    ws, wd = white_xyz("F11"), white_xyz("D50")
    one = np.linalg.inv(M) @ np.diag((M @ wd) / (M @ ws)) @ M
    np.testing.assert_allclose(cat_matrix(ws, wd, "cat16"), one, rtol=1e-9, atol=1e-12)
    xyz = _xyz(5, 1)
    np.testing.assert_allclose(cat16_two_step(xyz, ws, wd), xyz @ one.T, rtol=1e-9)
    # with partial adaptation the two-step form is a different transform
    partial = cat16_two_step(xyz, ws, wd, degree_source=0.6, degree_destination=0.6)
    assert np.abs(partial - xyz @ one.T).max() > 0.1


@pytest.mark.parametrize("method", ["bradford", "cat02", "cat16", "cat16-2step", "burns-cat"])
def test_every_cat_maps_the_source_white_to_the_destination_white(method):
    out = sensor_adjust(white_xyz("A"), "A", "D65", method)
    np.testing.assert_allclose(out, white_xyz("D65"), rtol=1e-7)
