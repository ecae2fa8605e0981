"""Bad input to make-profile: a clear error, exit code 2, no output file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.iccmax.emit import make_profile
from tests import golden


def _run(tmp_path, kind, model, *extra):
    mpath = tmp_path / "model.json"
    mpath.write_text(json.dumps(model) if not isinstance(model, str) else model)
    out = tmp_path / "out.xml"
    res = CliRunner().invoke(main, ["make-profile", kind, "--model", str(mpath), "-o", str(out), *extra])
    return res, out


def _spectral(stem="spectral-pi-d50"):
    return golden.load_model(stem)


def test_wrong_kind_of_model(tmp_path):
    res, out = _run(tmp_path, "brdf-mvis", _spectral())
    assert res.exit_code == 2 and "spectral model" in res.output and not out.exists()
    res, out = _run(tmp_path, "spectral", golden.brdf_fit_file("ward", golden.D50))
    assert res.exit_code == 2 and "appear-spectral-model" in res.output and not out.exists()


def test_wrong_version(tmp_path):
    model = dict(_spectral(), version=7)
    res, out = _run(tmp_path, "spectral", model)
    assert res.exit_code == 2 and "version 7" in res.output and not out.exists()
    fit = dict(golden.brdf_fit_file("ward", golden.D50), format="appear-brdf-fit", version=99)
    res, out = _run(tmp_path, "brdf-mid", fit)
    assert res.exit_code == 2 and "version 99" in res.output and not out.exists()


def test_nan_in_a_matrix(tmp_path):
    model = _spectral()
    data = model["data"]
    key = next(k for k, v in data.items() if isinstance(v, list) and v and isinstance(v[0], list))
    data[key][3][1] = float("nan")
    text = json.dumps(model)  # NaN literal, as numpy-written JSON may carry
    res, out = _run(tmp_path, "spectral", text)
    assert res.exit_code == 2 and "Traceback" not in res.output and not out.exists()
    assert "non-finite" in res.output or "NaN" in res.output


def test_nan_in_an_export_names_the_entry():
    from appear_cli.iccmax.emit.spectral import b2a_context

    B = np.ones((36, 3))
    B[5, 2] = np.nan
    with pytest.raises(AppearError, match=r"affine matrix: entry \[5, 2\]"):
        b2a_context({"kind": "affine", "matrix": B, "offset": np.zeros(36), "xyz_scale": 100}, 36, [1, 1, 1])


def test_channel_counts_that_disagree(tmp_path):
    fit = golden.brdf_fit_file("ward", golden.D50)
    fit["parameters"] = fit["parameters"][:4]
    res, out = _run(tmp_path, "brdf-mvis", fit)
    assert res.exit_code == 2 and "do not match" in res.output and not out.exists()
    from appear_cli.iccmax.emit.spectral import b2a_context

    with pytest.raises(AppearError, match="shape 31x3, expected 36x3"):
        b2a_context({"kind": "affine", "matrix": np.ones((31, 3)), "xyz_scale": 100}, 36, [1, 1, 1])
    with pytest.raises(AppearError, match="shape 36x19, expected 36x20"):
        b2a_context({"kind": "polynomial", "order": 3, "terms": ["1"] * 20, "matrix": np.ones((36, 19))},
                    36, [1, 1, 1])


def test_unknown_model_bad_json_missing_file(tmp_path):
    res, out = _run(tmp_path, "brdf-mvis", {"model": "no-such-model"})
    assert res.exit_code == 2 and "unknown BRDF model" in res.output
    res, out = _run(tmp_path, "brdf-mvis", '{"model": "ward",')
    assert res.exit_code == 2 and "not valid JSON" in res.output and "model.json:1" in res.output
    res = CliRunner().invoke(main, ["make-profile", "spectral", "--model", str(tmp_path / "nope.json"),
                                    "-o", str(tmp_path / "x.xml")])
    assert res.exit_code == 2 and "not found" in res.output


def test_refuses_to_overwrite_the_model(tmp_path):
    mpath = tmp_path / "model.json"
    mpath.write_text(json.dumps(golden.brdf_fit_file("ward", golden.D50)))
    before = mpath.read_bytes()
    res = CliRunner().invoke(main, ["make-profile", "brdf-mvis", "--model", str(mpath), "-o", str(mpath)])
    assert res.exit_code == 2 and mpath.read_bytes() == before


def test_bad_options():
    with pytest.raises(AppearError, match="form"):
        make_profile("brdf-mvis", {"model": "ward"}, {"form": "nope"})
    with pytest.raises(AppearError, match="date"):
        make_profile("brdf-mvis", {"model": "ward"}, {"date": "yesterday"})
    with pytest.raises(AppearError, match="unknown profile kind"):
        make_profile("nope", {}, {})
    with pytest.raises(AppearError, match="cap"):
        make_profile("spectral", _spectral("spectral-wpi-d50"), {"clut_points": 200})


def test_cli_writes_a_profile_and_report(tmp_path):
    out = tmp_path / "p.xml"
    rep = tmp_path / "r.json"
    res = CliRunner().invoke(main, ["make-profile", "brdf-mvis", "--model", "ct5", "-o", str(out),
                                    "--report", str(rep), "--quiet"])
    assert res.exit_code == 0, res.output
    assert out.read_text().startswith('<?xml version="1.0" encoding="UTF-8"?>\n<IccProfile>')
    assert json.loads(rep.read_text())["model"] == "ct5"



@pytest.mark.parametrize("option, name", [("--report", "r.json"), ("--plot", "r.png")])
def test_cli_bad_report_or_plot_path_writes_no_profile(tmp_path, option, name):
    """--report/--plot into a missing folder or onto -o: exit 2 before the profile is written."""
    out = tmp_path / "p.xml"
    for target, message in [(tmp_path / "missing" / name, f"{tmp_path / 'missing'}: output folder does not exist"),
                            (out, f"{out}: output would overwrite an input file")]:
        res = CliRunner().invoke(main, ["make-profile", "brdf-mvis", "--model", "ct5", "-o", str(out),
                                        option, str(target), "--quiet"])
        assert res.exit_code == 2, res.output
        assert f"Error: {message}" in res.output and "Traceback" not in res.output
        assert list(tmp_path.iterdir()) == []


def test_interp_bad_inputs(tmp_path):
    fit = golden.brdf_fit_file("ward", golden.D50)
    res, out = _run(tmp_path, "brdf-interp", fit)
    assert res.exit_code == 2 and "primaries" in res.output and not out.exists()
    prim = golden.primaries_file("ward")
    prim["samples"]["C"]["values"] = prim["samples"]["C"]["values"][:4]
    res, out = _run(tmp_path, "brdf-interp", prim)
    assert res.exit_code == 2 and not out.exists() and "Traceback" not in res.output
    prim = golden.primaries_file("ward")
    bad = dict(golden.SLOPES, format="appear-slope")
    with pytest.raises(AppearError, match="appear-slopes"):
        make_profile("brdf-interp", prim, {"slopes": bad})
    bad = dict(golden.SLOPES, slopes_deg=[15, 30, 45, 60, 75])
    with pytest.raises(AppearError, match="include 0"):
        make_profile("brdf-interp", prim, {"slopes": bad})
    bad = dict(golden.SLOPES, white=golden.SLOPES["white"][:4])
    with pytest.raises(AppearError, match="per slope"):
        make_profile("brdf-interp", prim, {"slopes": bad})


def test_cli_interp_with_slopes(tmp_path):
    m = golden.MODELS
    out = tmp_path / "aib.xml"
    res = CliRunner().invoke(main, ["make-profile", "brdf-interp", "--model", str(m / "brdf-primaries-ct5.json"),
                                    "--slopes", str(m / "slopes.json"), "-o", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    assert out.read_bytes() == golden.golden_path("interp-ct5-slopes").read_bytes()


@pytest.mark.parametrize("kind,model", [("brdf-mvis", "brdf-ward-d50"), ("spectral", "spectral-pi-d50"),
                                        ("brdf-interp", "brdf-primaries-ward")])
def test_cli_plot_check_sheet(tmp_path, kind, model):
    out, png, rep = tmp_path / "p.xml", tmp_path / "p.png", tmp_path / "r.json"
    res = CliRunner().invoke(main, ["make-profile", kind, "--model", str(golden.MODELS / f"{model}.json"),
                                    "-o", str(out), "--plot", str(png), "--report", str(rep), "--quiet"])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(rep.read_text())["plot_max_abs_difference"] < 1e-4


def test_cli_plot_refused_for_mid(tmp_path):
    res = CliRunner().invoke(main, ["make-profile", "brdf-mid", "--model", "ward", "-o", str(tmp_path / "m.xml"),
                                    "--plot", str(tmp_path / "m.png")])
    assert res.exit_code == 2 and not (tmp_path / "m.xml").exists()
