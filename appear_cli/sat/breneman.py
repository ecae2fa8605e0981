"""Corresponding colours of Breneman (1987) and the SATs against them (seed Table 5.2, in Delta E94).

The data (``../shared/data/corresponding/breneman1987_corresponding_uv.csv``, extracted from
colour-science) give, per experiment, the CIE 1976 u'v' of each test colour seen under the
test illuminant and of the colour matched to it under the reference illuminant, plus a row
``Illuminant`` with the two adopted whites. The notes name the two illuminants,
``Illuminants : *A*, *D65*``. The order of the two names is not reliable (experiment 11
lists "green, D65" but its test white is the neutral one and its matching white the green
one), so each CIE-named illuminant is given to the white nearer its u'v' chromaticity and the
other name to the other white. Experiments 5, 7 and 10 change only the luminance level (no
``Illuminants`` note, no white row): they have no source/destination illuminant pair and are
skipped.

Luminance: the file has no Y per sample. We use the luminance factors colour-science assigns
to the twelve Breneman samples in ``convert_experiment_results_Breneman1987`` (0.27 or 0.09 of
the white, by sample name), the same for test and match; whites have Y = 100. Experiment 9's
seven extra "(.)h" colours ("the darker colors presented at the higher" luminance) have no
known luminance factor and are skipped (reported).

Every SAT maps the test XYZ from the test white to the reference white; CATs use the measured
whites of the white row, MATs need their matrices for both named illuminants, spectral
methods need the CIE SPD of both (A, D55, D65 here; not the projector or the green light).
The Delta E94 (graphic arts) is relative to the reference white.
"""

from __future__ import annotations

import csv
import functools
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, Grid, delta_e_xyz, get_illuminant
from appear_cli.errors import AppearError, located
from appear_cli.sat.viewing import Viewing, white_viewing

#: Corresponding-colour files are small (the Breneman file is 23 kB); cap before reading.
MAX_BYTES = 8 * 1024 * 1024
REQUIRED = ("experiment", "name", "u_test", "v_test", "u_match", "v_match")
_ILLUMINANTS = re.compile(r"Illuminants\s*:\s*\*([^*]+)\*\s*,\s*\*([^*]+)\*")


@dataclass(frozen=True)
class Experiment:
    """One corresponding-colour experiment: test colours under ``source``, matches under ``destination``.

    Parameters
    ----------
    number : str
        The experiment's number in the file.
    source : Viewing
        The test condition (its measured white).
    destination : Viewing
        The reference condition the matches were made under.
    names : tuple of str
        Sample names, in the order of the arrays.
    xyz_test : ndarray, shape (N, 3)
        Test colours under the source white, Y = 100.
    xyz_match : ndarray, shape (N, 3)
        The matching colours under the destination white, Y = 100.
    skipped : tuple of str
        Sample names left out (no luminance factor).
    line : int
        First line of the experiment in the file.
    """

    number: str
    source: Viewing
    destination: Viewing
    names: tuple
    xyz_test: np.ndarray    # (N, 3), Y = 100 scale, under the source white
    xyz_match: np.ndarray   # (N, 3), under the destination white
    skipped: tuple          # sample names left out (no luminance factor)
    line: int               # first line of the experiment in the file


@functools.lru_cache(maxsize=1)
def breneman_luminance_factors() -> dict:
    """Sample name -> luminance factor (Y / Y_white), as colour-science's converter assigns them.

    Returns
    -------
    dict
        Name -> factor (0.27 or 0.09), rounded to 6 decimals.
    """
    from colour.corresponding.datasets.breneman1987 import BRENEMAN_EXPERIMENTS
    from colour.corresponding.prediction import convert_experiment_results_Breneman1987

    data = convert_experiment_results_Breneman1987(1)
    names = [r.name for r in BRENEMAN_EXPERIMENTS[1][1:]]
    factors = np.asarray(data.XYZ_ct)[:, 1] / float(data.Y_t)
    return {n: round(float(f), 6) for n, f in zip(names, factors)}


def uv_to_xyz(uv, Y) -> np.ndarray:
    """XYZ from CIE 1976 u'v' and luminance ``Y``.

    Parameters
    ----------
    uv : array_like, shape (..., 2)
        CIE 1976 u'v' chromaticity.
    Y : array_like, shape (...)
        Luminance, on the scale wanted for the XYZ.

    Returns
    -------
    ndarray, shape (..., 3)
        CIE XYZ.
    """
    import colour

    xy = colour.Luv_uv_to_xy(np.asarray(uv, float))
    Yarr = np.asarray(Y, float)
    return colour.xyY_to_XYZ(np.concatenate([xy, Yarr[..., None]], axis=-1))


def _known_spd(name: str):
    try:
        return get_illuminant(name)
    except AppearError:
        return None


def _assign_names(first: str, second: str, uv_test, uv_match, observer: str) -> tuple[str, str]:
    """(source name, destination name): each CIE illuminant to the white nearest its u'v'."""
    import colour

    from appear_cli.colorimetry import white_xyz

    def dist(name, uv):
        spd = _known_spd(name)
        if spd is None:
            return None
        wuv = colour.xy_to_Luv_uv(colour.XYZ_to_xy(white_xyz(spd, observer)))
        return float(np.hypot(*(np.asarray(wuv) - np.asarray(uv))))

    d = {name: (dist(name, uv_test), dist(name, uv_match)) for name in (first, second)}
    known = [name for name in d if d[name][0] is not None]
    keep = sum(d[n][0 if n == first else 1] for n in known)
    swap = sum(d[n][1 if n == first else 0] for n in known)
    if known and swap < keep:
        return second, first
    return first, second


def read_corresponding(path, observer: str = "2", grid: Grid = DEFAULT_GRID) -> tuple[list[Experiment], dict]:
    """Read a corresponding-colour CSV (Breneman layout).

    Parameters
    ----------
    path : str or path_like
        The CSV file (columns ``experiment, name, u_test, v_test, u_match, v_match``, optional
        ``notes``).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees): the observer of the whites' SPDs.
    grid : Grid, optional
        The wavelength grid of the conditions.

    Returns
    -------
    experiments : list of Experiment
        The usable experiments, in numeric order.
    skipped : dict
        Experiment number -> why it is not used.

    Raises
    ------
    AppearError
        A missing, oversized or non-UTF-8 file, a missing column, a bad number
        (``file:line (column c)``), or no usable experiment.
    """
    p = Path(path)
    if not p.is_file():
        raise AppearError("corresponding-colour file not found", where=str(p))
    if p.stat().st_size > MAX_BYTES:
        raise AppearError(f"file larger than {MAX_BYTES} bytes", where=str(p))
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise AppearError("not UTF-8 text", where=str(p))
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise AppearError("empty file", where=str(p))
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise AppearError(f"missing column(s) {', '.join(missing)}; need {', '.join(REQUIRED)}",
                          where=located(p, 1))
    col = {h: i for i, h in enumerate(header)}
    groups: dict = {}
    for lineno, row in enumerate(reader, start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) < len(header):
            raise AppearError(f"expected {len(header)} fields, found {len(row)}", where=located(p, lineno))
        rec = {"line": lineno, "name": row[col["name"]].strip(),
               "notes": row[col["notes"]] if "notes" in col else ""}
        for c in REQUIRED[2:]:
            try:
                v = float(row[col[c]])
            except ValueError:
                raise AppearError(f"not a number: {row[col[c]]!r}", where=located(p, lineno, c))
            if not np.isfinite(v) or not (0.0 <= v <= 1.0):
                raise AppearError(f"chromaticity {v!r} outside [0, 1]", where=located(p, lineno, c))
            rec[c] = v
        groups.setdefault(row[col["experiment"]].strip(), []).append(rec)
    if not groups:
        raise AppearError("no data rows", where=str(p))
    factors = breneman_luminance_factors()
    experiments, skipped = [], {}
    for number in sorted(groups, key=lambda k: (len(k), k)):
        rows = groups[number]
        m = _ILLUMINANTS.search(rows[0]["notes"])
        whites = [r for r in rows if r["name"].lower() == "illuminant"]
        if not m or not whites:
            skipped[number] = "no pair of illuminants (a luminance-level experiment)"
            continue
        w = whites[0]
        src_name, dst_name = _assign_names(m.group(1).strip(), m.group(2).strip(),
                                           (w["u_test"], w["v_test"]), (w["u_match"], w["v_match"]), observer)
        src = white_viewing(src_name, uv_to_xyz([w["u_test"], w["v_test"]], 100.0), observer,
                            _known_spd(src_name), grid)
        dst = white_viewing(dst_name, uv_to_xyz([w["u_match"], w["v_match"]], 100.0), observer,
                            _known_spd(dst_name), grid)
        samples = [r for r in rows if r["name"].lower() != "illuminant"]
        used = [r for r in samples if r["name"] in factors]
        if not used:
            skipped[number] = "no sample with a known luminance factor"
            continue
        Y = np.array([100.0 * factors[r["name"]] for r in used])
        uv_t = np.array([[r["u_test"], r["v_test"]] for r in used])
        uv_m = np.array([[r["u_match"], r["v_match"]] for r in used])
        experiments.append(Experiment(
            number=number, source=src, destination=dst, names=tuple(r["name"] for r in used),
            xyz_test=uv_to_xyz(uv_t, Y), xyz_match=uv_to_xyz(uv_m, Y),
            skipped=tuple(r["name"] for r in samples if r["name"] not in factors), line=rows[0]["line"]))
    if not experiments:
        raise AppearError("no experiment with a pair of illuminants and known samples", where=str(p))
    return experiments, skipped


def compare_corresponding(path, train=None, methods="all", observer: str = "2", waypoint=None,
                          quiet: bool = True, grid: Grid | None = None) -> dict:
    """Delta E94 of each SAT on each experiment of a corresponding-colour file (seed Table 5.2).

    Parameters
    ----------
    path : str or path_like
        The corresponding-colour CSV (:func:`read_corresponding`).
    train : SpectralSet, optional
        Trains the ``se-*`` methods under each experiment's test illuminant.
    methods : str or sequence of str, optional
        ``"all"`` or a list of SAT names.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    waypoint : str or path_like, optional
        The Waypoint table (default: the ``../shared`` one when present).
    quiet : bool, optional
        No progress on stderr.
    grid : Grid, optional
        The wavelength grid without ``train`` (default 380:730:10 nm).

    Returns
    -------
    dict
        ::

            {"experiments": {N: {"source": s, "destination": d, "n": n, "skipped_samples": [...],
                                 "methods": {METHOD: {"mean": x, "p95": x, "max": x}}}},
             "overall": {METHOD: {"mean": x, "experiments": k}},  # mean of the experiment means
             "common": {"experiments": [N, ...], "methods": {METHOD: x}},  # the same, on the
                                                          # experiments every method covers
             "missing": {METHOD: reason}, "skipped_experiments": {N: reason}, "settings": {...}}
    """
    from appear_cli.progress import Progress
    from appear_cli.sat.compare import DECIMALS, missing_text, error_stats
    from appear_cli.sat.registry import make_sat, parse_methods, resolve_waypoint

    grid = train.grid if train is not None else (grid or DEFAULT_GRID)
    experiments, skipped_exp = read_corresponding(path, observer, grid)
    method_list = parse_methods(methods)
    table, why = resolve_waypoint(waypoint) if "waypoint" in method_list else (None, None)
    out_exp = {e.number: {"source": e.source.name, "destination": e.destination.name, "n": len(e.names),
                          "skipped_samples": list(e.skipped), "methods": {}} for e in experiments}
    overall, missing = {}, {}
    with Progress("compare-sat corresponding", total=len(method_list) * len(experiments), quiet=quiet) as pr:
        for m in method_list:
            sat = make_sat(m, table, why)
            skipped, means = [], []
            for e in experiments:
                pr.advance()
                reason = sat.unavailable(e.source, e.destination)
                if reason is None and sat.trained and train is None:
                    reason = "needs a training set (--train)"
                if reason:
                    skipped.append((f"experiment {e.number} ({e.source.name}:{e.destination.name})", reason))
                    continue
                pred = sat.from_source(e.source, train.reflectance if sat.trained else None).adapt(
                    e.xyz_test, [e.destination])[0]
                de = delta_e_xyz(pred, e.xyz_match, e.destination.white, "de94")
                out_exp[e.number]["methods"][m] = error_stats(de)
                means.append(float(np.mean(de)))
            if means:
                overall[m] = {"mean": round(float(np.mean(means)), DECIMALS), "experiments": len(means)}
            if skipped:
                missing[m] = missing_text(skipped, len(experiments))
    ran = [m for m in method_list if m in overall]
    common = [e.number for e in experiments if all(m in out_exp[e.number]["methods"] for m in ran)]
    common_out = {"experiments": common,
                  "methods": {m: round(float(np.mean([out_exp[n]["methods"][m]["mean"] for n in common])), DECIMALS)
                              for m in ran} if common else {}}
    settings = {"metric": "de94", "observer": observer, "file": Path(path).name,
                "luminance_factors": breneman_luminance_factors(),
                "train": None if train is None else {"source": str(getattr(train, "source", "")),
                                                     "n": int(train.reflectance.shape[0]),
                                                     "digest": train.digest},
                "waypoint_table": None if table is None else str(table.path)}
    return {"experiments": out_exp, "overall": overall, "common": common_out, "missing": missing,
            "skipped_experiments": skipped_exp, "settings": settings}
