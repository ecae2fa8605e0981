"""The four spectral commands through click: happy paths, determinism, bad input (exit 2, line numbers)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.colorimetry import Grid, weighting_matrix
from appear_cli.io.cgats import write_cgats
from appear_cli.spectral import demo_training_set

GRID = Grid(380, 730, 10)


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    d = tmp_path_factory.mktemp("spectral_cli")
    ces = demo_training_set(GRID)
    fields = ["SAMPLE_ID", "SAMPLE_NAME"] + [f"SPECTRAL_NM{int(w)}" for w in GRID.wavelengths]
    rows = [[str(i + 1), n] + [f"{v:.6f}" for v in ces.reflectance[i]] for i, n in enumerate(ces.names)]
    write_cgats(d / "train.txt", fields, rows)
    xyz = ces.reflectance[:20] @ weighting_matrix(GRID, "D50", "2")
    write_cgats(d / "xyz.txt", ["SAMPLE_ID", "XYZ_X", "XYZ_Y", "XYZ_Z"],
                [[str(i + 1)] + [f"{v:.6f}" for v in xyz[i]] for i in range(20)])
    return d


def test_fit_estimate_metrics_round_trip(work):
    r = run("fit-spectral", work / "train.txt", "--method", "poly3", "-o", work / "m.json")
    assert r.exit_code == 0, r.output
    model = json.loads((work / "m.json").read_text())
    assert model["method"] == "poly3" and model["grid"] == "380:730:10" and model["training"]["n"] == 99
    r = run("estimate-spectral", work / "m.json", work / "xyz.txt", "-o", work / "est.txt")
    assert r.exit_code == 0, r.output
    text = (work / "est.txt").read_text()
    assert "SPECTRAL_NM_380" in text and "NUMBER_OF_SETS\t20" in text
    r = run("metrics", work / "est.txt", work / "est.txt", "--json", work / "m0.json", "--plots", work / "mplots")
    assert r.exit_code == 0, r.output
    res = json.loads((work / "m0.json").read_text())
    assert res["summary"]["rmse"]["max"] == 0.0 and res["n"] == 20
    assert sorted(p.name for p in (work / "mplots").iterdir()) == ["de00_histograms.png", "spectra_best_median_worst.png"]
    # estimate reproduces the XYZ it was given (poly3 is exact under D50)
    from appear_cli.io.spectra import read_spectra, read_xyz

    est = read_spectra(work / "est.txt", GRID)
    xyz = read_xyz(work / "xyz.txt", "100").xyz
    assert np.allclose(est.reflectance @ weighting_matrix(GRID, "D50", "2"), xyz, atol=1e-4)


def test_outputs_are_deterministic(work):
    for name in ("a", "b"):
        assert run("fit-spectral", work / "train.txt", "-m", "wpi", "-o", work / f"{name}.json").exit_code == 0
        assert run("estimate-spectral", work / f"{name}.json", work / "xyz.txt", "-o", work / f"{name}.txt").exit_code == 0
        assert run("evaluate-spectral", "--train", work / "train.txt", "--methods", "pi,poly2", "--kfold", "3",
                   "--no-timing", "--json", work / f"{name}-ev.json", "-q").exit_code == 0
    for suffix in (".json", ".txt", "-ev.json"):
        assert (work / f"a{suffix}").read_bytes() == (work / f"b{suffix}").read_bytes()


def test_evaluate_prints_table_and_reports_seed(work):
    r = run("evaluate-spectral", "--train", "cie2017", "--methods", "pi,wpi", "--seed", "5", "--json",
            work / "ev.json", "--plots", work / "plots", "-q")
    assert r.exit_code == 0, r.output
    assert "seed 5" in r.output and "wpi" in r.output
    s = json.loads((work / "ev.json").read_text())
    assert s["seed"] == 5 and s["protocol"] == "kfold" and set(s["methods"]) == {"pi", "wpi"}
    assert (work / "plots" / "de00_boxplots.png").exists()


def test_tiff_in_tiff_out(work):
    from appear_cli.io.tiff import open_tiff, write_tiff

    assert run("fit-spectral", "cie2017", "-m", "pi", "-o", work / "pi.json").exit_code == 0
    ces = demo_training_set(GRID)
    xyz = (ces.reflectance[:12] @ weighting_matrix(GRID, "D50", "2") / 100.0).reshape(3, 4, 3).astype(np.float32)
    write_tiff(work / "xyz.tif", xyz)
    r = run("estimate-spectral", work / "pi.json", work / "xyz.tif", "-o", work / "refl.tif", "-q")
    assert r.exit_code == 0, r.output
    with open_tiff(work / "refl.tif") as t:
        assert (t.height, t.width, t.channels) == (3, 4, 36) and t.dtype == np.float32
        assert t.metadata["method"] == "pi" and len(t.metadata["channels"]) == 36
        R = t.read().reshape(12, 36).astype(float)
    back = R @ weighting_matrix(GRID, "D50", "2") / 100.0
    assert np.allclose(back, xyz.reshape(12, 3), atol=1e-5)


def _bad_cgats(path, mutate):
    wl = [int(w) for w in GRID.wavelengths]
    lines = ["CGATS.17", "NUMBER_OF_FIELDS 38", "BEGIN_DATA_FORMAT",
             "SAMPLE_ID SAMPLE_NAME " + " ".join(f"SPECTRAL_NM_{w}" for w in wl), "END_DATA_FORMAT",
             "NUMBER_OF_SETS 3", "BEGIN_DATA"]
    rows = [f"{i} s{i} " + " ".join(["0.5"] * 36) for i in range(3)]
    if mutate == "ragged":
        rows[2] = rows[2].rsplit(" ", 1)[0]
    elif mutate == "text":
        rows[1] = rows[1].replace("0.5", "oops", 1)
    elif mutate == "missing":
        lines[3] = lines[3].replace(" SPECTRAL_NM_730", "")
        lines[1] = "NUMBER_OF_FIELDS 37"
    elif mutate == "grid":
        lines[3] = "SAMPLE_ID SAMPLE_NAME " + " ".join(f"SPECTRAL_NM_{w + 500}" for w in wl)
    path.write_text("\n".join(lines + rows + ["END_DATA"]) + "\n")
    return path


@pytest.mark.parametrize("mutate,line,words", [
    ("ragged", 10, "ragged row"),
    ("text", 9, "expected a number"),
    ("missing", 8, "ragged row"),
    ("grid", 4, "cannot be aligned"),
])
@pytest.mark.parametrize("command", ["fit-spectral", "metrics", "evaluate-spectral"])
def test_bad_spectra_exit_2_with_line(tmp_path, mutate, line, words, command):
    bad = _bad_cgats(tmp_path / "bad.txt", mutate)
    out = tmp_path / "out.json"
    if command == "fit-spectral":
        args = ["fit-spectral", bad, "-m", "pi", "-o", out]
    elif command == "metrics":
        args = ["metrics", bad, bad, "--json", out]
    else:
        args = ["evaluate-spectral", "--train", bad, "--json", out, "-q"]
    r = CliRunner().invoke(main, [str(a) for a in args])
    assert r.exit_code == 2, r.output
    assert f"{bad}:{line}" in r.output and words in r.output
    assert "Traceback" not in r.output
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [bad]  # no partial or temporary output left


def test_bad_xyz_table_and_model(work, tmp_path):
    assert run("fit-spectral", "cie2017", "-m", "pi", "-o", tmp_path / "pi.json").exit_code == 0
    bad = tmp_path / "xyz.csv"
    bad.write_text("SAMPLE_NAME,XYZ_X,XYZ_Y\na,1,2\n")
    r = CliRunner().invoke(main, ["estimate-spectral", str(tmp_path / "pi.json"), str(bad), "-o", str(tmp_path / "o.txt")])
    assert r.exit_code == 2 and f"{bad}:1" in r.output and "XYZ_Z" in r.output
    bad.write_text("SAMPLE_NAME,XYZ_X,XYZ_Y,XYZ_Z\na,1,2,3\nb,1,x,3\n")
    r = CliRunner().invoke(main, ["estimate-spectral", str(tmp_path / "pi.json"), str(bad), "-o", str(tmp_path / "o.txt")])
    assert r.exit_code == 2 and f"{bad}:3" in r.output
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    r = CliRunner().invoke(main, ["estimate-spectral", str(junk), str(bad), "-o", str(tmp_path / "o.txt")])
    assert r.exit_code == 2 and str(junk) in r.output
    assert not (tmp_path / "o.txt").exists()


def test_refuses_to_overwrite_input(work, tmp_path):
    src = work / "xyz.txt"
    before = src.read_bytes()
    assert run("fit-spectral", "cie2017", "-m", "pi", "-o", tmp_path / "pi.json").exit_code == 0
    r = CliRunner().invoke(main, ["estimate-spectral", str(tmp_path / "pi.json"), str(src), "-o", str(src)])
    assert r.exit_code == 2 and src.read_bytes() == before


def test_unknown_method_is_a_user_error(work, tmp_path):
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "-m", "magic", "-o", str(tmp_path / "x.json")])
    assert r.exit_code == 2 and "magic" in r.output
    r = CliRunner().invoke(main, ["evaluate-spectral", "--train", "cie2017", "--methods", "pi,magic"])
    assert r.exit_code == 2 and "magic" in r.output


def test_spectral_input_round_trip_and_builtin_reference(work):
    assert run("fit-spectral", "cie2017", "-m", "poly3", "-o", work / "p3.json").exit_code == 0
    r = run("estimate-spectral", work / "p3.json", "cie2017", "-o", work / "ces_est.txt")
    assert r.exit_code == 0, r.output
    r = run("estimate-spectral", work / "p3.json", work / "train.txt", "-o", work / "train_est.txt")
    assert r.exit_code == 0, r.output
    assert (work / "ces_est.txt").read_text().count("\n") == (work / "train_est.txt").read_text().count("\n")
    r = run("metrics", "cie2017", work / "ces_est.txt", "--json", work / "ces_m.json")
    assert r.exit_code == 0, r.output
    res = json.loads((work / "ces_m.json").read_text())
    assert res["n"] == 99 and res["summary"]["de00/D50"]["max"] < 1e-4  # poly3 reproduces D50 XYZ
    assert 0 < res["summary"]["rmse"]["mean"] < 0.1


def test_non_numeric_method_option_is_a_user_error(tmp_path):
    out = tmp_path / "m.json"
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "--method", "wpi", "--option", "e=abc",
                                  "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert "Error: method wpi: option e must be a number, got 'abc'" in r.output
    assert "Traceback" not in r.output and not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["fit-spectral", "metrics", "estimate-spectral"])
def test_directory_given_as_spectra_file(tmp_path, command):
    """A folder where a CGATS/CSV table is expected says so (it used to say "file not found")."""
    folder = tmp_path / "folder"
    folder.mkdir()
    out = tmp_path / "out.txt"
    args = {"fit-spectral": [folder, "-m", "poly3", "-o", out], "metrics": [folder, folder],
            "estimate-spectral": ["cie2017-missing-model.json", folder, "-o", out]}[command]
    if command == "estimate-spectral":
        model = tmp_path / "m.json"
        assert run("fit-spectral", "cie2017", "-m", "pi", "-o", model).exit_code == 0
        args[0] = model
    r = CliRunner().invoke(main, [command, *map(str, args)])
    assert r.exit_code == 2, r.output
    assert f"Error: {folder}: is a directory, not a file" in r.output and "Traceback" not in r.output
    assert not out.exists() and not list(folder.iterdir())


def test_nan_pixel_in_xyz_tiff_is_refused(tmp_path):
    """A table with NaN XYZ was refused but a TIFF with a NaN pixel gave a silent output."""
    from appear_cli.io.tiff import write_tiff

    model = tmp_path / "m.json"
    assert run("fit-spectral", "cie2017", "-m", "pi", "-o", model).exit_code == 0
    img = np.full((6, 5, 3), 0.4, np.float32)
    img[4, 2, 1] = np.nan
    write_tiff(tmp_path / "xyz.tif", img)
    before = (tmp_path / "xyz.tif").read_bytes()
    out = tmp_path / "r.tif"
    r = CliRunner().invoke(main, ["estimate-spectral", str(model), str(tmp_path / "xyz.tif"), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: {tmp_path / 'xyz.tif'}: non-finite value nan at row 4, column 2, channel 1" in r.output
    assert "Traceback" not in r.output and sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "xyz.tif"]
    assert (tmp_path / "xyz.tif").read_bytes() == before


def test_png_input_is_named_as_an_image(tmp_path):
    """A PNG was read as a text table ("a table input gives a table output")."""
    model = tmp_path / "m.json"
    assert run("fit-spectral", "cie2017", "-m", "pi", "-o", model).exit_code == 0
    png = tmp_path / "xyz.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(64))
    out = tmp_path / "r.tif"
    r = CliRunner().invoke(main, ["estimate-spectral", str(model), str(png), "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: {png}: a PNG image: XYZ images are read as float or 8/16-bit TIFF (.tif)" in r.output
    assert "Traceback" not in r.output and not out.exists()


def test_evaluate_option_selects_the_wpca_weight_form(tmp_path):
    """--option wpca:weights=mean1 reaches the estimator (recorded in the JSON, the RMSE differs);
    an option no evaluated method accepts is a user mistake."""
    out = {}
    for tag, extra in (("seed", []), ("mean1", ["--option", "wpca:weights=mean1"])):
        js = tmp_path / f"{tag}.json"
        r = run("evaluate-spectral", "--train", "cie2017", "--methods", "pca,wpca", "--kfold", "3", "--no-timing",
                "-q", "--json", js, *extra)
        assert r.exit_code == 0, r.output
        out[tag] = json.loads(js.read_text())["methods"]
    assert "options" not in out["seed"]["wpca"] and out["mean1"]["wpca"]["options"] == {"weights": "mean1"}
    assert out["seed"]["pca"] == out["mean1"]["pca"]
    e = out["seed"]["wpca"]  # issue #16's metrics in the JSON
    assert set(e["mi"]) == {"D65", "A", "F11", "LED-V1"} and set(e["mi_obs"]) == {"mean", "p95", "max"}
    assert 0 < e["delta_r"]["mean"] <= e["delta_r"]["max"] and e["mi"]["A"]["mean"] > 0
    assert out["seed"]["wpca"]["rmse"]["mean"] != out["mean1"]["wpca"]["rmse"]["mean"]
    for bad, words in ((["--option", "weights=mean1", "--methods", "pi"], "no evaluated method accepts"),
                       (["--option", "wpi:weights=mean1", "--methods", "pi"], "not among the evaluated")):
        r = CliRunner().invoke(main, ["evaluate-spectral", "--train", "cie2017", "-q", *bad])
        assert r.exit_code == 2 and words in r.output and "Traceback" not in r.output


def test_declared_gaps_are_listed_in_compare_sat_help():
    """Issue #16 part 5: Oleari's MAT and Article II's Test 3 stay listed as missing."""
    r = CliRunner().invoke(main, ["compare-sat", "--help"])
    assert r.exit_code == 0
    text = " ".join(r.output.split())
    assert "Declared gaps (listed as missing" in text
    assert "oleari Oleari's MAT" in text and "Test 3 Article II's Test 3 (display radiance" in text


def test_fit_summary_line_reads_without_nested_brackets(tmp_path):
    """fit-spectral's summary names the built-in training set once, in one pair of brackets
    (it read '(CIE 2017 99 colour evaluation samples (colour-science))'), with the count,
    grid and the colorimetry used (issue #18)."""
    r = run("fit-spectral", "cie2017", "-m", "pi", "-o", tmp_path / "pi.json", "-q")
    assert r.exit_code == 0, r.output
    line = r.output.strip().splitlines()[-1]
    depth, deepest = 0, 0
    for c in line:
        depth += (c == "(") - (c == ")")
        deepest = max(deepest, depth)
    assert depth == 0 and deepest == 1, line
    assert line.startswith("pi: trained on 99 spectra (CIE 2017 colour evaluation samples "
                           "shipped with colour-science), grid 380:730:10"), line
    assert "D50" in line and str(tmp_path / "pi.json") in line
