"""Height -> normals (GUIDE.md formula), streaming halo, normal-map encodings, units."""

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.softproof.normals import (decode_normal_map, encode_normal_map, height_scale, height_to_normals,
                                normals_from_blocks, parse_length, slope_angle)


@pytest.mark.parametrize("angle", [15.0, 30.0, 45.0, 60.0])
def test_ramp_along_x_has_its_slope_angle(angle):
    pitch, unit = 0.1, 0.01            # mm
    s = unit / pitch
    x = np.arange(40)
    # heights in stored units: rise tan(angle) * pitch per pixel
    h = np.tile(np.tan(np.radians(angle)) * pitch / unit * x, (7, 1))
    n = height_to_normals(h, s)
    expect = np.array([-np.sin(np.radians(angle)), 0.0, np.cos(np.radians(angle))])
    np.testing.assert_allclose(n, np.broadcast_to(expect, n.shape), atol=2e-7)
    np.testing.assert_allclose(slope_angle(n), angle, atol=1e-4)


def test_ramp_rising_down_the_rows_points_up_in_opengl():
    # heights grow with the row index, i.e. fall towards +y (up): normal leans to +y
    h = np.tile(np.arange(10.0)[:, None], (1, 5))
    n = height_to_normals(h, 1.0)
    np.testing.assert_allclose(n[..., 1], np.sqrt(0.5), atol=1e-7)
    np.testing.assert_allclose(n[..., 0], 0.0, atol=1e-7)


def test_edges_use_one_sided_differences():
    h = np.array([[0.0, 1.0, 4.0, 9.0]])          # x^2: one-sided at ends, central inside
    n = height_to_normals(h, 1.0)
    d = np.array([1.0, 2.0, 4.0, 5.0])
    np.testing.assert_allclose(n[0, :, 0], -d / np.sqrt(d * d + 1), rtol=1e-6)
    np.testing.assert_allclose(n[0, :, 1], 0.0)   # a single row: no y derivative


def test_flat_map_gives_plus_z():
    n = height_to_normals(np.full((5, 6), 3.5), 2.0)
    np.testing.assert_array_equal(n, np.broadcast_to(np.float32([0, 0, 1]), (5, 6, 3)))


@pytest.mark.parametrize("rows", [1, 2, 3, 7, 50])
def test_streamed_blocks_equal_whole_array(rows):
    rng = np.random.default_rng(4)
    h = rng.normal(size=(23, 17)).cumsum(0).cumsum(1)
    whole = height_to_normals(h, 0.3)
    blocks = ((y, h[y:y + rows]) for y in range(0, h.shape[0], rows))
    out = list(normals_from_blocks(blocks, 0.3))
    assert [y for y, _ in out] == list(range(0, 23, rows))
    np.testing.assert_array_equal(np.concatenate([b for _, b in out]), whole)


def test_nan_in_height_map_names_the_pixel():
    h = np.zeros((6, 5))
    h[4, 2] = np.nan
    with pytest.raises(AppearError, match="row 4, column 2"):
        height_to_normals(h, 1.0, where="h.tif")
    blocks = [(0, h[:3]), (3, h[3:])]
    with pytest.raises(AppearError, match="h.tif: .*row 4, column 2"):
        list(normals_from_blocks(blocks, 1.0, where="h.tif"))


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
@pytest.mark.parametrize("convention", ["opengl", "directx"])
def test_normal_map_round_trip(dtype, convention):
    rng = np.random.default_rng(1)
    v = rng.normal(size=(9, 8, 3))
    v[..., 2] = np.abs(v[..., 2]) + 0.5
    n = v / np.linalg.norm(v, axis=-1, keepdims=True)
    enc = encode_normal_map(n, dtype, convention)
    assert enc.dtype == dtype
    back = decode_normal_map(enc, convention)
    tol = {np.uint8: 1e-2, np.uint16: 5e-5, np.float32: 1e-6}[dtype]
    np.testing.assert_allclose(back, n, atol=tol)


def test_directx_flips_green():
    up = np.array([[[0.0, 0.6, 0.8]]])
    dx = encode_normal_map(up, np.float32, "directx")
    np.testing.assert_allclose(dx[0, 0], [0.0, -0.6, 0.8], atol=1e-7)
    np.testing.assert_allclose(decode_normal_map(dx, "directx")[0, 0], [0.0, 0.6, 0.8], atol=1e-7)
    # 8-bit: 128 is not exactly zero, 255 is +1
    assert encode_normal_map(np.array([0.0, 0.0, 1.0]), np.uint8).tolist() == [128, 128, 255]


def test_normal_map_bad_inputs():
    with pytest.raises(AppearError, match="three channels"):
        decode_normal_map(np.zeros((2, 2, 2), np.uint8))
    with pytest.raises(AppearError, match="into the surface"):
        decode_normal_map(np.float32([[[0, 0, -1]]]))
    with pytest.raises(AppearError, match="zero-length"):
        decode_normal_map(np.float32([[[0, 0, 0]]]))
    with pytest.raises(AppearError, match="convention"):
        decode_normal_map(np.float32([[[0, 0, 1]]]), "vulkan")


@pytest.mark.parametrize("text,mm", [("0.1mm", 0.1), ("100um", 0.1), ("100 µm", 0.1), ("1cm", 10.0),
                                     ("0.5in", 12.7), ("254dpi", 0.1), ("2e-3m", 2.0), (".5 MM", 0.5)])
def test_parse_length(text, mm):
    assert parse_length(text) == pytest.approx(mm)


@pytest.mark.parametrize("text", ["0.1", "mm", "1furlong", "-1mm", "0mm", "0dpi", ""])
def test_parse_length_refuses(text):
    with pytest.raises(AppearError):
        parse_length(text)


def test_height_scale():
    assert height_scale("0.1mm", "1mm") == pytest.approx(10.0)
    assert height_scale(0.05, 0.01) == pytest.approx(0.2)


def test_normalise_gives_unit_vectors_and_refuses_zero_length():
    from appear_cli.softproof import normals

    # a 3-4-12 vector has length 13 exactly; (1, 1, 1) has length sqrt(3)
    got = normals.normalise([[3.0, 4.0, 12.0], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(got, [[3 / 13, 4 / 13, 12 / 13], [3 ** -0.5] * 3], rtol=0, atol=1e-15)
    with pytest.raises(AppearError, match="n.tif: normal map has zero-length"):
        normals.normalise([[0.0, 0.0, 0.0]], where="n.tif")
    with pytest.raises(AppearError, match="non-finite"):
        normals.normalise([[np.nan, 0.0, 1.0]])
    # the earlier, American spelling is the same function (issue #17 item 7)
    assert normals.normalize is normals.normalise
