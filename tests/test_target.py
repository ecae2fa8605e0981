"""appear make-target: the Appendix C target against the seed's text and its own images."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.io.cgats import read_cgats
from appear_cli.target import MEDIA_WEDGE_V3, build_layout, make_target, pixel_size, render_rows
from appear_cli.target.printmodel import cmyk_to_xyz, default_primaries
from tests.conftest import shared_path

DPI = 25.0  # small and quick; the geometry tests below also run at 300 dpi


def _seed_table():
    """Table 1 of Annexure 2 parsed from the seed's text (two patches per line)."""
    lines = shared_path("seed", "000_aa53575e21a24bf1.txt").read_text(encoding="utf-8").splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("Table 1: CMYK Values of FOGRA"))
    table = {}
    for line in lines[start + 3:start + 3 + 36]:
        v = [int(x) for x in line.split()]
        table[v[0]], table[v[5]] = tuple(v[1:5]), tuple(v[6:10])
    assert sorted(table) == list(range(1, 73))
    return table


@pytest.fixture(scope="module")
def target(tmp_path_factory):
    out = tmp_path_factory.mktemp("target")
    summary = make_target(out, "both", DPI, quiet=True)
    return out, summary


def _rows(out):
    t = read_cgats(out / "target.cgats")
    f = {name: i for i, name in enumerate(t.fields)}
    return [{k: r[i] for k, i in f.items()} for r in t.rows]


def test_every_row_is_table_1(target):
    out, summary = target
    table = _seed_table()
    rows = _rows(out)
    assert len(rows) == summary["patches"] == 72 * 6  # flat, 15, 30, 45, 60 and the gloss chart
    for r in rows:
        assert tuple(float(r[f"CMYK_{c}"]) for c in "CMYK") == table[int(r["PATCH"])]
    assert [int(r["SAMPLE_ID"]) for r in rows] == list(range(1, len(rows) + 1))
    per_slope = {}
    for r in rows:
        per_slope.setdefault(float(r["SLOPE_DEG"]), []).append(int(r["PATCH"]))
    assert sorted(per_slope) == [0, 15, 30, 45, 60]
    assert sorted(per_slope[0]) == sorted(list(range(1, 73)) * 2)  # flat chart + gloss chart
    for s in (15, 30, 45, 60):
        assert sorted(per_slope[s]) == list(range(1, 73))
    assert {tuple(v) for v in MEDIA_WEDGE_V3} == set(table.values())


def test_cmyk_image_at_each_patch_centre(target):
    out, _ = target
    with tifffile.TiffFile(out / "target-cmyk.tif") as tf:
        page = tf.pages[0]
        img = page.asarray()
        assert page.photometric == tifffile.PHOTOMETRIC.SEPARATED and img.dtype == np.uint8 and img.shape[2] == 4
        assert page.tags["XResolution"].value == (25, 1) and page.tags["ResolutionUnit"].value == 2  # inch
    pitch = 25.4 / DPI
    for r in _rows(out):
        i, j = int(float(r["Y_MM"]) / pitch), int(float(r["X_MM"]) / pitch)
        got = img[i, j].astype(float) / 255.0 * 100.0
        assert np.allclose(got, [float(r[f"CMYK_{c}"]) for c in "CMYK"], atol=0.2), r
    assert (img[0, 0] == 0).all()  # the margin is bare substrate


def test_slope_from_the_height_map_at_each_patch_centre(target):
    out, _ = target
    with tifffile.TiffFile(out / "target-height.tif") as tf:
        h = tf.pages[0].asarray()
        assert h.dtype == np.float32 and h.ndim == 2
    pitch = 25.4 / DPI
    assert h.max() == pytest.approx(10.0, abs=10.0 * math.tan(math.radians(60)) * pitch)
    for r in _rows(out):
        i, j = int(float(r["Y_MM"]) / pitch), int(float(r["X_MM"]) / pitch)
        gy = (float(h[i + 1, j]) - float(h[i - 1, j])) / (2 * pitch)
        gx = (float(h[i, j + 1]) - float(h[i, j - 1])) / (2 * pitch)
        slope = math.degrees(math.atan(math.hypot(gx, gy)))
        assert slope == pytest.approx(float(r["SLOPE_DEG"]), abs=0.5), r


def test_height_map_is_what_softproof_reads(target):
    import json

    from appear_cli.softproof.normals import parse_length
    from appear_cli.softproof.sources import HeightSource

    out, summary = target
    with tifffile.TiffFile(out / "target-height.tif") as tf:
        meta = json.loads(tf.pages[0].description)
    assert parse_length(meta["pitch"]) == pytest.approx(25.4 / DPI)
    assert parse_length(meta["height_unit"]) == 1.0 and meta["unit"] == "mm"
    src = HeightSource(out / "target-height.tif")
    try:
        assert (src.width, src.height) == (summary["width"], summary["height"])
    finally:
        src.close()


@pytest.mark.parametrize("dpi", [20.0, 72.5, 300.0])
def test_sizes_in_mm_follow_appendix_c_at_any_dpi(dpi):
    """Patch and wedge sizes measured on the rendered pixels (one row or column through each
    centre), within one pixel of Appendix C's: 27 mm per patch along a 324 mm wedge, face depths
    10 / tan(slope) (37.3, 17.3, 10, 5.77 mm), flat patches 27 mm, gloss patches 25 x 15 mm."""
    lay = build_layout("both")
    pitch = 25.4 / dpi
    W, H = pixel_size(lay, dpi)
    assert W == pytest.approx(lay.width_mm / pitch, abs=1) and H == pytest.approx(lay.height_mm / pitch, abs=1)
    depth = {15.0: 37.3, 30.0: 17.3, 45.0: 10.0, 60.0: 5.77}
    seen = set()
    for p in lay.patches:
        key = (p.element, p.slope_deg)
        if key in seen:
            continue
        seen.add(key)
        x, y = p.centre
        i, j = int(y / pitch), int(x / pitch)
        cmyk_row, h_row = render_rows(lay, dpi, i, i + 1)
        label_row = cmyk_row[0]
        same = np.all(label_row == label_row[j], axis=1)
        run = _run_length(same, j)
        want_x = 25.0 if p.element == "gloss" else 27.0
        assert run * pitch == pytest.approx(want_x, abs=pitch + 1e-9), key
        # along y, in the centre column: a flat patch by its CMYK; a face (both faces of a prism
        # carry the same colours) by the relief, from the foot to the highest pixel or back
        blocks = [render_rows(lay, dpi, k, min(H, k + 512)) for k in range(0, H, 512)]
        col = np.concatenate([c[:, j] for c, _ in blocks])
        hcol = np.concatenate([h[:, j] for _, h in blocks])
        if p.slope_deg == 0:
            run_y = _run_length(np.all(col == col[i], axis=1), i)
            want_y = 15.0 if p.element == "gloss" else 27.0
            assert run_y * pitch == pytest.approx(want_y, abs=pitch + 1e-9), key
        else:
            up = hcol > 0
            a = i - _run_length(up[:i + 1][::-1], 0) + 1
            b = a + _run_length(up[a:], 0) - 1
            ridge = a + int(np.argmax(hcol[a:b + 1]))
            face = (ridge - a + 1) if i <= ridge else (b - ridge)
            assert face * pitch == pytest.approx(depth[p.slope_deg], abs=1.5 * pitch + 0.05), key
    assert len(seen) == 6
    # a wedge: 324 mm of relief along x
    pr = lay.prisms[0]
    i = int(0.5 * (pr.y0 + pr.y_ridge) / pitch)
    _, h_row = render_rows(lay, dpi, i, i + 1)
    assert (h_row[0] > 0).sum() * pitch == pytest.approx(324.0, abs=pitch)


def _run_length(mask, k):
    a = k
    while a > 0 and mask[a - 1]:
        a -= 1
    b = k
    while b + 1 < len(mask) and mask[b + 1]:
        b += 1
    return b - a + 1


def test_sixty_degree_wedge_is_ten_mm_high():
    """Issue #16's decision: the 60 degree wedge is 10 mm high and 5.77 mm deep (Appendix C's
    'height 0.577 cm, depth 1 cm' would be a 30 degree slope)."""
    lay = build_layout("wedges", "45,60")
    pr = lay.prisms[0]
    assert pr.y1 - pr.y_ridge == pytest.approx(10.0 / math.tan(math.radians(60)))
    assert pr.heights(np.array([pr.y_ridge - 1e-9]))[0] == pytest.approx(10.0)
    single = build_layout("wedges", "60").prisms[0]  # without its partner: a single 60 degree face
    assert single.y_ridge - single.y0 == pytest.approx(5.7735, abs=1e-4) and single.y1 == single.y_ridge


def test_outputs_deterministic_and_cli(tmp_path):
    r1 = CliRunner().invoke(main, ["make-target", "-o", str(tmp_path / "a"), "--dpi", "15", "--layout", "gloss",
                                   "-q"])
    r2 = CliRunner().invoke(main, ["make-target", "-o", str(tmp_path / "b"), "--dpi", "15", "--layout", "gloss",
                                   "-q"])
    assert r1.exit_code == 0 and r2.exit_code == 0, r1.output + r2.output
    assert "72 patches" in r1.output
    for name in ("target-cmyk.tif", "target-height.tif", "target.cgats", "target-preview.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


@pytest.mark.parametrize("args, words", [
    (["--slopes", "0,20"], "not one of Appendix C's slopes"),
    (["--slopes", "x"], "is not a number"),
    (["--dpi", "5"], "--dpi must lie in"),
])
def test_user_mistakes(tmp_path, args, words):
    out = tmp_path / "t"
    r = CliRunner().invoke(main, ["make-target", "-o", str(out), "-q", *args])
    assert r.exit_code == 2 and words in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_output_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("keep")
    r = CliRunner().invoke(main, ["make-target", "-o", str(f), "-q", "--dpi", "10"])
    assert r.exit_code == 2 and "is a file" in r.output and f.read_text() == "keep"
    from appear_cli.errors import AppearError

    with pytest.raises(AppearError, match="not a folder"):
        make_target(f, dpi=10, quiet=True)
    assert f.read_text() == "keep"


def test_print_model_closed_forms():
    """Solids give the primaries; n = 1 is the Demichel-weighted mean; 50 % cyan with n = 2 is
    ((sqrt(W) + sqrt(C)) / 2)^2; 100 % black gives the black solid whatever the CMY."""
    P = default_primaries()
    solids = {"W": (0, 0, 0, 0), "C": (100, 0, 0, 0), "M": (0, 100, 0, 0), "Y": (0, 0, 100, 0),
              "B": (100, 100, 0, 0), "G": (100, 0, 100, 0), "R": (0, 100, 100, 0), "K": (100, 100, 100, 0)}
    for name, v in solids.items():
        assert np.allclose(cmyk_to_xyz(v, P), P[name])
    c, m, y = 0.3, 0.6, 0.2
    w = {"W": (1 - c) * (1 - m) * (1 - y), "C": c * (1 - m) * (1 - y), "M": (1 - c) * m * (1 - y),
         "Y": (1 - c) * (1 - m) * y, "B": c * m * (1 - y), "G": c * (1 - m) * y, "R": (1 - c) * m * y, "K": c * m * y}
    assert np.allclose(cmyk_to_xyz((30, 60, 20, 0), P, n=1), sum(w[k] * P[k] for k in w))
    assert np.allclose(cmyk_to_xyz((50, 0, 0, 0), P), ((np.sqrt(P["W"]) + np.sqrt(P["C"])) / 2) ** 2)
    assert np.allclose(cmyk_to_xyz((10, 40, 70, 100), P), P["K"])
