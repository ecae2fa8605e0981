"""What `appear apply` writes besides values: the sample type of spectral results and clipping."""

from pathlib import Path

import numpy as np
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main

GOLDEN = Path(__file__).resolve().parent.parent / "fixtures" / "golden"


def _xyz16(path):
    """A 16-bit XYZ image (Y = 1 at 65535) with a near-white row: reflectance estimates above 1."""
    d50 = np.array([0.9642, 1.0, 0.8249])
    rows = [d50 * 0.2, d50 * 0.6, d50 * 0.99, np.array([0.45, 0.52, 0.80])]
    img = np.array(rows)[:, None, :].repeat(3, axis=1)
    tifffile.imwrite(path, np.round(img * 65535).astype(np.uint16))
    return img


def test_spectral_result_of_integer_input_is_float32_not_clipped(tmp_path):
    """--reverse through a spectral estimation profile: reflectance exceeds 1 near white; the
    output defaults to float32 (a ColorSpace-class profile's data), equal to the float run."""
    prof = GOLDEN / "spectral-poly3-d50.xml"
    _xyz16(tmp_path / "xyz16.tif")
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz16.tif"),
                                  str(tmp_path / "refl.tif"), "--reverse", "-q"])
    assert r.exit_code == 0, r.output
    out = tifffile.imread(tmp_path / "refl.tif")
    assert out.dtype == np.float32 and out.shape == (4, 3, 36)
    tifffile.imwrite(tmp_path / "xyzf.tif", (tifffile.imread(tmp_path / "xyz16.tif") / 65535.0).astype(np.float32))
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyzf.tif"),
                                  str(tmp_path / "refl_f.tif"), "--reverse", "-q"])
    assert r.exit_code == 0, r.output
    np.testing.assert_array_equal(out, tifffile.imread(tmp_path / "refl_f.tif"))
    assert out.max() > 1.0  # what a 16-bit output would have clipped


def test_explicit_integer_encoding_reports_the_samples_it_clipped(tmp_path):
    """--encoding 16 is taken; the samples outside [0, 1] are counted on stderr and in the summary."""
    from appear_cli.iccmax.cmm import apply_profiles

    prof = GOLDEN / "spectral-poly3-d50.xml"
    _xyz16(tmp_path / "xyz16.tif")
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz16.tif"),
                                  str(tmp_path / "refl16.tif"), "--reverse", "--encoding", "16"])
    assert r.exit_code == 0, r.output
    assert tifffile.imread(tmp_path / "refl16.tif").dtype == np.uint16
    r2 = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz16.tif"),
                                   str(tmp_path / "refl.tif"), "--reverse", "-q"])
    assert r2.exit_code == 0, r2.output
    f = tifffile.imread(tmp_path / "refl.tif")
    expect = int(np.count_nonzero((f < 0) | (f > 1)))
    assert expect > 0
    assert f"{expect} samples outside [0, 1] clipped to the uint16 range" in r.output
    s = apply_profiles([(str(prof), {})], tmp_path / "xyz16.tif", tmp_path / "refl16b.tif",
                       direction="reverse", encoding="16", quiet=True)
    assert s["clipped_samples"] == expect
    q = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz16.tif"),
                                  str(tmp_path / "refl16c.tif"), "--reverse", "--encoding", "16", "-q"])
    assert "clipped" not in q.output


# --- channel names of spectral outputs (issue #18) ---------------------------------------

def _xyz_float(path):
    d50 = np.array([0.9642, 1.0, 0.8249])
    tifffile.imwrite(path, (np.array([d50 * 0.2, d50 * 0.6])[:, None, :]
                            .repeat(2, axis=1)).astype(np.float32))


def _channels(path):
    from appear_cli.io.tiff import open_tiff

    with open_tiff(path) as t:
        return t.metadata["channels"]


def _nm(start, step, n):
    return [f"{start + step * i:g}nm" for i in range(n)]


def test_spectral_estimation_output_names_its_wavelengths_from_the_stated_grid(tmp_path):
    """A ColorSpace-class estimation profile (data space nc0024, no spectral range in its
    header) states 380:730:10 nm in its description: the 36 channels are named 380nm..730nm,
    in the TIFF's description and in a CSV output's header."""
    for name in ("spectral-poly3-d50.xml", "spectral-pca-d65-10deg.xml",
                 "spectral-wpi-d50-clut5.icc"):
        _xyz_float(tmp_path / "xyz.tif")
        out = tmp_path / f"{name}.tif"
        r = CliRunner().invoke(main, ["apply", str(GOLDEN / name), str(tmp_path / "xyz.tif"),
                                      str(out), "--reverse", "-q"])
        assert r.exit_code == 0, r.output
        assert _channels(out) == _nm(380, 10, 36)
    (tmp_path / "xyz.csv").write_text("X,Y,Z\n0.2,0.21,0.17\n", encoding="utf-8")
    r = CliRunner().invoke(main, ["apply", str(GOLDEN / "spectral-poly3-d50.xml"),
                                  str(tmp_path / "xyz.csv"), str(tmp_path / "refl.csv"),
                                  "--reverse", "-q"])
    assert r.exit_code == 0, r.output
    header = (tmp_path / "refl.csv").read_text(encoding="utf-8").splitlines()[0]
    assert header.split(",")[-36:] == _nm(380, 10, 36)


def test_spectral_pcs_output_names_the_header_range(tmp_path):
    """A spectral PCS profile's header range names its spectral output."""
    from appear_cli.iccmax.cmm.profile import load_profile

    prof = GOLDEN / "spectral-pcs-poly3-d50.xml"
    rng = load_profile(prof).header.spectral_range
    _xyz_float(tmp_path / "xyz.tif")
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz.tif"),
                                  str(tmp_path / "rs.tif"), "-q"])
    assert r.exit_code == 0, r.output
    assert _channels(tmp_path / "rs.tif") == _nm(rng.start, (rng.end - rng.start) / (rng.steps - 1),
                                                 rng.steps)


def _edited(tmp_path, old, new):
    src = (GOLDEN / "spectral-poly3-d50.xml").read_text(encoding="utf-8")
    assert old in src
    path = tmp_path / "edited.xml"
    path.write_text(src.replace(old, new), encoding="utf-8")
    return path


def test_stated_grid_is_matched_strictly_and_counted(tmp_path):
    """Other wording, or a stated grid whose count is not the output's, names nothing:
    the channels stay ch0..ch35."""
    from appear_cli.iccmax.cmm.output import stated_grid

    assert str(stated_grid("Spectral estimation (poly3, polynomial encoding): XYZ to "
                           "reflectance 400:700:20 nm and back; illuminant D65, CIE 1964 10 "
                           "degree observer")) == "400:700:20"
    for text in (None, "", "reflectance 380:730:10 nm",
                 "Spectral estimation (poly3, polynomial encoding): XYZ to reflectance "
                 "380:730:10 nm and back; illuminant D50, CIE 1931 2 degree observer, edited",
                 "My profile: Spectral estimation (poly3, polynomial encoding): XYZ to "
                 "reflectance 380:730:10 nm and back; illuminant D50, CIE 1931 2 degree observer"):
        assert stated_grid(text) is None, text
    _xyz_float(tmp_path / "xyz.tif")
    for i, (old, new) in enumerate((("reflectance 380:730:10 nm", "reflectance 380:720:10 nm"),
                                    ("Spectral estimation (poly3", "Estimation (poly3"))):
        prof = _edited(tmp_path, old, new)
        out = tmp_path / f"o{i}.tif"
        r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz.tif"), str(out),
                                      "--reverse", "-q"])
        assert r.exit_code == 0, r.output
        assert _channels(out) == [f"ch{k}" for k in range(36)]


def test_wavelengths_option_names_the_channels_and_is_checked(tmp_path):
    """--wavelengths START:END:STEP overrides the names (TIFF and CSV); a count other than the
    output channels, an XYZ or MCS output, or a malformed grid is an error (exit 2, no
    traceback, no output file)."""
    prof = GOLDEN / "spectral-poly3-d50.xml"
    _xyz_float(tmp_path / "xyz.tif")
    out = tmp_path / "refl.tif"
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz.tif"), str(out),
                                  "--reverse", "--wavelengths", "400:750:10", "-q"])
    assert r.exit_code == 0, r.output
    assert _channels(out) == _nm(400, 10, 36)
    (tmp_path / "xyz.csv").write_text("X,Y,Z\n0.2,0.21,0.17\n", encoding="utf-8")
    r = CliRunner().invoke(main, ["apply", str(prof), str(tmp_path / "xyz.csv"),
                                  str(tmp_path / "refl.csv"), "--reverse", "-q",
                                  "--wavelengths=381:731:10"])
    assert r.exit_code == 0, r.output
    header = (tmp_path / "refl.csv").read_text(encoding="utf-8").splitlines()[0]
    assert header.split(",")[-36:] == _nm(381, 10, 36)
    mid = GOLDEN / "mid-ward.xml"
    from appear_cli.io.tiff import write_tiff

    write_tiff(tmp_path / "p5.tif", np.full((2, 2, 5), 0.2, dtype=np.float32))
    write_tiff(tmp_path / "r36.tif", np.full((2, 2, 36), 0.5, dtype=np.float32))
    cases = (([str(prof), str(tmp_path / "xyz.tif"), "bad1.tif", "--reverse",
               "--wavelengths", "380:720:10"], ["35 wavelengths", "36 channels", str(prof)]),
             ([str(prof), str(tmp_path / "xyz.csv"), "bad2.csv", "--reverse",
               "--wavelengths", "380:720:10"], ["35 wavelengths", "36 channels"]),
             ([str(prof), str(tmp_path / "r36.tif"), "bad3.tif", "--wavelengths", "400:420:10"],
              ["output is XYZ"]),
             ([str(mid), str(tmp_path / "p5.tif"), "bad4.tif", "--wavelengths", "400:440:10"],
              ["output is MCS"]),
             ([str(prof), str(tmp_path / "xyz.tif"), "bad5.tif", "--reverse",
               "--wavelengths", "380-730"], ["--wavelengths", "START:STOP:STEP"]),
             ([str(prof), str(tmp_path / "xyz.tif"), "bad6.tif", "--reverse",
               "--wavelengths", "380:730:10", "--scheduler", "local"],
              ["--wavelengths is not available with --scheduler"]))
    for args, words in cases:
        args[2] = str(tmp_path / args[2])
        r = CliRunner().invoke(main, ["apply", *args, "-q"])
        assert r.exit_code == 2, r.output
        assert r.output.startswith("Error: ") and "Traceback" not in r.output, r.output
        for w in words:
            assert w in r.output, (w, r.output)
        assert not Path(args[2]).exists()
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith((".", "bad"))) == []
