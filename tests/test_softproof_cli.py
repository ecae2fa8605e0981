"""`appear softproof` end to end: flat = 2D workflow, profiles = model, bad inputs exit 2."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.io.tiff import open_tiff, write_tiff
from tests.softproof_inputs import primaries_fit, slopes_file, write_proof_inputs  # noqa: F401 (imported from here by other tests)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("sp")
    h = np.zeros((12, 10), np.float32)
    h[:, 4:] = np.arange(6) * 0.3          # a ramp of atan(0.3 * s) after column 4
    write_proof_inputs(d, h, seed=5)
    write_tiff(d / "flat.tif", np.zeros((12, 10), np.float32))
    return d


def run(args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_bad_sizes_exit_2(files, tmp_path):
    write_tiff(tmp_path / "h.tif", np.zeros((12, 11), np.float32))
    r = run(["softproof", "--color", files / "c.tif", "--height", tmp_path / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "0.1mm", "--primaries", files / "prim.json", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 2 and "same size" in r.output
    assert not (tmp_path / "p.png").exists()


def test_missing_pitch_exit_2(files, tmp_path):
    r = run(["softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--height-unit", "1mm",
             "--primaries", files / "prim.json", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 2 and "--pitch" in r.output and "Traceback" not in r.output


def test_nan_height_exit_2(files, tmp_path):
    h = np.zeros((12, 10), np.float32)
    h[3, 7] = np.nan
    write_tiff(tmp_path / "h.tif", h)
    r = run(["softproof", "--color", files / "c.tif", "--height", tmp_path / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "1mm", "--primaries", files / "prim.json", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 2 and "row 3, column 7" in r.output
    assert not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("bad,match", [(["--pitch", "0.1"], "unit"), (["--light", "95,0"], "zenith"),
                                       (["--sweep", "0:60"], "START:STOP:STEP")])
def test_bad_options_exit_2(files, tmp_path, bad, match):
    args = ["softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
            "--height-unit", "1mm", "--primaries", files / "prim.json", "-o", tmp_path / "p.png", "-q"]
    i = args.index(bad[0]) if bad[0] in args else len(args)
    if bad[0] in args:
        args[i + 1] = bad[1]
    else:
        args += bad
    r = run(args)
    assert r.exit_code == 2 and match in r.output


def _proof(files, tmp_path, height, engine, light="45,180", view="0,0", slopes=True, name="p"):
    args = ["softproof", "--color", files / "c.tif", "--height", height, "--pitch", "0.1mm",
            "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--light", light, "--view", view,
            "-o", tmp_path / f"{name}.png", "--xyz-out", tmp_path / f"{name}.tif",
            "--appearance-out", tmp_path / f"{name}-app.tif", "--engine", engine, "-q",
            "--profile-dir", tmp_path / "profiles"]
    if slopes:
        args += ["--slopes", files / "slopes.json"]
    r = run(args)
    assert r.exit_code == 0, r.output
    with open_tiff(tmp_path / f"{name}.tif") as t:
        return t.read().astype(np.float64)


def test_profiles_equal_model_evaluation(files, tmp_path):
    """The rendering through the emitted MID/MVIS profiles equals the Python model to 1e-5."""
    a = _proof(files, tmp_path, files / "h.tif", "profiles", light="50,180", view="10,20", name="a")
    b = _proof(files, tmp_path, files / "h.tif", "model", light="50,180", view="10,20", name="b")
    assert np.abs(a - b).max() < 1e-5
    assert a[..., 1].max() > 0.05


def test_flat_height_map_equals_the_flat_2d_workflow(files, tmp_path):
    """Flat relief: each pixel renders as the flat MID + MVIS (env tI, tR) profiles give it."""
    from appear_cli.iccmax.emit import write_profile
    from appear_cli.iccmax.profile import load_profile
    from appear_cli.io.appearance import open_appearance

    got = _proof(files, tmp_path, files / "flat.tif", "profiles", light="30,180", view="20,0", name="f")
    fit = json.loads((files / "prim.json").read_text())
    write_profile("brdf-mid", fit, tmp_path / "mid2d.xml", {})
    write_profile("brdf-mvis", fit, tmp_path / "mvis2d.xml", {})
    with open_appearance(tmp_path / "f-app.tif") as r:
        params, normals = r.read()
    np.testing.assert_array_equal(normals[..., 2], 1.0)
    mid = load_profile(tmp_path / "mid2d.xml").transform("A2M0")
    mvis = load_profile(tmp_path / "mvis2d.xml").transform("M2B0")
    mcs = mid.apply(params.reshape(-1, 5))
    ref = np.asarray(mvis.apply(mcs, env={"tI": 30.0, "tR": 20.0}), np.float64).reshape(got.shape)
    assert np.abs(got - ref).max() < 1e-5


def test_sweep_writes_images_and_contact_sheet(files, tmp_path):
    r = run(["softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--slopes", files / "slopes.json",
             "--sweep", "0:60:30", "--engine", "model", "-o", tmp_path / "s.png", "-q"])
    assert r.exit_code == 0, r.output
    for z in (0, 30, 60):
        assert (tmp_path / f"s_L{z}.png").is_file()
    assert (tmp_path / "s_sheet.png").is_file()
    assert "contact sheet" in r.output


def test_same_input_same_bytes(files, tmp_path):
    _proof(files, tmp_path, files / "h.tif", "model", name="d1")
    _proof(files, tmp_path, files / "h.tif", "model", name="d2")
    for suffix in (".png", ".tif", "-app.tif"):
        assert (tmp_path / f"d1{suffix}").read_bytes() == (tmp_path / f"d2{suffix}").read_bytes()


def _aib_and_mixtures(files, n: int, seed: int):
    """The exact slope-adjusted AIB of the test primaries, and ``n`` random mixtures of their
    45:0 XYZ (Y = 1) with the generator that drew them (for the slopes drawn next)."""
    from appear_cli import softproof as sp
    fit = json.loads((files / "prim.json").read_text())
    aib = sp.AIB.from_dicts(fit, slopes_file(fit))
    rng = np.random.default_rng(seed)
    X = np.array([fit["samples"][k]["xyz_045"] for k in fit["samples"]]) / 100.0
    return aib, rng.dirichlet(np.ones(8) * 0.5, size=n) @ X, rng


def test_aib_table_agrees_with_exact(files, tmp_path):
    """The sampled AIB table against the exact AIB: the 45:0 colours within 1 Delta E00."""
    from appear_cli import softproof as sp
    aib, xyz, rng = _aib_and_mixtures(files, 3000, 9)
    table = sp.AIBTable(aib, points=33)
    c = table.check(xyz, rng.uniform(0, 60, 3000))
    assert c["n"] == 3000 and c["de00_mean"] < 0.5 and c["de00_p95"] < 1.0
    # at the nodes the table is exact
    node = np.array([[table.xyz_max[0] * (10 / 32) ** 3, table.xyz_max[1] * (20 / 32) ** 3,
                      table.xyz_max[2] * (5 / 32) ** 3]]) / 100.0
    np.testing.assert_allclose(table(node, np.array([15.0])), aib(node, np.array([15.0])), rtol=1e-3, atol=1e-6)


def test_aib_table_evaluates_only_the_nodes_pixels_touch(files):
    """The table is filled lazily: the nodes evaluated are those of the cells the pixels fall
    in, each node's value is the exact AIB's at it (as a whole-table evaluation gives it, byte
    for byte), and lookups equal those of a table evaluated whole beforehand."""
    from appear_cli import softproof as sp
    aib, xyz, rng = _aib_and_mixtures(files, 5000, 12)
    lazy = sp.AIBTable(aib, points=17)
    slope = rng.uniform(0, 60, 5000)
    got = np.concatenate([lazy(xyz[:2500], slope[:2500]), lazy(xyz[2500:], slope[2500:])])
    n_nodes = len(lazy.table)
    assert 0 < lazy.distinct_evaluated < n_nodes // 2        # a fraction of the 17^3 x S nodes
    done = np.flatnonzero(~np.isnan(lazy.table[:, 0]))
    assert len(done) == lazy.distinct_evaluated
    # the whole table the direct way: every node, one call
    g, ns = lazy.g, len(lazy.slopes)
    Xn, Yn, Zn, S = np.meshgrid(lazy._nodes[:, 0], lazy._nodes[:, 1], lazy._nodes[:, 2], lazy.slopes,
                                indexing="ij")
    flat = np.stack([Xn.ravel(), Yn.ravel(), Zn.ravel()], axis=-1)
    whole = np.asarray(aib._interpolate(aib._adjust(flat, S.ravel())), dtype=np.float64)
    assert whole[done].tobytes() == lazy.table[done].tobytes()
    full = sp.AIBTable(aib, points=17)
    full._prepare(np.arange(len(full._cell_done)).reshape(g, g, g, -1)[:-1, :-1, :-1].ravel())
    assert full.distinct_evaluated == n_nodes
    assert full(xyz, slope).tobytes() == got.tobytes()


def test_auto_picks_table_for_continuous_tone(files, tmp_path):
    g = np.linspace(0.05, 0.8, 12 * 70).reshape(12, 70)
    xyz = np.stack([g, g * 1.02, g * 0.8], -1)[:, :10]
    xyz = xyz + np.linspace(0, 0.01, 120).reshape(12, 10)[..., None]  # 120 distinct colours
    write_tiff(tmp_path / "c.tif", xyz.astype(np.float32))
    args = ["softproof", "--color", tmp_path / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
            "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--slopes", files / "slopes.json",
            "--engine", "model", "-o", tmp_path / "p.png", "-q"]
    r = run(args)
    assert r.exit_code == 0 and "AIB: exact, colour map has 120 colours" in r.output
    r = run(args + ["--aib", "table", "--aib-points", "17", "-o", tmp_path / "q.png"])
    assert r.exit_code == 0 and "AIB: table" in r.output and "17^3 x" in r.output


@pytest.mark.parametrize("name,convention,tol", [("n.tif", "directx", 5e-5), ("n.png", "opengl", 1e-2)])
def test_normals_out_round_trips(files, tmp_path, name, convention, tol):
    from appear_cli.io.appearance import open_appearance
    from appear_cli.softproof import NormalSource
    r = run(["softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--engine", "model",
             "--normal-convention", convention, "--normals-out", tmp_path / name,
             "--appearance-out", tmp_path / "a.tif", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 0, r.output
    with open_appearance(tmp_path / "a.tif") as a:
        _, n = a.read()
    with NormalSource(tmp_path / name, convention) as src:
        back = src.rows(0, src.height)
    np.testing.assert_allclose(back, n, atol=tol)
    assert n[..., 0].min() < -0.1            # the ramp leans to -x
    # and the same map as a relief input gives the same appearance normals
    r = run(["softproof", "--color", files / "c.tif", "--normal-map", tmp_path / name,
             "--normal-convention", convention, "--primaries", files / "prim.json", "--engine", "model",
             "--appearance-out", tmp_path / "b.tif", "-o", tmp_path / "q.png", "-q"])
    assert r.exit_code == 0, r.output
    with open_appearance(tmp_path / "b.tif") as b:
        _, n2 = b.read()
    np.testing.assert_allclose(n2, n, atol=tol)


@pytest.mark.parametrize("light", [(50.0, 180.0), (25.0, 0.0)])
def test_wedge_relief_faces_render_by_the_closed_form(files, tmp_path, light):
    """Appendix C wedges as a height map, through the whole proof (profiles): each face pixel
    equals Ward's closed form (Article VI eq. 1) at the face's own in-plane angles."""
    from appear_cli.demo.run import FACE_ANGLES, wedge_relief
    from appear_cli.io.appearance import open_appearance
    relief = wedge_relief(0.5, 0.05)
    h, w = relief.labels.shape
    fit = json.loads((files / "prim.json").read_text())
    X = np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]) / 100.0
    write_tiff(tmp_path / "c.tif", np.broadcast_to(X[1], (h, w, 3)).astype(np.float32))
    write_tiff(tmp_path / "h.tif", relief.height_mm.astype(np.float32))
    r = run(["softproof", "--color", tmp_path / "c.tif", "--height", tmp_path / "h.tif", "--pitch", "0.05mm",
             "--height-unit", "1mm", "--primaries", files / "prim.json", "--slopes", files / "slopes.json",
             "--light", f"{light[0]},{light[1]}", "--view", "0,0", "--xyz-out", tmp_path / "x.tif",
             "--appearance-out", tmp_path / "a.tif", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 0, r.output
    with open_tiff(tmp_path / "x.tif") as t:
        xyz = t.read().astype(np.float64)
    with open_appearance(tmp_path / "a.tif") as a:
        params, _ = a.read()
    white = np.asarray(fit["white"])
    phi_l = light[0] if light[1] == 180.0 else -light[0]     # signed, towards -x
    for lab, angle in FACE_ANGLES.items():
        phi_n = angle if lab in (1, 3) else -angle          # rising faces lean to -x
        ti, tr = phi_l - phi_n, phi_n - 0.0
        if ti < 0:
            ti, tr = -ti, -tr
        m = relief.labels == lab
        p = params[m].astype(np.float64)
        if ti >= 90 or abs(tr) >= 90:
            np.testing.assert_array_equal(xyz[m], 0.0)
            continue
        t_i, t_r = np.radians(ti), np.radians(tr)
        d = (t_r - t_i) / 2
        spec = p[:, 3] * np.exp(-np.tan(d) ** 2 / p[:, 4] ** 2) / (4 * p[:, 4] ** 2 * np.sqrt(np.cos(t_i) * np.cos(t_r)))
        expect = np.cos(t_i) * (p[:, :3] + spec[:, None] * white)
        assert np.all(np.abs(xyz[m] - expect) <= 2e-5 * np.maximum(1.0, expect)), (lab, ti, tr)


def test_png_height_maps_8_and_16_bit(files, tmp_path):
    """A 16-bit and an 8-bit PNG height map give the normals of the same heights."""
    from PIL import Image
    from appear_cli.io.appearance import open_appearance
    from appear_cli.softproof.normals import height_to_normals
    h = (np.arange(10)[None, :] * 20 + np.arange(12)[:, None] * 3).astype(np.uint16)
    Image.fromarray(h.astype(np.uint16)).save(tmp_path / "h16.png")
    Image.fromarray(h.astype(np.uint8)).save(tmp_path / "h8.png")
    for name in ("h16.png", "h8.png"):
        r = run(["softproof", "--color", files / "c.tif", "--height", tmp_path / name, "--pitch", "0.1mm",
                 "--height-unit", "2um", "--primaries", files / "prim.json", "--engine", "model",
                 "--appearance-out", tmp_path / f"{name}.tif", "-o", tmp_path / f"{name}.png", "-q"])
        assert r.exit_code == 0, r.output
        with open_appearance(tmp_path / f"{name}.tif") as a:
            _, n = a.read()
        np.testing.assert_allclose(n, height_to_normals(h, 0.002 / 0.1), atol=1e-6)


def test_output_onto_an_input_is_refused(files, tmp_path):
    import shutil
    shutil.copy(files / "c.tif", tmp_path / "c.tif")
    before = (tmp_path / "c.tif").read_bytes()
    r = run(["softproof", "--color", tmp_path / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--engine", "model",
             "--appearance-out", tmp_path / "c.tif", "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 2 and "overwrite an input" in r.output
    assert (tmp_path / "c.tif").read_bytes() == before
    assert not (tmp_path / "p.png").exists()



@pytest.mark.parametrize("option", ["--json", "--xyz-out", "--appearance-out", "--normals-out"])
def test_a_bad_secondary_output_leaves_no_preview(files, tmp_path, option):
    """Every output is checked before the first is written: a missing --json folder (checked only
    after the render before) leaves no PNG behind."""
    r = CliRunner().invoke(main, [str(a) for a in [
        "softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
        "--height-unit", "0.1mm", "--primaries", files / "prim.json", "-o", tmp_path / "p.png",
        option, tmp_path / "missing" / "x.tif", "-q"]])
    assert r.exit_code == 2, r.output
    assert f"Error: {tmp_path / 'missing'}: output folder does not exist" in r.output
    assert "Traceback" not in r.output and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad,match", [({"format": "other"}, "format"), ({"slopes_deg": [15, 30]}, "include 0")])
def test_bad_slopes_file_exit_2(files, tmp_path, bad, match):
    fit = json.loads((files / "prim.json").read_text())
    s = dict(slopes_file(fit), **bad)
    if "slopes_deg" in bad:
        s["white"], s["black"] = s["white"][:2], s["black"][:2]
    (tmp_path / "s.json").write_text(json.dumps(s))
    r = run(["softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
             "--height-unit", "0.1mm", "--primaries", files / "prim.json", "--slopes", tmp_path / "s.json",
             "-o", tmp_path / "p.png", "-q"])
    assert r.exit_code == 2 and match in r.output and "s.json" in r.output


def test_exact_aib_equals_the_brdf_areas_aib_path(files):
    """Memoised, value-grouped AIB = appear_cli.brdf.slope.aib on the same pixels (Article VIII)."""
    from appear_cli import softproof as sp
    from appear_cli.brdf.slope import aib as brdf_aib
    fit = json.loads((files / "prim.json").read_text())
    slopes = slopes_file(fit)
    step = sp.AIB.from_dicts(fit, slopes)
    rng = np.random.default_rng(4)
    X = np.array([fit["samples"][n]["xyz_045"] for n in fit["samples"]]) / 100.0
    pal = rng.dirichlet(np.ones(8), size=20) @ X
    for block in range(3):                       # later blocks hit the memo
        xyz = pal[rng.integers(0, 20, 4000)]
        slope = rng.choice([0.0, 15.0, 22.5, 45.0, 60.0], 4000) + rng.integers(0, 3, 4000) * sp.SLOPE_QUANTUM
        got = step(xyz, slope)
        q = np.rint(xyz * 100 / sp.XYZ_QUANTUM) * sp.XYZ_QUANTUM
        ref = brdf_aib(q, np.rint(slope / sp.SLOPE_QUANTUM) * sp.SLOPE_QUANTUM, slopes, fit)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
    assert step.distinct_evaluated < 3 * 4000


def test_unknown_model_in_primaries_names_the_file(files, tmp_path):
    fit = json.loads((files / "prim.json").read_text())
    fit["model"] = "zzz"
    (tmp_path / "prim.json").write_text(json.dumps(fit))
    r = CliRunner().invoke(main, [str(a) for a in [
        "softproof", "--color", files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
        "--height-unit", "0.1mm", "--primaries", tmp_path / "prim.json", "-o", tmp_path / "p.png", "-q"]])
    assert r.exit_code == 2, r.output
    assert f"Error: {tmp_path / 'prim.json'}: unknown BRDF model 'zzz'" in r.output and "Traceback" not in r.output
    assert [p.name for p in tmp_path.iterdir()] == ["prim.json"]


def test_colour_and_color_spellings_are_one_option(files, tmp_path):
    """--colour (British, as the project's names) and --color (kept for scripts) are one option."""
    outs = []
    for flag in ("--colour", "--color"):
        out = tmp_path / f"{flag.strip('-')}.png"
        r = run(["softproof", flag, files / "c.tif", "--height", files / "h.tif", "--pitch", "0.1mm",
                 "--height-unit", "1mm", "--primaries", files / "prim.json", "-o", out, "-q"])
        assert r.exit_code == 0, r.output
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
