"""Cross-check with the ICC reference tools, when they are present locally (DEVELOPERS.md).

``iccFromXml`` must accept every golden profile; ``iccApplyNamedCmm`` must give what the
Python math gives for a spectral A2B3 and a flat Ward MVIS at a few environment values.
The tools are looked for in ``$APPEAR_ICC_TOOLS``, else ``/work/iccref/bin``; the tests
skip when they are absent (nothing in the project depends on them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests import golden


def _tool(name: str) -> Path:
    folder = Path(os.environ.get("APPEAR_ICC_TOOLS") or "/work/iccref/bin")
    path = folder / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        found = shutil.which(name, path=str(folder))
        if not found:
            pytest.skip(f"ICC reference tool {name} not found in {folder} (set APPEAR_ICC_TOOLS)")
        path = Path(found)
    return path


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_iccfromxml_accepts_golden_profiles(tmp_path, case):
    tool = _tool("iccFromXml")
    out = tmp_path / f"{case}.icc"
    res = subprocess.run([str(tool), str(golden.golden_path(case)), str(out)], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0 and out.exists() and out.stat().st_size > 128, res.stdout + res.stderr


def _apply(tmp_path, icc: Path, space: str, rows: np.ndarray, intent: int, env: dict | None = None,
           n_out: int = 3) -> np.ndarray:
    tool = _tool("iccApplyNamedCmm")
    data = tmp_path / "in.txt"
    lines = [f"'{space}'\t; Data Format", "icEncodeFloat\t; Encoding", ""]
    lines += [" ".join(f"{v:.9g}" for v in row) for row in rows]
    data.write_text("\n".join(lines) + "\n")
    cmd = [str(tool), str(data), "3:9", "0"]
    for k, v in (env or {}).items():
        cmd += [f"-ENV:{k}", f"{v:g}"]
    cmd += [str(icc), str(intent)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    out = []
    for line in res.stdout.splitlines():
        head = line.split(";")[0].split()
        try:
            vals = [float(t) for t in head]
        except ValueError:
            continue
        if len(vals) == n_out:
            out.append(vals)
    assert len(out) == len(rows), res.stdout
    return np.array(out)


def _icc(tmp_path, case: str) -> Path:
    tool = _tool("iccFromXml")
    out = tmp_path / f"{case}.icc"
    subprocess.run([str(tool), str(golden.golden_path(case)), str(out)], check=True, capture_output=True,
                   timeout=120)
    return out


def test_reference_cmm_spectral_a2b3(tmp_path):
    from appear_cli.colorimetry import reflectance_to_xyz
    from appear_cli.iccmax.emit.spectral import check_colours
    from appear_cli.spectral import load_estimator

    est = load_estimator(golden.load_model("spectral-pi-d50"))
    R = check_colours(est.grid, 200, 1)
    got = _apply(tmp_path, _icc(tmp_path, "spectral-pi-d50"), "nc0024", R, 3)
    ref = reflectance_to_xyz(R, est.grid, est.illuminant, est.observer) / 100.0
    np.testing.assert_allclose(got, ref, atol=2e-5)


def test_reference_cmm_mvis_ward(tmp_path):
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import reference_mvis

    rng = np.random.default_rng(0)
    P = np.c_[rng.uniform(0.05, 0.9, (50, 3)), rng.uniform(0, 0.5, 50), rng.uniform(0.1, 0.5, 50)]
    icc = _icc(tmp_path, "mvis-ward")
    for ti, tr in ((0, 45), (30, 20), (40, -10)):
        got = _apply(tmp_path, icc, "mc0005", P, 80, {"tI": ti, "tR": tr})
        ref = reference_mvis(get_model("ward"), P, golden.D50, "fit", theta_i=ti, theta_r=tr)
        np.testing.assert_allclose(got, ref, rtol=1e-4, atol=2e-5)
