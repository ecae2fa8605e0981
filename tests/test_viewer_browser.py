"""The viewer page in a real headless Chromium (issue #14): its WebGL2 rendering against
``appear softproof``'s PNG previews, its cursor readout against the model evaluated in
Python, and the interactive page (controls, no errors, a screenshot that is not blank).

Skips when no Chromium is installed (``.ci/run`` installs Debian's). Each browser launch costs
a few seconds, so one page load renders several geometries (check mode takes lists) and one
launch checks every model's page (frames of a batch page, ``viewer_browser.check_pages``).
"""

import json

import numpy as np
import pytest

from appear_cli.io.tiff import write_tiff
from tests import viewer_browser as vb
from tests.test_softproof_cli import primaries_fit, slopes_file

pytestmark = pytest.mark.skipif(vb.chromium() is None, reason="no chromium for the browser tests")

H, W = 40, 64
PITCH = 0.1   # mm


def relief():
    """A wedge (30 degree face rising to +x, 60 degree face falling) and a round bump."""
    x = np.arange(W) * PITCH
    h = np.zeros((H, W))
    up, top = np.tan(np.radians(30)), 16 * PITCH * np.tan(np.radians(30))
    for c in range(W):
        if 6 <= c < 22:
            h[:, c] = (c - 6) * PITCH * up
        elif c >= 22:
            h[:, c] = max(0.0, top - (c - 22) * PITCH * np.tan(np.radians(60)))
    yy, xx = np.mgrid[0:H, 0:W]
    h += 0.35 * np.exp(-((xx - 48) ** 2 + (yy - 20) ** 2) / 50.0)
    return h, x


def make_inputs(d, model):
    fit = primaries_fit(model)
    (d / "prim.json").write_text(json.dumps(fit))
    (d / "slopes.json").write_text(json.dumps(slopes_file(fit)))
    xyz = np.array([s["xyz_045"] for s in fit["samples"].values()]) / 100.0
    colour = xyz[np.arange(H) * 8 // H][:, None, :].repeat(W, 1)
    write_tiff(d / "c.tif", colour.astype(np.float32))
    write_tiff(d / "h.tif", relief()[0].astype(np.float32))
    return fit


def softproof(d, out, light, view="0,0", sweep=None, viewer=None, slopes=True, xyz_out=None):
    from appear_cli import softproof as sp
    from appear_cli.softproof.viewer import softproof_with_viewer

    args = dict(height=d / "h.tif", pitch=f"{PITCH}mm", height_unit="1mm",
                slopes=d / "slopes.json" if slopes else None, light=light, view=view, sweep=sweep,
                appearance_out=d / f"{out}.tif", xyz_out=xyz_out, quiet=True)
    if viewer:
        return softproof_with_viewer(d / viewer, d / "c.tif", d / "prim.json", d / f"{out}.png", **args)
    return sp.softproof(d / "c.tif", d / "prim.json", d / f"{out}.png", **args)


def read_png(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def assert_close(img, ref, what):
    assert img.shape == ref.shape, what
    d = np.abs(img - ref)
    p99 = np.percentile(d, 99, axis=(0, 1))
    assert (p99 <= 3).all(), f"{what}: 99th percentile |difference| per channel {p99}, max {d.max()}"
    return d


# sweep of light zeniths at azimuth 180 (from -x): 0 overhead, 40 is behind the 60 degree face
# (its normal leans 60 degrees to +x), 80 grazing on the flat parts
SWEEP = (0, 40, 80)


MODELS = ("ward", "ct5", "ct7", "ct9", "blinn-phong", "lafortune")


def model_case(d, model):
    """Inputs, ``appear softproof`` PNGs (profiles engine) and the page of one model, and the
    check-mode fragment rendering the same geometries. ward and ct5 also at an oblique light
    and view out of the plane, through the page's IB set (against a proof without slopes) and
    as the draft shown while dragging."""
    from appear_cli.softproof.viewer import write_viewer

    fit = make_inputs(d, model)
    full = model in ("ward", "ct5")
    softproof(d, "p", "45,180", sweep="0:80:40", viewer="v.html" if full else None)
    refs = [read_png(d / f"p_L{z}.png") for z in SWEEP]
    lights, views, sets = [f"{z},180" for z in SWEEP], ["0,0"] * 3, ["AIB" if full else "appearance"] * 3
    steps, evs = [1] * len(lights), [0.0] * len(lights)
    if full:
        softproof(d, "q", "60,30", view="30,250", xyz_out=d / "q-xyz.tif")
        softproof(d, "r", "50,160", view="10,20", slopes=False)
        refs += [read_png(d / "q.png"), read_png(d / "r.png")]
        lights += ["60,30", "50,160", "0,180"]
        views += ["30,250", "10,20", "0,0"]
        sets += ["AIB", "IB", "AIB"]
        steps += [1, 1, 3]
        # the draft (every 3rd pixel, blown up): canvas row R shows map row
        # H-1-3*floor((H-1-R)/3) (blocks counted from the bottom, as WebGL's rows), column c 3*floor(c/3)
        rows = H - 1 - 3 * ((H - 1 - np.arange(H)) // 3)
        refs.append(refs[0][rows][:, 3 * (np.arange(W) // 3)])
        # exposure: the PNG encoding of 2^EV times the rendered XYZ
        from appear_cli.io.tiff import open_tiff
        from appear_cli.softproof import preview_rgb8

        with open_tiff(d / "q-xyz.tif") as t:
            xyz = t.read().astype(float)
        for ev in (1.5, -2.0):
            refs.append(preview_rgb8(xyz * 2.0 ** ev, np.asarray(fit["white"]))[0].astype(int))
            lights.append("60,30")
            views.append("30,250")
            sets.append("AIB")
            steps.append(1)
        evs += [0.0, 0.0, 0.0, 1.5, -2.0]
    else:
        write_viewer(d / "p.tif", d / "v.html")
    fragment = (f"light={';'.join(lights)}&view={';'.join(views)}&set={';'.join(sets)}"
                f"&step={';'.join(map(str, steps))}&exposure={';'.join(map(str, evs))}&check")
    labels = [f"{model} light {l} view {v} {s} step {k} exposure {e}"
              for l, v, s, k, e in zip(lights, views, sets, steps, evs)]
    return refs, labels, fragment


PROBE = ((14, 11), (35.0, 200.0), (20.0, 10.0))      # pixel, light, view of the readout check


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    """Every model's page and the readout page, checked in one browser launch."""
    cases, pages = {}, []
    for model in MODELS:
        d = tmp_path_factory.mktemp(model)
        cases[model] = model_case(d, model)
        pages.append((d / "v.html", cases[model][2]))
    d = tmp_path_factory.mktemp("probe")
    fit = make_inputs(d, "ct7")
    softproof(d, "p", "45,180")
    from appear_cli.softproof.viewer import write_viewer

    write_viewer(d / "p.tif", d / "v.html")
    (x, y), light, view = PROBE
    pages.append((d / "v.html", f"light={light[0]},{light[1]}&view={view[0]},{view[1]}&check&probe={x},{y}"))
    results, err = vb.check_pages(pages, d)
    assert vb.console_errors(err) == []
    return cases, results, (d, fit)


@pytest.mark.parametrize("model", MODELS)
def test_webgl_rendering_matches_softproof_png(model, checked):
    """The check-mode canvas against ``appear softproof``'s PNG (profiles engine): p99 <= 3/255
    per channel, at light zeniths 0, 40 (behind the 60 degree face) and 80 (grazing)."""
    cases, results, _ = checked
    refs, labels, _ = cases[model]
    res = results[MODELS.index(model)]
    assert res is not None, "the page did not answer"
    assert res["errors"] == "", res["errors"]
    urls = res["check"].splitlines()
    assert len(urls) == len(refs)
    # the reference images show what they should: shadowed face black, sloped faces differ
    assert refs[1][:, 23:27].max() == 0 and refs[0][:, 8:20].mean() != refs[0][:, 1:5].mean()
    for url, ref, what in zip(urls, refs, labels):
        assert_close(vb.decode_png_data_url(url).astype(int), ref, what)


def test_probe_readout_and_plot_match_the_model(checked):
    """The cursor readout (XYZ, Lab) and the Y-against-zenith curve, computed by the page's
    shader, against the model evaluated in Python and colour-science's Lab."""
    import colour

    from appear_cli.brdf.models import get_model
    from appear_cli.io.appearance import open_appearance
    from appear_cli.softproof import render_model

    _, results, (d, fit) = checked
    res = results[-1]
    assert res is not None and res["errors"] == ""
    probe = json.loads(res["probe"])
    with open_appearance(d / "p.tif") as src:
        params, normals = src.read()
    white = np.asarray(fit["white"])
    (x, y), light, view = PROBE
    assert probe["pixel"] == [x, y] and probe["light"] == list(light) and probe["view"] == list(view)
    p, n = params[y, x].astype(float), normals[y, x].astype(float)
    ref = render_model(get_model("ct7"), p, n, light, view, white)
    np.testing.assert_allclose(probe["xyz"], ref, rtol=2e-3, atol=1e-5)
    lab_ref = colour.XYZ_to_Lab(np.asarray(probe["xyz"]), colour.XYZ_to_xy(white))
    np.testing.assert_allclose(probe["lab"], lab_ref, atol=1e-3)
    zen = np.linspace(0, 89, 90)
    curve = [render_model(get_model("ct7"), p, n, (z, light[1]), view, white)[1] for z in zen]
    np.testing.assert_allclose(probe["curve_y"], curve, rtol=2e-3, atol=1e-5)
    assert max(curve) > 2 * min(curve)         # the curve has a shape to compare


def test_interactive_page_controls_and_screenshot(tmp_path):
    """The interactive page: its controls are in the DOM, it starts without errors, and its
    screenshot shows a rendered image (not blank) beside the panel."""
    make_inputs(tmp_path, "ward")
    softproof(tmp_path, "p", "45,180", viewer="v.html")
    dom, err = vb.dump_dom(tmp_path / "v.html", "probe=30,12", tmp_path, budget_ms=5000)
    assert 'data-ready="interactive"' in dom
    assert vb.pre_text(dom, "appear-errors") == "" and vb.console_errors(err) == []
    for ident in ("lz", "la", "vz", "va", "ev", "clip", "set-AIB", "set-IB", "dial-light", "dial-view", "plot"):
        assert f'id="{ident}"' in dom, ident
    readout = vb.pre_text(dom, "readout")
    assert "XYZ (Y = 100)" in readout and "Lab (D50)" in readout and "pixel 30, 12" in readout
    shot = tmp_path / "shot.png"
    err = vb.screenshot(tmp_path / "v.html", shot, tmp_path, budget_ms=5000)
    assert vb.console_errors(err) == []
    img = read_png(shot)
    assert img.shape[:2] == (900, 1400)
    left = img[60:500, 20:900]                 # the stage with the rendered map
    assert left.std() > 20 and len(np.unique(left.reshape(-1, 3), axis=0)) > 50


def test_plot_drawn_for_the_initial_point(tmp_path):
    """Opened without a probe pixel, the page reads out the map's centre and draws its
    Y-against-zenith curve at once (the plot was an empty axis until the cursor moved): the
    plot canvas holds the curve's 90 points and its green line shows in the screenshot."""
    make_inputs(tmp_path, "ward")
    softproof(tmp_path, "p", "45,180", viewer="v.html")
    dom, err = vb.dump_dom(tmp_path / "v.html", "", tmp_path, budget_ms=5000)
    assert 'data-ready="interactive"' in dom and vb.console_errors(err) == []
    assert 'id="plot" width="620" height="340" data-curve="90"' in dom
    readout = vb.pre_text(dom, "readout")
    assert f"pixel {W // 2}, {H // 2} (of the full map; its centre" in readout and "XYZ (Y = 100)" in readout
    shot = tmp_path / "shot.png"
    err = vb.screenshot(tmp_path / "v.html", shot, tmp_path, budget_ms=5000)
    assert vb.console_errors(err) == []
    img = read_png(shot)
    plot = img[690:900, 640:1000]              # the plot's panel, below the map, right of the readout
    green = np.all(np.abs(plot - [0x7f, 0xe0, 0x8f]) <= 12, axis=-1)
    cols = np.nonzero(green.any(axis=0))[0]
    assert green.sum() > 100 and cols.max() - cols.min() > 200, (green.sum(), cols)  # across the axis
    assert np.all(np.abs(img - [0x7f, 0xe0, 0x8f]).max(axis=-1)[:680] > 12)  # its colour only there
