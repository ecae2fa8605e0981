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


#: A v2 profile with the ICC.1 types of binary/types_icc1.py and types_basic.py.
V2_XML = """<?xml version="1.0" encoding="UTF-8"?>
<IccProfile>
  <Header>
    <PreferredCMMType>lcms</PreferredCMMType>
    <ProfileVersion>2.10</ProfileVersion>
    <ProfileDeviceClass>mntr</ProfileDeviceClass>
    <DataColourSpace>RGB </DataColourSpace>
    <PCS>XYZ </PCS>
    <CreationDateTime>2020-01-02T03:04:05</CreationDateTime>
    <ProfileFlags EmbeddedInFile="false" UseWithEmbeddedDataOnly="false"/>
    <DeviceAttributes ReflectiveOrTransparency="reflective" GlossyOrMatte="glossy" MediaPolarity="positive" MediaColour="colour"/>
    <RenderingIntent>Perceptual</RenderingIntent>
    <PCSIlluminant><XYZNumber X="0.9642" Y="1" Z="0.8249"/></PCSIlluminant>
    <ProfileCreator>appr</ProfileCreator>
  </Header>
  <Tags>
    <profileDescriptionTag><textDescriptionType><TextData><![CDATA[Test v2 profile]]></TextData><Unicode><![CDATA[Test v2 profile]]></Unicode></textDescriptionType></profileDescriptionTag>
    <calibrationDateTimeTag><dateTimeType><DateTime>2024-03-05T01:02:03</DateTime></dateTimeType></calibrationDateTimeTag>
    <measurementTag><measurementType><StandardObserver>CIE 1931 (two degree) standard observer</StandardObserver><MeasurementBacking X="0.1" Y="0.2" Z="0.3"/><Geometry>Geometry 0-45 or 45-0</Geometry><Flare>Flare 100</Flare><StandardIlluminant>Illuminant D65</StandardIlluminant></measurementType></measurementTag>
    <viewingConditionsTag><viewingConditionsType><IlluminantXYZ X="19.6" Y="20.3" Z="16.8"/><SurroundXYZ X="3.9" Y="4" Z="3.3"/><IllumType>Illuminant D50</IllumType></viewingConditionsType></viewingConditionsTag>
    <chromaticityTag><chromaticityType><Colorant>ITU-R BT.709</Colorant><Channel x="0.64" y="0.33"/><Channel x="0.3" y="0.6"/><Channel x="0.15" y="0.06"/></chromaticityType></chromaticityTag>
    <copyrightTag><textType><TextData><![CDATA[none]]></TextData></textType></copyrightTag>
  </Tags>
</IccProfile>
"""


def test_icc1_types_round_trip_without_raw_tags():
    from appear_cli.iccmax.binary import decode, encode
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    data = encode(parse_xml_string(V2_XML))
    tree = decode(data, "v2.icc")
    assert tree.find("Tags/PrivateType") is None
    assert {el.tag for el in tree.find("Tags")} >= {"textDescriptionType", "dateTimeType",
                                                    "measurementType", "viewingConditionsType",
                                                    "chromaticityType", "textType"}
    assert encode(tree) == data
    assert data[8] == 2 and not any(data[84:100])     # v2 without an ID: none written


def test_icc1_types_encode_as_icc_from_xml(tmp_path):
    from_xml = reftools.tool("iccFromXml")
    xml, ref = tmp_path / "v2.xml", tmp_path / "ref.icc"
    xml.write_text(V2_XML, encoding="utf-8")
    subprocess.run([str(from_xml), str(xml), str(ref)], capture_output=True, timeout=300,
                   cwd=tmp_path)
    assert encode_file(xml) == ref.read_bytes()
