"""CGATS.17 / ISO 28178 text tables: reader and writer.

A CGATS file holds keyword lines (``KEYWORD value``), a ``BEGIN_DATA_FORMAT`` ...
``END_DATA_FORMAT`` block naming the fields, and a ``BEGIN_DATA`` ... ``END_DATA`` block
with one row per sample. Tokens are separated by tabs or spaces (runs count as one);
double-quoted strings may contain separators (``""`` inside a string is a quote).
``#`` starts a comment outside strings. Trailing separators (common in exported files)
are ignored.

Spectral fields come in three dialects, all accepted: ``SPECTRAL_NM_380`` (CGATS.17),
``SPECTRAL_NM380`` (i1Profiler, APTEC) and ``nm380``. Only the first table of a file is
read. Every error names the file and line.
"""

from __future__ import annotations

import contextlib
import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

from appear_cli.errors import AppearError, located
from appear_cli.fileio import require_file

#: Upper bound on the number of data rows accepted (a cap before building arrays).
MAX_ROWS = 5_000_000
#: Longest line of a text table read (characters); a longer one (a 50 MB field) is refused
#: naming its line, without being read whole.
MAX_LINE_CHARS = 1 << 20


def iter_lines(path, encoding: str = "utf-8-sig", errors: str = "replace"):
    """Yield ``(line number, line without its end)`` of a text table, streaming.

    Lines longer than :data:`MAX_LINE_CHARS` are refused (AppearError ``file:line``) after
    reading at most that many characters of them. Lines end at ``\\n``, ``\\r\\n`` or ``\\r``.

    Parameters
    ----------
    path : str or os.PathLike
        The text file.
    encoding : str, optional
        Its encoding (the default drops a UTF-8 byte-order mark).
    errors : str, optional
        How undecodable bytes are handled, as :func:`open` takes it.

    Yields
    ------
    tuple of (int, str)
        The 1-based line number and the line.

    Raises
    ------
    AppearError
        A line over :data:`MAX_LINE_CHARS`, or text that cannot be decoded (``errors="strict"``).
    """
    with open(path, "r", encoding=encoding, errors=errors, newline=None) as fh:
        lineno = 0
        while True:
            try:
                line = fh.readline(MAX_LINE_CHARS + 1)
            except UnicodeDecodeError:
                raise AppearError("not UTF-8 text", where=located(path, lineno + 1)) from None
            if not line:
                return
            lineno += 1
            if len(line) > MAX_LINE_CHARS and not line.endswith("\n"):
                raise AppearError(f"a line longer than {MAX_LINE_CHARS:,} characters",
                                  where=located(path, lineno))
            yield lineno, line.rstrip("\r\n")

_SPECTRAL_RE = re.compile(r"^(?:SPECTRAL_NM_?|NM_?|SPECTRAL_)(\d+(?:\.\d+)?)$", re.IGNORECASE)


@dataclass
class CgatsTable:
    """One parsed CGATS table.

    Parameters
    ----------
    path : str
        The file it was read from (named in errors).
    signature : str
        The first line's file identifier, e.g. ``"CGATS.17"`` (empty without one).
    keywords : list of tuple of (str, str)
        Header ``(name, value)`` pairs in file order (values unquoted).
    fields : list of str
        The data format's field names.
    rows : list of list of str
        The data rows as strings, one list per sample.
    row_lines : list of int
        The 1-based line number of each row.
    format_line : int
        The line of the field names.
    data_line : int
        The line of ``BEGIN_DATA``.
    """

    path: str
    signature: str
    keywords: list = field(default_factory=list)
    fields: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    row_lines: list = field(default_factory=list)
    format_line: int = 0
    data_line: int = 0

    def keyword(self, name: str, default=None):
        """Value of the first keyword line ``name`` (case-insensitive), else ``default``.

        Parameters
        ----------
        name : str
            The keyword.
        default : optional
            Returned when no line has that keyword.

        Returns
        -------
        str or object
            The unquoted value, or ``default``.
        """
        for key, value in self.keywords:
            if key.upper() == name.upper():
                return value
        return default

    def index(self, name: str) -> int | None:
        """Column index of field ``name`` (case-insensitive) or ``None``.

        Parameters
        ----------
        name : str
            The field name.

        Returns
        -------
        int or None
            The 0-based column, None when the data format has no such field.
        """
        up = name.upper()
        for i, f in enumerate(self.fields):
            if f.upper() == up:
                return i
        return None

    def column(self, name: str) -> list[str]:
        """The values of field ``name`` of every row, as strings.

        Parameters
        ----------
        name : str
            The field name (case-insensitive).

        Returns
        -------
        list of str
            One value per row, in file order.

        Raises
        ------
        AppearError
            The data format has no such field (naming its line).
        """
        i = self.index(name)
        if i is None:
            raise AppearError(f"field {name} is missing from the data format", where=located(self.path, self.format_line))
        return [row[i] for row in self.rows]

    def spectral_fields(self) -> list[tuple[int, float]]:
        """``(column index, wavelength nm)`` of every spectral field, in file order."""
        return [(i, wl) for i, wl in ((i, spectral_wavelength(f)) for i, f in enumerate(self.fields)) if wl is not None]

    def numbers(self, columns: list[int]):
        """The given columns of every row as a float array ``(rows, len(columns))``.

        Text in a number column is an error naming the line and the field.

        Parameters
        ----------
        columns : list of int
            0-based column indices, e.g. from :meth:`index` or :meth:`spectral_fields`.

        Returns
        -------
        ndarray, shape (rows, len(columns))
            The values as float.

        Raises
        ------
        AppearError
            A value that is not a number.
        """
        import numpy as np

        out = np.empty((len(self.rows), len(columns)), dtype=float)
        for r, (row, line) in enumerate(zip(self.rows, self.row_lines)):
            for c, i in enumerate(columns):
                try:
                    out[r, c] = float(row[i])
                except ValueError:
                    raise AppearError(f"expected a number, found {row[i]!r}",
                                      where=located(self.path, line, self.fields[i])) from None
        return out


def spectral_wavelength(name: str) -> float | None:
    """The wavelength of a spectral field name (``SPECTRAL_NM_380``, ``SPECTRAL_NM380``, ``nm380``).

    Parameters
    ----------
    name : str
        A field name.

    Returns
    -------
    int, float or None
        The wavelength in nm (an int when whole), None for a field that is not spectral.
    """
    m = _SPECTRAL_RE.match(name.strip())
    if not m:
        return None
    wl = float(m.group(1))
    return int(wl) if wl.is_integer() else wl


def iter_csv_rows(path, delimiter: str = ",", encoding: str = "utf-8-sig",
                  errors: str = "replace", lines=None):
    """Yield ``(line number, row)`` of a CSV file streamed by :func:`iter_lines`.

    A row :mod:`csv` cannot read (a field over its 131,072 character limit) is an AppearError
    naming the file and line.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file (named in errors; read only when ``lines`` is None).
    delimiter : str, optional
        The field separator.
    encoding, errors : str, optional
        As :func:`iter_lines`.
    lines : iterable of tuple of (int, str), optional
        ``(number, text)`` pairs to read instead of the file.

    Yields
    ------
    tuple of (int, list of str)
        The line number at the end of the row and its fields.

    Raises
    ------
    AppearError
        A row csv cannot read, or a line :func:`iter_lines` refuses.
    """
    current = [0]
    source = iter_lines(path, encoding, errors) if lines is None else lines

    def text():
        for number, line in source:
            current[0] = number
            yield line

    reader = csv.reader(text(), delimiter=delimiter)
    try:
        for row in reader:
            yield current[0], row
    except csv.Error as exc:
        raise AppearError(f"not a readable CSV row ({exc})", where=located(path, current[0])) from None


def tokenise(line: str, where: str) -> list[str]:
    """Split a CGATS line into tokens: whitespace separated, double-quoted strings kept whole.

    Parameters
    ----------
    line : str
        One line of the file (``#`` outside a string starts a comment).
    where : str
        ``file:line``, named in an error.

    Returns
    -------
    list of str
        The tokens, strings unquoted (``""`` inside one is a quote).

    Raises
    ------
    AppearError
        An unterminated quoted string.
    """
    tokens: list[str] = []
    i, n = 0, len(line)
    while i < n:
        ch = line[i]
        if ch in " \t\r\n\f\v":
            i += 1
            continue
        if ch == "#":
            break
        if ch == '"':
            j = i + 1
            buf = []
            while True:
                if j >= n:
                    raise AppearError("unterminated quoted string", where=where)
                if line[j] == '"':
                    if j + 1 < n and line[j + 1] == '"':
                        buf.append('"')
                        j += 2
                        continue
                    break
                buf.append(line[j])
                j += 1
            tokens.append("".join(buf))
            i = j + 1
            continue
        j = i
        while j < n and line[j] not in " \t\r\n\f\v":
            j += 1
        tokens.append(line[i:j])
        i = j
    return tokens


def is_cgats(path: str | Path) -> bool:
    """True when the file looks like CGATS (it has a ``BEGIN_DATA_FORMAT`` line).

    Parameters
    ----------
    path : str or Path
        The file; only its first 64 KiB are read (an unreadable file is not CGATS).

    Returns
    -------
    bool
        Whether ``BEGIN_DATA_FORMAT`` occurs there.
    """
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as fh:
            head = fh.read(65536)
    except (OSError, ValueError):
        return False
    return "BEGIN_DATA_FORMAT" in head.upper()


def read_cgats(path: str | Path, header_only: bool = False) -> CgatsTable:
    """Parse the first table of a CGATS file; errors name the file and line.

    Checks: the data format and data blocks exist and are closed, every row has as many
    values as there are fields, ``NUMBER_OF_FIELDS`` and ``NUMBER_OF_SETS`` agree with
    what was read. The file is read line by line; with ``header_only`` reading stops at
    ``END_DATA_FORMAT`` (keywords and fields, no rows): a 200 MB table's fields are known
    after its first lines. The rows are held in memory (at most :data:`MAX_ROWS`); to
    process a table of any length in bounded memory use :func:`open_cgats`.

    Parameters
    ----------
    path : str or Path
        The CGATS file.
    header_only : bool, optional
        Stop at ``END_DATA_FORMAT``.

    Returns
    -------
    CgatsTable
        The table.

    Raises
    ------
    AppearError
        A missing or unclosed block, ragged rows, duplicate fields, counts that disagree with
        ``NUMBER_OF_FIELDS`` / ``NUMBER_OF_SETS``, an empty data block or more than
        :data:`MAX_ROWS` rows (naming the file and line).
    """
    p = require_file(path)
    table = CgatsTable(path=str(p), signature="")
    for lineno, toks in _scan(p, table, header_only):
        if lineno is None:
            continue
        if len(table.rows) >= MAX_ROWS:
            raise AppearError(f"more than {MAX_ROWS} data rows", where=located(p, lineno))
        table.rows.append(toks)
        table.row_lines.append(lineno)
    return table


class CgatsStream:
    """A CGATS table whose header is read and checked (:func:`open_cgats`), its rows streamed.

    The rows are read again from the file each time :meth:`rows` is iterated: memory does
    not grow with the table's length.

    Parameters
    ----------
    path : Path
        The CGATS file.
    table : CgatsTable
        The header (``keywords``, ``fields``, ``format_line``; no rows).
    data_line : int
        The line of ``BEGIN_DATA``.
    """

    def __init__(self, path: Path, table: CgatsTable, data_line: int):
        self.path, self.table, self.data_line = path, table, data_line

    def rows(self):
        """Yield ``(line number, tokens)`` of every data row, in file order.

        The checks that need the whole block (``END_DATA``, ``NUMBER_OF_SETS``, not empty)
        are made when the last row has been read.

        Yields
        ------
        tuple of (int, list of str)
            The line number and the row's tokens.

        Raises
        ------
        AppearError
            As :func:`read_cgats`.
        """
        fresh = CgatsTable(path=str(self.path), signature="")
        for lineno, toks in _scan(self.path, fresh, False):
            if lineno is not None:
                yield lineno, toks


def open_cgats(path: str | Path) -> CgatsStream:
    """Read and check the header of a CGATS table (up to ``BEGIN_DATA``), not its rows.

    Checks: data format present and closed, no duplicate fields, ``NUMBER_OF_FIELDS`` as
    listed. Rows follow from :meth:`CgatsStream.rows`, streamed.

    Parameters
    ----------
    path : str or Path
        The CGATS file.

    Returns
    -------
    CgatsStream
        The checked header and the row source.

    Raises
    ------
    AppearError
        A fault of the header (naming the file and line).
    """
    p = require_file(path)
    table = CgatsTable(path=str(p), signature="")
    scan = _scan(p, table, False)
    try:
        for lineno, _ in scan:
            if lineno is None:           # BEGIN_DATA: the header is complete and checked
                return CgatsStream(p, table, table.data_line)
            break
    finally:
        scan.close()
    raise AssertionError("unreachable: _scan stops at BEGIN_DATA")   # pragma: no cover


def _check_header(p, table, n_fields_decl, n_fields_line) -> None:
    dup = sorted({f for f in table.fields if [g.upper() for g in table.fields].count(f.upper()) > 1})
    if dup:
        raise AppearError(f"duplicate fields {', '.join(dup)}", where=located(p, table.format_line))
    if n_fields_decl is not None and n_fields_decl != len(table.fields):
        raise AppearError(f"NUMBER_OF_FIELDS says {n_fields_decl}, the data format lists {len(table.fields)}",
                          where=located(p, n_fields_line))


def _scan(p: Path, table: CgatsTable, header_only: bool):
    """Parse ``p`` line by line into ``table``'s header; yield ``(None, None)`` once at
    ``BEGIN_DATA`` (the header checked), then ``(line number, tokens)`` per data row;
    the whole-table checks are made at the end. Nothing is kept per row."""
    state = "header"
    n_fields_decl = n_sets_decl = None
    n_fields_line = n_sets_line = None
    format_start = None
    data_start = None
    n_rows = 0
    n_fields = 0
    for lineno, raw in iter_lines(p):
        where = located(p, lineno)
        toks = tokenise(raw, where)
        if not toks:
            continue
        head = toks[0].upper()
        if state == "data":
            if head == "END_DATA":
                state = "done"
                break
            if len(toks) != n_fields:
                column = (table.fields[len(toks)] if len(toks) < n_fields else str(n_fields + 1))
                raise AppearError(
                    f"ragged row: {len(toks)} values for {n_fields} fields",
                    where=located(p, lineno, column))
            n_rows += 1
            yield lineno, toks
        elif state == "header":
            if not table.signature and not table.keywords and len(toks) == 1 and head not in (
                    "BEGIN_DATA_FORMAT", "BEGIN_DATA"):
                table.signature = toks[0]
                continue
            if head == "BEGIN_DATA_FORMAT":
                state, format_start = "format", lineno
                continue
            if head == "BEGIN_DATA":
                if not table.fields:
                    raise AppearError("BEGIN_DATA before any BEGIN_DATA_FORMAT block", where=where)
                state, data_start = "data", lineno
                table.data_line = lineno
                _check_header(p, table, n_fields_decl, n_fields_line)
                n_fields = len(table.fields)
                yield None, None
                continue
            value = " ".join(toks[1:])
            if head == "NUMBER_OF_FIELDS":
                n_fields_decl, n_fields_line = _int(toks, where), lineno
            elif head == "NUMBER_OF_SETS":
                n_sets_decl, n_sets_line = _int(toks, where), lineno
            table.keywords.append((toks[0], value))
        elif state == "format":
            if head == "END_DATA_FORMAT":
                state = "header"
                if not table.fields:
                    raise AppearError("empty data format", where=where)
                if header_only:
                    return
                continue
            if head in ("BEGIN_DATA", "BEGIN_DATA_FORMAT"):
                raise AppearError("END_DATA_FORMAT missing before this line", where=where)
            if not table.fields:
                table.format_line = lineno
            table.fields.extend(toks)
    if format_start is None:
        raise AppearError("no BEGIN_DATA_FORMAT block: not a CGATS table", where=str(p))
    if state == "format":
        raise AppearError("END_DATA_FORMAT missing", where=located(p, format_start))
    if data_start is None:
        raise AppearError("no BEGIN_DATA block", where=str(p))
    if state == "data":
        raise AppearError("END_DATA missing", where=located(p, data_start))
    if n_sets_decl is not None and n_sets_decl != n_rows:
        raise AppearError(f"NUMBER_OF_SETS says {n_sets_decl}, the data block has {n_rows} rows",
                          where=located(p, n_sets_line))
    if not n_rows:
        raise AppearError("the data block is empty", where=located(p, data_start))


def _int(toks, where) -> int:
    try:
        value = int(toks[1])
    except (IndexError, ValueError):
        raise AppearError(f"{toks[0]} needs a whole number", where=where) from None
    if value < 0:
        raise AppearError(f"{toks[0]} must not be negative", where=where)
    return value


def quote_value(value: str) -> str:
    """A CGATS value as written, quoted when it must be.

    Double-quoted (its quotes doubled) when empty or holding a space, tab, quote or ``#``.

    Parameters
    ----------
    value : str
        The value.

    Returns
    -------
    str
    """
    s = str(value)
    if s == "" or any(c in s for c in ' \t"#'):
        return '"' + s.replace('"', '""') + '"'
    return s


def format_number(x: float, digits: int = 6) -> str:
    """A deterministic, compact decimal for CGATS data (``digits`` after the point, trailing zeros kept).

    Parameters
    ----------
    x : float
        The value (``-0.0`` is written ``0``).
    digits : int, optional
        Digits after the decimal point.

    Returns
    -------
    str
        The fixed-point text.
    """
    v = float(x)
    if v == 0.0:
        v = 0.0  # no "-0"
    return f"{v:.{digits}f}"


def format_rows(values, digits: int, sep: str) -> list[str]:
    """Each row of ``values (N, k)`` as :func:`format_number` strings joined by ``sep``.

    The same text, formatted a row at a time (``v + 0.0`` turns ``-0.0`` into ``0.0`` as
    :func:`format_number` does).

    Parameters
    ----------
    values : array_like, shape (N, k)
        The numbers.
    digits : int
        As :func:`format_number`.
    sep : str
        The separator between the values of a row.

    Returns
    -------
    list of str
        N lines, without line ends.
    """
    import numpy as np

    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or not values.shape[1]:
        return [sep.join(format_number(v, digits) for v in row) for row in values]
    fmt = sep.join([f"%.{digits}f"] * values.shape[1])
    return [fmt % tuple(row) for row in (values + 0.0).tolist()]


def cgats_text(fields: list[str], rows: list[list[str]], keywords: list[tuple[str, str]] = (),
               signature: str = "CGATS.17") -> str:
    """The text of a CGATS.17 table (tab separated, ``\\n`` line ends, deterministic).

    Parameters
    ----------
    fields : list of str
        The data format's field names.
    rows : list of list of str
        The data rows, each of ``len(fields)`` values (numbers as text are written bare,
        other text quoted when needed).
    keywords : list of tuple of (str, str), optional
        Header ``(name, value)`` lines, written in order before ``NUMBER_OF_FIELDS``.
    signature : str, optional
        The first line.

    Returns
    -------
    str
        The whole table.

    Raises
    ------
    ValueError
        A row whose length differs from the fields'.
    """
    return (cgats_head(fields, len(rows), keywords, signature)
            + "".join(cgats_row(row, len(fields)) for row in rows) + CGATS_TAIL)


def cgats_head(fields: list[str], n_rows: int, keywords: list[tuple[str, str]] = (),
               signature: str = "CGATS.17") -> str:
    """The lines of a CGATS.17 table up to ``BEGIN_DATA``.

    :func:`cgats_text` is this, :func:`cgats_row` per row and :data:`CGATS_TAIL`, so a
    table written row block by row block (:class:`CgatsWriter`) has the same bytes.

    Parameters
    ----------
    fields : list of str
        As :func:`cgats_text`.
    n_rows : int
        The number of data rows (``NUMBER_OF_SETS``).
    keywords, signature : optional
        As :func:`cgats_text`.

    Returns
    -------
    str
        The head, ending with ``BEGIN_DATA`` and a line end.
    """
    out = [signature, ""]
    for key, value in keywords:
        out.append(f"{key}\t{quote_value(value)}")
    out.append(f"NUMBER_OF_FIELDS\t{len(fields)}")
    out.append("BEGIN_DATA_FORMAT")
    out.append("\t".join(fields))
    out.append("END_DATA_FORMAT")
    out.append(f"NUMBER_OF_SETS\t{n_rows}")
    out.append("BEGIN_DATA")
    return "\n".join(out) + "\n"


def cgats_row(row, n_fields: int) -> str:
    """One data line of a CGATS.17 table (tab separated, text quoted, ``\\n`` ended).

    Parameters
    ----------
    row : sequence of str
        The values.
    n_fields : int
        The number of fields the row must have.

    Returns
    -------
    str
        The line.

    Raises
    ------
    ValueError
        ``len(row) != n_fields``.
    """
    if len(row) != n_fields:
        raise ValueError("row length does not match the fields")
    return "\t".join(quote_value(v) if not is_plain_number(v) else v for v in row) + "\n"


#: The last line of a CGATS.17 table.
CGATS_TAIL = "END_DATA\n"


class CgatsWriter:
    """The rows sink of :func:`cgats_writer`.

    :meth:`write` appends data rows, :meth:`write_lines` data lines already formatted.
    ``written`` counts the rows appended.

    Parameters
    ----------
    fh : file object
        The open text file, positioned after the head.
    n_fields : int
        The number of fields of every row.
    """

    def __init__(self, fh, n_fields: int):
        self._fh, self._n, self.written = fh, n_fields, 0

    def write(self, rows) -> None:
        """Append data rows (lists of strings).

        Parameters
        ----------
        rows : sequence of sequence of str
            The rows, each as :func:`cgats_row` takes it.

        Raises
        ------
        ValueError
            A row of the wrong length.
        """
        self._fh.write("".join(cgats_row(row, self._n) for row in rows))
        self.written += len(rows)

    def write_lines(self, lines) -> None:
        """Append data lines already formatted (the caller's :func:`cgats_row` equivalent).

        Parameters
        ----------
        lines : sequence of str
            One line per row, without ``\\n`` (e.g. from :func:`format_rows`).
        """
        self._fh.write("".join(line + "\n" for line in lines))
        self.written += len(lines)


@contextlib.contextmanager
def cgats_writer(path, fields, n_rows: int, keywords=(), inputs=(), signature: str = "CGATS.17"):
    """Write a CGATS.17 table of ``n_rows`` rows block by block: yields a :class:`CgatsWriter`.

    Through :func:`appear_cli.fileio.atomic_output`, the file appears, whole, only when every
    row was written and the block ended without an exception; its bytes are those of
    :func:`cgats_text` for the same rows.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    fields : sequence of str
        As :func:`cgats_text`.
    n_rows : int
        As :func:`cgats_head`.
    keywords : optional
        As :func:`cgats_text`.
    inputs : tuple, optional
        Input paths the output must not overwrite.
    signature : str, optional
        As :func:`cgats_text`.

    Yields
    ------
    CgatsWriter
        The rows sink.

    Raises
    ------
    ValueError
        A number of rows written other than ``n_rows`` (nothing is left behind).
    """
    from appear_cli.fileio import atomic_output

    fields = list(fields)
    with atomic_output(path, inputs) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(cgats_head(fields, n_rows, list(keywords), signature))
        sink = CgatsWriter(fh, len(fields))
        yield sink
        if sink.written != n_rows:
            raise ValueError(f"{sink.written} rows written, NUMBER_OF_SETS says {n_rows}")
        fh.write(CGATS_TAIL)


def is_plain_number(v: str) -> bool:
    """Whether a text reads as a number (``float(v)`` succeeds).

    Parameters
    ----------
    v : str
        The text.

    Returns
    -------
    bool
    """
    try:
        float(v)
        return True
    except ValueError:
        return False


def write_cgats(path, fields, rows, keywords=(), inputs=()) -> None:
    """Write a CGATS.17 table atomically (see :func:`cgats_text`).

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    fields, rows, keywords : optional
        As :func:`cgats_text`.
    inputs : tuple, optional
        Input paths the output must not overwrite.
    """
    from appear_cli.fileio import write_text

    write_text(path, cgats_text(list(fields), [list(r) for r in rows], list(keywords)), inputs=inputs)
