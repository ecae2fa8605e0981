"""TIFF headers: sizes capped before allocating (whole strips and tile rows, not only single
tiles), zero sizes named, every bit depth read as tifffile decodes it or refused by name."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
import tifffile

from appear_cli.errors import AppearError
from appear_cli.io import tiff
from tests.tiffbuild import build_tiff


def _write(tmp_path, data: bytes, name="h.tif"):
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("w, h, needle", [(0, 4, "zero width"), (4, 0, "zero height"),
                                          (0, 0, "zero width")])
def test_zero_sizes_are_named(tmp_path, w, h, needle):
    with pytest.raises(AppearError, match=f"h.tif: image has {needle}"):
        tiff.open_tiff(_write(tmp_path, build_tiff(w, h)))


@pytest.mark.parametrize("bps, fmt, needle", [
    (12, 1, "12-bit samples are not supported"), (7, 1, "7-bit samples are not supported"),
    (1, 1, "1-bit unsigned samples"), (4, 1, "4-bit"), (24, 1, "24-bit"),
    (16, 2, "16-bit signed samples"), (16, 3, "16-bit float samples"), (8, 2, "8-bit signed"),
])
def test_other_bit_depths_refused_by_name(tmp_path, bps, fmt, needle):
    path = _write(tmp_path, build_tiff(8, 4, bps=bps, sampleformat=fmt))
    with pytest.raises(AppearError, match=needle):
        with tiff.open_tiff(path) as r:
            r.read()


def test_uniform_12_bit_image_is_not_misread(tmp_path):
    # the file: a uniform 4095 image came back as 1.0 in its first rows, 0 after
    payload = bytes([0xFF]) * (16 * 12 * 12 // 8)
    path = _write(tmp_path, build_tiff(16, 12, bps=12, payload=payload))
    assert (tifffile.imread(path) == 4095).all()          # the file is what we think it is
    with pytest.raises(AppearError, match="12-bit"):
        tiff.open_tiff(path)


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32", "float64"])
@pytest.mark.parametrize("layout", [dict(), dict(rowsperstrip=3), dict(compression="zlib"),
                                    dict(tile=(16, 16)), dict(planarconfig="separate"),
                                    dict(byteorder=">")])
def test_supported_depths_read_as_tifffile_decodes_them(tmp_path, dtype, layout):
    rng = np.random.default_rng(7)
    a = rng.random((37, 29, 3))
    a = (a * np.iinfo(dtype).max).astype(dtype) if dtype.startswith("uint") else a.astype(dtype)
    path = tmp_path / "d.tif"
    kw = dict(layout)
    data = np.moveaxis(a, 2, 0) if kw.get("planarconfig") == "separate" else a
    if "planarconfig" not in kw:
        kw["planarconfig"] = "contig"
    tifffile.imwrite(path, data, photometric="rgb", **kw)
    want = tifffile.imread(path)
    if want.shape[0] == 3 and kw["planarconfig"] == "separate":
        want = np.moveaxis(want, 0, 2)
    with tiff.open_tiff(path) as r:
        assert r.dtype == np.dtype(dtype)
        assert np.array_equal(r.read(), want)
        assert np.array_equal(np.concatenate([b for _, b in r.blocks(rows=5)]), want)


def test_tile_rows_implying_gigabytes_refused_when_opened(tmp_path):
    # 3 KB on disk; one row of 256 x 256 tiles across 100,000 pixels x 16 float channels
    # would be 1.6 GB (the single tile, 4 MB, is under the tile cap)
    path = _write(tmp_path, build_tiff(100_000, 256, bps=32, spp=16, sampleformat=3,
                                       tile=(256, 256), payload=b""))
    assert path.stat().st_size < 10_000
    tracemalloc.start()
    with pytest.raises(AppearError, match=r"one row of tiles .* 1,638,400,000 bytes, above the cap"):
        tiff.open_tiff(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50 << 20


def test_one_strip_and_one_row_are_capped(tmp_path, monkeypatch):
    monkeypatch.setattr(tiff, "MAX_SEGMENT_BYTES", 1 << 40)      # only the row-block cap acts
    path = _write(tmp_path, build_tiff(50_000, 4096, bps=32, spp=4, sampleformat=3,
                                       payload=b"", rows_per_strip=4096))
    with pytest.raises(AppearError, match="one image row|one strip"):
        monkeypatch.setattr(tiff, "MAX_ROW_BLOCK_BYTES", 100_000)
        tiff.open_tiff(path)
    monkeypatch.setattr(tiff, "MAX_ROW_BLOCK_BYTES", 512 << 20)
    wide = _write(tmp_path, build_tiff(1 << 20, 1, bps=32, spp=256, sampleformat=3, payload=b""),
                  "wide.tif")
    with pytest.raises(AppearError, match=r"one image row \(1 x 1048576 pixels x 256 channels\)"):
        tiff.open_tiff(wide)
