"""Validation of a calculator function before it runs, exactly as the reference validates.

The checks of ``CIccCalculatorFunc::Begin`` / ``Validate``:

1. every operation is valid, and a sub-element operation names an existing element of
   the right type (``curv`` a curve set, ``mtx`` a matrix, ... ``elem`` any);
   ``case`` follows ``sel``/``case``, ``dflt`` follows ``case``, ``else`` follows ``if``
   (``HasValidOperations``);
2. ``in`` / ``out`` stay inside the element's channels (``DoesOverflowInput/Output``);
3. temporary memory stays inside 0..65535 (``GetMaxTemp``);
4. the stack never underflows and never exceeds 65535 entries on any path
   (``CheckUnderflowOverflow``, run twice): after ``if``/``else`` or ``sel``/``case`` the
   depth is the *minimum* over the branches for the underflow pass and the *maximum* for the
   overflow pass, so branches may leave different depths; later operations must work with
   the smallest.

The result is the maximum stack depth and the temporary ranges used. The runtime
allocates ``capacity`` slots: the maximum depth over *every* path, including the one the
reference's overflow pass leaves out (a ``sel`` without ``dflt`` whose selector matches no
case runs no body and keeps its depth), so that every accepted program runs.
"""

from __future__ import annotations

from dataclasses import dataclass

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.ops import OPS, SUB_TYPES, Op

#: The reference's icMaxDataStackSize.
MAX_STACK = 65535
#: Temporary memory holds 65536 float32 values (indices 0..65535).
MAX_TEMP = 65535


@dataclass(frozen=True)
class Validated:
    """What validation found out about a function's operations.

    Parameters
    ----------
    max_depth : int
        The deepest stack of the reference's ``CheckUnderflowOverflow``.
    temp_ranges : tuple of tuple
        ``(first, count)`` of every tget / tput / tsav.
    capacity : int
        The deepest stack on any path (the allocation).
    """

    max_depth: int
    temp_ranges: tuple[tuple[int, int], ...]   # (first, count) of every tget/tput/tsav
    capacity: int = 0                          # deepest stack on any path (allocation)


def _context(ops: list[Op], i: int) -> str:
    lo, hi = max(0, i - 2), min(len(ops) - 1, i + 2)
    return " ".join(o.describe() for o in ops[lo:hi + 1])


def _at(op: Op) -> str:
    return f" (line {op.line} of the function)" if op.line else ""


def validate_ops(ops: list[Op], n_in: int, n_out: int, subs, where: str) -> Validated:
    """Validate ``ops`` as the reference's ``HasValidOperations`` and ``CheckUnderflowOverflow``.

    Parameters
    ----------
    ops : list of Op
        The parsed operations.
    n_in, n_out : int
        The element's input and output channels.
    subs
        The element's sub-elements (what ``curv`` / ``mtx`` / ``clut`` ... operations call).
    where : str
        The profile's location, for errors.

    Returns
    -------
    Validated
        Stack depths and temporary ranges.

    Raises
    ------
    AppearError
        An unknown operation, a channel or temporary out of range, a stack underflow or
        overflow.
    """
    for i, op in enumerate(ops):
        if op.sig not in OPS:
            raise AppearError(f"invalid operation {op.describe()!r}{_at(op)}", where=where)
        if op.sig in SUB_TYPES:
            if op.v1 >= len(subs):
                raise AppearError(f"{op.describe()}: no sub-element with index {op.v1} "
                                  f"(the element has {len(subs)}){_at(op)}", where=where)
            accepted = SUB_TYPES[op.sig]
            kind = subs[op.v1].kind
            if accepted is not None and kind not in accepted:
                raise AppearError(f"{op.describe()}: sub-element {op.v1} is a {kind}, "
                                  f"'{op.sig}' needs a {' or '.join(accepted)}{_at(op)}",
                                  where=where)
        if op.sig == "sel" and i + 1 < len(ops) and ops[i + 1].sig != "case":
            raise AppearError(f"a case operator does not follow a sel operator{_at(op)}", where=where)
        if i:
            prev = ops[i - 1].sig
            if op.sig == "else" and prev != "if":
                raise AppearError(f"an else operator has no preceding if{_at(op)}", where=where)
            if op.sig == "case" and prev not in ("sel", "case"):
                raise AppearError(f"a case operator has no preceding sel or case{_at(op)}",
                                  where=where)
            if op.sig == "dflt" and prev != "case":
                raise AppearError(f"a dflt operator has no preceding case{_at(op)}", where=where)
    temps = []
    for op in ops:
        if op.sig == "in" and op.v1 + op.v2 >= n_in:
            raise AppearError(f"{op.describe()} reads past the {n_in} input channels{_at(op)}",
                              where=where)
        if op.sig == "out" and op.v1 + op.v2 >= n_out:
            raise AppearError(f"{op.describe()} writes past the {n_out} output channels{_at(op)}",
                              where=where)
        if op.sig in ("tget", "tput", "tsav"):
            if op.v1 + op.v2 > MAX_TEMP:
                raise AppearError(f"{op.describe()} accesses temporary memory past index "
                                  f"{MAX_TEMP}{_at(op)}", where=where)
            temps.append((op.v1, op.v2 + 1))
    _check(ops, 0, len(ops), 0, True, subs, where)            # underflow: minimum depths
    high = _check(ops, 0, len(ops), 0, False, subs, where)    # overflow: maximum depths
    cap = _check(ops, 0, len(ops), 0, False, subs, where, every_path=True)
    return Validated(max_depth=high[1], temp_ranges=tuple(sorted(set(temps))),
                     capacity=max(cap[1], high[1]))


def _check(ops: list[Op], start: int, n: int, depth: int, under: bool, subs, where: str,
           every_path: bool = False):
    """``CheckUnderflowOverflow`` over ``ops[start:start+n]``; returns (depth, max depth).

    ``every_path`` (with ``under`` False) also counts the path of a ``sel`` without
    ``dflt`` that runs no case, and raises no overflow error: the runtime's capacity.
    """
    i = 0
    peak = depth
    while i < n:
        op = ops[start + i]
        used = op.args_used(subs)
        if used > depth:
            raise AppearError(f"stack underflow at operation {op.describe()!r} in "
                              f"\"{_context(ops, start + i)}\"{_at(op)}: it needs {used} "
                              f"values, {depth} are on the stack on some path", where=where)
        depth = depth - used + op.args_pushed(subs)
        if depth > MAX_STACK and not every_path:
            raise AppearError(f"stack overflow at operation {op.describe()!r}{_at(op)}: more "
                              f"than {MAX_STACK} values", where=where)
        peak = max(peak, depth)
        if op.sig == "if":
            if i + 1 < n and ops[start + i + 1].sig == "else":
                p = i + 2
                len_if = min(n - p, op.size)
                d_if, pk1 = _check(ops, start + p, len_if, depth, under, subs, where,
                                   every_path)
                p2 = i + 2 + op.size
                len_else = min(max(n - p2, 0), ops[start + i + 1].size)
                d_else, pk2 = _check(ops, start + p2, len_else, depth, under, subs, where,
                                     every_path)
                depth = min(d_if, d_else) if under else max(d_if, d_else)
                peak = max(peak, pk1, pk2)
                i += 1 + op.size + ops[start + i + 1].size
            else:
                p = i + 1
                d_if, pk1 = _check(ops, start + p, min(n - p, op.size), depth, under, subs,
                                   where, every_path)
                depth = min(depth, d_if) if under else max(depth, d_if)
                peak = max(peak, pk1)
                i += op.size
        elif op.sig == "sel":
            k = 1
            while i + k < n:
                s = ops[start + i + k].sig
                if s == "case":
                    k += 1
                elif k > 1 and s == "dflt":
                    k += 1
                    break
                else:
                    break
            k -= 1
            if not k:
                raise AppearError(f"sel without case{_at(op)}", where=where)
            pos = i + 1 + k
            result = None
            for c in range(k):
                body = ops[start + i + 1 + c]
                if pos >= n:
                    raise AppearError(f"sel/case bodies run past the end of the function{_at(op)}",
                                      where=where)
                d_c, pk = _check(ops, start + pos, min(n - pos, body.size), depth, under,
                                 subs, where, every_path)
                peak = max(peak, pk)
                if result is None:
                    result = d_c
                else:
                    result = min(result, d_c) if under else max(result, d_c)
                pos += body.size
            if every_path and ops[start + i + k].sig != "dflt":
                result = max(result, depth)        # no case matches: no body runs
            depth = result
            i = pos - 1
        i += 1
    return depth, peak
