"""Chain construction: tag choice, directions, MCS routing, littleCMS for ICC v2/v4."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import Chain, Link, apply_profiles
from appear_cli.io import tiff
from tests.conftest import shared_path


def _p(*parts):
    return shared_path("iccmax-conformance", "profiles", *parts)


@pytest.mark.parametrize("intent,tag", [(1, "D2B3"), (3, "D2B3"), (13, "A2B3"), (11, "A2B3"), (0, "D2B3"),
                                        (93, "A2B3"), (103, "D2B3")])
def test_tag_choice_follows_the_reference(intent, tag):
    chain = Chain([Link(_p("SpecRef", "SixChanCameraRef.xml"), intent)], src_space="6CLR")
    assert chain.xforms[0].tag == tag


@pytest.mark.parametrize("arg, decoded", [
    (None, (None, "colour", True)), (0, (0, "colour", True)), (3, (3, "colour", True)),
    (13, (3, "colour", False)), (-13, (3, "colour", False)), (92, (2, "colorimetric", True)),
    (101, (1, "spectral", True)), (43, (3, "colour", True)), (80, (0, "mcs", True)),
    (1013, (3, "colour", False)), (100003, (3, "colour", True)), (1093, (3, "colorimetric", True))])
def test_intent_argument_decoded_as_the_reference_reads_it(arg, decoded):
    """intent + 10 x kind, the thousands (luminance / sub-profile flags) dropped, as
    CIccCfgProfileSequence::fromArgs does; 1 = no D2Bx/B2Dx, 4 = BPC hint (a colour lookup);
    other kinds are IccCmm.h's icXformLutType: 8 MCS, 9 colorimetric, 10 spectral (the
    reference's usage text: '90 + Intent - Colorimetric Only', '100 + Intent - Spectral Only')."""
    from appear_cli.iccmax.cmm.spaces import decode_intent

    assert decode_intent(arg) == decoded


@pytest.mark.parametrize("arg", [22, 30, 33, 53, 63, 73, 1023, 113])
def test_unsupported_lookup_kind_is_refused(arg):
    """Preview (2x), gamut (30, 33), the BRDF lookups (5x-7x) and unknown kinds: refused."""
    with pytest.raises(AppearError, match=f"intent {arg}: lookup kind {arg % 1000 // 10}( \\([a-zA-Z ]+\\))? is not supported"):
        Chain([Link(_p("SpecRef", "SixChanCameraRef.xml"), arg)], src_space="6CLR")


def test_reverse_direction_picks_b2a():
    chain = Chain([Link(_p("Calc", "argbCalc.xml"), 1)], src_space="XYZ ")
    x = chain.xforms[0]
    assert (x.tag, x.is_input, chain.n_in, chain.n_out) == ("B2A1", False, 3, 3)


def test_mcs_route_by_name_with_defaults():
    chain = Chain([Link(_p("mcs", "6ChanSelect-MID.xml")), Link(_p("mcs", "18ChanWithSpots-MVIS.xml"))])
    route = next(s.step for s in chain.stages if s.kind == "pcs")
    mid = chain.xforms[0].profile.channel_names()
    mvis = chain.xforms[1].profile.channel_names()
    for i, j in enumerate(route.index):
        if j >= 0:
            assert mid[j] == mvis[i]
        else:
            assert mvis[i] not in mid
    assert (route.index >= 0).sum() == len(set(mid) & set(mvis))
    assert (chain.n_in, chain.n_out) == (6, 3)


def test_env_is_per_link():
    """The 18-channel MVIS profile reads bkgX/Y/Z; giving them changes only that profile."""
    mvis = _p("mcs", "18ChanWithSpots-MVIS.xml")
    x = np.full((1, 18), 0.3)
    plain = Chain([Link(mvis)]).run(x)
    d65 = Chain([Link(mvis, env={"bkgX": 0.9505, "bkgY": 1.0, "bkgZ": 1.089})]).run(x)
    assert np.abs(plain - d65).max() > 1e-5
    # the profile's own defaults (D50 background) equal giving them explicitly
    d50 = Chain([Link(mvis, env={"bkgX": 0.964246, "bkgY": 1.0, "bkgZ": 0.824679})]).run(x)
    np.testing.assert_allclose(d50, plain, atol=1e-6)


def test_link_profile_cannot_follow(tmp_path):
    with pytest.raises(AppearError, match="device link"):
        Chain([Link(_p("Calc", "argbCalc.xml"), 1), Link(_p("Display", "GrayGSDF.xml"), 0)])


def test_strip_and_tiled_inputs_give_the_same_pixels(tmp_path):
    rng = np.random.default_rng(4)
    img = rng.random((40, 50, 18)).astype(np.float32)
    a, b = tmp_path / "a.tif", tmp_path / "b.tif"
    tiff.write_tiff(a, img)
    tiff.write_tiff(b, img, tile=(16, 32), compression="zlib")
    mvis = _p("mcs", "18ChanWithSpots-MVIS.xml")
    apply_profiles([(mvis, {})], a, tmp_path / "oa.tif", block_rows=7)
    apply_profiles([(mvis, {})], b, tmp_path / "ob.tif")
    with tiff.open_tiff(tmp_path / "oa.tif") as ra, tiff.open_tiff(tmp_path / "ob.tif") as rb:
        np.testing.assert_array_equal(ra.read(), rb.read())
        direct = Chain([Link(mvis)]).run(img.reshape(-1, 18)).reshape(40, 50, 3)
        np.testing.assert_allclose(ra.read(), direct, rtol=0, atol=0)


def test_icc_v4_through_littlecms(tmp_path):
    """sRGB -> sRGB through littleCMS (cmm='lcms'; the native CMM is the default, see
    tests/test_icc1.py) is the identity within one 8-bit step."""
    from PIL import ImageCms

    prof = tmp_path / "srgb.icc"
    prof.write_bytes(ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes())
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    src, out = tmp_path / "in.tif", tmp_path / "out.tif"
    tiff.write_tiff(src, img)
    result = apply_profiles([(prof, {}), (prof, {})], src, out, cmm="lcms")
    assert result["dst"] == "RGB "
    with tiff.open_tiff(out) as r:
        got = r.read()
    assert np.abs(got.astype(int) - img.astype(int)).max() <= 1
    with pytest.raises(AppearError, match="8-bit RGB"):
        tiff.write_tiff(tmp_path / "f.tif", img.astype(np.float32))
        apply_profiles([(prof, {}), (prof, {})], tmp_path / "f.tif", tmp_path / "o2.tif",
                       cmm="lcms")


@pytest.mark.parametrize("tag, article, first", [("c2sp", "a", True), ("s2cp", "an", False)])
def test_non_standard_conditions_without_their_conversion_tag(tmp_path, tag, article, first):
    """A profile under illuminant A (the kit's PCC profile) joined to a D50 one needs its c2sp
    (leaving) or s2cp (entering) tag: without it the chain is refused, naming the file."""
    import re

    custom = _p("PCC", "Lab_int-IllumA_2deg-MAT.xml")
    std = _p("PCC", "Lab_int-D50_2deg.xml")
    cut = tmp_path / f"no-{tag}.xml"
    cut.write_text(re.sub(rf"<multiProcessElementType>\s*<TagSignature>{tag}</TagSignature>.*?"
                          "</multiProcessElementType>", "", custom.read_text(), flags=re.S))
    labels = [s.label for s in Chain([Link(custom, 3), Link(std, 3)]).stages]
    assert "PCS matrix" in labels   # with the tag: the c2sp conversion runs
    with pytest.raises(AppearError, match=f"{cut}: non-standard connection conditions without "
                                          f"{article} {tag} tag"):
        Chain([Link(cut, 3), Link(std, 3)] if first else [Link(std, 3), Link(cut, 3)])


def test_lookup_kind_codes_are_the_references():
    """The kinds keep the reference's numbers (IccCmmConfig.cpp, IccCmm.h's icXformLutType);
    only the project's own names are spelled British (issue #17 item 7)."""
    from appear_cli.iccmax.cmm.spaces import LUT_KINDS

    assert LUT_KINDS == {0: "colour", 1: "colour-only", 4: "colour-bpc", 8: "mcs", 9: "colorimetric",
                         10: "spectral"}
