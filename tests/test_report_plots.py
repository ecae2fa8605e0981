"""The demo report's plot helpers (appear_cli/demo/report.py): axis direction and paired curves."""

import numpy as np


def test_maps_have_y_up_the_image_row_0_on_top(tmp_path, monkeypatch):
    """The maps' y axis runs up the image as the project's image axes do (appear_cli.softproof.normals:
    y towards row 0; softproof's light azimuth 90 is the top of the image), row 0 drawn on top."""
    from appear_cli.demo import report

    figs = []
    monkeypatch.setattr(report, "_save", lambda fig, path: figs.append(fig))
    report.plot_map(tmp_path / "m.png", np.arange(12.0).reshape(3, 4), "t", "v", pitch_mm=0.5)
    ax = figs[0].axes[0]
    assert ax.get_ylim() == (0.0, 1.5) and ax.get_xlim() == (0.0, 2.0)
    assert ax.images[0].origin == "upper"          # row 0 (values 0..3) at the top, y = 1.5
    assert "up" in ax.get_ylabel()


def test_paired_curves_share_a_colour_the_second_dashed(tmp_path, monkeypatch):
    """plot_profiles(pairs=True): each (measured, estimated) pair in one colour, the second dashed;
    without pairs every curve has its own colour."""
    from appear_cli.demo import report

    figs = []
    monkeypatch.setattr(report, "_save", lambda fig, path: figs.append(fig))
    x = np.arange(5.0)
    curves = [("a", x), ("a est", x + 1), ("b", x * 2), ("b est", x * 3)]
    report.plot_profiles(tmp_path / "p.png", x, curves, "t", "x", "y", pairs=True)
    report.plot_profiles(tmp_path / "q.png", x, curves, "t", "x", "y")
    paired, plain = (f.axes[0].get_lines() for f in figs)
    assert [ln.get_color() for ln in paired] == ["C0", "C0", "C1", "C1"]
    assert [ln.get_linestyle() for ln in paired] == ["-", "--", "-", "--"]
    assert len({ln.get_color() for ln in plain}) == 4


def test_luminance_legend_names_the_incidences_only():
    """The legend of the fit plots lists the incidences (its title: theta_i); "measured" is in
    the plot's title, not glued to the first entry."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from appear_cli.brdf.plots import _draw_luminance

    fig, ax = plt.subplots()
    ti = np.array([0.0, 0.0, 45.0, 45.0])
    tr = np.array([0.0, 10.0, 45.0, 60.0])
    _draw_luminance(ax, ti, tr, np.array([50.0, 20.0, 80.0, 30.0]), {})
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    title = ax.get_legend().get_title().get_text()
    plt.close(fig)
    assert texts == ["0°", "45°"] and title == "θi"
