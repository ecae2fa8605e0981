"""Tables stream (issue #13): estimate-spectral and apply on a colour data file read, run
and write a block of rows at a time. The output is the same bytes whatever the block size
(checked against rows computed directly, one by one), and a multi-million-row table runs
in a subprocess whose peak memory does not grow with its length."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from appear_cli.io import cgats
from appear_cli.io.spectra import XyzStream, read_xyz
from appear_cli.spectral import jobs

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "fixtures" / "golden"


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "pi.json"
    jobs.fit_spectral("cie2017", "pi", path)
    return path


def _xyz_table(path, n, seed=3, names=True):
    rng = np.random.default_rng(seed)
    xyz = np.round(rng.uniform(1.0, 90.0, (n, 3)), 4)
    with open(path, "w") as fh:
        fh.write("SAMPLE_NAME,X,Y,Z\n" if names else "X,Y,Z\n")
        for i, (x, y, z) in enumerate(xyz):
            fh.write((f"s{i}," if names else "") + f"{x:.4f},{y:.4f},{z:.4f}\n")
    return xyz


@pytest.mark.parametrize("suffix", [".csv", ".txt"])
def test_estimate_in_blocks_equals_rows_computed_one_by_one(tmp_path, model, monkeypatch, suffix):
    xyz = _xyz_table(tmp_path / "x.csv", 100)
    monkeypatch.setattr(jobs, "TABLE_BLOCK", 7)            # 15 blocks, the last one short
    out = tmp_path / f"o{suffix}"
    rep = jobs.estimate_spectral(model, tmp_path / "x.csv", out, quiet=True)
    assert rep["samples"] == 100
    est = jobs.read_model(model)
    text = out.read_text()
    if suffix == ".csv":
        lines = text.splitlines()[1:]
    else:
        t = cgats.read_cgats(out)
        assert t.keyword("NUMBER_OF_SETS") == "100"
        lines = [",".join(r) for r in t.rows]
    assert len(lines) == 100
    for i in (0, 6, 7, 50, 99):                            # block edges and inside
        r = est.predict(xyz[i:i + 1])[0]                   # one row alone
        cells = [f"s{i}"] + [f"{v:.4f}" for v in xyz[i]] + [f"{v + 0.0:.8f}" for v in r]
        assert lines[i] == ",".join(cells)
    monkeypatch.setattr(jobs, "TABLE_BLOCK", 65536)        # one block: the same bytes
    jobs.estimate_spectral(model, tmp_path / "x.csv", tmp_path / f"w{suffix}", quiet=True)
    assert (tmp_path / f"w{suffix}").read_bytes() == out.read_bytes()


def test_xyz_stream_blocks_equal_the_whole_read(tmp_path):
    p = tmp_path / "x.txt"
    xyz = np.round(np.random.default_rng(4).uniform(0.01, 0.9, (50, 3)), 5)
    cgats.write_cgats(p, ["SAMPLE_ID", "XYZ_X", "XYZ_Y", "XYZ_Z"],
                      [[str(i + 1)] + [f"{v:.5f}" for v in row] for i, row in enumerate(xyz)])
    whole = read_xyz(p)
    s = XyzStream(p)
    blocks = list(s.chunks(8))
    assert [len(b.names) for b in blocks] == [8] * 6 + [2] and s.n == 50
    np.testing.assert_array_equal(np.concatenate([b.xyz for b in blocks]), whole.xyz)
    np.testing.assert_array_equal(whole.xyz, xyz * 100)     # Y <= 1.5: the Y = 1 scale
    assert sum((b.names for b in blocks), []) == whole.names == [str(i + 1) for i in range(50)]


def test_cgats_writer_has_the_bytes_of_cgats_text_and_leaves_nothing_on_failure(tmp_path):
    fields = ["SAMPLE_ID", "NAME", "V"]
    rows = [[str(i), f"a b {i}", f"{i / 3:.6f}"] for i in range(10)]
    with cgats.cgats_writer(tmp_path / "t.txt", fields, 10, [("DESCRIPTOR", "x y")]) as w:
        w.write(rows[:4])
        w.write(rows[4:])
    assert (tmp_path / "t.txt").read_text() == cgats.cgats_text(fields, rows, [("DESCRIPTOR", "x y")])
    with pytest.raises(ValueError, match="9 rows written"):
        with cgats.cgats_writer(tmp_path / "u.txt", fields, 10) as w:
            w.write(rows[:9])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]


def test_apply_on_colour_data_in_blocks_equals_each_colour_run_alone(tmp_path):
    from appear_cli.iccmax.cmm.apply import as_links
    from appear_cli.iccmax.cmm.chain import Chain
    from appear_cli.iccmax.cmm.data_stream import run_colour_data
    from appear_cli.io.colourdata import read_colour_data

    profile = GOLDEN / "mvis-ward.xml"
    chain = Chain(as_links([profile], None), first_input=True)
    rng = np.random.default_rng(9)
    values = np.round(rng.uniform(0, 1, (41, chain.n_in)), 6)
    src = tmp_path / "in.csv"
    src.write_text("\n".join(",".join(f"{v:.6f}" for v in row) for row in values) + "\n")
    trace_a, trace_b = tmp_path / "a.trace", tmp_path / "b.trace"
    pixels = np.array([0, 5, 6, 40])
    run_colour_data(as_links([profile], None), True, src, tmp_path / "a.csv", (str(src),),
                    pixels=pixels, trace_out=trace_a, chunk_rows=6)
    run_colour_data(as_links([profile], None), True, src, tmp_path / "b.csv", (str(src),),
                    pixels=pixels, trace_out=trace_b, chunk_rows=10_000)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert trace_a.read_bytes() == trace_b.read_bytes() and b"pixel 40" in trace_a.read_bytes()
    out = read_colour_data(tmp_path / "a.csv").values
    for i in (0, 5, 6, 23, 40):
        alone = chain.run(values[i:i + 1], "icEncodeFloat", "icEncodeFloat")
        np.testing.assert_allclose(out[i], alone[0], rtol=0, atol=5e-10)   # 9 decimals written


# -- a table of millions of rows in bounded memory ---------------------------------------

_MEASURE = textwrap.dedent("""
    import resource, subprocess, sys
    r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)
    print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
""")


def _peak_rss_mb(args) -> float:
    """Peak RSS (MB) of a command run alone by a fresh wrapper (ru_maxrss of its children)."""
    out = subprocess.run([sys.executable, "-c", _MEASURE, *args], capture_output=True, text=True,
                         check=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    rc, kb = out.stdout.split()
    assert rc == "0", out.stderr
    return int(kb) / 1024.0


def _repeated_xyz(path, n, block=1000):
    """``n`` rows: a block of distinct rows repeated (fast to write); returns the block."""
    xyz = np.round(np.random.default_rng(1).uniform(0.05, 0.9, (block, 3)), 5)
    text = "".join(f"{a:.5f},{b:.5f},{c:.5f}\n" for a, b, c in xyz)
    with open(path, "w") as fh:
        fh.write("X,Y,Z\n")
        for _ in range(n // block):
            fh.write(text)
    return xyz


@pytest.mark.slow
def test_millions_of_rows_in_memory_independent_of_the_length(tmp_path, model):
    """``APPEAR_STREAM_ROWS`` rows (2,000,000: 34 MB of CSV, the full-size run; 500,000 in
    ``make test``, which must stay within minutes on 2 shared cores): peak RSS within 40 MB
    of a 140,000-row run (3 blocks). The whole table held as the readers did before took
    714 MB at 1,000,000 rows, 131 MB of it the interpreter and imports."""
    n = int(os.environ.get("APPEAR_STREAM_ROWS", 500_000))
    cmd = [sys.executable, "-c", "from appear_cli.cli import main; main()"]
    small = tmp_path / "small.csv"
    _repeated_xyz(small, 140_000)
    big = tmp_path / "big.csv"
    block = _repeated_xyz(big, n)
    base = _peak_rss_mb(cmd + ["estimate-spectral", str(model), str(small), "-o",
                               str(tmp_path / "s.csv"), "-q"])
    peak = _peak_rss_mb(cmd + ["estimate-spectral", str(model), str(big), "-o",
                               str(tmp_path / "b.csv"), "-q"])
    assert peak < base + 40, (base, peak)
    est = jobs.read_model(model)
    step = max(1, n // 20 - 1)                              # about 20 rows, not a block multiple
    with open(tmp_path / "b.csv") as fh:
        head = fh.readline()
        assert head.startswith("SAMPLE_NAME,XYZ_X,XYZ_Y,XYZ_Z,380,")
        checked = 0
        for i, line in enumerate(fh):
            if i % step == 0 or i == n - 1:
                xyz = block[i % len(block)] * 100.0            # Y <= 1.5: the Y = 1 scale
                r = est.predict(xyz[None, :])[0]
                cells = [str(i + 1)] + [f"{v + 0.0:.4f}" for v in xyz] + [f"{v + 0.0:.8f}" for v in r]
                assert line.rstrip("\n") == ",".join(cells), i
                checked += 1
    assert i == n - 1 and checked >= 10
