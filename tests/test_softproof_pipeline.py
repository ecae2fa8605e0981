"""Soft-proof pipeline: wedge geometry against a closed form, streaming, bad inputs."""

import numpy as np
import pytest

from appear_cli.brdf import get_model
from appear_cli.errors import AppearError
from appear_cli.io.tiff import open_tiff, write_tiff
from appear_cli import softproof as sp

WHITE = np.array([0.9642, 1.0, 0.8249])
WARD = np.array([0.42, 0.35, 0.21, 0.06, 0.18])   # Rd_X, Rd_Y, Rd_Z, ks, m


def ward_closed_form(p, ti, tr, white=WHITE):
    """Article VI eq. 1 in reflectance factors, in-plane angles (GUIDE.md convention), degrees."""
    ti, tr = np.radians(ti), np.radians(tr)
    d = (tr - ti) / 2
    spec = p[3] * np.exp(-np.tan(d) ** 2 / p[4] ** 2) / (4 * p[4] ** 2 * np.sqrt(np.cos(ti) * np.cos(tr)))
    return np.asarray(p[:3]) + spec * white


class ConstantAIB:
    """A stand-in AIB step for tests of the streaming: Rd = the pixel XYZ, fixed ks and m."""

    model = get_model("ward")
    white = WHITE
    illuminant = "D50"
    distinct_evaluated = 0

    def __call__(self, xyz, slope):
        out = np.empty((xyz.shape[0], 5))
        out[:, :3] = xyz
        out[:, 3] = 0.06
        out[:, 4] = 0.18
        return out


@pytest.mark.parametrize("angle", [15.0, 30.0, 45.0, 60.0])
@pytest.mark.parametrize("light", [(50.0, 180.0), (65.0, 180.0), (20.0, 0.0)])
def test_wedge_faces_render_with_their_own_geometry(angle, light):
    """A ramp of known angle: the face sees the light at |theta_L -/+ a| and the view at a."""
    a = np.radians(angle)
    n = np.array([-np.sin(a), 0.0, np.cos(a)])       # rises towards +x: leans to -x
    normals = np.broadcast_to(n, (3, 4, 3))
    params = np.broadcast_to(WARD, (3, 4, 5))
    xyz = sp.render_model(get_model("ward"), params, normals, light, (0.0, 0.0), WHITE)
    # in the face's frame: light on the -x side when its azimuth is 180
    theta_l = light[0] if light[1] == 180.0 else -light[0]
    ti = theta_l - angle                               # incidence on the face (>0: -x side)
    tr = angle                                         # the vertical view, on the +x side
    assert ti > 0 or ti < 0
    if ti < 0:   # light on the +x side of the face normal: mirror the frame
        ti, tr = -ti, -tr
    expect = np.cos(np.radians(ti)) * ward_closed_form(WARD, ti, tr)
    np.testing.assert_allclose(xyz, np.broadcast_to(expect, xyz.shape), rtol=1e-10)


def test_shadowed_face_is_black():
    a = np.radians(60)
    n = np.array([np.sin(a), 0.0, np.cos(a)])          # faces +x
    xyz = sp.render_model(get_model("ward"), WARD[None], n[None], (45.0, 180.0), (0.0, 0.0), WHITE)
    np.testing.assert_array_equal(xyz, 0.0)


def _height_tif(path, h):
    write_tiff(path, np.asarray(h, np.float32))
    return path


def _xyz_tif(path, xyz):
    write_tiff(path, np.asarray(xyz, np.float32))
    return path


def test_build_appearance_streams_like_whole(tmp_path):
    rng = np.random.default_rng(3)
    h = rng.normal(size=(21, 13)).cumsum(1) * 0.01
    xyz = rng.uniform(0.05, 0.9, size=(21, 13, 3))
    colour = sp.ColourSource(_xyz_tif(tmp_path / "c.tif", xyz), WHITE)
    surface = sp.open_surface(height=_height_tif(tmp_path / "h.tif", h))
    out = tmp_path / "a.tif"
    summary = sp.build_appearance(colour, surface, out, ConstantAIB(), scale=10.0, rows=4)
    from appear_cli.io.appearance import open_appearance
    from appear_cli.softproof.normals import height_to_normals, slope_angle
    with open_appearance(out) as r:
        p, n = r.read()
    np.testing.assert_allclose(p[..., :3], xyz.astype(np.float32), rtol=1e-6)
    expect_n = height_to_normals(h.astype(np.float32), 10.0)
    np.testing.assert_allclose(n, expect_n, atol=1e-6)
    assert summary.slope_max == pytest.approx(slope_angle(expect_n).max(), abs=1e-3)
    assert summary.width == 13 and summary.height == 21


def test_render_appearance_writes_xyz_and_png(tmp_path):
    from appear_cli.io.appearance import appearance_metadata, write_appearance
    p = np.broadcast_to(WARD, (6, 5, 5)).astype(np.float32)
    n = np.zeros((6, 5, 3), np.float32)
    n[..., 2] = 1
    a = tmp_path / "a.tif"
    write_appearance(a, p, n, appearance_metadata("ward", get_model("ward").parameters, WHITE, "D50"))
    summary = sp.render_appearance(a, "45,180", "0,0", sp.ModelRenderer(get_model("ward"), WHITE),
                                   xyz_out=tmp_path / "x.tif", png_out=tmp_path / "x.png", rows=2)
    with open_tiff(tmp_path / "x.tif") as r:
        xyz = r.read()
        assert r.metadata["format"] == "appear-xyz" and r.metadata["light"] == [45.0, 180.0]
    expect = np.cos(np.radians(45)) * ward_closed_form(WARD, 45.0, 0.0)
    np.testing.assert_allclose(xyz, np.broadcast_to(expect, xyz.shape), rtol=1e-6)
    assert summary.y_mean == pytest.approx(expect[1], rel=1e-6)
    from PIL import Image
    with Image.open(tmp_path / "x.png") as im:
        assert im.size == (5, 6) and im.mode == "RGB"
        got = np.asarray(im)
    rgb, _ = sp.preview_rgb8(expect[None, None], WHITE)
    np.testing.assert_array_equal(got, np.broadcast_to(rgb[0, 0], got.shape))


def test_maps_of_different_sizes(tmp_path):
    colour = sp.ColourSource(_xyz_tif(tmp_path / "c.tif", np.full((4, 5, 3), 0.5)), WHITE)
    surface = sp.open_surface(height=_height_tif(tmp_path / "h.tif", np.zeros((4, 6))))
    with pytest.raises(AppearError, match="same size"):
        sp.build_appearance(colour, surface, tmp_path / "a.tif", ConstantAIB(), scale=1.0)
    assert not (tmp_path / "a.tif").exists()


def test_missing_pitch(tmp_path):
    colour = sp.ColourSource(_xyz_tif(tmp_path / "c.tif", np.full((4, 5, 3), 0.5)), WHITE)
    surface = sp.open_surface(height=_height_tif(tmp_path / "h.tif", np.zeros((4, 5))))
    with pytest.raises(AppearError, match="pitch"):
        sp.build_appearance(colour, surface, tmp_path / "a.tif", ConstantAIB(), scale=None)
    assert not (tmp_path / "a.tif").exists()


def test_nan_in_height_map_leaves_no_output(tmp_path):
    h = np.zeros((9, 5))
    h[7, 3] = np.nan
    colour = sp.ColourSource(_xyz_tif(tmp_path / "c.tif", np.full((9, 5, 3), 0.5)), WHITE)
    surface = sp.open_surface(height=_height_tif(tmp_path / "h.tif", h))
    with pytest.raises(AppearError, match=r"h.tif.*row 7, column 3"):
        sp.build_appearance(colour, surface, tmp_path / "a.tif", ConstantAIB(), scale=1.0, rows=3)
    assert not (tmp_path / "a.tif").exists()
    assert list(tmp_path.glob(".a.tif*")) == []


def test_rgb_colour_map_with_icc_profile(tmp_path):
    """sRGB image + an sRGB ICC profile -> XYZ D50 as colour-science computes it (8-bit Lab)."""
    import colour
    from PIL import Image, ImageCms
    icc = tmp_path / "srgb.icc"
    icc.write_bytes(ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes())
    rgb = np.array([[[255, 255, 255], [200, 30, 40], [20, 120, 220], [128, 128, 128]]], np.uint8)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    src = sp.ColourSource(tmp_path / "c.png", sp.D50_XYZ, profile=icc)
    xyz = src.rows(0, 1)
    d50 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D50"]
    ref = colour.sRGB_to_XYZ(rgb / 255.0, illuminant=d50, chromatic_adaptation_transform="Bradford")
    lab_got = colour.XYZ_to_Lab(xyz, d50)
    lab_ref = colour.XYZ_to_Lab(ref, d50)
    assert np.abs(colour.delta_E(lab_got, lab_ref, method="CIE 2000")).max() < 1.5


def test_integer_colour_map_needs_a_profile(tmp_path):
    write_tiff(tmp_path / "c.tif", np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(AppearError, match="ICC profile"):
        sp.ColourSource(tmp_path / "c.tif", WHITE)


@pytest.mark.parametrize("text", ["45", "45,0,0", "90,0", "-5,0", "a,b"])
def test_bad_directions(text):
    with pytest.raises(AppearError):
        sp.parse_direction(text)


def test_sweep():
    assert sp.parse_sweep("0:60:15") == [0.0, 15.0, 30.0, 45.0, 60.0]
    with pytest.raises(AppearError):
        sp.parse_sweep("0:90:15")    # 90 degrees is grazing
    with pytest.raises(AppearError):
        sp.parse_sweep("60:0:15")


def _fit_dict():
    from appear_cli.brdf.models import get_model
    m = get_model("ward")
    return {"format": "appear-brdf-fit", "version": 1, "model": "ward", "parameters": list(m.parameters),
            "white": list(WHITE), "illuminant": "D50", "samples": {}}


def _relief_appearance(tmp_path, h):
    rng = np.random.default_rng(11)
    xyz = rng.uniform(0.03, 0.9, size=h.shape + (3,))
    colour = sp.ColourSource(_xyz_tif(tmp_path / "c.tif", xyz), WHITE)
    surface = sp.open_surface(height=_height_tif(tmp_path / "h.tif", h))
    sp.build_appearance(colour, surface, tmp_path / "a.tif", ConstantAIB(), scale=1.0, rows=5)
    return tmp_path / "a.tif"


@pytest.mark.parametrize("encoding", ["unit", "raw"])
@pytest.mark.parametrize("light,view", [((50.0, 180.0), (10.0, 20.0)), ((20.0, 75.0), (35.0, 250.0))])
def test_profiles_render_like_the_model(tmp_path, light, view, encoding):
    """MID + MVIS-normal profiles through our CMM and engine = direct model, 1e-5 per pixel."""
    x = np.arange(16)
    h = 0.4 * np.sin(x[None, :] / 3.0) * np.cos(x[:12, None] / 2.0) + 0.3 * x[None, :]
    app = _relief_appearance(tmp_path, h)
    prof = sp.ProfileRenderer.emit(_fit_dict(), tmp_path / "profiles", encoding=encoding)
    assert prof.encoding == encoding
    a = sp.render_appearance(app, light, view, prof, xyz_out=tmp_path / "p.tif", rows=4)
    assert prof.clipped_samples == 0
    b = sp.render_appearance(app, light, view, sp.ModelRenderer(get_model("ward"), WHITE),
                             xyz_out=tmp_path / "m.tif", rows=4)
    with open_tiff(tmp_path / "p.tif") as r1, open_tiff(tmp_path / "m.tif") as r2:
        p, m = r1.read().astype(float), r2.read().astype(float)
    assert np.all(np.abs(p - m) <= 1e-5 * np.maximum(1.0, np.abs(m)))
    assert m[..., 1].max() > 0.1 and (m[..., 1] == 0).sum() < m[..., 1].size   # something lit
    assert a.engine == "profiles" and b.engine == "model"


@pytest.mark.parametrize("ti,tr", [(0.0, 45.0), (30.0, 20.0), (45.0, 45.0)])
def test_flat_relief_renders_as_the_2d_mid_mvis_workflow(tmp_path, ti, tr):
    """Flat height map: the normal-map MVIS equals the flat MVIS with env tI, tR per pixel."""
    from appear_cli.iccmax.cmm import Chain, Link
    from appear_cli.iccmax.emit import write_profile
    from appear_cli.iccmax import pcs
    from appear_cli.io.appearance import open_appearance

    app = _relief_appearance(tmp_path, np.zeros((7, 9)))
    prof = sp.ProfileRenderer.emit(_fit_dict(), tmp_path / "profiles")
    sp.render_appearance(app, (ti, 180.0), (tr, 0.0), prof, xyz_out=tmp_path / "p.tif")
    with open_tiff(tmp_path / "p.tif") as r:
        got = r.read().astype(float)
    write_profile("brdf-mid", _fit_dict(), tmp_path / "mid2d.xml", {})
    write_profile("brdf-mvis", _fit_dict(), tmp_path / "mvis2d.xml", {})
    chain = Chain([Link(str(tmp_path / "mid2d.xml")),
                   Link(str(tmp_path / "mvis2d.xml"), env={"tI": ti, "tR": tr})], first_input=True)
    with open_appearance(app) as r:
        params, normals = r.read()
    np.testing.assert_array_equal(normals[..., :2], 0.0)
    y = chain.apply_internal(params.reshape(-1, 5).astype(float))
    space, device = chain.output_space_for_encoding()
    ref = pcs.from_internal(space, "icEncodeFloat", y, device=device).reshape(got.shape)
    assert np.all(np.abs(got - ref) <= 1e-5 * np.maximum(1.0, np.abs(ref)))
    # and both equal the in-plane closed form
    expect = np.cos(np.radians(ti)) * np.stack([ward_closed_form(p, ti, tr) for p in params.reshape(-1, 5)])
    assert np.all(np.abs(got.reshape(-1, 3) - expect) <= 1e-5 * np.maximum(1.0, expect))


def test_embedded_icc_profile_is_used(tmp_path):
    from PIL import Image, ImageCms
    icc = ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes()
    rgb = np.array([[[200, 30, 40], [20, 120, 220]]], np.uint8)
    Image.fromarray(rgb).save(tmp_path / "e.png", icc_profile=icc)
    Image.fromarray(rgb).save(tmp_path / "e.tif", icc_profile=icc)
    (tmp_path / "p.icc").write_bytes(icc)
    ref = sp.ColourSource(tmp_path / "e.png", sp.D50_XYZ, profile=tmp_path / "p.icc").rows(0, 1)
    for name in ("e.png", "e.tif"):
        src = sp.ColourSource(tmp_path / name, sp.D50_XYZ)
        assert src.profile_source == "embedded"
        np.testing.assert_array_equal(src.rows(0, 1), ref)
    Image.fromarray(rgb).save(tmp_path / "bare.png")
    with pytest.raises(AppearError, match="ICC profile"):
        sp.ColourSource(tmp_path / "bare.png", sp.D50_XYZ)


@pytest.mark.parametrize("shape,block", [((37, 53), 8), ((1, 5), 1), ((300, 2001), 64)])
def test_streamed_png_reads_back_exactly(tmp_path, shape, block):
    from PIL import Image
    rng = np.random.default_rng(2)
    img = rng.integers(0, 256, size=shape + (3,), dtype=np.uint8)
    with sp.PngWriter(tmp_path / "x.png", shape[1], shape[0], thumb_side=16) as w:
        for y in range(0, shape[0], block):
            w.write(img[y:y + block])
    with Image.open(tmp_path / "x.png") as im:
        assert im.mode == "RGB"
        np.testing.assert_array_equal(np.asarray(im), img)
    np.testing.assert_array_equal(w.thumb, img[::w.step, ::w.step])
    # the rows filtered beforehand (as the soft proof's workers do) give the same file
    from appear_cli.softproof.png import filter_rows

    with sp.PngWriter(tmp_path / "y.png", shape[1], shape[0], thumb_side=16) as w:
        for y in range(0, shape[0], block):
            w.write(img[y:y + block], filter_rows(img[y:y + block]))
    assert (tmp_path / "y.png").read_bytes() == (tmp_path / "x.png").read_bytes()


def test_png_writer_incomplete_leaves_nothing(tmp_path):
    with pytest.raises(AppearError, match="rows written"):
        with sp.PngWriter(tmp_path / "x.png", 4, 4) as w:
            w.write(np.zeros((2, 4, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []


def test_unit_encoding_clips_out_of_range_samples_like_the_reference(tmp_path):
    """A parameter beyond the model's bounds is clipped at the MID (unit encoding) and counted."""
    p = np.broadcast_to(WARD, (2, 3, 5)).astype(np.float32).copy()
    p[0, 0, 3] = 1.5                        # ks beyond its bound of 1
    n = np.zeros((2, 3, 3), np.float32)
    n[..., 2] = 1
    prof = sp.ProfileRenderer.emit(_fit_dict(), tmp_path / "profiles")
    got = prof(p, n, (30.0, 180.0), (30.0, 0.0))
    assert prof.clipped_samples == 1
    clipped = p.copy()
    clipped[0, 0, 3] = 1.0
    ref = sp.render_model(get_model("ward"), clipped.astype(float), n.astype(float), (30.0, 180.0), (30.0, 0.0), WHITE)
    assert np.all(np.abs(got - ref) <= 1e-5 * np.maximum(1.0, np.abs(ref)))


@pytest.mark.parametrize("engine", ["profiles", "model"])
def test_streamed_proof_equals_the_proof_through_an_appearance_file(tmp_path, engine):
    """One light and no appearance file asked for: the blocks go from the AIB straight to the
    renderer (StreamedAppearance). The result must be the proof rendered from the appearance
    TIFF (the path taken when that file is asked for), byte for byte, summary included."""
    import json

    from tests.test_softproof_cli import primaries_fit, slopes_file

    fit = primaries_fit("ward")
    (tmp_path / "prim.json").write_text(json.dumps(fit))
    (tmp_path / "slopes.json").write_text(json.dumps(slopes_file(fit)))
    rng = np.random.default_rng(8)
    names = list(fit["samples"])
    X = np.array([fit["samples"][k]["xyz_045"] for k in names]) / 100.0
    xyz = (rng.dirichlet(np.ones(len(names)), size=12) @ X)[rng.integers(0, 12, (37, 29))]
    _xyz_tif(tmp_path / "c.tif", xyz)
    _height_tif(tmp_path / "h.tif", rng.normal(size=(37, 29)).cumsum(0) * 0.3)
    outs = {}
    for via_file in (False, True):
        d = tmp_path / ("file" if via_file else "streamed")
        d.mkdir()
        s = sp.softproof(tmp_path / "c.tif", tmp_path / "prim.json", d / "p.png", height=tmp_path / "h.tif",
                         pitch="0.1mm", height_unit="0.01mm", slopes=tmp_path / "slopes.json",
                         light="40,180", xyz_out=d / "p.tif", engine=engine, rows=8,
                         appearance_out=d / "a.tif" if via_file else None, json_out=d / "s.json")
        s["appearance"].pop("path")
        outs[via_file] = ((d / "p.png").read_bytes(), (d / "p.tif").read_bytes(),
                          json.dumps({k: v for k, v in s.items() if k not in ("profiles",)}, sort_keys=True,
                                     default=str).replace(str(d), "D"))
    assert outs[False][0] == outs[True][0]
    assert outs[False][1] == outs[True][1]
    assert outs[False][2] == outs[True][2]


def test_options_value_and_keywords_are_one_interface():
    """softproof() takes a SoftProofOptions value and/or keywords of its field names; the old
    spelling color_profile is accepted, an unknown name is refused."""
    o = sp.SoftProofOptions(light="30,0", rows=16)
    assert o.with_(view="10,20") == sp.SoftProofOptions(light="30,0", rows=16, view="10,20")
    assert sp.SoftProofOptions.from_keywords(o, color_profile="p.icc").colour_profile == "p.icc"
    assert sp.SoftProofOptions.from_keywords(None, quiet=False) == sp.SoftProofOptions(quiet=False)
    with pytest.raises(TypeError, match="lihgt"):
        sp.SoftProofOptions.from_keywords(o, lihgt="30,0")
