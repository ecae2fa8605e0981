"""Colour data files, one colour per line: the ICC reference's text format and CSV.

The reference format (read by the reference's ``iccApplyNamedCmm``) is::

    'RGB '          ; Data Format
    icEncodeFloat   ; Encoding

    0.5 0.25 1.0
    ...

The first line names the colour space signature in quotes (``'XYZ '``, ``'nc0006'``,
``'nmcl'`` for named colours), the second the value encoding (``icEncodeValue``,
``icEncodeFloat``, ``icEncodeUnitFloat``, ``icEncodePercent``, ``icEncode8Bit``,
``icEncode16Bit``, ``icEncode16BitV2``; case does not matter). Then one colour per line,
``;`` starts a comment. Named colours are written ``{ "Name" } tint`` (tint 1 when absent).
Unlike the reference, which skips a line it cannot read, a malformed line is an error that
names the file and the line.

CSV: numbers separated by commas, one colour per line; an optional first line of channel
names; lines starting with ``#`` are comments. CSV carries no colour space.
"""

from __future__ import annotations

import contextlib
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError, located
from appear_cli.fileio import require_file, write_text

ENCODINGS = ("icEncodeValue", "icEncodePercent", "icEncodeUnitFloat", "icEncodeFloat",
             "icEncode8Bit", "icEncode16Bit", "icEncode16BitV2")
_ENCODING_BY_LOWER = {e.lower(): e for e in ENCODINGS}

#: Named colour data space.
NAMED = "nmcl"

_FIXED_SPACES = {
    "XYZ ": 3, "Lab ": 3, "Luv ": 3, "YCbr": 3, "Yxy ": 3, "RGB ": 3, "GRAY": 1, "HSV ": 3,
    "HLS ": 3, "CMYK": 4, "CMY ": 3,
}
#: Prefixes of the iccMAX colour spaces whose channel count is the 4 hex digits that follow
#: (n-channel device, multiplex, reflectance / transmission / emission / bi-spectral /
#: sparse-matrix spectral PCS).
_HEX_PREFIXES = ("nc", "mc", "rs", "ts", "es", "bs", "sm")

#: Largest number of channels a colour-space signature may announce.
MAX_CHANNELS = 65535


def space_channels(space: str) -> int:
    """Number of channels of a colour-space signature ('RGB ' -> 3, 'nc0006' -> 6, '6CLR' -> 6).

    Parameters
    ----------
    space : str
        The colour-space signature (four characters, or six for the iccMAX ``nc``, ``mc``,
        ``rs``, ``ts``, ``es``, ``bs``, ``sm`` spaces).

    Returns
    -------
    int
        The channel count; named data (``'nmcl'``) has none (0).

    Raises
    ------
    ValueError
        An unknown signature.
    """
    if space == NAMED:
        return 0
    if space in _FIXED_SPACES:
        return _FIXED_SPACES[space]
    if len(space) == 4 and space.endswith("CLR") and space[0] in "23456789ABCDEF":
        return int(space[0], 16)
    if len(space) == 6 and space[:2] in _HEX_PREFIXES:
        try:
            n = int(space[2:], 16)
        except ValueError:
            raise ValueError(f"unknown colour space {space!r}") from None
        return n
    raise ValueError(f"unknown colour space {space!r}")


@dataclass
class ColourData:
    """Colours read from a data file.

    Parameters
    ----------
    values : ndarray, shape (N, n)
        float64 as written in the file (encoding not applied).
    space : str or None
        Colour space signature, None for CSV.
    encoding : str or None
        One of :data:`ENCODINGS`, None for CSV.
    names : list of str or None
        Colour names for named data, else None.
    channels : list of str or None
        Channel names (CSV header) or None.
    lines : list of int
        Source line of each colour.
    path : str or None
        The file read.
    """

    values: np.ndarray
    space: str | None = None
    encoding: str | None = None
    names: list[str] | None = None
    channels: list[str] | None = None
    lines: list[int] = field(default_factory=list)
    path: str | None = None


def _strip_comment(text: str) -> str:
    i = text.find(";")
    return text if i < 0 else text[:i]


_NAME_RE = re.compile(r'^\{ "(?P<name>[^"]+)" \}(?P<rest>.*)$')


#: Colours read, run and written at a time by :class:`ColourDataStream` users.
CHUNK_ROWS = 65536
#: Most colours a whole read (:func:`read_colour_data`) holds; :class:`ColourDataStream`
#: reads a file of any length.
MAX_ROWS = 5_000_000


def _reference_rows(path: Path, info: dict):
    """``(line, values, name)`` of each colour of a reference-format file, streamed line by
    line; ``info`` gets ``space``, ``encoding`` and ``n`` before the first colour."""
    from appear_cli.io.cgats import iter_lines

    lines = iter_lines(path, encoding="utf-8-sig", errors="strict")
    head = []
    for item in lines:
        head.append(item)
        if len(head) == 2:
            break
    if len(head) < 2:
        raise AppearError("expected a colour space line and an encoding line", where=str(path))
    m = re.match(r"""^\s*(['"])([^'"]{1,6})\1""", head[0][1])  # the reference writes "..."
    if not m:
        raise AppearError("first line must give the colour space in quotes, e.g. 'RGB '",
                          where=located(path, 1))
    space = m.group(2)
    if len(space) < 4:
        space = space.ljust(4)
    try:
        n = space_channels(space)
    except ValueError as exc:
        raise AppearError(str(exc), where=located(path, 1)) from None
    tokens = _strip_comment(head[1][1]).split()
    encoding = _ENCODING_BY_LOWER.get(tokens[0].lower()) if tokens else None
    if encoding is None:
        raise AppearError(f"unknown encoding {tokens[0] if tokens else ''!r}; one of "
                          + ", ".join(ENCODINGS), where=located(path, 2))
    info.update(space=space, encoding=encoding, n=1 if space == NAMED else n, channels=None)
    for number, raw in lines:
        if space == NAMED:
            line = raw.strip()
            if not line or line.startswith(";"):
                continue
            nm = _NAME_RE.match(line)
            if not nm:
                raise AppearError('expected { "name" } [tint]', where=located(path, number))
            rest = _strip_comment(nm.group("rest")).split()
            try:
                tint = float(rest[0]) if rest else 1.0
            except ValueError:
                raise AppearError(f"bad tint {rest[0]!r}", where=located(path, number, "2")) from None
            yield number, [tint], nm.group("name")
        else:
            fields = _strip_comment(raw).split()
            if not fields:
                continue
            if len(fields) != n:
                raise AppearError(f"{len(fields)} values, {n} expected for {space!r}",
                                  where=located(path, number, str(min(len(fields), n) + 1)))
            row = []
            for k, f in enumerate(fields):
                try:
                    row.append(float(f))
                except ValueError as exc:
                    raise AppearError(f"bad number ({exc})",
                                      where=located(path, number, str(k + 1))) from None
            yield number, row, None


def is_number(text: str) -> bool:
    """True when ``text`` parses as a float (``nan`` and ``inf`` included).

    Parameters
    ----------
    text : str
        The field.

    Returns
    -------
    bool
        Whether :class:`float` accepts it.
    """
    try:
        float(text)
        return True
    except ValueError:
        return False


def _csv_rows(path: Path, info: dict):
    """``(line, values, None)`` of each colour of a CSV, streamed; ``info`` gets ``n`` and
    ``channels`` (the header line's names, or None) before the first colour."""
    from appear_cli.io.cgats import iter_csv_rows

    channels, n = None, None
    info.update(space=None, encoding=None)
    for number, row in iter_csv_rows(path, encoding="utf-8-sig", errors="strict"):
        row = [c.strip() for c in row]
        if not row or all(not c for c in row) or row[0].startswith("#"):
            continue
        if n is None and channels is None and not all(is_number(c) for c in row):
            channels, n = row, len(row)
            continue
        if n is None:
            n = len(row)
        info.update(n=n, channels=channels)
        if len(row) != n:
            raise AppearError(f"{len(row)} values, {n} expected",
                              where=located(path, number, channels[min(len(row), n)] if channels and len(row) < n
                                            else str(min(len(row), n) + 1)))
        try:
            values = [float(c) for c in row]
        except ValueError:
            bad = next(i for i, c in enumerate(row) if not is_number(c))
            raise AppearError(f"bad number {row[bad]!r}",
                              where=located(path, number, channels[bad] if channels else str(bad + 1))) from None
        yield number, values, None
    if n is None:
        raise AppearError("no colours in file", where=str(path))
    info.update(n=n, channels=channels)


class ColourDataStream:
    """A colour data file read in blocks, in one pass: memory does not grow with its length.

    CSV when the name ends in ``.csv``, else the reference format. After construction
    ``space``, ``encoding``, ``channels`` and ``n_channels`` are known (the header, and a
    CSV's first colour); :meth:`chunks` yields :class:`ColourData` blocks
    (``lines`` of each colour kept) and may run once; ``n`` is the number of colours once
    it has run to the end. A file without colours is refused.

    Parameters
    ----------
    path : str or os.PathLike
        The colour data file.

    Raises
    ------
    AppearError
        A missing file, a malformed header or first colour, or no colours.
    """

    def __init__(self, path):
        self.path = Path(path)
        require_file(self.path)
        info: dict = {}
        rows = (_csv_rows if str(path).lower().endswith(".csv") else _reference_rows)(self.path, info)
        self._first = next(rows, None)
        if self._first is None:         # a header without rows is refused as an empty file is
            raise AppearError("no colours below the header line" if info.get("channels") or info.get("space")
                              else "no colours in file", where=str(self.path))
        self._rows = rows
        self.space, self.encoding = info["space"], info["encoding"]
        self.channels, self.n_channels = info["channels"], info["n"]
        self.n = None

    def chunks(self, size: int = CHUNK_ROWS):
        """Yield the colours as :class:`ColourData` blocks, in file order (one pass only).

        Parameters
        ----------
        size : int, optional
            Colours per block (the last block may be shorter).

        Yields
        ------
        ColourData
            A block, with the ``lines`` of its colours.

        Raises
        ------
        AppearError
            A malformed line (naming the file, line and column).
        """
        from itertools import chain

        named = self.space == NAMED
        values, names, lines = [], [], []
        done = 0
        for number, row, name in chain([self._first], self._rows):
            values.append(row)
            lines.append(number)
            if named:
                names.append(name)
            if len(values) >= size:
                done += len(values)
                yield self._block(values, names, lines)
                values, names, lines = [], [], []
        if values:
            done += len(values)
            yield self._block(values, names, lines)
        self.n = done

    def _block(self, values, names, lines) -> ColourData:
        arr = np.asarray(values, dtype=np.float64).reshape(-1, self.n_channels)
        return ColourData(arr, self.space, self.encoding, list(names) if self.space == NAMED else None,
                          self.channels, list(lines), str(self.path))


def read_reference_text(path) -> ColourData:
    """Read the reference's text data format (see module docstring), whole.

    Parameters
    ----------
    path : str or os.PathLike
        The text file.

    Returns
    -------
    ColourData
        Every colour (at most :data:`MAX_ROWS`), with space and encoding.

    Raises
    ------
    AppearError
        A malformed header or line, or more than :data:`MAX_ROWS` colours.
    """
    return _read_whole(path, _reference_rows)


def read_csv(path) -> ColourData:
    """Read a CSV of colours (optional header line of channel names), whole.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.

    Returns
    -------
    ColourData
        Every colour, without space or encoding.

    Raises
    ------
    AppearError
        As :func:`read_reference_text`, or no colours.
    """
    return _read_whole(path, _csv_rows)


def _read_whole(path, rows_of) -> ColourData:
    path = Path(path)
    require_file(path)
    info: dict = {}
    values, names, lines = [], [], []
    for number, row, name in rows_of(path, info):
        if len(values) >= MAX_ROWS:
            raise AppearError(f"more than {MAX_ROWS} colours (apply streams a file of any length)",
                              where=located(path, number))
        values.append(row)
        lines.append(number)
        names.append(name)
    if not values:
        if info.get("space") is None:
            raise AppearError("no colours below the header line", where=str(path))
        # the reference format may have no colours: an empty block
    space = info.get("space")
    return ColourData(np.asarray(values, dtype=np.float64).reshape(-1, info["n"]), space,
                      info.get("encoding"), names if space == NAMED else None, info.get("channels"),
                      lines, str(path))


def read_colour_data(path) -> ColourData:
    """Read a colour data file whole: CSV when the name ends in ``.csv``, else the reference format.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    ColourData
        As :func:`read_csv` or :func:`read_reference_text`.
    """
    if str(path).lower().endswith(".csv"):
        return read_csv(path)
    return read_reference_text(path)


def _header_lines(data: ColourData, csv: bool) -> list[str]:
    if csv:
        return [",".join(data.channels)] if data.channels else []
    if data.space is None or data.encoding is None:
        raise ValueError("the reference format needs a colour space and an encoding")
    return [f"'{data.space}'\t; Data Format", f"{data.encoding}\t; Encoding", ""]


def _row_lines(data: ColourData, csv: bool, precision: int) -> list[str]:
    fmt = f"{{:.{precision}f}}"
    if csv:
        return [",".join(_fmt(v, fmt) for v in row) for row in np.asarray(data.values, dtype=np.float64)]
    if data.names is not None:
        return [f'{{ "{name}" }}' + (" " + fmt.format(row[0]) if len(row) else "")
                for name, row in zip(data.names, data.values)]
    return [" ".join(_fmt(v, fmt) for v in row) for row in np.asarray(data.values, dtype=np.float64)]


def format_reference_text(data: ColourData, precision: int = 9) -> str:
    """The reference text format for ``data`` (space and encoding must be set).

    Parameters
    ----------
    data : ColourData
        The colours.
    precision : int, optional
        Digits after the decimal point.

    Returns
    -------
    str
        The file's text.

    Raises
    ------
    ValueError
        ``data`` has no space or no encoding.
    """
    return "\n".join(_header_lines(data, False) + _row_lines(data, False, precision)) + "\n"


def _fmt(v: float, fmt: str) -> str:
    if np.isnan(v):
        return "nan"
    if np.isinf(v):
        return "inf" if v > 0 else "-inf"
    text = fmt.format(v)
    return "0." + "0" * (len(text) - 3) if text.startswith("-0.") and float(text) == 0 else text


def format_csv(data: ColourData, precision: int = 9) -> str:
    """CSV text for ``data`` (a header line when channel names are known).

    Parameters
    ----------
    data, precision
        As :func:`format_reference_text`.

    Returns
    -------
    str
        The file's text.
    """
    return "\n".join(_header_lines(data, True) + _row_lines(data, True, precision)) + "\n"


class ColourDataWriter:
    """The sink of :func:`colour_data_writer`: :meth:`write` appends a block of colours.

    Parameters
    ----------
    fh : file object
        The open text file, positioned after the header.
    header : ColourData
        Gives the space, encoding and channel names.
    csv : bool
        Write CSV rows, else the reference format's.
    precision : int
        Digits after the decimal point.
    """

    def __init__(self, fh, header: ColourData, csv: bool, precision: int):
        self._fh, self._header, self._csv, self._precision = fh, header, csv, precision
        self._first = True

    def write(self, values, names=None) -> None:
        """Append a block of colours.

        Parameters
        ----------
        values : array_like, shape (N, n)
            The colours' values.
        names : list of str, optional
            Their names, for named colours.
        """
        block = ColourData(np.asarray(values, dtype=np.float64), self._header.space, self._header.encoding,
                           names, self._header.channels)
        lines = _row_lines(block, self._csv, self._precision)
        if not lines:
            return
        text = "\n".join(lines)
        if self._first and not self._started:
            self._fh.write(text)
        else:
            self._fh.write("\n" + text)
        self._first = False
        self._started = True


@contextlib.contextmanager
def colour_data_writer(path, header: ColourData, inputs: tuple = (), precision: int = 9):
    """Write colour data block by block: yields a :class:`ColourDataWriter`.

    CSV for ``*.csv``, else the reference format. Through
    :func:`appear_cli.fileio.atomic_output`, the file appears only when the block ends
    without an exception; its bytes are those of :func:`write_colour_data` for the same colours.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    header : ColourData
        Gives the space, encoding and channel names (its values are not written).
    inputs : tuple, optional
        Input paths the output must not overwrite.
    precision : int, optional
        Digits after the decimal point.

    Yields
    ------
    ColourDataWriter
        The sink.

    Raises
    ------
    AppearError
        As :func:`check_colour_data_output`.
    """
    from appear_cli.fileio import atomic_output

    check_colour_data_output(path, inputs)
    csv = str(path).lower().endswith(".csv")
    head = _header_lines(header, csv)
    with atomic_output(path, inputs) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(head))
        sink = ColourDataWriter(fh, header, csv, precision)
        sink._started = bool(head)
        yield sink
        fh.write("\n")


#: Extensions of other formats: a colour data result under such a name is refused (it would
#: be text in a file called ``o.tif``).
NOT_COLOUR_DATA_SUFFIXES = (".tif", ".tiff", ".png", ".jpg", ".jpeg", ".json", ".xml", ".icc",
                           ".icm", ".zarr")


def check_colour_data_output(path, inputs: tuple = ()) -> None:
    """Refuse ``path`` as a colour data output before any work.

    What :func:`appear_cli.fileio.check_output` refuses, and a name of another format
    (:data:`NOT_COLOUR_DATA_SUFFIXES`).

    Parameters
    ----------
    path : str or os.PathLike
        The intended output.
    inputs : tuple, optional
        Input paths the output must not overwrite.

    Raises
    ------
    AppearError
        The name of another format, or an output :func:`~appear_cli.fileio.check_output` refuses.
    """
    from appear_cli.fileio import check_output

    suffix = Path(path).suffix.lower()
    if suffix in NOT_COLOUR_DATA_SUFFIXES:
        raise AppearError(f"a colour data result is written as CSV (.csv) or the reference's "
                          f"text format (.txt), not under a {suffix} name", where=str(path))
    check_output(path, inputs)


def write_colour_data(path, data: ColourData, inputs: tuple = (), precision: int = 9) -> None:
    """Write ``data`` atomically: CSV for ``*.csv``, else the reference text format.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    data : ColourData
        The colours.
    inputs, precision : optional
        As :func:`colour_data_writer`.
    """
    check_colour_data_output(path, inputs)
    text = (format_csv(data, precision) if str(path).lower().endswith(".csv")
            else format_reference_text(data, precision))
    write_text(path, text, inputs=inputs)
