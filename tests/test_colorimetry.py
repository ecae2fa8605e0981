"""Colorimetry against colour-science's own ASTM E308 integration and CIELAB."""

import numpy as np
import pytest

import colour

from appear_cli.colorimetry import (Grid, delta_e, get_illuminant, reflectance_to_xyz, weighting_matrix,
                                    white_xyz, xyz_to_lab)
from appear_cli.errors import AppearError


def _reference_xyz(R, grid, illuminant, observer):
    cmfs = colour.MSDS_CMFS[{"2": "CIE 1931 2 Degree Standard Observer",
                             "10": "CIE 1964 10 Degree Standard Observer"}[observer]]
    sd = colour.SpectralDistribution(R, grid.wavelengths)
    return colour.sd_to_XYZ(sd, cmfs, colour.SDS_ILLUMINANTS[illuminant], method="ASTM E308")


@pytest.mark.parametrize("grid", ["380:730:10", "400:700:10", "380:780:5", "360:780:20"])
@pytest.mark.parametrize("illuminant,observer", [("D50", "2"), ("D65", "10"), ("A", "2"), ("FL11", "2"),
                                                 ("LED-V1", "10")])
def test_weights_match_colour_astm_e308(grid, illuminant, observer):
    g = Grid.parse(grid)
    rng = np.random.default_rng(1)
    R = rng.uniform(0.02, 0.98, size=(4, g.n))
    ours = reflectance_to_xyz(R, g, illuminant, observer)
    ref = np.array([_reference_xyz(r, g, illuminant, observer) for r in R])
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-9)


def test_white_is_y100_and_lab_of_white_is_100():
    W = weighting_matrix(Grid(380, 730, 10), "D50", "2")
    np.testing.assert_allclose(W.sum(0)[1], 100.0, atol=1e-9)
    lab = xyz_to_lab(white_xyz("D50"), white_xyz("D50"))
    np.testing.assert_allclose(lab, [100, 0, 0], atol=1e-9)


def test_f11_alias_and_unknown_illuminant():
    assert np.array_equal(get_illuminant("F11").values, get_illuminant("FL11").values)
    with pytest.raises(AppearError, match="unknown illuminant"):
        get_illuminant("D42")


def test_delta_e_matches_colour():
    a, b = np.array([50.0, 10, -20]), np.array([52.0, 8, -18])
    assert delta_e(a, b, "de00") == pytest.approx(colour.delta_E(a, b, method="CIE 2000"))
    assert delta_e(a, b, "deab") == pytest.approx(np.sqrt(4 + 4 + 4))


def test_grid_parse_errors():
    with pytest.raises(AppearError):
        Grid.parse("380-730")
    with pytest.raises(AppearError):
        Grid.parse("380:735:10")
    assert Grid.parse("380:730:10").n == 36


def test_illuminant_path_that_is_a_directory(tmp_path):
    """A folder given as --illuminant was reported as an unknown illuminant name."""
    from click.testing import CliRunner

    from appear_cli.cli import main

    out = tmp_path / "m.json"
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "-m", "pi", "--illuminant", str(tmp_path), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: {tmp_path}: is a directory, not an illuminant SPD file" in r.output
    assert "Traceback" not in r.output and list(tmp_path.iterdir()) == []
    with pytest.raises(AppearError, match="illuminant SPD file not found"):
        get_illuminant(tmp_path / "missing.csv")


@pytest.mark.parametrize("white", [[0.9642, 1.0, 0.8249], [96.42, 100.0, 82.49], [0.95047, 1.0, 1.08883]])
def test_xyz_to_srgb_is_colour_sciences_conversion(white):
    """The preview's sRGB (one cached matrix, then the encoding) equals colour-science's
    per-pixel XYZ_to_sRGB with Bradford adaptation from ``white``, and counts clipped pixels."""
    import colour

    from appear_cli.colorimetry import xyz_to_srgb

    white = np.asarray(white)
    xyz = np.random.default_rng(5).uniform(-0.05, 1.3, (20000, 3)) * white
    ref = colour.XYZ_to_sRGB(xyz / white[1], illuminant=colour.XYZ_to_xy(white),
                             chromatic_adaptation_transform="Bradford")
    rgb, frac = xyz_to_srgb(xyz, white, clip=False)
    np.testing.assert_allclose(rgb, ref, rtol=0, atol=1e-12)
    assert frac == pytest.approx(((ref < 0) | (ref > 1)).any(-1).mean())
    clipped, _ = xyz_to_srgb(xyz, white)
    assert clipped.min() >= 0 and clipped.max() <= 1


def _srgb8_formula(linear):
    """The reference: colour-science's encoding, clipped, rounded to 8 bits (NaN -> 0)."""
    import colour

    with np.errstate(invalid="ignore"):
        return np.nan_to_num(np.rint(np.clip(colour.models.eotf_inverse_sRGB(linear), 0, 1) * 255)).astype(np.uint8)


def test_srgb8_table_gives_the_formulas_bytes():
    """encode_srgb8 (a table) = rint(clip(eotf_inverse_sRGB(v)) * 255) of colour-science, on
    random values, on every float within 300 of each of the 255 thresholds, and on the
    special values; the clipped fraction as the formula's (encoded value outside [0, 1])."""
    import colour

    from appear_cli.colorimetry import encode_srgb8, srgb8_table

    tab = srgb8_table()
    near = (tab.thresholds.view(np.int64)[:, None] + np.arange(-300, 301)[None, :]).view(np.float64)
    special = np.array([0.0, -0.0, 5e-324, -5e-324, 1e-300, 1.0, np.nextafter(1.0, 2), tab.top,
                        np.nextafter(tab.top, 2), 0.0031308, 0.04045, np.inf, -np.inf, np.nan, 2.0,
                        -1.0, 0.5 / 8192, 1 - 1 / 8192])
    rng = np.random.default_rng(17)
    for v in (near.ravel(), special, rng.uniform(-0.2, 1.3, 300000), rng.uniform(0, 0.004, 300000)):
        v = v[: len(v) // 3 * 3].reshape(-1, 3) if len(v) >= 3 else v
        enc = colour.models.eotf_inverse_sRGB(v)
        want_frac = ((enc < 0) | (enc > 1)).any(-1).mean()
        codes, frac = encode_srgb8(v.copy())
        assert codes.dtype == np.uint8
        np.testing.assert_array_equal(codes, _srgb8_formula(v))
        assert frac == want_frac
    # published 8-bit sRGB codes: 18 % grey is 118, half linear light 188, the toe's end 10
    np.testing.assert_array_equal(encode_srgb8(np.array([[0.18, 0.5, 0.0031308]]))[0], [[118, 188, 10]])


def test_srgb8_table_cells_hold_one_threshold_at_most():
    from appear_cli.colorimetry import SRGB8_CELLS, srgb8_table

    tab = srgb8_table()
    cells = np.floor(tab.thresholds * SRGB8_CELLS)
    assert len(np.unique(cells)) == 255 and np.all(np.diff(tab.thresholds) > 0)
    assert tab.base[0] == 0 and tab.base[-1] == 255


@pytest.mark.parametrize("grid", ["400:700:100", "400:700:50", "380:730:7"])
def test_intervals_without_astm_weights_are_refused(grid, tmp_path):
    """colour-science's E2022 table for these interval/range pairs has one row more than the
    grid's wavelengths: a clear error (exit 2, nothing written), never a traceback."""
    from click.testing import CliRunner

    from appear_cli.cli import main

    a, b, s = (int(v) for v in grid.split(":"))
    with pytest.raises(AppearError, match="no ASTM E2022/E308 weighting factors"):
        weighting_matrix(Grid(a, b, s), "D50", "2")
    out = tmp_path / "m.json"
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "--method", "pi", "--grid", grid, "-o", str(out)])
    assert r.exit_code == 2 and "Error: grid" in r.output and "Traceback" not in r.output
    assert not out.exists()


@pytest.mark.parametrize("step", [1, 2, 4, 5, 10, 20, 25])
def test_weighting_matrix_has_a_row_per_wavelength(step):
    W = weighting_matrix(Grid(400, 700, step), "D50", "2")
    assert W.shape == (Grid(400, 700, step).n, 3)
    # the weights of a perfect diffuser sum to the white (Y = 100)
    assert W.sum(axis=0)[1] == pytest.approx(100.0, rel=2e-3)
