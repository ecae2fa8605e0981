"""Calculator operations: the op table, argument forms, stack use, and descriptions.

Each operation is stored as the reference stores it (``SIccCalcOp``): a signature and two
16-bit fields ``v1``, ``v2`` holding *count minus an offset* (``in(0,3)`` is v1 = 0,
v2 = 2; ``sum(3)`` is v1 = 1), a float32 for constants, and a ``size`` for the bodies of
``if``/``else``/``case``/``dflt`` and the signature of ``env``. ``args_used`` /
``args_pushed`` are the reference's ``ArgsUsed`` / ``ArgsPushed``; ``describe`` is
``SIccCalcOp::Describe`` (the text of the trace format). The operation set is the one of
the seed's Appendix A.3 (and the iccMAX specification's Annex F).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

#: Argument forms of ``ParseFuncDef``: name -> (kind, init1, init2).
#:  chan: ``(first,count)``; copy: ``(n,t)``; pop: ``(n)``; red: ``(n)`` with n >= 2;
#:  sub: sub-element index; vec: ``[n]``; none: no argument; env: ``(sig)``.
_FORMS: dict[str, tuple[str, int, int]] = {}
for _n in ("in", "out", "tget", "tput", "tsav"):
    _FORMS[_n] = ("chan", 0, 1)
for _n in ("copy", "rotl", "rotr", "posd", "solv", "tran"):
    _FORMS[_n] = ("copy", 1, 1)
_FORMS["pop"] = ("pop", 1, 0)
for _n in ("flip", "sum", "prod", "min", "max", "and", "or"):
    _FORMS[_n] = ("red", 2, 0)
for _n in ("curv", "mtx", "clut", "tint", "tJab", "fJab", "calc", "elem"):
    _FORMS[_n] = ("sub", 0, 0)
#: Vector operations: ``op[n]`` acts on n values (or n pairs / triples).
UNARY = ("sq", "sqrt", "cb", "cbrt", "sign", "abs", "trnc", "flor", "ceil", "rond",
         "rnum", "neg", "exp", "log", "ln", "sin", "cos", "tan", "asin", "acos", "atan",
         "not")
BINARY = ("add", "sub", "mul", "div", "mod", "pow", "atn2", "lt", "le", "eq", "neq",
          "near", "ge", "gt", "vmin", "vmax", "vand", "vor", "ctop", "ptoc")
SCALAR = ("gama", "sadd", "ssub", "smul", "sdiv")
TRIPLE = ("tLab", "tXYZ")
for _n in UNARY + BINARY + SCALAR + TRIPLE:
    _FORMS[_n] = ("vec", 1, 0)
_FORMS["env"] = ("env", 0, 0)
for _n in ("pi", "+INF", "-INF", "NaN"):
    _FORMS[_n] = ("none", 0, 0)

#: Structure operations (handled by the parser).
CONTROL = ("if", "else", "sel", "case", "dflt")
#: Every valid signature (the reference's ``SIccCalcOp::IsValidOp``).
VALID = frozenset(list(_FORMS) + list(CONTROL) + ["data"])
#: Sub-element operation -> the element types it accepts (``CIccMpeCalculator::GetElem``).
SUB_TYPES = {
    "curv": ("CurveSetElement",),
    "mtx": ("MatrixElement",),
    "clut": ("CLutElement", "ExtCLutElement"),
    "tint": ("TintArrayElement",),
    "tJab": ("XYZToJabElement",),
    "fJab": ("JabToXYZElement",),
    "calc": ("CalculatorElement",),
    "elem": None,
}


def form(name: str) -> tuple[str, int, int] | None:
    return _FORMS.get(name)


@dataclass
class Op:
    """One operation (``SIccCalcOp``)."""

    sig: str
    v1: int = 0
    v2: int = 0
    num: float = 0.0          # float32 value of a constant
    size: int = 0             # body length (if/else/case/dflt) or env signature
    extra: int = 0            # select layout (InitSelectOp)
    line: int | None = None   # line in the function text, for messages

    # -- stack use: SIccCalcOp::ArgsUsed / ArgsPushed ---------------------------------

    def args_used(self, subs) -> int:
        s, v1, v2 = self.sig, self.v1, self.v2
        if s in ("data", "pi", "+INF", "-INF", "NaN", "in", "tget", "env"):
            return 0
        if s in SUB_TYPES:
            e = _sub(subs, v1)
            return e.n_in if e is not None else 0
        if s in ("out", "tput", "tsav"):
            return v2 + 1
        if s in ("copy", "rotl", "rotr", "posd", "pop"):
            return v1 + 1
        if s == "solv":
            return (v1 + 1) * (v2 + 1) + (v1 + 1)
        if s == "tran":
            return (v1 + 1) * (v2 + 1)
        if s in ("flip", "sum", "prod", "min", "max", "and", "or"):
            return v1 + 2
        if s in SCALAR:
            return v1 + 2
        if s in BINARY:
            return (v1 + 1) * 2
        if s in UNARY:
            return v1 + 1
        if s in TRIPLE:
            return (v1 + 1) * 3
        if s in ("if", "sel"):
            return 1
        return 0

    def args_pushed(self, subs) -> int:
        s, v1, v2 = self.sig, self.v1, self.v2
        if s in ("out", "tput", "pop", "if", "sel"):
            return 0
        if s in ("data", "pi", "+INF", "-INF", "NaN"):
            return 1
        if s == "env":
            return 2
        if s in ("in", "tget", "tsav"):
            return v2 + 1
        if s in SUB_TYPES:
            e = _sub(subs, v1)
            return e.n_out if e is not None else 0
        if s == "copy":
            return (v1 + 1) * (v2 + 2)
        if s in ("rotl", "rotr"):
            return v1 + 1
        if s == "flip":
            return v1 + 2
        if s == "posd":
            return v1 + 2 + v2
        if s == "solv":
            return (v2 + 1) + 1
        if s == "tran":
            return (v1 + 1) * (v2 + 1)
        if s in ("sum", "prod", "min", "max", "and", "or"):
            return 1
        if s in ("ctop", "ptoc"):
            return (v1 + 1) * 2
        if s in BINARY or s in SCALAR or s in UNARY:
            return v1 + 1
        if s in TRIPLE:
            return (v1 + 1) * 3
        return 0

    # -- text ------------------------------------------------------------------------

    def describe(self) -> str:
        """``SIccCalcOp::Describe`` (the operation column of the trace format)."""
        s, v1, v2 = self.sig, self.v1, self.v2
        if s == "data":
            return _g(self.num, 8)
        if s in ("in", "out", "tget", "tput", "tsav"):
            return f"{s}[{v1}]" if not v2 else f"{s}[{v1},{v2 + 1}]"
        if s == "env":
            return f"env({env_name(self.size)})"
        if s in SUB_TYPES:
            return f"{s}({v1})"
        if s == "pop":
            return f"pop({v1 + 1})"
        if s in ("solv", "tran"):
            return f"{s}({v1 + 1},{v2 + 1})"
        if s in ("copy", "posd"):
            if not v2:
                return f"{s}({v1 + 1})" if v1 else s
            return f"{s}({v1 + 1},{v2 + 1})"
        if s in ("flip", "sum", "prod", "min", "max", "and", "or"):
            return f"{s}({v1 + 2})" if v1 else s
        if s in UNARY or s in BINARY or s in SCALAR or s in TRIPLE:
            return f"{s}[{v1 + 1}]" if v1 else s
        return s


def _sub(subs, index):
    if subs is None or index >= len(subs):
        return None
    return subs[index]


def _g(value: float, digits: int) -> str:
    """C's ``%.<digits>g`` for a float (nan / inf spelled as glibc does)."""
    v = float(value)
    if v != v:
        return "-nan" if np.signbit(v) else "nan"
    if v in (float("inf"), float("-inf")):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def env_signature(text: str) -> int:
    """Signature of ``env(...)``: 1-4 characters padded with spaces, or 8 hex digits."""
    if len(text) == 8:   # sscanf("%x"): the leading hex digits
        m = re.match(r"[0-9a-fA-F]*", text).group(0)
        return int(m, 16) if m else 0
    raw = text[:4].encode("latin-1", errors="replace").ljust(4, b" ")
    return int.from_bytes(raw, "big")


def env_name(sig: int) -> str:
    raw = int(sig).to_bytes(4, "big")
    if all(32 <= b < 127 for b in raw):
        return raw.decode("ascii").rstrip(" ")
    return f"{sig:08x}"
