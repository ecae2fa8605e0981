"""Waypoint MATs from the ICC's c2sp/s2cp matrices; Oleari listed as unavailable."""

import itertools
import json

import numpy as np
import pytest

from appear_cli.colorimetry import delta_e_xyz, white_xyz
from appear_cli.errors import AppearError
from appear_cli.sat import load_waypoint_table, make_sat, sensor_adjust, standard_viewing
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def table():
    return load_waypoint_table(shared_path("data", "sat", "wpt_mat_summary.json"))


def test_table_covers_the_cie_illuminants_and_lists_them(table):
    assert table.covered("2") == ["A", "D50", "D65", "D93", "F11"]
    assert table.covered("10") == ["A", "D50", "D65", "D93"]
    np.testing.assert_array_equal(table.entry("D50", "2").c2sp, np.eye(3))
    # the XYZ, Lab and spectral PCC files repeat the D65 matrix: all of them were read and agree
    assert len(table.entry("D65", "2").sources) >= 5


@pytest.mark.parametrize("observer", ["2", "10"])
def test_a_mat_maps_its_source_white_to_its_destination_white(table, observer):
    for s, d in itertools.permutations(table.covered(observer), 2):
        ws, wd = table.entry(s, observer).white, table.entry(d, observer).white
        np.testing.assert_allclose(table.matrix(s, d, observer) @ ws, wd, rtol=2e-5,
                                   err_msg=f"{s} -> {d} ({observer} deg)")


def test_c2sp_and_s2cp_are_inverse_and_our_whites_land_close(table):
    for (ill, obs), e in table.entries.items():
        np.testing.assert_allclose(e.c2sp @ e.s2cp, np.eye(3), atol=1e-6)
    # with our own ASTM whites (380-730 nm) the MAT lands within a small difference of the white
    out = sensor_adjust(white_xyz("A"), "A", "D65", "waypoint", waypoint=table)
    assert float(delta_e_xyz(out, white_xyz("D65"), white_xyz("D65"))) < 0.05


def test_missing_illuminants_and_oleari_are_reported_not_faked(table):
    sat = make_sat("waypoint", table)
    why = sat.unavailable(standard_viewing("A"), standard_viewing("LED-V1"))
    assert "LED-V1" in why and "A, D50, D65, D93, F11" in why
    assert sat.unavailable(standard_viewing("F11", "10"), standard_viewing("D65", "10"))
    with pytest.raises(AppearError, match="LED-V1"):
        sensor_adjust([[20, 20, 20]], "D65", "LED-V1", "waypoint", waypoint=table)
    oleari = make_sat("oleari")
    assert "not available" in oleari.unavailable(standard_viewing("A"), standard_viewing("D65"))
    with pytest.raises(AppearError):
        sensor_adjust([[20, 20, 20]], "A", "D65", "oleari")


def test_bad_tables_are_user_errors(tmp_path):
    with pytest.raises(AppearError, match="not found"):
        load_waypoint_table(tmp_path / "absent.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"PCC/x": [1, 2,\n', encoding="utf-8")
    with pytest.raises(AppearError, match=r"bad\.json:\d+: not valid JSON"):
        load_waypoint_table(bad)
    shape = tmp_path / "shape.json"
    shape.write_text(json.dumps({"PCC/Spec400_10_700-D65_2deg-MAT.xml": {
        "c2sp": [[1, 0], [0, 1]], "s2cp": np.eye(3).tolist(), "illuminantXYZ": [95, 100, 108]}}))
    with pytest.raises(AppearError, match=r"D65_2deg-MAT\.xml\) c2sp: expected a finite 3x3"):
        load_waypoint_table(shape)
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    with pytest.raises(AppearError, match="no Waypoint MAT entries"):
        load_waypoint_table(empty)


def test_mat_composition_through_d50_on_a_table_built_from_known_matrices(tmp_path):
    # A table whose c2sp are Bradford matrices to D50 (known parameters): the MAT S -> T must be
    # the Bradford matrix S -> T and map white S onto white T, without the shared data.
    from appear_cli.sat import cat_matrix

    d50 = white_xyz("D50")
    entries = {}
    for ill, tag in (("A", "IllumA"), ("D65", "D65"), ("F11", "F11")):
        c2sp = cat_matrix(white_xyz(ill), d50, "bradford")
        entries[f"PCC/Spec400_10_700-{tag}_2deg-MAT.xml"] = {
            "c2sp": c2sp.tolist(), "s2cp": np.linalg.inv(c2sp).tolist(), "illuminantXYZ": white_xyz(ill).tolist()}
    entries["PCC/Spec400_10_700-D50_2deg.xml"] = {"c2sp": np.eye(3).tolist(), "s2cp": np.eye(3).tolist(),
                                                  "illuminantXYZ": d50.tolist()}
    path = tmp_path / "wpt.json"
    path.write_text(json.dumps(entries))
    table = load_waypoint_table(path)
    assert table.covered("2") == ["A", "D50", "D65", "F11"]
    for s, d in itertools.permutations(["A", "D50", "D65", "F11"], 2):
        np.testing.assert_allclose(table.matrix(s, d), cat_matrix(white_xyz(s), white_xyz(d), "bradford"),
                                   atol=1e-12)
        out = sensor_adjust(white_xyz(s), s, d, "waypoint", waypoint=path)
        np.testing.assert_allclose(out, white_xyz(d), rtol=1e-10)
