"""Streaming TIFF reader and writer against images written independently by tifffile."""

from __future__ import annotations

import os

import numpy as np
import pytest
import tifffile

from appear_cli.errors import AppearError
from appear_cli.io import tiff


def _image(h, w, c, dtype, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.random((h, w, c))
    if np.dtype(dtype).kind == "u":
        return (x * np.iinfo(dtype).max).round().astype(dtype)
    return x.astype(dtype)


LAYOUTS = {
    "strips": dict(rowsperstrip=7),
    "one-strip": dict(),
    "strips-zlib": dict(rowsperstrip=5, compression="zlib"),
    "tiles": dict(tile=(16, 32)),
    "tiles-zlib": dict(tile=(32, 16), compression="zlib"),
}


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
@pytest.mark.parametrize("layout", sorted(LAYOUTS))
@pytest.mark.parametrize("channels,planar", [(1, False), (3, False), (3, True), (7, False),
                                             (7, True)])
def test_reader_matches_tifffile(tmp_path, dtype, layout, planar, channels):
    a = _image(53, 41, channels, dtype, seed=channels)
    path = tmp_path / "in.tif"
    kw = dict(LAYOUTS[layout], photometric="minisblack")
    if planar:
        tifffile.imwrite(path, np.moveaxis(a, 2, 0), planarconfig="separate", **kw)
    else:
        if channels > 1:
            tifffile.imwrite(path, a, planarconfig="contig", **kw)
        else:
            tifffile.imwrite(path, a[:, :, 0], **kw)
    with tiff.open_tiff(path) as r:
        assert (r.height, r.width, r.channels, r.dtype) == (53, 41, channels, np.dtype(dtype))
        assert r.planar == planar
        np.testing.assert_array_equal(r.read(), a)
        got = list(r.blocks(rows=10))
        assert [y for y, _ in got] == list(range(0, 53, got[0][1].shape[0]))
        np.testing.assert_array_equal(np.concatenate([b for _, b in got]), a)
        np.testing.assert_array_equal(r.rows(11, 29), a[11:29])


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
@pytest.mark.parametrize("options", [dict(), dict(rows_per_strip=3), dict(tile=(16, 16)),
                                     dict(tile=(16, 48), compression="zlib")])
@pytest.mark.parametrize("channels", [1, 4])
def test_writer_round_trip(tmp_path, dtype, options, channels):
    a = _image(45, 37, channels, dtype, seed=3)
    path = tmp_path / "out.tif"
    meta = {"format": "test", "channels": ["a", "b", "c", "d"][:channels]}
    with tiff.TiffWriter(path, 37, 45, channels, dtype, metadata=meta, **options) as w:
        for y0 in range(0, 45, 11):  # row blocks not aligned with strips or tiles
            w.write(a[y0:y0 + 11])
    np.testing.assert_array_equal(tifffile.imread(path).reshape(a.shape), a)
    with tiff.open_tiff(path) as r:
        assert r.metadata == meta
        assert r.tiled == ("tile" in options)


def test_writer_is_deterministic(tmp_path):
    a = _image(20, 30, 3, "float32")
    tiff.write_tiff(tmp_path / "a.tif", a, metadata={"k": [1, 2]})
    tiff.write_tiff(tmp_path / "b.tif", a, metadata={"k": [1, 2]})
    assert (tmp_path / "a.tif").read_bytes() == (tmp_path / "b.tif").read_bytes()


def test_incomplete_or_failed_write_leaves_nothing(tmp_path):
    path = tmp_path / "x.tif"
    with pytest.raises(AppearError, match="only 5 of 10 rows"):
        with tiff.TiffWriter(path, 8, 10, 2, "uint8") as w:
            w.write(np.zeros((5, 8, 2)))
    with pytest.raises(KeyError):
        with tiff.TiffWriter(path, 8, 10, 2, "uint8") as w:
            w.write(np.zeros((5, 8, 2)))
            raise KeyError("boom")
    assert os.listdir(tmp_path) == []


def test_writer_refuses_to_overwrite_input(tmp_path):
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 1), np.uint8))
    before = src.read_bytes()
    with pytest.raises(AppearError, match="overwrite an input"):
        tiff.write_tiff(src, np.ones((4, 4, 1), np.uint8), inputs=(src,))
    assert src.read_bytes() == before


def test_unit_float_scaling():
    np.testing.assert_allclose(tiff.to_unit_float(np.array([0, 51, 255], np.uint8)), [0, 0.2, 1])
    np.testing.assert_allclose(tiff.to_unit_float(np.array([0, 65535], np.uint16)), [0, 1])
    x = np.array([-0.5, 0.0, 0.5, 1.0, 2.0, np.nan])
    np.testing.assert_array_equal(tiff.from_unit_float(x, "uint8"), [0, 0, 128, 255, 255, 0])
    np.testing.assert_array_equal(tiff.from_unit_float(x, "uint16"), [0, 0, 32768, 65535, 65535, 0])
    assert tiff.from_unit_float(x, "float32").dtype == np.float32


def test_bad_files(tmp_path, monkeypatch):
    bad = tmp_path / "bad.tif"
    bad.write_bytes(b"not a tiff at all")
    with pytest.raises(AppearError, match="bad.tif"):
        tiff.open_tiff(bad)
    with pytest.raises(AppearError, match="not found"):
        tiff.open_tiff(tmp_path / "missing.tif")
    path = tmp_path / "i32.tif"
    tifffile.imwrite(path, np.zeros((4, 4), np.int32))
    with pytest.raises(AppearError, match="32-bit signed samples are not supported"):
        tiff.open_tiff(path)
    big = tmp_path / "big.tif"
    tifffile.imwrite(big, np.zeros((64, 64, 3), np.uint8))
    monkeypatch.setattr(tiff, "MAX_READ_BYTES", 1000)
    with tiff.open_tiff(big) as r, pytest.raises(AppearError, match="too large"):
        r.read()
    monkeypatch.setattr(tiff, "MAX_DIMENSION", 32)
    with pytest.raises(AppearError, match="exceeds the cap"):
        tiff.open_tiff(big)


def test_header_caps_checked_before_allocating(tmp_path, monkeypatch):
    """A tiled file whose tiles would decode above the segment cap is refused on open."""
    path = tmp_path / "t.tif"
    tifffile.imwrite(path, np.zeros((64, 64, 3), np.float32), tile=(32, 32), compression="zlib")
    monkeypatch.setattr(tiff, "MAX_SEGMENT_BYTES", 1024)
    with pytest.raises(AppearError, match="cap"):
        tiff.open_tiff(path)


@pytest.mark.parametrize("options", [dict(byteorder=">"), dict(byteorder=">", rowsperstrip=8),
                                     dict(compression="zlib", predictor=True, rowsperstrip=8),
                                     dict(compression="lzw", predictor=True, tile=(32, 32))])
def test_big_endian_and_predictors(tmp_path, options):
    a = _image(70, 50, 4, "uint16", seed=9)
    path = tmp_path / "x.tif"
    tifffile.imwrite(path, a, photometric="minisblack", planarconfig="contig", **options)
    with tiff.open_tiff(path) as r:
        np.testing.assert_array_equal(np.concatenate([b for _, b in r.blocks(rows=10)]), a)
