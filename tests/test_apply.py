"""``appear apply`` end to end: the kit's mcs chains over TIFF images, data files, bad input."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.commands.apply import parse_apply_args
from appear_cli.errors import AppearError
from appear_cli.io import tiff
from tests.conftest import shared_path

TOL = 1e-5


def _kit(*parts):
    return shared_path("iccmax-conformance", *parts)


def _case(name):
    return json.loads(_kit("cases", name + ".json").read_text())


def _values(rows):
    return np.array([[float(v) for v in r] for r in rows])


def _run(args):
    result = CliRunner().invoke(main, ["apply", *map(str, args), "--quiet"])
    return result


def _image_from_inputs(path, inputs, width=20, **options):
    """A float32 TIFF whose pixels are the case inputs, row-major, ``width`` wide."""
    n, c = inputs.shape
    tiff.write_tiff(path, inputs.reshape(n // width, width, c).astype(np.float32), **options)


MCS_CASES = [
    "mcs/6ChanSelect-MID/mcs_i80_to_17ChanWithSpots-MVIS",
    "mcs/6ChanSelect-MID/mcs_i80_to_18ChanWithSpots-MVIS",
    "mcs/Flexo-CMYKOGP/7ChanSelect-MID/mcs_i80_to_CMYKOGP-MVIS-Smooth",
    "mcs/Flexo-CMYKOGP/CMPK-SelectMID/mcs_i80_to_CMYKOGP-MVIS-Smooth",
    "mcs/18ChanWithSpots-MVIS/mcs_i80",
    "mcs/18ChanWithSpots-MVIS/mcs_i80_env_bkgXYZ_D65",
    "mcs/Flexo-CMYKOGP/CMYKOGP-MVIS-Smooth/mcs_i80_env_bkgXYZ_D65",
]


@pytest.mark.parametrize("name", MCS_CASES)
def test_mcs_chain_over_tiff_gives_case_outputs(tmp_path, name):
    case = _case(name)
    src = tmp_path / "in.tif"
    _image_from_inputs(src, _values(case["inputs"]), tile=(16, 16))
    args = []
    for link in case["chain"]:
        for k, v in link["env"].items():
            args += ["-e", f"{k}={v}"]
        args.append(_kit("profiles", link["profile"]))
    out = tmp_path / "out.tif"
    result = _run([*args, src, out])
    assert result.exit_code == 0, result.output
    got = tifffile.imread(out).reshape(-1, 3).astype(np.float64)
    np.testing.assert_allclose(got, _values(case["outputs"]), rtol=0, atol=TOL)
    with tiff.open_tiff(out) as r:
        assert r.metadata["channels"] == ["X", "Y", "Z"]
        assert r.metadata["format"] == "appear-apply"


def test_env_goes_to_the_next_profile_only(tmp_path):
    """-e before the MID profile does not reach the MVIS profile (each profile has its own
    variables): the output equals the run without -e, and differs from -e before the MVIS."""
    case = _case("mcs/6ChanSelect-MID/mcs_i80_to_18ChanWithSpots-MVIS")
    src = tmp_path / "in.tif"
    _image_from_inputs(src, _values(case["inputs"]))
    mid, mvis = _kit("profiles", "mcs", "6ChanSelect-MID.xml"), _kit("profiles", "mcs",
                                                                     "18ChanWithSpots-MVIS.xml")
    env = ["-e", "bkgX=0.9505", "-e", "bkgY=1.0", "-e", "bkgZ=1.089"]
    outs = {}
    for label, args in (("none", [mid, mvis]), ("mid", [*env, mid, mvis]),
                        ("mvis", [mid, *env, mvis])):
        out = tmp_path / f"{label}.tif"
        result = _run([*args, src, out])
        assert result.exit_code == 0, result.output
        outs[label] = tifffile.imread(out)
    np.testing.assert_array_equal(outs["none"], outs["mid"])
    np.testing.assert_allclose(outs["none"].reshape(-1, 3), _values(case["outputs"]), atol=TOL)
    assert np.abs(outs["mvis"] - outs["none"]).max() > 1e-3


def test_planar_16bit_input_and_8bit_output(tmp_path):
    """Planar 16-bit input is read as value / 65535; 8-bit output is round(255 x), clipped."""
    case = _case("mcs/18ChanWithSpots-MVIS/mcs_i80")
    x = _values(case["inputs"])
    q = np.round(x * 65535).astype(np.uint16)
    src = tmp_path / "in16.tif"
    tifffile.imwrite(src, np.moveaxis(q.reshape(10, 20, 18), 2, 0), planarconfig="separate",
                     photometric="minisblack")
    ref_in = tmp_path / "inf.tif"
    _image_from_inputs(ref_in, q / 65535.0)
    a, b = tmp_path / "a.tif", tmp_path / "b.tif"
    assert _run([_kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), src, a,
                 "--encoding", "8"]).exit_code == 0
    assert _run([_kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), ref_in, b]).exit_code == 0
    got8 = tifffile.imread(a)
    assert got8.dtype == np.uint8
    expect = np.clip(np.rint(tifffile.imread(b).astype(np.float64) * 255), 0, 255)
    np.testing.assert_array_equal(got8, expect)


def test_data_file_direction_follows_declared_space(tmp_path):
    """An 'XYZ ' data file goes PCS -> device (B2A1) without --reverse."""
    case = _case("Calc/argbCalc/rev_B2A1_i1")
    src = tmp_path / "xyz.txt"
    rows = "\n".join(" ".join(repr(v) for v in r) for r in case["inputs"])
    src.write_text(f"'XYZ '\t; Data Format\nicEncodeFloat\t; Encoding\n\n{rows}\n")
    out = tmp_path / "rgb.txt"
    result = _run([_kit("profiles", "Calc", "argbCalc.xml"), src, out, "--intent", "1"])
    assert result.exit_code == 0, result.output
    from appear_cli.io.colourdata import read_colour_data

    got = read_colour_data(out)
    assert got.space == "RGB " and got.encoding == "icEncodeFloat"
    ref = _values(case["outputs"])
    both_nan = np.isnan(got.values) & np.isnan(ref)
    assert (both_nan | (np.abs(got.values - ref) <= TOL)).all()


def test_csv_reverse_and_determinism(tmp_path):
    case = _case("Calc/argbCalc/rev_B2A1_i1")
    src = tmp_path / "xyz.csv"
    src.write_text("X,Y,Z\n" + "\n".join(",".join(repr(v) for v in r) for r in case["inputs"]))
    prof = _kit("profiles", "Calc", "argbCalc.xml")
    outs = []
    for i in range(2):
        out = tmp_path / f"rgb{i}.csv"
        result = _run([prof, src, out, "--reverse", "--intent", "1"])
        assert result.exit_code == 0, result.output
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    first = outs[0].decode().splitlines()
    assert first[0] == "ch0,ch1,ch2"
    assert first[2].startswith("nan,0.125354")  # the case's second output row


# --------------------------------------------------------------------------- bad input


def _no_output(tmp_path, out):
    assert not out.exists()
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]


def test_profile_that_does_not_parse(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<IccProfile><Header><ProfileDeviceClass>mntr</Profile")
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 3), np.float32))
    out = tmp_path / "out.tif"
    result = _run([bad, src, out])
    assert result.exit_code == 2
    assert "bad.xml" in result.output and "Traceback" not in result.output
    _no_output(tmp_path, out)


def test_chain_whose_spaces_do_not_connect(tmp_path):
    """RGB -> XYZ, then a MID profile that takes 6 device channels."""
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 3), np.float32))
    out = tmp_path / "out.tif"
    result = _run([_kit("profiles", "Calc", "argbCalc.xml"),
                   _kit("profiles", "mcs", "6ChanSelect-MID.xml"), src, out])
    assert result.exit_code == 2
    assert "does not connect" in result.output
    _no_output(tmp_path, out)


def test_missing_mcs_channel(tmp_path):
    """An MVIS channel the MID does not provide, without default values, is an error."""
    mvis_src = _kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml").read_text()
    start = mvis_src.index("<uInt16NumberType>")
    end = mvis_src.index("</uInt16NumberType>") + len("</uInt16NumberType>")
    import shutil

    folder = tmp_path / "p"
    shutil.copytree(_kit("profiles", "mcs", "Spot-MVIS"), folder / "Spot-MVIS")
    mvis = folder / "mvis-no-mdv.xml"
    mvis.write_text(mvis_src[:start] + mvis_src[end:])
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 6), np.float32))
    out = tmp_path / "out.tif"
    result = _run([_kit("profiles", "mcs", "6ChanSelect-MID.xml"), mvis, src, out])
    assert result.exit_code == 2
    assert "MCS channel" in result.output and "mvis-no-mdv.xml" in result.output
    _no_output(tmp_path, out)


def test_tiff_with_wrong_channel_count(tmp_path):
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 5), np.float32))
    out = tmp_path / "out.tif"
    result = _run([_kit("profiles", "mcs", "6ChanSelect-MID.xml"),
                   _kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), src, out])
    assert result.exit_code == 2
    assert "5 channels" in result.output and "in.tif" in result.output
    _no_output(tmp_path, out)


def test_output_onto_input_is_refused(tmp_path):
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((4, 4, 18), np.float32))
    before = src.read_bytes()
    result = _run([_kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), src, src])
    assert result.exit_code == 2 and "overwrite an input" in result.output
    assert src.read_bytes() == before


@pytest.mark.parametrize("args,match", [
    (["a.xml", "in.tif"], "at least one PROFILE"),
    (["-e", "tI", "a.xml", "in.tif", "out.tif"], "NAME=VALUE"),
    (["-e", "tI=x", "a.xml", "in.tif", "out.tif"], "not a number"),
    (["a.xml", "in.tif", "out.tif", "-e", "tI=3"], "applies to no profile"),
    (["a.xml", "in.tif", "out.tif", "--bogus"], "unknown option"),
    (["a.xml", "in.tif", "out.tif", "--encoding", "12"], "float32, 16 or 8"),
    (["a.xml", "in.tif", "out.tif", "--forward", "--reverse"], "exclude each other"),
])
def test_argument_errors(args, match):
    with pytest.raises(AppearError, match=match):
        parse_apply_args(args)


def test_argument_parsing_assigns_env_to_next_profile():
    opts = parse_apply_args(["mid.xml", "-e", "tI=30", "-e", "tR=-10", "mvis.xml", "in.tif",
                             "out.tif", "--intent", "1", "--reverse"])
    assert opts["profiles"] == [("mid.xml", {}), ("mvis.xml", {"tI": 30.0, "tR": -10.0})]
    assert (opts["input"], opts["output"], opts["intent"], opts["direction"]) == (
        "in.tif", "out.tif", 1, "reverse")


def test_preview_png_of_xyz_output(tmp_path):
    """The preview is an sRGB PNG of the XYZ result, decimated to at most 1024 a side; the
    MVIS white paper (all channels 0) previews near white (D50 adapted to D65)."""
    from PIL import Image

    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.zeros((30, 40, 18), np.float32))
    out, png = tmp_path / "out.tif", tmp_path / "p.png"
    result = _run([_kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), src, out,
                   "--preview", png])
    assert result.exit_code == 0, result.output
    img = np.asarray(Image.open(png))
    assert img.shape == (30, 40, 3)
    assert img.min() > 200  # paper white
    first = png.read_bytes()
    _run([_kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml"), src, tmp_path / "o2.tif",
          "--preview", png])
    assert png.read_bytes() == first


def test_mid_to_mvis_with_env_matches_the_reference_tool(tmp_path):
    """MID -> MVIS with -e bkgX/Y/Z on the MVIS only, against the reference's
    iccApplyNamedCmm with -ENV: before the MVIS profile (the kit has no such case);
    skipped when the reference tools are absent."""
    from tests import reftools

    folder = _kit("profiles", "mcs")
    iccs = {name: reftools.compile_xml(folder / f"{name}.xml", tmp_path / f"{name}.icc")
            for name in ("6ChanSelect-MID", "18ChanWithSpots-MVIS")}
    x = _values(_case("mcs/6ChanSelect-MID/mcs_i80_to_18ChanWithSpots-MVIS")["inputs"])
    env = {"bkgX": "0.9505", "bkgY": "1.0", "bkgZ": "1.089"}
    ref = reftools.apply_named_cmm(tmp_path, "nc0006", x, [(iccs["6ChanSelect-MID"], 80, {}),
                                                          (iccs["18ChanWithSpots-MVIS"], 80, env)], 3)
    src = tmp_path / "in.tif"
    _image_from_inputs(src, x)
    args = []
    for k, v in env.items():
        args += ["-e", f"{k}={v}"]
    result = _run([folder / "6ChanSelect-MID.xml", *args, folder / "18ChanWithSpots-MVIS.xml",
                   src, tmp_path / "out.tif"])
    assert result.exit_code == 0, result.output
    got = tifffile.imread(tmp_path / "out.tif").reshape(-1, 3)
    np.testing.assert_allclose(got, ref, rtol=0, atol=TOL)


def test_tiled_compressed_output_holds_the_same_pixels(tmp_path):
    case = _case("mcs/18ChanWithSpots-MVIS/mcs_i80")
    src = tmp_path / "in.tif"
    _image_from_inputs(src, _values(case["inputs"]))
    mvis = _kit("profiles", "mcs", "18ChanWithSpots-MVIS.xml")
    plain, packed = tmp_path / "a.tif", tmp_path / "b.tif"
    assert _run([mvis, src, plain]).exit_code == 0
    result = _run([mvis, src, packed, "--tile", "16", "--compress"])
    assert result.exit_code == 0, result.output
    with tiff.open_tiff(packed) as r:
        assert r.tiled and r.segment_rows == 16
    np.testing.assert_array_equal(tifffile.imread(plain), tifffile.imread(packed))
    bad = _run([mvis, src, tmp_path / "c.tif", "--tile", "20"])
    assert bad.exit_code == 2 and "multiple of 16" in bad.output


def test_directory_given_as_input_or_profile(tmp_path):
    """A folder where a data file or a profile is expected: exit 2 saying so, no traceback, no output."""
    profile = os.path.join(os.path.dirname(__file__), "..", "fixtures", "golden", "spectral-poly3-d50.xml")
    data = tmp_path / "xyz.csv"
    data.write_text("X,Y,Z\n0.4,0.4,0.3\n")
    folder = tmp_path / "folder"
    folder.mkdir()
    out = tmp_path / "out.txt"
    for args, message in [([profile, folder], f"{folder}: is a directory, not a file"),
                          ([folder, data], f"{folder}: is a directory, not a profile")]:
        r = CliRunner().invoke(main, ["apply", *map(str, args), str(out)])
        assert r.exit_code == 2, r.output
        assert f"Error: {message}" in r.output and "Traceback" not in r.output
        assert sorted(p.name for p in tmp_path.iterdir()) == ["folder", "xyz.csv"]


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_environment_value_is_refused(tmp_path, value):
    """-e tI=nan used to run the chain with NaN angles and write an output of NaNs."""
    profile = os.path.join(os.path.dirname(__file__), "..", "fixtures", "golden", "mvis-ward.xml")
    data = tmp_path / "in.csv"
    data.write_text("Rd_X,Rd_Y,Rd_Z,ks,m\n0.4,0.4,0.3,0.05,0.2\n")
    out = tmp_path / "out.csv"
    r = CliRunner().invoke(main, ["apply", "-e", f"tI={value}", profile, str(data), str(out)])
    assert r.exit_code == 2, r.output
    assert f"Error: -e tI={value}: '{value}' is not a finite number" in r.output
    assert "Traceback" not in r.output and not out.exists() and [p.name for p in tmp_path.iterdir()] == ["in.csv"]


@pytest.mark.parametrize("extra, named", [(["--preview", "p.png"], "--preview"), (["--tile", "16"], "--tile"),
                                          (["--compress"], "--compress"), (["--planar"], "--planar")])
def test_tiff_only_options_with_a_data_file_are_refused(tmp_path, extra, named):
    """--preview (and the TIFF layout options) were silently ignored for a colour data file."""
    profile = os.path.join(os.path.dirname(__file__), "..", "fixtures", "golden", "mvis-ward.xml")
    data = tmp_path / "in.csv"
    data.write_text("Rd_X,Rd_Y,Rd_Z,ks,m\n0.4,0.4,0.3,0.05,0.2\n")
    out = tmp_path / "out.csv"
    args = [a if a != "p.png" else str(tmp_path / a) for a in extra]
    r = CliRunner().invoke(main, ["apply", profile, str(data), str(out), *args])
    assert r.exit_code == 2, r.output
    assert f"Error: {data}: {named}: only for TIFF images; this input is a colour data file" in r.output
    assert "Traceback" not in r.output and [p.name for p in tmp_path.iterdir()] == ["in.csv"]


@pytest.mark.parametrize("option, value, match", [("direction", "sideways", "unknown direction 'sideways'"),
                                                  ("encoding", "12", "unknown output encoding '12'"),
                                                  ("cmm", "argyll", "unknown CMM 'argyll'")])
def test_library_option_mistakes_raise_appear_error(tmp_path, option, value, match):
    """apply_profiles raises the library's one exception for every wrong option value (a bad
    direction was a ValueError beside the AppearError of a bad encoding); nothing is written."""
    from appear_cli.iccmax.cmm import apply_profiles

    profile = os.path.join(os.path.dirname(__file__), "..", "fixtures", "golden", "mvis-ward.xml")
    data = tmp_path / "in.csv"
    data.write_text("Rd_X,Rd_Y,Rd_Z,ks,m\n0.4,0.4,0.3,0.05,0.2\n")
    with pytest.raises(AppearError, match=match):
        apply_profiles([(profile, {})], data, tmp_path / "out.csv", **{option: value})
    assert [p.name for p in tmp_path.iterdir()] == ["in.csv"]


def test_apply_profiles_options_are_keyword_only(tmp_path):
    from appear_cli.iccmax.cmm import apply_profiles

    with pytest.raises(TypeError):
        apply_profiles([], tmp_path / "in.csv", tmp_path / "out.csv", 0)   # intent by position
