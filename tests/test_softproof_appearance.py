"""The appearance TIFF (seed 3.1.4 file format): round trip, description, validation."""

import json

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.io.appearance import (appearance_metadata, open_appearance, parse_metadata,
                                      write_appearance, AppearanceWriter)

PARAMS = ("Rd_X", "Rd_Y", "Rd_Z", "ks", "m")


def _meta():
    return appearance_metadata("ward", PARAMS, (0.9642, 1.0, 0.8249), "D50")


def test_round_trip_in_blocks(tmp_path):
    rng = np.random.default_rng(0)
    p = rng.random((37, 11, 5)).astype(np.float32)
    n = rng.normal(size=(37, 11, 3))
    n = (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)
    path = tmp_path / "a.tif"
    with AppearanceWriter(path, 11, 37, _meta()) as w:
        for y in range(0, 37, 10):
            w.write(p[y:y + 10], n[y:y + 10])
    with open_appearance(path) as r:
        assert r.info.model == "ward"
        assert r.info.channels == PARAMS + ("N_x", "N_y", "N_z")
        assert r.info.white == (0.9642, 1.0, 0.8249)
        got_p, got_n = r.read()
        blocks = list(r.blocks(rows=8))
    np.testing.assert_array_equal(got_p, p)
    np.testing.assert_array_equal(got_n, n)
    np.testing.assert_array_equal(np.concatenate([b[1] for b in blocks]), p)
    # the description is plain JSON in the TIFF, readable by any TIFF tool
    import tifffile
    with tifffile.TiffFile(path) as t:
        desc = json.loads(t.pages[0].description)
        assert t.pages[0].dtype == np.float32 and t.pages[0].shape == (37, 11, 8)
    assert desc["format"] == "appear-appearance" and desc["channels"][-3:] == ["N_x", "N_y", "N_z"]


def test_deterministic_bytes(tmp_path):
    p = np.full((4, 4, 5), 0.25, np.float32)
    n = np.zeros((4, 4, 3), np.float32)
    n[..., 2] = 1
    write_appearance(tmp_path / "1.tif", p, n, _meta())
    write_appearance(tmp_path / "2.tif", p, n, _meta())
    assert (tmp_path / "1.tif").read_bytes() == (tmp_path / "2.tif").read_bytes()


def test_refuses_other_tiffs(tmp_path):
    from appear_cli.io.tiff import write_tiff
    write_tiff(tmp_path / "x.tif", np.zeros((2, 2, 8), np.float32))
    with pytest.raises(AppearError, match="not an appearance image"):
        open_appearance(tmp_path / "x.tif")
    meta = _meta()
    write_tiff(tmp_path / "y.tif", np.zeros((2, 2, 7), np.float32), metadata=meta)
    with pytest.raises(AppearError, match="7 samples per pixel"):
        open_appearance(tmp_path / "y.tif")
    write_tiff(tmp_path / "z.tif", np.zeros((2, 2, 8), np.uint16), metadata=meta)
    with pytest.raises(AppearError, match="float32"):
        open_appearance(tmp_path / "z.tif")


@pytest.mark.parametrize("change,match", [
    ({"version": 2}, "version"), ({"channels": ["a", "b", "c", "d"]}, "N_x"),
    ({"white": [1, 2]}, "white"), ({"model": None}, "model")])
def test_metadata_validation(change, match):
    meta = dict(_meta(), **change)
    with pytest.raises(AppearError, match=match):
        parse_metadata(meta, "f.tif")
