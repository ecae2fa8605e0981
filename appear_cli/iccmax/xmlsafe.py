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

import os
from pathlib import Path

import numpy as np
from lxml import etree

from appear_cli.errors import AppearError, located

#: Largest XML file read (bytes); iccMAX test profiles are at most a few MB.
MAX_XML_BYTES = 256 * 1024 * 1024
#: Largest data file (curve samples, CLUT tables) read (bytes).
MAX_DATA_BYTES = 512 * 1024 * 1024


def _parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                           dtd_validation=False, huge_tree=True, remove_comments=True,
                           remove_pis=True)


def parse_xml_bytes(data: bytes, where: str) -> etree._Element:
    """Parse XML bytes safely; raise :class:`AppearError` naming ``where`` on bad XML."""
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
    """Parse an XML file safely and return its root element."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise AppearError(f"cannot read: {exc.strerror}", where=str(p)) from None
    if size > MAX_XML_BYTES:
        raise AppearError(f"XML larger than {MAX_XML_BYTES} bytes", where=str(p))
    return parse_xml_bytes(p.read_bytes(), str(p))


def parse_xml_string(text: str, where: str = "<string>") -> etree._Element:
    """Parse XML text safely (an ``encoding`` declaration in the text is allowed)."""
    return parse_xml_bytes(text.encode("utf-8"), where)


def where_of(node, base: str | None = None) -> str:
    """``file:line`` of an XML node for error messages."""
    if base is None:
        base = getattr(node.getroottree(), "docinfo", None)
        base = base.URL if base is not None and base.URL else "<xml>"
    return located(base, getattr(node, "sourceline", None))


def resolve_inside(base_dir: str | os.PathLike, name: str, where: str) -> Path:
    """Resolve a file named by a profile relative to ``base_dir``, never outside it."""
    if not name:
        raise AppearError("empty file name", where=where)
    base = Path(base_dir).resolve()
    target = (base / name).resolve()
    if target != base and base not in target.parents:
        raise AppearError(f"file {name!r} lies outside the profile's folder {base}", where=where)
    if not target.is_file():
        raise AppearError(f"file {name!r} not found in {base}", where=where)
    return target


def text_numbers(text: str | None, where: str, dtype=np.float32) -> np.ndarray:
    """Whitespace-separated numbers of an element's text, parsed as double then cast."""
    if text is None:
        return np.zeros(0, dtype=dtype)
    tokens = text.split()
    if not tokens:
        return np.zeros(0, dtype=dtype)
    try:
        values = np.array([_number(t) for t in tokens], dtype=np.float64)
    except ValueError as exc:
        raise AppearError(f"bad number {exc}", where=where) from None
    return values.astype(dtype)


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


def node_numbers(node, where: str, dtype=np.float32) -> np.ndarray:
    """Numbers in the text content of ``node`` (all text below it)."""
    if node is None:
        return np.zeros(0, dtype=dtype)
    return text_numbers("".join(node.itertext()), where, dtype)


#: Storage encodings of data files: name -> (numpy dtype, scale to unit range).
_BINARY = {
    "uint8": (np.uint8, 255.0),
    "uint16": (np.uint16, 65535.0),
    "float16": (np.float16, None),
    "float32": (np.float32, None),
}


def read_data_file(path: Path, fmt: str, encoding: str, where: str,
                   endian: str = "big") -> np.ndarray:
    """Numbers of a data file named by a profile, as float32.

    ``fmt`` is ``"text"`` or ``"binary"``; ``encoding`` one of uint8, uint16 (scaled to
    [0, 1] by 255 / 65535 as the reference does), float16, float32. Binary files are
    big-endian unless ``endian == "little"``.
    """
    size = path.stat().st_size
    if size > MAX_DATA_BYTES:
        raise AppearError(f"data file larger than {MAX_DATA_BYTES} bytes", where=where)
    if encoding not in _BINARY:
        raise AppearError(f"unknown data encoding {encoding!r}", where=where)
    dtype, scale = _BINARY[encoding]
    if fmt == "text":
        values = text_numbers(path.read_text(encoding="utf-8", errors="replace"), where,
                              np.float64)
    elif fmt == "binary":
        order = "<" if endian == "little" else ">"
        raw = np.frombuffer(path.read_bytes(), dtype=np.dtype(dtype).newbyteorder(order))
        values = raw.astype(np.float64)
    else:
        raise AppearError(f"unknown data file format {fmt!r} (text or binary)", where=where)
    if scale is not None:
        values = values / scale
    return values.astype(np.float32)
