"""``appear convert``: XML <-> binary through the command line (issue #11)."""

from __future__ import annotations

import hashlib
import json

import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from tests.conftest import ROOT, shared_path


def _run(args):
    return CliRunner().invoke(main, ["convert", *map(str, args)])


def test_xml_to_icc_to_xml_to_icc(tmp_path):
    kit = shared_path("iccmax-conformance")
    src = kit / "profiles" / "Calc" / "argbCalc.xml"
    ref = (kit / "binary" / "Calc" / "argbCalc.icc").read_bytes()
    date = "-".join(str(int.from_bytes(ref[24 + 2 * i:26 + 2 * i], "big")).zfill(2)
                    for i in range(3))
    date += "T" + ":".join(str(int.from_bytes(ref[30 + 2 * i:32 + 2 * i], "big")).zfill(2)
                           for i in range(3))
    a, x, b = tmp_path / "a.icc", tmp_path / "a.xml", tmp_path / "b.icm"
    res = _run([src, a, "--date", date, "-q"])
    assert res.exit_code == 0, res.output
    assert a.read_bytes() == ref                       # what iccFromXml wrote
    assert _run([a, x, "-q"]).exit_code == 0
    assert x.read_bytes().startswith(b"<?xml")
    assert _run([x, b, "-q"]).exit_code == 0
    assert b.read_bytes() == ref


def test_format_told_by_first_bytes_and_to_option(tmp_path):
    golden = ROOT / "fixtures" / "golden" / "mid-ward.xml"
    disguised = tmp_path / "really-xml.icc"
    disguised.write_bytes(golden.read_bytes())
    out = tmp_path / "out.bin"
    res = _run([disguised, out, "--to", "icc", "-q"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[36:40] == b"acsp"
    back = tmp_path / "back.data"
    assert _run([out, back, "--to", "xml", "-q"]).exit_code == 0
    assert b"<IccProfile>" in back.read_bytes()


def test_deterministic_and_now_date(tmp_path, monkeypatch):
    kit = shared_path("iccmax-conformance")
    src = kit / "profiles" / "Calc" / "srgbCalcTest.xml"      # CreationDateTime "now"
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    a, b = tmp_path / "a.icc", tmp_path / "b.icc"
    assert _run([src, a, "-q"]).exit_code == 0
    assert _run([src, b, "-q"]).exit_code == 0
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes()[24:36] == bytes.fromhex("07d0 0001 0001 0000 0000 0000".replace(" ", ""))
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")     # 2023-11-14T22:13:20 UTC
    assert _run([src, b, "-q"]).exit_code == 0
    assert b.read_bytes()[24:36] == bytes.fromhex("07e7000b000e0016000d0014")


@pytest.mark.parametrize("args, message", [
    (["{src}", "{tmp}/x.txt"], "neither XML"),
    (["{tmp}/missing.xml", "{tmp}/x.icc"], "not found"),
    (["{src}", "{src}"], None),
    (["{bad}", "{tmp}/x.icc"], "not well-formed"),
    (["{src}", "{tmp}/x.icc", "--date", "yesterday"], "bad date"),
])
def test_user_mistakes_exit_2_and_leave_nothing(tmp_path, args, message):
    src = tmp_path / "in.xml"
    src.write_bytes((ROOT / "fixtures" / "golden" / "mid-ward.xml").read_bytes())
    bad = tmp_path / "bad.xml"
    bad.write_text("<IccProfile><Header>")
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in tmp_path.iterdir()}
    res = _run([a.format(src=src, tmp=tmp_path, bad=bad) for a in args])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and res.output.startswith("Error: ")
    if message:
        assert message in res.output
    after = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in tmp_path.iterdir()}
    assert after == before


def test_apply_runs_binary_mid_mvis_chain_like_xml(tmp_path):
    import numpy as np

    from appear_cli.io import tiff

    kit = shared_path("iccmax-conformance")
    case = json.loads((kit / "cases" / "mcs" / "6ChanSelect-MID" /
                       "mcs_i80_to_18ChanWithSpots-MVIS.json").read_text())
    x = np.array(case["inputs"], dtype=np.float32)
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, x.reshape(1, -1, x.shape[1]))
    # the binaries named without an extension: told by their first bytes
    mid, mvis = tmp_path / "mid", tmp_path / "mvis.profile"
    mid.write_bytes((kit / "binary" / "mcs" / "6ChanSelect-MID.icc").read_bytes())
    mvis.write_bytes((kit / "binary" / "mcs" / "18ChanWithSpots-MVIS.icc").read_bytes())
    outs = []
    for i, (a, b) in enumerate([(kit / "profiles" / "mcs" / "6ChanSelect-MID.xml",
                                 kit / "profiles" / "mcs" / "18ChanWithSpots-MVIS.xml"),
                                (mid, mvis)]):
        out = tmp_path / f"out{i}.tif"
        res = CliRunner().invoke(main, ["apply", str(a), "-e", "bkgX=0.9505", "-e",
                                        "bkgY=1.0", str(b), str(src), str(out), "-q"])
        assert res.exit_code == 0, res.output
        with tiff.open_tiff(out) as r:
            outs.append(r.read())
    np.testing.assert_array_equal(outs[0], outs[1])
    assert not np.array_equal(outs[0], 0 * outs[0])


@pytest.mark.parametrize("suffix", [".icc", ".icm", ".xml"])
def test_make_profile_writes_binary_by_extension(tmp_path, suffix):
    out = tmp_path / f"mid{suffix}"
    res = CliRunner().invoke(main, ["make-profile", "brdf-mid", "--model", "ward", "-o",
                                    str(out), "-q"])
    assert res.exit_code == 0, res.output
    data = out.read_bytes()
    golden = ROOT / "fixtures" / "golden"
    if suffix == ".xml":
        assert data.startswith(b"<?xml")
    else:   # the binary golden of the same profile (its date is fixed, 2000-01-01)
        assert data == (golden / "mid-ward.icc").read_bytes()


@pytest.mark.parametrize("name", ["mid.json", "mid", "mid.icc.txt"])
def test_make_profile_refuses_other_extensions(tmp_path, name):
    out = tmp_path / name
    res = CliRunner().invoke(main, ["make-profile", "brdf-mid", "--model", "ward", "-o",
                                    str(out), "-q"])
    assert res.exit_code == 2 and "neither XML" in res.output
    assert not out.exists() and list(tmp_path.iterdir()) == []
