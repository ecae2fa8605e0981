"""ICC profiles embedded in TIFF images (issue #11 part B): io.tiff reads and writes tag
34675; ``appear apply --embed`` / ``--use-embedded`` / ``--cmm``; softproof's colour map
through its embedded profile, natively. Profiles: Pillow's sRGB (v4 matrix/TRC) and the
affine CMYK lut profiles of tests.test_icc1 (closed forms)."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.io.tiff import TiffWriter, open_tiff
from tests.test_icc1 import closed_form_cmyk, closed_form_lab, cmyk_profile_bytes, \
    cmyk_profile_xml

ImageCms = pytest.importorskip("PIL.ImageCms")
D50_XY = np.array([0.3457, 0.3585])
RNG = np.random.default_rng(34675)
RGB16 = (RNG.random((6, 7, 3)) * 65535).astype(np.uint16)


def _srgb() -> bytes:
    return ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes()


def _run(*args):
    return CliRunner().invoke(main, ["apply", *map(str, args), "-q"])


def test_tiff_icc_tag_round_trip(tmp_path):
    data = _srgb()
    with TiffWriter(tmp_path / "a.tif", 7, 6, 3, np.uint16, icc_profile=data) as w:
        w.write(RGB16)
    with TiffWriter(tmp_path / "b.tif", 7, 6, 3, np.uint16) as w:
        w.write(RGB16)
    with open_tiff(tmp_path / "a.tif") as r:
        assert r.icc_profile == data and np.array_equal(r.read(), RGB16)
    with open_tiff(tmp_path / "b.tif") as r:
        assert r.icc_profile is None
    # an independent reader sees the same tag (UNDEFINED bytes)
    with tifffile.TiffFile(tmp_path / "a.tif") as t:
        assert bytes(t.pages.first.tags[34675].value) == data


def _inputs(tmp_path):
    srgb = tmp_path / "srgb.icc"
    srgb.write_bytes(_srgb())
    cmyk = tmp_path / "cmyk.icc"
    cmyk.write_bytes(cmyk_profile_bytes("lut16Type"))
    tifffile.imwrite(tmp_path / "in.tif", RGB16, photometric="rgb", iccprofile=_srgb())
    tifffile.imwrite(tmp_path / "plain.tif", RGB16, photometric="rgb")
    return srgb, cmyk


def test_use_embedded_and_embed_16_bit(tmp_path):
    """in.tif (16-bit RGB, sRGB embedded) -> CMYK lut16 (v4): the same pixels as naming
    the sRGB profile, the CMYK profile embedded, photometric 'separated'; float output
    equals colour-science's sRGB -> Lab D50 followed by the lut's closed form."""
    import colour

    srgb, cmyk = _inputs(tmp_path)
    res = _run("--use-embedded", cmyk, tmp_path / "in.tif", tmp_path / "e.tif", "--embed")
    assert res.exit_code == 0, res.output
    res = _run(srgb, cmyk, tmp_path / "plain.tif", tmp_path / "p.tif")
    assert res.exit_code == 0, res.output
    with tifffile.TiffFile(tmp_path / "e.tif") as t:
        page = t.pages.first
        assert bytes(page.tags[34675].value) == cmyk.read_bytes()
        assert page.photometric == 5 and page.dtype == np.uint16
        embedded = page.asarray()
    assert np.array_equal(embedded, tifffile.imread(tmp_path / "p.tif"))
    res = _run("--use-embedded", cmyk, tmp_path / "in.tif", tmp_path / "f.tif",
               "--encoding", "float32")
    assert res.exit_code == 0, res.output
    got = tifffile.imread(tmp_path / "f.tif").reshape(-1, 4)
    xyz = colour.RGB_to_XYZ(RGB16.reshape(-1, 3) / 65535.0, colour.RGB_COLOURSPACES["sRGB"],
                            illuminant=D50_XY, chromatic_adaptation_transform="Bradford",
                            apply_cctf_decoding=True)
    lab = colour.XYZ_to_Lab(xyz, D50_XY)
    assert np.abs(got - closed_form_cmyk(lab, "lut16Type")).max() < 2e-3


def test_embedded_xml_profile_is_its_binary_encoding(tmp_path):
    from appear_cli.iccmax import binary

    srgb, _ = _inputs(tmp_path)
    xml = tmp_path / "cmyk.xml"
    xml.write_text(cmyk_profile_xml("lutAtoBType"))
    res = _run(srgb, xml, tmp_path / "plain.tif", tmp_path / "x.tif", "--embed")
    assert res.exit_code == 0, res.output
    with open_tiff(tmp_path / "x.tif") as r:
        assert r.icc_profile == binary.encode_file(xml)
    first = (tmp_path / "x.tif").read_bytes()
    assert _run(srgb, xml, tmp_path / "plain.tif", tmp_path / "x.tif", "--embed").exit_code == 0
    assert (tmp_path / "x.tif").read_bytes() == first          # deterministic


def test_embedding_refusals(tmp_path):
    srgb, cmyk = _inputs(tmp_path)
    res = _run("--use-embedded", cmyk, tmp_path / "plain.tif", tmp_path / "o.tif")
    assert res.exit_code == 2 and "no embedded ICC profile" in res.output
    assert not (tmp_path / "o.tif").exists()
    csv = tmp_path / "c.csv"
    csv.write_text("R,G,B\n0.1,0.2,0.3\n")
    res = _run(srgb, csv, tmp_path / "o.csv", "--embed")
    assert res.exit_code == 2 and "--embed writes the profile into a TIFF" in res.output
    assert not (tmp_path / "o.csv").exists()
    res = _run(srgb, tmp_path / "plain.tif", tmp_path / "o.tif", "--embed",
               "--scheduler", "local")
    assert res.exit_code == 2 and "--embed is not available with --scheduler" in res.output
    res = _run(srgb, tmp_path / "plain.tif", tmp_path / "o.tif", "--cmm", "argyll")
    assert res.exit_code == 2 and "--cmm is native or lcms" in res.output
    assert "Traceback" not in res.output


def test_native_and_littlecms_agree_on_8_bit(tmp_path):
    """--cmm lcms keeps littleCMS (8-bit only) as a cross-check of the native CMM."""
    srgb, cmyk = _inputs(tmp_path)
    rgb8 = (RGB16 >> 8).astype(np.uint8)
    tifffile.imwrite(tmp_path / "in8.tif", rgb8, photometric="rgb")
    assert _run(srgb, cmyk, tmp_path / "in8.tif", tmp_path / "n.tif").exit_code == 0
    res = _run("--cmm", "lcms", srgb, cmyk, tmp_path / "in8.tif", tmp_path / "l.tif")
    assert res.exit_code == 0, res.output
    native = tifffile.imread(tmp_path / "n.tif").astype(int)
    lcms = tifffile.imread(tmp_path / "l.tif").astype(int)
    assert native.shape == lcms.shape == (6, 7, 4)
    assert np.abs(native - lcms).max() <= 3


def test_softproof_colour_map_through_its_embedded_cmyk_profile(tmp_path):
    """A 16-bit CMYK colour map with the lut16 profile embedded: XYZ rows are the closed
    form's Lab -> XYZ D50 (no 8-bit step)."""
    import colour

    from appear_cli.softproof import sources

    cmyk = (RNG.random((3, 5, 4)) * 65535).astype(np.uint16)
    tifffile.imwrite(tmp_path / "c.tif", cmyk, photometric="separated",
                     iccprofile=cmyk_profile_bytes("lut16Type"))
    src = sources.ColourSource(tmp_path / "c.tif", sources.D50_XYZ)
    assert src.profile_source == "embedded"
    xyz = src.rows(0, 3).reshape(-1, 3)
    lab = closed_form_lab(cmyk.reshape(-1, 4) / 65535.0, "lut16Type")
    ref = colour.Lab_to_XYZ(lab, colour.XYZ_to_xy(np.array([0.9642, 1.0, 0.8249])))
    assert np.abs(xyz - ref).max() < 1e-3
