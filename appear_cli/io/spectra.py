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
from appear_cli.io.cgats import (MAX_ROWS, is_cgats, iter_csv_rows, iter_lines, open_cgats, read_cgats,
                                 spectral_wavelength)

#: Reflectance above this maximum is taken to be in percent.
PERCENT_THRESHOLD = 2.0
EXTRAPOLATIONS = ("linear", "constant")


@dataclass
class SpectralSet:
    """Reflectance spectra on a grid.

    Parameters
    ----------
    names : list of str
        One per sample.
    reflectance : ndarray, shape (N, grid.n)
        Reflectance in [0, 1] (not clipped above).
    grid : Grid, optional
        The :class:`~appear_cli.colorimetry.Grid` of ``reflectance``.
    columns : dict, optional
        Other fields of the file, name -> list of strings.
    report : dict, optional
        What reading did (scale, interpolation, extrapolation).
    source : str, optional
        The file name or a label.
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
        """The spectra of the given samples (names, columns and report kept).

        Parameters
        ----------
        index : array_like of int
            Sample indices.

        Returns
        -------
        SpectralSet
            The samples' set.
        """
        idx = np.asarray(index)
        return SpectralSet(names=[self.names[i] for i in idx], reflectance=self.reflectance[idx],
                           grid=self.grid, columns={k: [v[i] for i in idx] for k, v in self.columns.items()},
                           report=dict(self.report), source=self.source)


def spectra_digest(reflectance, grid: Grid) -> str:
    """SHA-256 of a reflectance array (little-endian float64) and its grid.

    Parameters
    ----------
    reflectance : array_like, shape (N, grid.n)
        The spectra.
    grid : Grid
        Their wavelength grid.

    Returns
    -------
    str
        The hexadecimal digest.
    """
    h = hashlib.sha256(str(grid).encode())
    h.update(np.ascontiguousarray(reflectance, dtype="<f8").tobytes())
    return h.hexdigest()


@dataclass
class XyzSet:
    """XYZ values (Y = 100 scale) read from a table.

    Parameters
    ----------
    names : list of str
        One per sample.
    xyz : ndarray, shape (N, 3)
        The XYZ values, Y = 100 scale.
    columns, report, source : optional
        As :class:`SpectralSet`.
    """

    names: list
    xyz: np.ndarray
    columns: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    source: str = ""


# ----------------------------------------------------------------------------- reading


def read_spectra(path, grid: Grid = DEFAULT_GRID, extrapolation: str = "linear") -> SpectralSet:
    """Read reflectance spectra (CGATS or CSV) and align them to ``grid``; see the module docstring.

    The whole table is held (at most :data:`appear_cli.io.cgats.MAX_ROWS` rows): a training
    set is needed whole by the fit. :class:`SpectraStream` reads one of any length in blocks.

    Parameters
    ----------
    path : str or os.PathLike
        The CGATS or CSV table.
    grid : Grid, optional
        The working grid.
    extrapolation : str, optional
        One of :data:`EXTRAPOLATIONS` (seed 2.2.1: ``linear`` from the two end samples).

    Returns
    -------
    SpectralSet
        The aligned spectra.

    Raises
    ------
    AppearError
        An unknown extrapolation, a malformed table, a value that is not a finite or plausible
        number, or wavelengths that cannot be aligned to ``grid``.
    """
    if extrapolation not in EXTRAPOLATIONS:
        raise AppearError(f"unknown extrapolation {extrapolation!r}; use linear or constant")
    p = require_file(path)
    if is_cgats(p):
        names, wl, values, columns, lines, header_line, fmt = _spectra_from_cgats(p)
    else:
        names, wl, values, columns, lines, header_line, fmt = _spectra_from_csv(p)
    _check_finite_spectra(values, wl, lines, p)
    R, report = align_spectra(wl, values, grid, extrapolation, where=located(p, header_line))
    report = {"format": fmt, "samples": len(names), **report}
    return SpectralSet(names=names, reflectance=R, grid=grid, columns=columns, report=report, source=p.name)


def _check_finite_spectra(values, wl, lines, p) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise AppearError(f"not a finite number at {wl[c]:g} nm", where=located(p, lines[r]))


class TableSource:
    """A CGATS or CSV table (one row per sample) whose header is read and checked, rows streamed.

    The rows are read again from the file at each :meth:`rows` call. ``fields``: the field
    names (CGATS data format, CSV first row); ``header_line``: their line; ``fmt``:
    ``"cgats"`` or ``"csv"``.

    Parameters
    ----------
    path : str or os.PathLike
        The table.

    Raises
    ------
    AppearError
        A missing file or a malformed header.
    """

    def __init__(self, path):
        self.path = require_file(path)
        if is_cgats(self.path):
            self._cgats = open_cgats(self.path)
            self.fields = list(self._cgats.table.fields)
            self.header_line = self._cgats.table.format_line
            self.fmt = "cgats"
        else:
            self._cgats = None
            rows = _iter_csv_table(self.path)     # the delimiter as rows() will find it
            try:
                self.header_line, self.fields = next(rows)
            finally:
                rows.close()
            self.fmt = "csv"

    def rows(self):
        """Yield ``(line number, cells)`` of every data row.

        Every row has as many cells as there are fields (a ragged row is an error naming its
        line and column).

        Yields
        ------
        tuple
            ``(line number, cells)``, the cells a list of str.

        Raises
        ------
        AppearError
            A ragged row, or no data rows.
        """
        if self._cgats is not None:
            yield from self._cgats.rows()
            return
        n = len(self.fields)
        rows = _iter_csv_table(self.path)
        next(rows)                                   # the header
        any_row = False
        for line, row in rows:
            if len(row) != n:
                raise AppearError(f"ragged row: {len(row)} values for {n} columns",
                                  where=located(self.path, line, _ragged_column(row, self.fields)))
            any_row = True
            yield line, row
        if not any_row:
            raise AppearError("no data rows below the header", where=located(self.path, self.header_line))

    def chunks(self, size: int):
        """The rows in lists of at most ``size`` ``(line, cells)`` pairs.

        Parameters
        ----------
        size : int
            Rows per block (the last may be shorter).

        Yields
        ------
        list of tuple
            The block, as :meth:`rows` yields them.
        """
        block = []
        for item in self.rows():
            block.append(item)
            if len(block) >= size:
                yield block
                block = []
        if block:
            yield block


def _ragged_column(row, header) -> str:
    """The column a ragged row breaks at: the first missing one, or the first extra one (number)."""
    return header[len(row)] if len(row) < len(header) else str(len(header) + 1)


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


def _names_from_columns(columns: dict, n: int, offset: int = 0) -> list:
    for key in ("SAMPLE_NAME", "SAMPLE_ID"):
        for k in columns:
            if k.upper() == key:
                return list(columns[k])
    return [str(offset + i + 1) for i in range(n)]


def _iter_csv_table(p: Path, first_only: bool = False):
    """``(line, cells)`` of every row of a CSV / whitespace table (comments and blank lines
    skipped, cells stripped, trailing empty cells dropped), streamed line by line (lines
    over ``cgats.MAX_LINE_CHARS`` are refused); the delimiter is the commonest of ``,``
    ``;`` and tab in the first 20 lines (the first row only with ``first_only``)."""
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
    any_row = False
    if delim is None:
        for i, line in numbered:
            if line.strip() and not line.lstrip().startswith("#"):
                any_row = True
                yield i, line.split()
                if first_only:
                    break
    else:
        for i, row in iter_csv_rows(p, delim, lines=numbered):
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#"):
                while row and row[-1].strip() == "":
                    row = row[:-1]
                any_row = True
                yield i, [c.strip() for c in row]
                if first_only:
                    break
    if not any_row:
        raise AppearError("the file is empty", where=str(p))


def _read_csv_rows(p: Path, first_only: bool = False):
    """Rows of a CSV / whitespace table and their line numbers (:func:`_iter_csv_table`),
    held: at most ``cgats.MAX_ROWS`` data rows. With ``first_only`` only the first row
    (the header) is read."""
    rows, linenos = [], []
    for i, row in _iter_csv_table(p, first_only):
        if len(rows) > MAX_ROWS:
            raise AppearError(f"more than {MAX_ROWS} data rows", where=located(p, i))
        rows.append(row)
        linenos.append(i)
        if first_only:
            break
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
            raise AppearError(f"ragged row: {len(row)} values for {len(header)} columns",
                              where=located(path, line, _ragged_column(row, header)))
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
            raise AppearError(f"ragged row: {len(row)} values for {ncol} columns",
                              where=located(p, line, _ragged_column(row, header) if has_header
                                            else str(min(len(row), ncol) + 1)))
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

    Wavelengths must increase strictly and overlap the grid; otherwise the grid cannot be
    aligned and an error names ``where``. Percent is assumed when the largest value exceeds
    :data:`PERCENT_THRESHOLD`.

    Parameters
    ----------
    wl : array_like, shape (n,)
        The wavelengths of the samples, nm.
    values : array_like, shape (N, n)
        The spectra, fraction or percent.
    grid : Grid
        The working grid.
    extrapolation : str, optional
        As :func:`read_spectra`.
    where : str, optional
        ``file:line`` named in an error.

    Returns
    -------
    R : ndarray, shape (N, grid.n)
        The aligned reflectance in [0, 1] scale.
    report : dict
        What alignment did (see :meth:`Aligner.report`).

    Raises
    ------
    AppearError
        Wavelengths not finite or not increasing, no overlap with the grid, or implausible values.
    """
    wl = np.asarray(wl, dtype=float)
    values = np.asarray(values, dtype=float)
    _check_wavelengths_finite(wl, where)
    _check_plausible(values, where)
    aligner = Aligner(wl, grid, extrapolation, where)
    vmax = float(values.max()) if values.size else 0.0
    percent = vmax > PERCENT_THRESHOLD
    R, clipped = aligner.apply(values, percent)
    return R, aligner.report(percent, clipped, float(R.max()) if R.size else None)


def _check_wavelengths_finite(wl, where) -> None:
    if not np.isfinite(wl).all():
        raise AppearError(f"wavelength {wl[~np.isfinite(wl)][0]} is not a finite number", where=where)


def _check_plausible(values, where) -> None:
    big = np.abs(values) > MAX_REFLECTANCE
    if big.any():       # 1e308 would overflow the colorimetry into inf / NaN results
        raise AppearError(f"reflectance {values[big][0]:g} is not plausible (more than "
                          f"{MAX_REFLECTANCE:g} in size, even in percent)", where=where)


class Aligner:
    """The alignment of spectra sampled at ``wl`` onto ``grid``, checked once, applied to blocks.

    Seed 2.2.1: linear interpolation, ``linear`` or ``constant`` extrapolation clipped at 0.
    :func:`align_spectra` is one block, a :class:`SpectraStream` many (the same numbers row
    for row).

    Parameters
    ----------
    wl, grid, extrapolation, where
        As :func:`align_spectra`.

    Raises
    ------
    AppearError
        As :func:`align_spectra`.
    """

    def __init__(self, wl, grid: Grid, extrapolation: str = "linear", where: str | None = None):
        wl = np.asarray(wl, dtype=float)
        _check_wavelengths_finite(wl, where)
        if wl.size < 2 or np.any(np.diff(wl) <= 0):
            raise AppearError("the wavelengths must increase strictly (cannot align them to the grid)", where=where)
        target = grid.wavelengths
        lo, hi = wl[0], wl[-1]
        if hi < target[0] or lo > target[-1] or np.count_nonzero((target >= lo) & (target <= hi)) < 2:
            raise AppearError(f"the data cover {lo:g}-{hi:g} nm, which does not overlap the grid {grid} "
                              "in at least two points: the grid cannot be aligned", where=where)
        self.wl, self.grid, self.extrapolation, self.target = wl, grid, extrapolation, target
        steps = np.diff(wl)
        self.step = float(steps[0]) if np.allclose(steps, steps[0]) else None
        self.inside = (target >= lo) & (target <= hi)
        self.same = bool(np.all(np.min(np.abs(target[self.inside, None] - wl[None, :]), axis=1) < 1e-9))
        # np.interp per sample would loop; do it as one matrix product with interpolation weights
        self.Wt = _interp_matrix(wl, target[self.inside])
        self.below, self.above = target[target < lo], target[target > hi]

    def apply(self, values, percent: bool):
        """Align one block of spectra.

        Parameters
        ----------
        values : array_like, shape (N, len(wl))
            The spectra.
        percent : bool
            Divide by 100 first.

        Returns
        -------
        R : ndarray, shape (N, grid.n)
            The aligned reflectance.
        clipped : int
            How many extrapolated values were clipped at 0.
        """
        wl, target = self.wl, self.target
        lo, hi = wl[0], wl[-1]
        values = np.asarray(values, dtype=float)
        if percent:
            values = values / 100.0
        inside, below, above = self.inside, self.below, self.above
        R = np.empty((values.shape[0], target.size))
        R[:, inside] = values @ self.Wt.T
        if below.size:
            if self.extrapolation == "linear":
                slope = (values[:, 1] - values[:, 0]) / (wl[1] - wl[0])
                R[:, target < lo] = values[:, :1] + slope[:, None] * (below[None, :] - lo)
            else:
                R[:, target < lo] = values[:, :1]
        if above.size:
            if self.extrapolation == "linear":
                slope = (values[:, -1] - values[:, -2]) / (wl[-1] - wl[-2])
                R[:, target > hi] = values[:, -1:] + slope[:, None] * (above[None, :] - hi)
            else:
                R[:, target > hi] = values[:, -1:]
        outside = ~inside
        clipped = int(np.count_nonzero(R[:, outside] < 0))
        if outside.any():
            R[:, outside] = np.maximum(R[:, outside], 0.0)
        return R, clipped

    def report(self, percent: bool, clipped: int, rmax: float | None) -> dict:
        """What alignment did, as a JSON-ready dict.

        Parameters
        ----------
        percent : bool
            Whether the values were divided by 100.
        clipped : int
            Extrapolated values clipped at 0, over all blocks.
        rmax : float or None
            The largest aligned value, None for no rows.

        Returns
        -------
        dict
            Source range and step, grid, scale, interpolation, extrapolation and clipping.
        """
        below, above = self.below, self.above
        return {
            "source_range_nm": [_t(self.wl[0]), _t(self.wl[-1])],
            "source_step_nm": _t(self.step) if self.step is not None else "uneven",
            "grid": str(self.grid),
            "scale": "percent (divided by 100)" if percent else "fraction [0,1]",
            "interpolated": not self.same,
            "interpolation": "linear" if not self.same else "none (grid points measured)",
            "extrapolation": self.extrapolation if (below.size or above.size) else "none",
            "extrapolated_nm": [_t(x) for x in np.concatenate([below, above])],
            "extrapolated_values_clipped_at_0": clipped,
            "max_reflectance": round(rmax, 6) if rmax is not None else 0.0,
        }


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
    (Y = 1 scale assumed when every Y is at most 1.5); the choice is in ``report``. The
    whole table is held (at most :data:`appear_cli.io.cgats.MAX_ROWS` rows); see
    :class:`XyzStream` for one of any length.

    Parameters
    ----------
    path : str or os.PathLike
        The CGATS or CSV table.
    scale : str, optional
        ``"auto"``, ``"1"`` or ``"100"``.

    Returns
    -------
    XyzSet
        The XYZ values on the Y = 100 scale.

    Raises
    ------
    AppearError
        An unknown scale, missing XYZ fields, a value that is not a finite number, or more
        than :data:`~appear_cli.io.cgats.MAX_ROWS` rows.
    """
    stream = XyzStream(path, scale)
    if stream.n > MAX_ROWS:
        raise AppearError(f"more than {MAX_ROWS} data rows", where=str(stream.source.path))
    blocks = list(stream.chunks(stream.n))
    block = blocks[0]
    return XyzSet(names=block.names, xyz=block.xyz, columns=block.columns, report=stream.report,
                  source=stream.source.path.name)


#: Rows read, checked or converted at a time by the streamed readers.
CHUNK_ROWS = 65536


class XyzStream:
    """An XYZ table (CGATS or CSV, see :func:`read_xyz`) of any length in bounded memory.

    Made in one pass over the file: the header is checked first (the XYZ fields), then
    every row (numbers, finite values) while only counting them and taking the largest Y
    (the ``auto`` scale needs all of them). :meth:`chunks` then reads the rows again in
    blocks. ``n``: the number of rows; ``other``: the other fields, in file order.

    Parameters
    ----------
    path, scale
        As :func:`read_xyz`.

    Raises
    ------
    AppearError
        As :func:`read_xyz`.
    """

    def __init__(self, path, scale: str = "auto"):
        if scale not in ("auto", "1", "100"):
            raise AppearError(f"unknown XYZ scale {scale!r}; use auto, 1 or 100")
        self.source = src = TableSource(path)
        p = src.path
        self.idx = _find_xyz(src.fields, p, src.header_line)
        self.other = [src.fields[i] for i in range(len(src.fields)) if i not in set(self.idx)]
        self._other_idx = [i for i in range(len(src.fields)) if i not in set(self.idx)]
        up = [f.upper() for f in src.fields]
        self._name_idx = next((up.index(k) for k in ("SAMPLE_NAME", "SAMPLE_ID") if k in up), None)
        n, ymax, numbered = 0, -np.inf, True
        for block in src.chunks(CHUNK_ROWS):
            xyz = self._numbers(block)
            ymax = max(ymax, float(np.max(xyz[:, 1])))
            if self._name_idx is not None and numbered:
                numbered = all(row[self._name_idx] == str(n + k + 1) for k, (_, row) in enumerate(block))
            n += len(block)
        self.n = n
        # a CSV's names: SAMPLE_NAME / SAMPLE_ID, unless it only numbers the rows, then the
        # first other column
        self._first_other = (src.fmt == "csv" and bool(self._other_idx)
                             and (self._name_idx is None or numbered))
        used = scale
        if scale == "auto":
            used = "1" if ymax <= 1.5 else "100"
        self.factor = 100.0 if used == "1" else 1.0
        self.report = {"format": src.fmt, "samples": n, "xyz_scale_in_file": f"Y = {used}",
                       "xyz_scale_detected": scale == "auto"}

    def _numbers(self, block) -> np.ndarray:
        p, fields = self.source.path, self.source.fields
        out = np.empty((len(block), 3))
        for r, (line, row) in enumerate(block):
            for c, i in enumerate(self.idx):
                v = _num(row[i])
                if v is None:
                    raise AppearError(f"expected a number, found {row[i]!r}", where=located(p, line, fields[i]))
                out[r, c] = v
        bad = ~np.isfinite(out)
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise AppearError("XYZ value is not a finite number",
                              where=located(p, block[r][0], fields[self.idx[c]]))
        return out

    def chunks(self, size: int = CHUNK_ROWS):
        """:class:`XyzSet` blocks of at most ``size`` rows (Y = 100 scale), in file order.

        Parameters
        ----------
        size : int, optional
            Rows per block (the last may be shorter).

        Yields
        ------
        XyzSet
            The block.
        """
        done = 0
        fields = self.source.fields
        for block in self.source.chunks(size):
            xyz = self._numbers(block)
            if self.factor != 1.0:
                xyz = xyz * self.factor
            columns = {fields[i]: [row[i] for _, row in block] for i in self._other_idx}
            if self._first_other:
                names = list(columns[fields[self._other_idx[0]]])
            elif self._name_idx is not None:
                names = [row[self._name_idx] for _, row in block]
            else:
                names = [str(done + i + 1) for i in range(len(block))]
            done += len(block)
            yield XyzSet(names=names, xyz=xyz, columns=columns, report=self.report,
                         source=self.source.path.name)


class SpectraStream:
    """A reflectance table of any length in bounded memory, aligned to ``grid`` block by block.

    CGATS, or CSV with one row per sample; the same numbers as :func:`read_spectra`.

    :meth:`scan` checks every row (numbers, finite, plausible) while counting them and
    taking the largest value (percent or fraction is decided over the whole table);
    :meth:`chunks` then reads the rows again in blocks. A CSV with one column per sample
    (samples are columns: it cannot be read by rows) is read whole. ``report`` is
    :func:`read_spectra`'s once :meth:`chunks` has run to the end.

    Parameters
    ----------
    path, grid, extrapolation
        As :func:`read_spectra`.

    Raises
    ------
    AppearError
        An unknown extrapolation, no spectral fields, or a header that cannot be aligned.
    """

    def __init__(self, path, grid: Grid = DEFAULT_GRID, extrapolation: str = "linear"):
        if extrapolation not in EXTRAPOLATIONS:
            raise AppearError(f"unknown extrapolation {extrapolation!r}; use linear or constant")
        self.grid, self.extrapolation = grid, extrapolation
        self.source = src = TableSource(path)
        p = src.path
        self.whole = None
        if src.fmt == "cgats":
            spec = [(i, w) for i, w in ((i, spectral_wavelength(f)) for i, f in enumerate(src.fields))
                    if w is not None]
            if not spec:
                raise AppearError("no spectral fields (SPECTRAL_NM_380, SPECTRAL_NM380 or nm380) in the "
                                  "data format", where=located(p, src.header_line))
            self.cols = [i for i, _ in spec]
            wl = [w for _, w in spec]
            self.fmt = "cgats"
        else:
            hw = [_header_wavelength(c) for c in src.fields]
            self.cols = [i for i, w in enumerate(hw) if w is not None]
            if len(self.cols) < 2 or all(_num(c) is not None for c in src.fields):
                self.whole = read_spectra(p, grid, extrapolation)    # one column per sample
                self.n, self.report = len(self.whole), self.whole.report
                return
            wl = [hw[i] for i in self.cols]
            self.fmt = "csv-rows"
        self.wl = np.array(wl, dtype=float)
        self.other = [i for i in range(len(src.fields)) if i not in set(self.cols)]
        self.where = located(p, src.header_line)
        self.aligner = Aligner(self.wl, grid, extrapolation, self.where)   # the header's checks
        self.n = None
        self.report = None

    def scan(self) -> "SpectraStream":
        """Check every row once (the first pass); returns self."""
        if self.whole is not None or self.n is not None:
            return self
        n, vmax, big = 0, -np.inf, None
        for block in self.source.chunks(CHUNK_ROWS):
            values = self._numbers(block)
            if big is None and (np.abs(values) > MAX_REFLECTANCE).any():
                big = values
            vmax = max(vmax, float(values.max()))
            n += len(block)
        if big is not None:
            _check_plausible(big, self.where)
        self.n = n
        self.percent = vmax > PERCENT_THRESHOLD
        return self

    def _numbers(self, block) -> np.ndarray:
        p, fields = self.source.path, self.source.fields
        values = np.empty((len(block), len(self.cols)))
        for r, (line, row) in enumerate(block):
            for c, i in enumerate(self.cols):
                v = _num(row[i])
                if v is None:
                    raise AppearError(f"expected a number, found {row[i]!r}", where=located(p, line, fields[i]))
                values[r, c] = v
        _check_finite_spectra(values, self.wl, [line for line, _ in block], p)
        return values

    def chunks(self, size: int = CHUNK_ROWS):
        """:class:`SpectralSet` blocks of at most ``size`` samples, in file order.

        Parameters
        ----------
        size : int, optional
            Samples per block (the last may be shorter).

        Yields
        ------
        SpectralSet
            The aligned block.
        """
        if self.whole is not None:
            w = self.whole
            for i in range(0, len(w), size):
                yield w.subset(np.arange(i, min(i + size, len(w))))
            return
        self.scan()
        fields = self.source.fields
        done, clipped, rmax = 0, 0, None
        for block in self.source.chunks(size):
            R, c = self.aligner.apply(self._numbers(block), self.percent)
            clipped += c
            if R.size:
                rmax = float(R.max()) if rmax is None else max(rmax, float(R.max()))
            columns = {fields[i]: [row[i] for _, row in block] for i in self.other}
            if self.fmt == "cgats":
                names = _names_from_columns(columns, len(block), done)
            else:
                names = (list(columns[fields[self.other[0]]]) if self.other
                         else [str(done + i + 1) for i in range(len(block))])
            done += len(block)
            yield SpectralSet(names=names, reflectance=R, grid=self.grid, columns=columns,
                              source=self.source.path.name)
        self.report = {"format": self.fmt, "samples": done,
                       **self.aligner.report(self.percent, clipped, rmax)}


def has_xyz_fields(path) -> bool:
    """True when the table (CGATS or CSV) names ``XYZ_X, XYZ_Y, XYZ_Z`` (or ``X, Y, Z``) fields.

    Parameters
    ----------
    path : str or os.PathLike
        The table (a missing file has none).

    Returns
    -------
    bool
        Whether the three fields are named.
    """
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
