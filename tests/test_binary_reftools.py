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


CAM_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<IccProfile>
  <Header>
    <PreferredCMMType></PreferredCMMType><ProfileVersion>5.00</ProfileVersion>
    <ProfileDeviceClass>mntr</ProfileDeviceClass><DataColourSpace>RGB </DataColourSpace>
    <PCS>XYZ </PCS><CreationDateTime>2026-01-01T00:00:00</CreationDateTime>
    <RenderingIntent>Relative Colorimetric</RenderingIntent>
    <PCSIlluminant><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></PCSIlluminant>
    <ProfileCreator>appr</ProfileCreator>
  </Header>
  <Tags>
    <multiLocalizedUnicodeType><TagSignature>desc</TagSignature><LocalizedText LanguageCountry="enUS"><![CDATA[cam]]></LocalizedText></multiLocalizedUnicodeType>
    <multiProcessElementType><TagSignature>A2B0</TagSignature>
      <MultiProcessElements InputChannels="3" OutputChannels="3">
        <XYZToJabElement InputChannels="3" OutputChannels="3"><ColorAppearanceParams>
          <WhitePoint><XYZNumber X="0.9642" Y="1.0000" Z="0.8249"/></WhitePoint>
          <Luminance>{La}</Luminance><BackgroundLuminance>{Yb}</BackgroundLuminance>
          <ImpactSurround>0.69</ImpactSurround><ChromaticInductionFactor>1.00</ChromaticInductionFactor>
          <AdaptationFactor>1.00</AdaptationFactor></ColorAppearanceParams></XYZToJabElement>
        <MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>0.01 0 0 0 0.01 0 0 0 0.01</MatrixData></MatrixElement>
      </MultiProcessElements></multiProcessElementType>
    <XYZType><TagSignature>wtpt</TagSignature><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></XYZType>
  </Tags>
</IccProfile>
"""


@pytest.mark.parametrize("La, Yb", [(500, 20), (0, 20), (500, 0), (-1, 20)])
def test_cam_element_viewing_conditions_run_as_the_reference(tmp_path, La, Yb):
    """A CAM element with a luminance or background luminance of 0 or below: the reference
    accepts it and prints NaN for every output; ours (XML and the binary, which is
    iccFromXml's bytes) gives the same, and the ordinary conditions agree to 1e-7."""
    import numpy as np

    from appear_cli.iccmax.cmm.chain import Chain, Link

    xml, ref_icc = tmp_path / "cam.xml", tmp_path / "ref.icc"
    xml.write_text(CAM_PROFILE.format(La=La, Yb=Yb))
    reftools.compile_xml(xml, ref_icc)
    data = ref_icc.read_bytes()
    date = tuple(int.from_bytes(data[24 + 2 * i:26 + 2 * i], "big") for i in range(6))
    assert encode_file(xml, now=date) == data
    rows = [[0.5, 0.5, 0.5], [0.2, 0.7, 0.1], [1.0, 1.0, 1.0]]
    ref = reftools.apply_named_cmm(tmp_path, "RGB ", rows, [(ref_icc, 0, {})], 3)
    for path in (xml, ref_icc):
        ours = Chain([Link(path, 0, {})]).run(np.asarray(rows, dtype=np.float32),
                                              "icEncodeFloat", "icEncodeFloat")
        assert np.array_equal(np.isnan(ours), np.isnan(ref))
        if La > 0 and Yb > 0:
            assert np.isfinite(ref).all() and np.nanmax(np.abs(ours - ref)) <= 1e-7
        else:
            assert np.isnan(ref).all()
