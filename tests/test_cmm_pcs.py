"""PCS encodings and steps against closed forms and colour-science."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from appear_cli.iccmax import pcs
from appear_cli.iccmax.profile import SpectralRange


def test_lab_xyz_match_colour_science_in_range():
    rng = np.random.default_rng(0)
    lab = np.column_stack([rng.uniform(5, 100, 500), rng.uniform(-80, 80, 500),
                           rng.uniform(-80, 80, 500)])
    white = pcs.D50
    xyz = pcs.lab_to_xyz(lab, white)
    ref = colour.Lab_to_XYZ(lab, colour.XYZ_to_xy(white)) * white[1]
    ok = (xyz > 0.0089 * white).all(axis=1)  # outside the linear toe both agree exactly
    np.testing.assert_allclose(xyz[ok], ref[ok], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(pcs.xyz_to_lab(xyz[ok], white), lab[ok], atol=1e-9)


def test_reference_lab_to_xyz_clips_below_the_toe():
    """icICubeth: f below 16/116 gives 0 (colour-science extrapolates linearly)."""
    xyz = pcs.lab_to_xyz(np.array([[-10.0, 0.0, 0.0]]), pcs.D50)
    np.testing.assert_array_equal(xyz, 0.0)


def test_internal_encodings():
    lab = np.array([[50.0, -20.0, 30.0]])
    internal = pcs.to_internal("Lab ", "icEncodeValue", lab)
    np.testing.assert_allclose(internal, [[0.5, 108 / 255, 158 / 255]], rtol=1e-7)
    np.testing.assert_allclose(pcs.from_internal("Lab ", "icEncodeValue", internal), lab,
                               atol=2e-5)
    xyz = np.array([[0.9642, 1.0, 0.8249]])
    np.testing.assert_allclose(pcs.to_internal("XYZ ", "icEncodeFloat", xyz),
                               xyz * 32768 / 65535, rtol=1e-7)
    # device values are clipped to [0, 1] on the way in, 8-bit divided by 255
    np.testing.assert_array_equal(pcs.to_internal("RGB ", "icEncodeFloat", [[-1, 0.5, 2]]),
                                  [[0, 0.5, 1]])
    np.testing.assert_allclose(pcs.to_internal("RGB ", "icEncode8Bit", [[0, 51, 255]]),
                               [[0, 0.2, 1]])
    np.testing.assert_array_equal(pcs.from_internal("RGB ", "icEncode8Bit", [[0.5, 1.2, -1]]),
                                  [[128, 255, 0]])


def test_range_map_is_linear_interpolation():
    src = SpectralRange(380, 730, 36)
    dst = SpectralRange(400, 700, 31)
    m = pcs.range_map(src, dst)
    spectrum = np.linspace(0, 1, 36) ** 2
    np.testing.assert_allclose(m @ spectrum, np.interp(dst.wavelengths, src.wavelengths,
                                                       spectrum), atol=1e-12)
    # beyond the source range: the end values (constant extrapolation)
    wide = pcs.range_map(dst, SpectralRange(380, 780, 81))
    out = wide @ np.linspace(0, 1, 31)
    assert out[0] == 0 and out[-1] == 1
    assert pcs.range_map(src, src) is None


def test_lab_round_trip_with_one_white_is_dropped():
    steps = pcs.Steps()
    steps.push(pcs.LabToXYZ((0.9642, 1.0, 0.8249)))
    steps.push(pcs.XYZToLab((0.9642, 1.0, 0.8249)))
    assert not steps.optimise()
    steps = pcs.Steps()
    steps.push(pcs.scale([2, 2, 2]))
    steps.push(pcs.scale([0.5, 0.5, 0.5]))
    assert not steps.optimise()


def test_observer_names_read_as_the_reference_reads_them():
    assert pcs.std_observer("CIE 1931 (two degree) standard observer") == "2"
    assert pcs.std_observer("CIE 1931 standard colorimetric observer") == "custom"
    assert pcs.std_illuminant("Illuminant D50") == pcs.std_illuminant("D50") == "D50"
    assert pcs.std_illuminant("Custom") == "custom"


@pytest.mark.parametrize("xyz", [[0.2, 0.3, 0.4], [1.5, 1.2, 0.1]])
def test_xyz_encoding_round_trip_is_float32_exact(xyz):
    x = np.array([xyz])
    back = pcs.xyz_from_internal(pcs.xyz_to_internal(x))
    np.testing.assert_allclose(back, x, rtol=2e-7)
