"""Named colour profiles (ncl2 arrays): names and tints to spectral values."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from appear_cli.iccmax.cmm import Chain, Link, apply_profiles
from appear_cli.io.colourdata import read_colour_data
from tests.conftest import shared_path


def _p(*parts):
    return shared_path("iccmax-conformance", "profiles", *parts)


def test_tint_interpolates_to_the_tint_zero_entry():
    """A colour without tint steps is zero-tint * (1 - t) + colour * t (float16 members)."""
    prof = _p("Named", "NamedColor.xml")
    chain = Chain([Link(prof, 3)], src_space="nmcl")
    assert chain.dst_space == "rs0024" and chain.n_out == 36
    zero = chain.xforms[0].colours[""].spectral
    gray = chain.xforms[0].colours["Gray"].spectral
    got = chain.run_named(["Gray", "Gray", "Gray"], [0.0, 0.5, 1.0])
    np.testing.assert_allclose(got[0], zero, atol=1e-7)
    np.testing.assert_allclose(got[1], 0.5 * (zero + gray), atol=1e-7)
    np.testing.assert_allclose(got[2], gray, atol=1e-7)


def test_tint_steps_are_followed():
    """Black has tint steps 0 and 1 with spectra 1 and 0: tint t gives 1 - t."""
    chain = Chain([Link(_p("Named", "NamedColor.xml"), 3)], src_space="nmcl")
    got = chain.run_named(["Black"] * 3, [0.0, 0.25, 1.0])
    np.testing.assert_allclose(got[:, 0], [1.0, 0.75, 0.0], atol=1e-7)


def test_unknown_colour_is_an_error(tmp_path):
    from appear_cli.errors import AppearError

    chain = Chain([Link(_p("Named", "NamedColor.xml"), 3)], src_space="nmcl")
    with pytest.raises(AppearError, match="'Mauve' is not in the profile"):
        chain.run_named(["Mauve"], [1.0])


@pytest.mark.parametrize("name", ["NamedColor", "FluorescentNamedColor"])
def test_named_data_files_match_the_reference_tool(tmp_path, name):
    """Cross-check with the reference's iccApplyNamedCmm (built with the named-colour fix,
    in the folder ``$APPEAR_ICC_TOOLS_NAMEDFIX``) on the kit's own named colour
    data files; skipped when the tools are absent."""
    from tests import reftools

    tools = reftools.tool_folder("APPEAR_ICC_TOOLS_NAMEDFIX")
    if tools is None:
        pytest.skip("APPEAR_ICC_TOOLS_NAMEDFIX (reference tools built with the named-colour fix) is not set")
    apply_cmm = reftools.tool("iccApplyNamedCmm", tools)
    xml, data = _p("Named", f"{name}.xml"), _p("Named", f"{name}Test.txt")
    icc = reftools.compile_xml(xml, tmp_path / f"{name}.icc", tools)
    ref = subprocess.run([str(apply_cmm), str(data), "3:9", "0", str(icc), "3"],
                         check=True, capture_output=True, text=True).stdout
    ref_path = tmp_path / "ref.txt"
    ref_path.write_text(ref)
    out = tmp_path / "ours.txt"
    apply_profiles([(xml, {})], data, out, intent=3)
    ours, theirs = read_colour_data(out), read_colour_data(ref_path)
    assert ours.space == theirs.space
    np.testing.assert_allclose(ours.values, theirs.values, rtol=0, atol=1e-8)
