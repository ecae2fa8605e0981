"""The recorded runs of cases/Calc and cases/CalcTest, within 1e-5 of the reference.

Each case runs one profile's tag; here its element chain is driven directly: device inputs
clipped to [0, 1] (the reference clips device-space inputs), PCS inputs passed unchanged,
outputs compared as they are. Cases whose PCS side needs the CMM (a spectral PCS reached
through the profile connection) are left to the chain tests of the profile area.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from appear_cli.iccmax.mpe import parse_mpe
from appear_cli.iccmax.xmlsafe import parse_xml_file
from tests.conftest import SHARED, shared_path

KIT = SHARED / "iccmax-conformance"
CASES = sorted(list((KIT / "cases" / "Calc").rglob("*.json"))
               + list((KIT / "cases" / "CalcTest").rglob("*.json")))


def _num(v):
    return float(v)


def _chain(profile, tag):
    root = parse_xml_file(profile)
    for t in root.iter("multiProcessElementType"):
        if t.findtext("TagSignature") == tag:
            return parse_mpe(t, profile.parent)
    raise AssertionError(f"{profile} has no {tag}")


@pytest.mark.parametrize("case_path", CASES, ids=[f"{p.parent.name}/{p.stem}" for p in CASES])
def test_case_within_1e5(case_path):
    shared_path("iccmax-conformance", "cases")
    case = json.loads(case_path.read_text())
    link = case["chain"][0]
    profile = KIT / "profiles" / link["profile"]
    tag = case_path.stem.split("_")[1]
    chain = _chain(profile, tag)
    x = np.array([[_num(v) for v in row] for row in case["inputs"]])
    ref = np.array([[_num(v) for v in row] for row in case["outputs"]])
    if x.shape[1] != chain.n_in or ref.shape[1] != chain.n_out:
        pytest.skip(f"{tag} maps {chain.n_in}->{chain.n_out} channels, the case "
                    f"{x.shape[1]}->{ref.shape[1]}: the CMM's PCS conversion is involved")
    if case_path.stem.startswith("fwd"):
        x = np.clip(x, 0.0, 1.0)
    y = chain.apply(x, env=link.get("env") or None).astype(np.float64)
    both_nan = np.isnan(y) & np.isnan(ref)
    err = np.where(both_nan, 0.0, np.abs(y - ref))
    assert np.all(err <= 1e-5), f"max error {np.nanmax(err)} at {np.argmax(err) // ref.shape[1]}"


def test_cases_present():
    shared_path("iccmax-conformance", "cases", "Calc")
    assert len(CASES) == 17


def test_exercise_with_out_of_range_clut_inputs_is_safe():
    """calcExercizeOps.xml feeds NaN, INF and +-1000.5 to a CLUT (out of bounds in the
    reference): here the inputs are clipped, nothing crashes, and since those results are
    popped the outputs equal those of the kit's -safeclut variant."""
    kit = shared_path("iccmax-conformance", "profiles", "CalcTest")
    x = np.array([[0, 0, 0], [0.2, 0.5, 1.0], [1, 1, 1]], dtype=np.float32)
    full = _chain(kit / "calcExercizeOps.xml", "A2B1")
    safe = _chain(kit / "calcExercizeOps-safeclut.xml", "A2B1")
    assert len(full[0].ops) > len(safe[0].ops)
    assert np.array_equal(full.apply(x), safe.apply(x))
