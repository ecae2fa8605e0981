"""The viewer page (issue #14) without a browser: packing, encoding matrix, limits, CLI errors."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.io.appearance import appearance_metadata, open_appearance, write_appearance
from appear_cli.softproof import viewer as vw
from tests.test_softproof_cli import primaries_fit, slopes_file

WHITE = (0.9642, 1.0, 0.8249)


def page_config(text: str) -> dict:
    m = re.search(r"const CONFIG = (\{.*?\});\n", text)
    return json.loads(m.group(1))


def page_data(text: str) -> str:
    m = re.search(r'<script id="appear-data" type="application/octet-stream">([^<]*)</script>', text)
    return m.group(1)


def synthetic_appearance(path, h=9, w=13, model="ward", seed=1):
    from appear_cli.brdf.models import get_model

    rng = np.random.default_rng(seed)
    m = get_model(model)
    lo, hi = np.array(m.bounds).T
    params = lo + (hi - lo) * rng.uniform(0.05, 0.6, size=(h, w, m.n_parameters))
    n = rng.normal(size=(h, w, 3)) * [0.3, 0.3, 0.0] + [0, 0, 1]
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    write_appearance(path, params.astype(np.float32), n.astype(np.float32),
                     appearance_metadata(m.name, m.parameters, WHITE, "D50", pitch_mm=0.1))
    return params, n


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_srgb_matrix_is_the_png_encoding():
    """Matrix, clip and sRGB curve as the page does them = colorimetry.xyz_to_srgb (the PNG)."""
    from appear_cli.softproof import preview_rgb8

    rng = np.random.default_rng(2)
    xyz = rng.uniform(0, 1.3, size=(5000, 3))
    for white in (WHITE, (0.9505, 1.0, 1.089), (1.0985, 1.0, 0.3558)):
        lin = np.clip(xyz @ vw.srgb_matrix(white).T, 0, 1)
        enc = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
        ours = np.rint(enc * 255).astype(int)
        ref, _ = preview_rgb8(xyz, np.asarray(white))
        assert np.abs(ours - ref).max() <= 1 and (ours != ref).mean() < 1e-3


def test_pack_round_trip_precision():
    rng = np.random.default_rng(4)
    p = np.concatenate([rng.uniform(0, 2, (7, 5, 3)), 10 ** rng.uniform(-3, 4, (7, 5, 2))], axis=-1)
    n = rng.normal(size=(7, 5, 3))
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    layout, text = vw.pack_planes({"AIB": p, "IB": p[..., ::-1]}, n)
    assert "/" not in text and "+" not in text
    planes = vw.unpack_planes(layout, text, 5, 7)
    assert [e["set"] for e in layout] == ["AIB"] * 5 + ["IB"] * 5 + ["normals"] * 3
    got = np.stack(planes[:5], axis=-1)
    np.testing.assert_allclose(got, p, rtol=2 ** -11, atol=0)          # float16: 11-bit mantissa
    np.testing.assert_allclose(np.stack(planes[5:10], -1), p[..., ::-1], rtol=2 ** -11)
    np.testing.assert_allclose(np.stack(planes[10:], -1), n, atol=1 / 65535 + 1e-12)


def test_pack_refuses_values_beyond_float16():
    from appear_cli.errors import AppearError

    with pytest.raises(AppearError, match="float16"):
        vw.pack_planes({"AIB": np.full((2, 2, 5), 1e5)}, np.zeros((2, 2, 3)))


def test_pixel_limit_counts_the_bytes():
    assert vw.pixel_limit(5) == vw.MAX_VIEWER_PIXELS                     # ward: 16 B/px, 36 MB
    assert vw.pixel_limit(9, 2) == vw.MAX_VIEWER_BYTES // 42             # ct9 with IB: 42 B/px
    assert vw.pixel_limit(9, 2) >= 1_000_000                             # a 1000 x 1000 map fits
    assert vw.pixel_limit(9, 2, max_pixels=5_000_000) == 5_000_000       # an explicit limit wins


def test_non_finite_parameter_names_the_file(tmp_path):
    from appear_cli.brdf.models import get_model

    m = get_model("ward")
    p = np.full((3, 4, 5), 0.2, np.float32)
    p[1, 2, 4] = np.nan
    n = np.zeros((3, 4, 3), np.float32)
    n[..., 2] = 1
    write_appearance(tmp_path / "a.tif", p, n, appearance_metadata("ward", m.parameters, WHITE, "D50"))
    r = run(["view", tmp_path / "a.tif", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "a.tif" in r.output and "not finite" in r.output
    assert not (tmp_path / "v.html").exists()


@pytest.mark.parametrize("w, h, limit, k", [(10, 10, 100, 1), (10, 10, 99, 2), (1000, 1000, 2_250_000, 1),
                                            (3000, 2000, 2_250_000, 2), (4000, 4000, 2_250_000, 3),
                                            (7, 1, 1, 7)])
def test_stride_for(w, h, limit, k):
    assert vw.stride_for(w, h, limit) == k
    assert -(-w // k) * -(-h // k) <= limit
    assert k == 1 or -(-w // (k - 1)) * -(-h // (k - 1)) > limit


def test_page_is_self_contained_and_holds_the_map(tmp_path):
    params, normals = synthetic_appearance(tmp_path / "a.tif", model="ct9")
    r = vw.write_viewer(tmp_path / "a.tif", tmp_path / "v.html")
    text = (tmp_path / "v.html").read_text(encoding="utf-8")
    for bad in ("http:", "https:", "//", "src=", "<link", "url(", "@import", "ftp:"):
        assert bad not in text, bad
    assert "default-src 'none'" in text          # the page may not load anything
    cfg = page_config(text)
    assert (cfg["width"], cfg["height"], cfg["stride"], cfg["model"]) == (13, 9, 1, "ct9")
    assert cfg["model_index"] == vw.SHADER_MODELS["ct9"] and cfg["sets"] == ["appearance"]
    np.testing.assert_allclose(np.reshape(cfg["srgb_matrix"], (3, 3)), vw.srgb_matrix(WHITE))
    planes = vw.unpack_planes(cfg["planes"], page_data(text), 13, 9)
    np.testing.assert_allclose(np.stack(planes[:9], -1), params, rtol=2 ** -11)
    np.testing.assert_allclose(np.stack(planes[9:], -1), normals, atol=2e-5)
    assert r["bytes"] == len(text.encode())


def test_page_is_deterministic(tmp_path):
    synthetic_appearance(tmp_path / "a.tif")
    vw.write_viewer(tmp_path / "a.tif", tmp_path / "v1.html")
    vw.write_viewer(tmp_path / "a.tif", tmp_path / "v2.html")
    assert (tmp_path / "v1.html").read_bytes() == (tmp_path / "v2.html").read_bytes()


def test_large_map_is_subsampled_and_says_so(tmp_path, capsys):
    params, normals = synthetic_appearance(tmp_path / "a.tif", h=23, w=17)
    r = run(["view", tmp_path / "a.tif", "-o", tmp_path / "v.html", "--max-pixels", 100, "-q"])
    assert r.exit_code == 0, r.output
    assert "every 3rd of 17 x 23" in r.output
    text = (tmp_path / "v.html").read_text()
    cfg = page_config(text)
    assert (cfg["stride"], cfg["width"], cfg["height"]) == (3, 6, 8)
    assert "every 3rd row and column" in cfg["note"] and "17 x 23" in cfg["note"]
    planes = vw.unpack_planes(cfg["planes"], page_data(text), 6, 8)
    np.testing.assert_allclose(np.stack(planes[:5], -1), params[::3, ::3], rtol=2 ** -11)
    assert "every 3rd row and column is shown" in r.stderr          # said on stderr even with -q


def test_read_strided_streams_like_slicing(tmp_path):
    params, normals = synthetic_appearance(tmp_path / "a.tif", h=29, w=11)
    for k in (1, 2, 4):
        info, p, n = vw.read_strided(tmp_path / "a.tif", k, rows=3)
        np.testing.assert_array_equal(p, params.astype(np.float32)[::k, ::k])
        np.testing.assert_array_equal(n, normals.astype(np.float32)[::k, ::k])


def test_view_errors_exit_2_and_write_nothing(tmp_path):
    from appear_cli.io.tiff import write_tiff

    write_tiff(tmp_path / "x.tif", np.zeros((4, 4, 3), np.float32))
    r = run(["view", tmp_path / "x.tif", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "not an appearance image" in r.output and "Traceback" not in r.output
    r = run(["view", tmp_path / "missing.tif", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "not found" in r.output
    synthetic_appearance(tmp_path / "a.tif")
    r = run(["view", tmp_path / "a.tif", "-o", tmp_path / "a.tif"])
    assert r.exit_code == 2 and "overwrite an input" in r.output
    r = run(["view", tmp_path / "a.tif", "-o", tmp_path / "nofolder" / "v.html"])
    assert r.exit_code == 2 and "folder does not exist" in r.output
    synthetic_appearance(tmp_path / "b.tif", h=5)
    r = run(["view", tmp_path / "a.tif", "--ib", tmp_path / "b.tif", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "does not match" in r.output
    synthetic_appearance(tmp_path / "c.tif", seed=9)
    r = run(["view", tmp_path / "a.tif", "--ib", tmp_path / "c.tif", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "other normals" in r.output
    r = run(["view", tmp_path / "a.tif", "-o", tmp_path / "v.png"])
    assert r.exit_code == 2 and "ending in .html" in r.output
    r = run(["view", tmp_path / "a.tif", "--light", "95,0", "-o", tmp_path / "v.html"])
    assert r.exit_code == 2 and "zenith" in r.output
    assert not (tmp_path / "v.html").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.tif", "b.tif", "c.tif", "x.tif"]


@pytest.fixture(scope="module")
def proof_files(tmp_path_factory):
    from appear_cli.io.tiff import write_tiff

    d = tmp_path_factory.mktemp("vwsp")
    fit = primaries_fit("ward")
    (d / "prim.json").write_text(json.dumps(fit))
    (d / "slopes.json").write_text(json.dumps(slopes_file(fit)))
    xyz = np.array([s["xyz_045"] for s in fit["samples"].values()]) / 100.0
    write_tiff(d / "c.tif", xyz[np.arange(8 * 6).reshape(8, 6) % 8].astype(np.float32))
    h = np.zeros((8, 6), np.float32)
    h[:, 2:] = np.arange(4) * 0.08
    write_tiff(d / "h.tif", h)
    return d, fit


def test_softproof_viewer_holds_aib_and_ib(proof_files, tmp_path):
    """--viewer with --slopes: the AIB set is the appearance TIFF, the IB set the plain
    Article V interpolation of the flat colours (an AIB without slopes, computed apart)."""
    from appear_cli.softproof import AIB

    d, fit = proof_files
    r = run(["softproof", "--color", d / "c.tif", "--height", d / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "1mm", "--primaries", d / "prim.json", "--slopes", d / "slopes.json",
             "--light", "40,180", "-o", tmp_path / "p.png", "--appearance-out", tmp_path / "a.tif",
             "--viewer", tmp_path / "v.html", "--engine", "model", "--json", tmp_path / "s.json", "-q"])
    assert r.exit_code == 0, r.output
    assert "viewer: 6 x 8 pixels, AIB and IB parameters" in r.output
    assert json.loads((tmp_path / "s.json").read_text())["viewer"]["sets"] == ["AIB", "IB"]
    text = (tmp_path / "v.html").read_text()
    cfg = page_config(text)
    assert cfg["sets"] == ["AIB", "IB"] and cfg["light"] == [40.0, 180.0] and cfg["source"] == "c.tif"
    planes = vw.unpack_planes(cfg["planes"], page_data(text), 6, 8)
    with open_appearance(tmp_path / "a.tif") as src:
        params, normals = src.read()
    np.testing.assert_allclose(np.stack(planes[:5], -1), params, rtol=2 ** -11)
    from appear_cli.io.tiff import open_tiff

    with open_tiff(d / "c.tif") as t:
        flat = t.read().reshape(-1, 3).astype(float)
    ib = AIB.from_dicts(fit, None)(flat, np.zeros(len(flat))).reshape(8, 6, 5)
    np.testing.assert_allclose(np.stack(planes[5:10], -1), ib, rtol=2 ** -11, atol=1e-7)
    # the slope adjustment changed the sloped pixels only
    assert np.abs(params[:, 3:, :3] - ib[:, 3:, :3]).max() > 1e-3
    np.testing.assert_allclose(params[:, :2], ib[:, :2], rtol=1e-5, atol=1e-7)


def test_softproof_bad_viewer_path_writes_nothing(proof_files, tmp_path):
    d, _ = proof_files
    r = run(["softproof", "--color", d / "c.tif", "--height", d / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "1mm", "--primaries", d / "prim.json", "-o", tmp_path / "p.png",
             "--viewer", tmp_path / "no" / "v.html", "--engine", "model", "-q"])
    assert r.exit_code == 2 and "folder does not exist" in r.output
    r = run(["softproof", "--color", d / "c.tif", "--height", d / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "1mm", "--primaries", d / "prim.json", "-o", tmp_path / "p.png",
             "--viewer", d / "c.tif", "--engine", "model", "-q"])
    assert r.exit_code == 2 and "overwrite an input" in r.output
    r = run(["softproof", "--color", d / "c.tif", "--height", d / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "1mm", "--primaries", d / "prim.json", "-o", tmp_path / "p.png",
             "--viewer", tmp_path / "p.png", "--engine", "model", "-q"])
    assert r.exit_code == 2 and "overwrite" in r.output
    assert list(tmp_path.iterdir()) == []
