"""PNG plots of spectral results (matplotlib, Agg backend, deterministic files).

* :func:`write_plots` - an :class:`~appear_cli.spectral.evaluation.Evaluation`: dE00 box plots
  per method and illuminant, mean spectral error per wavelength, RMSE box plot;
* :func:`metrics_plots` - a reference/estimate comparison (``appear metrics --plots``): the
  best, median and worst samples by CI drawn against their references, and dE00 histograms.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from appear_cli.fileio import atomic_output

if TYPE_CHECKING:  # annotations only
    from appear_cli.spectral.evaluation import Evaluation


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_plots(ev: Evaluation, folder, grid=None) -> list[str]:
    """PNG plots of an evaluation into ``folder``.

    ``de00_boxplots.png`` (dE00 per method and illuminant, whiskers 5-95 %),
    ``spectral_error.png`` (mean and mean absolute error per wavelength) and
    ``rmse_boxplot.png``; deterministic content for the same evaluation.

    Parameters
    ----------
    ev : Evaluation
        The result of :func:`~appear_cli.spectral.evaluation.evaluate`.
    folder : str or path_like
        Output folder (created if missing).
    grid : Grid, optional
        Unused: the grid is read from ``ev.summary``.

    Returns
    -------
    list of str
        The file names written.
    """
    plt = _plt()
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    summary = ev.summary
    methods = list(summary["methods"])
    ills = summary["illuminants"]
    written = []
    fig, axes = plt.subplots(1, len(ills), figsize=(3.2 * len(ills) + 1, 4), sharey=True, squeeze=False)
    for ax, ill in zip(axes[0], ills):
        ax.boxplot([ev.per_sample[m][f"de00/{ill}"] for m in methods], showfliers=True, whis=(5, 95))
        ax.set_xticks(range(1, len(methods) + 1), methods, rotation=60, fontsize=8)
        ax.set_title(f"dE00 under {ill}")
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("dE00 (whiskers 5-95 %)")
    fig.suptitle(f"{summary['protocol']}: {summary['train']} -> {summary['test']}")
    fig.tight_layout()
    written.append(_save(fig, out / "de00_boxplots.png"))
    plt.close(fig)

    from appear_cli.colorimetry import Grid

    g = Grid.parse(summary["grid"])
    wl = g.wavelengths
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for m in methods:
        err = ev.estimates[m] - ev.reference
        ax1.plot(wl, np.abs(err).mean(axis=0), label=m)
        ax2.plot(wl, err.mean(axis=0), label=m)
    ax1.set_title("mean |estimate - reference|")
    ax2.set_title("mean (estimate - reference)")
    for ax in (ax1, ax2):
        ax.set_xlabel("wavelength (nm)")
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    written.append(_save(fig, out / "spectral_error.png"))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.boxplot([ev.per_sample[m]["rmse"] for m in methods], whis=(5, 95))
    ax.set_xticks(range(1, len(methods) + 1), methods, rotation=45)
    ax.set_ylabel("RMSE")
    ax.set_title("spectral RMSE per method")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    written.append(_save(fig, out / "rmse_boxplot.png"))
    plt.close(fig)
    return written


def _save(fig, path) -> str:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    return path.name


def metrics_plots(reference, estimate, per_sample: dict, wavelengths, folder, names=None,
                  illuminants=("D50", "D65", "A", "F11", "LED-V1")) -> list[str]:
    """Plots of a reference/estimate comparison (``appear metrics --plots``) into ``folder``.

    ``spectra_best_median_worst.png`` (the best, median and worst samples by CI against their
    references) and ``de00_histograms.png``.

    Parameters
    ----------
    reference : array_like, shape (N, n)
        Reference reflectances.
    estimate : array_like, shape (N, n)
        Estimated reflectances.
    per_sample : dict
        Metric key -> ndarray of shape (N,) (:func:`~appear_cli.spectral.metrics.all_metrics`);
        ``ci`` and ``de00/<ILL>`` are read.
    wavelengths : array_like, shape (n,)
        Wavelengths in nm.
    folder
        As :func:`write_plots`.
    names : sequence of str, optional
        Sample names for the titles (default: 1-based numbers).
    illuminants : sequence of str, optional
        Histograms drawn for those of them present in ``per_sample``.

    Returns
    -------
    written : list of str
        The two file names.
    """
    plt = _plt()
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    ref, est = np.asarray(reference), np.asarray(estimate)
    order = np.argsort(per_sample["ci"], kind="stable")
    picks = [("best", order[0]), ("median", order[len(order) // 2]), ("worst", order[-1])]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    for ax, (label, i) in zip(axes, picks):
        ax.plot(wavelengths, ref[i], "k-", label="reference")
        ax.plot(wavelengths, est[i], "r--", label="estimate")
        title = names[i] if names is not None else str(i + 1)
        ax.set_title(f"{label}: {title} (CI {per_sample['ci'][i]:.2f})", fontsize=9)
        ax.set_xlabel("wavelength (nm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("reflectance")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    written = [_save(fig, out / "spectra_best_median_worst.png")]
    plt.close(fig)
    ills = [i for i in illuminants if f"de00/{i}" in per_sample]
    fig, axes = plt.subplots(1, len(ills), figsize=(3 * len(ills) + 1, 3.5), squeeze=False)
    for ax, ill in zip(axes[0], ills):
        ax.hist(per_sample[f"de00/{ill}"], bins=30, color="0.4")
        ax.set_title(f"dE00 under {ill}", fontsize=9)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    written.append(_save(fig, out / "de00_histograms.png"))
    plt.close(fig)
    return written
