"""``TiffReader.window``: the tile window a distributed task reads, against tifffile's own
whole-image read (tiled, striped, planar, compressed files, windows across tile edges)."""

import numpy as np
import pytest
import tifffile

from appear_cli.io.tiff import open_tiff

WINDOWS = [(0, 0, 1, 1), (0, 0, 70, 101), (13, 17, 61, 90), (31, 47, 33, 49), (0, 0, 0, 5),
           (40, 80, 70, 101), (69, 100, 70, 101)]


@pytest.mark.parametrize("layout", [
    dict(tile=(16, 32)), dict(tile=(16, 16), compression="zlib"),
    dict(rowsperstrip=7), dict(rowsperstrip=5, compression="zlib"),
    dict(tile=(32, 16), planarconfig="separate"), dict(rowsperstrip=9, planarconfig="separate"),
])
def test_window_equals_slice_of_the_whole_image(tmp_path, layout):
    rng = np.random.default_rng(3)
    image = rng.random((70, 101, 5)).astype(np.float32)
    path = tmp_path / "im.tif"
    data = np.moveaxis(image, -1, 0) if layout.get("planarconfig") == "separate" else image
    layout.setdefault("planarconfig", "contig")
    tifffile.imwrite(path, data, photometric="minisblack", **layout)
    whole = tifffile.imread(path)
    if layout.get("planarconfig") == "separate":
        whole = np.moveaxis(whole, 0, -1)
    assert np.array_equal(whole, image)
    with open_tiff(path) as r:
        for y0, x0, y1, x1 in WINDOWS:
            w = r.window(y0, y1, x0, x1)
            assert w.shape == (y1 - y0, x1 - x0, 5) and w.dtype == np.float32
            assert np.array_equal(w, image[y0:y1, x0:x1]), (y0, x0, y1, x1)


def test_window_outside_the_image_is_refused(tmp_path):
    path = tmp_path / "im.tif"
    tifffile.imwrite(path, np.zeros((8, 8), np.uint8))
    with open_tiff(path) as r:
        with pytest.raises(ValueError):
            r.window(0, 9, 0, 8)
        with pytest.raises(ValueError):
            r.window(4, 3, 0, 8)
