"""ICC.1 v2 / v4 profiles run natively (issue #11 part B): lut16Type / lut8Type codecs
(binary <-> the reference XML form), CMYK lut16 and lutAtoB/lutBtoA profiles written by our
own writer from known (affine) parameters, evaluated by our CMM and compared with the
closed form (float) and littleCMS (8-bit); Pillow's sRGB (matrix/TRC, parametric curves)
against colour-science's sRGB -> Lab."""

from __future__ import annotations

import io

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax import binary
from appear_cli.iccmax.cmm.chain import Chain, Link
from appear_cli.iccmax.profile import profile_from_tree

GRID = 5
#: CMYK -> Lab (unit encodings of the lut) = A @ cmyk + B: affine, so that n-linear and
#: tetrahedral interpolation (ours, littleCMS's) are both exact.
A2B_A = np.array([[-0.2, -0.15, -0.05, -0.5], [-0.25, 0.2, 0.0, 0.0], [-0.1, -0.1, 0.3, 0.0]])
A2B_B = np.array([0.95, 0.5, 0.5])
#: Lab (unit encodings) -> CMYK, affine.
B2A_A = np.array([[-0.9, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, 0.0, 0.8], [-0.5, 0.0, 0.0]])
B2A_B = np.array([1.0, 0.0, 0.0, 0.5])
#: The input curve of every channel of the A2B tag: x ** 1.5, tabulated.
CURVE_ENTRIES = 4096


def _grid_points(n_in: int) -> np.ndarray:
    axes = [np.linspace(0.0, 1.0, GRID)] * n_in
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n_in)


def _ints(values, top: int) -> str:
    return " ".join(str(int(v)) for v in np.floor(np.clip(values, 0, 1) * top + 0.5).ravel())


def _curves(name: str, n: int, table: np.ndarray | None, top: int) -> str:
    one = (f"<Curve>{_ints(table, top)}</Curve>" if table is not None
           else f'<Curve IdentitySize="{256 if top == 255 else 2}"/>')
    return f"<{name}>{one * n}</{name}>"


def _lut(kind: str, A, B, n_in: int, n_out: int, curve: np.ndarray | None) -> str:
    top = 255 if kind == "lut8Type" else 65535
    table = _grid_points(n_in) @ A.T + B
    if kind in ("lut8Type", "lut16Type"):
        return (f'<Channels InputChannels="{n_in}" OutputChannels="{n_out}"/>'
                + _curves("BCurves", n_in, curve, top)
                + f'<CLUT GridGranularity="{GRID}"><TableData>{_ints(table, top)}</TableData>'
                  "</CLUT>" + _curves("ACurves", n_out, None, top))
    a_curves = _curves("ACurves", n_in if kind == "lutAtoBType" else n_out, curve, top)
    b_curves = _curves("BCurves", n_out if kind == "lutAtoBType" else n_in, None, top)
    grid = " ".join([str(GRID)] * n_in)
    clut = (f"<CLUT><GridPoints>{grid}</GridPoints><TableData Precision=\"2\">"
            f"{_ints(table, top)}</TableData></CLUT>")
    return (f'<Channels InputChannels="{n_in}" OutputChannels="{n_out}"/>'
            + (a_curves + clut + b_curves if kind == "lutAtoBType" else b_curves + clut + a_curves))


def cmyk_profile_xml(kind: str = "lut16Type", version: str = "4.30") -> str:
    """A CMYK output profile (class prtr, PCS Lab) with A2B0 / B2A0 of ``kind``."""
    curve = np.linspace(0.0, 1.0, CURVE_ENTRIES if kind != "lut8Type" else 256) ** 1.5
    a2b, b2a = (kind, kind) if kind in ("lut8Type", "lut16Type") else ("lutAtoBType",
                                                                        "lutBtoAType")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<IccProfile><Header><PreferredCMMType></PreferredCMMType><ProfileVersion>{version}</ProfileVersion>
<ProfileDeviceClass>prtr</ProfileDeviceClass><DataColourSpace>CMYK</DataColourSpace>
<PCS>Lab </PCS><CreationDateTime>2026-01-01T00:00:00</CreationDateTime>
<ProfileFlags EmbeddedInFile="false" UseWithEmbeddedDataOnly="false"/>
<DeviceAttributes ReflectiveOrTransparency="reflective" GlossyOrMatte="glossy" MediaPolarity="positive" MediaColour="colour"/>
<RenderingIntent>Perceptual</RenderingIntent>
<PCSIlluminant><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></PCSIlluminant></Header>
<Tags>
<multiLocalizedUnicodeType><TagSignature>desc</TagSignature><LocalizedText LanguageCountry="enUS"><![CDATA[affine CMYK {kind}]]></LocalizedText></multiLocalizedUnicodeType>
<multiLocalizedUnicodeType><TagSignature>cprt</TagSignature><LocalizedText LanguageCountry="enUS"><![CDATA[test data]]></LocalizedText></multiLocalizedUnicodeType>
<XYZType><TagSignature>wtpt</TagSignature><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></XYZType>
<{a2b}><TagSignature>A2B0</TagSignature>{_lut(a2b, A2B_A, A2B_B, 4, 3, curve)}</{a2b}>
<{b2a}><TagSignature>B2A0</TagSignature>{_lut(b2a, B2A_A, B2A_B, 3, 4, None)}</{b2a}>
</Tags></IccProfile>"""


def complete_profile_xml(kind: str = "lut16Type", version: str = "4.30") -> str:
    """:func:`cmyk_profile_xml` with what ICC.1 clause 8 requires of an output profile:
    A2B1 / A2B2 / B2A1 / B2A2 sharing the intent-0 tags, and a gamt (lut16, Lab -> 0)."""
    x = cmyk_profile_xml(kind, version)
    for d in ("A2B", "B2A"):
        x = x.replace(f"<TagSignature>{d}0</TagSignature>", "".join(
            f"<TagSignature>{d}{i}</TagSignature>" for i in range(3)))
    gamt = _lut("lut16Type", np.zeros((1, 3)), np.zeros(1), 3, 1, None)
    return x.replace("</Tags>", f"<lut16Type><TagSignature>gamt</TagSignature>{gamt}"
                                "</lut16Type></Tags>")


def cmyk_profile_bytes(kind: str = "lut16Type", version: str = "4.30",
                       complete: bool = False) -> bytes:
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    xml = (complete_profile_xml if complete else cmyk_profile_xml)(kind, version)
    return binary.encode(parse_xml_string(xml), ".", "test", now=(2026, 1, 1, 0, 0, 0))


def _profile(data: bytes, name: str = "p.icc"):
    return profile_from_tree(binary.decode(data, name), name)


def _scale(kind: str) -> float:
    """Lab unit encoding of the lut -> v4 (internal) encoding."""
    return 65535.0 / 65280.0 if kind == "lut16Type" else 1.0


def closed_form_lab(cmyk: np.ndarray, kind: str) -> np.ndarray:
    curved = np.clip(cmyk, 0, 1) ** 1.5
    unit = np.clip(curved @ A2B_A.T + A2B_B, 0, 1) * _scale(kind)
    return np.stack([unit[:, 0] * 100.0, unit[:, 1] * 255.0 - 128.0,
                     unit[:, 2] * 255.0 - 128.0], axis=1)


def closed_form_cmyk(lab: np.ndarray, kind: str) -> np.ndarray:
    unit = np.stack([lab[:, 0] / 100.0, (lab[:, 1] + 128.0) / 255.0,
                     (lab[:, 2] + 128.0) / 255.0], axis=1) / _scale(kind)
    return np.clip(np.clip(unit, 0, 1) @ B2A_A.T + B2A_B, 0, 1)


RNG = np.random.default_rng(11)
CMYK = np.vstack([RNG.random((40, 4)), np.eye(4), np.zeros((1, 4)), np.ones((1, 4))])


# -- codecs ---------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["lut8Type", "lut16Type"])
def test_lut_codec_round_trip(kind):
    """XML -> binary -> XML -> binary is the identity, and the binary holds the tables
    where ICC.1 10.10 / 10.11 puts them."""
    data = cmyk_profile_bytes(kind)
    tree = binary.decode(data, "t")
    again = binary.encode(tree, ".", "t", now=(2026, 1, 1, 0, 0, 0))
    assert again == data
    off, size = next((o, s) for sig, o, s in _tag_table(data) if sig == b"A2B0")
    tag = data[off:off + size]
    assert tag[:4] == (b"mft1" if kind == "lut8Type" else b"mft2")
    assert tuple(tag[8:11]) == (4, 3, GRID)
    if kind == "lut16Type":
        assert int.from_bytes(tag[48:50], "big") == CURVE_ENTRIES
        assert int.from_bytes(tag[50:52], "big") == 2
        first = np.frombuffer(tag[52:52 + 2 * CURVE_ENTRIES], ">u2")
        assert first[-1] == 65535 and first[CURVE_ENTRIES // 2] == \
            int(np.floor((CURVE_ENTRIES // 2 / (CURVE_ENTRIES - 1)) ** 1.5 * 65535 + 0.5))


def _tag_table(data: bytes):
    import struct

    (n,) = struct.unpack_from(">I", data, 128)
    return [struct.unpack_from(">4sII", data, 132 + 12 * i) for i in range(n)]


def test_lut16_of_a_littlecms_profile_reads_as_the_reference_writes_it():
    """Pillow's Lab identity profile (a lut16 A2B0): our XML is what iccToXml writes
    (Channels, BCurves of IdentitySize 2, the 2x2x2 CLUT, ACurves), and encodes back to
    the same bytes."""
    ImageCms = pytest.importorskip("PIL.ImageCms")
    data = ImageCms.ImageCmsProfile(ImageCms.createProfile("LAB")).tobytes()
    tree = binary.decode(data, "lab")
    lut = next(t for t in tree.find("Tags") if t.tag == "lut16Type")
    assert [c.tag for c in lut][1:] == ["Channels", "BCurves", "CLUT", "ACurves"]
    assert [c.get("IdentitySize") for c in lut.find("BCurves")] == ["2", "2", "2"]
    assert lut.find("CLUT").get("GridGranularity") == "2"
    corners = np.array(lut.findtext("CLUT/TableData").split(), int).reshape(8, 3)
    assert np.array_equal(corners, _grid_points_n(3, 2) * 65535)
    assert binary.encode(tree, ".", "lab")[128:] == data[128:]


def _grid_points_n(n_in, g):
    axes = [np.linspace(0.0, 1.0, g)] * n_in
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n_in).astype(int)


def test_lut_codec_refusals():
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    xml = cmyk_profile_xml("lut8Type")
    bad = xml.replace('<Curve IdentitySize="256"/>', '<Curve IdentitySize="2"/>', 1)
    with pytest.raises(AppearError, match="256 entries each"):
        binary.encode(parse_xml_string(bad), ".", "t")
    bad = xml.replace(f'GridGranularity="{GRID}"', 'GridGranularity="6"', 1)
    with pytest.raises(AppearError, match="TableData has"):
        binary.encode(parse_xml_string(bad), ".", "t")
    data = bytearray(cmyk_profile_bytes("lut16Type"))
    off, size = next((o, s) for sig, o, s in _tag_table(data) if sig == b"A2B0")
    data[off + 10] = 1                                     # one grid point
    with pytest.raises(AppearError, match="grid points"):
        binary.decode(bytes(data), "t")
    data[off + 10] = GRID
    data[off + 48:off + 50] = (60000).to_bytes(2, "big")   # input entries beyond the tag
    with pytest.raises(AppearError):
        binary.decode(bytes(data), "t")


# -- evaluation ---------------------------------------------------------------------------

def _chain_lab(profile, cmyk):
    chain = Chain([Link(profile, 1)], first_input=True)
    return chain.run(cmyk, "icEncodeUnitFloat", "icEncodeValue")


@pytest.mark.parametrize("kind", ["lut16Type", "lut8Type", "lutAtoBType"])
def test_cmyk_luts_against_the_closed_form(kind):
    p = _profile(cmyk_profile_bytes(kind))
    lab = _chain_lab(p, CMYK)
    # lut8 tables hold 8-bit values (the curve and the table quantised to 1/255)
    tol = 1.3 if kind == "lut8Type" else 5e-3   # 16-bit table entries: 255 / 65535 / 2
    assert np.abs(lab - closed_form_lab(CMYK, kind)).max() < tol
    out = Chain([Link(p, 1)], first_input=False)
    cmyk = out.run(lab, "icEncodeValue", "icEncodeUnitFloat")
    assert np.abs(cmyk - closed_form_cmyk(lab, kind)).max() < (0.01 if kind == "lut8Type"
                                                                else 1e-5)


@pytest.mark.parametrize("kind", ["lut16Type", "lutAtoBType"])
def test_cmyk_luts_against_littlecms(kind):
    ImageCms = pytest.importorskip("PIL.ImageCms")
    from PIL import Image

    data = cmyk_profile_bytes(kind)
    cmyk8 = np.floor(CMYK * 255 + 0.5).astype(np.uint8)
    t = ImageCms.buildTransform(ImageCms.ImageCmsProfile(io.BytesIO(data)),
                                ImageCms.createProfile("LAB"), "CMYK", "LAB",
                                renderingIntent=1,
                                flags=ImageCms.Flags.NOWHITEONWHITEFIXUP)
    im = Image.frombytes("CMYK", (cmyk8.shape[0], 1), cmyk8.tobytes())
    lab8 = np.frombuffer(ImageCms.applyTransform(im, t).tobytes(), np.uint8).reshape(-1, 3)
    theirs = np.stack([lab8[:, 0] / 2.55, lab8[:, 1].astype(np.int8),
                       lab8[:, 2].astype(np.int8)], axis=1).astype(float)
    mine = _chain_lab(_profile(data), cmyk8 / 255.0)
    assert np.abs(mine[:, 0] - theirs[:, 0]).max() < 0.8
    assert np.abs(mine[:, 1:] - theirs[:, 1:]).max() < 1.2


def test_srgb_matrix_trc_against_colour_science_and_back():
    """Pillow's sRGB (v4 matrix/TRC, parametric curve type 3, D50-adapted colorants):
    RGB -> XYZ equals colour-science's sRGB -> XYZ (Bradford to D50) within the profile's
    s15Fixed16 rounding; XYZ -> RGB inverts it."""
    ImageCms = pytest.importorskip("PIL.ImageCms")
    import colour

    p = _profile(ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes())
    rgb = np.vstack([RNG.random((30, 3)), np.eye(3), [[0.5, 0.5, 0.5]]])
    xyz = Chain([Link(p, 1)], first_input=True).run(rgb, "icEncodeUnitFloat",
                                                        "icEncodeValue")
    ref = colour.RGB_to_XYZ(rgb, colour.RGB_COLOURSPACES["sRGB"], illuminant=np.array(
        [0.3457, 0.3585]), chromatic_adaptation_transform="Bradford", apply_cctf_decoding=True)
    assert np.abs(xyz - ref).max() < 2e-3
    back = Chain([Link(p, 1)], first_input=False).run(xyz, "icEncodeValue",
                                                         "icEncodeUnitFloat")
    assert np.abs(back - rgb).max() < 1e-4


def test_gray_trc_and_v2_gamma():
    """A gray profile (kTRC a curveType gamma 2.2 stored as u8Fixed8 563/256) and an RGB
    one with 1-entry gamma curves: Y = gray ** (563/256) times the D50 white."""
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    xml = cmyk_profile_xml().replace("CMYK</DataColourSpace>", "GRAY</DataColourSpace>")
    xml = xml.replace("<PCS>Lab </PCS>", "<PCS>XYZ </PCS>")
    start, end = xml.index("<lut16Type><TagSignature>A2B0"), xml.index("</Tags>")
    xml = xml[:start] + "<curveType><TagSignature>kTRC</TagSignature><Curve>563</Curve>" \
        "</curveType>" + xml[end:]
    p = _profile(binary.encode(parse_xml_string(xml), ".", "g"))
    gray = np.array([[0.0], [0.25], [0.5], [1.0]])
    xyz = Chain([Link(p, 1)], first_input=True).run(gray, "icEncodeUnitFloat",
                                                        "icEncodeValue")
    expected = gray ** (563 / 256) * np.array([0.9642, 1.0, 0.8249])
    assert np.abs(xyz - expected).max() < 1e-4
    back = Chain([Link(p, 1)], first_input=False).run(xyz, "icEncodeValue",
                                                         "icEncodeUnitFloat")
    assert np.abs(back - gray).max() < 1e-5


def test_parametric_curves_closed_forms_and_inverses():
    from appear_cli.iccmax.cmm.icc1 import ParametricCurve

    x = np.linspace(0, 1, 101)
    srgb = ParametricCurve(3, [2.4, 1 / 1.055, 0.055 / 1.055, 1 / 12.92, 0.04045], "t")
    ref = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)
    assert np.abs(srgb(x) - ref).max() < 1e-12
    for ftype, params in ((0, [2.2]), (1, [2.0, 1.2, -0.2]), (2, [1.8, 1.1, -0.1, 0.05]),
                          (3, [2.4, 0.9479, 0.0521, 0.0774, 0.0405]),
                          (4, [2.2, 0.95, 0.05, 0.08, 0.045, 0.01, 0.002])):
        c = ParametricCurve(ftype, params, "t")
        y = c(x)
        # the inverse recovers x wherever the curve is strictly increasing
        keep = (y > y.min() + 1e-9) & (y < y.max() - 1e-9)
        assert np.abs(c(c.inverse(y)) - y).max() < 1e-9
        assert np.abs(c.inverse(y)[keep] - x[keep]).max() < 1e-6, ftype
    with pytest.raises(AppearError, match="type 7"):
        ParametricCurve(7, [1], "t")
    with pytest.raises(AppearError, match="needs 5"):
        ParametricCurve(3, [1, 2], "t")


def test_v4_lut_profiles_validate():
    """Readable, transforms parsed with the header's channels; ICC.1 clause 8 wants the
    A2B1 / A2B2 / B2A1 / B2A2 and gamt tags these test profiles leave out."""
    from appear_cli.iccmax.validate import ERROR, validate_file

    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        for kind in ("lut16Type", "lutAtoBType"):
            path = Path(d) / f"{kind}.icc"
            path.write_bytes(cmyk_profile_bytes(kind))
            report = validate_file(path)
            errors = [f for f in report.findings if f.severity == ERROR]
            assert [f.check for f in errors] == ["tags.required"] * 2, report.lines()
            assert "A2B1" in errors[0].message and "gamt" in errors[1].message


@pytest.mark.parametrize("dtype", [np.float32, np.uint16])
def test_appear_apply_runs_a_v2_lut16_on_float_and_16_bit_tiffs(tmp_path, dtype):
    """``appear apply`` with a binary v2 lut16 profile on a float32 / 16-bit CMYK TIFF:
    float Lab output (the unit form L/100, (a+128)/255) equals the closed form."""
    import tifffile
    from click.testing import CliRunner

    from appear_cli.cli import main

    prof = tmp_path / "cmyk-v2.icc"
    prof.write_bytes(cmyk_profile_bytes("lut16Type", "2.40"))
    cmyk = RNG.random((5, 6, 4))
    data = cmyk.astype(np.float32) if dtype == np.float32 else \
        np.floor(cmyk * 65535 + 0.5).astype(np.uint16)
    tifffile.imwrite(tmp_path / "in.tif", data, photometric="separated")
    res = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "in.tif"),
                                    str(tmp_path / "out.tif"), "-q"])
    assert res.exit_code == 0, res.output
    out = tifffile.imread(tmp_path / "out.tif").reshape(-1, 3).astype(np.float64)
    unit = cmyk.reshape(-1, 4) if dtype == np.float32 else \
        np.floor(cmyk.reshape(-1, 4) * 65535 + 0.5) / 65535
    lab = closed_form_lab(unit, "lut16Type")
    want = np.stack([lab[:, 0] / 100, (lab[:, 1] + 128) / 255, (lab[:, 2] + 128) / 255], 1)
    assert np.abs(out - want).max() < 2e-5


def test_integer_tables_parse_as_the_general_reader():
    """icc1's one-pass reading of integer tables gives text_numbers' values to the bit, and
    its errors (caps, bad tokens) through the general path."""
    from appear_cli.errors import AppearError
    from appear_cli.iccmax.cmm.icc1 import _numbers
    from appear_cli.iccmax.xmlsafe import text_numbers

    rng = np.random.default_rng(2)
    texts = [" ".join(map(str, rng.integers(0, 65536, 5000).tolist())), "", " \n ",
             "007 8\t9\r\n10", "9007199254740993 18446744073709551617 1",
             "1.5 2", "-3 4", "1e3 5", "nan 1"]
    for text in texts:
        want = text_numbers(text, "w", np.float64, 10 ** 6, "this table")
        got = _numbers(text, "w", 10 ** 6)
        assert got.dtype == np.float64 and np.array_equal(got.view(np.uint64),
                                                          want.view(np.uint64)), text[:40]
    with pytest.raises(AppearError, match="at most 3"):
        _numbers("1 2 3 4", "w", 3)
    with pytest.raises(AppearError, match="bad number"):
        _numbers("1 2x 3", "w", 10)
