"""Calculator operations: the op table read by the parser, validator, tracer and runtime.

Each operation is stored as the reference stores it (``SIccCalcOp``): a signature and two
16-bit fields ``v1``, ``v2`` holding *count minus an offset* (``in(0,3)`` is v1 = 0,
v2 = 2; ``sum(3)`` is v1 = 1), a float32 for constants, and a ``size`` for the bodies of
``if``/``else``/``case``/``dflt`` and the signature of ``env``.

:data:`OPS` maps every signature to one :class:`OpDef` (what the reference's
``CIccCalcOpMgr`` map of ``IIccOpDef`` objects does): its argument form for the parser
(``ParseFuncDef``), ``used`` / ``pushed`` (``ArgsUsed`` / ``ArgsPushed``) for the validator,
``describe`` (``SIccCalcOp::Describe``, the text of the trace format) and the ``kernel``
builder of the runtime (:mod:`.kernels`). Adding an operation is one entry here. The
operation set is the one of the seed's Appendix A.3 (and the iccMAX specification's
Annex F).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import numpy as np

from appear_cli.iccmax.calc import kernels as K


@dataclass(frozen=True)
class OpDef:
    """One operation of the table.

    ``form`` is ``ParseFuncDef``'s argument form ``(kind, init1, init2)``:
    chan ``(first,count)``; copy ``(n,t)``; pop ``(n)``; red ``(n)`` with n >= 2; sub: a
    sub-element index; vec ``[n]``; none: no argument; env ``(sig)``; control and data are
    laid out by the parser itself. ``used(op, subs)`` / ``pushed(op, subs)`` are the stack
    values taken and left; ``kernel(op, ctx)`` builds the runtime function
    ``f(state, depth) -> depth`` (None for control and constants, which the runtime lays
    out itself); ``fold`` says whether an operation whose inputs are all known constants
    may be computed once at compile time (pure stack arithmetic: not channels, memory,
    environment or sub-elements, which the compiler handles by their own rules).

    Parameters
    ----------
    name : str
        The operation's four-character signature (``add``, ``tget``, ...).
    family : str
        Its group in the table (unary, binary, channel, control, ...).
    form : tuple or None
        ``ParseFuncDef``'s argument form, as above.
    used, pushed : callable
        ``(op, subs) -> int``: ``ArgsUsed`` / ``ArgsPushed``.
    describe : callable
        ``op -> str``: ``Describe``, the trace's operation column.
    kernel : callable or None
        ``(op, ctx) -> f(state, depth) -> depth``, the runtime function's builder.
    fold : bool
        Constant folding allowed.
    """

    name: str
    family: str
    form: tuple | None
    used: Callable
    pushed: Callable
    describe: Callable
    kernel: Callable | None = None
    fold: bool = True


OPS: dict[str, OpDef] = {}


def _sub(subs, index):
    if subs is None or index >= len(subs):
        return None
    return subs[index]


def _n(k: int) -> Callable:
    return lambda op, subs: k


def _add(name, family, form, used, pushed, describe, kernel=None, fold=True):
    OPS[name] = OpDef(name, family, form, used, pushed, describe, kernel, fold)


# -- describe helpers (SIccCalcOp::Describe) -------------------------------------------

def _d_plain(op):
    return op.sig


def _d_chan(op):
    return f"{op.sig}[{op.v1}]" if not op.v2 else f"{op.sig}[{op.v1},{op.v2 + 1}]"


def _d_sub(op):
    return f"{op.sig}({op.v1})"


def _d_copy(op):
    if not op.v2:
        return f"{op.sig}({op.v1 + 1})" if op.v1 else op.sig
    return f"{op.sig}({op.v1 + 1},{op.v2 + 1})"


def _d_two(op):
    return f"{op.sig}({op.v1 + 1},{op.v2 + 1})"


def _d_red(op):
    return f"{op.sig}({op.v1 + 2})" if op.v1 else op.sig


def _d_vec(op):
    return f"{op.sig}[{op.v1 + 1}]" if op.v1 else op.sig


# -- the table -------------------------------------------------------------------------

_add("data", "constant", None, _n(0), _n(1), lambda op: _g(op.num, 8))
for _name in ("pi", "+INF", "-INF", "NaN"):
    _add(_name, "constant", ("none", 0, 0), _n(0), _n(1), _d_plain, K.k_const)
_add("env", "environment", ("env", 0, 0), _n(0), _n(2),
     lambda op: f"env({env_name(op.size)})", K.k_env, fold=False)

_add("in", "channel", ("chan", 0, 1), _n(0), lambda op, s: op.v2 + 1, _d_chan, K.k_move, False)
_add("out", "channel", ("chan", 0, 1), lambda op, s: op.v2 + 1, _n(0), _d_chan, K.k_move, False)
_add("tget", "memory", ("chan", 0, 1), _n(0), lambda op, s: op.v2 + 1, _d_chan, K.k_move, False)
_add("tput", "memory", ("chan", 0, 1), lambda op, s: op.v2 + 1, _n(0), _d_chan, K.k_move, False)
_add("tsav", "memory", ("chan", 0, 1), lambda op, s: op.v2 + 1, lambda op, s: op.v2 + 1,
     _d_chan, K.k_move, False)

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


def _sub_in(op, subs):
    e = _sub(subs, op.v1)
    return e.n_in if e is not None else 0


def _sub_out(op, subs):
    e = _sub(subs, op.v1)
    return e.n_out if e is not None else 0


for _name in SUB_TYPES:
    _add(_name, "sub-element", ("sub", 0, 0), _sub_in, _sub_out, _d_sub, K.k_sub, False)

_add("pop", "stack", ("pop", 1, 0), lambda op, s: op.v1 + 1, _n(0),
     lambda op: f"pop({op.v1 + 1})", K.k_pop)
_add("copy", "stack", ("copy", 1, 1), lambda op, s: op.v1 + 1,
     lambda op, s: (op.v1 + 1) * (op.v2 + 2), _d_copy, K.k_copy)
_add("posd", "stack", ("copy", 1, 1), lambda op, s: op.v1 + 1,
     lambda op, s: op.v1 + 2 + op.v2, _d_copy, K.k_posd)
for _name in ("rotl", "rotr"):
    # the reference's Describe prints no argument for rotl / rotr
    _add(_name, "stack", ("copy", 1, 1), lambda op, s: op.v1 + 1, lambda op, s: op.v1 + 1,
         _d_plain, K.k_rot)
_add("flip", "stack", ("red", 2, 0), lambda op, s: op.v1 + 2, lambda op, s: op.v1 + 2,
     _d_red, K.k_flip)
_add("solv", "matrix", ("copy", 1, 1), lambda op, s: (op.v1 + 1) * (op.v2 + 1) + (op.v1 + 1),
     lambda op, s: (op.v2 + 1) + 1, _d_two, K.k_solv)
_add("tran", "matrix", ("copy", 1, 1), lambda op, s: (op.v1 + 1) * (op.v2 + 1),
     lambda op, s: (op.v1 + 1) * (op.v2 + 1), _d_two, K.k_tran)
for _name in ("sum", "prod", "min", "max", "and", "or"):
    _add(_name, "sequence", ("red", 2, 0), lambda op, s: op.v1 + 2, _n(1), _d_red, K.k_reduce)

for _name in K.UNARY_FUNCS:
    _add(_name, "unary", ("vec", 1, 0), lambda op, s: op.v1 + 1, lambda op, s: op.v1 + 1,
         _d_vec, K.k_unary)
for _name in K.BINARY_FUNCS:
    _add(_name, "binary", ("vec", 1, 0), lambda op, s: (op.v1 + 1) * 2,
         lambda op, s: op.v1 + 1, _d_vec, K.k_binary)
for _name in ("ctop", "ptoc"):
    _add(_name, "binary", ("vec", 1, 0), lambda op, s: (op.v1 + 1) * 2,
         lambda op, s: (op.v1 + 1) * 2, _d_vec, K.k_coords)
for _name in K.SCALAR_FUNCS:
    _add(_name, "scalar", ("vec", 1, 0), lambda op, s: op.v1 + 2, lambda op, s: op.v1 + 1,
         _d_vec, K.k_scalar)
for _name in ("tLab", "tXYZ"):
    _add(_name, "triple", ("vec", 1, 0), lambda op, s: (op.v1 + 1) * 3,
         lambda op, s: (op.v1 + 1) * 3, _d_vec, K.k_coords)

#: Structure operations (laid out by the parser, run by the runtime's branch logic).
CONTROL = ("if", "else", "sel", "case", "dflt")
for _name in CONTROL:
    _add(_name, "control", None, _n(1) if _name in ("if", "sel") else _n(0), _n(0), _d_plain,
         fold=False)

#: Families, derived from the table (for tests and documentation).
UNARY = tuple(n for n, d in OPS.items() if d.family == "unary")
BINARY = tuple(n for n, d in OPS.items() if d.family == "binary")
SCALAR = tuple(n for n, d in OPS.items() if d.family == "scalar")
TRIPLE = tuple(n for n, d in OPS.items() if d.family == "triple")
#: Every valid signature (the reference's ``SIccCalcOp::IsValidOp``).
VALID = frozenset(OPS)


def form(name: str) -> tuple[str, int, int] | None:
    """The parser's argument form of an operation (None for unknown, control and data).

    Parameters
    ----------
    name : str
        The operation's signature.

    Returns
    -------
    tuple or None
        ``(kind, init1, init2)`` (:class:`OpDef`).
    """
    d = OPS.get(name)
    return d.form if d is not None else None


@dataclass
class Op:
    """One operation (``SIccCalcOp``).

    Parameters
    ----------
    sig : str
        The signature.
    v1, v2 : int
        The argument fields (channel / index and count, as the form stores them).
    num : float
        The float32 value of a constant.
    size : int
        The body length (if / else / case / dflt) or the env signature.
    extra : int
        The select layout (``InitSelectOp``).
    line : int or None
        The line in the function text, for messages.
    """

    sig: str
    v1: int = 0
    v2: int = 0
    num: float = 0.0          # float32 value of a constant
    size: int = 0             # body length (if/else/case/dflt) or env signature
    extra: int = 0            # select layout (InitSelectOp)
    line: int | None = None   # line in the function text, for messages

    def args_used(self, subs) -> int:
        """``SIccCalcOp::ArgsUsed``: the stack values the operation takes.

        Parameters
        ----------
        subs
            The element's sub-elements (their channel counts decide for sub operations).

        Returns
        -------
        int
            The count (0 for an unknown operation).
        """
        d = OPS.get(self.sig)
        return d.used(self, subs) if d is not None else 0

    def args_pushed(self, subs) -> int:
        """``SIccCalcOp::ArgsPushed``: the stack values the operation leaves.

        Parameters
        ----------
        subs
            As :meth:`args_used`.

        Returns
        -------
        int
            The count (0 for an unknown operation).
        """
        d = OPS.get(self.sig)
        return d.pushed(self, subs) if d is not None else 0

    def describe(self) -> str:
        """``SIccCalcOp::Describe`` (the operation column of the trace format)."""
        d = OPS.get(self.sig)
        return d.describe(self) if d is not None else self.sig


def _g(value: float, digits: int) -> str:
    """C's ``%.<digits>g`` for a float (nan / inf spelled as glibc does)."""
    v = float(value)
    if v != v:
        return "-nan" if np.signbit(v) else "nan"
    if v in (float("inf"), float("-inf")):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def env_signature(text: str) -> int:
    """Signature of ``env(...)``: 1-4 characters padded with spaces, or 8 hex digits.

    Parameters
    ----------
    text : str
        The argument's text.

    Returns
    -------
    int
        The 32-bit signature (``sscanf("%x")`` of the leading hex digits for 8 characters).
    """
    if len(text) == 8:   # sscanf("%x"): the leading hex digits
        m = re.match(r"[0-9a-fA-F]*", text).group(0)
        return int(m, 16) if m else 0
    raw = text[:4].encode("latin-1", errors="replace").ljust(4, b" ")
    return int.from_bytes(raw, "big")


def env_name(sig: int) -> str:
    """The text of an env signature, the inverse of :func:`env_signature`.

    Its characters (trailing spaces dropped) when printable, else 8 hex digits.

    Parameters
    ----------
    sig : int
        A 32-bit signature.

    Returns
    -------
    str
        The name.
    """
    raw = int(sig).to_bytes(4, "big")
    if all(32 <= b < 127 for b in raw):
        return raw.decode("ascii").rstrip(" ")
    return f"{sig:08x}"


#: Signatures of ``env(true)`` and ``env(ndef)``.
ENV_TRUE = env_signature("true")
ENV_NDEF = env_signature("ndef")
