"""Cross-check with the ICC reference CMM (optional, DEVELOPERS.md): the soft proof's MID and
MVIS-normal profiles, compiled by iccFromXml and run by iccApplyNamedCmm as one MID -> MVIS
chain with the light and view as -ENV variables, give what our renderer gives."""

import numpy as np
import pytest

from appear_cli import softproof as sp
from tests import reftools
from tests.test_softproof_cli import primaries_fit


def _reference(tmp_path, mid_icc, mvis_icc, unit_rows, light, view) -> np.ndarray:
    env = {"lZ": light[0], "lA": light[1], "vZ": view[0], "vA": view[1]}
    return reftools.apply_named_cmm(tmp_path, "nc0008", unit_rows, [(mid_icc, 80, {}), (mvis_icc, 80, env)], 3)


@pytest.mark.parametrize("light,view", [((50.0, 180.0), (10.0, 20.0)), ((30.0, 75.0), (40.0, 250.0))])
def test_reference_cmm_renders_like_our_chain(tmp_path, light, view):
    from appear_cli.brdf.models import get_model
    from appear_cli.iccmax.emit.brdf import channel_ranges

    fit = primaries_fit("ward")
    prof = sp.ProfileRenderer.emit(fit, tmp_path)
    icc = {}
    for stem in ("ward-mid", "ward-mvis-normal"):
        icc[stem] = tmp_path / f"{stem}.icc"
        reftools.compile_xml(tmp_path / f"{stem}.xml", icc[stem])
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
