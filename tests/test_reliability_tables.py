"""Tables: streamed line by line with a line cap, csv's field limit and JSON nesting / digit
limits as `file:line` errors, implausible or non-numeric values refused, a header without
rows refused as an empty file is, header checks that read only the header."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.fileio import MAX_JSON_DEPTH, parse_json
from appear_cli.io import cgats
from appear_cli.io.colourdata import read_colour_data
from appear_cli.io.gonio import read_gonio
from appear_cli.io.spectra import has_xyz_fields, read_spectra, read_xyz


def _w(tmp_path, name, text):
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


def test_csv_field_over_the_csv_limit_names_the_line(tmp_path):
    p = _w(tmp_path, "s.csv", 'name,400,500\na,0.1,0.2\nb,"' + "x" * 200_000 + '",0.3\n')
    with pytest.raises(AppearError, match=r"s.csv:3: not a readable CSV row \(field larger than field limit"):
        read_spectra(p)
    q = _w(tmp_path, "c.csv", 'R,G,B\n1,2,3\n"' + "9" * 200_000 + '",1,1\n')
    with pytest.raises(AppearError, match=r"c.csv:3: not a readable CSV row"):
        read_colour_data(q)


@pytest.mark.parametrize("reader, name", [(read_spectra, "t.csv"), (read_xyz, "t.csv"),
                                          (read_colour_data, "t.csv"), (cgats.read_cgats, "t.txt")])
def test_line_longer_than_the_cap_refused_without_reading_it_whole(tmp_path, reader, name):
    head = ("CGATS.17\nBEGIN_DATA_FORMAT\nSAMPLE_ID XYZ_X XYZ_Y XYZ_Z\nEND_DATA_FORMAT\nBEGIN_DATA\n"
            if name.endswith(".txt") else "name,X,Y,Z\n")
    p = _w(tmp_path, name, head + "1 " * 3_000_000 + "\n")
    with pytest.raises(AppearError, match=r":\d+: a line longer than 1,048,576 characters"):
        reader(p)


def test_has_xyz_fields_reads_only_the_header(tmp_path):
    bad_rows = "1 " * 3_000_000 + "\n"        # reading this line would be refused
    p = _w(tmp_path, "x.txt", "CGATS.17\nBEGIN_DATA_FORMAT\nSAMPLE_ID XYZ_X XYZ_Y XYZ_Z\n"
           "END_DATA_FORMAT\nBEGIN_DATA\n" + bad_rows)
    assert has_xyz_fields(p)
    q = _w(tmp_path, "x.csv", "name,X,Y,Z\n" + bad_rows)
    assert has_xyz_fields(q)
    assert not has_xyz_fields(_w(tmp_path, "s.csv", "name,400,500\n" + bad_rows))
    t = cgats.read_cgats(p, header_only=True)
    assert t.fields == ["SAMPLE_ID", "XYZ_X", "XYZ_Y", "XYZ_Z"] and t.rows == []


@pytest.mark.parametrize("text, needle", [
    ("name,400,500,600\na,0.1,1e308,0.3\n", "reflectance 1e\\+308 is not plausible"),
    ("nm,a\n400,0.1\nnan,0.2\n600,0.3\n", "wavelength nan is not a finite number"),
    ("nm,a\n400,0.1\nabc,0.2\n", r"t.csv:3 \(column nm\): expected a number, found 'abc'"),
])
def test_implausible_or_non_numeric_values_refused(tmp_path, text, needle):
    with pytest.raises(AppearError, match=needle):
        read_spectra(_w(tmp_path, "t.csv", text))


@pytest.mark.parametrize("reader, text", [
    (read_spectra, "name,400,500,600\n"), (read_spectra, "nm,a,b\n"), (read_xyz, "name,X,Y,Z\n"),
    (read_colour_data, "R,G,B\n"), (read_gonio, "sample,theta_i,theta_r,X,Y,Z\n"),
])
def test_header_only_is_refused_like_an_empty_file(tmp_path, reader, text):
    with pytest.raises(AppearError, match="no .*(rows|colours|header)"):
        reader(_w(tmp_path, "h.csv", text))
    with pytest.raises(AppearError):
        reader(_w(tmp_path, "e.csv", ""))


def test_json_nesting_and_digit_limits(tmp_path):
    with pytest.raises(AppearError, match=f"b.json:1: JSON nested more than {MAX_JSON_DEPTH}"):
        read_gonio(_w(tmp_path, "b.json", "[" * 100_000 + "]" * 100_000))
    deep = '{"data": ' + '{"a": ' * 100_000 + "1" + "}" * 100_001
    with pytest.raises(AppearError, match="nested more than"):
        read_gonio(_w(tmp_path, "d.json", deep))
    with pytest.raises(AppearError, match="an integer of 100,000 digits"):
        read_gonio(_w(tmp_path, "n.json", '{"data": {"BRDF": {"values": [' + "7" * 100_000 + "]}}}"))
    with pytest.raises(AppearError, match="overflows"):
        parse_json('{"a": 1e999}', "o.json")
    with pytest.raises(AppearError, match="NaN is not a JSON number"):
        parse_json('{"a": NaN}', "o.json")
    assert parse_json('{"a": [1, 2.5, "[{"]}', "ok.json") == {"a": [1, 2.5, "[{"]}
    # brackets inside strings do not count as nesting
    assert parse_json(json.dumps({"s": "[" * 1000}), "s.json") == {"s": "[" * 1000}


def test_bird_non_numeric_wavelengths_and_mismatched_lists(tmp_path):
    base = {"theta_i": {"values": [30, 30]}, "phi_i": {"values": [0, 0]},
            "theta_r": {"values": [10, 20]}, "phi_r": {"values": [180, 180]},
            "BRDF": {"values": [0.1, 0.2]}}
    doc = {"data": dict(base, wavelength_i={"values": ["abc", 500]})}
    with pytest.raises(AppearError, match="wavelength_i values must be numbers"):
        read_gonio(_w(tmp_path, "w.json", json.dumps(doc)))
    doc = {"data": dict(base, wavelength_i={"values": [None, 500]})}
    with pytest.raises(AppearError, match="finite numbers"):
        read_gonio(_w(tmp_path, "n.json", json.dumps(doc)))
    doc = {"data": dict(base, theta_r={"values": [10]})}
    with pytest.raises(AppearError, match="theta_r has 1 values, data.BRDF 2"):
        read_gonio(_w(tmp_path, "m.json", json.dumps(doc)))
    doc = {"data": dict(base, BRDF={"unit": "sr^-1"})}
    with pytest.raises(AppearError, match="'values' list"):
        read_gonio(_w(tmp_path, "v.json", json.dumps(doc)))
    doc = {"data": {"wavelengths": ["x"], "theta_i": [1], "phi_i": [1], "theta_v": [1],
                    "phi_v": [1], "data": [[1]]}}
    with pytest.raises(AppearError, match="must be lists of numbers"):
        read_gonio(_w(tmp_path, "o.json", json.dumps(doc)))


def test_cgats_streams_a_large_table_with_flat_memory(tmp_path):
    import tracemalloc

    rows = "".join(f"{i} {i * 0.1:.3f} {i * 0.2:.3f} {i * 0.3:.3f}\n" for i in range(1, 60_001))
    p = _w(tmp_path, "big.txt", "CGATS.17\nBEGIN_DATA_FORMAT\nSAMPLE_ID XYZ_X XYZ_Y XYZ_Z\n"
           "END_DATA_FORMAT\nBEGIN_DATA\n" + rows + "END_DATA\n")
    tracemalloc.start()
    t0 = time.perf_counter()
    assert has_xyz_fields(p)
    took = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 1 << 20 and took < 1.0          # the 2 MB table is not read
    x = read_xyz(p)
    assert x.xyz.shape == (60_000, 3) and np.isclose(x.xyz[-1, 2], 18000.0)


def test_other_json_inputs_refuse_deep_nesting(tmp_path):
    from appear_cli.brdf.slope import SlopeAdjustment
    from appear_cli.sat.waypoint import load_waypoint_table
    from appear_cli.spectral.jobs import read_model

    deep = _w(tmp_path, "deep.json", "[" * 100_000 + "]" * 100_000)
    for load in (SlopeAdjustment.from_file, load_waypoint_table, read_model):
        with pytest.raises(AppearError, match="deep.json:1: JSON nested more than 256"):
            load(deep)


def test_gonio_csv_is_streamed_with_the_line_cap(tmp_path):
    p = _w(tmp_path, "g.csv", "sample,theta_i,theta_r,X,Y,Z\ns1,45,0,1,1,1\n" + "2," * 1_000_000 + "\n")
    with pytest.raises(AppearError, match=r"g.csv:3: a line longer than 1,048,576 characters"):
        read_gonio(p)
