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
    """``count`` entries of ``(offset, size)`` (``(signature, offset, size)`` with
    ``signatures``), the count checked against the bytes left and ``cap`` first."""
    width = 12 if signatures else 8
    r.check_count(count, width, what, cap)
    if signatures:
        return [(r.u32(), r.u32(), r.u32()) for _ in range(count)]
    return [(r.u32(), r.u32()) for _ in range(count)]


def reserve_table(w, count: int, signatures: bool = False) -> int:
    """Zeros for ``count`` entries (filled by :func:`write_parts`); returns where they are."""
    table = w.tell()
    w.zeros((12 if signatures else 8) * count)
    return table


def write_parts(w, table: int, keys, write_one: Callable, start: int, first: int = 0,
                signatures=None) -> None:
    """Entry ``first + i`` of the table at ``table`` for each ``keys[i]``: the part
    ``write_one(key)`` writes, at the current position, written the first time its key
    appears and shared by later entries with the same key; each part padded to 4 bytes.
    ``signatures[i]`` (a tag structure's member signatures) precede the positions."""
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
    """The children of ``parent`` as table keys: ``(keys, parts)``, ``keys[i]`` the index of
    the child holding entry ``i`` (a ``<duplicate_tag Index="k"/>`` repeats entry ``k``'s),
    ``parts[key] = read_one(child)``. At most ``n`` entries (else ``ctx.fail(too_many)``);
    an Index that names no earlier entry fails with ``no_earlier(element)``."""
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
