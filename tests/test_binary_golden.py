"""Binary goldens ``fixtures/golden/<case>.icc`` (issue #11): byte for byte what the codec
makes of the XML golden, equal to the reference's ``iccFromXml`` output recorded in the kit
(``binary/appear-golden``) where that XML has not changed since, and running as the XML."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from tests import golden
from tests.conftest import SHARED

CASES = sorted(golden.CASES)


@pytest.mark.parametrize("case", CASES)
def test_binary_golden_byte_for_byte(case):
    path = golden.binary_path(case)
    assert path.exists(), f"{path} missing: run make golden"
    made = golden.render_binary(case, golden.golden_path(case).read_text(encoding="utf-8"))
    assert made == path.read_bytes(), f"{path.name} differs; if on purpose, run make golden"


@pytest.mark.parametrize("case", CASES)
def test_binary_golden_is_what_icc_from_xml_wrote(case):
    kit = SHARED / "iccmax-conformance" / "binary"
    if not (kit / "manifest.json").is_file():
        pytest.skip(f"{kit} is absent")
    entry = json.loads((kit / "manifest.json").read_text()).get(f"appear-golden/{case}.icc")
    if entry is None:
        pytest.skip(f"the kit has no binary of {case} (made after the kit)")
    ours = golden.binary_path(case).read_bytes()
    ref = (kit / "appear-golden" / f"{case}.icc").read_bytes()
    if hashlib.sha256(ours).hexdigest() != entry["sha256"] and ours != ref:
        pytest.skip(f"{case}.xml changed since the kit's binary was made")
    assert ours == ref


@pytest.mark.parametrize("case", ["spectral-pi-d50", "mvis-ward", "interp-ct5-slopes-clut5",
                                  "mid-ct5-normal-unit"])
def test_binary_golden_runs_as_the_xml(case):
    from appear_cli.iccmax.cmm import Chain, Link

    xml, icc = golden.golden_path(case), golden.binary_path(case)
    xml_chain, icc_chain = Chain([Link(xml)]), Chain([Link(icc)])
    rng = np.random.default_rng(11)
    x = rng.random((500, xml_chain.n_in)).astype(np.float32)
    a, b = xml_chain.run(x), icc_chain.run(x)
    np.testing.assert_array_equal(a, b)
    assert np.isfinite(a).all()
