"""`appear demo --size small`: runs end to end and writes index.html with its images."""

import re

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.demo.run import FACE_ANGLES, FLAT, TEXTURE, simulated_slopes, wedge_relief
from appear_cli.softproof.normals import height_to_normals, slope_angle


@pytest.mark.parametrize("scale", [0.5, 1.0])
def test_wedge_faces_have_their_appendix_c_angles(scale):
    r = wedge_relief(scale)
    s = slope_angle(height_to_normals(r.height_mm, 1.0 / r.pitch_mm))
    for lab, angle in FACE_ANGLES.items():
        m = r.labels == lab
        assert m.sum() > 20
        np.testing.assert_allclose(s[m], angle, atol=1e-4)
    assert s[r.labels == FLAT].max() < 1e-9
    assert 3 < s[r.labels == TEXTURE].max() < 45
    # rising faces lean to -x, falling faces to +x
    n = height_to_normals(r.height_mm, 1.0 / r.pitch_mm)
    assert (n[r.labels == 1][:, 0] < 0).all() and (n[r.labels == 2][:, 0] > 0).all()


def test_simulated_slopes_file():
    s = simulated_slopes([90, 93, 77], [5, 5, 4])
    assert s["format"] == "appear-slopes" and s["slopes_deg"] == [0, 15, 30, 45, 60]
    assert s["white"][0] == [90, 93, 77] and s["black"][0] == [5, 5, 4]
    assert s["white"][-1][1] < 93 and s["black"][-1][1] > 5


@pytest.fixture
def demo_dir(small_demo):
    return small_demo  # the session's small demo (tests/conftest.py)


def test_demo_writes_index_with_images(demo_dir):
    html = (demo_dir / "index.html").read_text()
    images = re.findall(r'<img class="(?:plot|map)" src="([^"]+)"', html)
    assert "proof_sheet.png" in images and "profile-Y.png" in images and "height.png" in images
    for src in images:
        data = (demo_dir / src).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n", src
    for name in ("appearance.tif", "primaries.json", "slopes.json", "spectral-poly3.xml",
                 "ward-mid.xml", "ward-mvis-normal.xml", "proof_L0.png", "proof_L60.png"):
        assert (demo_dir / name).is_file(), name
    assert "max |profiles - model|" in html


def test_demo_profile_engine_matches_model(demo_dir):
    import json
    summary = json.loads((demo_dir / "demo-summary.json").read_text())
    assert summary["softproof"]["engine"] == "profiles"
    assert len(summary["softproof"]["renders"]) == 3
    html = (demo_dir / "index.html").read_text()
    # the table rows list the largest |profiles - model| per light angle: all tiny
    table = html.split("max |profiles - model|")[1].split("</table>")[0]
    diffs = [float(c) for c in re.findall(r"<tr><td>\d+</td><td>[^<]*</td><td>([^<]+)</td>", table)]
    assert len(diffs) == 3 and max(diffs) < 1e-4


def test_unknown_model_writes_nothing(tmp_path):
    """An unknown --model is refused before the output folder is made (it used to leave the
    spectral step's files behind)."""
    out = tmp_path / "demo"
    r = CliRunner().invoke(main, ["demo", "-o", str(out), "--size", "small", "--model", "nosuch", "-q"])
    assert r.exit_code == 2, r.output
    assert "Error: unknown BRDF model 'nosuch'" in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_report_shows_plots_at_their_size_and_maps_sharp(demo_dir):
    """Plots carry no width (shrinking made their labels unreadable); only maps are pixelated."""
    html = (demo_dir / "index.html").read_text()
    plots = re.findall(r'<img class="plot" src="([^"]+)"([^>]*)>', html)
    maps = re.findall(r'<img class="map" src="([^"]+)"', html)
    assert {"spectral-estimates.png", "height.png", "profile-Y.png", "brdf-primaries.png"} <= {p for p, _ in plots}
    assert all("width=" not in rest for _, rest in plots)
    assert "colour.png" in maps
    assert "img.map { image-rendering: pixelated; }" in html
    assert "image-rendering" not in html.split("img.map")[0]
    assert "`" not in html and "simulated: simulated" not in html
    assert "clipped" in html and "outside the sRGB display range" in html


def test_report_states_the_ridge_heights_of_the_relief_it_drew(demo_dir):
    """The text's ridge heights and highest pixels come from the relief (small demo: scale 0.5)."""
    import tifffile

    from appear_cli.demo.run import FACE15, FACE30, FACE45, FACE60, SIZES, wedge_relief

    html = (demo_dir / "index.html").read_text()
    relief = wedge_relief(SIZES["small"]["scale"])
    assert relief.ridges_mm == (0.5, 1.0)
    assert "ridge 0.5 mm high" in html and "ridge 1 mm high" in html
    h = tifffile.imread(demo_dir / "height.tif")
    a = h[:, relief.faces[FACE15][0]:relief.faces[FACE30][1] + 1].max()
    b = h[:, relief.faces[FACE45][0]:relief.faces[FACE60][1] + 1].max()
    assert f"hold {a:.2f} and {b:.2f} mm" in html
    assert 0.45 < a <= 0.5 and 0.95 < b <= 1.0


def test_luminance_plot_labels_several_ticks(tmp_path):
    """The symlog axis of the fit plots had one tick label; now linear ticks to 100, then 1-2-5."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from appear_cli.brdf.plots import _draw_luminance

    fig, ax = plt.subplots()
    ti = np.array([45.0, 45.0, 45.0])
    tr = np.array([0.0, 45.0, 60.0])
    _draw_luminance(ax, ti, tr, np.array([20.0, 900.0, 40.0]), {45.0: (tr, np.array([20.0, 950.0, 40.0]))})
    labels = [t.get_text() for t in ax.get_yticklabels()]
    plt.close(fig)
    assert labels == ["0", "25", "50", "75", "100", "200", "500", "1000"]


def test_report_text_of_the_small_demo(demo_dir):
    """Plain wording (issue #18): one start (not "start(s)"), no nested brackets, the BRDF
    table and the paired spectral curves explained."""
    html = (demo_dir / "index.html").read_text()
    assert "(1 start, mean Delta E00 objective)" in html and "start(s)" not in html
    assert "(colour-science))" not in html
    assert "the largest difference from the parameters the synthetic data were generated with" in html
    assert "measured (solid) and estimated (dashed, same colour)" in html
