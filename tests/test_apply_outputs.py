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
