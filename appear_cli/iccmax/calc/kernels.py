"""Array kernels of the calculator operations, with the reference's float32 semantics.

Every kernel works on float32 arrays of stack slots ``(n, pixels)``. Rules (see
``IccMpeCalc.cpp``; the seed's Appendix A.3 describes each operation):

- ``+ - * /``, ``sum``, ``prod``, ``sq``, ``cb``, ``smul`` ... are float32 arithmetic, in the
  reference's order (``sum`` adds left to right).
- ``pow``, ``gama``, ``exp``, ``log``, ``ln``, ``sin`` ... are computed in float64 and
  rounded to float32: that is what glibc's correctly rounded ``powf``/``expf``/``sinf`` give.
- ``cbrt`` and the cube root of ``tLab`` are glibc's (not correctly rounded) ``cbrtf``, the
  one implementation shared with the PCS code (:mod:`appear_cli.iccmax.float32`).
- Conversions to ``int`` (``trnc``, ``rond``, ``mod``, ``sel``) follow x86: NaN, infinities
  and values outside the int32 range become INT_MIN.
- ``min``/``max`` keep the reference's NaN behaviour (``a < b ? a : b`` for two operands, a
  running comparison for more); ``eq``/``neq``/``rnum`` compare NaN by bit pattern against
  the canonical quiet NaN as the reference's ``memcmp`` does.

The operations are tables (:data:`ELEMENTWISE`, the reductions, the moves between the stack
and memory, the coordinate conversions), and every kernel builder gives the one skeleton
:func:`stack_kernel` a body working in place on the top slots.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.float32 import cbrtf, cubeth, icubeth

F32 = np.float32
INT_MIN = np.float32(-2147483648.0)
#: Bit pattern of std::numeric_limits<float>::quiet_NaN().
QNAN_BITS = np.uint32(0x7FC00000)
PI32 = np.float32(np.pi)


def _numpydoc(params, returns):
    """A decorator appending numpydoc ``Parameters`` and ``Returns`` sections to a docstring.

    One text for the many functions of this module that take and give the same things (the
    float32 maps, the bit tests, the kernel builders), written once.

    Parameters
    ----------
    params : sequence of tuple
        ``(names, type, description)`` per entry (names ``"a, b"`` for two alike).
    returns : tuple
        ``(type, description)`` of the result.

    Returns
    -------
    callable
        The decorator: it gives back the function, its docstring extended.
    """
    text = "\n\n    Parameters\n    ----------\n"
    text += "".join(f"    {names} : {kind}\n        {what}\n" for names, kind, what in params)
    text += f"\n    Returns\n    -------\n    {returns[0]}\n        {returns[1]}\n    "

    def extend(fn):
        fn.__doc__ = (fn.__doc__ or "").rstrip() + text
        return fn
    return extend


#: The sections of a float32 -> float32 map of stack values.
_float32_map = _numpydoc([("a", "numpy.ndarray", "float32 values.")],
                         ("numpy.ndarray", "float32."))
#: What a bit-pattern test returns.
_BOOL = ("numpy.ndarray", "bool.")


def to_int(x: np.ndarray) -> np.ndarray:
    """C ``(int)x`` on x86 for float arrays (truncation; invalid -> INT_MIN), as float64.

    Parameters
    ----------
    x : array_like of float
        Stack values to convert, any shape (NaN, inf and out-of-range give INT_MIN).

    Returns
    -------
    numpy.ndarray
        float64 integers (no negative zero).
    """
    x = np.asarray(x, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(x) & (x > -2147483649.0) & (x < 2147483648.0)
        out = np.where(ok, np.trunc(np.where(ok, x, 0.0)), -2147483648.0)
    return out + 0.0          # an int has no negative zero: (int)-0.3 is 0, read back as +0


def via64(fn, x: np.ndarray) -> np.ndarray:
    """Apply a float64 function and round to float32 (libm float functions).

    Parameters
    ----------
    fn : callable
        A numpy function of float64 arrays.
    x : numpy.ndarray
        float32 values.

    Returns
    -------
    numpy.ndarray
        float32.
    """
    with np.errstate(all="ignore"):
        return fn(x.astype(np.float64)).astype(F32)


def pow_ref(a, b) -> np.ndarray:
    """C's ``pow`` on doubles (glibc's ``powf`` gives the same after rounding to float32).

    numpy's ``power`` takes shortcuts when the exponent is a single scalar broadcast over
    the base (stride 0: a constant exponent, or the one operand of ``gama`` on a single
    pixel): for 0.5 it takes ``sqrt``, so pow(-inf, 0.5) would be NaN instead of +inf and
    pow(-0, 0.5) -0 instead of +0. Both operands are therefore given at full shape.

    Parameters
    ----------
    a, b : array_like
        Base and exponent, taken as float64.

    Returns
    -------
    numpy.ndarray
        float64 a ** b.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    shape = np.broadcast_shapes(a.shape, b.shape)
    if a.shape != shape:
        a = np.broadcast_to(a, shape)
    if b.shape != shape or b.strides != a.strides:
        b = np.ascontiguousarray(np.broadcast_to(b, shape))
        a = np.ascontiguousarray(a)
    with np.errstate(all="ignore"):
        return np.power(a, b)


@_numpydoc([("x", "numpy.ndarray", "Values, taken as float32.")], _BOOL)
def is_qnan(x: np.ndarray) -> np.ndarray:
    """Whether each value is the reference's quiet NaN, bit for bit (:data:`QNAN_BITS`)."""
    return np.ascontiguousarray(x, dtype=F32).view(np.uint32) == QNAN_BITS


@_numpydoc([("a, b", "numpy.ndarray", "Values, taken as float32.")], _BOOL)
def same_bits(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether ``a`` and ``b`` are the same float32 bit patterns (how ``eq`` / ``ne`` compare quiet NaNs)."""
    return (np.ascontiguousarray(a, dtype=F32).view(np.uint32)
            == np.ascontiguousarray(b, dtype=F32).view(np.uint32))


@_float32_map
def round_ref(a: np.ndarray) -> np.ndarray:
    """``rond``: (int)(a - 0.5) for a < 0 else (int)(a + 0.5), in double."""
    a64 = a.astype(np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(a64 < 0.0, to_int(a64 - 0.5), to_int(a64 + 0.5)).astype(F32)


@_float32_map
def sign_ref(a):
    """``sign``: -1, 0 or 1 (NaN gives 0, as C's comparisons do)."""
    return np.where(a < 0, F32(-1.0), np.where(a > 0, F32(1.0), F32(0.0))).astype(F32)


@_float32_map
def abs_ref(a):
    """``abs`` as C's ``a < 0 ? -a : a`` (-0 and NaN kept as they are)."""
    return np.where(a < 0, -a, a)


@_float32_map
def rnum(a):
    """``rnum``: 1 for a number, 0 for an infinity or the quiet NaN."""
    bad = np.isinf(a) | is_qnan(a)
    return np.where(bad, F32(0.0), F32(1.0)).astype(F32)


# -- the element-wise operations: one table ---------------------------------------------

def _flag(test):
    """The operation giving 1.0 where ``test`` holds and 0.0 elsewhere (comparisons, logic)."""
    return lambda *x: test(*x).astype(F32)


def _pick(better):
    """C's ``better(a, b) ? a : b``: NaN and equal operands give ``b`` (``vmin``, ``min``, ...)."""
    return lambda a, b: np.where(better(a, b), a, b)


def _libm(fn):
    """A float function of libm: computed in float64, rounded to float32 (:func:`via64`)."""
    return lambda a: via64(fn, a)


def _equal(a, b):
    """``eq``: equal values, or the quiet NaN against its own bit pattern (``memcmp``)."""
    return (a == b) | (is_qnan(a) & same_bits(a, b))


def _mod(a, b):
    """``mod``: a - (int)(a / b) * b in float32, the quotient truncated as x86 does."""
    return (a - to_int(a / b).astype(F32) * b).astype(F32)


#: In-place float32 ufuncs of the four arithmetic operations.
ARITH = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide}

#: Unary operations on float32 slots: name -> f(a).
_UNARY = {
    "sq": lambda a: a * a, "sqrt": np.sqrt, "cb": lambda a: a * a * a, "cbrt": cbrtf,
    "sign": sign_ref, "abs": abs_ref, "trnc": lambda a: to_int(a).astype(F32),
    "flor": np.floor, "ceil": np.ceil, "rond": round_ref, "rnum": rnum, "neg": np.negative,
    "exp": _libm(np.exp), "log": _libm(np.log10), "ln": _libm(np.log), "sin": _libm(np.sin),
    "cos": _libm(np.cos), "tan": _libm(np.tan), "asin": _libm(np.arcsin),
    "acos": _libm(np.arccos), "atan": _libm(np.arctan),
    "not": _flag(lambda a: ~(a >= F32(0.5))),
}
#: Binary operations on float32 slots ``a`` (lower) and ``b`` (upper): name -> f(a, b).
_BINARY = {
    **ARITH, "mod": _mod, "pow": lambda a, b: pow_ref(a, b).astype(F32),
    "atn2": lambda a, b: np.arctan2(b.astype(np.float64), a.astype(np.float64)).astype(F32),
    "lt": _flag(np.less), "le": _flag(np.less_equal), "eq": _flag(_equal),
    "neq": _flag(lambda a, b: ~_equal(a, b)),
    "near": _flag(lambda a, b: np.abs((a - b).astype(np.float64)) < 1.0e-5),
    "ge": _flag(np.greater_equal), "gt": _flag(np.greater),
    "vmin": _pick(np.less), "vmax": _pick(np.greater),
    "vand": _flag(lambda a, b: (a >= 0.5) & (b >= 0.5)),
    "vor": _flag(lambda a, b: (a >= 0.5) | (b >= 0.5)),
}
#: Slots ``a`` (c, n) with one operand ``p`` (n,) per pixel: name -> f(a, p).
_SCALAR = {"gama": lambda a, p: pow_ref(a, p).astype(F32), "sadd": np.add,
           "ssub": np.subtract, "smul": np.multiply, "sdiv": np.divide}
#: Every element-wise operation: name -> its function of float32 operands.
ELEMENTWISE = {**_UNARY, **_BINARY, **_SCALAR}


def elementwise(sig: str, *operands: np.ndarray) -> np.ndarray:
    """An element-wise operation on float32 slots (:data:`ELEMENTWISE`).

    Parameters
    ----------
    sig : str
        The operation: unary (``sq``, ``sqrt``, ``cbrt``, ``abs``, ``sin``, ...), binary
        (``add``, ``sub``, ``pow``, ``lt``, ``eq``, ...) or scalar (``gama``, ``sadd``, ...).
    *operands : numpy.ndarray
        float32 operands: ``a``; ``a, b`` of one shape (lower, upper); or (c, n) values ``a``
        and the (n,) operand ``p`` per pixel.

    Returns
    -------
    numpy.ndarray
        float32 results.
    """
    with np.errstate(all="ignore"):
        return ELEMENTWISE[sig](*operands)


def ctop(a1: np.ndarray, a2: np.ndarray):
    """Cartesian to polar: radius sqrtf(a2*a2 + a1*a1), angle in degrees [0, 360).

    Parameters
    ----------
    a1, a2 : numpy.ndarray
        float32 x and y.

    Returns
    -------
    tuple
        float32 radius and angle.
    """
    with np.errstate(all="ignore"):
        r = np.sqrt(a2 * a2 + a1 * a1)
        h = np.arctan2(a2.astype(np.float64), a1.astype(np.float64)).astype(F32) * F32(180.0) / PI32
        h = np.where(h < F32(0.0), h + F32(360.0), h).astype(F32)
    return r, h


def ptoc(a1: np.ndarray, a2: np.ndarray):
    """Polar (radius, degrees) to Cartesian.

    Parameters
    ----------
    a1, a2 : numpy.ndarray
        float32 radius and angle in degrees.

    Returns
    -------
    tuple
        float32 x and y.
    """
    with np.errstate(all="ignore"):
        ang = a2 * PI32 / F32(180.0)
        return (a1 * via64(np.cos, ang)).astype(F32), (a1 * via64(np.sin, ang)).astype(F32)


def to_lab(x, y, z):
    """``tLab``: XYZ (already divided by the white) to L*a*b* (reference formula).

    Parameters
    ----------
    x, y, z : numpy.ndarray
        float32 X/Xn, Y/Yn, Z/Zn.

    Returns
    -------
    tuple
        float32 L*, a*, b*.
    """
    a1, a2, a3 = cubeth(x), cubeth(y), cubeth(z)
    with np.errstate(all="ignore"):
        L = (116.0 * a2.astype(np.float64) - 16.0).astype(F32)
        A = (500.0 * (a1 - a2).astype(np.float64)).astype(F32)
        B = (200.0 * (a2 - a3).astype(np.float64)).astype(F32)
    return L, A, B


def to_xyz(L, a, b):
    """``tXYZ``: L*a*b* to XYZ relative to the white (reference formula, clipped).

    Parameters
    ----------
    L, a, b : numpy.ndarray
        float32 L*, a*, b*.

    Returns
    -------
    tuple
        float32 X/Xn, Y/Yn, Z/Zn (:func:`~appear_cli.iccmax.float32.icubeth`).
    """
    with np.errstate(all="ignore"):
        fy = ((L + F32(16.0)) / F32(116.0)).astype(F32)
        fx = (a.astype(np.float64) / 500.0 + fy).astype(F32)
        fz = (fy.astype(np.float64) - b.astype(np.float64) / 200.0).astype(F32)
    return icubeth(fx), icubeth(fy), icubeth(fz)


def solve(mtx: np.ndarray, y: np.ndarray, r: int, c: int):
    """``solv``: per pixel, x with M x = y (M r x c row-major); (x, ok flag).

    3x3 systems are inverted (singular -> zeros, flag 0) as the reference does; other shapes
    are solved in the least-squares sense.

    Parameters
    ----------
    mtx : numpy.ndarray
        (r * c, n) matrix entries per pixel, row-major.
    y : numpy.ndarray
        (r, n) right-hand sides.
    r, c : int
        The matrix's rows and columns.

    Returns
    -------
    tuple
        ``(x, ok)``: (c, n) float32 solutions and the per-pixel flag (1.0 solved, 0.0 not).
    """
    n = mtx.shape[1]
    M = mtx.T.reshape(n, r, c).astype(np.float64)
    Y = y.T.astype(np.float64)
    x = np.zeros((n, c))
    ok = np.zeros(n, dtype=bool)
    with np.errstate(all="ignore"):
        if r == c:
            det = np.linalg.det(M)
            good = np.isfinite(det) & (np.abs(det) > 1e-30)
            if good.any():
                x[good] = np.linalg.solve(M[good], Y[good][..., None])[..., 0]
                ok = good
        else:
            finite = np.isfinite(M).all(axis=(1, 2)) & np.isfinite(Y).all(axis=1)
            if finite.any():
                pinv = np.linalg.pinv(M[finite])
                x[finite] = np.einsum("nij,nj->ni", pinv, Y[finite])
                ok = finite
    return x.T.astype(F32), ok.astype(F32)


# -- names of the element-wise families (the op table's entries) ----------------------

UNARY_FUNCS = tuple(_UNARY)
BINARY_FUNCS = tuple(_BINARY)
SCALAR_FUNCS = tuple(_SCALAR)
#: The canonical quiet NaN (``std::numeric_limits<float>::quiet_NaN()``).
QNAN = np.array([QNAN_BITS], dtype=np.uint32).view(F32)[0]
CONSTANTS = {"pi": PI32, "+INF": F32(np.inf), "-INF": F32(-np.inf), "NaN": QNAN}


# -- kernel builders -------------------------------------------------------------------

def stack_kernel(take: int, give: int, body=None):
    """The runtime function of an operation taking the top ``take`` values and leaving ``give``.

    The one skeleton of every kernel: ``body`` works in place on the window of the
    ``max(take, give)`` slots from the first value taken (rows ``0 .. take - 1`` hold the
    values taken, bottom first; rows ``0 .. give - 1`` receive the values left); the depth
    moves by ``give - take``. The runtime runs kernels with floating-point warnings off.

    Parameters
    ----------
    take, give : int
        Values taken from and left on the stack.
    body : callable or None
        ``body(state, window)``, or None when the operation only moves the depth.

    Returns
    -------
    callable
        ``f(state, depth) -> depth`` on a :class:`~appear_cli.iccmax.calc.runtime.State`.
    """
    net = give - take
    if body is None:
        return lambda st, d: d + net
    span = max(take, give)

    def f(st, d):
        body(st, st.S[d - take:d - take + span])
        return d + net
    return f


_builder = _numpydoc(
    [("op", "Op", "The operation (its argument fields, as the op table reads them)."),
     ("ctx", "Program", "The program being compiled (temporary map, sub-elements).")],
    ("callable", "``f(state, depth) -> depth`` on a "
                 ":class:`~appear_cli.iccmax.calc.runtime.State` (:func:`stack_kernel`)."))


@_builder
def k_const(op, ctx):
    """Push a named constant (``pi``, ``+INF``, ``-INF``, ``NaN``).

    The constant operation (``pi``, ``+INF``, ``-INF``, ``NaN``); the function pushes one value.
    """
    v = CONSTANTS[op.sig]

    def body(st, W):
        W[0] = v
    return stack_kernel(0, 1, body)


def env_value(sig: int, env) -> tuple:
    """``CIccOpDefEnvVar``: (value, 1) when set, (0, 0) otherwise; true -> (1, 1).

    Parameters
    ----------
    sig : int
        The variable's signature (:func:`~appear_cli.iccmax.calc.ops.env_signature`).
    env : dict or None
        The environment table: signature -> value.

    Returns
    -------
    tuple
        ``(value, set flag)``.
    """
    from appear_cli.iccmax.calc.ops import ENV_NDEF, ENV_TRUE
    if sig == ENV_TRUE:
        return F32(1.0), F32(1.0)
    if sig == ENV_NDEF:
        return F32(0.0), F32(0.0)
    if env is not None and sig in env:
        return F32(env[sig]), F32(1.0)
    return F32(0.0), F32(0.0)


@_builder
def k_env(op, ctx):
    """Push an environment variable's value and its 'set' flag (``env``).

    The ``env`` operation: its signature in ``size``; the function pushes the value and the flag.
    """
    sig = op.size

    def body(st, W):
        W[0], W[1] = env_value(sig, st.env)
    return stack_kernel(0, 2, body)


#: Moves between the stack and the channels or temporary memory: operation -> (the
#: :class:`~appear_cli.iccmax.calc.runtime.State` array, values pushed from it, values
#: left on the stack after writing it).
_MOVES = {"in": ("I", True, False), "tget": ("T", True, False),
          "out": ("O", False, False), "tput": ("T", False, False), "tsav": ("T", False, True)}


@_builder
def k_move(op, ctx):
    """Move values between the stack and channels or memory (``in``, ``out``, ``tget``, ``tput``, ``tsav``).

    The operation: first channel or slot ``v1``, ``v2 + 1`` of them; ``in`` / ``tget`` push
    them, ``out`` / ``tput`` pop into them, ``tsav`` copies the top values, leaving them.
    """
    mem, load, keep = _MOVES[op.sig]
    a = ctx.tbase[op.v1] if mem == "T" else op.v1
    c = op.v2 + 1
    if load:
        def body(st, W):
            W[...] = getattr(st, mem)[a:a + c]
        return stack_kernel(0, c, body)

    def body(st, W):
        getattr(st, mem)[a:a + c] = W
    return stack_kernel(c, c if keep else 0, body)


@_builder
def k_sub(op, ctx):
    """Run a sub-element on the top values (``curv``, ``mtx``, ``clut``, ``elem``, ...).

    The sub-element operation: the sub-element's index in ``v1``; the function replaces the inputs by the outputs.
    """
    elem = ctx.subs[op.v1]
    ni, no = elem.n_in, elem.n_out
    into = getattr(elem, "apply_into", None)
    if into is not None:
        ctx.need_scratch(no)

    def body(st, W):
        X = W[:ni]
        if into is not None and st.scratch is not None:
            y = into(X, st.scratch[:no, :st.n])        # no fresh allocation per block
        else:
            y = elem.apply_cf(np.ascontiguousarray(X), st.env, st.tracer)
        W[:no] = y
    return stack_kernel(ni, no, body)


@_builder
def k_pop(op, ctx):
    """Drop the top values (``pop``).

    The ``pop`` operation: ``v1 + 1`` values; the function pops them.
    """
    return stack_kernel(op.v1 + 1, 0)


@_builder
def k_copy(op, ctx):
    """Repeat the top values (``copy(n,t)``).

    The ``copy`` operation: ``v1 + 1`` values, ``v2 + 1`` times; the function pushes the copies.
    """
    c, t = op.v1 + 1, op.v2 + 1

    def body(st, W):
        for k in range(1, t + 1):
            W[k * c:(k + 1) * c] = W[:c]
    return stack_kernel(c, c * (t + 1), body)


@_builder
def k_posd(op, ctx):
    """Push copies of values below the top (``posd(n,t)``).

    The ``posd`` operation: ``v1 + 1`` values from ``v2 + 1`` below the top; the function pushes the copies.
    """
    c, t = op.v1 + 1, op.v2 + 1

    def body(st, W):
        W[c:] = W[0]
    return stack_kernel(c, c + t, body)


def _reorder(c: int, order):
    """The kernel putting the top ``c`` values in ``order`` (None: as they are)."""
    if order is None:
        return stack_kernel(c, c)

    def body(st, W):
        W[...] = W[order]
    return stack_kernel(c, c, body)


@_builder
def k_flip(op, ctx):
    """Reverse the order of the top values (``flip``).

    The ``flip`` operation: ``v1 + 2`` values; the depth stays unchanged.
    """
    c = op.v1 + 2
    return _reorder(c, list(range(c - 1, -1, -1)))


@_builder
def k_rot(op, ctx):
    """Rotate the top values (``rotl`` / ``rotr``).

    The ``rotl`` / ``rotr`` operation: ``v1 + 1`` values by ``v2 + 1``; the depth stays unchanged.
    """
    c = op.v1 + 1
    pos = op.v2 + 1
    nxt = pos % c if op.sig == "rotl" else (c - pos % c) % c
    return _reorder(c, [(j + nxt) % c for j in range(c)])


@_builder
def k_tran(op, ctx):
    """Transpose the matrix on top of the stack (``tran``).

    The ``tran`` operation: a ``(v1 + 1) x (v2 + 1)`` matrix; the depth stays unchanged.
    """
    r, c = op.v1 + 1, op.v2 + 1
    perm = [j * c + k for k in range(c) for j in range(r)]
    return _reorder(r * c, perm if r > 1 and c > 1 else None)


@_builder
def k_solv(op, ctx):
    """Solve M x = y per pixel (``solv``, :func:`solve`).

    The ``solv`` operation: M is ``(v1 + 1) x (v2 + 1)``; the function leaves x and the flag.
    """
    r, c = op.v1 + 1, op.v2 + 1

    def body(st, W):
        x, ok = solve(W[:r * c], W[r * c:], r, c)
        W[:c] = x
        W[c] = ok
    return stack_kernel(r * c + r, c + 1, body)


def _fold(ufunc):
    """``sum`` / ``prod``: float32 arithmetic from left to right, into the first value."""
    def body(st, W):
        acc = W[0]
        for x in W[1:]:
            ufunc(acc, x, out=acc)
    return body


def _extreme(better):
    """``min`` / ``max``: ``a < b ? a : b`` for two values, a running comparison for more."""
    pick = _pick(better)

    def body(st, W):
        if len(W) == 2:
            W[0] = pick(W[0], W[1])
        else:
            mv = W[0].copy()
            for x in W[1:]:
                mv = pick(x, mv)
            W[0] = mv
    return body


def _all(st, W):
    """``and``: the reference breaks on s < 0.5, so NaN counts as true."""
    W[0] = (~(W < F32(0.5)).any(axis=0)).astype(F32)


def _any(st, W):
    """``or``: the reference breaks on s >= 0.5, so NaN counts as false."""
    W[0] = (W >= F32(0.5)).any(axis=0).astype(F32)


#: The sequence reductions: operation -> ``body(state, window)`` leaving one value.
_REDUCTIONS = {"sum": _fold(np.add), "prod": _fold(np.multiply),
               "min": _extreme(np.less), "max": _extreme(np.greater),
               "and": _all, "or": _any}


@_builder
def k_reduce(op, ctx):
    """Reduce the top values to one (``sum``, ``prod``, ``min``, ``max``, ``and``, ``or``).

    The sequence operation: ``v1 + 2`` values; the function leaves one value.
    """
    return stack_kernel(op.v1 + 2, 1, _REDUCTIONS[op.sig])


@_builder
def k_unary(op, ctx):
    """An element-wise unary operation on the top vector (:func:`elementwise`).

    The unary operation: ``v1 + 1`` values; the depth stays unchanged.
    """
    c = op.v1 + 1
    fn = _UNARY[op.sig]

    def body(st, W):
        W[...] = fn(W)
    return stack_kernel(c, c, body)


@_builder
def k_binary(op, ctx):
    """An element-wise binary operation on the top two vectors (:func:`elementwise`).

    The binary operation: vectors of ``v1 + 1`` values; the function leaves one vector.
    """
    c = op.v1 + 1
    ufunc = ARITH.get(op.sig)
    if ufunc is not None:
        def body(st, W):
            lo = W[:c]
            ufunc(lo, W[c:], out=lo)
    else:
        fn = _BINARY[op.sig]

        def body(st, W):
            W[:c] = fn(W[:c], W[c:])
    return stack_kernel(2 * c, c, body)


@_builder
def k_scalar(op, ctx):
    """A vector with one scalar operand (``gama``, ``sadd``, ..., :func:`elementwise`).

    The scalar operation: ``v1 + 1`` values and the operand; the function leaves the values.
    """
    c = op.v1 + 1
    fn = _SCALAR[op.sig]

    def body(st, W):
        W[:c] = fn(W[:c], W[c])
    return stack_kernel(c + 1, c, body)


#: Coordinate conversions in place: operation -> (function, coordinates).
_COORDS = {"ctop": (ctop, 2), "ptoc": (ptoc, 2), "tLab": (to_lab, 3), "tXYZ": (to_xyz, 3)}


@_builder
def k_coords(op, ctx):
    """Convert coordinates in place (``ctop`` / ``ptoc`` on pairs, ``tLab`` / ``tXYZ`` on triples).

    Cartesian to polar or back (:func:`ctop`, :func:`ptoc`), XYZ to L*a*b* or back
    (:func:`to_lab`, :func:`to_xyz`): ``v1 + 1`` pairs or triples, one vector per
    coordinate; the depth stays unchanged.
    """
    c = op.v1 + 1
    fn, k = _COORDS[op.sig]

    def body(st, W):
        for j, v in enumerate(fn(*(W[i * c:(i + 1) * c] for i in range(k)))):
            W[j * c:(j + 1) * c] = v
    return stack_kernel(k * c, k * c, body)


# -- kernels with a constant operand (built by the compiler's constant folding) ---------

def k_scalar_const(sig: str, c: int, p) -> object:
    """``<p> gama(c)`` and friends with the constant ``p`` folded in.

    x^2, x^3 as products, exact in float32 / double. The slot of ``p`` is not read (it
    need not be written); the function leaves ``c`` values (depth - 1).

    Parameters
    ----------
    sig : str
        ``gama``, ``sadd``, ``ssub``, ``smul`` or ``sdiv``.
    c : int
        The values operated on.
    p : float
        The constant operand.

    Returns
    -------
    callable
        ``f(state, depth) -> depth``.
    """
    p = F32(p)
    if sig != "gama":
        ufunc = ARITH[sig[1:]]

        def body(st, W):
            lo = W[:c]
            ufunc(lo, p, out=lo)
    elif p == F32(1.0):
        body = None
    elif p == F32(2.0):
        def body(st, W):
            lo = W[:c]
            np.multiply(lo, lo, out=lo)
    elif p == F32(3.0):
        def body(st, W):
            x = W[:c].astype(np.float64)
            W[:c] = (x * x * x).astype(F32)
    else:
        def body(st, W):
            W[:c] = pow_ref(W[:c], np.float64(p)).astype(F32)
    return stack_kernel(c + 1, c, body)


def k_arith_const(sig: str, c: int, consts, const_first: bool):
    """``add``/``sub``/``mul``/``div`` of ``c`` values where one operand is known constants.

    The constant rows are never written.

    Parameters
    ----------
    sig : str
        ``add``, ``sub``, ``mul`` or ``div``.
    c : int
        The values of each operand.
    consts : array_like
        The constant operand's ``c`` values.
    const_first : bool
        The constants are the lower operand (``2 x sub`` is 2 - x).

    Returns
    -------
    callable
        ``f(state, depth) -> depth``.
    """
    ufunc = ARITH[sig]
    col = np.asarray(consts, dtype=F32)[:, None]

    if const_first:
        def body(st, W):
            ufunc(col, W[c:], out=W[:c])
    else:
        def body(st, W):
            lo = W[:c]
            ufunc(lo, col, out=lo)
    return stack_kernel(2 * c, c, body)
