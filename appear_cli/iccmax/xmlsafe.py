"""Safe reading of the reference's XML profile format.

XML is parsed with lxml with entity expansion, DTD loading and network access switched off
(``resolve_entities=False``, ``no_network=True``, ``load_dtd=False``) and a size cap, so a
profile cannot make the parser fetch anything or expand an entity bomb. Files that a profile
names (calculator ``Import`` fragments, curve / CLUT / tint data files) are resolved relative
to the importing profile's folder and refused when they would leave it.

Numbers are read the reference's way: as text parsed to double, then rounded to float32
(``CIccFloatArray::ParseArray``, ``CIccFuncTokenizer::GetValue``).
"""

from __future__ import annotations

import errno
import os
import re
import stat
from pathlib import Path

import numpy as np
from lxml import etree

from appear_cli.errors import AppearError, located

#: Largest XML file read (bytes): the ICC's test profiles are at most 1.4 MB; parsing 64 MB
#: takes about 200 MB (larger tables belong in data files, read against their element).
MAX_XML_BYTES = 64 * 1024 * 1024
#: Largest data file (curve samples, CLUT tables) read (bytes).
MAX_DATA_BYTES = 512 * 1024 * 1024


def _parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                           dtd_validation=False, huge_tree=True, remove_comments=True,
                           remove_pis=True)


def parse_xml_bytes(data: bytes, where: str) -> etree._Element:
    """Parse XML bytes safely; raise :class:`AppearError` naming ``where`` on bad XML.

    Parameters
    ----------
    data : bytes
        The document (at most :data:`MAX_XML_BYTES`).
    where : str
        Its file name (also the base URL of the tree), for messages.

    Returns
    -------
    lxml.etree._Element
        The root element.

    Raises
    ------
    AppearError
        A document too large, not well formed (naming its line) or empty.
    """
    if len(data) > MAX_XML_BYTES:
        raise AppearError(f"XML larger than {MAX_XML_BYTES} bytes", where=where)
    try:
        root = etree.fromstring(data, parser=_parser(), base_url=where)
    except etree.XMLSyntaxError as exc:
        line = getattr(exc, "lineno", None)
        raise AppearError(f"not well-formed XML: {exc.msg}", where=located(where, line)) from None
    if root is None:
        raise AppearError("empty XML document", where=where)
    return root


def parse_xml_file(path: str | os.PathLike) -> etree._Element:
    """Parse an XML file safely and return its root element.

    Parameters
    ----------
    path : str or os.PathLike
        The XML file.

    Returns
    -------
    lxml.etree._Element
        The root element (file names in messages are the path).

    Raises
    ------
    AppearError
        An unreadable file, or as :func:`parse_xml_bytes`.
    """
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise AppearError(f"cannot read: {exc.strerror}", where=str(p)) from None
    if size > MAX_XML_BYTES:
        raise AppearError(f"XML larger than {MAX_XML_BYTES} bytes", where=str(p))
    return parse_xml_bytes(p.read_bytes(), str(p))


def parse_xml_string(text: str, where: str = "<string>") -> etree._Element:
    """Parse XML text safely (an ``encoding`` declaration in the text is allowed).

    Parameters
    ----------
    text : str
        The document.
    where : str, optional
        A name for messages.

    Returns
    -------
    lxml.etree._Element

    Raises
    ------
    AppearError
        As :func:`parse_xml_bytes`.
    """
    return parse_xml_bytes(text.encode("utf-8"), where)


def where_of(node, base: str | None = None) -> str:
    """``file:line`` of an XML node for error messages.

    Parameters
    ----------
    node : lxml.etree._Element
        An element of a parsed tree.
    base : str or None, optional
        The file name; None for the tree's own URL (``<xml>`` without one).

    Returns
    -------
    str
    """
    if base is None:
        base = getattr(node.getroottree(), "docinfo", None)
        base = base.URL if base is not None and base.URL else "<xml>"
    return located(base, getattr(node, "sourceline", None))


def _shown(name: str) -> str:
    """A file name for messages (a 5,000-character name is shortened)."""
    return repr(name) if len(name) <= 200 else f"{name[:80]!r}...({len(name)} characters)"


def resolve_inside(base_dir: str | os.PathLike, name: str, where: str) -> Path:
    """Resolve a file named by a profile relative to ``base_dir``, never outside it.

    A symlink loop, a name too long for the file system, a folder, a device or FIFO are
    refused naming the file (AppearError), as are files outside the folder.

    Parameters
    ----------
    base_dir : str or os.PathLike
        The importing profile's own folder.
    name : str
        The file name the profile gives.
    where : str
        ``file:line`` of the naming element, for messages.

    Returns
    -------
    Path
        The resolved file, inside ``base_dir``.

    Raises
    ------
    AppearError
        A file outside the folder, missing, or not a regular file.
    """
    if not name:
        raise AppearError("empty file name", where=where)
    if "\0" in name:
        raise AppearError(f"file name {_shown(name)} holds a NUL character", where=where)
    try:
        base = Path(base_dir).resolve()
        target = (base / name).resolve(strict=False)
    except RuntimeError:                     # Python < 3.13: "Symlink loop from ..."
        raise AppearError(f"file {_shown(name)} is a symlink loop", where=where) from None
    except OSError as exc:
        raise AppearError(f"file {_shown(name)}: {_why(exc)}", where=where) from None
    if target != base and base not in target.parents:
        raise AppearError(f"file {_shown(name)} lies outside the profile's folder {base}", where=where)
    try:
        st = target.stat()
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise AppearError(f"file {_shown(name)} not found in {base}", where=where) from None
        raise AppearError(f"file {_shown(name)}: {_why(exc)}", where=where) from None
    if stat.S_ISDIR(st.st_mode):
        raise AppearError(f"file {_shown(name)} is a directory", where=where)
    if not stat.S_ISREG(st.st_mode):
        raise AppearError(f"file {_shown(name)} is not a regular file (a device, FIFO or socket)",
                          where=where)
    return target


def _why(exc: OSError) -> str:
    if exc.errno == errno.ELOOP:
        return "is a symlink loop"
    if exc.errno == errno.ENAMETOOLONG:
        return "name too long for the file system"
    return f"cannot be read ({exc.strerror})"


_TOKEN = re.compile(r"\S+")


def text_numbers(text: str | None, where: str, dtype=np.float32, limit: int | None = None,
                 what: str = "the element") -> np.ndarray:
    """Whitespace-separated numbers of an element's text, parsed as double then cast.

    With ``limit`` (what ``what`` declares), a text holding more numbers is refused as soon
    as number ``limit + 1`` is seen, before any is parsed: a 3 x 3 matrix holding 100 M
    numbers costs no more than one holding 10.

    Parameters
    ----------
    text : str or None
        The element's text (None: no numbers).
    where : str
        ``file:line`` of the element, for messages.
    dtype : dtype, optional
        Of the result (parsed as double, then cast).
    limit : int or None, optional
        Most numbers accepted.
    what : str, optional
        What declares ``limit``, for the message.

    Returns
    -------
    ndarray, shape (n,)

    Raises
    ------
    AppearError
        A token that is not a number, or more than ``limit`` numbers.
    """
    if text is None:
        return np.zeros(0, dtype=dtype)
    if limit is not None:
        _check_count(text, limit, where, what)
    tokens = text.split()
    if not tokens:
        return np.zeros(0, dtype=dtype)
    try:
        values = np.array([_number(t) for t in tokens], dtype=np.float64)
    except ValueError as exc:
        raise AppearError(f"bad number {exc}", where=where) from None
    return values.astype(dtype)


def _check_count(text: str, limit: int, where: str, what: str) -> None:
    """AppearError if ``text`` holds more than ``limit`` white-space separated tokens
    (counted lazily: stops at token ``limit + 1``)."""
    if len(text) <= 2 * limit:            # cannot hold more than ``limit`` tokens
        return
    if text.isascii() and sum(text.count(c) for c in " \t\n\r\f\v") < limit:   # fewer separators
        return
    for count, _ in enumerate(_TOKEN.finditer(text), 1):
        if count > limit:
            raise AppearError(f"more numbers than {what} declares: at most {limit:,}", where=where)


def _number(token: str) -> float:
    low = token.lower()
    if low in ("nan", "+nan", "-nan"):
        return float("nan")
    if low in ("inf", "+inf", "infinity", "+infinity"):
        return float("inf")
    if low in ("-inf", "-infinity"):
        return float("-inf")
    try:
        return float(token)
    except ValueError:
        raise ValueError(repr(token)) from None


def node_numbers(node, where: str, dtype=np.float32, limit: int | None = None,
                 what: str = "the element") -> np.ndarray:
    """Numbers in the text content of ``node`` (all text below it); at most ``limit``.

    Parameters
    ----------
    node : lxml.etree._Element or None
        The element (None: no numbers).
    where, dtype, limit, what
        As :func:`text_numbers`.

    Returns
    -------
    ndarray, shape (n,)
    """
    if node is None:
        return np.zeros(0, dtype=dtype)
    return text_numbers("".join(node.itertext()), where, dtype, limit, what)


#: Storage encodings of data files: name -> (numpy dtype, scale to unit range).
_BINARY = {
    "uint8": (np.uint8, 255.0),
    "uint16": (np.uint16, 65535.0),
    "float16": (np.float16, None),
    "float32": (np.float32, None),
}


#: Bytes of a text data file read at a time (numbers are counted as they are read).
_TEXT_CHUNK = 1 << 20


def read_data_file(path: Path, fmt: str, encoding: str, where: str,
                   endian: str = "big", limit: int | None = None,
                   what: str = "the element") -> np.ndarray:
    """Numbers of a data file named by a profile, as float32.

    ``fmt`` is ``"text"`` or ``"binary"``; ``encoding`` one of uint8, uint16 (scaled to
    [0, 1] by 255 / 65535 as the reference does), float16, float32. Binary files are
    big-endian unless ``endian == "little"``.

    Read only up to what is needed: with ``limit`` (the values ``what`` declares) a binary
    file larger than ``limit`` elements is refused from its size, before it is read, and
    a text file is read a megabyte at a time and refused at number ``limit + 1``. A binary
    file whose size is not a whole number of elements is refused.

    Parameters
    ----------
    path : Path
        The data file (resolved with :func:`resolve_inside`).
    fmt : {"text", "binary"}
        Its format.
    encoding : {"uint8", "uint16", "float16", "float32"}
        Storage of a binary file.
    where : str
        ``file:line`` of the naming element, for messages.
    endian : {"big", "little"}, optional
        Byte order of a binary file.
    limit, what
        As :func:`text_numbers`.

    Returns
    -------
    ndarray of float32, shape (n,)

    Raises
    ------
    AppearError
        An unknown format or encoding, an unreadable file, a size that is not whole elements,
        more than ``limit`` values, or a text token that is not a number.
    """
    where_file = f"{where} ({path.name})" if len(path.name) <= 200 else where
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise AppearError(f"data file {_shown(path.name)}: {_why(exc)}", where=where) from None
    if encoding not in _BINARY:
        raise AppearError(f"unknown data encoding {encoding!r}", where=where)
    if fmt not in ("text", "binary"):
        raise AppearError(f"unknown data file format {fmt!r} (text or binary)", where=where)
    if size > MAX_DATA_BYTES:
        raise AppearError(f"data file larger than {MAX_DATA_BYTES} bytes", where=where_file)
    dtype, scale = _BINARY[encoding]
    try:
        if fmt == "text":
            values = _read_text_numbers(path, where_file, limit, what)
        else:
            item = np.dtype(dtype).itemsize
            if size % item:
                raise AppearError(f"binary {encoding} data file of {size} bytes: not a whole "
                                  f"number of {item}-byte values", where=where_file)
            if limit is not None and size // item > limit:
                raise AppearError(f"binary data file holds {size // item:,} {encoding} values, "
                                  f"more than {what} declares: at most {limit:,}", where=where_file)
            order = "<" if endian == "little" else ">"
            with open(path, "rb") as fh:
                data = fh.read(size)
            raw = np.frombuffer(data, dtype=np.dtype(dtype).newbyteorder(order))
            values = raw.astype(np.float64)
    except OSError as exc:
        raise AppearError(f"data file {_shown(path.name)}: {_why(exc)}", where=where) from None
    if scale is not None:
        values = values / scale
    return values.astype(np.float32)


def _read_text_numbers(path: Path, where: str, limit: int | None, what: str) -> np.ndarray:
    """Numbers of a text data file, read in chunks; refused at number ``limit + 1``."""
    parts: list[np.ndarray] = []
    count = 0
    tail = ""
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        while True:
            chunk = fh.read(_TEXT_CHUNK)
            text = tail + chunk
            if chunk:
                # keep a number cut at the chunk's end for the next round
                cut = len(text)
                while cut > 0 and not text[cut - 1].isspace():
                    cut -= 1
                text, tail = text[:cut], text[cut:]
                if len(tail) > _TEXT_CHUNK:
                    raise AppearError("a number longer than a megabyte in the data file", where=where)
            else:
                tail = ""
            if text.strip():
                values = text_numbers(text, where, np.float64)
                count += values.size
                if limit is not None and count > limit:
                    raise AppearError(f"data file holds more numbers than {what} declares: at "
                                      f"most {limit:,}", where=where)
                parts.append(values)
            if not chunk:
                break
    return np.concatenate(parts) if parts else np.zeros(0)
