"""Position tables: the lists of (offset, size) through which a tag reaches its parts.

``multiProcessElementType`` (its elements), ``CurveSetElement`` (its curves),
``ToneMapElement`` (luminance curve and functions), ``CalculatorElement`` (function and
sub-elements), ``tagArrayType`` (its tags) and ``tagStructType`` (signature, offset, size
of each member) all store a table of positions, then the parts, each padded to 4 bytes,
offsets relative to the first byte of the element or tag, sizes without the padding, and a
part that several entries share written once (``CIccTagArray::Write``,
``CIccTagMultiProcessElement::Write``, ``CIccMpeCurveSet::Write``, ...). One reader and one
writer serve all of them; so does one rule for the XML's ``DuplicateCurve`` /
``DuplicateFunction`` entries.
"""

from __future__ import annotations

from typing import Callable

from appear_cli.iccmax.binary.caps import MAX_ELEMENTS
from appear_cli.iccmax.binary.numbers import atoi
from appear_cli.iccmax.binary.xmlutil import elements


def read_table(r, count: int, what: str, cap: int = MAX_ELEMENTS,
               signatures: bool = False) -> list[tuple]:
    """``count`` entries of ``(offset, size)``, or ``(signature, offset, size)``.

    The count is checked against the bytes left and ``cap`` before anything is read.

    Parameters
    ----------
    r : ByteReader
        A reader at the table (:class:`~appear_cli.iccmax.binary.stream.ByteReader`).
    count : int
        The number of entries the tag announces.
    what : str
        What the table lists, named in the error.
    cap : int, optional
        The most entries allowed (:data:`~appear_cli.iccmax.binary.caps.MAX_ELEMENTS`).
    signatures : bool, optional
        Each entry starts with a uInt32 signature (a tag structure's members).

    Returns
    -------
    list of tuple
        The entries in order, offsets relative to the element's or tag's first byte.

    Raises
    ------
    AppearError
        More than ``cap`` entries, or fewer bytes left than they need.
    """
    width = 12 if signatures else 8
    r.check_count(count, width, what, cap)
    if signatures:
        return [(r.u32(), r.u32(), r.u32()) for _ in range(count)]
    return [(r.u32(), r.u32()) for _ in range(count)]


def reserve_table(w, count: int, signatures: bool = False) -> int:
    """Zeros for ``count`` entries of a position table, filled later by :func:`write_parts`.

    Parameters
    ----------
    w : ByteWriter
        The writer (:class:`~appear_cli.iccmax.binary.stream.ByteWriter`).
    count : int
        The number of entries.
    signatures : bool, optional
        As :func:`read_table`.

    Returns
    -------
    int
        The table's position in the writer's buffer.
    """
    table = w.tell()
    w.zeros((12 if signatures else 8) * count)
    return table


def write_parts(w, table: int, keys, write_one: Callable, start: int, first: int = 0,
                signatures=None) -> None:
    """Write the parts of a position table and fill its entries.

    Entry ``first + i`` of the table at ``table`` gets, for each ``keys[i]``, the position
    of the part ``write_one(key)`` writes at the current position: written the first time
    its key appears and shared by later entries with the same key; each part padded to 4
    bytes. ``signatures[i]`` (a tag structure's member signatures) precede the positions.

    Parameters
    ----------
    w : ByteWriter
        As :func:`reserve_table`.
    table : int
        The table's position, as :func:`reserve_table` returns it.
    keys : sequence
        One key a table entry; equal keys share one part.
    write_one : callable
        ``write_one(key)`` writes the part of ``key`` to ``w``.
    start : int
        The position of the element's or tag's first byte, to which offsets are relative.
    first : int, optional
        The table entry that ``keys[0]`` fills.
    signatures : sequence of int or None, optional
        The member signatures, for a table reserved with ``signatures=True``.
    """
    width = 8 if signatures is None else 12
    placed: dict = {}
    for i, key in enumerate(keys):
        if key not in placed:
            s = w.tell()
            write_one(key)
            placed[key] = (s - start, w.tell() - s)
            w.align4()
        at = table + width * (first + i)
        if signatures is not None:
            w.put_u32(at, signatures[i])
            at += 4
        w.put_u32(at, placed[key][0])
        w.put_u32(at + 4, placed[key][1])


def with_duplicates(parent, duplicate_tag: str, n: int, ctx, read_one: Callable,
                    too_many: str, no_earlier: Callable) -> tuple[list, dict]:
    """The children of ``parent`` as table keys for :func:`write_parts`.

    A ``<duplicate_tag Index="k"/>`` child repeats entry ``k``'s part (the XML's
    ``DuplicateCurve`` / ``DuplicateFunction``).

    Parameters
    ----------
    parent : lxml.etree._Element
        The XML element whose children are the entries.
    duplicate_tag : str
        The name of the element that repeats an earlier entry.
    n : int
        The most entries allowed.
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`).
    read_one : callable
        ``read_one(child)`` reads one child that is not a duplicate.
    too_many : str
        The error message for more than ``n`` entries.
    no_earlier : callable
        ``no_earlier(element)`` gives the error message for an Index that names no earlier
        entry.

    Returns
    -------
    tuple of (list, dict)
        ``(keys, parts)``: ``keys[i]`` the index of the child holding entry ``i``,
        ``parts[key] = read_one(child)``.

    Raises
    ------
    AppearError
        Through ``ctx.fail``: too many entries, or a duplicate of no earlier entry.
    """
    keys: list = []
    parts: dict = {}
    for el in elements(parent):
        if len(keys) >= n:
            ctx.fail(too_many)
        if el.tag == duplicate_tag:
            idx = atoi(el.get("Index")) if el.get("Index") is not None else -1
            if not 0 <= idx < len(keys):
                ctx.fail(no_earlier(el))
            keys.append(keys[idx])
        else:
            parts[len(keys)] = read_one(el)
            keys.append(len(keys))
    return keys, parts
