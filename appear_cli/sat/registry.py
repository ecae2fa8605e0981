"""The registry of sensor adjustment transforms and its entry point (colour-science style).

``SATS`` maps a method name to a factory; :func:`make_sat` builds one (the Waypoint MAT needs
its matrix table); :func:`sensor_adjust` maps XYZ from one viewing condition to another with
any of them. ``se-<estimator>`` names any estimator of :data:`appear_cli.spectral.ESTIMATORS`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, Grid
from appear_cli.errors import AppearError
from appear_cli.sat.base import SensorAdjustment
from appear_cli.sat.burns import BurnsCAT
from appear_cli.sat.cats import TwoStepCAT16, VonKriesCAT
from appear_cli.sat.estimation import BurnsEstimationSAT, EstimationSAT
from appear_cli.sat.viewing import Viewing, standard_viewing
from appear_cli.sat.waypoint import (OleariMAT, WaypointMAT, WaypointTable, default_waypoint_path,
                                     load_waypoint_table)

#: Method name -> factory(waypoint_table, waypoint_reason) -> SensorAdjustment.
SATS = {
    "bradford": lambda wt, why: VonKriesCAT("bradford"),
    "cat02": lambda wt, why: VonKriesCAT("cat02"),
    "cat16": lambda wt, why: VonKriesCAT("cat16"),
    "cat16-2step": lambda wt, why: TwoStepCAT16(),
    "waypoint": lambda wt, why: WaypointMAT(wt, why),
    "oleari": lambda wt, why: OleariMAT(),
    "burns": lambda wt, why: BurnsEstimationSAT(),
    "burns-cat": lambda wt, why: BurnsCAT(),
}

#: What ``--methods all`` runs: every registered SAT plus the seed's two estimators.
DEFAULT_METHODS = ("bradford", "cat02", "cat16", "cat16-2step", "waypoint", "oleari", "burns", "burns-cat",
                   "se-wpi", "se-poly3")


def estimator_names() -> list[str]:
    """Names of the spectral area's estimators (``se-<name>`` methods).

    Returns
    -------
    list of str
        Sorted keys of :data:`appear_cli.spectral.ESTIMATORS`.
    """
    from appear_cli.spectral import ESTIMATORS

    return sorted(ESTIMATORS)


def parse_methods(text: str | list | tuple = "all") -> list[str]:
    """``"all"`` or a comma list of method names -> validated list, in the given order.

    Parameters
    ----------
    text : str or sequence of str, optional
        ``"all"`` (:data:`DEFAULT_METHODS`), ``"cat16,se-wpi"`` or a list of names.

    Returns
    -------
    list of str
        The names, duplicates dropped.

    Raises
    ------
    AppearError
        An unknown method or estimator, or none given.
    """
    items = list(DEFAULT_METHODS) if text in ("all", None) else (
        [t.strip() for t in text.split(",")] if isinstance(text, str) else [str(t).strip() for t in text])
    items = [t for t in items if t]
    if not items:
        raise AppearError("no methods given")
    out = []
    for name in items:
        if name in SATS:
            pass
        elif name.startswith("se-"):
            est = name[3:]
            known = estimator_names()
            if est not in known:
                raise AppearError(f"unknown spectral estimator {est!r} in method {name!r}; "
                                  f"known: {', '.join('se-' + k for k in known)}")
        else:
            raise AppearError(f"unknown SAT method {name!r}; known: {', '.join(sorted(SATS))}, se-<estimator>")
        if name not in out:
            out.append(name)
    return out


def resolve_waypoint(path: str | Path | None) -> tuple[WaypointTable | None, str | None]:
    """The Waypoint table at ``path`` (or the default ``../shared`` one) and, when absent, why.

    Parameters
    ----------
    path : str or path_like or None
        The ``wpt_mat_summary.json`` file; None looks for the default.

    Returns
    -------
    table : WaypointTable or None
        The table.
    reason : str or None
        Why there is none.
    """
    if path is None:
        path = default_waypoint_path()
        if path is None:
            return None, ("no Waypoint matrix table: ../shared/data/sat/wpt_mat_summary.json is absent "
                          "(give its path with --waypoint)")
    return load_waypoint_table(path), None


def make_sat(name: str, waypoint: WaypointTable | None = None, waypoint_reason: str | None = None
             ) -> SensorAdjustment:
    """Build the SAT ``name`` (see :data:`SATS`; ``se-<estimator>`` for spectral estimation).

    Parameters
    ----------
    name : str
        The method name.
    waypoint : WaypointTable, optional
        The Waypoint MAT's matrices.
    waypoint_reason : str, optional
        Why there is no table (reported by the Waypoint MAT).

    Returns
    -------
    SensorAdjustment
        The SAT.

    Raises
    ------
    AppearError
        An unknown name.
    """
    if name in SATS:
        return SATS[name](waypoint, waypoint_reason)
    if name.startswith("se-"):
        parse_methods([name])
        return EstimationSAT(name[3:])
    parse_methods([name])  # raises with the list of known names
    raise AssertionError(name)


def sensor_adjust(xyz, source: str | Viewing, destination: str | Viewing, method: str = "cat16",
                  training=None, observer: str = "2", grid: Grid = DEFAULT_GRID,
                  waypoint: WaypointTable | str | Path | None = None) -> np.ndarray:
    """Predict destination XYZ from source XYZ (Y = 100 scale) with SAT ``method``.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ under the source condition, Y = 100.
    source : str or Viewing
        Illuminant name (white from the SPD under ``observer`` on ``grid``) or condition.
    destination : str or Viewing
        The same for the destination.
    method : str, optional
        A SAT name (:func:`parse_methods`).
    training : ndarray, shape (N, grid.n), optional
        Training reflectances of the ``se-*`` methods.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    grid : Grid, optional
        The wavelength grid.
    waypoint : WaypointTable or str or path_like, optional
        The Waypoint table or its path.

    Returns
    -------
    ndarray, shape (..., 3)
        The predicted XYZ, Y = 100.

    Raises
    ------
    AppearError
        An unknown method, or a SAT that does not apply to the pair.
    """
    src = standard_viewing(source, observer, grid)
    dst = standard_viewing(destination, observer, grid)
    if isinstance(waypoint, WaypointTable):
        table, why = waypoint, None
    else:
        table, why = resolve_waypoint(waypoint) if method == "waypoint" else (None, None)
    sat = make_sat(method, table, why)
    reason = sat.unavailable(src, dst)
    if reason:
        raise AppearError(f"{method}: {reason}")
    return sat.from_source(src, training).adapt(np.asarray(xyz, float), [dst])[0]
