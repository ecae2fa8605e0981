"""Cross-check with the ICC reference CMM (optional, DEVELOPERS.md): the soft proof's MID and
MVIS-normal profiles, compiled by iccFromXml and run by iccApplyNamedCmm as one MID -> MVIS
chain with the light and view as -ENV variables, give what our renderer gives."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from appear_cli import softproof as sp
from tests.test_softproof_cli import primaries_fit


def _tool(name: str) -> Path:
    folder = Path(os.environ.get("APPEAR_ICC_TOOLS") or "/work/iccref/bin")
    path = folder / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.skip(f"ICC reference tool {name} not found in {folder} (set APPEAR_ICC_TOOLS)")
    return path


def _reference(tmp_path, mid_icc, mvis_icc, unit_rows, light, view) -> np.ndarray:
    data = tmp_path / "in.txt"
    lines = ["'nc0008'\t; Data Format", "icEncodeFloat\t; Encoding", ""]
    lines += [" ".join(f"{v:.9g}" for v in row) for row in unit_rows]
    data.write_text("\n".join(lines) + "\n")
    env = {"lZ": light[0], "lA": light[1], "vZ": view[0], "vA": view[1]}
    cmd = [str(_tool("iccApplyNamedCmm")), str(data), "3:9", "0", str(mid_icc), "80"]
    for k, v in env.items():
        cmd += [f"-ENV:{k}", f"{v:.9g}"]
    cmd += [str(mvis_icc), "80"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    out = []
    for line in res.stdout.splitlines():
        if ";" not in line or line.lstrip().startswith(";"):
            continue
        try:
            vals = [float(t) for t in line.split(";")[0].split()]
        except ValueError:
            continue
        if len(vals) == 3:
            out.append(vals)
    assert len(out) == len(unit_rows), res.stdout[-2000:]
    return np.array(out)


@pytest.mark.parametrize("light,view", [((50.0, 180.0), (10.0, 20.0)), ((30.0, 75.0), (40.0, 250.0))])
def test_reference_cmm_renders_like_our_chain(tmp_path, light, view):
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import channel_ranges

    fit = primaries_fit("ward")
    prof = sp.ProfileRenderer.emit(fit, tmp_path)
    icc = {}
    for stem in ("ward-mid", "ward-mvis-normal"):
        icc[stem] = tmp_path / f"{stem}.icc"
        res = subprocess.run([str(_tool("iccFromXml")), str(tmp_path / f"{stem}.xml"), str(icc[stem])],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and icc[stem].exists(), res.stdout + res.stderr
    rng = np.random.default_rng(0)
    P = np.array([s["values"] for s in fit["samples"].values()])
    params = P[rng.integers(0, 8, size=(8, 9))]
    n = rng.normal(size=(8, 9, 3)) * 0.4
    n[..., 2] = 1.0
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    ours = prof(params.astype(np.float32), n.astype(np.float32), light, view).reshape(-1, 3)
    _, lo, hi = channel_ranges(get_model("ward"), True)
    x = np.concatenate([params, n], -1).astype(np.float32).astype(np.float64).reshape(-1, 8)
    ref = _reference(tmp_path, icc["ward-mid"], icc["ward-mvis-normal"], (x - lo) / (hi - lo), light, view)
    assert ours[:, 1].max() > 0.05
    assert (np.abs(ref - ours) / np.maximum(1.0, np.abs(ref))).max() < 1e-5
