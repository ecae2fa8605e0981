"""Fuzz suite over every reader: mutated XML profiles, TIFF headers, CGATS / CSV / BiRD /
gonio tables, colour data files and element data files are read or refused with an
AppearError, never a traceback and never slowly. Seeded; the CI default is 4,000 cases (15 s of
CPU), ``make fuzz`` runs 25,000 cases per group (10^5). docs/reliability.md
holds the counts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import tifffile

from appear_cli.errors import AppearError
from tests import fuzzkit
from tests.tiffbuild import build_tiff

REPO = Path(__file__).resolve().parents[1]

# --------------------------------------------------------------------------- tables

_SPECTRA_CGATS = b"""CGATS.17
ORIGINATOR "fuzz"
NUMBER_OF_FIELDS 6
BEGIN_DATA_FORMAT
SAMPLE_ID SAMPLE_NAME SPECTRAL_NM_400 SPECTRAL_NM_500 SPECTRAL_NM_600 SPECTRAL_NM_700
END_DATA_FORMAT
NUMBER_OF_SETS 2
BEGIN_DATA
1 "white tile" 0.81 0.85 0.86 0.88
2 red 0.05 0.06 0.45 0.61
END_DATA
"""
_XYZ_CGATS = b"""CGATS.17
BEGIN_DATA_FORMAT
SAMPLE_ID XYZ_X XYZ_Y XYZ_Z
END_DATA_FORMAT
BEGIN_DATA
1 41.2 21.3 1.9
2 95.0 100.0 108.9
END_DATA
"""
_SPECTRA_ROWS = b"name,400,500,600,700\nwhite,0.81,0.85,0.86,0.88\nred,0.05,0.06,0.45,0.61\n"
_SPECTRA_COLS = b"nm;white;red\n400;0.81;0.05\n500;0.85;0.06\n600;0.86;0.45\n700;0.88;0.61\n"
_COLOUR_CSV = b"R,G,B\n0.1,0.2,0.3\n1,0,0.5\n"
_COLOUR_TXT = b"'RGB '\nicEncodeFloat\n0.1 0.2 0.3 ; a comment\n1 0 0.5\n"
_GONIO_CSV = (b"# quantity = reflectance-factor\nsample,theta_i,theta_r,CMYK_C,X,Y,Z\n"
              b"s1,45,0,0,20,21,22\ns1,45,45,0,400,420,350\ns2,30,10,100,5,6,7\n")


def _bird() -> bytes:
    keys = {k: [] for k in ("theta_i", "phi_i", "theta_r", "phi_r", "wavelength_i")}
    vals = []
    for g in [(30, 180, 30, 0), (30, 180, 10, 180)]:
        for w in range(380, 790, 40):
            for k, v in zip(("theta_i", "phi_i", "theta_r", "phi_r"), g):
                keys[k].append(v)
            keys["wavelength_i"].append(w)
            vals.append(0.1 if g[2] == 10 else 2.0)
    data = {k: {"unit": "nm" if k.startswith("w") else "deg", "values": v} for k, v in keys.items()}
    data["BRDF"] = {"unit": "sr^-1", "values": vals}
    return json.dumps({"metadata": {"sample": {"name": "tile"}}, "data": data}).encode()


def _table_readers():
    from appear_cli.io.cgats import read_cgats
    from appear_cli.io.colourdata import read_colour_data
    from appear_cli.io.gonio import read_gonio
    from appear_cli.io.spectra import has_xyz_fields, read_spectra, read_xyz

    def spectra(p):
        s = read_spectra(p)
        assert np.isfinite(s.reflectance).all()
        json.dumps(s.report, allow_nan=False)

    def xyz(p):
        has_xyz_fields(p)
        x = read_xyz(p)
        assert np.isfinite(x.xyz).all()

    def gonio(p):
        t = read_gonio(p)
        assert np.isfinite(t.xyz).all()

    return [("spectra.cgats", ".txt", _SPECTRA_CGATS, lambda p: (read_cgats(p), spectra(p))),
            ("xyz.cgats", ".txt", _XYZ_CGATS, xyz),
            ("spectra-rows.csv", ".csv", _SPECTRA_ROWS, spectra),
            ("spectra-columns.csv", ".csv", _SPECTRA_COLS, spectra),
            ("colours.csv", ".csv", _COLOUR_CSV, read_colour_data),
            ("colours.txt", ".txt", _COLOUR_TXT, read_colour_data),
            ("gonio.csv", ".csv", _GONIO_CSV, gonio),
            ("bird.json", ".json", _bird(), gonio)]


@pytest.mark.parametrize("name, suffix, seed, read", _table_readers(),
                         ids=[r[0] for r in _table_readers()])
def test_fuzz_tables(tmp_path, name, suffix, seed, read):
    path = tmp_path / f"t{suffix}"

    def reader(data: bytes):
        path.write_bytes(data)
        read(path)

    reader(seed)                                      # the seed itself is valid
    tally = fuzzkit.run(name, [seed], reader, max(1, fuzzkit.cases_for(1600) // 8))
    print(tally.summary())
    assert not tally.failures, fuzzkit.report(tally)
    assert tally.refused > 0


# --------------------------------------------------------------------------- TIFF headers

def _tiff_seeds(tmp: Path) -> list[bytes]:
    rng = np.random.default_rng(3)
    seeds = []
    for kw, dtype, shape in [(dict(), "uint8", (9, 7, 3)), (dict(tile=(16, 16)), "uint16", (20, 18, 2)),
                             (dict(planarconfig="separate"), "float32", (3, 6, 5)),
                             (dict(compression="zlib", rowsperstrip=2), "uint8", (5, 4, 1)),
                             (dict(byteorder=">"), "float64", (4, 3, 3))]:
        a = (rng.random(shape) * 200).astype(dtype)
        p = tmp / "s.tif"
        if kw.get("planarconfig") == "separate":
            tifffile.imwrite(p, a, **kw)
        else:
            tifffile.imwrite(p, a if shape[-1] > 1 else a[..., 0],
                             planarconfig="contig" if shape[-1] > 1 else None, **kw)
        seeds.append(p.read_bytes())
    seeds.append(build_tiff(8, 4, bps=16))
    seeds.append(build_tiff(40, 40, bps=8, spp=3, tile=(16, 16)))
    return seeds


def test_fuzz_tiff_headers(tmp_path):
    from appear_cli.io import tiff

    seeds = _tiff_seeds(tmp_path)
    path = tmp_path / "f.tif"

    def reader(data: bytes):
        path.write_bytes(data)
        with tiff.open_tiff(path) as r:
            r.rows(0, min(r.height, 3))
            if r.width * r.height * r.channels <= 1 << 16:
                assert r.read().shape == (r.height, r.width, r.channels)
                for _ in r.blocks(rows=2):
                    pass

    for s in seeds:
        reader(s)
    tally = fuzzkit.run("tiff", seeds, reader, fuzzkit.cases_for(1500))
    print(tally.summary())
    assert not tally.failures, fuzzkit.report(tally)


# --------------------------------------------------------------------------- XML profiles

_ELEMENTS = """
<multiProcessElementType><TagSignature>A2B1</TagSignature>
 <MultiProcessElements InputChannels="3" OutputChannels="3">
  <CurveSetElement InputChannels="3" OutputChannels="3">
   <SegmentedCurve><FormulaSegment Start="-infinity" End="+infinity" FunctionType="0">1 0 0 0</FormulaSegment></SegmentedCurve>
   <SingleSampledCurve FirstEntry="0" LastEntry="1" StorageType="0" ExtensionType="0">0 0.5 1</SingleSampledCurve>
   <SegmentedCurve><FormulaSegment Start="-infinity" End="+infinity" FunctionType="0">2.2 1 0 0</FormulaSegment></SegmentedCurve>
  </CurveSetElement>
  <MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>1 0 0 0 1 0 0 0 1</MatrixData>
   <ConstantData>0 0 0</ConstantData></MatrixElement>
  <CLutElement InputChannels="3" OutputChannels="3"><GridPoints>2 2 2</GridPoints>
   <TableData>0 0 0 0 0 1 0 1 0 0 1 1 1 0 0 1 0 1 1 1 0 1 1 1</TableData></CLutElement>
  <CalculatorElement InputChannels="3" OutputChannels="3">
   <SubElements><MatrixElement Name="m" InputChannels="1" OutputChannels="1"><MatrixData>2</MatrixData></MatrixElement></SubElements>
   <MainFunction>{ in(0,3) 0.5 mul mtx{m} 1 min in(0) if { 1 pop } else { 2 pop } out(0,3) }</MainFunction>
  </CalculatorElement>
 </MultiProcessElements>
</multiProcessElementType>
<multiProcessElementType><TagSignature>B2A1</TagSignature>
 <MultiProcessElements InputChannels="1" OutputChannels="2">
  <TintArrayElement InputChannels="1" OutputChannels="2"><float32NumberType><Data>0 1 0.5 0.25 1 0</Data></float32NumberType></TintArrayElement>
 </MultiProcessElements>
</multiProcessElementType>
"""


def _xml_seeds() -> list[bytes]:
    seeds = []
    for name in ("mid-ward.xml", "mvis-ward.xml"):
        p = REPO / "fixtures" / "golden" / name
        if p.is_file():
            seeds.append(p.read_bytes())
    base = (REPO / "fixtures" / "golden" / "mid-ward.xml").read_text()
    start, end = base.index("<Tags>") + len("<Tags>"), base.index("</Tags>")
    seeds.append((base[:start] + _ELEMENTS + base[end:]).encode())
    return seeds


def test_fuzz_xml_profiles(tmp_path):
    from appear_cli.iccmax.profile import load_profile

    path = tmp_path / "p.xml"

    def reader(data: bytes):
        path.write_bytes(data)
        prof = load_profile(path)
        for sig in sorted(prof.tags):
            if not prof.is_transform(sig):
                continue
            chain = prof.transform(sig)
            x = np.array([[0.0] * chain.n_in, [0.5] * chain.n_in, [np.nan] * chain.n_in])
            chain.apply(x.astype(np.float32))

    seeds = _xml_seeds()
    for s in seeds:
        reader(s)
    tally = fuzzkit.run("xml-profile", seeds, reader, fuzzkit.cases_for(300))
    print(tally.summary())
    assert not tally.failures, fuzzkit.report(tally)


# --------------------------------------------------------------------------- data files

_DATA_XML = [
    ('<CLutElement InputChannels="2" OutputChannels="1"><GridPoints>2 3</GridPoints>'
     '<TableData Filename="d.dat" Format="binary" FileEncoding="float"/></CLutElement>',
     np.arange(6, dtype=">f4").tobytes()),
    ('<CLutElement InputChannels="1" OutputChannels="2"><GridPoints>3</GridPoints>'
     '<TableData Filename="d.dat" Format="binary" FileEncoding="int16" Endian="little"/></CLutElement>',
     np.arange(6, dtype="<u2").tobytes()),
    ('<CLutElement InputChannels="1" OutputChannels="1"><GridPoints>4</GridPoints>'
     '<TableData Filename="d.dat" Format="text" FileEncoding="float"/></CLutElement>',
     b"0 0.25\n0.5 1e0\n"),
    ('<CurveSetElement InputChannels="1" OutputChannels="1"><SingleSampledCurve FirstEntry="0" '
     'LastEntry="1" Filename="d.dat" Format="text"/></CurveSetElement>', b"0 0.5 0.75 1"),
    ('<CurveSetElement InputChannels="1" OutputChannels="1"><SingleSampledCurve FirstEntry="0" '
     'LastEntry="1" StorageType="3" Filename="d.dat" Format="binary"/></CurveSetElement>',
     bytes(range(0, 256, 17))),
    ('<TintArrayElement InputChannels="1" OutputChannels="2"><float32NumberType>'
     '<Data Filename="d.dat" Format="binary"/></float32NumberType></TintArrayElement>',
     np.arange(8, dtype=">f4").tobytes()),
]


@pytest.mark.parametrize("index", range(len(_DATA_XML)))
def test_fuzz_element_data_files(tmp_path, index):
    from appear_cli.iccmax.mpe import parse_element
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    xml, seed = _DATA_XML[index]
    node = parse_xml_string(xml, "e.xml")
    data_file = tmp_path / "d.dat"

    def reader(data: bytes):
        data_file.write_bytes(data)
        e = parse_element(node, tmp_path)
        e.apply(np.array([[0.0] * e.n_in, [0.7] * e.n_in], np.float32))

    reader(seed)
    tally = fuzzkit.run(f"data-file-{index}", [seed], reader,
                        max(1, -(-fuzzkit.cases_for(600) // len(_DATA_XML))))
    print(tally.summary())
    assert not tally.failures, fuzzkit.report(tally)


def test_fuzz_engine_sees_failures():
    """The harness itself: a reader that raises something else than AppearError fails."""
    def reader(data):
        if b"\x00" in data:
            raise IndexError("boom")
        if data[:1] == b"x":
            raise AppearError("refused")

    tally = fuzzkit.run("self-test", [b"x1 2 3"], reader, 300)
    assert tally.refused and tally.failures and tally.cases == 300 + len(
        [f for f in tally.failures if f[2].startswith("slow")])
