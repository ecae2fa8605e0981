"""Reflectance and XYZ tables from CGATS and CSV files, aligned to a working grid.

:func:`read_spectra` reads reflectance spectra from

* CGATS (``SPECTRAL_NM_380``, ``SPECTRAL_NM380`` or ``nm380`` fields; other fields such as
  ``SAMPLE_ID``, ``SAMPLE_NAME``, ``CMYK_C`` are kept as text columns), or
* CSV (comma, semicolon or tab): either one row per sample with wavelengths as column
  headers (text columns before or after them are kept, the first is the sample name), or a
  wavelength column followed by one column per sample (header row optional).

It detects percent versus [0, 1] reflectance (percent when the largest value exceeds 2),
interpolates linearly to the working grid, extrapolates narrower ranges (``linear`` from
the two end samples, the CIE-recommended practice the seed cites in 2.2.1, or
``constant``), clips extrapolated values at 0, and records all of it in
``SpectralSet.report``.

:func:`read_xyz` reads XYZ tables (``XYZ_X``, ``XYZ_Y``, ``XYZ_Z`` columns) for
``estimate-spectral``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, Grid
from appear_cli.errors import AppearError, located
from appear_cli.fileio import require_file
from appear_cli.io.cgats import is_cgats, iter_csv_rows, iter_lines, read_cgats, spectral_wavelength

#: Reflectance above this maximum is taken to be in percent.
PERCENT_THRESHOLD = 2.0
EXTRAPOLATIONS = ("linear", "constant")


@dataclass
class SpectralSet:
    """Reflectance spectra on a grid.

    ``names``: one per sample; ``reflectance``: ``(N, grid.n)`` in [0, 1] (not clipped above);
    ``grid``: a :class:`~appear_cli.colorimetry.Grid`; ``columns``: other fields of the file,
    name -> list of strings; ``report``: what reading did (scale, interpolation, extrapolation);
    ``source``: the file name or a label.
    """

    names: list
    reflectance: np.ndarray
    grid: Grid = DEFAULT_GRID
    columns: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    source: str = ""

    def __len__(self) -> int:
        return len(self.names)

    @property
    def digest(self) -> str:
        """SHA-256 of the reflectance array (little-endian float64) and the grid."""
        return spectra_digest(self.reflectance, self.grid)

    def subset(self, index) -> "SpectralSet":
        idx = np.asarray(index)
        return SpectralSet(names=[self.names[i] for i in idx], reflectance=self.reflectance[idx],
                           grid=self.grid, columns={k: [v[i] for i in idx] for k, v in self.columns.items()},
                           report=dict(self.report), source=self.source)


def spectra_digest(reflectance, grid: Grid) -> str:
    h = hashlib.sha256(str(grid).encode())
    h.update(np.ascontiguousarray(reflectance, dtype="<f8").tobytes())
    return h.hexdigest()


@dataclass
class XyzSet:
    """XYZ values (Y = 100 scale) read from a table: ``names``, ``xyz (N, 3)``, ``columns``, ``report``."""

    names: list
    xyz: np.ndarray
    columns: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    source: str = ""


# ----------------------------------------------------------------------------- reading


def read_spectra(path, grid: Grid = DEFAULT_GRID, extrapolation: str = "linear") -> SpectralSet:
    """Read reflectance spectra (CGATS or CSV) and align them to ``grid``; see the module docstring."""
    if extrapolation not in EXTRAPOLATIONS:
        raise AppearError(f"unknown extrapolation {extrapolation!r}; use linear or constant")
    p = require_file(path)
    if is_cgats(p):
        names, wl, values, columns, lines, header_line, fmt = _spectra_from_cgats(p)
    else:
        names, wl, values, columns, lines, header_line, fmt = _spectra_from_csv(p)
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise AppearError(f"not a finite number at {wl[c]:g} nm", where=located(p, lines[r]))
    R, report = align_spectra(wl, values, grid, extrapolation, where=located(p, header_line))
    report = {"format": fmt, "samples": len(names), **report}
    return SpectralSet(names=names, reflectance=R, grid=grid, columns=columns, report=report, source=p.name)


def _spectra_from_cgats(p: Path):
    t = read_cgats(p)
    spec = t.spectral_fields()
    if not spec:
        raise AppearError("no spectral fields (SPECTRAL_NM_380, SPECTRAL_NM380 or nm380) in the data format",
                          where=located(p, t.format_line))
    cols = [i for i, _ in spec]
    values = t.numbers(cols)
    wl = np.array([w for _, w in spec], dtype=float)
    other = [i for i in range(len(t.fields)) if i not in set(cols)]
    columns = {t.fields[i]: [row[i] for row in t.rows] for i in other}
    names = _names_from_columns(columns, len(t.rows))
    return names, wl, values, columns, t.row_lines, t.format_line, "cgats"


def _names_from_columns(columns: dict, n: int) -> list:
    for key in ("SAMPLE_NAME", "SAMPLE_ID"):
        for k in columns:
            if k.upper() == key:
                return list(columns[k])
    return [str(i + 1) for i in range(n)]


def _read_csv_rows(p: Path, first_only: bool = False):
    """Rows of a CSV / whitespace table (comments and blank lines skipped) and their line
    numbers, read line by line (lines over ``cgats.MAX_LINE_CHARS`` are refused). With
    ``first_only`` only the first row (the header) is read."""
    from itertools import chain, islice

    lines = iter_lines(p)
    if first_only:         # the delimiter from the first row only: nothing below it is read
        head = []
        for i, line in lines:
            head.append((i, line))
            if line.strip() and not line.lstrip().startswith("#"):
                break
    else:
        head = list(islice(lines, 20))
    sample = "\n".join(line for _, line in head)
    counts = {d: sample.count(d) for d in (",", ";", "\t")}
    delim = max(counts, key=counts.get)
    if counts[delim] == 0:
        delim = None
    numbered = chain(head, lines)
    rows, linenos = [], []
    if delim is None:
        for i, line in numbered:
            if line.strip() and not line.lstrip().startswith("#"):
                rows.append(line.split())
                linenos.append(i)
                if first_only:
                    break
    else:
        for i, row in iter_csv_rows(p, delim, lines=numbered):
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#"):
                while row and row[-1].strip() == "":
                    row = row[:-1]
                rows.append([c.strip() for c in row])
                linenos.append(i)
                if first_only:
                    break
    if not rows:
        raise AppearError("the file is empty", where=str(p))
    return rows, linenos


def _num(s: str):
    try:
        return float(s)
    except ValueError:
        return None



def _numeric_columns(data, lines, header, cols, path) -> np.ndarray:
    """The columns ``cols`` of CSV rows as numbers; a ragged row or a non-number is an error
    naming the file, line and column."""
    out = np.empty((len(data), len(cols)))
    for r, (row, line) in enumerate(zip(data, lines)):
        if len(row) != len(header):
            raise AppearError(f"ragged row: {len(row)} values for {len(header)} columns", where=located(path, line))
        for c, i in enumerate(cols):
            v = _num(row[i])
            if v is None:
                raise AppearError(f"expected a number, found {row[i]!r}", where=located(path, line, header[i]))
            out[r, c] = v
    return out

def _header_wavelength(s: str):
    v = spectral_wavelength(s)
    if v is None:
        v = _num(s)
    if v is not None and 200 <= float(v) <= 2500:
        return float(v)
    return None


def _spectra_from_csv(p: Path):
    rows, linenos = _read_csv_rows(p)
    header = rows[0]
    hw = [_header_wavelength(c) for c in header]
    header_is_numeric_row = all(_num(c) is not None for c in header)
    wl_cols = [i for i, w in enumerate(hw) if w is not None]
    if len(wl_cols) >= 2 and not header_is_numeric_row:
        # one row per sample, wavelengths as column headers
        other = [i for i in range(len(header)) if i not in set(wl_cols)]
        data = rows[1:]
        lines = linenos[1:]
        if not data:
            raise AppearError("no data rows below the header", where=located(p, linenos[0]))
        values = _numeric_columns(data, lines, header, wl_cols, p)
        columns = {header[i]: [row[i] for row in data] for i in other}
        names = [row[other[0]] for row in data] if other else [str(i + 1) for i in range(len(data))]
        wl = np.array([hw[i] for i in wl_cols])
        return names, wl, values, columns, lines, linenos[0], "csv-rows"
    # wavelength column + one column per sample
    has_header = _num(header[0]) is None
    data = rows[1:] if has_header else rows
    lines = linenos[1:] if has_header else linenos
    if not data:        # a header and no rows is refused as an empty file is
        raise AppearError("no data rows below the header", where=located(p, linenos[0]))
    ncol = len(header)
    if ncol < 2:
        raise AppearError("expected a wavelength column and at least one sample column, "
                          "or wavelengths as column headers", where=located(p, linenos[0]))
    table = np.empty((len(data), ncol))
    for r, (row, line) in enumerate(zip(data, lines)):
        if len(row) != ncol:
            raise AppearError(f"ragged row: {len(row)} values for {ncol} columns", where=located(p, line))
        for c, s in enumerate(row):
            v = _num(s)
            if v is None:
                raise AppearError(f"expected a number, found {s!r}",
                                  where=located(p, line, header[c] if has_header else str(c + 1)))
            table[r, c] = v
    wl = table[:, 0]
    names = header[1:] if has_header else [str(i + 1) for i in range(ncol - 1)]
    return list(names), wl, table[:, 1:].T.copy(), {}, [lines[0]] * (ncol - 1), linenos[0], "csv-columns"


#: Largest reflectance (in size) read, percent included: fluorescent samples reach a few
#: hundred percent; 1e308 is a mistake that would overflow later.
MAX_REFLECTANCE = 1e4


def align_spectra(wl, values, grid: Grid, extrapolation: str = "linear", where: str | None = None):
    """Scale, interpolate and extrapolate spectra ``values (N, len(wl))`` onto ``grid``.

    Returns ``(R (N, grid.n), report)``. Wavelengths must increase strictly and overlap the
    grid; otherwise the grid cannot be aligned and an error names ``where``.
    """
    wl = np.asarray(wl, dtype=float)
    values = np.asarray(values, dtype=float)
    if not np.isfinite(wl).all():
        raise AppearError(f"wavelength {wl[~np.isfinite(wl)][0]} is not a finite number", where=where)
    big = np.abs(values) > MAX_REFLECTANCE
    if big.any():       # 1e308 would overflow the colorimetry into inf / NaN results
        raise AppearError(f"reflectance {values[big][0]:g} is not plausible (more than "
                          f"{MAX_REFLECTANCE:g} in size, even in percent)", where=where)
    if wl.size < 2 or np.any(np.diff(wl) <= 0):
        raise AppearError("the wavelengths must increase strictly (cannot align them to the grid)", where=where)
    target = grid.wavelengths
    lo, hi = wl[0], wl[-1]
    if hi < target[0] or lo > target[-1] or np.count_nonzero((target >= lo) & (target <= hi)) < 2:
        raise AppearError(f"the data cover {lo:g}-{hi:g} nm, which does not overlap the grid {grid} "
                          "in at least two points: the grid cannot be aligned", where=where)
    vmax = float(values.max()) if values.size else 0.0
    percent = vmax > PERCENT_THRESHOLD
    if percent:
        values = values / 100.0
    steps = np.diff(wl)
    step = float(steps[0]) if np.allclose(steps, steps[0]) else None
    inside = (target >= lo) & (target <= hi)
    same = bool(np.all(np.min(np.abs(target[inside, None] - wl[None, :]), axis=1) < 1e-9))
    R = np.empty((values.shape[0], target.size))
    # np.interp per sample would loop; do it as one matrix product with interpolation weights
    Wt = _interp_matrix(wl, target[inside])
    R[:, inside] = values @ Wt.T
    below, above = target[target < lo], target[target > hi]
    if below.size:
        if extrapolation == "linear":
            slope = (values[:, 1] - values[:, 0]) / (wl[1] - wl[0])
            R[:, target < lo] = values[:, :1] + slope[:, None] * (below[None, :] - lo)
        else:
            R[:, target < lo] = values[:, :1]
    if above.size:
        if extrapolation == "linear":
            slope = (values[:, -1] - values[:, -2]) / (wl[-1] - wl[-2])
            R[:, target > hi] = values[:, -1:] + slope[:, None] * (above[None, :] - hi)
        else:
            R[:, target > hi] = values[:, -1:]
    outside = ~inside
    clipped = int(np.count_nonzero(R[:, outside] < 0))
    if outside.any():
        R[:, outside] = np.maximum(R[:, outside], 0.0)
    report = {
        "source_range_nm": [_t(lo), _t(hi)],
        "source_step_nm": _t(step) if step is not None else "uneven",
        "grid": str(grid),
        "scale": "percent (divided by 100)" if percent else "fraction [0,1]",
        "interpolated": not same,
        "interpolation": "linear" if not same else "none (grid points measured)",
        "extrapolation": extrapolation if (below.size or above.size) else "none",
        "extrapolated_nm": [_t(x) for x in np.concatenate([below, above])],
        "extrapolated_values_clipped_at_0": clipped,
        "max_reflectance": round(float(R.max()), 6) if R.size else 0.0,
    }
    return R, report


def _t(x):
    x = float(x)
    return int(x) if x.is_integer() else x


def _interp_matrix(wl: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Matrix ``(len(target), len(wl))`` of linear interpolation weights (``target`` inside ``wl``)."""
    M = np.zeros((target.size, wl.size))
    j = np.clip(np.searchsorted(wl, target, side="right") - 1, 0, wl.size - 2)
    t = (target - wl[j]) / (wl[j + 1] - wl[j])
    rows = np.arange(target.size)
    M[rows, j] = 1.0 - t
    M[rows, j + 1] += t
    return M


# ----------------------------------------------------------------------------- XYZ tables

_XYZ_NAMES = (("XYZ_X", "XYZ_Y", "XYZ_Z"), ("X", "Y", "Z"))


def read_xyz(path, scale: str = "auto") -> XyzSet:
    """Read an XYZ table (CGATS or CSV with ``XYZ_X, XYZ_Y, XYZ_Z`` columns) on the Y = 100 scale.

    ``scale``: ``"100"`` (values as given), ``"1"`` (multiplied by 100) or ``"auto"``
    (Y = 1 scale assumed when every Y is at most 1.5); the choice is in ``report``.
    """
    p = require_file(path)
    if is_cgats(p):
        t = read_cgats(p)
        idx = _find_xyz(t.fields, p, t.format_line)
        xyz = t.numbers(idx)
        other = [i for i in range(len(t.fields)) if i not in set(idx)]
        columns = {t.fields[i]: [row[i] for row in t.rows] for i in other}
        names = _names_from_columns(columns, len(t.rows))
        lines = t.row_lines
        fmt = "cgats"
    else:
        rows, linenos = _read_csv_rows(p)
        header = rows[0]
        idx = _find_xyz(header, p, linenos[0])
        data, lines = rows[1:], linenos[1:]
        if not data:
            raise AppearError("no data rows below the header", where=located(p, linenos[0]))
        xyz = _numeric_columns(data, lines, header, idx, p)
        other = [i for i in range(len(header)) if i not in set(idx)]
        columns = {header[i]: [row[i] for row in data] for i in other}
        names = _names_from_columns(columns, len(data))
        if names == [str(i + 1) for i in range(len(data))] and other:
            names = list(columns[header[other[0]]])
        fmt = "csv"
    bad = ~np.isfinite(xyz)
    if bad.any():
        raise AppearError("XYZ value is not a finite number", where=located(p, lines[int(np.argwhere(bad)[0][0])]))
    if scale not in ("auto", "1", "100"):
        raise AppearError(f"unknown XYZ scale {scale!r}; use auto, 1 or 100")
    used = scale
    if scale == "auto":
        used = "1" if float(np.max(xyz[:, 1])) <= 1.5 else "100"
    if used == "1":
        xyz = xyz * 100.0
    report = {"format": fmt, "samples": len(names), "xyz_scale_in_file": f"Y = {used}",
              "xyz_scale_detected": scale == "auto"}
    return XyzSet(names=names, xyz=xyz, columns=columns, report=report, source=p.name)


def has_xyz_fields(path) -> bool:
    """True when the table (CGATS or CSV) names ``XYZ_X, XYZ_Y, XYZ_Z`` (or ``X, Y, Z``) fields."""
    p = Path(path)
    try:
        if not p.is_file():
            return False
    except OSError:
        return False
    if is_cgats(p):
        fields = read_cgats(p, header_only=True).fields
    else:
        fields = _read_csv_rows(p, first_only=True)[0][0]
    up = {f.upper() for f in fields}
    return any(all(n in up for n in names) for names in _XYZ_NAMES)


def _find_xyz(fields, p, line) -> list[int]:
    up = [f.upper() for f in fields]
    for names in _XYZ_NAMES:
        if all(n in up for n in names):
            return [up.index(n) for n in names]
    missing = [n for n in _XYZ_NAMES[0] if n not in up]
    raise AppearError(f"missing field {', '.join(missing)} (need XYZ_X, XYZ_Y, XYZ_Z)", where=located(p, line))
