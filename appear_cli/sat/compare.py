"""``compare-sat``: SATs against measured reflectances (seed 3.1.2, Article III; Table 5.1).

For every ordered pair (source, destination) of illuminants, each SAT predicts the
destination XYZ of the test samples from their source XYZ; the reference is the XYZ of the
measured reflectance under the destination (:func:`appear_cli.colorimetry.reflectance_to_xyz`).
The difference is CIEDE2000 relative to the destination white. SATs that learn from
reflectances (``se-*``) are trained under the source illuminant; when the training and the
test set are the same, by k-fold cross-validation (k = 5, shuffled with a fixed, reported
seed; the same folds as the spectral area's Article II evaluation), so that no sample is
predicted by a model that saw it.

Result (JSON, deterministic; Delta E00 statistics over the test samples)::

    {"pairs": {"A:D65": {METHOD: {"mean": x, "p95": x, "max": x}}},
     "grand": {METHOD: {"mean": x, "max_mean": x, "pairs": n}},
     "missing": {METHOD: reason},
     "settings": {...}}

``grand`` averages, over the pairs a method covers, its mean and its max Delta E00 (the seed's
"grand mean" and "average of the maximum values"). ``missing`` says why a method is absent
from all or some pairs.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from appear_cli.colorimetry import EVALUATION_ILLUMINANTS, delta_e_xyz
from appear_cli.errors import AppearError
from appear_cli.progress import Progress
from appear_cli.sat.registry import make_sat, parse_methods, resolve_waypoint
from appear_cli.sat.viewing import Viewing, standard_viewing
from appear_cli.spectral.evaluation import kfold_indices  # the folds of the Article II protocol

#: Decimal places kept in the JSON (Delta E to 1e-6 is far below any visible difference).
DECIMALS = 6


def parse_illuminants(text: str | Sequence[str] = EVALUATION_ILLUMINANTS) -> list[str]:
    """The illuminants of ``--illuminants``: a comma list or a sequence of names.

    Parameters
    ----------
    text : str or sequence of str, optional
        ``"D50,D65,A"`` or a list (default: the evaluation illuminants).

    Returns
    -------
    list of str
        The names, in order.

    Raises
    ------
    AppearError
        None given, or a name listed twice.
    """
    items = [t.strip() for t in text.split(",")] if isinstance(text, str) else [str(t).strip() for t in text]
    items = [t for t in items if t]
    if len(items) < 1:
        raise AppearError("no illuminants given")
    if len(set(items)) != len(items):
        raise AppearError(f"illuminant listed twice in {','.join(items)}")
    return items


def parse_pairs(text: str | Sequence, illuminants: Sequence[str]) -> list[tuple[str, str]]:
    """``"all"`` (every ordered pair of distinct ``illuminants``) or ``"A:D65,F11:D65"``.

    Parameters
    ----------
    text : str or sequence
        ``"all"``, a comma list of ``SOURCE:DESTINATION``, or a sequence of such strings or of
        2-tuples.
    illuminants : sequence of str
        The illuminants ``"all"`` pairs.

    Returns
    -------
    list of tuple of str
        ``(source, destination)`` pairs, duplicates dropped.

    Raises
    ------
    AppearError
        A malformed pair, a pair of one illuminant with itself, or no pairs.
    """
    if text in (None, "all"):
        pairs = [(s, d) for s in illuminants for d in illuminants if s != d]
        if not pairs:
            raise AppearError("need at least two illuminants for --pairs all")
        return pairs
    items = text.split(",") if isinstance(text, str) else list(text)
    pairs = []
    for item in items:
        if isinstance(item, str):
            parts = [p.strip() for p in item.split(":")]
        else:
            parts = [str(p).strip() for p in item]
        if len(parts) != 2 or not all(parts):
            raise AppearError(f"pair {item!r}: expected SOURCE:DESTINATION, e.g. A:D65")
        if parts[0] == parts[1]:
            raise AppearError(f"pair {item!r}: source and destination are the same")
        if tuple(parts) not in pairs:
            pairs.append(tuple(parts))
    if not pairs:
        raise AppearError("no pairs given")
    return pairs


def error_stats(d: np.ndarray) -> dict:
    """Mean, 95th percentile and maximum of colour differences, rounded to :data:`DECIMALS`.

    Parameters
    ----------
    d : ndarray
        Colour differences (one per sample).

    Returns
    -------
    dict
        ``{"mean", "p95", "max"}``.
    """
    return {"mean": round(float(np.mean(d)), DECIMALS), "p95": round(float(np.percentile(d, 95)), DECIMALS),
            "max": round(float(np.max(d)), DECIMALS)}


def compare_sat(test, train=None, illuminants=EVALUATION_ILLUMINANTS,
                pairs="all", methods="all", observer: str = "2", folds: int = 5, seed: int = 0,
                waypoint=None, quiet: bool = True) -> dict:
    """Compare SATs on ``test`` (see the module docstring); returns the JSON-able result.

    Parameters
    ----------
    test : SpectralSet
        The test reflectances (``reflectance``, ``grid``, ``digest``, ``source``), as
        :func:`appear_cli.io.spectra.read_spectra` returns.
    train : SpectralSet, optional
        The training set of the ``se-*`` methods; ``None`` (or a set with the same digest as
        ``test``) means k-fold cross-validation on ``test`` with ``folds`` and ``seed``.
    illuminants : str or sequence of str, optional
        The illuminants (:func:`parse_illuminants`).
    pairs : str or sequence, optional
        The ordered pairs (:func:`parse_pairs`).
    methods : str or sequence of str, optional
        ``"all"`` or SAT names.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    folds : int, optional
        k of the cross-validation.
    seed : int, optional
        Seed of the fold shuffle (reported in ``settings``).
    waypoint : str or path_like, optional
        The Waypoint table path (default ``../shared`` when present).
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        ``{"pairs", "grand", "missing", "settings"}``, Delta E00 statistics (module docstring).

    Raises
    ------
    AppearError
        Sets on different grids, bad illuminants, pairs or methods, or a SAT giving non-finite XYZ.
    """
    grid = test.grid
    if train is not None and train.grid != grid:
        raise AppearError(f"training set {train.source} is on grid {train.grid}, test set {test.source} on {grid}")
    ills = parse_illuminants(illuminants)
    pair_list = parse_pairs(pairs, ills)
    for s, d in pair_list:
        for name in (s, d):
            if name not in ills:
                ills.append(name)
    method_list = parse_methods(methods)
    kfold = train is None or train.digest == test.digest
    table, why = resolve_waypoint(waypoint) if "waypoint" in method_list else (None, None)

    views = {name: standard_viewing(name, observer, grid) for name in ills}
    R = np.asarray(test.reflectance, float)
    n_test = R.shape[0]
    xyz = {name: R @ v.weights for name, v in views.items()}
    fold_idx = kfold_indices(n_test, folds, seed) if kfold else None

    sats = {m: make_sat(m, table, why) for m in method_list}
    sources = list(dict.fromkeys(s for s, _ in pair_list))
    steps = sum(len(fold_idx) if (kfold and sat.trained) else 1 for sat in sats.values()) * len(sources)
    pairs_out: dict = {f"{s}:{d}": {} for s, d in pair_list}
    missing: dict = {}
    grand: dict = {}
    with Progress("compare-sat", total=steps, quiet=quiet) as progress:
        for m, sat in sats.items():
            skipped = []
            per_pair = {}
            for src_name in sources:
                dsts = [d for s, d in pair_list if s == src_name]
                ok = []
                for d in dsts:
                    reason = sat.unavailable(views[src_name], views[d])
                    if reason:
                        skipped.append((f"{src_name}:{d}", reason))
                    else:
                        ok.append(d)
                if not ok:
                    progress.advance(len(fold_idx) if (kfold and sat.trained) else 1)
                    continue
                preds = _predict(sat, views[src_name], [views[d] for d in ok], xyz[src_name],
                                 R if kfold else (train.reflectance if train is not None else None),
                                 fold_idx if kfold else None, progress)
                for d, pred in zip(ok, preds):
                    de = delta_e_xyz(pred, xyz[d], views[d].white, "de00")
                    if not np.all(np.isfinite(de)):
                        raise AppearError(f"{m} gave non-finite XYZ for pair {src_name}:{d}")
                    per_pair[f"{src_name}:{d}"] = error_stats(de)
            for key in pairs_out:
                if key in per_pair:
                    pairs_out[key][m] = per_pair[key]
            if per_pair:
                grand[m] = {"mean": round(float(np.mean([v["mean"] for v in per_pair.values()])), DECIMALS),
                            "max_mean": round(float(np.mean([v["max"] for v in per_pair.values()])), DECIMALS),
                            "pairs": len(per_pair)}
            if skipped:
                missing[m] = missing_text(skipped, len(pair_list))
    settings = {
        "metric": "de00",
        "observer": views[ills[0]].observer,
        "grid": str(grid),
        "illuminants": ills,
        "test": _describe(test),
        "train": ({**_describe(test), "kfold": folds, "seed": seed} if kfold else _describe(train)),
        "waypoint_table": None if table is None else str(table.path),
    }
    return {"pairs": pairs_out, "grand": grand, "missing": missing, "settings": settings}


def _describe(sset) -> dict:
    return {"source": str(getattr(sset, "source", "")), "n": int(np.asarray(sset.reflectance).shape[0]),
            "digest": sset.digest}


def missing_text(skipped, total: int) -> str:
    """Why a method has no result for some pairs: its distinct reasons, and which pairs.

    Parameters
    ----------
    skipped : list of (str, str)
        ``(pair, reason)`` of each pair the method could not run.
    total : int
        How many pairs there were.

    Returns
    -------
    str
    """
    reasons = list(dict.fromkeys(r for _, r in skipped))
    text = "; ".join(reasons)
    if len(skipped) < total:
        text += f" ({len(skipped)} of {total} pairs skipped: {', '.join(k for k, _ in skipped)})"
    return text


def _predict(sat, source: Viewing, destinations: list[Viewing], xyz_src: np.ndarray, training,
             fold_idx, progress) -> list[np.ndarray]:
    """Destination XYZ of every test sample; k-fold when ``fold_idx`` is given and ``sat`` learns."""
    if not sat.trained or fold_idx is None:
        out = sat.from_source(source, training if sat.trained else None).adapt(xyz_src, destinations)
        progress.advance()
        return out
    preds = [np.empty_like(xyz_src) for _ in destinations]
    all_idx = np.arange(xyz_src.shape[0])
    for test_idx in fold_idx:
        train_idx = np.setdiff1d(all_idx, test_idx, assume_unique=True)
        adapter = sat.from_source(source, training[train_idx])
        for p, q in zip(preds, adapter.adapt(xyz_src[test_idx], destinations)):
            p[test_idx] = q
        progress.advance()
    return preds
