"""``CalculatorElement`` ('calc') and its function ('func') in the binary op encoding.

Binary (``CIccMpeCalculator::Write``): the element header, the sub-element count, a
position table of 1 + n entries (the function, then each sub-element), the function
(``'func'``, reserved, operation count, then 8 bytes per operation: the signature, and a
32-bit datum that is the float32 of a constant, ``v1 << 16 | v2`` of an indexed operation,
the body length of ``if`` / ``else`` / ``case`` / ``dflt`` or the variable signature of
``env``), then the sub-elements, each padded to 4 bytes. The reference records the
function's size as its end minus the element start when there are sub-elements (it
subtracts an offset not yet filled in); that is written as it does.

XML -> operations reuses the engine: names, variables, macros and imports are resolved by
:func:`appear_cli.iccmax.calc.flatten.flatten` (sub-elements numbered as the reference
numbers them: unnamed ones in order, then named ones in order of first use) and the flat
text is laid out by :func:`appear_cli.iccmax.calc.parser.parse_function`.
Operations -> XML writes one operation per token with explicit arguments.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.iccmax.binary.caps import MAX_ELEMENTS, MAX_OPS
from appear_cli.iccmax.binary.mpe import (element_channels, write_element_head, read_position_table,
                                          read_element, write_element)
from appear_cli.iccmax.binary.numbers import fmt_float
from appear_cli.iccmax.binary.positions import reserve_table, write_parts
from appear_cli.iccmax.binary.registry import Codec, register_element, sig_int, sig_str
from appear_cli.iccmax.binary.xmlutil import elements, new, sub

_SIZED = ("if", "else", "case", "dflt")


def _sig4(name: str) -> int:
    return sig_int(name[:4].ljust(4))


def function_ops(node, ctx) -> tuple[list, list]:
    """(operations, sub-element XML nodes in index order) of a CalculatorElement node.

    Parameters
    ----------
    node : lxml.etree._Element
        The ``CalculatorElement`` node (imports, declarations and ``MainFunction``).
    ctx : Context
        The conversion context; its ``base_dir`` resolves imports.

    Returns
    -------
    tuple of (list, list)
        The flattened main function's operations and the sub-elements they call.

    Raises
    ------
    AppearError
        No ``MainFunction``, a function that does not parse, or too many operations.
    """
    from appear_cli.iccmax.calc.flatten import Scope, channel_map, flatten
    from appear_cli.iccmax.calc.parser import parse_function
    from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS
    from appear_cli.iccmax.mpe.calculator import read_declarations, read_imports

    n_in, n_out = element_channels(node, ctx)
    scope = Scope(where=ctx.where, n_in=n_in, n_out=n_out)
    scope.inputs = channel_map(node.get("InputNames"), n_in, scope, "InputNames")
    scope.outputs = channel_map(node.get("OutputNames"), n_out, scope, "OutputNames")
    keep = lambda s, base_dir, limits: s  # noqa: E731  (sub-elements stay XML nodes)
    base = Path(ctx.base_dir or ".").resolve()
    read_imports(node, scope, base, base, set(), DEFAULT_LIMITS, keep)
    read_declarations(node, scope, False, base, DEFAULT_LIMITS, keep)
    main = node.find("MainFunction")
    if main is None or not (main.text or "").strip():
        ctx.fail("CalculatorElement without a MainFunction")
    scope.used = list(scope.unnamed)
    ops = parse_function(flatten(scope, main.text), ctx.where)
    if len(ops) > MAX_OPS:
        ctx.fail(f"calculator function of {len(ops)} operations (cap {MAX_OPS})")
    return ops, scope.used


def _op_word(op) -> int:
    if op.sig == "data":
        return int(np.array([op.num], dtype=">f4").view(">u4")[0])
    if op.sig in _SIZED or op.sig == "env":
        return op.size & 0xFFFFFFFF
    return ((op.v1 & 0xFFFF) << 16) | (op.v2 & 0xFFFF)


def _write_calc(w, node, ctx, start):
    ops, subs = function_ops(node, ctx)
    n_in, n_out = element_channels(node, ctx)
    write_element_head(w, n_in, n_out)
    w.u32(len(subs))
    table = reserve_table(w, len(subs) + 1)
    off = w.tell() - start
    w.sig(sig_int("func"))
    w.u32(0)
    w.u32(len(ops))
    for op in ops:
        w.sig(_sig4(op.sig))
        w.u32(_op_word(op))
    size = w.tell() - start - (0 if subs else off)   # the reference's quirk, see above
    w.put_u32(table, off)
    w.put_u32(table + 4, size)
    w.align4()
    sctx = ctx.nested("calculator sub-elements")
    write_parts(w, table, range(len(subs)), lambda i: write_element(w, subs[i], sctx), start,
                first=1)


# -- binary -> XML ---------------------------------------------------------------------------


def _num_text(v: float) -> str:
    if v != v:
        return "-nan"
    if v == float("inf"):
        return "1e39"
    if v == float("-inf"):
        return "-1e39"
    t = fmt_float(v)
    return t if t[:1].isdigit() or t[:1] in ".-" else "0" + t


def _op_text(sig: str, word: int, r) -> str:
    from appear_cli.iccmax.calc.ops import env_name, form

    if sig == "data":
        return _num_text(float(np.array([word], dtype=">u4").view(">f4")[0]))
    f = form(sig)
    if f is None:
        r.fail(f"unknown calculator operation {sig!r}")
    kind, i1, i2 = f
    v1, v2 = word >> 16, word & 0xFFFF
    if kind == "none":
        return sig
    if kind == "env":
        return f"env({env_name(word)})"
    if kind in ("pop", "red", "sub", "vec"):
        return f"{sig}({v1 + i1})"
    return f"{sig}({v1 + i1},{v2 + i2})"


def _ops_text(ops: list, r) -> str:
    out: list[str] = []

    def block(i: int, end: int, depth: int) -> None:
        if depth > 100:
            r.fail("calculator if / sel blocks nested more than 100 deep")
        while i < end:
            sig, word = ops[i]
            if sig == "if":
                n_if = word
                j = i + 1
                n_else = None
                if j < end and ops[j][0] == "else":
                    n_else = ops[j][1]
                    j += 1
                if j + n_if + (n_else or 0) > end:
                    r.fail("calculator 'if' body runs past the end of its function")
                out.append("if {")
                block(j, j + n_if, depth + 1)
                out.append("}")
                j += n_if
                if n_else is not None:
                    out.append("else {")
                    block(j, j + n_else, depth + 1)
                    out.append("}")
                    j += n_else
                i = j
            elif sig == "sel":
                j = i + 1
                sizes = []
                while j < end and ops[j][0] in ("case", "dflt"):
                    sizes.append((ops[j][0], ops[j][1]))
                    j += 1
                    if sizes[-1][0] == "dflt":
                        break
                out.append("sel")
                for kind, n in sizes:
                    if j + n > end:
                        r.fail("calculator 'case' body runs past the end of its function")
                    out.append(f"{kind} {{")
                    block(j, j + n, depth + 1)
                    out.append("}")
                    j += n
                i = j
            elif sig in ("else", "case", "dflt"):
                r.fail(f"calculator '{sig}' without its 'if' or 'sel'")
            else:
                out.append(_op_text(sig, word, r))
                i += 1

    block(0, len(ops), 0)
    return "{\n" + "\n".join(out) + "\n}"


def _read_calc(r, ctx, n_in, n_out):
    n_sub = r.u32("sub-element count")
    positions = read_position_table(r, n_sub + 1 if n_sub < MAX_ELEMENTS else n_sub,
                                     "calculator")
    node = new("CalculatorElement", InputChannels=n_in, OutputChannels=n_out)
    sctx = ctx.nested("calculator sub-elements")
    if n_sub:
        subs = sub(node, "SubElements")
        for i, (off, size) in enumerate(positions[1:]):
            subs.append(read_element(r.sub(off, size, f"sub-element {i}"), sctx))
    off, size = positions[0]
    fr = r.sub(off, r.end - r.start - off if size > r.end - r.start - off else size,
               "calculator function")
    if sig_str(fr.sig("function signature")) != "func":
        fr.fail("calculator function is not a 'func'")
    fr.u32("function reserved")
    count = fr.u32("operation count")
    fr.check_count(count, 8, "calculator operations", MAX_OPS)
    words = fr.array("u32", 2 * count, "calculator operations")
    ops = [(sig_str(int(words[2 * k])).rstrip(" "), int(words[2 * k + 1]))
           for k in range(count)]
    sub(node, "MainFunction", _ops_text(ops, fr))
    return node


register_element(Codec("calc", "CalculatorElement", _read_calc, _write_calc))
