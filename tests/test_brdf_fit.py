"""Fitting: recovery of known parameters, noise, output format, CLI, determinism."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli import colorimetry
from appear_cli.brdf import synthetic
from appear_cli.brdf.fit import fit_sample, fit_table, region_stats
from appear_cli.brdf.geometry import inplane_vectors
from appear_cli.brdf.models import get_model
from appear_cli.cli import main
from appear_cli.io.gonio import read_gonio

WHITE = colorimetry.white_xyz("D65", "10")


def _sample(model, k, **kw):
    ss = synthetic.generate(model, **kw)
    rows = ss.sample_index == k
    L, V = inplane_vectors(ss.theta_i[rows], ss.theta_r[rows])
    return ss, L, V, ss.xyz[rows]


@pytest.mark.parametrize("model,k", [("ward", 0), ("ward", 7), ("ct5", 1), ("blinn-phong", 2)])
def test_recovers_known_parameters_noiseless(model, k):
    ss, L, V, xyz = _sample(model, k)
    r = fit_sample(model, L, V, xyz, WHITE, starts=2)
    assert r.objective < 0.01                     # mean dE00 (the criterion)
    assert r.de00.max() < 0.01
    np.testing.assert_allclose(r.values, ss.params[k], rtol=2e-3)
    assert r.converged and r.iterations > 0


def test_lafortune_recovers_lobe():
    ss, L, V, xyz = _sample("lafortune", 3)
    r = fit_sample("lafortune", L, V, xyz, WHITE, starts=1)
    assert r.objective < 0.01
    t = ss.params[3]
    np.testing.assert_allclose(r.values[:4], t[:4], rtol=2e-3)
    # the lobe depends on Cxy / max(|Cxy|, Cz) and n only (the normalisation removes the scale)
    assert r.values[4] / max(abs(r.values[4]), r.values[5]) == pytest.approx(t[4] / max(abs(t[4]), t[5]), abs=2e-3)
    assert r.values[6] == pytest.approx(t[6], rel=5e-3)


@pytest.mark.parametrize("k", [0, 1, 7])
def test_ct7_reproduces_data(k):
    """ct7 (staged from ct5): the data to dE00 < 0.01 and what they determine firmly on the seed's
    grid: the diffuse colour (1 - ks) Rd, the lobe width m and the specular amplitude ks F0; ks and
    F0 alone are told apart only by the Fresnel rise at wide angles (docs/brdf.md), which noiseless
    data resolve too."""
    ss, L, V, xyz = _sample("ct7", k)
    r = fit_sample("ct7", L, V, xyz, WHITE, starts=1)
    assert r.objective < 0.01 and r.de00.max() < 0.01
    t, v = ss.params[k], r.values
    np.testing.assert_allclose((1 - v[3]) * v[:3], (1 - t[3]) * t[:3], rtol=2e-3)
    assert v[4] == pytest.approx(t[4], rel=2e-3)
    assert v[3] * v[5] == pytest.approx(t[3] * t[5], rel=2e-3)
    assert v[3] == pytest.approx(t[3], rel=1e-2) and v[5] == pytest.approx(t[5], rel=1e-2)


@pytest.mark.parametrize("k", [1, 5])
def test_ct9_recovers_two_lobes(k):
    """ct9 (staged from ct7, from ct5) with one start: the data to dE00 < 0.01, the diffuse colour
    (1 - ks)(1 - ks2) Rd, both lobes' widths, the sharper first, and their amplitude ratio ks2 / ks
    (F is shared, so the ratio is what the data fix)."""
    ss, L, V, xyz = _sample("ct9", k)
    r = fit_sample("ct9", L, V, xyz, WHITE, starts=1)
    assert r.objective < 0.01 and r.de00.max() < 0.01
    t, v = ss.params[k], r.values
    assert v[4] < v[8]                                         # the sharper lobe first
    np.testing.assert_allclose((1 - v[3]) * (1 - v[7]) * v[:3], (1 - t[3]) * (1 - t[7]) * t[:3], rtol=2e-3)
    assert v[4] == pytest.approx(t[4], rel=5e-3)
    assert v[8] == pytest.approx(t[8], rel=2e-2)
    assert v[7] / v[3] == pytest.approx(t[7] / t[3], rel=2e-2)


def test_staged_start_is_the_simpler_fit():
    """The staged start of ct7 is ct5's projected fit with F0 = 1 (ct7 equals ct5 there), so on ct5
    data it already reproduces the data; ct9's starts add a wider second lobe (m2 = 2 m, 4 m)."""
    from appear_cli.brdf.fit import SampleObjective, _Count, _staged_starts

    ss, L, V, xyz = _sample("ct5", 2)
    f7 = SampleObjective(get_model("ct7"), L, V, xyz, WHITE)
    s7 = _staged_starts(get_model("ct7"), f7, 4000, 1e-7, _Count())
    assert [s[5] for s in s7] == [1.0, 0.04] and all(s[6] == 5.0 for s in s7)
    np.testing.assert_allclose(s7[0][:5], ss.params[2], rtol=1e-3)
    assert f7(s7[0]) < 0.01
    f9 = SampleObjective(get_model("ct9"), L, V, xyz, WHITE)
    s9 = _staged_starts(get_model("ct9"), f9, 4000, 1e-7, _Count())
    assert len(s9) == 2
    np.testing.assert_allclose([s[8] / s[4] for s in s9], [2.0, 4.0])


def test_noise_degrades_gracefully():
    """Objective grows with the noise, parameters stay close (fixed noise seed)."""
    errs, objs = [], []
    for s in (0.0, 0.005, 0.02):
        ss, L, V, xyz = _sample("ward", 1, noise_rel=s, seed=7)
        r = fit_sample("ward", L, V, xyz, WHITE, starts=1)
        objs.append(r.objective)
        errs.append(np.abs(r.values - ss.params[1]) / ss.params[1])
    assert objs[0] < objs[1] < objs[2]
    assert objs[2] < 2.0
    assert errs[1].max() < 0.05 and errs[2].max() < 0.15


def test_radiance_form():
    """With --radiance the model XYZ is cos(theta_i) times the reflectance factor (the seed's form)."""
    ss, L, V, xyz = _sample("ward", 0)
    xyz_rad = xyz * L[:, 2:3]
    r = fit_sample("ward", L, V, xyz_rad, WHITE, starts=1, radiance=True)
    assert r.objective < 0.01
    np.testing.assert_allclose(r.values, ss.params[0], rtol=2e-3)


def test_region_stats():
    s = region_stats([1.0, 2.0, 3.0, 10.0], np.array(["diffuse", "diffuse", "near_specular", "specular"]))
    assert s["diffuse"] == {"mean": 1.5, "median": 1.5, "max": 2.0}
    assert s["specular"]["max"] == 10.0
    assert s["all"]["mean"] == 4.0
    assert region_stats([1.0], np.array(["diffuse"]))["specular"] is None


def test_fit_output_format(tmp_path):
    ss = synthetic.generate("ward")
    p = tmp_path / "g.csv"
    p.write_text(synthetic.to_csv(ss, xyz_only=True))
    t = read_gonio(p)
    res, fits = fit_table(t, "ward", starts=1, samples=["W", "K"])
    assert res["model"] == "ward"
    assert res["parameters"] == ["Rd_X", "Rd_Y", "Rd_Z", "ks", "m"]
    assert res["convention"] == "guide" and res["illuminant"] == "D65" and res["observer"] == "10"
    np.testing.assert_allclose(res["white"], WHITE / 100)
    s = res["samples"]["W"]
    assert set(s) >= {"values", "objective", "iterations", "converged", "de00", "xyz_045"}
    assert set(s["de00"]) == {"all", "diffuse", "near_specular", "specular"}
    assert set(s["de00"]["all"]) == {"mean", "median", "max"}
    # xyz_045: the model at incidence 45, view 0, Y = 100; equals the measured 45:0 here
    np.testing.assert_allclose(s["xyz_045"], s["xyz_045_measured"], rtol=1e-4)
    mdl = get_model("ward")
    np.testing.assert_allclose(s["xyz_045"], 100 * mdl.evaluate_inplane(np.array(s["values"]), 45, 0, WHITE / 100))


def test_cli_fit_plots_and_determinism(tmp_path):
    run = CliRunner()
    g = tmp_path / "g.csv"
    r = run.invoke(main, ["synth-gonio", "-o", str(g), "--model", "ct5", "--primaries-only", "--truth",
                          str(tmp_path / "truth.json")])
    assert r.exit_code == 0, r.output
    outs = []
    for k in range(2):
        out = tmp_path / f"fit{k}.json"
        args = ["fit-brdf", str(g), "-m", "ct5", "--starts", "1", "--sample", "C", "-o", str(out), "-q"]
        if k == 0:
            args += ["--plots", str(tmp_path / "plots")]
        r = run.invoke(main, args)
        assert r.exit_code == 0, r.output
        outs.append(json.loads(out.read_text()))
    assert (tmp_path / "plots" / "C_luminance.png").stat().st_size > 1000
    assert (tmp_path / "plots" / "C_patches.png").stat().st_size > 1000
    outs[0].pop("plots")
    assert outs[0] == outs[1]
    truth = json.loads((tmp_path / "truth.json").read_text())
    np.testing.assert_allclose(outs[0]["samples"]["C"]["values"], truth["samples"]["C"]["values"], rtol=2e-3)



@pytest.mark.parametrize("args, message", [
    (["--truth", "{tmp}/missing/truth.json"], "missing: output folder does not exist"),
    (["--truth", "{tmp}/g.csv"], "g.csv: --truth names the same file as --output"),
    (["--noise-rel", "-0.1"], "--noise-rel: the noise sigma must be a finite number >= 0, got -0.1"),
    (["--noise-abs", "nan"], "--noise-abs: the noise sigma must be a finite number >= 0, got nan"),
])
def test_cli_synth_gonio_bad_options_write_nothing(tmp_path, args, message):
    """A bad --truth path or noise sigma: exit 2, no gonio table left behind (both files or neither)."""
    r = CliRunner().invoke(main, ["synth-gonio", "-o", str(tmp_path / "g.csv"), "--primaries-only",
                                  *[a.format(tmp=tmp_path) for a in args]])
    assert r.exit_code == 2, r.output
    assert message in r.output and r.output.startswith("Error: ") and "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []


def _abc_gonio(material):
    """Gonio XYZ of a MERL material from its published Low et al. 2012 ABC fit (not one of our
    models): rf = kd + F(ior, v.h) D G / (ci co), D = A / (1 + B (1 - cos h))^C, on the seed grid;
    linear sRGB to XYZ with colour-science."""
    import csv

    import colour

    from tests.conftest import shared_path

    path = shared_path("data", "brdf", "djbrdf_sgd_abc_merl100", "abc_low2012_merl100.csv")
    with open(path, newline="") as fh:
        row = next(r for r in csv.DictReader(fh) if r["material"] == material)
    kd = np.array([float(row[k]) for k in ("kd_r", "kd_g", "kd_b")])
    A = np.array([float(row[k]) for k in ("A_r", "A_g", "A_b")])
    B, C, eta = float(row["B"]), float(row["C"]), float(row["ior"])
    ti, tr = synthetic.seed_geometries()
    L, V = inplane_vectors(ti, tr)
    H = (L + V) / np.linalg.norm(L + V, axis=1, keepdims=True)
    ci, co, ch, vh = L[:, 2], V[:, 2], H[:, 2], (V * H).sum(1)
    G = np.minimum(1, np.minimum(2 * ch * co / vh, 2 * ch * ci / vh))
    g = np.sqrt(eta ** 2 - 1 + vh ** 2)
    F = 0.5 * ((g - vh) / (g + vh)) ** 2 * (1 + ((vh * (g + vh) - 1) / (vh * (g - vh) + 1)) ** 2)
    D = A[None] / (1 + B * (1 - ch[:, None])) ** C
    rgb = kd[None] + (F * G / (ci * co))[:, None] * D
    cs = colour.RGB_COLOURSPACES["sRGB"]
    xyz = 100 * colour.RGB_to_XYZ(rgb, cs, illuminant=cs.whitepoint, apply_cctf_decoding=False)
    white = 100 * colour.RGB_to_XYZ(np.ones(3), cs, illuminant=cs.whitepoint, apply_cctf_decoding=False)
    return ti, tr, L, V, xyz, white


@pytest.mark.parametrize("material", ["red-plastic", "yellow-plastic"])
def test_fits_of_a_published_merl_model(material):
    """The fitter on data it was not made from: the diffuse colour is held (mean dE00 < 1.6
    at the diffuse geometries) and the Fresnel model ct7 fits better than Ward."""
    from appear_cli.brdf.geometry import region_of

    ti, tr, L, V, xyz, white = _abc_gonio(material)
    reg = region_of(ti, tr)
    res = {m: fit_sample(m, L, V, xyz, white, starts=1) for m in ("ward", "ct7")}
    for m, r in res.items():
        assert region_stats(r.de00, reg)["diffuse"]["mean"] < 1.6, (m, region_stats(r.de00, reg))
    assert res["ct7"].objective < res["ward"].objective
    assert res["ct7"].objective < 1.0


def test_scaled_amplitude_start_finds_the_broad_lobe():
    """On the MERL white-fabric ABC gonio Ward's dE00 optimum is the broad lobe at the bound m = 1
    (mean dE00 0.1425); the least-squares amplitudes alone lead to the narrow-lobe basin (0.1749).
    The candidates scored with scaled amplitudes give the full stage the broad-lobe start."""
    ti, tr, L, V, xyz, white = _abc_gonio("white-fabric")
    r = fit_sample("ward", L, V, xyz, white, starts=1)
    assert r.objective < 0.145
    assert r.values[4] > 0.9
