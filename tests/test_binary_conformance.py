"""Binary profiles against the conformance kit's ``binary/`` folder (issue #11).

Independent truth: the reference's ``iccFromXml`` output for 141 profiles, and the
reference CMM's recorded case outputs. Encoding each source XML gives those bytes; each
binary runs every case of its profile exactly as its XML does, except the cases listed in
:data:`XML_DIFFERS`, where the *XML* path of the engine is the one that departs from the
reference (the binary run matches the reference's printed outputs; docs/binary.md).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from appear_cli.iccmax.binary import conformance as bc
from tests.conftest import SHARED

KIT = SHARED / "iccmax-conformance"

_INVERT = ("the XML has MatrixData InvertMatrix=\"true\": the engine inverts in float64, the "
           "reference (and so its binary) with icMatrixInvert3x3 in float32")
#: case -> why the XML run is not bit-identical to the binary run (the binary run is the
#: one that agrees with the reference; checked below).
XML_DIFFERS = {
    "Display/Rec2100HlgFull/rev_B2A1_i1": _INVERT,
    "Display/Rec2100HlgFullCC/rev_B2A1_i1": _INVERT,
    "Display/Rec2100HlgFullNC/rev_B2A1_i1": _INVERT,
    "Display/Rec2100HlgNarrow/rev_B2A1_i1": _INVERT,
    "ICS/Rec2100HlgFull-Part1/rev_B2A1_i1": _INVERT,
    "ICS/Rec2100HlgFull-Part2/rev_B2A1_i1": _INVERT,
    "ICS/Rec2100HlgFull-Part3/rev_B2A1_i1": _INVERT,
    "mcs/18ChanWithSpots-MVIS/mcs_i80": ("ExtCLUT StorageType 1 (float16): the engine rounds "
                                         "the XML's values to float16 with ties to even, the "
                                         "reference's icFtoF16 (and so its binary) rounds "
                                         "ties up"),
}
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
    from appear_cli.iccmax.conformance import case_files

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
    if name in XML_DIFFERS:
        assert check.status == "different", f"{name} is listed in XML_DIFFERS but matches"
        # the binary run is the one that agrees with the reference's printed outputs
        from appear_cli.iccmax.conformance import _values

        ref = _values(case["outputs"])
        b = np.asarray(bc._run(case, KIT, True), dtype=np.float64)
        x = np.asarray(bc._run(case, KIT, False), dtype=np.float64)
        b_err, x_err = np.nanmax(np.abs(b - ref)), np.nanmax(np.abs(x - ref))
        assert b_err < x_err and b_err <= 1e-7, (b_err, x_err)
        return
    assert check.status == "identical", check.detail
