"""Breneman (1987) corresponding colours: reader, CATs against colour-science's predictions, Delta E94."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

import colour

from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.sat import compare_corresponding, read_corresponding, sensor_adjust
from tests.conftest import shared_path

HEADER = "experiment,name,u_test,v_test,u_match,v_match,notes\n"


@pytest.fixture(scope="module")
def breneman():
    return shared_path("data", "corresponding", "breneman1987_corresponding_uv.csv")


def test_reader_pairs_and_skips(breneman):
    exps, skipped = read_corresponding(breneman)
    assert [e.number for e in exps] == ["1", "2", "3", "4", "6", "8", "9", "11", "12"]
    assert set(skipped) == {"5", "7", "10"}
    by = {e.number: e for e in exps}
    assert (by["1"].source.name, by["1"].destination.name) == ("A", "D65")
    # experiment 11's note says "green, D65" but its test white is the neutral one
    assert (by["11"].source.name, by["11"].destination.name) == ("D65", "green")
    assert by["11"].destination.illuminant is None and by["11"].source.illuminant is not None
    assert len(by["9"].skipped) == 7 and len(by["9"].names) == 12
    np.testing.assert_allclose(by["1"].source.white[1], 100.0)
    u, v = colour.xy_to_Luv_uv(colour.XYZ_to_xy(by["1"].xyz_test[0]))
    assert (round(u, 3), round(v, 3)) == (0.259, 0.524)  # Gray, first sample


@pytest.mark.parametrize("method,transform", [("bradford", "Bradford"), ("cat02", "CAT02"), ("cat16", "CAT16")])
def test_cat_predictions_equal_colour_science_corresponding_predictions(breneman, method, transform):
    from colour.corresponding import corresponding_chromaticities_prediction_VonKries

    exps = {e.number: e for e in read_corresponding(breneman)[0]}
    for number in (1, 2, 3, 4, 6, 8, 11, 12):
        e = exps[str(number)]
        ours = sensor_adjust(e.xyz_test, e.source, e.destination, method)
        uv = colour.xy_to_Luv_uv(colour.XYZ_to_xy(ours))
        ref = np.array([p.uv_p for p in corresponding_chromaticities_prediction_VonKries(number, transform)])
        np.testing.assert_allclose(uv, ref, atol=1e-9, err_msg=f"experiment {number}")


def test_compare_corresponding_schema_and_applicability(breneman):
    res = compare_corresponding(breneman, methods="bradford,cat16,waypoint,oleari,burns-cat,burns")
    assert set(res) == {"experiments", "overall", "common", "missing", "skipped_experiments", "settings"}
    assert res["common"]["experiments"] == ["1", "4", "8", "9"]  # A -> D65: Waypoint covers only these
    assert res["settings"]["metric"] == "de94"
    e1 = res["experiments"]["1"]
    assert set(e1["methods"]) >= {"bradford", "cat16", "burns-cat", "burns"}
    assert set(e1["methods"]["bradford"]) == {"mean", "p95", "max"}
    # the projector and green lights have no SPD: CATs apply, spectral methods do not
    assert "burns" not in res["experiments"]["2"]["methods"] and "bradford" in res["experiments"]["2"]["methods"]
    assert res["overall"]["bradford"]["experiments"] == 9 and res["overall"]["burns"]["experiments"] == 5
    assert "oleari" in res["missing"] and "white point" in res["missing"]["burns"]
    # Delta E94 by hand for one experiment
    from appear_cli.colorimetry import delta_e_xyz

    exps = {e.number: e for e in read_corresponding(breneman)[0]}
    e = exps["4"]
    de = delta_e_xyz(sensor_adjust(e.xyz_test, e.source, e.destination, "bradford"), e.xyz_match,
                     e.destination.white, "de94")
    assert res["experiments"]["4"]["methods"]["bradford"]["mean"] == pytest.approx(de.mean(), abs=1e-6)


def test_bad_corresponding_files(tmp_path):
    p = tmp_path / "cc.csv"
    p.write_text("experiment,name,u_test\n1,Gray,0.2\n")
    with pytest.raises(AppearError, match=r"cc\.csv:1: missing column"):
        read_corresponding(p)
    p.write_text(HEADER + '1,Illuminant,0.259,0.526,0.2,0.475,"Illuminants : *A*, *D65*"\n'
                 '1,Gray,0.259,abc,0.199,0.487,"Illuminants : *A*, *D65*"\n')
    with pytest.raises(AppearError, match=r"cc\.csv:3 \(column v_test\): not a number"):
        read_corresponding(p)
    p.write_text(HEADER + '1,Gray,0.259,0.52,0.199,1.487,x\n')
    with pytest.raises(AppearError, match=r"cc\.csv:2 \(column v_match\)"):
        read_corresponding(p)
    p.write_text(HEADER + '1,Gray,0.259,0.52,0.199,0.487,no illuminants here\n')
    with pytest.raises(AppearError, match="no experiment"):
        read_corresponding(p)


def test_cli_corresponding(breneman, tmp_path):
    out = tmp_path / "cc.json"
    r = CliRunner().invoke(main, ["compare-sat-corresponding", "--data", str(breneman), "--methods",
                                  "cat02,se-wpi", "--json", str(out), "--plots", str(tmp_path / "p"), "--quiet"])
    assert r.exit_code == 0, r.output
    res = json.loads(out.read_text())
    assert "se-wpi" in res["missing"] and "training" in res["missing"]["se-wpi"]
    assert (tmp_path / "p" / "sat_corresponding_de94.png").is_file()
    assert "cat02" in r.output
    r = CliRunner().invoke(main, ["compare-sat-corresponding", "--data", str(tmp_path / "none.csv"), "--quiet"])
    assert r.exit_code == 2 and "none.csv" in r.output
