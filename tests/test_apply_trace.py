"""``appear apply --trace``: the reference's -debugcalc trace of chosen pixels through a chain.

Checked against the engine's own per-element trace (appear_cli.iccmax.calc.trace) and
against the reference's recorded traces of the conformance kit.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.commands.apply import parse_pixels
from appear_cli.errors import AppearError
from tools import replay
from appear_cli.iccmax.calc.trace import trace
from appear_cli.iccmax.cmm import Chain, Link
from appear_cli.iccmax.profile import load_profile
from appear_cli.io import tiff
from appear_cli.io.colourdata import read_colour_data
from tests.conftest import shared_path


def _kit(*parts):
    return shared_path("iccmax-conformance", *parts)


def _run(args):
    return CliRunner().invoke(main, ["apply", *map(str, args), "--quiet"])


def _blocks(lines):
    """Top-level calculator blocks as text: from '; Begin Calc Apply' to the '; ' after
    the matching '; End Calculator Apply'."""
    blocks, cur, level = [], None, 0
    for line in lines:
        if line.startswith("; Begin Calc Apply"):
            if level == 0:
                cur = []
            level += 1
        if cur is not None:
            cur.append(line)
        if line.startswith("; End Calculator Apply"):
            level -= 1
        elif level == 0 and cur is not None and line == "; ":
            blocks.append(cur)
            cur = None
    return blocks


def _headers(lines):
    return [line for line in lines if line.startswith("; ") and " element " in line]


@pytest.mark.parametrize("profile,tag,cli", [
    ("Calc/argbCalc.xml", "A2B1", ["--intent", "1"]),
    ("Calc/argbCalc.xml", "B2A1", ["--intent", "1", "--reverse"]),
    ("CalcTest/calcExercizeOps-safeclut.xml", "A2B1", ["--intent", "1"]),
])
def test_tiff_trace_equals_the_element_trace(tmp_path, profile, tag, cli):
    path = _kit("profiles", profile)
    rng = np.random.default_rng(3)
    img = rng.random((3, 4, 3)).astype(np.float32)
    img[0, 1] = [0.0, 0.0, 0.25]
    tiff.write_tiff(tmp_path / "in.tif", img)
    out, log = tmp_path / "out.tif", tmp_path / "trace.txt"
    r = _run([path, tmp_path / "in.tif", out, *cli, "--trace", "1,6", "--trace-out", log])
    assert r.exit_code == 0, r.output
    lines = log.read_text().splitlines()
    element = load_profile(path).transform(tag).elements[0]
    flat = img.reshape(-1, 3)
    # one block per traced pixel, named, equal line for line to the element's own trace
    assert _headers(lines) == [f"; {path.name} {tag} element 0 (CalculatorElement)"] * 2
    got = _blocks(lines)
    assert got == [trace(element, flat[i][None, :]) for i in (1, 6)]
    assert lines[0] == "; pixel 1 (x 1, y 0): in 0 0 0.25"
    assert lines[-1].startswith("; pixel 6 (x 2, y 1): out ")
    # the traced outputs are the image's outputs
    with tiff.open_tiff(out) as reader:
        result = reader.read().reshape(-1, reader.channels)
    outs = [line for line in lines if ": out " in line]
    for i, line in zip((1, 6), outs):
        np.testing.assert_array_equal(np.float32(line.split(": out ")[1].split()), result[i])


def test_data_file_trace_goes_to_stderr_by_default(tmp_path):
    path = _kit("profiles", "Calc", "argbCalc.xml")
    data = _kit("traces", "Calc__argbCalc__fwd_A2B1_i1_debugcalc3HP.in.txt")
    r = CliRunner().invoke(main, ["apply", str(path), str(data), str(tmp_path / "o.txt"),
                                  "--intent", "1", "--trace", "2", "--quiet"])
    assert r.exit_code == 0, r.output
    lines = r.stderr.splitlines()
    assert lines[0] == "; pixel 2 (line 3 of the data): in 0 0 0.5"
    element = load_profile(path).transform("A2B1").elements[0]
    assert _blocks(lines) == [trace(element, [[0, 0, 0.5]])]
    assert "Begin Calc Apply" not in r.stdout


def _trace_cases():
    try:
        folder = _kit("traces")
    except pytest.skip.Exception:
        return []
    out = []
    for t in sorted(folder.glob("*.json")):
        if "CameraModel__rev" in t.name:
            continue  # B2D3 fed with XYZ data: refused (docs/cmm.md)
        out.append(t.name[:-5])
    return out


@pytest.mark.parametrize("stem", _trace_cases() or ["(kit absent)"])
def test_apply_trace_reproduces_the_reference_traces(tmp_path, stem):
    folder = _kit("traces")
    meta = json.loads((folder / f"{stem}.json").read_text())
    data = folder / f"{stem}.in.txt"
    n = read_colour_data(data).values.shape[0]
    args = []
    for link in meta["chain"]:
        for name, value in link.get("env", {}).items():
            args += ["-e", f"{name}={value}"]
        args.append(_kit("profiles", link["profile"]))
    intents = {link["intent"] for link in meta["chain"]}
    log = tmp_path / "trace.txt"
    r = _run([*args, data, tmp_path / "out.txt", "--intent", intents.pop(),
              "--trace", f"0-{n - 1}", "--trace-out", log])
    assert r.exit_code == 0, r.output
    ref = replay.read_trace(folder / f"{stem}.txt.gz")
    ours = replay.parse_trace_lines(log.read_text().splitlines())
    assert len(ours) == len(ref)
    total = sum(1 for b in ref for e in b if e[0] == "op")
    matched = 0
    for a, b in zip(ref, ours):
        m, err = replay.compare_blocks(a, b)
        assert err is None, err
        matched += m
    assert matched == total


def test_a_wrong_trace_fails_the_comparison():
    """The comparison above can fail: another input gives other operation lines."""
    path = _kit("profiles", "Calc", "argbCalc.xml")
    ref = replay.read_trace(_kit("traces", "Calc__argbCalc__fwd_A2B1_i1_debugcalc3HP.txt.gz"))
    chain = Chain([Link(path, 1)])
    ours = replay.parse_trace_lines(chain.trace([[0, 0, 0.26]]))
    assert replay.compare_blocks(ref[1], ours[0])[1] is not None


def test_chain_trace_of_two_profiles_names_each_element():
    mid = _kit("profiles", "mcs", "6ChanSelect-MID.xml")
    mvis = _kit("profiles", "mcs", "17ChanWithSpots-MVIS.xml")
    chain = Chain([Link(mid, 80), Link(mvis, 80)])
    x = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]])
    lines = chain.trace(x, labels=["px"])
    heads = _headers(lines)
    assert heads and heads[0].startswith("; 6ChanSelect-MID.xml A2M0 element ")
    assert heads[-1].startswith("; 17ChanWithSpots-MVIS.xml M2")
    out = np.float64(lines[-1].split(": out ")[1].split())
    np.testing.assert_array_equal(np.float32(out), np.float32(chain.run(x)[0]))


def test_pixel_lists_and_errors(tmp_path):
    assert parse_pixels("17,0,3-5,4") == [0, 3, 4, 5, 17]
    for bad in ("a", "-3", "5-2", "0-20000"):
        with pytest.raises(AppearError):
            parse_pixels(bad)
    path = _kit("profiles", "Calc", "argbCalc.xml")
    tiff.write_tiff(tmp_path / "in.tif", np.zeros((2, 3, 3), np.float32))
    out, log = tmp_path / "out.tif", tmp_path / "t.txt"
    r = _run([path, tmp_path / "in.tif", out, "--trace", "6", "--trace-out", log])
    assert r.exit_code == 2 and "pixel 6 is outside the input's 6 pixels" in r.output
    assert not out.exists() and not log.exists()
    r = _run([path, tmp_path / "in.tif", out, "--trace-out", log])
    assert r.exit_code == 2 and "--trace-out needs --trace" in r.output
    r = _run([path, tmp_path / "in.tif", out, "--trace", "0", "--trace-out", out])
    assert r.exit_code == 2 and not out.exists()
