"""PNG plots of gonio data against models (matplotlib, Agg backend), like the seed's figures.

* :func:`plot_luminance`: Y against reflection angle, one colour per incidence angle, measured
  (markers) and predicted (lines) (Article IV Fig. 9-13, Article V Fig. 3);
  :func:`plot_luminance_grid` the same for several samples in one figure.
* :func:`plot_patches`: sRGB patch grids, incidence down and reflection across, measured above
  predicted (Article IV Fig. 14, Article V Fig. 6-8); XYZ above the diffuse white clips to white.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    from appear_cli.fileio import atomic_output

    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})


#: Y ticks of the luminance plots (Y = 100 scale): linear up to the diffuse white, then a
#: 1-2-5 sequence on the logarithmic part of the symlog axis.
_Y_TICKS = (0, 25, 50, 75, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000)


def _draw_luminance(ax, theta_i, theta_r, y_measured, curves, labels=("measured", "model"),
                    legend=True):
    """Markers (measured) and lines (model) of Y against theta_r, one colour per incidence."""
    plt = _plt()
    incid = sorted(set(np.round(theta_i, 6).tolist()))
    cmap = plt.get_cmap("viridis")
    for k, ti in enumerate(incid):
        col = cmap(k / max(1, len(incid) - 1))
        m = np.abs(theta_i - ti) < 1e-6
        order = np.argsort(theta_r[m])
        # the legend names the incidences only: its title says theta_i, the plot's title which
        # are markers and which lines (a first entry "measured 0°" read as "only 0° measured")
        ax.plot(theta_r[m][order], y_measured[m][order], "o", ms=3.5, color=col, label=f"{ti:g}°")
        if ti in curves:
            tr, y = curves[ti]
            ax.plot(tr, y, "-", lw=1.2, color=col)
    ax.set_yscale("symlog", linthresh=100, linscale=1.0)
    top = max([float(np.nanmax(y_measured))] + [float(np.nanmax(c[1])) for c in curves.values()] + [100.0])
    ticks = [t for t in _Y_TICKS if t <= top * 1.05] or [0, 100]
    if ticks[-1] < top:  # the next tick above the data, so the highest value has a label beside it
        ticks += [t for t in _Y_TICKS if t >= top][:1]
    ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_ylim(min(0.0, float(np.nanmin(y_measured))), ticks[-1] * 1.05)
    if legend:
        ax.legend(fontsize=7, ncol=2, title="θi", title_fontsize=7)
    ax.grid(alpha=0.3)


def plot_luminance(path, title, theta_i, theta_r, y_measured, curves, labels=("measured", "model")):
    """Y (Y = 100 scale) against ``theta_r`` per incidence, written as a PNG.

    Parameters
    ----------
    path : str or path_like
        The PNG file.
    title : str
        The figure's title.
    theta_i : ndarray, shape (n,)
        Incidence of each measurement, degrees.
    theta_r : ndarray, shape (n,)
        Reflection of each measurement, degrees.
    y_measured : ndarray, shape (n,)
        Measured Y, Y = 100 (markers).
    curves : dict
        ``{theta_i: (theta_r, Y)}``, the lines (:func:`model_curves`).
    labels : tuple of str, optional
        Names of the two data sets, e.g. ``("measured", "model")``.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    _draw_luminance(ax, theta_i, theta_r, y_measured, curves, labels)
    ax.set_xlabel("reflection angle θr (degrees; mirror at θr = θi)")
    ax.set_ylabel("Y (perfect diffuser = 100)")
    ax.set_title(f"{title}  (markers {labels[0]}, lines {labels[1]})", fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_luminance_grid(path, title, panels, labels=("measured", "model"), columns=4):
    """Several samples' luminance plots in one figure.

    Parameters
    ----------
    path, title
        As :func:`plot_luminance`.
    panels : sequence of tuple
        ``(name, theta_i, theta_r, y_measured, curves)`` as :func:`plot_luminance` takes them.
    labels
        As :func:`plot_luminance`.
    columns : int, optional
        Panels per row.
    """
    plt = _plt()
    rows = -(-len(panels) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.1 * columns, 2.5 * rows + 0.6), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= len(panels):
            ax.set_axis_off()
            continue
        name, ti, tr, y, curves = panels[k]
        _draw_luminance(ax, ti, tr, y, curves, labels, legend=(k == 0))
        ax.set_title(str(name), fontsize=9)
        ax.tick_params(labelsize=7)
        if k % columns == 0:
            ax.set_ylabel("Y (diffuser = 100)", fontsize=8)
        if k // columns == rows - 1:
            ax.set_xlabel("θr (degrees)", fontsize=8)
    fig.suptitle(f"{title}  (markers {labels[0]}, lines {labels[1]})", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def model_curves(model, values, theta_i, white, radiance=False, theta_r=None) -> dict:
    """The model's Y along a fine ``theta_r`` sweep for each incidence angle.

    Measured angles are included, so that lines pass the markers.

    Parameters
    ----------
    model : BRDFModel
        The model.
    values : array_like, shape (P,)
        Its parameters.
    theta_i : array_like
        Incidence angles (degrees); one curve per distinct value.
    white : array_like, shape (3,)
        The light's white, Y = 1.
    radiance : bool, optional
        Times ``cos(theta_i)`` (the seed's radiance form).
    theta_r : array_like, optional
        Measured reflection angles (same shape as ``theta_i``) added to the sweep.

    Returns
    -------
    dict
        ``{theta_i: (theta_r, Y)}``, Y on the Y = 100 scale.
    """
    from appear_cli.brdf.geometry import inplane_vectors

    W = np.asarray(white, float)
    curves = {}
    theta_i = np.asarray(theta_i, float)
    for t in sorted(set(np.round(theta_i, 6).tolist())):
        trd = np.linspace(-89.0, 89.0, 357)
        if theta_r is not None:
            trd = np.union1d(trd, np.asarray(theta_r, float)[np.abs(theta_i - t) < 1e-6])
        L, V = inplane_vectors(t, trd)
        scale = 100.0 * (np.cos(np.radians(t)) if radiance else 1.0)
        curves[t] = (trd, scale * model.evaluate(values, L, V, None, W)[:, 1])
    return curves


def plot_patches(path, title, theta_i, theta_r, xyz_measured, xyz_model, white,
                 labels=("measured", "model")):
    """Two sRGB patch grids (incidence rows x reflection columns): measured and predicted.

    Parameters
    ----------
    path, title, theta_i, theta_r
        As :func:`plot_luminance`.
    xyz_measured : array_like, shape (n, 3)
        Measured XYZ, on the scale of ``white``.
    xyz_model : array_like, shape (n, 3)
        Predicted XYZ.
    white : array_like, shape (3,)
        The diffuse white (shown as sRGB white).
    labels
        As :func:`plot_luminance`.
    """
    from appear_cli.colorimetry import xyz_to_srgb

    plt = _plt()
    ti_vals = sorted(set(np.round(theta_i, 6).tolist()))
    tr_vals = sorted(set(np.round(theta_r, 6).tolist()))
    fig, axes = plt.subplots(2, 1, figsize=(max(4, 0.32 * len(tr_vals) + 1.5), 0.45 * 2 * len(ti_vals) + 1.6))
    for ax, xyz, lab in zip(axes, (xyz_measured, xyz_model), labels):
        img = np.full((len(ti_vals), len(tr_vals), 3), 0.5)
        rgb, _ = xyz_to_srgb(np.asarray(xyz, float), np.asarray(white, float))
        for k in range(len(theta_i)):
            r = ti_vals.index(round(float(theta_i[k]), 6))
            c = tr_vals.index(round(float(theta_r[k]), 6))
            img[r, c] = rgb[k]
        ax.imshow(img, interpolation="nearest", aspect="equal")
        ax.set_yticks(range(len(ti_vals)), [f"{v:g}" for v in ti_vals], fontsize=6)
        ax.set_xticks(range(len(tr_vals)), [f"{v:g}" for v in tr_vals], fontsize=6, rotation=90)
        ax.set_ylabel("θi", fontsize=7)
        ax.set_title(f"{title}: {lab} (sRGB, grey = not measured)", fontsize=8)
    axes[-1].set_xlabel("θr", fontsize=7)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def fit_plots(out_dir, table, fit: dict, fits: dict) -> list:
    """Both plots for every fitted sample of ``table``.

    Parameters
    ----------
    out_dir : str or path_like
        The folder (created if missing).
    table : GonioTable
        The measurements.
    fit : dict
        The fit output (``model``, ``white``, ``radiance_form``).
    fits : dict
        Sample name -> :class:`~appear_cli.brdf.fit.FitResult`.

    Returns
    -------
    list of str
        The file names written.
    """
    from appear_cli.brdf.models import get_model

    out = Path(out_dir)
    if not out.is_dir():
        out.mkdir(parents=True)
    model = get_model(fit["model"])
    W = np.asarray(fit["white"], float)
    written = []
    for name, r in fits.items():
        rows = table.rows_of(name)
        rows = rows[table.inplane[rows]]
        if len(rows) == 0:
            continue
        ti, tr = table.theta_i[rows], table.theta_r[rows]
        curves = model_curves(model, r.values, ti, W, bool(fit.get("radiance_form")), tr)
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(name))
        f1 = f"{safe}_luminance.png"
        plot_luminance(out / f1, f"{name} ({model.name})", ti, tr, table.xyz[rows, 1], curves)
        full_rows = table.rows_of(name)
        keep = np.isin(full_rows, rows)
        f2 = f"{safe}_patches.png"
        plot_patches(out / f2, f"{name} ({model.name})", ti, tr, table.xyz[rows], r.xyz_fit[keep],
                     table.white)
        written += [f1, f2]
    return written
