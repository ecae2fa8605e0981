"""Gonio tables: CSV, CGATS and BiRD JSON readers, and a CSV writer.

One row per sample and geometry. Columns (CSV and CGATS, names case-insensitive):

* ``sample`` (also ``SAMPLE_ID`` / ``SAMPLE_NAME``), ``theta_i``, ``theta_r``, optional ``phi_i``,
  ``phi_r`` (degrees);
* device columns, kept as they are (for example ``CMYK_C``, ``CMY_M``);
* either ``X, Y, Z`` (``XYZ_X``... too) on the Y = 100 scale, or spectral columns ``nm380`` ...,
  ``SPECTRAL_NM_380`` / ``SPECTRAL_NM380`` ... (evenly spaced).

Quantities. Values are **reflectance factors** by default (a perfect diffuser gives 1, or
Y = 100), as goniospectrophotometers report them. ``quantity="brdf"`` says the values are
BRDF values ``f_r`` in sr^-1; they are multiplied by pi on reading. A CSV file may declare
``# quantity = brdf``, ``# convention = seed`` and ``# spectral_scale = 100`` (spectral values
in percent) in comment lines before the header; options given to the reader override them.
BiRD JSON files hold BRDF values (sr^-1) by definition.

Angles. Without azimuth columns the table is in-plane: ``convention="guide"`` (GUIDE.md: the
mirror direction is ``theta_r = +theta_i``) or ``"seed"`` (the seed's tables: mirror at
``theta_r = -theta_i``; converted on reading, see :func:`appear_cli.brdf.geometry.to_ours`).
With ``phi_i, phi_r`` (and in BiRD files) the angles are zenith and azimuth of the light and
the detector (Nicodemus: the mirror direction has ``phi_r = phi_i + 180``); a negative zenith
means the opposite azimuth. Every row keeps its unit vectors ``L`` and ``V``.

XYZ. Spectral rows are turned into XYZ (Y = 100 scale) under the chosen illuminant and
observer (default D65 and CIE 1964 10 degree, as Article V) with
:func:`appear_cli.colorimetry.weighting_matrix` on the table's own wavelength grid.

Bad values. Empty cells, NaN, negative values, incidence or reflection zenith beyond 90
degrees, and the same geometry twice for one sample raise :class:`AppearError` naming the file
and line; with ``on_invalid="exclude"`` such rows are dropped instead and listed in
``GonioTable.excluded`` (which the fitting report carries).
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field

import numpy as np

from appear_cli.errors import AppearError, located
from appear_cli.fileio import parse_json, require_file
from appear_cli.io.cgats import iter_lines

#: Caps checked before allocating (rows times bands).
MAX_ROWS = 2_000_000
MAX_VALUES = 50_000_000
#: Largest BiRD JSON file read (it is parsed whole).
MAX_JSON_BYTES = 512 << 20

QUANTITIES = ("reflectance-factor", "brdf")

_SPECTRAL = re.compile(r"^(?:nm|spectral_nm_?)(\d+(?:\.\d+)?)$", re.IGNORECASE)
_XYZ_NAMES = {"x": 0, "y": 1, "z": 2, "xyz_x": 0, "xyz_y": 1, "xyz_z": 2}
_SAMPLE_NAMES = ("sample", "sample_id", "sample_name", "id")
_ANGLE_NAMES = ("theta_i", "theta_r", "phi_i", "phi_r")


@dataclass
class GonioTable:
    """Gonio measurements, one row per sample and geometry (all arrays have ``n`` rows).

    Parameters
    ----------
    source : str
        The file read (named in errors).
    samples : list of str
        The sample names, in order of first appearance.
    sample_index : ndarray of int, shape (n,)
        Each row's index into ``samples``.
    theta_i, theta_r : ndarray, shape (n,)
        In-plane angles in degrees, GUIDE.md convention (for out-of-plane rows ``theta_r`` is
        the signed zenith of V projected on the plane of incidence).
    L, V : ndarray, shape (n, 3)
        Unit vectors to the light and to the detector.
    inplane : ndarray of bool, shape (n,)
        Whether the row's geometry lies in the plane of incidence.
    xyz : ndarray, shape (n, 3)
        Reflectance-factor XYZ, Y = 100 scale.
    illuminant : str
        The illuminant of ``xyz``.
    observer : str
        The observer of ``xyz`` (``"2"`` or ``"10"``).
    white : ndarray, shape (3,)
        XYZ of the perfect diffuser, Y = 100.
    spectra : ndarray, shape (n, bands), optional
        Reflectance factors on ``grid`` (None for XYZ tables).
    grid : Grid, optional
        The wavelength grid of ``spectra``.
    device : dict, optional
        Device columns, name -> ndarray of shape (n,).
    lines : ndarray of int, shape (n,), optional
        The source line of each row.
    excluded : list, optional
        Rows dropped with ``on_invalid="exclude"``, with the reason.
    notes : list of str, optional
        What the reader noted (defaults taken, conversions).
    convention : str, optional
        The angle convention of the file.
    quantity : str, optional
        One of :data:`QUANTITIES`: what the file's values were.
    """

    source: str
    samples: list
    sample_index: np.ndarray
    theta_i: np.ndarray
    theta_r: np.ndarray
    L: np.ndarray
    V: np.ndarray
    inplane: np.ndarray
    xyz: np.ndarray
    illuminant: str
    observer: str
    white: np.ndarray                      # XYZ of the perfect diffuser, Y = 100
    spectra: np.ndarray | None = None
    grid: object = None
    device: dict = field(default_factory=dict)
    lines: np.ndarray | None = None
    excluded: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    convention: str = "guide"
    quantity: str = "reflectance-factor"

    @property
    def n(self) -> int:
        """The number of rows."""
        return int(self.theta_i.shape[0])

    def rows_of(self, sample) -> np.ndarray:
        """Row indices of ``sample`` (its name), in file order.

        Parameters
        ----------
        sample : str
            The sample's name.

        Returns
        -------
        ndarray of int
            The indices.

        Raises
        ------
        AppearError
            No such sample.
        """
        if sample not in self.samples:
            raise AppearError(f"no sample {sample!r} in the table", where=self.source)
        return np.flatnonzero(self.sample_index == self.samples.index(sample))

    def aspecular(self) -> np.ndarray:
        """Angle (degrees) between V and the mirror direction of L: ``|theta_r - theta_i|`` in-plane."""
        mirror = self.L * np.array([-1.0, -1.0, 1.0])
        c = np.clip((mirror * self.V).sum(-1), -1.0, 1.0)
        return np.degrees(np.arccos(c))

    def regions(self) -> np.ndarray:
        """Region name per row, by aspecular angle (see :func:`appear_cli.brdf.geometry.region_of`).

        Returns
        -------
        ndarray of object, shape (n,)
            ``"specular"``, ``"near_specular"`` or ``"diffuse"``.
        """
        from appear_cli.brdf.geometry import region_of

        return region_of(np.zeros(self.n), self.aspecular())

    def subset(self, rows) -> "GonioTable":
        """A table of the given rows (samples renumbered, order kept).

        Parameters
        ----------
        rows : array_like of int
            Row indices.

        Returns
        -------
        GonioTable
            The rows' table, with the same metadata.
        """
        rows = np.asarray(rows, dtype=int)
        names = [self.samples[i] for i in dict.fromkeys(self.sample_index[rows].tolist())]
        remap = {self.samples.index(nm): k for k, nm in enumerate(names)}
        return GonioTable(
            source=self.source, samples=names,
            sample_index=np.array([remap[i] for i in self.sample_index[rows]], dtype=int),
            theta_i=self.theta_i[rows], theta_r=self.theta_r[rows], L=self.L[rows], V=self.V[rows],
            inplane=self.inplane[rows], xyz=self.xyz[rows], illuminant=self.illuminant,
            observer=self.observer, white=self.white,
            spectra=None if self.spectra is None else self.spectra[rows], grid=self.grid,
            device={k: v[rows] for k, v in self.device.items()},
            lines=None if self.lines is None else self.lines[rows],
            excluded=list(self.excluded), notes=list(self.notes), convention=self.convention,
            quantity=self.quantity)


# --- public entry point -------------------------------------------------------------------

def read_gonio(path, convention: str | None = None, quantity: str | None = None,
               illuminant="D65", observer="10", on_invalid: str = "error",
               spectral_scale: float | None = None) -> GonioTable:
    """Read a gonio table (CSV, CGATS or BiRD JSON, chosen by content) into a :class:`GonioTable`.

    ``convention``: ``"guide"`` (default) or ``"seed"``; ``quantity``: ``"reflectance-factor"``
    (default for CSV/CGATS) or ``"brdf"`` (values times pi; default for BiRD);
    ``on_invalid``: ``"error"`` or ``"exclude"``; ``spectral_scale``: 1 (default) or 100 when
    spectral values are in percent.

    Parameters
    ----------
    path : str or os.PathLike
        The gonio file.
    convention : str, optional
        ``"guide"`` or ``"seed"``, for in-plane tables (a CSV comment line may give it).
    quantity : str, optional
        One of :data:`QUANTITIES`.
    illuminant : str, optional
        Illuminant for the XYZ of spectral rows.
    observer : str, optional
        Observer for the XYZ of spectral rows (``"2"`` or ``"10"``).
    on_invalid : str, optional
        ``"error"`` or ``"exclude"`` (bad rows dropped and listed in ``excluded``).
    spectral_scale : float, optional
        1 or 100 (spectral values in percent).

    Returns
    -------
    GonioTable
        The measurements.

    Raises
    ------
    AppearError
        An unknown option value, an empty or oversized file, or a bad value or row (naming
        the file and line).
    """
    p = require_file(path, "gonio file")
    if on_invalid not in ("error", "exclude"):
        raise AppearError(f"on_invalid must be 'error' or 'exclude', not {on_invalid!r}")
    if quantity is not None and quantity not in QUANTITIES:
        raise AppearError(f"unknown quantity {quantity!r}; use {' or '.join(QUANTITIES)}")
    with open(p, encoding="utf-8-sig", errors="replace") as fh:
        start = fh.read(65536)
    head = start.lstrip()[:1]
    if not head:
        raise AppearError("the file is empty", where=str(p))
    if head in "{[":
        if p.stat().st_size > MAX_JSON_BYTES:
            raise AppearError(f"BiRD file larger than {MAX_JSON_BYTES:,} bytes", where=str(p))
        text = p.read_text(encoding="utf-8-sig", errors="replace")
        return _read_bird(p, text, quantity, illuminant, observer, on_invalid)
    if "BEGIN_DATA_FORMAT" in start.upper():
        return _read_cgats(p, convention, quantity, illuminant, observer, on_invalid, spectral_scale)
    return _read_csv(p, iter_lines(p), convention, quantity, illuminant, observer, on_invalid,
                     spectral_scale)


# --- CSV ----------------------------------------------------------------------------------

def _read_csv(p, lines, convention, quantity, illuminant, observer, on_invalid, spectral_scale):
    """A gonio CSV from ``lines`` (``(number, text)`` pairs, streamed by ``iter_lines``):
    comment lines before the header give metadata, the rows are parsed as they are read
    (at most :data:`MAX_ROWS`; a fit needs the whole table)."""
    from itertools import chain

    from appear_cli.io.cgats import iter_csv_rows

    meta = {}
    first = None
    for lineno, line in lines:
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = re.match(r"#\s*([A-Za-z_]+)\s*[=:]\s*(\S+)", s)
            if m:
                meta[m.group(1).lower()] = m.group(2)
            continue
        first = (lineno, line)
        break
    if first is None:
        raise AppearError("no header line found", where=str(p))
    head = first[1]
    delimiter = "\t" if "\t" in head and "," not in head else ","
    if ";" in head and "," not in head:
        delimiter = ";"

    def body():        # blank and comment lines below the header are skipped
        for lineno, line in chain([first], lines):
            s = line.strip()
            if s and not s.startswith("#"):
                yield lineno, line

    rows = iter_csv_rows(p, delimiter, lines=body())
    header_line, header = next(rows)
    header = [h.strip() for h in header]
    records = []
    for lineno, row in rows:
        if len(records) >= MAX_ROWS:
            raise AppearError(f"more than {MAX_ROWS} rows (the cap of a gonio table)",
                              where=located(p, lineno))
        records.append((lineno, row))
    return _build(p, header, records, meta, convention, quantity, illuminant, observer, on_invalid,
                  spectral_scale, header_line)


class _Semicolon(csv.excel):
    delimiter = ";"


# --- CGATS --------------------------------------------------------------------------------

def _read_cgats(p, convention, quantity, illuminant, observer, on_invalid, spectral_scale):
    try:
        from appear_cli.io import cgats
    except ImportError:  # the spectral area's reader has not landed yet
        raise AppearError("CGATS gonio tables need appear_cli.io.cgats, which is not available; "
                          "convert the table to CSV", where=str(p))
    doc = cgats.read_cgats(p)
    header, records, meta = _cgats_rows(doc, p)
    return _build(p, header, records, meta, convention, quantity, illuminant, observer, on_invalid,
                  spectral_scale, getattr(doc, "format_line", None) or None)


def _cgats_rows(doc, p):
    """Header, ``[(line, cells)]`` and keywords from the spectral area's CGATS document."""
    fields = list(getattr(doc, "fields", None) or getattr(doc, "columns", None) or [])
    rows = getattr(doc, "rows", None)
    if rows is None or not fields:
        raise AppearError("unexpected CGATS document structure", where=str(p))
    lines = getattr(doc, "row_lines", None) or [None] * len(rows)
    keywords = getattr(doc, "keywords", None) or {}
    meta = {str(k).lower(): str(v).strip('"') for k, v in dict(keywords).items()}
    return fields, [(ln, [str(c) for c in r]) for ln, r in zip(lines, rows)], meta


# --- common table builder -----------------------------------------------------------------

def _build(p, header, records, meta, convention, quantity, illuminant, observer, on_invalid,
           spectral_scale, header_line=None) -> GonioTable:
    """The table from its ``header`` (at ``header_line``) and ``records``; every error names
    the file and line, and the column when it is about a cell."""
    from appear_cli import colorimetry
    from appear_cli.brdf.geometry import inplane_vectors, to_ours, vectors_3d

    hwhere = located(p, header_line)
    convention = (convention or meta.get("convention") or "guide").lower()
    quantity = (quantity or meta.get("quantity") or "reflectance-factor").lower()
    if quantity not in QUANTITIES:
        raise AppearError(f"unknown quantity {quantity!r}; use {' or '.join(QUANTITIES)}", where=hwhere)
    scale = float(spectral_scale if spectral_scale is not None else meta.get("spectral_scale", 1))
    if len(records) > MAX_ROWS:
        raise AppearError(f"{len(records)} rows exceed the cap of {MAX_ROWS}", where=hwhere)

    lower = [h.lower() for h in header]
    col = {}
    for name in _SAMPLE_NAMES:
        if name in lower:
            col["sample"] = lower.index(name)
            break
    for name in _ANGLE_NAMES:
        if name in lower:
            col[name] = lower.index(name)
    for req in ("sample", "theta_i", "theta_r"):
        if req not in col:
            raise AppearError(f"missing column {req!r} (columns: {', '.join(header)})", where=hwhere)
    if ("phi_i" in col) != ("phi_r" in col):
        raise AppearError("give both phi_i and phi_r, or neither", where=hwhere)
    xyz_cols = [None, None, None]
    spec_cols = []
    device_cols = []
    for k, h in enumerate(header):
        hl = h.lower()
        if hl in _XYZ_NAMES:
            xyz_cols[_XYZ_NAMES[hl]] = k
            continue
        m = _SPECTRAL.match(hl)
        if m:
            spec_cols.append((float(m.group(1)), k))
            continue
        if k in col.values():
            continue
        if "_" in h and h.split("_", 1)[0].isalpha() and h.split("_", 1)[0].isupper():
            device_cols.append((h, k))
    have_xyz = all(c is not None for c in xyz_cols)
    if not have_xyz and any(c is not None for c in xyz_cols):
        raise AppearError("XYZ needs all three columns X, Y, Z", where=hwhere)
    if not have_xyz and not spec_cols:
        raise AppearError("no colour columns: give X, Y, Z or spectral columns nm380 ... / "
                          "SPECTRAL_NM_380 ...", where=hwhere)
    grid = None
    if spec_cols:
        spec_cols.sort()
        grid = colorimetry.Grid.from_wavelengths([w for w, _ in spec_cols])
        if len(records) * len(spec_cols) > MAX_VALUES:
            raise AppearError("table too large", where=hwhere)

    names, lines, angles, xyz_rows, spec_rows, dev_rows, excluded = [], [], [], [], [], [], []
    seen = {}
    ncol = len(header)
    for lineno, cells in records:
        if not any(c.strip() for c in cells):
            continue
        try:
            if len(cells) < ncol:
                raise _RowError(f"{len(cells)} cells, the header has {ncol}", header[len(cells)])
            sample = cells[col["sample"]].strip()
            if not sample:
                raise _RowError("empty sample name", header[col["sample"]])
            ang = [_number(cells, col[a], header, allow_negative=True) if a in col else np.nan
                   for a in _ANGLE_NAMES]
            ti, tr = ang[0], ang[1]
            if "phi_i" in col:
                if abs(ti) > 90 or abs(tr) > 90:
                    raise _RowError("zenith angle beyond 90 degrees",
                                    header[col["theta_i"] if abs(ti) > 90 else col["theta_r"]])
            else:
                if abs(ti) > 90:
                    raise _RowError(f"incidence angle {ti:g} beyond 90 degrees", header[col["theta_i"]])
                if abs(tr) > 90:
                    raise _RowError(f"reflection angle {tr:g} beyond 90 degrees", header[col["theta_r"]])
            if have_xyz:
                xyz = [_number(cells, c, header) for c in xyz_cols]
            else:
                xyz = None
            spec = [_number(cells, c, header) / scale for _, c in spec_cols] if spec_cols else None
            dev = [_number(cells, c, header, allow_negative=True) for _, c in device_cols]
            key = (sample, ti, tr, ang[2], ang[3])
            key = tuple(x if not (isinstance(x, float) and np.isnan(x)) else None for x in key)
            if key in seen:
                raise _RowError(f"sample {sample!r} has this geometry already (line {seen[key]})",
                                header[col["theta_r"]])
            seen[key] = lineno
        except _RowError as e:
            if on_invalid == "exclude":
                excluded.append({"line": lineno, "reason": e.message,
                                 "sample": cells[col["sample"]].strip() if len(cells) > col["sample"] else ""})
                continue
            raise AppearError(e.message, where=located(p, lineno, e.column))
        names.append(sample)
        lines.append(lineno)
        angles.append(ang)
        xyz_rows.append(xyz)
        spec_rows.append(spec)
        dev_rows.append(dev)
    if not names:
        raise AppearError("no valid data rows", where=str(p))

    A = np.array(angles, dtype=float)
    if "phi_i" in col:
        L, V = vectors_3d(A[:, 0], A[:, 2], A[:, 1], A[:, 3])
        ti, tr, inpl = _inplane_from_vectors(L, V)
        conv = "zenith-azimuth"
    else:
        ti, tr = to_ours(A[:, 0], A[:, 1], convention)
        L, V = inplane_vectors(ti, tr)
        inpl = np.ones(len(ti), dtype=bool)
        conv = convention
    factor = np.pi if quantity == "brdf" else 1.0
    spectra = None
    if spec_cols:
        spectra = np.array(spec_rows, dtype=float) * factor
        xyz = colorimetry.reflectance_to_xyz(spectra, grid, illuminant, observer)
        if have_xyz:
            notes = ["spectral and XYZ columns given: XYZ recomputed from the spectra"]
        else:
            notes = []
    else:
        xyz = np.array(xyz_rows, dtype=float) * factor
        notes = []
    white = colorimetry.white_xyz(illuminant, observer, grid or colorimetry.DEFAULT_GRID)
    order = list(dict.fromkeys(names))
    table = GonioTable(
        source=str(p), samples=order, sample_index=np.array([order.index(s) for s in names]),
        theta_i=ti, theta_r=tr, L=L, V=V, inplane=inpl, xyz=xyz, illuminant=str(illuminant),
        observer=colorimetry.observer_name(observer), white=white, spectra=spectra, grid=grid,
        device={h: np.array([d[k] for d in dev_rows]) for k, (h, _) in enumerate(device_cols)},
        lines=np.array(lines), excluded=excluded, notes=notes, convention=conv, quantity=quantity)
    return table


class _RowError(Exception):
    def __init__(self, message, column):
        super().__init__(message)
        self.message = message
        self.column = column


def _number(cells, k, header, allow_negative=False) -> float:
    raw = cells[k].strip()
    if not raw:
        raise _RowError("empty value", header[k])
    try:
        v = float(raw)
    except ValueError:
        raise _RowError(f"not a number: {raw!r}", header[k])
    if not np.isfinite(v):
        raise _RowError(f"invalid value {raw!r}", header[k])
    if v < 0 and not allow_negative:
        raise _RowError(f"negative value {raw}", header[k])
    return v


def _inplane_from_vectors(L, V):
    """``theta_i``, signed ``theta_r`` (GUIDE.md) and an in-plane flag from unit vectors."""
    ti = np.degrees(np.arccos(np.clip(L[:, 2], -1, 1)))
    t = L[:, :2].copy()
    tn = np.linalg.norm(t, axis=1)
    # at normal incidence the plane is the one containing V
    vt = V[:, :2]
    vn = np.linalg.norm(vt, axis=1)
    t = np.where(tn[:, None] > 1e-12, t / np.where(tn > 1e-12, tn, 1)[:, None],
                 -vt / np.where(vn > 1e-12, vn, 1)[:, None])
    along = -(vt * t).sum(1)  # positive on the side opposite the light
    across = np.abs(t[:, 0] * vt[:, 1] - t[:, 1] * vt[:, 0])
    tr = np.degrees(np.arctan2(along, V[:, 2]))
    inplane = across < 1e-9
    return ti, tr, inplane


# --- BiRD JSON ----------------------------------------------------------------------------

def _read_bird(p, text, quantity, illuminant, observer, on_invalid) -> GonioTable:
    """BiRD JSON: the v1.0 universal BRDF format and the older ``head``/``data`` layout."""
    from appear_cli import colorimetry
    from appear_cli.brdf.geometry import vectors_3d

    doc = parse_json(text, str(p))
    if not isinstance(doc, dict) or "data" not in doc or not isinstance(doc["data"], dict):
        raise AppearError("not a BiRD BRDF file (no 'data' object)", where=str(p))
    d = doc["data"]
    notes = []
    if "BRDF" in d:  # v1.0
        def vals(key, default=None):
            if key not in d:
                if default is None:
                    raise AppearError(f"missing data.{key}", where=str(p))
                return default
            v = d[key]
            unit = v.get("unit", "deg") if isinstance(v, dict) else "deg"
            raw = v.get("values") if isinstance(v, dict) else v
            if not isinstance(raw, list):
                raise AppearError(f"data.{key} must hold a 'values' list", where=str(p))
            if len(raw) > MAX_VALUES:
                raise AppearError("too many values", where=str(p))
            try:
                arr = np.asarray(raw, dtype=float)
            except (TypeError, ValueError):
                raise AppearError(f"data.{key} values must be numbers", where=str(p)) from None
            if arr.ndim != 1:
                raise AppearError(f"data.{key} values must be a flat list of numbers", where=str(p))
            if key.startswith(("theta", "phi")) and unit == "rad":
                arr = np.degrees(arr)
            return arr
        brdf = vals("BRDF")
        n = brdf.size
        if n > MAX_VALUES:
            raise AppearError("too many values", where=str(p))
        ti, pi_, tr, pr = (vals(k) for k in ("theta_i", "phi_i", "theta_r", "phi_r"))
        for key, arr in zip(("theta_i", "phi_i", "theta_r", "phi_r"), (ti, pi_, tr, pr)):
            if arr.size != n:
                raise AppearError(f"data.{key} has {arr.size} values, data.BRDF {n}", where=str(p))
        # no wavelength: photometric data, one "wavelength" 0 outside the visible (a NaN here
        # made one table column per geometry, as NaN != NaN)
        wl = vals("wavelength_i") if "wavelength_i" in d else \
            vals("wavelength_r") if "wavelength_r" in d else np.zeros(n)
        for key, arr in (("angles", np.concatenate([ti, pi_, tr, pr])), ("wavelengths", wl)):
            if not np.isfinite(arr).all():
                raise AppearError(f"data {key} must be finite numbers (null or NaN found)",
                                  where=str(p))
        if wl.size != n:
            raise AppearError(f"data.wavelength_i has {wl.size} values, data.BRDF {n}", where=str(p))
        pol = d.get("polarization_i", {}).get("values") if isinstance(d.get("polarization_i"), dict) else None
        geo = np.stack([ti, pi_, tr, pr], 1)
        value_of = {}
        for k in range(n):
            value_of.setdefault((tuple(geo[k]), float(wl[k])), []).append(brdf[k])
        if pol is not None:
            notes.append("polarisation states averaged (unpolarised = mean of the states given)")
        geos = list(dict.fromkeys(tuple(g) for g in geo))
        wls = sorted({float(w) for w in wl})
        table = np.full((len(geos), len(wls)), np.nan)
        for (g, w), v in value_of.items():
            table[geos.index(g), wls.index(w)] = float(np.mean(v))
        meta = doc.get("metadata")
        sample = meta.get("sample") if isinstance(meta, dict) else None
        name = str(sample.get("name", p.stem)) if isinstance(sample, dict) else p.stem
    else:  # older layout
        try:
            name, wls, geos, table = _bird_older(p, d, doc, quantity, notes)
        except (TypeError, ValueError):
            raise AppearError("data.wavelengths, theta_i, phi_i, theta_v, phi_v must be lists of "
                              "numbers and data.data a wavelengths x geometries array", where=str(p)) from None
    return _bird_table(p, name, wls, geos, table, notes, quantity, illuminant, observer, on_invalid)


def _bird_older(p, d, doc, quantity, notes):
    """The older BiRD layout (``head`` / ``data``): name, wavelengths, geometries, table."""
    if True:
        need = ("wavelengths", "theta_i", "phi_i", "theta_v", "phi_v", "data")
        for k in need:
            if k not in d:
                raise AppearError(f"missing data.{k}", where=str(p))
        wls_all = [float(w) for w in d["wavelengths"]]
        ng = len(d["theta_i"])
        if len(wls_all) * ng > MAX_VALUES:
            raise AppearError("too many values", where=str(p))
        try:
            vals = np.asarray(d["data"], dtype=float)
        except ValueError:
            raise AppearError("data.data must be a wavelengths x geometries array of numbers", where=str(p))
        if vals.ndim == 2 and vals.shape == (len(wls_all), ng + 1) and np.all(vals[:, 0] == 0):
            # the BiRD photometric examples carry one leading 0 per row before the geometries
            vals = vals[:, 1:]
            notes.append("each data row had one value more than geometries, a leading 0: dropped")
        if vals.shape != (len(wls_all), ng):
            raise AppearError(f"data is {vals.shape}, expected wavelengths x geometries "
                              f"({len(wls_all)} x {ng})", where=str(p))
        geo_all = np.array([d["theta_i"], d["phi_i"], d["theta_v"], d["phi_v"]], dtype=float).T
        geos = list(dict.fromkeys(tuple(g) for g in geo_all))
        wls = wls_all
        table = np.zeros((len(geos), len(wls)))
        count = np.zeros(len(geos))
        for k in range(ng):
            gi = geos.index(tuple(geo_all[k]))
            table[gi] += vals[:, k]
            count[gi] += 1
        table /= count[:, None]
        if "pol" in d and len(set(d["pol"])) > 1:
            notes.append("polarisation states averaged (unpolarised = mean of s and p)")
        head = doc.get("head", {}) if isinstance(doc.get("head"), dict) else {}
        name = str(head.get("name") or p.stem)
        q = str(head.get("quantity", "brdf")).lower()
        if quantity is None and q not in ("brdf",):
            notes.append(f"head.quantity {q!r} read as BRDF")
    return name, wls, geos, table


def _bird_table(p, name, wls, geos, table, notes, quantity, illuminant, observer, on_invalid):
    """The :class:`GonioTable` of BiRD geometries x wavelengths ``table`` (BRDF values)."""
    from appear_cli import colorimetry
    from appear_cli.brdf.geometry import vectors_3d

    if not all(np.isfinite(w) for w in wls):
        raise AppearError("a wavelength is not a finite number", where=str(p))
    order = np.argsort(np.asarray(wls, dtype=float), kind="stable")   # files may list 780 .. 380
    wls = [wls[k] for k in order]
    table = table[:, order]
    quantity = quantity or "brdf"
    factor = np.pi if quantity == "brdf" else 1.0
    G = np.array(geos, dtype=float)
    bad = ~np.isfinite(table).all(1) | (table < 0).any(1) | (np.abs(G[:, 0]) > 90) | (np.abs(G[:, 2]) > 90)
    excluded = []
    if bad.any():
        if on_invalid == "error":
            k = int(np.flatnonzero(bad)[0])
            raise AppearError(f"geometry {k} (theta_i {G[k, 0]:g}, theta_r {G[k, 2]:g}): missing, "
                              "negative or NaN values, or an angle beyond 90 degrees", where=str(p))
        excluded = [{"geometry": int(k), "reason": "missing, negative or NaN values, or angle beyond 90"}
                    for k in np.flatnonzero(bad)]
        table, G = table[~bad], G[~bad]
    if len(G) == 0:
        raise AppearError("no valid geometries", where=str(p))
    rf = table * factor
    L, V = vectors_3d(np.abs(G[:, 0]), G[:, 1] + np.where(G[:, 0] < 0, 180, 0),
                      np.abs(G[:, 2]), G[:, 3] + np.where(G[:, 2] < 0, 180, 0))
    ti, tr, inpl = _inplane_from_vectors(L, V)
    spectra, grid = None, None
    obs = colorimetry.observer_name(observer)
    if len(wls) == 1 and not (380 <= wls[0] <= 780):
        # photometric data (V(lambda)-weighted): Y only; X, Z at the white's chromaticity
        white = colorimetry.white_xyz(illuminant, obs)
        xyz = rf[:, :1] * white[None, :]
        notes.append("luminance-only data: X and Z set from the white's chromaticity (achromatic)")
    else:
        try:
            grid = colorimetry.Grid.from_wavelengths(wls)
            spectra = rf
            xyz = colorimetry.reflectance_to_xyz(spectra, grid, illuminant, obs)
            white = colorimetry.white_xyz(illuminant, obs, grid)
        except AppearError as e:
            raise AppearError(f"wavelengths {wls[0]:g}..{wls[-1]:g} nm ({len(wls)} values): XYZ needs "
                              f"spectra on an even grid within 360-780 nm with a whole-nm step ({e.message})",
                              where=str(p)) from None
    return GonioTable(
        source=str(p), samples=[name], sample_index=np.zeros(len(G), dtype=int), theta_i=ti,
        theta_r=tr, L=L, V=V, inplane=inpl, xyz=xyz, illuminant=str(illuminant), observer=obs,
        white=white, spectra=spectra, grid=grid, device={}, lines=None, excluded=excluded,
        notes=notes, convention="zenith-azimuth", quantity=quantity)


# --- writer -------------------------------------------------------------------------------

def format_gonio_csv(samples, theta_i, theta_r, values, columns, device=None,
                     convention: str = "guide", comments=()) -> str:
    """CSV text of a gonio table: ``sample, theta_i, theta_r``, device columns, value columns.

    ``theta_i, theta_r`` are in the GUIDE.md convention and written in ``convention``;
    ``values (n, k)`` under ``columns`` (for example ``X, Y, Z`` or ``nm380 ...``); numbers are
    written with ``repr`` precision trimmed to 8 significant digits (deterministic).

    Parameters
    ----------
    samples : sequence of str
        The sample name of each row.
    theta_i, theta_r : array_like, shape (n,)
        Angles in degrees, GUIDE.md convention.
    values : array_like, shape (n, k)
        The value columns.
    columns : sequence of str
        Their k names.
    device : dict, optional
        Device columns, name -> values of shape (n,), written before the values.
    convention : str, optional
        The convention the angles are written in (``"guide"`` or ``"seed"``), declared in a
        comment line.
    comments : sequence of str, optional
        Comment lines written first.

    Returns
    -------
    str
        The CSV text.
    """
    from appear_cli.brdf.geometry import from_ours

    ti, tr = from_ours(theta_i, theta_r, convention)
    out = io.StringIO()
    for c in comments:
        out.write(f"# {c}\n")
    out.write(f"# convention = {convention}\n")
    dev = device or {}
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["sample", "theta_i", "theta_r"] + list(dev) + list(columns))
    vals = np.asarray(values, dtype=float)
    for k, s in enumerate(samples):
        row = [s, _fmt(ti[k]), _fmt(tr[k])] + [_fmt(dev[d][k]) for d in dev] + [_fmt(v) for v in vals[k]]
        w.writerow(row)
    return out.getvalue()


def _fmt(x) -> str:
    x = float(x)
    if x == 0:
        return "0"
    return f"{x:.8g}"
