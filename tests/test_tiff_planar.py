"""Planar (PLANARCONFIG_SEPARATE) TIFF output: same pixels as contiguous output, streamed."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.io import tiff
from tests.conftest import ROOT, shared_path


def _image(h, w, c, dtype, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.random((h, w, c)) * 1.5 - 0.25
    if np.dtype(dtype).kind == "u":
        return (np.clip(x, 0, 1) * np.iinfo(dtype).max).round().astype(dtype)
    return x.astype(dtype)


def _write(path, a, block=11, **options):
    h, w, c = a.shape
    with tiff.TiffWriter(path, w, h, c, a.dtype, metadata={"format": "test", "c": c},
                         **options) as writer:
        for y0 in range(0, h, block):  # row blocks not aligned with strips or tiles
            writer.write(a[y0:y0 + block])


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
@pytest.mark.parametrize("channels", [2, 3, 5, 36])
@pytest.mark.parametrize("options", [dict(), dict(rows_per_strip=4), dict(tile=(16, 32))],
                         ids=["strips", "rows4", "tiles"])
def test_planar_round_trips_against_contiguous(tmp_path, dtype, channels, options):
    a = _image(45, 37, channels, dtype, seed=channels)
    planar, contig = tmp_path / "p.tif", tmp_path / "c.tif"
    _write(planar, a, planar=True, **options)
    _write(contig, a, **options)
    with tiff.open_tiff(planar) as p, tiff.open_tiff(contig) as c:
        assert p.planar and not c.planar
        assert (p.height, p.width, p.channels, p.dtype) == (c.height, c.width, c.channels,
                                                            c.dtype)
        assert p.metadata == c.metadata == {"format": "test", "c": channels}
        assert p.tiled == c.tiled == ("tile" in options)
        np.testing.assert_array_equal(p.read(), c.read())
    # tifffile, reading independently, sees the planes of the original array
    np.testing.assert_array_equal(tifffile.imread(planar), np.moveaxis(a, 2, 0))
    with tifffile.TiffFile(planar) as t:
        assert t.pages.first.planarconfig == tifffile.PLANARCONFIG.SEPARATE


def test_planar_output_is_byte_identical_to_tifffile_and_deterministic(tmp_path):
    a = _image(40, 33, 4, "uint16", seed=1)
    _write(tmp_path / "ours.tif", a, planar=True, rows_per_strip=6)
    _write(tmp_path / "again.tif", a, block=7, planar=True, rows_per_strip=6)
    tifffile.imwrite(tmp_path / "ref.tif", np.moveaxis(a, 2, 0), planarconfig="separate",
                     photometric="minisblack", rowsperstrip=6, metadata=None, software=False,
                     description='{"c": 4, "format": "test"}')
    ours = (tmp_path / "ours.tif").read_bytes()
    assert ours == (tmp_path / "again.tif").read_bytes()
    assert ours == (tmp_path / "ref.tif").read_bytes()


def test_one_channel_planar_is_plain(tmp_path):
    a = _image(10, 9, 1, "float32")
    _write(tmp_path / "p.tif", a, planar=True)
    with tiff.open_tiff(tmp_path / "p.tif") as r:
        np.testing.assert_array_equal(r.read(), a)


def test_planar_failures_leave_nothing(tmp_path):
    path = tmp_path / "x.tif"
    with pytest.raises(AppearError, match="only 5 of 10 rows"):
        with tiff.TiffWriter(path, 8, 10, 3, "uint8", planar=True) as w:
            w.write(np.zeros((5, 8, 3)))
    with pytest.raises(KeyError):
        with tiff.TiffWriter(path, 8, 10, 3, "uint8", planar=True, tile=(16, 16)) as w:
            w.write(np.zeros((5, 8, 3)))
            raise KeyError("boom")
    with pytest.raises(AppearError, match="planar TIFF output is written uncompressed"):
        tiff.TiffWriter(path, 32, 32, 3, "uint8", planar=True, tile=(16, 16),
                        compression="zlib")
    assert os.listdir(tmp_path) == []


def test_apply_planar_equals_contiguous(tmp_path):
    profile = shared_path("iccmax-conformance", "profiles", "Calc", "argbCalc.xml")
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, _image(23, 19, 3, "uint16", seed=5))
    runs = {}
    for name, extra in (("c", []), ("p", ["--planar"]), ("pt", ["--planar", "--tile", "16"])):
        out = tmp_path / f"{name}.tif"
        r = CliRunner().invoke(main, ["apply", str(profile), str(src), str(out), "--quiet",
                                      "--intent", "1", "--encoding", "16", *extra])
        assert r.exit_code == 0, r.output
        with tiff.open_tiff(out) as reader:
            runs[name] = (reader.planar, reader.metadata, reader.read())
    assert [runs[k][0] for k in ("c", "p", "pt")] == [False, True, True]
    for k in ("p", "pt"):
        assert runs[k][1] == runs["c"][1]
        np.testing.assert_array_equal(runs[k][2], runs["c"][2])
    out = tmp_path / "z.tif"
    r = CliRunner().invoke(main, ["apply", str(profile), str(src), str(out), "--planar",
                                  "--compress"])
    assert r.exit_code == 2 and "--planar" in r.output and not out.exists()


_PEAK = textwrap.dedent("""
    import sys
    import numpy as np
    from appear_cli.io import tiff
    h, w, c = int(sys.argv[2]), int(sys.argv[3]), 8
    rows = 16
    block = np.linspace(0, 1, rows * w * c, dtype=np.float32).reshape(rows, w, c)
    with tiff.TiffWriter(sys.argv[1], w, h, c, "float32", planar=True) as writer:
        for y0 in range(0, h, rows):
            writer.write(block[: min(rows, h - y0)])
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            print(int(line.split()[1]) // 1024)
""")


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="needs /proc")
def test_planar_writer_memory_does_not_grow_with_the_image(tmp_path):
    """Peak RSS of a process writing a 4 MB and a 64 MB planar image: the same to a few MB."""
    peaks = []
    for h in (128, 2048):
        proc = subprocess.run([sys.executable, "-c", _PEAK, str(tmp_path / f"{h}.tif"),
                               str(h), "1024"], capture_output=True, text=True, cwd=ROOT,
                              check=True)
        peaks.append(int(proc.stdout.split()[-1]))
        with tiff.open_tiff(tmp_path / f"{h}.tif") as r:
            assert r.planar and r.height == h
            last = r.rows(h - 1, h)
        np.testing.assert_array_equal(last[0], np.linspace(0, 1, 16 * 1024 * 8,
                                                           dtype=np.float32).reshape(
            16, 1024, 8)[(h - 1) % 16])
    assert peaks[1] - peaks[0] < 16, peaks  # the image grew by 60 MB
