"""appear apply on a TIFF against the ICC reference's own TIFF front end (iccApplyProfiles).

The reference writes an XYZ-PCS result as an 8-bit CIELAB TIFF (photometric 8), whatever
output encoding is asked for: TIFF has no XYZ photometric. So our float XYZ output, turned
into CIELAB (D50, colour-science) and the TIFF's 8-bit CIELAB codes (L* x 255/100, signed
a*, b*), must give the reference's codes (within one code where the reference's float32 CIELAB
rounds the other way). (An earlier benchmark note read
the reference's 8-bit codes as XYZ and reported a disagreement "up to 1.5".)

Skips without the reference tools (``APPEAR_ICC_TOOLS`` or PATH).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests import reftools

GOLDEN = Path(__file__).resolve().parent.parent / "fixtures" / "golden"


def _cielab8(xyz):
    """8-bit CIELAB TIFF codes of XYZ (Y = 1, PCS white D50)."""
    import colour

    lab = colour.XYZ_to_Lab(np.asarray(xyz, float), colour.XYZ_to_xy([0.9642, 1.0, 0.8249]))
    L = np.clip(np.rint(lab[..., 0] * 255.0 / 100.0), 0, 255).astype(np.uint8)
    ab = np.clip(np.rint(lab[..., 1:]), -128, 127).astype(np.int8).view(np.uint8)
    return np.concatenate([L[..., None], ab], axis=-1)


@pytest.mark.parametrize("tI, tR", [(30, 10), (0, 45), (60, 0)])
def test_ward_mid_mvis_tiff_matches_the_reference_front_end(tmp_path, tI, tR):
    import tifffile
    from click.testing import CliRunner

    from appear_cli.cli import main

    apply_tool = reftools.tool("iccApplyProfiles")
    rng = np.random.default_rng(tI + 7 * tR)
    n = 24
    mid = np.concatenate([rng.uniform(0.05, 0.8, (n, n, 3)), rng.uniform(0.0, 0.3, (n, n, 1)),
                          rng.uniform(0.05, 0.5, (n, n, 1))], axis=-1).astype(np.float32)
    src = tmp_path / "mid.tif"
    tifffile.imwrite(src, mid, photometric="minisblack", planarconfig="contig")
    iccs = [reftools.compile_xml(GOLDEN / f"{x}.xml", tmp_path / f"{x}.icc") for x in ("mid-ward", "mvis-ward")]
    ref = tmp_path / "ref.tif"
    res = subprocess.run([str(apply_tool), str(src), str(ref), "4", "0", "0", "0", "0", str(iccs[0]), "0",
                          "-ENV:tI", str(tI), "-ENV:tR", str(tR), str(iccs[1]), "0"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and ref.exists(), res.stdout[-2000:] + res.stderr
    page = tifffile.TiffFile(ref).pages[0]
    assert page.photometric == 8 and page.dtype == np.uint8        # the reference's CIELAB output
    ours = tmp_path / "ours.tif"
    r = CliRunner().invoke(main, ["apply", str(GOLDEN / "mid-ward.xml"), "-e", f"tI={tI}", "-e", f"tR={tR}",
                                  str(GOLDEN / "mvis-ward.xml"), str(src), str(ours), "-q"])
    assert r.exit_code == 0, r.output
    d = np.abs(_cielab8(tifffile.imread(ours)).astype(int) - tifffile.imread(ref).astype(int))
    # the reference forms CIELAB in float32 from its XYZ, we in float64 (colour-science): a code
    # can fall on the other side of a rounding boundary (1 of 1,728 in one of these cases)
    assert d.max() <= 1 and (d == 0).mean() > 0.995, (d.max(), (d == 0).mean())
