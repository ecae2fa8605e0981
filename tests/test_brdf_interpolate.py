"""Article V interpolation and Article VIII slope adjustment / AIB."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli import colorimetry
from appear_cli.brdf import synthetic
from appear_cli.brdf.interpolate import Interpolator, interpolate_file, interpolate_parameters, interpolator
from appear_cli.brdf.models import get_model
from appear_cli.brdf.slope import SlopeAdjustment, adjust_for_slope, aib
from appear_cli.cli import main
from appear_cli.errors import AppearError

WHITE1 = colorimetry.white_xyz("D65", "10") / 100


def _fit_dict(names, xyz, params, model="ward", white=WHITE1):
    return {"format": "appear-brdf-fit", "version": 1, "model": model,
            "parameters": list(get_model(model).parameters), "white": list(map(float, white)),
            "illuminant": "D65", "observer": "10",
            "samples": {n: {"values": list(map(float, p)), "xyz_045": list(map(float, x))}
                        for n, x, p in zip(names, xyz, params)}}


def _literal(I, Ii, Bi, white, mu=1.0):
    """The seed's Article V listing, one input at a time, in plain Python (E = 1000 set once)."""
    def chroma(v):
        s = sum(v)
        return [c / s for c in v]

    C = chroma(I)
    d = [math.dist(C, chroma(v)) for v in Ii]
    S = sorted(range(len(Ii)), key=lambda i: d[i])
    E, T, B = 1000.0, None, None
    for n in range(1, len(Ii) + 1):
        D = [math.dist(I, Ii[S[i]]) for i in range(n)]
        wsum = sum(Di ** -mu for Di in D)
        Tp = [sum(Ii[S[i]][c] * D[i] ** -mu for i in range(n)) / wsum for c in range(3)]
        Ep = float(colorimetry.delta_e_xyz(np.array(Tp), np.array(I), white, "de00"))
        if Ep < E:
            E, T = Ep, Tp
            B = [sum(Bi[S[i]][k] * D[i] ** -mu for i in range(n)) / wsum for k in range(len(Bi[0]))]
    a, b, c = I[0] / T[0], I[1] / T[1], I[2] / T[2]
    B[0], B[1], B[2] = a * B[0], b * B[1], c * B[2]
    return B, T


def _primaries():
    ss = synthetic.generate("ward", include_primaries=True)
    xyz045 = 100 * get_model("ward").evaluate_inplane(ss.params, 45.0, 0.0, WHITE1)
    return ss, xyz045


def test_worked_example_two_primaries():
    """By hand: input on the white's chromaticity, half its XYZ; the group {W, K} wins."""
    W, K = (80.0, 84.0, 70.0), (2.0, 2.0, 1.8)
    BW, BK = (0.8, 0.84, 0.7, 0.05, 0.1), (0.02, 0.02, 0.018, 0.03, 0.2)
    I = np.array([40.0, 42.0, 35.0])
    itp = Interpolator("ward", ["W", "K"], [W, K], [BW, BK], 100 * WHITE1)
    params, T, n_used, de = itp.interpolate_details(I[None])
    # n = 1: T' = W, far from I in lightness; n = 2: inverse-distance mix of W and K
    dW, dK = np.linalg.norm(I - W), np.linalg.norm(I - K)
    wW, wK = 1 / dW, 1 / dK
    T2 = (np.array(W) * wW + np.array(K) * wK) / (wW + wK)
    e1 = colorimetry.delta_e_xyz(np.array(W), I, 100 * WHITE1)
    e2 = colorimetry.delta_e_xyz(T2, I, 100 * WHITE1)
    assert e2 < e1
    assert n_used[0] == 2
    np.testing.assert_allclose(T[0], T2, rtol=1e-12)
    B = (np.array(BW) * wW + np.array(BK) * wK) / (wW + wK)
    B[:3] *= I / T2
    np.testing.assert_allclose(params[0], B, rtol=1e-12)
    assert de[0] == pytest.approx(e2)


def test_vectorised_equals_literal_listing():
    ss, xyz045 = _primaries()
    itp = Interpolator("ward", ss.names, xyz045, ss.params, 100 * WHITE1)
    rng = np.random.default_rng(5)
    w = rng.dirichlet(np.ones(8), 40)
    inputs = np.vstack([w @ xyz045, xyz045[[0, 3]] * 0.97, [[30.0, 20.0, 10.0]]])
    got, T, _, _ = itp.interpolate_details(inputs)
    for k, I in enumerate(inputs):
        B, Tl = _literal(list(I), xyz045.tolist(), ss.params.tolist(), 100 * WHITE1)
        np.testing.assert_allclose(got[k], B, rtol=1e-9)
        np.testing.assert_allclose(T[k], Tl, rtol=1e-9)


def test_input_equal_to_a_primary_returns_it():
    ss, xyz045 = _primaries()
    fit = _fit_dict(ss.names, xyz045, ss.params)
    got = interpolate_parameters(fit, xyz045)
    np.testing.assert_allclose(got, ss.params, rtol=1e-9)
    f = interpolator(fit)
    np.testing.assert_allclose(f(xyz045[:2]), ss.params[:2], rtol=1e-9)


def test_interpolated_mixtures_preserve_the_diffuse_colour():
    ss, xyz045 = _primaries()
    itp = Interpolator.from_fit(_fit_dict(ss.names, xyz045, ss.params))
    mix = synthetic.generate("ward", synthetic.TEST_MIXTURES, include_primaries=False)
    I = 100 * get_model("ward").evaluate_inplane(mix.params, 45.0, 0.0, WHITE1)
    B = itp.interpolate(I)
    back = 100 * get_model("ward").evaluate_inplane(B, 45.0, 0.0, WHITE1)
    # the scaling restores I up to the (small) specular part at 45:0
    assert colorimetry.delta_e_xyz(back, I, 100 * WHITE1).max() < 0.5
    lo, hi = ss.params[:, 3:].min(0), ss.params[:, 3:].max(0)
    assert np.all(B[:, 3:] >= lo - 1e-12) and np.all(B[:, 3:] <= hi + 1e-12)


def test_from_fit_errors():
    with pytest.raises(AppearError, match="needs 'model'"):
        Interpolator.from_fit({"samples": {}})
    with pytest.raises(AppearError, match="lacks"):
        Interpolator.from_fit({"model": "ward", "samples": {"W": {"values": [1, 1, 1, 0, 0.1]}, "K": {}}})


def test_tiff_and_table_agree(tmp_path):
    from appear_cli.io.tiff import open_tiff, write_tiff

    ss, xyz045 = _primaries()
    fit = _fit_dict(ss.names, xyz045, ss.params)
    fp = tmp_path / "prim.json"
    fp.write_text(json.dumps(fit))
    rng = np.random.default_rng(2)
    xyz = rng.dirichlet(np.ones(8), 12) @ xyz045
    img = (xyz / 100).reshape(3, 4, 3).astype(np.float32)
    write_tiff(tmp_path / "in.tif", img)
    interpolate_file(fp, tmp_path / "in.tif", tmp_path / "out.tif")
    with open_tiff(tmp_path / "out.tif") as r:
        out = r.read().reshape(-1, 5)
        assert r.metadata["channels"] == list(get_model("ward").parameters)
    expect = Interpolator.from_fit(fit).interpolate(img.reshape(-1, 3).astype(float) * 100)
    np.testing.assert_allclose(out, expect, rtol=1e-6)
    # CSV path through the CLI
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\n" + "\n".join(f"p{k},{x[0]!r},{x[1]!r},{x[2]!r}" for k, x in enumerate(xyz)) + "\n")
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(tmp_path / "o.csv")])
    assert r.exit_code == 0, r.output
    lines = (tmp_path / "o.csv").read_text().splitlines()
    assert lines[0] == "sample,Rd_X,Rd_Y,Rd_Z,ks,m,I_X,I_Y,I_Z,T_X,T_Y,T_Z,n_primaries,dE00_T"
    vals = np.array([[float(v) for v in ln.split(",")[1:6]] for ln in lines[1:]])
    np.testing.assert_allclose(vals, Interpolator.from_fit(fit).interpolate(xyz), rtol=1e-6)


def test_cli_interpolate_bad_input(tmp_path):
    fp = tmp_path / "prim.json"
    fp.write_text("{not json")
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\na,1,2,3\n")
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(tmp_path / "o.csv")])
    assert r.exit_code == 2 and "not valid JSON" in r.output
    ss, xyz045 = _primaries()
    fp.write_text(json.dumps(_fit_dict(ss.names, xyz045, ss.params)))
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\na,1,2,3\nb,1,-2,3\n")
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(tmp_path / "o.csv")])
    assert r.exit_code == 2 and "in.csv:3" in r.output
    assert not (tmp_path / "o.csv").exists()



def test_cli_interpolate_non_utf8_inputs(tmp_path):
    """Binary or non-UTF-8 primaries, XYZ table and slopes file: exit 2 naming the file, no output."""
    ss, xyz045 = _primaries()
    good = tmp_path / "prim.json"
    good.write_text(json.dumps(_fit_dict(ss.names, xyz045, ss.params)))
    table = tmp_path / "in.csv"
    table.write_text("sample,X,Y,Z\na,40,30,20\n")
    binary = tmp_path / "garbage.bin"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x8d\xc3\xff" * 20)
    latin = tmp_path / "latin.csv"
    latin.write_bytes(b"sample,X,Y,Z\ncaf\xe9,40,30,20\n")
    out = tmp_path / "o.csv"
    cases = [([binary, table], f"{binary}: not a JSON fit file (not UTF-8 text)"),
             ([good, binary], f"{binary}:1: not UTF-8 text"),
             ([good, latin], f"{latin}:2: not UTF-8 text"),
             ([good, table, "--slopes", binary, "--slope", "10"], f"{binary}: not a JSON slopes file")]
    for args, message in cases:
        before = {p: p.read_bytes() for p in tmp_path.iterdir()}
        r = CliRunner().invoke(main, ["interpolate-brdf", *map(str, args), "-o", str(out)])
        assert r.exit_code == 2, r.output
        assert f"Error: {message}" in r.output and "Traceback" not in r.output
        assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before  # no output, inputs unchanged



def test_cli_interpolate_nan_pixel_in_tiff(tmp_path):
    from appear_cli.io.tiff import write_tiff

    ss, xyz045 = _primaries()
    fp = tmp_path / "prim.json"
    fp.write_text(json.dumps(_fit_dict(ss.names, xyz045, ss.params)))
    img = np.full((5, 4, 3), 0.3, np.float32)
    img[3, 1, 2] = np.inf
    write_tiff(tmp_path / "xyz.tif", img)
    out = tmp_path / "p.tif"
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "xyz.tif"), "-o", str(out), "-q"])
    assert r.exit_code == 2, r.output
    assert f"Error: {tmp_path / 'xyz.tif'}: non-finite value inf at row 3, column 1, channel 2" in r.output
    assert "Traceback" not in r.output and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["prim.json", "xyz.tif"]


# --- Article VIII -------------------------------------------------------------------------

SLOPES = {"format": "appear-slopes", "version": 1, "geometry": "0:45", "slopes_deg": [0, 15, 30, 45, 60],
          "white": [[85, 88, 75], [84, 87, 74], [80, 83, 70], [74, 77, 65], [66, 69, 58]],
          "black": [[2.0, 2.1, 1.9], [2.2, 2.3, 2.1], [2.6, 2.7, 2.5], [3.2, 3.3, 3.0], [4.0, 4.1, 3.8]]}


def test_slope_mapping_closed_form():
    adj = SlopeAdjustment.from_dict(SLOPES)
    W, K = np.array(SLOPES["white"]), np.array(SLOPES["black"])
    # flat white and black map onto the slope's white and black at every measured slope
    for j, s in enumerate(SLOPES["slopes_deg"]):
        np.testing.assert_allclose(adj.adjust(W[:1], [s]), W[j:j + 1])
        np.testing.assert_allclose(adj.adjust(K[:1], [s]), K[j:j + 1])
    # a mid colour at 30 degrees, by hand, channel by channel
    x = np.array([[40.0, 30.0, 20.0]])
    expect = K[2] + (x - K[0]) * (W[2] - K[2]) / (W[0] - K[0])
    np.testing.assert_allclose(adj.adjust(x, [30.0]), expect)
    # linear in angle between 15 and 30; clamped beyond 60
    mid = adjust_for_slope(x, [22.5], SLOPES)
    np.testing.assert_allclose(mid, 0.5 * (adj.adjust(x, [15.0]) + adj.adjust(x, [30.0])))
    np.testing.assert_allclose(adj.adjust(x, [75.0]), adj.adjust(x, [60.0]))
    np.testing.assert_allclose(adj.adjust(x, [0.0]), x)


def test_aib_is_adjust_then_interpolate():
    ss, xyz045 = _primaries()
    fit = _fit_dict(ss.names, xyz045, ss.params)
    x = np.array([[40.0, 30.0, 20.0], [60.0, 65.0, 50.0]])
    s = np.array([10.0, 50.0])
    expect = Interpolator.from_fit(fit).interpolate(adjust_for_slope(x, s, SLOPES))
    np.testing.assert_allclose(aib(x, s, SLOPES, fit), expect)


@pytest.mark.parametrize("bad,match", [
    ({"slopes_deg": [0, 30, 15]}, "increasing"),
    ({"slopes_deg": [5, 15, 30, 45, 60]}, "include 0"),
    ({"white": [[1, 2, 3]]}, "one \\[X, Y, Z\\] per slope"),
    ({"format": "other"}, "format"),
])
def test_slopes_file_errors(bad, match):
    d = dict(SLOPES, **bad)
    with pytest.raises(AppearError, match=match):
        SlopeAdjustment.from_dict(d, where="slopes.json")


def test_cli_aib_path(tmp_path):
    ss, xyz045 = _primaries()
    fit = _fit_dict(ss.names, xyz045, ss.params)
    fp, sp = tmp_path / "prim.json", tmp_path / "slopes.json"
    fp.write_text(json.dumps(fit))
    sp.write_text(json.dumps(SLOPES))
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\na,40,30,20\nb,60,65,50\n")
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(tmp_path / "o.csv"),
                                  "--slopes", str(sp), "--slope", "37.5"])
    assert r.exit_code == 0, r.output
    rows = [ln.split(",") for ln in (tmp_path / "o.csv").read_text().splitlines()[1:]]
    got = np.array([[float(v) for v in row[1:6]] for row in rows])
    x = np.array([[40.0, 30.0, 20.0], [60.0, 65.0, 50.0]])
    np.testing.assert_allclose(got, aib(x, np.full(2, 37.5), SLOPES, fit), rtol=1e-7)
    # the same columns as without --slopes; I is the slope-adjusted input
    lines = (tmp_path / "o.csv").read_text().splitlines()
    assert lines[0] == "sample,Rd_X,Rd_Y,Rd_Z,ks,m,I_X,I_Y,I_Z,T_X,T_Y,T_Z,n_primaries,dE00_T"
    got_i = np.array([[float(v) for v in row[6:9]] for row in rows])
    np.testing.assert_allclose(got_i, adjust_for_slope(x, np.full(2, 37.5), SLOPES), rtol=1e-7)
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(tmp_path / "p.csv"),
                                  "--slopes", str(sp)])
    assert r.exit_code == 2 and "--slope" in r.output


def test_article_v_evaluation_on_synthetic_mixtures(tmp_path):
    """Article V's check: primaries' true parameters, mixtures' measured 45:0 XYZ -> interpolated
    BRDFs rendered at all geometries against the mixtures' gonio data."""

    ss = synthetic.generate("ward", synthetic.TEST_MIXTURES)
    g = tmp_path / "g.csv"
    g.write_text(synthetic.to_csv(ss, xyz_only=True))
    k = len(synthetic.PRIMARIES)
    xyz045 = 100 * get_model("ward").evaluate_inplane(ss.params[:k], 45.0, 0.0, WHITE1)
    fp = tmp_path / "prim.json"
    fp.write_text(json.dumps(_fit_dict(ss.names[:k], xyz045, ss.params[:k])))
    out = tmp_path / "check.json"
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(g), "--gonio", "-o", str(out)])
    assert r.exit_code == 0, r.output
    rep = json.loads(out.read_text())
    assert sorted(rep["samples"]) == sorted(synthetic.TEST_MIXTURES)
    assert rep["summary"]["de00"]["diffuse"]["max"] < 0.3      # the diffuse colour is preserved
    assert rep["summary"]["de00"]["all"]["mean"] < 0.5
    assert rep["summary"]["de00"]["specular"]["max"] < 3.0


@pytest.mark.parametrize("slope", ["nan", "200", "-5"])
def test_cli_slope_angle_out_of_range(tmp_path, slope):
    """--slope nan wrote NaN parameters and --slope 200 was silently clamped to the file's last slope."""
    ss, xyz045 = _primaries()
    fp, sp = tmp_path / "prim.json", tmp_path / "slopes.json"
    fp.write_text(json.dumps(_fit_dict(ss.names, xyz045, ss.params)))
    sp.write_text(json.dumps(SLOPES))
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\na,40,30,20\n")
    out = tmp_path / "o.csv"
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(out),
                                  "--slopes", str(sp), "--slope", slope])
    assert r.exit_code == 2, r.output
    assert "a slope angle is between 0 and 90 degrees" in r.output and r.output.startswith("Error: --slope ")
    assert "Traceback" not in r.output and not out.exists()


def test_cli_unknown_model_in_primaries_names_the_file(tmp_path):
    ss, xyz045 = _primaries()
    fit = _fit_dict(ss.names, xyz045, ss.params)
    fit["model"] = "zzz"
    fp = tmp_path / "prim.json"
    fp.write_text(json.dumps(fit))
    (tmp_path / "in.csv").write_text("sample,X,Y,Z\na,40,30,20\n")
    out = tmp_path / "o.csv"
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(tmp_path / "in.csv"), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: {fp}: unknown BRDF model 'zzz'" in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_cli_png_input_is_named_as_an_image(tmp_path):
    ss, xyz045 = _primaries()
    fp = tmp_path / "prim.json"
    fp.write_text(json.dumps(_fit_dict(ss.names, xyz045, ss.params)))
    png = tmp_path / "xyz.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    out = tmp_path / "p.tif"
    r = CliRunner().invoke(main, ["interpolate-brdf", str(fp), str(png), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: {png}: a PNG image" in r.output and "Traceback" not in r.output and not out.exists()
