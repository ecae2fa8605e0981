"""Tables and heatmaps of ``compare-sat`` results for people to look at (PNG via matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.fileio import atomic_output

#: Fixed PNG metadata so that the same result gives the same bytes.
_PNG_METADATA = {"Software": "appear compare-sat"}


def _methods_of(result: dict, section: str, inner: str | None = None) -> list[str]:
    seen: list = []
    for entry in result[section].values():
        for m in (entry[inner] if inner else entry):
            if m not in seen:
                seen.append(m)
    return seen


def format_table(result: dict) -> str:
    """Pairs (rows) x methods (columns), cells ``mean/p95`` Delta E00, then the grand means.

    Parameters
    ----------
    result : dict
        The result of :func:`~appear_cli.sat.compare.compare_sat`.

    Returns
    -------
    str
        The table, ending with a line end.
    """
    methods = _methods_of(result, "pairs")
    pairs = list(result["pairs"])
    width = max([11] + [len(m) + 1 for m in methods])
    head = f"{'pair':<12}" + "".join(f"{m:>{width}}" for m in methods)
    lines = ["Delta E00 mean/p95 per pair (rows) and method (columns)", head, "-" * len(head)]
    for p in pairs:
        cells = []
        for m in methods:
            s = result["pairs"][p].get(m)
            cells.append(f"{s['mean']:.2f}/{s['p95']:.2f}" if s else "-")
        lines.append(f"{p:<12}" + "".join(f"{c:>{width}}" for c in cells))
    lines.append("-" * len(head))
    for label, key in (("grand mean", "mean"), ("mean of max", "max_mean")):
        cells = [f"{result['grand'][m][key]:.2f}" if m in result["grand"] else "-" for m in methods]
        lines.append(f"{label:<12}" + "".join(f"{c:>{width}}" for c in cells))
    for m, why in sorted(result.get("missing", {}).items()):
        lines.append(f"missing {m}: {why}")
    return "\n".join(lines) + "\n"


def format_corresponding_table(result: dict) -> str:
    """Methods (rows) x experiments (columns) mean Delta E94, and the overall mean (seed Table 5.2).

    Parameters
    ----------
    result : dict
        The result of :func:`~appear_cli.sat.breneman.compare_corresponding`.

    Returns
    -------
    str
        The table, ending with a line end.
    """
    exps = list(result["experiments"])
    methods = _methods_of(result, "experiments", "methods")
    labels = [f"{e}:{result['experiments'][e]['source']}>{result['experiments'][e]['destination']}"
              for e in exps]
    width = max([8] + [len(lbl) + 1 for lbl in labels])
    mw = max([12] + [len(m) + 1 for m in methods])
    head = f"{'method':<{mw}}" + "".join(f"{lbl:>{width}}" for lbl in labels) + f"{'overall':>9}{'common':>8}"
    lines = ["Delta E94 mean per experiment (Breneman 1987 corresponding colours)", head, "-" * len(head)]
    for m in methods:
        cells = []
        for e in exps:
            s = result["experiments"][e]["methods"].get(m)
            cells.append(f"{s['mean']:.2f}" if s else "-")
        ov = result["overall"].get(m)
        overall = f"{ov['mean']:.2f}" if ov else "-"
        cm = result.get("common", {}).get("methods", {}).get(m)
        common = f"{cm:.2f}" if cm is not None else "-"
        lines.append(f"{m:<{mw}}" + "".join(f"{c:>{width}}" for c in cells) + f"{overall:>9}{common:>8}")
    if result.get("common", {}).get("experiments"):
        lines.append("common: mean over the experiments every method covers ("
                     + ", ".join(result["common"]["experiments"]) + ")")
    for m, why in sorted(result.get("missing", {}).items()):
        lines.append(f"missing {m}: {why}")
    for e, why in sorted(result.get("skipped_experiments", {}).items(), key=lambda kv: (len(kv[0]), kv[0])):
        lines.append(f"skipped experiment {e}: {why}")
    return "\n".join(lines) + "\n"


def _heatmap(matrix: np.ndarray, rows: list, cols: list, title: str, label: str, path: Path,
             inputs: tuple = ()) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_w = max(6.0, 0.62 * len(cols) + 2.5)
    fig_h = max(3.0, 0.42 * len(rows) + 1.8)
    fig, ax = plt.subplots(figsize=(fig_w, fig_h), dpi=110)
    masked = np.ma.masked_invalid(matrix)
    cmap = matplotlib.colormaps["viridis"].copy()
    cmap.set_bad("#d0d0d0")
    im = ax.imshow(masked, cmap=cmap, aspect="auto")
    ax.set_xticks(range(len(cols)), cols, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    finite = matrix[np.isfinite(matrix)]
    mid = float(np.median(finite)) if finite.size else 0.0
    for i in range(len(rows)):
        for j in range(len(cols)):
            v = matrix[i, j]
            ax.text(j, i, "n/a" if not np.isfinite(v) else f"{v:.2f}", ha="center", va="center", fontsize=6.5,
                    color="black" if (not np.isfinite(v) or v > mid) else "white")
    fig.colorbar(im, ax=ax, label=label)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    with atomic_output(path, inputs) as tmp:
        fig.savefig(tmp, format="png", metadata=_PNG_METADATA)
    plt.close(fig)
    return path


def plot_heatmaps(result: dict, folder, inputs: tuple = ()) -> list[Path]:
    """``sat_mean_de00.png`` and ``sat_p95_de00.png``: methods (rows) x pairs (columns).

    Parameters
    ----------
    result : dict
        The result of :func:`~appear_cli.sat.compare.compare_sat`.
    folder : str or path_like
        The output folder (existing).
    inputs : tuple of path_like, optional
        Input files the outputs must not overwrite.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    methods = _methods_of(result, "pairs")
    pairs = list(result["pairs"])
    out = []
    for stat, title in (("mean", "mean"), ("p95", "95th percentile")):
        M = np.array([[result["pairs"][p].get(m, {}).get(stat, np.nan) for p in pairs] for m in methods], float)
        out.append(_heatmap(M, methods, pairs, f"compare-sat: {title} Delta E00 (source:destination)",
                            f"{title} Delta E00", folder / f"sat_{stat}_de00.png", inputs))
    return out


def plot_corresponding(result: dict, folder, inputs: tuple = ()) -> list[Path]:
    """``sat_corresponding_de94.png``: methods (rows) x experiments (columns), mean Delta E94.

    Parameters
    ----------
    result : dict
        The result of :func:`~appear_cli.sat.breneman.compare_corresponding`.
    folder, inputs
        As :func:`plot_heatmaps`.

    Returns
    -------
    written : list of Path
        The one file written.
    """
    folder = Path(folder)
    exps = list(result["experiments"])
    methods = _methods_of(result, "experiments", "methods")
    cols = [f"{e}: {result['experiments'][e]['source']}>{result['experiments'][e]['destination']}" for e in exps]
    M = np.array([[result["experiments"][e]["methods"].get(m, {}).get("mean", np.nan) for e in exps]
                  for m in methods], float)
    return [_heatmap(M, methods, cols, "Breneman (1987) corresponding colours: mean Delta E94",
                     "mean Delta E94", folder / "sat_corresponding_de94.png", inputs)]
