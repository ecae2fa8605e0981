"""`appear demo` writes viewer.html, links it from index.html, and the page renders the demo's
wedge relief (Appendix C pairs) as the demo's own PNG sweep does (headless Chromium)."""

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from tests import viewer_browser as vb


@pytest.fixture
def demo_out(small_demo):
    return small_demo  # the session's small demo (tests/conftest.py)


def test_demo_links_the_viewer(demo_out):
    html = (demo_out / "index.html").read_text()
    m = re.search(r'<a href="viewer.html#probe=(\d+),(\d+)">', html)
    assert m, "index.html links viewer.html at a probe pixel"
    # the pixel it opens on is on the 15 degree face, as the note says (its normal from the
    # appearance TIFF)
    from appear_cli.io.appearance import open_appearance

    with open_appearance(demo_out / "appearance.tif") as src:
        _, normals = src.read()
    stride = json.loads((demo_out / "demo-summary.json").read_text())["softproof"]["viewer"]["stride"]
    x, y = int(m.group(1)) * stride, int(m.group(2)) * stride     # viewer pixel -> map pixel
    slope = np.degrees(np.arccos(float(normals[y, x, 2])))
    assert abs(slope - 15.0) < 0.5, slope
    assert "opens on a pixel of the 15 degree face" in html
    page = (demo_out / "viewer.html").read_text()
    cfg = json.loads(re.search(r"const CONFIG = (\{.*?\});\n", page).group(1))
    summary = json.loads((demo_out / "demo-summary.json").read_text())
    app = summary["softproof"]["appearance"]
    assert cfg["sets"] == ["AIB", "IB"] and (cfg["width"], cfg["height"]) == (app["width"], app["height"])
    assert summary["softproof"]["viewer"]["path"] == "viewer.html"


@pytest.mark.skipif(vb.chromium() is None, reason="no chromium for the browser tests")
def test_demo_viewer_matches_the_demo_sweep(demo_out, tmp_path):
    from PIL import Image

    summary = json.loads((demo_out / "demo-summary.json").read_text())
    renders = summary["softproof"]["renders"]
    lights = ";".join(f"{r['light'][0]:g},{r['light'][1]:g}" for r in renders)
    view = "{:g},{:g}".format(*renders[0]["view"])
    dom, err = vb.dump_dom(demo_out / "viewer.html", f"light={lights}&view={view}&check", tmp_path)
    assert vb.pre_text(dom, "appear-errors") == "" and vb.console_errors(err) == []
    urls = vb.pre_text(dom, "appear-check").splitlines()
    assert len(urls) == len(renders)
    for url, r in zip(urls, renders):
        img = vb.decode_png_data_url(url).astype(int)
        ref = np.asarray(Image.open(demo_out / r["png_path"]).convert("RGB")).astype(int)
        p99 = np.percentile(np.abs(img - ref), 99, axis=(0, 1))
        assert (p99 <= 3).all(), (r["light"], p99)
