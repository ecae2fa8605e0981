"""Golden profiles: byte for byte, deterministic, well-formed, readable by the profile reader."""

from __future__ import annotations

import pytest

from tests import golden


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_golden_byte_for_byte(case):
    path = golden.golden_path(case)
    assert path.exists(), f"{path} missing: run make golden"
    made = golden.render_case(case).encode("utf-8")
    assert made == path.read_bytes(), f"{case} differs from {path.name}; if on purpose, run make golden"


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_emit_twice_same_bytes(case):
    assert golden.render_case(case) == golden.render_case(case)


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_golden_is_safe_xml_the_reader_accepts(case):
    from appear_cli.iccmax.profile import load_profile

    prof = load_profile(golden.golden_path(case))
    kind = golden.CASES[case][0]
    expected = {"spectral": {"A2B3", "B2A3", "svcn", "wtpt", "desc", "cprt"},
                "spectral-pcs": {"D2B0", "B2D0", "A2B0", "B2A0", "svcn", "wtpt", "desc", "cprt"},
                "spectral-pcs-lab": {"D2B0", "B2D0", "A2B0", "B2A0", "svcn", "wtpt", "desc", "cprt"},
                "brdf-mid": {"A2M0", "mcta", "wtpt", "desc", "cprt"},
                "brdf-mvis": {"M2B0", "mcta", "wtpt", "desc", "cprt"},
                "brdf-mvis-normal": {"M2B0", "mcta", "wtpt", "desc", "cprt"},
                "brdf-interp": {"A2M0", "mcta", "wtpt", "desc", "cprt"}}[kind]
    assert expected <= set(prof.tags)
