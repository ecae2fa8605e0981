"""Waypoint material adjustment transforms (Derhak; seed 2.3.1, eq. 2.16-2.17).

The ICC's DemoIccMAX test profiles carry Waypoint-based MATs as the 3x3 ``c2sp``
(customToStandardPcc: custom illuminant/observer -> D50/2 degree) and ``s2cp`` (back) tags;
``../shared/data/sat/wpt_mat_summary.json`` holds them parsed (ICC BSD-3 licence; the package
does not ship the file: it is read from a path). A MAT from illuminant S to illuminant T under
one observer is ``s2cp(T) @ c2sp(S)``, applied to XYZ column vectors; D50 with the 2 degree
observer is the identity.

Only the CIE illuminants of the table are used (A, D50, D65, D93, F11), under the 2 and
10 degree observers; the ICC's coloured test lights (B, DB, DG, DR, G, N, R1, R2, Y) and the
CIE 2006 age-dependent observers are left out (see ``docs/sat.md``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.sat.base import Adapter, SensorAdjustment
from appear_cli.sat.viewing import Viewing, illuminant_key


#: CIE illuminants whose Waypoint MATs are used (keys of :func:`illuminant_key`).
CIE_ILLUMINANTS = ("A", "D50", "D65", "D93", "F11")

_OBSERVERS = {"2deg": "2", "10deg": "10"}
_NAME = re.compile(r"PCC/[A-Za-z0-9_]+?-(?P<ill>[A-Za-z0-9]+)_(?P<obs>[0-9a-z]+deg)(?P<mat>-MAT(?:-Lvl2)?)?\.xml")


@dataclass(frozen=True)
class WaypointEntry:
    """The MAT pair of one illuminant and observer: ``c2sp`` (to D50/2 deg), ``s2cp`` (from it).

    Parameters
    ----------
    illuminant : str
        The illuminant key (:func:`~appear_cli.sat.viewing.illuminant_key`).
    observer : str
        ``"2"`` or ``"10"`` (degrees).
    c2sp : ndarray, shape (3, 3)
        customToStandardPcc: custom illuminant/observer -> D50/2 degree (XYZ column vectors).
    s2cp : ndarray, shape (3, 3)
        standardToCustomPcc, back.
    white : ndarray, shape (3,)
        The table's illuminant XYZ, scaled to Y = 100.
    sources : tuple of str
        Entry names in the summary file that gave these matrices.
    """

    illuminant: str
    observer: str
    c2sp: np.ndarray
    s2cp: np.ndarray
    white: np.ndarray  # the table's illuminant XYZ, scaled to Y = 100
    sources: tuple     # entry names in the summary file that gave these matrices


@dataclass(frozen=True)
class WaypointTable:
    """All Waypoint MATs of a summary file, keyed by ``(illuminant key, observer)``.

    Parameters
    ----------
    path : str
        The summary file (for messages).
    entries : dict
        ``(illuminant key, observer)`` -> :class:`WaypointEntry`.
    """

    path: str
    entries: dict

    def covered(self, observer: str) -> list[str]:
        """The illuminant keys the table has for ``observer``.

        Parameters
        ----------
        observer : str
            ``"2"`` or ``"10"``.

        Returns
        -------
        list of str
            Sorted keys.
        """
        return sorted(ill for ill, obs in self.entries if obs == observer)

    def entry(self, illuminant: str, observer: str) -> WaypointEntry | None:
        """The entry of an illuminant and observer, or None.

        Parameters
        ----------
        illuminant : str
            An illuminant name (any spelling :func:`~appear_cli.sat.viewing.illuminant_key` reads).
        observer : str
            ``"2"`` or ``"10"``.

        Returns
        -------
        WaypointEntry or None
            The entry.
        """
        return self.entries.get((illuminant_key(illuminant), str(observer)))

    def matrix(self, source: str, destination: str, observer: str = "2") -> np.ndarray:
        """The 3x3 MAT ``s2cp(destination) @ c2sp(source)`` (XYZ column vectors; seed eq. 2.16-2.17).

        Parameters
        ----------
        source : str
            The source illuminant.
        destination : str
            The destination illuminant.
        observer : str, optional
            ``"2"`` or ``"10"``.

        Returns
        -------
        ndarray, shape (3, 3)
            The MAT.

        Raises
        ------
        AppearError
            An illuminant the table does not cover.
        """
        es, ed = self.entry(source, observer), self.entry(destination, observer)
        for name, e in ((source, es), (destination, ed)):
            if e is None:
                raise AppearError(
                    f"no Waypoint MAT for illuminant {name!r} with the {observer} degree observer "
                    f"(the table covers {', '.join(self.covered(observer)) or 'none'})", where=self.path)
        return ed.s2cp @ es.c2sp


def _matrix(value, where: str) -> np.ndarray:
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        m = None
    if m is None or m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise AppearError("expected a finite 3x3 matrix", where=where)
    return m


def load_waypoint_table(path: str | Path) -> WaypointTable:
    """Read ``wpt_mat_summary.json`` into a :class:`WaypointTable`.

    Files that repeat one illuminant and observer (XYZ, Lab and spectral PCCs) must agree.

    Parameters
    ----------
    path : str or path_like
        The summary file.

    Returns
    -------
    WaypointTable
        The MATs of the CIE illuminants.

    Raises
    ------
    AppearError
        A missing, oversized or malformed file, a disagreement or a malformed matrix (naming the
        entry), or no MAT entries.
    """
    from appear_cli.fileio import read_json

    p = Path(path)
    data = read_json(p, "Waypoint matrix table")   # file checks, size cap, UTF-8, nesting, NaN
    if not isinstance(data, dict):
        raise AppearError("expected a JSON object of profile entries", where=str(p))
    entries: dict = {}
    for name in sorted(data):
        m = _NAME.fullmatch(name)
        if not m:
            continue
        ill, obs = illuminant_key(m.group("ill")), _OBSERVERS.get(m.group("obs"))
        if obs is None or ill not in CIE_ILLUMINANTS:
            continue
        if m.group("mat") is None and ill != "D50":
            continue  # CAT / absolute variants are not MATs
        item = data[name]
        where = f"{p} (entry {name})"
        if not isinstance(item, dict):
            raise AppearError("expected an object", where=where)
        c2sp, s2cp = _matrix(item.get("c2sp"), where + " c2sp"), _matrix(item.get("s2cp"), where + " s2cp")
        white = np.asarray(item.get("illuminantXYZ", [np.nan] * 3), dtype=float)
        if white.shape != (3,) or not np.all(np.isfinite(white)) or white[1] <= 0:
            raise AppearError("illuminantXYZ must be three finite numbers with Y > 0", where=where)
        white = 100.0 * white / white[1]
        prev = entries.get((ill, obs))
        if prev is not None:
            if not (np.allclose(prev.c2sp, c2sp, atol=1e-9) and np.allclose(prev.s2cp, s2cp, atol=1e-9)):
                raise AppearError(f"matrices disagree with {prev.sources[0]} for {ill}/{obs} deg", where=where)
            entries[(ill, obs)] = WaypointEntry(ill, obs, prev.c2sp, prev.s2cp, prev.white, prev.sources + (name,))
        else:
            entries[(ill, obs)] = WaypointEntry(ill, obs, c2sp, s2cp, white, (name,))
    if not entries:
        raise AppearError("no Waypoint MAT entries (PCC/*-MAT.xml) found", where=str(p))
    return WaypointTable(path=str(p), entries=entries)


def default_waypoint_path() -> Path | None:
    """``../shared/data/sat/wpt_mat_summary.json`` beside the working folder or the checkout, if present.

    Returns
    -------
    Path or None
        The file, or None.
    """
    here = Path(__file__).resolve().parents[2]
    for base in (Path.cwd().parent, here.parent):
        candidate = base / "shared" / "data" / "sat" / "wpt_mat_summary.json"
        if candidate.is_file():
            return candidate
    return None


class _MatrixAdapter(Adapter):
    def __init__(self, table: WaypointTable, source: Viewing):
        self.table, self.source = table, source

    def adapt(self, xyz, destinations: Sequence[Viewing]):
        xyz = np.asarray(xyz, float)
        return [xyz @ self.table.matrix(self.source.name, d.name, self.source.observer).T for d in destinations]


class WaypointMAT(SensorAdjustment):
    """Waypoint MAT (Derhak; eq. 2.16-2.17), the ICC's c2sp/s2cp matrices through D50.

    Parameters
    ----------
    table : WaypointTable or None
        The matrices; without them the MAT is unavailable.
    reason : str, optional
        Why there is no table (what :meth:`unavailable` reports).
    """

    name = "waypoint"
    kind = "MAT"

    def __init__(self, table: WaypointTable | None, reason: str | None = None):
        self.table = table
        self.reason = reason

    def unavailable(self, source, destination):
        if self.table is None:
            return self.reason or "no Waypoint matrix table (give the path of wpt_mat_summary.json)"
        if source.observer != destination.observer:
            return "source and destination observers differ"
        missing = [v.name for v in (source, destination) if self.table.entry(v.name, v.observer) is None]
        if missing:
            return (f"no Waypoint MAT for {', '.join(sorted(set(missing)))} with the {source.observer} degree "
                    f"observer (the table covers {', '.join(self.table.covered(source.observer))})")
        return None

    def from_source(self, source, training=None):
        return _MatrixAdapter(self.table, source)


class OleariMAT(SensorAdjustment):
    """Oleari's MAT (ABC reference frame): its matrices are not available to this project."""

    name = "oleari"
    kind = "MAT"
    REASON = ("Oleari's adaptation matrices (the seed's reference [100]) are printed only in the original "
              "article, which is not available here; not implemented rather than approximated")

    def unavailable(self, source, destination):
        return self.REASON

    def from_source(self, source, training=None):
        raise AppearError(self.REASON)
