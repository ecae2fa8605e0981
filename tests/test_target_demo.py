"""The demo's target step (issue #16): the Appendix C target soft-proofed under a light sweep."""

from __future__ import annotations

import json

import numpy as np
import pytest
import tifffile

from appear_cli.target.layout import SLOPES, build_layout
from appear_cli.target.printmodel import cmyk_to_xyz


@pytest.fixture(scope="module")
def step(tmp_path_factory):
    from appear_cli.demo.run import _step_brdf
    from appear_cli.target.demo import target_step

    out = tmp_path_factory.mktemp("demo-target")
    lines, sections = [], []
    fit, _ = _step_brdf(out, 1, True, lines, sections, "ward")
    result = target_step(out, fit, "small", "0:60:30", True, lines, sections)
    return out, fit, result, lines, sections


def test_colour_map_is_the_print_model_of_each_patch(step):
    out, fit, result, _, _ = step
    dpi = result["dpi"]
    lay = build_layout("wedges", SLOPES, wedges=1)
    xyz = tifffile.imread(out / "target" / "target-xyz.tif")
    prim = {n: np.asarray(s["xyz_045"]) / 100 for n, s in fit["samples"].items()}
    pitch = 25.4 / dpi
    for p in lay.patches:
        x, y = p.centre
        got = xyz[int(y / pitch), int(x / pitch)]
        eight_bit = np.round(np.asarray(p.cmyk) * 255 / 100) * 100 / 255  # the CMYK image's values
        assert np.allclose(got, cmyk_to_xyz(eight_bit, prim), atol=1e-6), p
        assert np.allclose(got, cmyk_to_xyz(p.cmyk, prim), atol=5e-3), p
    assert xyz.shape[:2] == tuple(result["size"][::-1])


def test_light_sweep_lights_the_faces_turned_to_it(step):
    """Light from the top (azimuth 90) at 30 and 60 degrees: the rising faces (15, 45 degrees)
    are brighter than the faces turned away (30, 60 degrees), and at 60 degrees zenith the
    faces at 30 and 60 degrees, turned more than 90 degrees from the light, are black."""
    out, _, result, lines, sections = step
    rows = {r[0]: dict(zip(SLOPES, r[1:])) for r in result["mean_y"]}
    assert set(rows) == {"0", "30", "60"}
    for z in ("30", "60"):
        assert rows[z][15.0] > rows[z][30.0] and rows[z][45.0] > rows[z][60.0]
    assert rows["60"][30.0] == pytest.approx(0, abs=1e-6) and rows["60"][60.0] == pytest.approx(0, abs=1e-6)
    summary = json.loads((out / "target" / "softproof-summary.json").read_text())
    assert summary["height_scale"] == pytest.approx(1.0 / (25.4 / result["dpi"]))  # read as mm at the dpi
    assert (out / "target" / "target-proof_sheet.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sections[-1].title.startswith("5. The printed target") and lines[-1].startswith("target: 60 patches")
