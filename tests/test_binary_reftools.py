"""Cross-check with the ICC reference tools (skipped when they are absent, tests/reftools.py):
the XML the reference's ``iccToXml`` writes of a binary (by-name tags, ``in[0,5]``,
``<namedColorArray>``, structure members by name) encodes to exactly the bytes its
``iccFromXml`` writes from that XML."""

from __future__ import annotations

import subprocess

import pytest

from appear_cli.iccmax.binary import encode_file
from tests import reftools
from tests.conftest import shared_path

PROFILES = ["Calc/argbCalc", "Display/LCDDisplay", "Display/sRGB_D65_MAT", "Named/NamedColor",
            "Named/SparseMatrixNamedColor", "mcs/6ChanSelect-MID", "ICS/XYZ_int-D65_2deg-Part1",
            "PCC/Spec400_10_700-D50_2deg", "appear-golden/interp-ct5-slopes-clut5"]


@pytest.mark.parametrize("name", PROFILES)
def test_icc_to_xml_output_encodes_as_icc_from_xml(tmp_path, name):
    to_xml, from_xml = reftools.tool("iccToXml"), reftools.tool("iccFromXml")
    src = shared_path("iccmax-conformance", "binary", f"{name}.icc")
    xml, ref = tmp_path / "p.xml", tmp_path / "ref.icc"
    subprocess.run([str(to_xml), str(src), str(xml)], capture_output=True, timeout=300,
                   cwd=tmp_path, check=True)
    subprocess.run([str(from_xml), str(xml), str(ref)], capture_output=True, timeout=300,
                   cwd=tmp_path, check=True)
    data = ref.read_bytes()
    date = tuple(int.from_bytes(data[24 + 2 * i:26 + 2 * i], "big") for i in range(6))
    assert encode_file(xml, now=date) == data
