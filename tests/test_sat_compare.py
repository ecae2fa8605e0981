"""compare_sat and the compare-sat command: protocol, JSON schema, determinism, bad input."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.colorimetry import DEFAULT_GRID, reflectance_to_xyz, white_xyz, delta_e_xyz
from appear_cli.errors import AppearError
from appear_cli.io.spectra import SpectralSet
from appear_cli.sat import compare_sat, kfold_indices, parse_pairs, sensor_adjust
from tests.test_sat_helpers import linear_model_set, write_csv

STATS = {"mean", "p95", "max"}


def _set(R, source="synthetic"):
    return SpectralSet(names=[f"s{i}" for i in range(len(R))], reflectance=R, grid=DEFAULT_GRID, source=source)


def test_kfold_partitions_all_samples_deterministically():
    folds = kfold_indices(23, 5, seed=7)
    allidx = np.concatenate(folds)
    assert sorted(allidx.tolist()) == list(range(23))
    assert [len(f) for f in folds] == [5, 5, 5, 4, 4]
    again = kfold_indices(23, 5, seed=7)
    assert all(np.array_equal(a, b) for a, b in zip(folds, again))
    with pytest.raises(AppearError):
        kfold_indices(3, 5, 0)


def test_pairs_parsing():
    assert parse_pairs("all", ["A", "D65", "F11"]) == [("A", "D65"), ("A", "F11"), ("D65", "A"), ("D65", "F11"),
                                                       ("F11", "A"), ("F11", "D65")]
    assert parse_pairs("A:D65,F11:D65", ["A"]) == [("A", "D65"), ("F11", "D65")]
    for bad in ("A-D65", "A:A", "A:", ":D65"):
        with pytest.raises(AppearError):
            parse_pairs(bad, ["A", "D65"])


def test_compare_statistics_match_a_direct_computation():
    R = linear_model_set(40, seed=11)
    res = compare_sat(_set(R), pairs="A:D65,F11:D65", methods="bradford,cat16")
    for pair in ("A:D65", "F11:D65"):
        s, d = pair.split(":")
        de = delta_e_xyz(sensor_adjust(reflectance_to_xyz(R, DEFAULT_GRID, s), s, d, "bradford"),
                         reflectance_to_xyz(R, DEFAULT_GRID, d), white_xyz(d))
        got = res["pairs"][pair]["bradford"]
        assert got["mean"] == pytest.approx(de.mean(), abs=1e-6)
        assert got["p95"] == pytest.approx(np.percentile(de, 95), abs=1e-6)
        assert got["max"] == pytest.approx(de.max(), abs=1e-6)
    g = res["grand"]["bradford"]
    assert g["mean"] == pytest.approx(np.mean([res["pairs"][p]["bradford"]["mean"] for p in res["pairs"]]), abs=1e-6)
    assert g["max_mean"] == pytest.approx(np.mean([res["pairs"][p]["bradford"]["max"] for p in res["pairs"]]),
                                          abs=1e-6)


def test_kfold_on_a_linear_model_set_is_exact_and_separate_training_is_used():
    R = linear_model_set(50, seed=2)
    res = compare_sat(_set(R), pairs="A:D65", methods="se-pi")
    assert res["settings"]["train"]["kfold"] == 5 and res["settings"]["train"]["seed"] == 0
    assert res["pairs"]["A:D65"]["se-pi"]["max"] < 1e-6
    other = linear_model_set(30, seed=9)
    res2 = compare_sat(_set(R), _set(other, "other"), pairs="A:D65", methods="se-pi")
    assert "kfold" not in res2["settings"]["train"] and res2["settings"]["train"]["n"] == 30
    assert res2["pairs"]["A:D65"]["se-pi"]["max"] < 1e-6


def test_missing_methods_are_listed_with_reasons():
    R = linear_model_set(20)
    res = compare_sat(_set(R), illuminants="A,D65,LED-V1", methods="waypoint,oleari,cat02",
                      waypoint=None)
    assert "oleari" in res["missing"] and "oleari" not in res["grand"]
    assert "cat02" not in res["missing"] and res["grand"]["cat02"]["pairs"] == 6
    if "waypoint" in res["grand"]:  # the table is present beside the checkout
        assert res["grand"]["waypoint"]["pairs"] == 2
        assert "LED-V1" in res["missing"]["waypoint"] and "4 of 6 pairs skipped" in res["missing"]["waypoint"]


@pytest.fixture
def data(tmp_path):
    test = tmp_path / "test.csv"
    write_csv(test, linear_model_set(30, seed=4))
    train = tmp_path / "train.csv"
    write_csv(train, linear_model_set(40, seed=8))
    return tmp_path, test, train


def test_cli_json_schema_table_plots_and_determinism(data):
    tmp, test, train = data
    runner = CliRunner()
    args = ["compare-sat", "--test", str(test), "--train", str(train), "--illuminants", "D50,A,F11",
            "--methods", "bradford,cat02,cat16,cat16-2step,oleari,burns-cat,se-pi,se-poly3", "--quiet"]
    r1 = runner.invoke(main, args + ["--json", str(tmp / "a.json"), "--plots", str(tmp / "plots")])
    assert r1.exit_code == 0, r1.output
    assert "grand mean" in r1.output and "A:F11" in r1.output
    r2 = runner.invoke(main, args + ["--json", str(tmp / "b.json")])
    assert r2.exit_code == 0
    assert (tmp / "a.json").read_bytes() == (tmp / "b.json").read_bytes()
    res = json.loads((tmp / "a.json").read_text())
    assert set(res) == {"pairs", "grand", "missing", "settings"}
    assert list(res["pairs"]) == sorted(f"{s}:{d}" for s in ("D50", "A", "F11") for d in ("D50", "A", "F11")
                                        if s != d)
    for pair, methods in res["pairs"].items():
        assert set(methods) == {"bradford", "cat02", "cat16", "cat16-2step", "burns-cat", "se-pi", "se-poly3"}
        for stats in methods.values():
            assert set(stats) == STATS and 0 <= stats["mean"] <= stats["p95"] <= stats["max"]
    for stats in res["grand"].values():
        assert {"mean", "max_mean"} <= set(stats)
    assert set(res["missing"]) == {"oleari"} and isinstance(res["missing"]["oleari"], str)
    pngs = sorted(p.name for p in (tmp / "plots").iterdir())
    assert pngs == ["sat_mean_de00.png", "sat_p95_de00.png"]
    assert (tmp / "plots" / "sat_mean_de00.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("extra,needle", [
    (["--methods", "cat99"], "unknown SAT method"),
    (["--methods", "se-magic"], "unknown spectral estimator"),
    (["--pairs", "A-D65"], "expected SOURCE:DESTINATION"),
    (["--illuminants", "D50,Q7"], "unknown illuminant"),
    (["--folds", "1"], "k-fold"),
    (["--observer", "5"], "unknown observer"),
])
def test_cli_bad_options_exit_2_without_output(data, extra, needle):
    tmp, test, _ = data
    out = tmp / "out.json"
    r = CliRunner().invoke(main, ["compare-sat", "--test", str(test), "--quiet", "--json", str(out)] + extra)
    assert r.exit_code == 2, r.output
    assert needle in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_cli_bad_files_exit_2_naming_the_file(data):
    tmp, test, _ = data
    broken = tmp / "broken.csv"
    text = test.read_text().splitlines()
    text[3] = text[3].replace(",0.", ",zz", 1)
    broken.write_text("\n".join(text) + "\n")
    out = tmp / "out.json"
    runner = CliRunner()
    r = runner.invoke(main, ["compare-sat", "--test", str(broken), "--json", str(out), "--quiet"])
    assert r.exit_code == 2 and "broken.csv:4" in r.output and not out.exists()
    r = runner.invoke(main, ["compare-sat", "--test", str(tmp / "nope.csv"), "--quiet"])
    assert r.exit_code == 2 and "nope.csv" in r.output
    bad_wpt = tmp / "wpt.json"
    bad_wpt.write_text("[1, 2")
    r = runner.invoke(main, ["compare-sat", "--test", str(test), "--methods", "waypoint", "--waypoint", str(bad_wpt),
                             "--json", str(out), "--quiet"])
    assert r.exit_code == 2 and "wpt.json" in r.output and not out.exists()
    before = test.read_bytes()
    r = runner.invoke(main, ["compare-sat", "--test", str(test), "--methods", "cat02", "--json", str(test), "--quiet"])
    assert r.exit_code == 2 and "overwrite an input" in r.output
    assert test.read_bytes() == before
