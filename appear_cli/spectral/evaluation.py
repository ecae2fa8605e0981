"""The evaluation protocol of Article II (seed 3.1.1) and its report: table, JSON, plots.

* Test 1 (``protocol="kfold"``): k-fold cross-validation within one data set (k = 5 by
  default), the samples shuffled with ``numpy.random.default_rng(seed).permutation``; every
  sample is estimated once, by the model fitted on the other folds.
* Test 2 (``protocol="cross"``): fit on the training set, estimate the test set.

The estimators take XYZ under the source illuminant (D50, CIE 1931 2 degree by default);
the estimates are compared with the reference reflectances under every evaluation
illuminant (GUIDE.md: mean and max RMSE; mean, 95th percentile and max dE*ab and dE00).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from appear_cli.colorimetry import EVALUATION_ILLUMINANTS, delta_e, weighting_matrix
from appear_cli.errors import AppearError
from appear_cli.io.spectra import SpectralSet
from appear_cli.spectral import metrics as M
from appear_cli.spectral.estimators import METHOD_ORDER, fit_estimator, get_estimator_class


@dataclass
class Evaluation:
    """The result of :func:`evaluate`.

    Parameters
    ----------
    summary : dict
        The JSON document (issue #2 schema).
    reference : ndarray, shape (N, n)
        The reference reflectances, in the order of the estimates.
    estimates : dict, optional
        Method -> estimated reflectances, ndarray of shape (N, n).
    per_sample : dict, optional
        Method -> {metric key -> ndarray of shape (N,)} (keys of
        :func:`~appear_cli.spectral.metrics.all_metrics`).
    """

    summary: dict
    reference: np.ndarray
    estimates: dict = field(default_factory=dict)
    per_sample: dict = field(default_factory=dict)


def parse_methods(text: str | None) -> list[str]:
    """The methods named by ``--methods``: ``"all"`` or a comma list of registry names.

    Parameters
    ----------
    text : str or None
        ``"all"`` (or empty) for every method, else ``"pi,wiener,..."``.

    Returns
    -------
    list of str
        The names, order kept, duplicates dropped.

    Raises
    ------
    AppearError
        An unknown name, or none.
    """
    if not text or text.strip().lower() == "all":
        return list(METHOD_ORDER)
    out = []
    for m in (p.strip().lower() for p in text.split(",")):
        if m:
            get_estimator_class(m)
            if m not in out:
                out.append(m)
    if not out:
        raise AppearError("no methods given")
    return out


def kfold_indices(n: int, k: int, seed: int) -> list[np.ndarray]:
    """The ``k`` test folds of a shuffled ``range(n)`` (Article II, Test 1).

    Parameters
    ----------
    n : int
        Number of samples.
    k : int
        Number of folds, ``2 <= k <= n``.
    seed : int
        Seed of ``numpy.random.default_rng(seed).permutation``.

    Returns
    -------
    list of ndarray
        ``k`` sorted index arrays, together ``range(n)`` once each.

    Raises
    ------
    AppearError
        ``k`` outside ``[2, n]``.
    """
    if k < 2 or k > n:
        raise AppearError(f"k-fold needs 2 <= k <= number of samples ({n}), got {k}")
    perm = np.random.default_rng(seed).permutation(n)
    return [np.sort(f) for f in np.array_split(perm, k)]


def evaluate(train: SpectralSet, test: SpectralSet | None = None, kfold: int = 5,
             methods=None, illuminants=EVALUATION_ILLUMINANTS, source: str = "D50", observer: str = "2",
             seed: int = 0, options: dict | None = None, ci_weights: dict | None = None,
             progress=None, timing: bool = True) -> Evaluation:
    """Run Test 1 (k-fold on ``train``) or Test 2 (fit ``train``, test ``test``) of Article II.

    Parameters
    ----------
    train : SpectralSet
        The training set (and, for Test 1, the test set).
    test : SpectralSet, optional
        The test set of Test 2; None runs Test 1.
    kfold : int, optional
        Folds of Test 1.
    methods : list of str, optional
        Registry names (default: every method, in the seed's order).
    illuminants : sequence of str, optional
        The evaluation illuminants (:data:`~appear_cli.colorimetry.EVALUATION_ILLUMINANTS`).
    source : str, optional
        Source illuminant of the XYZ the estimators take.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    seed : int, optional
        Seed of the k-fold shuffle.
    options : dict, optional
        Method -> dict of estimator options.
    ci_weights : dict, optional
        Weights of the combined index (:data:`~appear_cli.spectral.metrics.CI_WEIGHTS`' shape).
    progress : Progress, optional
        Advanced once per fit.
    timing : bool, optional
        Record fit and prediction seconds (False writes 0.0: deterministic output).

    Returns
    -------
    Evaluation
        ``summary`` follows the ``--json`` schema of issue #2, with extra keys (``de94``,
        ``delta_m``, ``nrmsd``, ``source_de00_max``, ``notes``).

    Raises
    ------
    AppearError
        An unknown method, sets on different grids, or a bad ``kfold``.
    """
    methods = list(methods or METHOD_ORDER)
    for m in methods:
        get_estimator_class(m)
    illuminants = list(illuminants)
    options = options or {}
    grid = train.grid
    if test is not None and test.grid != grid:
        raise AppearError("training and test sets are on different grids")
    if test is None:
        protocol = "kfold"
        ref = train.reflectance
        folds = kfold_indices(len(train), kfold, seed)
        plan = [(np.setdiff1d(np.arange(len(train)), f), f) for f in folds]
        train_R = ref
    else:
        protocol = "cross"
        ref = test.reflectance
        plan = [(np.arange(len(train)), np.arange(len(test)))]
        train_R = train.reflectance
    Wsrc = weighting_matrix(grid, source, observer)
    xyz_ref = ref @ Wsrc
    summary = {
        "protocol": protocol, "seed": int(seed), "train": train.source, "test": (test.source if test is not None else train.source),
        "illuminants": illuminants, "source_illuminant": source, "observer": str(observer), "grid": str(grid),
        "n_train": len(train), "n_test": int(ref.shape[0]), "timing": bool(timing), "methods": {},
    }
    if protocol == "kfold":
        summary["k"] = int(kfold)
    ev = Evaluation(summary=summary, reference=ref)
    for m in methods:
        est_R = np.empty_like(ref)
        fit_s = pred_s = 0.0
        notes: dict = {}
        for tr_idx, te_idx in plan:
            t0 = time.perf_counter()
            est = fit_estimator(m, train_R[tr_idx], grid, source, observer, source=train.source, **options.get(m, {}))
            t1 = time.perf_counter()
            est_R[te_idx] = est.predict(xyz_ref[te_idx])
            t2 = time.perf_counter()
            fit_s += t1 - t0
            pred_s += t2 - t1
            for k, v in est.last_report.items():
                notes[k] = notes.get(k, 0) + v
            if progress is not None:
                progress.advance()
        if not np.isfinite(est_R).all():
            bad = int((~np.isfinite(est_R).all(axis=1)).sum())
            notes["non_finite_estimates"] = bad
            est_R = np.nan_to_num(est_R, nan=0.0, posinf=0.0, neginf=0.0)
        per = M.all_metrics(ref, est_R, grid, source, illuminants, observer, ci_weights)
        ev.estimates[m] = est_R
        ev.per_sample[m] = per
        src_lab = M.lab_of(ref, grid, source, observer)
        src_de = delta_e(src_lab, M.lab_of(est_R, grid, source, observer), "de00")
        entry = {
            "rmse": {"mean": _f(per["rmse"].mean()), "max": _f(per["rmse"].max())},
            "nrmsd": {"mean": _f(per["nrmsd"].mean())},
            "gfc": {"mean": _f(per["gfc"].mean())},
            "sci": {"mean": _f(per["sci"].mean())},
            "ci": {"mean": _f(per["ci"].mean())},
            "de00": {ill: _s(per[f"de00/{ill}"]) for ill in illuminants},
            "deab": {ill: _s(per[f"deab/{ill}"]) for ill in illuminants},
            "de94": {ill: _s(per[f"de94/{ill}"]) for ill in illuminants},
            "delta_m": {ill: _s(per[f"delta_m/{ill}"]) for ill in illuminants if ill != source},
            "delta_r": {"mean": _f(per["delta_r"].mean()), "max": _f(per["delta_r"].max())},
            "mi": {ill: _s(per[f"mi/{ill}"]) for ill in illuminants if ill != source},
            "mi_obs": _s(per["mi_obs"]),
            "source_de00_max": _f(src_de.max()),
            "fit_seconds": _f(fit_s) if timing else 0.0,
            "predict_seconds": _f(pred_s) if timing else 0.0,
            "notes": {k: int(v) for k, v in sorted(notes.items())},
        }
        if options.get(m):
            entry["options"] = {k: options[m][k] for k in sorted(options[m])}
        summary["methods"][m] = entry
    return ev


def _f(x) -> float:
    return float(np.round(float(x), 10))


def _s(v) -> dict:
    return {k: _f(x) for k, x in M.summarise(v).items()}


def format_table(summary: dict, markdown: bool = False, illuminants=None, compact: bool = False) -> str:
    r"""The per-method table of an evaluation summary.

    Columns: RMSE mean/max, dE00 mean/p95/max per illuminant, GFC, SCI, CI, mean Delta R, mean
    metamerism index per non-source illuminant (ISO 18314-4) and for the change of observer
    (CIE 80), timings.

    Parameters
    ----------
    summary : dict
        :attr:`Evaluation.summary`.
    markdown : bool, optional
        A Markdown table instead of aligned text with a title line.
    illuminants : sequence of str, optional
        Illuminants shown (default: all of the summary's).
    compact : bool, optional
        One ``mean / max`` dE00 cell per illuminant, no timings (for documents).

    Returns
    -------
    str
        The table, lines joined with ``\n``.
    """
    ills = list(illuminants or summary["illuminants"])
    if compact:
        return _compact_table(summary, ills, markdown)
    head = ["method", "RMSE mean", "RMSE max"]
    for ill in ills:
        head += [f"dE00 {ill} mean", "p95", "max"]
    src = summary.get("source_illuminant")
    mi_ills = [ill for ill in ills if ill != src]
    head += ["GFC", "SCI", "CI", "dR"] + [f"MI {ill}" for ill in mi_ills] + ["MI obs", "fit s", "pred s"]
    rows = []
    for m, e in summary["methods"].items():
        row = [m, f"{e['rmse']['mean']:.4f}", f"{e['rmse']['max']:.4f}"]
        for ill in ills:
            d = e["de00"][ill]
            row += [f"{d['mean']:.3f}", f"{d['p95']:.3f}", f"{d['max']:.3f}"]
        row += [f"{e['gfc']['mean']:.4f}", f"{e['sci']['mean']:.3f}", f"{e['ci']['mean']:.3f}"]
        if "delta_r" in e:  # summaries written before issue #16 have no Delta R / metamerism indices
            row += [f"{e['delta_r']['mean']:.4f}"] + [f"{e['mi'][ill]['mean']:.3f}" for ill in mi_ills]
            row += [f"{e['mi_obs']['mean']:.3f}"]
        else:
            row += ["-"] * (2 + len(mi_ills))
        row += [f"{e['fit_seconds']:.3f}", f"{e['predict_seconds']:.3f}"]
        rows.append(row)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(head)]
    fmt = lambda r: "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))  # noqa: E731
    title = (f"{summary['protocol']}: train {summary['train']} ({summary['n_train']}), "
             f"test {summary['test']} ({summary['n_test']}), source {summary['source_illuminant']}/"
             f"{summary['observer']} deg, seed {summary['seed']}")
    return "\n".join([title, fmt(head)] + [fmt(r) for r in rows])


def _compact_table(summary: dict, ills, markdown: bool) -> str:
    head = ["method", "RMSE mean / max"] + [f"dE00 {ill} mean / max" for ill in ills] + ["GFC", "SCI", "CI"]
    rows = []
    for m, e in summary["methods"].items():
        rows.append([m, f"{e['rmse']['mean']:.4f} / {e['rmse']['max']:.4f}"]
                    + [f"{e['de00'][ill]['mean']:.2f} / {e['de00'][ill]['max']:.2f}" for ill in ills]
                    + [f"{e['gfc']['mean']:.4f}", f"{e['sci']['mean']:.2f}", f"{e['ci']['mean']:.2f}"])
    if markdown:
        return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                         + ["| " + " | ".join(r) + " |" for r in rows])
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    return "\n".join("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))
                     for r in [head] + rows)
