"""``appear validate``: agreement with the reference validator's verdicts on the conformance
kit, the invalid calculator profiles refused, structural findings on mutated binaries (made
from the reference's own binaries), the command's output and exit codes."""

from __future__ import annotations

import json
import os
import re
import struct

import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.iccmax.profile import tag_signature
from appear_cli.iccmax.validate import (ERROR, WARNING, Report, check_structure, profile_id,
                                        validate_file)
from tests.conftest import shared_path

KIT = "iccmax-conformance"
#: The one kit XML our reader refuses although the reference accepts it: its
#: ColorAppearanceParams has the luminance '%f' (the reference's atof reads 0; the binary
#: iccFromXml wrote from it holds 0.0 and is checked in its binary form).
XML_DIVERGES = {"PCC/Spec400_10_700-B_2deg-CAM.icc"}
#: The kit's largest calculators and MCS tables take most of a minute each to compile:
#: checked (both forms) only with APPEAR_SLOW_TESTS=1; their tag tables and IDs are checked
#: by test_reference_binaries_are_structurally_sound in any case.
HEAVY = set() if os.environ.get("APPEAR_SLOW_TESTS") else {
    "CalcTest/calcExercizeOps.icc", "CalcTest/calcExercizeOps-safeclut.icc",
    "mcs/18ChanWithSpots-MVIS.icc", "mcs/17ChanWithSpots-MVIS.icc"}


def _manifest():
    path = shared_path(KIT, "binary", "manifest.json")
    return json.loads(path.read_text())


def _source(entry) -> str:
    src = entry["source"]
    if src.startswith("fixtures/"):
        from pathlib import Path

        return str(Path(__file__).resolve().parent.parent / src.replace(" (project)", ""))
    return str(shared_path(KIT, src))


def _reference(entry) -> tuple[str, str | None]:
    """The reference's verdict ('valid' or 'warnings') and the tag its first warning names."""
    text = entry["iccDumpProfile_v"]
    text = text if isinstance(text, str) else " ".join(text)
    verdict = "warnings" if "has warning(s)" in text else "valid" if "is valid" in text \
        else "invalid"
    m = re.search(r"Warning! - (\w+?)(?:Tag)?(?::|::)", text)
    tag = None
    if m:
        name = m.group(1) + "Tag"
        tag = tag_signature(name) or name
    return verdict, tag


def test_xml_sources_agree_with_reference_verdicts():
    """Every kit / golden XML gets the reference's verdict on its binary (valid or with
    warnings), and the warning the reference names first is among ours."""
    manifest = _manifest()
    assert len(manifest) == 141
    checked = 0
    for name, entry in sorted(manifest.items()):
        if name in XML_DIVERGES or name in HEAVY:
            continue
        report = validate_file(_source(entry))
        verdict, tag = _reference(entry)
        assert report.verdict == verdict, (name, report.lines())
        if tag is not None:
            tags = {f.tag for f in report.findings if f.severity == WARNING}
            assert tag in tags, (name, tag, report.lines())
        checked += 1
    assert checked == 140 - len(HEAVY)


def test_reference_binaries_are_structurally_sound():
    """The reference's binaries: size fields, tag tables, alignment and profile IDs check."""
    for name in sorted(_manifest()):
        data = shared_path(KIT, "binary", name).read_bytes()
        report = Report(name)
        entries = check_structure(data, report)
        assert [f for f in report.findings if f.severity != "info"] == [], report.lines()
        assert entries and data[84:100] == profile_id(data)


def test_binaries_agree_with_reference_verdicts():
    """The reference's own binaries of the 141 (decoded by our reader): the same verdict as
    its validator, and the warning it names first among ours."""
    manifest = _manifest()
    for name, entry in sorted(manifest.items()):
        if name in HEAVY:
            continue
        report = validate_file(shared_path(KIT, "binary", name))
        verdict, tag = _reference(entry)
        assert report.form == "icc" and report.verdict == verdict, (name, report.lines())
        if tag is not None:
            assert tag in {f.tag for f in report.findings if f.severity == WARNING}, name


def _invalid_calculators():
    files = sorted(shared_path(KIT, "profiles", "CalcTest", "invalid").glob("*.xml"))
    assert len(files) == 77
    return files


def _assert_refused(report, kind):
    assert report.verdict == "invalid" and report.exit_code == 1, report.path
    errors = [x for x in report.findings if x.severity == ERROR]
    assert errors and all(x.check == "transform" for x in errors), report.lines()
    assert any(e in x.message for x in errors for e in _CAUSES[kind]), report.lines()


#: what the engine names: the stack checks of calc.validate; fLab / tLab are not iccMAX
#: operations; rotl / rotr without their (n,positions) argument
_CAUSES = {"calcOverMem": ("temporary memory",),
           "calcUnderStack": ("underflow", "unknown operation", "needs an explicit")}


def test_invalid_calculator_profiles_are_refused():
    for f in _invalid_calculators():
        _assert_refused(validate_file(f), f.stem.split("_")[0])


def test_invalid_calculator_profiles_are_refused_in_binary_form(tmp_path):
    """The 77 encoded by our writer: 74 become binaries validate refuses; the encoder itself
    refuses the 3 whose calculator text does not compile (fLab; rotl / rotr without
    arguments, which iccFromXml compiles with a default argument into a valid binary)."""
    from appear_cli.errors import AppearError
    from appear_cli.iccmax import binary

    refused_by_encoder = []
    for f in _invalid_calculators():
        try:
            data = binary.encode_file(f, now=(2026, 1, 1, 0, 0, 0))
        except AppearError as exc:
            assert any(e in exc.message for e in _CAUSES["calcUnderStack"]), exc.message
            refused_by_encoder.append(f.stem)
            continue
        out = tmp_path / f"{f.stem}.icc"
        out.write_bytes(data)
        report = validate_file(out)
        assert report.form == "icc"
        _assert_refused(report, f.stem.split("_")[0])
    assert refused_by_encoder == ["calcUnderStack_fLab", "calcUnderStack_rotl",
                                  "calcUnderStack_rotr"]


# -- structural checks on mutated reference binaries ---------------------------------------

def _binary(name="Display/sRGB_D65_MAT.icc") -> bytearray:
    return bytearray(shared_path(KIT, "binary", name).read_bytes())


def _table(data):
    (count,) = struct.unpack_from(">I", data, 128)
    return [struct.unpack_from(">4sII", data, 132 + 12 * i) for i in range(count)]


def _findings(data, check=None):
    report = Report("x.icc")
    check_structure(bytes(data), report)
    return [f for f in report.findings if check is None or f.check == check]


def test_size_field_disagreeing_with_the_file():
    data = _binary()
    assert _findings(data[:-8], "header.size")[0].severity == ERROR      # truncated
    longer = data + bytes(8)
    assert [f.severity for f in _findings(longer, "header.size")] == [WARNING]
    data[0:4] = struct.pack(">I", len(data) + 2)
    assert any(f.severity == ERROR for f in _findings(data, "header.size"))


def test_tag_offsets_outside_misaligned_and_overlapping():
    data = _binary()
    entries = _table(data)
    # entry 0 beyond the file
    bad = bytearray(data)
    struct.pack_into(">4sII", bad, 132, entries[0][0], len(data) - 4, 64)
    assert [f.tag for f in _findings(bad, "tags.bounds")] == [entries[0][0].decode()]
    # entry 0 inside the tag table
    bad = bytearray(data)
    struct.pack_into(">4sII", bad, 132, entries[0][0], 132, 12)
    assert _findings(bad, "tags.bounds")
    # entry 1 moved 2 bytes on: misaligned
    sig, off, size = entries[1]
    bad = bytearray(data)
    struct.pack_into(">4sII", bad, 132 + 12, sig, off + 2, size - 2)
    assert [f.tag for f in _findings(bad, "tags.alignment")] == [sig.decode()]
    # entry 1 starting inside entry 0's data
    bad = bytearray(data)
    struct.pack_into(">4sII", bad, 132 + 12, sig, entries[0][1] + 4, 8)
    assert _findings(bad, "tags.overlap")
    # two entries sharing one tag's data whole is allowed
    bad = bytearray(data)
    struct.pack_into(">4sII", bad, 132 + 12, sig, entries[0][1], entries[0][2])
    assert not _findings(bad, "tags.overlap")


def test_tag_count_beyond_the_file_and_empty_table():
    data = _binary()
    bad = bytearray(data)
    struct.pack_into(">I", bad, 128, 10 ** 8)
    assert _findings(bad, "tags.table")[0].severity == ERROR
    bad = bytearray(data)
    struct.pack_into(">I", bad, 128, 0)
    assert "empty" in _findings(bad, "tags.table")[0].message


def test_profile_id_mismatch_and_absent_id():
    data = _binary()
    bad = bytearray(data)
    bad[-1] ^= 0xFF
    assert _findings(bad, "header.id")[0].severity == ERROR
    zero = bytearray(data)
    zero[84:100] = bytes(16)
    assert [f.severity for f in _findings(zero, "header.id")] == ["info"]
    # flags, intent and the ID itself are outside the digest
    flags = bytearray(data)
    flags[44:48] = b"\x00\x00\x00\x03"
    flags[64:68] = b"\x00\x00\x00\x02"
    assert not _findings(flags, "header.id")


def test_reserved_header_bytes():
    data = _binary()
    data[126] = 1
    assert _findings(data, "header.reserved")


# -- the command -------------------------------------------------------------------------

def _run(*args):
    return CliRunner().invoke(main, ["validate", *map(str, args)])


def test_command_exit_codes_and_lines(tmp_path):
    good = shared_path(KIT, "profiles", "Display", "sRGB_D65_MAT-300lx.xml")
    warn = shared_path(KIT, "profiles", "PCC", "Spec400_10_700-D50_2deg.xml")
    bad = shared_path(KIT, "profiles", "CalcTest", "invalid", "calcUnderStack_add.xml")
    res = _run(good)
    assert res.exit_code == 0 and res.output.strip().endswith("0 errors, 0 warnings)")
    res = _run(warn)
    assert res.exit_code == 0 and ": warning: tag D2B3: no processing elements" in res.output
    res = _run(good, bad)
    assert res.exit_code == 1
    assert re.search(r"calcUnderStack_add.xml: error: tag A2B1: line \d+ .*underflow",
                     res.output)
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    res = _run(good, bad, text, tmp_path / "missing.icc")
    assert res.exit_code == 2
    assert "notes.txt: unreadable: neither an ICC profile" in res.output
    assert "missing.icc: unreadable: profile not found" in res.output
    assert "Traceback" not in res.output


def test_command_json(tmp_path):
    bad = shared_path(KIT, "profiles", "CalcTest", "invalid", "calcOverMem_tget.xml")
    out = tmp_path / "v.json"
    res = _run(bad, "--json", out)
    assert res.exit_code == 1
    doc = json.loads(out.read_text())
    (prof,) = doc["profiles"]
    assert prof["verdict"] == "invalid" and prof["form"] == "xml"
    assert {f["tag"] for f in prof["findings"] if f["severity"] == "error"} == {"A2B1", "B2A1"}
    res = _run(bad, "--json", "-")
    assert json.loads(res.output)["profiles"][0]["findings"] == prof["findings"]
    first = out.read_bytes()
    _run(bad, "--json", out)
    assert out.read_bytes() == first


def test_xml_header_problems(tmp_path):
    src = shared_path(KIT, "profiles", "Display", "sRGB_D65_MAT-300lx.xml").read_text()
    bad = src.replace("<RenderingIntent>Relative Colorimetric</RenderingIntent>",
                      "<RenderingIntent>7</RenderingIntent>")
    bad = bad.replace("<ProfileVersion>5.00</ProfileVersion>",
                      "<ProfileVersion>4.30</ProfileVersion>")
    p = tmp_path / "bad.xml"
    p.write_text(bad)
    report = validate_file(p)
    checks = {f.check for f in report.findings if f.severity == ERROR}
    # intent 7; a v4 profile with multiProcessElementType tags and a non-D50 illuminant
    assert {"header.intent", "tags.type", "header.illuminant"} <= checks, report.lines()


# -- ICC.1 (v2 / v4) profiles ---------------------------------------------------------------

def _icc1_profiles():
    from tests.test_icc1 import cmyk_profile_bytes

    ImageCms = pytest.importorskip("PIL.ImageCms")
    out = {n: ImageCms.ImageCmsProfile(ImageCms.createProfile(n)).tobytes()
           for n in ("sRGB", "LAB", "XYZ")}
    out["cmyk-lut16-incomplete"] = cmyk_profile_bytes("lut16Type")
    out["cmyk-lut16"] = cmyk_profile_bytes("lut16Type", complete=True)
    out["cmyk-lut8"] = cmyk_profile_bytes("lut8Type", complete=True)
    out["cmyk-lut8-v2-mluc"] = cmyk_profile_bytes("lut8Type", "2.40", complete=True)
    out["cmyk-lutAtoB"] = cmyk_profile_bytes("lutAtoBType", complete=True)
    return out


#: The reference validator's verdicts (iccDumpProfile -v) on these, as recorded; checked
#: again against the tool itself when it is on PATH / APPEAR_ICC_TOOLS.
ICC1_VERDICTS = {"sRGB": "valid", "LAB": "valid", "XYZ": "valid",
                 "cmyk-lut16-incomplete": "invalid", "cmyk-lut16": "valid",
                 "cmyk-lut8": "valid", "cmyk-lutAtoB": "valid",
                 "cmyk-lut8-v2-mluc": "invalid"}   # v2 desc / cprt are not mluc


def test_icc1_profiles_agree_with_the_reference(tmp_path):
    """Pillow's v4 sRGB / XYZ and v2 Lab profiles and our CMYK lut profiles: the verdicts of
    the reference's validator (an output profile without A2B1/B2A1/gamt is invalid, so is a
    v2 one with v4's multiLocalizedUnicodeType texts)."""
    import subprocess

    from appear_cli.iccmax.validate import validate_bytes
    from tests.reftools import find_tool

    dump = find_tool("iccDumpProfile")
    for name, data in _icc1_profiles().items():
        report = validate_bytes(data, f"{name}.icc")
        assert report.verdict == ICC1_VERDICTS[name], report.lines()
        if dump is not None:
            path = tmp_path / f"{name}.icc"
            path.write_bytes(data)
            text = subprocess.run([str(dump), "-v", str(path)], capture_output=True,
                                  text=True, timeout=60).stdout
            verdict, _ = _reference({"iccDumpProfile_v": text})
            assert verdict == report.verdict, (name, text[-400:])
    missing = validate_bytes(_icc1_profiles()["cmyk-lut16-incomplete"], "x.icc")
    assert {f.check for f in missing.findings if f.severity == ERROR} == {"tags.required"}

