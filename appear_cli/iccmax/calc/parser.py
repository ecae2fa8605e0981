"""Parse a flat calculator function (``{ ... }``) into the reference's operation list.

This is ``CIccCalculatorFunc::ParseFuncDef``: constants (a token starting with a digit,
``.`` or ``-`` not followed by ``I``) are parsed as double and rounded to float32; an
operation's signature is its first four characters; ``if {A} else {B}`` is laid out as
``if(size=|A|) else(size=|B|) A B`` and ``sel case {A} case {B} dflt {C}`` as
``sel case(|A|) case(|B|) dflt(|C|) A B C``. Errors raise :class:`AppearError` naming
the element and the line of the function text.
"""

from __future__ import annotations

import re

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.ops import VALID, Op, env_signature, form
from appear_cli.iccmax.calc.tokenizer import Tokenizer


def _is_number(tok: str) -> bool:
    c = tok[:1]
    return c.isdigit() or c == "." or (c == "-" and tok[1:2] != "I")


#: C99 ``strtod``'s forms: hexadecimal (``0x1F``, ``0x1.8p3``), inf / infinity / nan[(...)],
#: decimal with an optional exponent (only when digits follow the ``e``).
_HEX = re.compile(r"[+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][+-]?[0-9]+)?")
_SPECIAL = re.compile(r"[+-]?(?:infinity|inf|nan(?:\([0-9A-Za-z_]*\))?)", re.IGNORECASE)
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _strtod(tok: str) -> float:
    """C ``strtod`` (``CIccFuncTokenizer::GetValue``): the value of the longest leading part
    of ``tok`` that is a number, 0 if none. So ``1.2.3`` is 1.2, ``1e`` is 1, ``0x1F`` is
    31, ``1_0`` is 1 (Python's ``float`` would take the underscore), ``.`` and ``-`` are 0."""
    m = _HEX.match(tok)
    if m:
        text = m.group(0)
        sign = -1.0 if text[0] == "-" else 1.0
        body = text.lstrip("+-")
        if "p" not in body.lower():
            body += "p0"
        try:
            return sign * float.fromhex(body)
        except OverflowError:
            return sign * float("inf")
    m = _SPECIAL.match(tok)
    if m:
        text = m.group(0).lower()
        sign = -1.0 if text[0] == "-" else 1.0
        return float("nan") if "nan" in text else sign * float("inf")
    m = _DECIMAL.match(tok)
    return float(m.group(0)) if m else 0.0


#: Most operations of one function (if / else / sel / case / dflt included); 3 times those
#: of the largest ICC test profile, so that any function parses in a few seconds.
MAX_OPS = 1 << 17


def _sig(tok: str) -> str:
    return tok[:4]


def parse_function(text: str, where: str) -> list[Op]:
    """Parse a whole function ``{ ... }`` (``ParseFuncDef``) into its flat operation list.

    Parameters
    ----------
    text : str
        The flattened function text (:func:`~appear_cli.iccmax.calc.flatten.flatten`).
    where : str
        The profile's location, for errors.

    Returns
    -------
    list of Op
        The operations, ``if`` / ``sel`` blocks laid out as the reference does.

    Raises
    ------
    AppearError
        A syntax error, naming the line of the function.
    """
    scan = Tokenizer(text, refs=False, where=where)
    first = scan.next()
    if first != "{":
        raise AppearError("calculator function must start with '{'", where=where)
    ops: list[Op] = []
    _block(scan, ops, where)
    if scan.next() is not None:
        raise AppearError(f"text after the end of the calculator function near line {scan.line()}: "
                          f"{scan.token!r}", where=where)
    if not ops:
        raise AppearError("empty calculator function", where=where)
    return ops


#: Deepest nesting of if / sel blocks accepted (the stack of the reference's recursive
#: parser is the limit there; here it keeps recursion far from Python's limit).
MAX_NESTING = 100


def _block(scan: Tokenizer, out: list[Op], where: str, level: int = 0) -> None:
    """Parse operations up to the matching ``}`` (the opening ``{`` already read)."""
    if level > MAX_NESTING:
        raise AppearError(f"if / sel blocks nested more than {MAX_NESTING} deep "
                          f"(line {scan.line()})", where=where)
    while True:
        tok = scan.next()
        if tok is None:
            raise AppearError("calculator function ends before its closing '}'", where=where)
        line = scan.line()
        if tok == "}":
            return
        if len(out) >= MAX_OPS or scan.ops >= MAX_OPS:
            raise AppearError(f"calculator function of more than {MAX_OPS:,} operations "
                              f"(line {line})", where=where)
        scan.ops += 1
        if tok == "{":
            raise AppearError(f"unexpected '{{' at line {line}", where=where)
        if _is_number(tok):
            with np.errstate(over="ignore"):        # 1e39 becomes inf, as float32 in C
                value = float(np.float32(_strtod(tok)))
            out.append(Op("data", num=value, line=line))
            continue
        if tok[:1] == "[":
            raise AppearError(f"unexpected argument list {tok!r} at line {line}", where=where)
        sig = _sig(tok)
        if sig == "if":
            body = _sub_block(scan, where, "if", level)
            save = scan.pos
            nxt = scan.next()
            if nxt is not None and _sig(nxt) == "else":
                other = _sub_block(scan, where, "else", level)
                out.append(Op("if", size=len(body), line=line))
                out.append(Op("else", size=len(other), line=line))
                out.extend(body)
                out.extend(other)
            else:
                scan.pos = save
                out.append(Op("if", size=len(body), line=line))
                out.extend(body)
            continue
        if sig == "sel":
            out.append(Op("sel", line=line))
            bodies = []
            count = 0
            while True:
                save = scan.pos
                nxt = scan.next()
                s = _sig(nxt) if nxt is not None else ""
                if s == "case":
                    body = _sub_block(scan, where, "case", level)
                    out.append(Op("case", size=len(body), line=scan.line()))
                    bodies.append(body)
                    count += 1
                elif count and s == "dflt":
                    body = _sub_block(scan, where, "dflt", level)
                    out.append(Op("dflt", size=len(body), line=scan.line()))
                    bodies.append(body)
                    break
                else:
                    scan.pos = save
                    break
            for body in bodies:
                out.extend(body)
            continue
        f = form(sig)
        if f is None:
            if sig in VALID:      # else / case / dflt out of place
                raise AppearError(f"'{sig}' without its 'if' or 'sel' at line {line}", where=where)
            raise AppearError(f"unknown operation {tok!r} at line {line}", where=where)
        kind, i1, i2 = f
        if kind == "env":
            save = scan.pos
            arg = scan.next(no_refs=True)
            if arg is None or len(arg) < 2 or arg[0] not in "[(" or arg[-1] not in "])":
                scan.pos = save
                raise AppearError(f"env without a (name) argument at line {line}", where=where)
            out.append(Op("env", size=env_signature(arg[1:-1]), line=line))
            continue
        if kind == "none":
            out.append(Op(sig, line=line))
            continue
        if sig in ("rotl", "rotr"):
            save = scan.pos
            arg = scan.next(no_refs=True)
            scan.pos = save
            if arg is None or arg[:1] not in "[(":
                # The reference's own XML writer drops the argument of rotl/rotr
                # (SIccCalcOp::Describe), so a bare rotl/rotr means an argument was lost; the
                # ICC's binary originals of such functions are invalid. Refuse it.
                raise AppearError(f"'{sig}' needs an explicit (n,positions) argument (line {line})",
                                  where=where)
        idx = scan.index(i1, i2)
        if idx is None:
            raise AppearError(f"calculator function ends inside {tok!r} at line {line}", where=where)
        v1, v2 = idx
        if kind in ("pop", "red", "sub", "vec"):
            v2 = 0
        out.append(Op(sig, v1=v1, v2=v2, line=line))


def _sub_block(scan: Tokenizer, where: str, what: str, level: int) -> list[Op]:
    tok = scan.next()
    if tok != "{":
        raise AppearError(f"'{what}' must be followed by a {{ block }} (line {scan.line()})",
                          where=where)
    body: list[Op] = []
    _block(scan, body, where, level + 1)
    return body
