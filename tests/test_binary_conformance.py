"""Binary profiles against the conformance kit's ``binary/`` folder (issue #11).

Independent truth: the reference's ``iccFromXml`` output for 141 profiles, and the
reference CMM's recorded case outputs. Encoding each source XML gives those bytes; each
binary runs every case of its profile exactly as its XML does (docs/binary.md).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tools import binary_conformance as bc
from tests.conftest import SHARED, shared_path

KIT = SHARED / "iccmax-conformance"

#: Cases once not bit-identical between the two forms (the engine's XML path departed from
#: the reference: InvertMatrix in float64, float16 ties to even); both paths now use the
#: reference's arithmetic (``mpe.matrix.invert3x3``, ``iccmax.float16``). Checked below
#: against the reference's printed outputs as well.
ONCE_DIFFERENT = ("Display/Rec2100HlgFull/rev_B2A1_i1", "Display/Rec2100HlgFullCC/rev_B2A1_i1",
                  "Display/Rec2100HlgFullNC/rev_B2A1_i1", "Display/Rec2100HlgNarrow/rev_B2A1_i1",
                  "ICS/Rec2100HlgFull-Part1/rev_B2A1_i1", "ICS/Rec2100HlgFull-Part2/rev_B2A1_i1",
                  "ICS/Rec2100HlgFull-Part3/rev_B2A1_i1", "mcs/18ChanWithSpots-MVIS/mcs_i80")
#: The kit's four heaviest profiles (0.5-1 MB; two thirds of this file's run time): their
#: encoding is always checked, their identity and case runs only with APPEAR_SLOW_TESTS=1
#: (``make conformance`` runs everything).
HEAVY = ("CalcTest/calcExercizeOps", "CalcTest/calcExercizeOps-safeclut",
         "mcs/17ChanWithSpots-MVIS", "mcs/18ChanWithSpots-MVIS")


def _slow_skip(names) -> None:
    import os

    if not os.environ.get("APPEAR_SLOW_TESTS") and any(
            n.replace(".icc", "").replace(".xml", "") in HEAVY for n in names):
        pytest.skip("one of the kit's heaviest profiles; APPEAR_SLOW_TESTS=1 runs it")


def _entries():
    if not (KIT / "binary" / "manifest.json").is_file():
        return [pytest.param(None, marks=pytest.mark.skip(reason=f"{KIT}/binary is absent"))]
    return [pytest.param(e, id=e.name) for e in bc.manifest(KIT)]


@pytest.mark.parametrize("entry", _entries())
def test_encode_gives_the_reference_bytes(entry):
    if entry.name == "CalcTest/calcExercizeOps.icc":   # its -safeclut twin runs always
        _slow_skip([entry.name])
    check = bc.encode_check(entry)
    if check.status == "source changed":
        pytest.skip(check.detail)
    assert check.status == "identical", check.detail


@pytest.mark.parametrize("entry", _entries())
def test_binary_xml_binary_is_the_identity(entry):
    _slow_skip([entry.name])
    check = bc.identity_check(entry)
    assert check.status == "identical", check.detail


def _cases():
    from tools.conformance import case_files

    if not (KIT / "cases").is_dir() or not (KIT / "binary").is_dir():
        return [pytest.param(None, marks=pytest.mark.skip(reason=f"{KIT} is absent"))]
    return [pytest.param(p, id=str(p.relative_to(KIT / "cases").with_suffix("")))
            for p in case_files(KIT)]


@pytest.mark.parametrize("path", _cases())
def test_binary_runs_its_cases_as_its_xml(path):
    name = str(path.relative_to(KIT / "cases").with_suffix(""))
    case = json.loads(path.read_text())
    _slow_skip([c["profile"] for c in case["chain"]])
    check = bc.run_case_both(path, KIT)
    if check.status == "skipped":
        pytest.skip(check.detail)
    assert check.status == "identical", check.detail


@pytest.mark.parametrize("name", ONCE_DIFFERENT)
def test_once_different_cases_agree_with_the_reference(name):
    """Both forms within a float32 step of the reference's printed outputs (the XML run of
    the Rec2100 cases was 2.6e-6 away while it inverted in float64)."""
    from tools.conformance import case_values

    path = shared_path("iccmax-conformance", "cases", f"{name}.json")
    case = json.loads(path.read_text())
    _slow_skip([c["profile"] for c in case["chain"]])
    ref = case_values(case["outputs"])
    for from_binary in (True, False):
        got = np.asarray(bc._run(case, KIT, from_binary), dtype=np.float64)
        assert np.nanmax(np.abs(got - ref)) <= 1e-7, (from_binary, np.nanmax(np.abs(got - ref)))


@pytest.mark.parametrize("name", [n.split("/rev_")[0] for n in ONCE_DIFFERENT if "Rec2100" in n])
def test_inverted_matrices_are_those_of_the_reference_binary(name):
    """Every ``InvertMatrix="true"`` matrix of the XML, inverted by the engine's parser, is
    stored (big-endian float32, 36 bytes) in the binary the reference's iccFromXml wrote."""
    from appear_cli.iccmax.mpe import parse_element
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    src = shared_path("iccmax-conformance", "profiles", f"{name}.xml")
    data = shared_path("iccmax-conformance", "binary", f"{name}.icc").read_bytes()
    nodes = parse_xml_file(src).findall(".//MatrixData[@InvertMatrix='true']/..")
    assert nodes
    old_way_differs = False
    for node in nodes:
        m = parse_element(node, src.parent).matrix
        assert m.astype(">f4").tobytes() in data
        given = np.array(node.findtext("MatrixData").split(), dtype=np.float32).reshape(3, 3)
        f64 = np.linalg.inv(given.astype(np.float64)).astype(">f4").tobytes()
        old_way_differs |= f64 not in data
    assert old_way_differs      # a float64 inverse is not what the reference stores
