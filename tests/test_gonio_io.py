"""Gonio tables: CSV and BiRD reading, conventions, quantities, XYZ from spectra, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli import colorimetry
from appear_cli.brdf.geometry import inplane_vectors, region_of, to_ours
from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.io.gonio import read_gonio
from tests.conftest import shared_path


def _write(tmp_path, text, name="g.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


XYZ_CSV = """# a comment
sample,theta_i,theta_r,CMYK_C,X,Y,Z
s1,45,0,0,80,84,70
s1,45,45,0,400,420,350
s2,30,-10,100,20,30,60
"""


def test_csv_xyz_reading(tmp_path):
    t = read_gonio(_write(tmp_path, XYZ_CSV))
    assert t.samples == ["s1", "s2"]
    np.testing.assert_array_equal(t.theta_i, [45, 45, 30])
    np.testing.assert_array_equal(t.xyz[1], [400, 420, 350])
    np.testing.assert_array_equal(t.device["CMYK_C"], [0, 0, 100])
    L, V = inplane_vectors(45.0, 45.0)
    np.testing.assert_allclose(t.L[1], L)
    np.testing.assert_allclose(t.V[1], V)
    assert list(t.regions()) == ["diffuse", "specular", "diffuse"]
    np.testing.assert_array_equal(t.lines, [3, 4, 5])


def test_seed_convention_and_brdf_quantity(tmp_path):
    # seed convention: specular at theta_r = -theta_i (and Article IV's (-45, 45))
    text = "# convention = seed\n# quantity = brdf\nsample,theta_i,theta_r,X,Y,Z\na,45,-45,1,1,1\na,-45,45,2,2,2\na,30,10,1,1,1\n"
    t = read_gonio(_write(tmp_path, text))
    np.testing.assert_array_equal(t.theta_i, [45, 45, 30])
    np.testing.assert_array_equal(t.theta_r, [45, 45, -10])
    np.testing.assert_allclose(t.xyz[0], [math.pi] * 3)      # BRDF x pi = reflectance factor
    assert list(t.regions()[:2]) == ["specular", "specular"]
    # an option overrides the file
    t2 = read_gonio(_write(tmp_path, text), convention="guide", quantity="reflectance-factor")
    np.testing.assert_array_equal(t2.theta_r, [-45, 45, 10])
    np.testing.assert_array_equal(t2.xyz[0], [1, 1, 1])


def test_to_ours_round_trip():
    ti, tr = to_ours([-60, 60, 0], [65, -65, 20], "seed")
    np.testing.assert_array_equal(ti, [60, 60, 0])
    np.testing.assert_array_equal(tr, [65, 65, -20])
    assert list(region_of([60, 60, 0], [65, 60, 20])) == ["near_specular", "specular", "diffuse"]


def test_spectral_columns_give_colorimetry_xyz(tmp_path):
    grid = colorimetry.DEFAULT_GRID
    rng = np.random.default_rng(1)
    R = rng.uniform(0.05, 0.9, (2, grid.n))
    for prefix in ("nm", "SPECTRAL_NM_"):
        cols = ",".join(f"{prefix}{int(w)}" for w in grid.wavelengths)
        rows = "\n".join(f"p,30,{tr}," + ",".join(f"{v:.6f}" for v in r) for tr, r in zip((0, 20), R))
        t = read_gonio(_write(tmp_path, f"sample,theta_i,theta_r,{cols}\n{rows}\n"))
        Rq = np.round(R, 6)
        np.testing.assert_allclose(t.xyz, colorimetry.reflectance_to_xyz(Rq, grid, "D65", "10"), rtol=1e-12)
        np.testing.assert_allclose(t.white, colorimetry.white_xyz("D65", "10"), rtol=1e-12)
    t = read_gonio(_write(tmp_path, f"sample,theta_i,theta_r,{cols}\n{rows}\n"), illuminant="D50", observer="2")
    np.testing.assert_allclose(t.xyz, colorimetry.reflectance_to_xyz(np.round(R, 6), grid, "D50", "2"), rtol=1e-12)


@pytest.mark.parametrize("row,match,line", [
    ("s,45,0,1,NaN,1", "invalid value", 3),
    ("s,45,0,1,-2,1", "negative value", 3),
    ("s,95,0,1,1,1", "beyond 90", 3),
    ("s,45,-91,1,1,1", "beyond 90", 3),
    ("s,,0,1,1,1", "empty value", 3),
    ("s,45,0,1,x,1", "not a number", 3),
    ("s,45,10,1,1,1", "has this geometry already", 3),
])
def test_bad_rows_name_file_and_line(tmp_path, row, match, line):
    p = _write(tmp_path, f"sample,theta_i,theta_r,X,Y,Z\ns,45,10,1,1,1\n{row}\n")
    with pytest.raises(AppearError, match=match) as e:
        read_gonio(p)
    assert f"{p}:{line}" in str(e.value)


def test_exclusion_is_reported(tmp_path):
    p = _write(tmp_path, "sample,theta_i,theta_r,X,Y,Z\ns,45,10,1,1,1\ns,95,0,1,1,1\ns,45,0,1,NaN,1\ns,30,0,2,2,2\n")
    t = read_gonio(p, on_invalid="exclude")
    assert t.n == 2
    assert [e["line"] for e in t.excluded] == [3, 4]
    assert "beyond 90" in t.excluded[0]["reason"]


def test_missing_columns(tmp_path):
    with pytest.raises(AppearError, match="missing column 'theta_r'"):
        read_gonio(_write(tmp_path, "sample,theta_i,X,Y,Z\ns,1,1,1,1\n"))
    with pytest.raises(AppearError, match="no colour columns"):
        read_gonio(_write(tmp_path, "sample,theta_i,theta_r,foo\ns,1,1,1\n"))
    with pytest.raises(AppearError, match="all three"):
        read_gonio(_write(tmp_path, "sample,theta_i,theta_r,X,Y\ns,1,1,1,1\n"))


def test_azimuth_columns(tmp_path):
    # phi_i = 180, phi_r = 0 is the in-plane mirror side: same as GUIDE.md angles
    p = _write(tmp_path, "sample,theta_i,theta_r,phi_i,phi_r,X,Y,Z\na,30,30,180,0,1,1,1\na,30,20,180,180,1,1,1\na,30,20,180,90,1,1,1\n")
    t = read_gonio(p)
    np.testing.assert_allclose(t.theta_r[:2], [30, -20])
    assert list(t.inplane) == [True, True, False]
    np.testing.assert_allclose(t.aspecular()[:2], [0, 50], atol=1e-9)


def test_bird_v1_example_reads_geometry_but_refuses_sparse_wavelengths():
    # example.brdf: 550..850 nm by 100 nm, s and p: no XYZ can be computed from that, clear error
    p = shared_path("data", "brdf", "bird_view_examples", "example.brdf")
    with pytest.raises(AppearError, match="550..850 nm") as e:
        read_gonio(p)
    assert str(p) in str(e.value)


def test_bird_v1_layout(tmp_path):
    """A v1.0 file written here: two geometries x 41 wavelengths, two polarisations averaged."""
    import json

    wl = list(range(380, 790, 10))
    geo = [(30, 180, 30, 0), (30, 180, 10, 180)]
    vals, keys = [], {k: [] for k in ("theta_i", "phi_i", "theta_r", "phi_r", "wavelength_i")}
    for g in geo:
        for w in wl:
            for pol in (0.9, 1.1):
                for k, v in zip(("theta_i", "phi_i", "theta_r", "phi_r"), g):
                    keys[k].append(v)
                keys["wavelength_i"].append(w)
                vals.append(pol * (0.1 if g[2] == 10 else 2.0))
    data = {k: {"unit": "nm" if k.startswith("w") else "deg", "values": v} for k, v in keys.items()}
    data["BRDF"] = {"unit": "sr^-1", "values": vals}
    data["polarization_i"] = {"notation": "sp", "values": ["s", "p"] * (len(vals) // 2)}
    p = tmp_path / "v1.brdf"
    p.write_text(json.dumps({"metadata": {"sample": {"name": "tile"}}, "data": data}))
    t = read_gonio(p)
    assert t.samples == ["tile"] and t.n == 2
    np.testing.assert_allclose(t.theta_r, [30, -10])
    np.testing.assert_allclose(t.spectra[1], math.pi * 0.1)
    np.testing.assert_allclose(t.xyz[1], math.pi * 0.1 * colorimetry.white_xyz("D65", "10", t.grid))


def test_bird_old_layout_spectral():
    p = shared_path("data", "brdf", "bird_view_examples", "110119_1500-20_i0_A_NO_ADL.json")
    import json

    d = json.loads(p.read_text())["data"]
    t = read_gonio(p, illuminant="D65", observer="10")
    assert t.n == 8                       # 16 values: 8 geometries x (s, p) averaged
    assert str(t.grid) == "380:780:5"
    np.testing.assert_allclose(sorted(np.abs(t.theta_r)), [13, 20, 30, 40, 50, 60, 70, 80])
    vals = np.asarray(d["data"], float)   # wavelengths x geometries
    expect = math.pi * 0.5 * (vals[:, 0] + vals[:, 1])
    if d["wavelengths"][0] > d["wavelengths"][-1]:   # the file lists 780 .. 380 nm
        expect = expect[::-1]
    np.testing.assert_allclose(t.spectra[0], expect)
    np.testing.assert_allclose(t.xyz[0], colorimetry.reflectance_to_xyz(expect, t.grid, "D65", "10"))


def test_bird_photometric_peak():
    t = read_gonio(shared_path("data", "brdf", "bird_view_examples", "SolidAngle_Gloss_NCS7_5mm.json"))
    # theta_i 30 at phi 180, view 27.34..32.66 at phi 0: the specular peak, in-plane, mirror side
    assert t.inplane.all()
    k = int(np.argmax(t.xyz[:, 1]))
    assert t.theta_r[k] == pytest.approx(30.16, abs=0.2)
    assert t.xyz[k, 1] == pytest.approx(math.pi * 164.1844 * t.white[1], rel=1e-9)


def test_cli_bad_input_exit_2(tmp_path):
    p = _write(tmp_path, "sample,theta_i,theta_r,X,Y,Z\ns,45,10,1,1,1\ns,120,0,1,1,1\n")
    out = tmp_path / "fit.json"
    r = CliRunner().invoke(main, ["fit-brdf", str(p), "-o", str(out), "-q"])
    assert r.exit_code == 2
    assert f"{p}:3" in r.output and "beyond 90" in r.output
    assert "Traceback" not in r.output
    assert not out.exists()
    r = CliRunner().invoke(main, ["fit-brdf", str(tmp_path / "nope.csv"), "-o", str(out)])
    assert r.exit_code == 2 and "not found" in r.output



def test_cli_empty_gonio_file_is_named_empty(tmp_path):
    """An empty .csv is not read as BiRD JSON ("not valid JSON" was misleading)."""
    p = tmp_path / "gonio.csv"
    p.write_text("")
    out = tmp_path / "fit.json"
    r = CliRunner().invoke(main, ["fit-brdf", str(p), "-o", str(out), "-q"])
    assert r.exit_code == 2 and f"Error: {p}: the file is empty" in r.output
    assert "JSON" not in r.output and "Traceback" not in r.output and not out.exists()
    with pytest.raises(AppearError, match="is a directory, not a gonio file"):
        read_gonio(tmp_path)


def test_cgats_table(tmp_path):
    text = """CGATS.17
ORIGINATOR "test"
QUANTITY "brdf"
CONVENTION "seed"
NUMBER_OF_FIELDS 6
BEGIN_DATA_FORMAT
SAMPLE_ID theta_i theta_r XYZ_X XYZ_Y XYZ_Z
END_DATA_FORMAT
NUMBER_OF_SETS 2
BEGIN_DATA
a 45 -45 1 1 1
a 45 0 0.2 0.25 0.3
END_DATA
"""
    p = _write(tmp_path, text, "g.txt")
    t = read_gonio(p)
    np.testing.assert_array_equal(t.theta_r, [45, 0])
    np.testing.assert_allclose(t.xyz[1], np.pi * np.array([0.2, 0.25, 0.3]))
    p = _write(tmp_path, text.replace("a 45 0 0.2", "a 45 0 -0.2"), "bad.txt")
    with pytest.raises(AppearError, match="negative") as e:
        read_gonio(p)
    assert f"{p}:12" in str(e.value)


def test_synthetic_table_round_trips_in_both_conventions(tmp_path):
    from appear_cli.brdf import synthetic

    ss = synthetic.generate("ward", include_primaries=True)
    for conv in ("guide", "seed"):
        p = tmp_path / f"{conv}.csv"
        p.write_text(synthetic.to_csv(ss, convention=conv))
        if conv == "seed":   # the file says so; the seed's mirror is at theta_r = -theta_i
            assert "# convention = seed" in p.read_text()
            first = p.read_text().splitlines()[4].split(",")
            assert float(first[2]) == -ss.theta_r[0]
        t = read_gonio(p)
        np.testing.assert_array_equal(t.theta_i, ss.theta_i)
        np.testing.assert_array_equal(t.theta_r, ss.theta_r)
        np.testing.assert_allclose(t.xyz, ss.xyz, rtol=1e-7)
