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
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.float32 import cbrtf, cubeth, icubeth

F32 = np.float32
INT_MIN = np.float32(-2147483648.0)
#: Bit pattern of std::numeric_limits<float>::quiet_NaN().
QNAN_BITS = np.uint32(0x7FC00000)
PI32 = np.float32(np.pi)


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


def is_qnan(x: np.ndarray) -> np.ndarray:
    """Whether each value is the reference's quiet NaN, bit for bit (:data:`QNAN_BITS`).

    Parameters
    ----------
    x : numpy.ndarray
        Values, taken as float32.

    Returns
    -------
    numpy.ndarray
        bool.
    """
    return np.ascontiguousarray(x, dtype=F32).view(np.uint32) == QNAN_BITS


def same_bits(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether ``a`` and ``b`` are the same float32 bit patterns (how ``eq`` / ``ne`` compare quiet NaNs).

    Parameters
    ----------
    a, b : numpy.ndarray
        Values, taken as float32.

    Returns
    -------
    numpy.ndarray
        bool.
    """
    return (np.ascontiguousarray(a, dtype=F32).view(np.uint32)
            == np.ascontiguousarray(b, dtype=F32).view(np.uint32))


def _log10(x):
    return np.log10(x)


def round_ref(a: np.ndarray) -> np.ndarray:
    """``rond``: (int)(a - 0.5) for a < 0 else (int)(a + 0.5), in double.

    Parameters
    ----------
    a : numpy.ndarray
        float32 values.

    Returns
    -------
    numpy.ndarray
        float32.
    """
    a64 = a.astype(np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(a64 < 0.0, to_int(a64 - 0.5), to_int(a64 + 0.5)).astype(F32)


def sign_ref(a):
    """``sign``: -1, 0 or 1 (NaN gives 0, as C's comparisons do).

    Parameters
    ----------
    a : numpy.ndarray
        float32 values.

    Returns
    -------
    numpy.ndarray
        float32.
    """
    return np.where(a < 0, F32(-1.0), np.where(a > 0, F32(1.0), F32(0.0))).astype(F32)


def abs_ref(a):
    """``abs`` as C's ``a < 0 ? -a : a`` (-0 and NaN kept as they are).

    Parameters
    ----------
    a : numpy.ndarray
        float32 values.

    Returns
    -------
    numpy.ndarray
        float32.
    """
    return np.where(a < 0, -a, a)


def rnum(a):
    """``rnum``: 1 for a number, 0 for an infinity or the quiet NaN.

    Parameters
    ----------
    a : numpy.ndarray
        float32 values.

    Returns
    -------
    numpy.ndarray
        float32.
    """
    bad = np.isinf(a) | is_qnan(a)
    return np.where(bad, F32(0.0), F32(1.0)).astype(F32)


def binary(sig: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise binary operations on float32 slots ``a`` (lower) and ``b`` (upper).

    Parameters
    ----------
    sig : str
        The operation (``add``, ``sub``, ``pow``, ``lt``, ``eq``, ...).
    a, b : numpy.ndarray
        float32 operands of one shape.

    Returns
    -------
    numpy.ndarray
        float32 results.
    """
    with np.errstate(all="ignore"):
        if sig == "add":
            return a + b
        if sig == "sub":
            return a - b
        if sig == "mul":
            return a * b
        if sig == "div":
            return a / b
        if sig == "mod":
            q = (a / b)
            return (a - to_int(q).astype(F32) * b).astype(F32)
        if sig == "pow":
            return pow_ref(a, b).astype(F32)
        if sig == "atn2":
            return np.arctan2(b.astype(np.float64), a.astype(np.float64)).astype(F32)
        if sig == "lt":
            return (a < b).astype(F32)
        if sig == "le":
            return (a <= b).astype(F32)
        if sig == "gt":
            return (a > b).astype(F32)
        if sig == "ge":
            return (a >= b).astype(F32)
        if sig == "eq":
            return ((a == b) | (is_qnan(a) & same_bits(a, b))).astype(F32)
        if sig == "neq":
            return (~((a == b) | (is_qnan(a) & same_bits(a, b)))).astype(F32)
        if sig == "near":
            return (np.abs((a - b).astype(np.float64)) < 1.0e-5).astype(F32)
        if sig == "vmin":
            return np.where(a < b, a, b)
        if sig == "vmax":
            return np.where(a > b, a, b)
        if sig == "vand":
            return ((a >= 0.5) & (b >= 0.5)).astype(F32)
        if sig == "vor":
            return ((a >= 0.5) | (b >= 0.5)).astype(F32)
    raise KeyError(sig)


_UNARY64 = {
    "sqrt": np.sqrt, "exp": np.exp, "log": _log10, "ln": np.log, "sin": np.sin,
    "cos": np.cos, "tan": np.tan, "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan,
    "flor": np.floor, "ceil": np.ceil,
}


def unary(sig: str, a: np.ndarray) -> np.ndarray:
    """Element-wise unary operations on float32 slots.

    Parameters
    ----------
    sig : str
        The operation (``sq``, ``sqrt``, ``cbrt``, ``abs``, ``sin``, ...).
    a : numpy.ndarray
        float32 operands.

    Returns
    -------
    numpy.ndarray
        float32 results.
    """
    with np.errstate(all="ignore"):
        if sig in _UNARY64:
            if sig == "sqrt":
                return np.sqrt(a)
            if sig in ("flor", "ceil"):
                return _UNARY64[sig](a)
            return via64(_UNARY64[sig], a)
        if sig == "sq":
            return a * a
        if sig == "cb":
            return a * a * a
        if sig == "cbrt":
            return cbrtf(a)
        if sig == "sign":
            return sign_ref(a)
        if sig == "abs":
            return abs_ref(a)
        if sig == "trnc":
            return to_int(a).astype(F32)
        if sig == "rond":
            return round_ref(a)
        if sig == "rnum":
            return rnum(a)
        if sig == "neg":
            return -a
        if sig == "not":
            return np.where(a >= F32(0.5), F32(0.0), F32(1.0)).astype(F32)
    raise KeyError(sig)


def scalar(sig: str, a: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``gama``/``sadd``/``ssub``/``smul``/``sdiv``: slots ``a`` with one operand ``p``.

    Parameters
    ----------
    sig : str
        The operation.
    a : numpy.ndarray
        (c, n) float32 values.
    p : numpy.ndarray
        (n,) float32 operand per pixel.

    Returns
    -------
    numpy.ndarray
        (c, n) float32 results.
    """
    with np.errstate(all="ignore"):
        if sig == "gama":
            return pow_ref(a, p).astype(F32)
        if sig == "sadd":
            return a + p
        if sig == "ssub":
            return a - p
        if sig == "smul":
            return a * p
        if sig == "sdiv":
            return a / p
    raise KeyError(sig)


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

UNARY_FUNCS = ("sq", "sqrt", "cb", "cbrt", "sign", "abs", "trnc", "flor", "ceil", "rond",
               "rnum", "neg", "exp", "log", "ln", "sin", "cos", "tan", "asin", "acos",
               "atan", "not")
BINARY_FUNCS = ("add", "sub", "mul", "div", "mod", "pow", "atn2", "lt", "le", "eq", "neq",
                "near", "ge", "gt", "vmin", "vmax", "vand", "vor")
SCALAR_FUNCS = ("gama", "sadd", "ssub", "smul", "sdiv")
#: In-place float32 ufuncs of the four arithmetic operations.
ARITH = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide}
#: The canonical quiet NaN (``std::numeric_limits<float>::quiet_NaN()``).
QNAN = np.array([QNAN_BITS], dtype=np.uint32).view(F32)[0]
CONSTANTS = {"pi": PI32, "+INF": F32(np.inf), "-INF": F32(-np.inf), "NaN": QNAN}


# -- kernel builders -------------------------------------------------------------------

_BUILDER_DOC = """

    Parameters
    ----------
    op : Op
        The operation (its argument fields, as the op table reads them).
    ctx : Program
        The program being compiled (temporary map, sub-elements).

    Returns
    -------
    callable
        ``f(state, depth) -> depth`` on a :class:`~appear_cli.iccmax.calc.runtime.State`.
    """


def _builder(fn):
    """Give a kernel builder ``fn(op, ctx)`` the Parameters / Returns sections all of them share."""
    fn.__doc__ = (fn.__doc__ or "").rstrip() + _BUILDER_DOC
    return fn


@_builder
def k_const(op, ctx):
    """Push a named constant (``pi``, ``+INF``, ``-INF``, ``NaN``).

    The constant operation (``pi``, ``+INF``, ``-INF``, ``NaN``); the function pushes one value.
    """
    v = CONSTANTS[op.sig]

    def f(st, d):
        st.S[d] = v
        return d + 1
    return f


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

    def f(st, d):
        v, ok = env_value(sig, st.env)
        st.S[d] = v
        st.S[d + 1] = ok
        return d + 2
    return f


@_builder
def k_in(op, ctx):
    """Push input channels (``in(first,count)``).

    The ``in`` operation: first channel ``v1``, ``v2 + 1`` channels; the function pushes the channels.
    """
    a, c = op.v1, op.v2 + 1

    def f(st, d):
        st.S[d:d + c] = st.I[a:a + c]
        return d + c
    return f


@_builder
def k_out(op, ctx):
    """Pop values into output channels (``out(first,count)``).

    The ``out`` operation: first channel ``v1``, ``v2 + 1`` channels; the function pops the channels.
    """
    a, c = op.v1, op.v2 + 1

    def f(st, d):
        st.O[a:a + c] = st.S[d - c:d]
        return d - c
    return f


@_builder
def k_tget(op, ctx):
    """Push temporary memory (``tget``).

    The ``tget`` operation: first slot ``v1``, ``v2 + 1`` slots; the function pushes the slots.
    """
    a, c = ctx.tbase[op.v1], op.v2 + 1

    def f(st, d):
        st.S[d:d + c] = st.T[a:a + c]
        return d + c
    return f


@_builder
def k_tput(op, ctx):
    """Pop values into temporary memory (``tput``).

    The ``tput`` operation: first slot ``v1``, ``v2 + 1`` slots; the function pops into the slots.
    """
    a, c = ctx.tbase[op.v1], op.v2 + 1

    def f(st, d):
        st.T[a:a + c] = st.S[d - c:d]
        return d - c
    return f


@_builder
def k_tsav(op, ctx):
    """Copy the top values into temporary memory, leaving them (``tsav``).

    The ``tsav`` operation: first slot ``v1``, ``v2 + 1`` slots; the depth stays unchanged.
    """
    a, c = ctx.tbase[op.v1], op.v2 + 1

    def f(st, d):
        st.T[a:a + c] = st.S[d - c:d]
        return d
    return f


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

    def f(st, d):
        X = st.S[d - ni:d]
        if into is not None and st.scratch is not None:
            y = into(X, st.scratch[:no, :st.n])        # no fresh allocation per block
        else:
            y = elem.apply_cf(np.ascontiguousarray(X), st.env, st.tracer)
        st.S[d - ni:d - ni + no] = y
        return d - ni + no
    return f


@_builder
def k_pop(op, ctx):
    """Drop the top values (``pop``).

    The ``pop`` operation: ``v1 + 1`` values; the function pops them.
    """
    c = op.v1 + 1
    return lambda st, d: d - c


@_builder
def k_copy(op, ctx):
    """Repeat the top values (``copy(n,t)``).

    The ``copy`` operation: ``v1 + 1`` values, ``v2 + 1`` times; the function pushes the copies.
    """
    c, t = op.v1 + 1, op.v2 + 1

    def f(st, d):
        src = st.S[d - c:d]
        for k in range(t):
            st.S[d + k * c:d + (k + 1) * c] = src
        return d + c * t
    return f


@_builder
def k_posd(op, ctx):
    """Push copies of values below the top (``posd(n,t)``).

    The ``posd`` operation: ``v1 + 1`` values from ``v2 + 1`` below the top; the function pushes the copies.
    """
    c, t = op.v1 + 1, op.v2 + 1

    def f(st, d):
        st.S[d:d + t] = st.S[d - c]
        return d + t
    return f


@_builder
def k_flip(op, ctx):
    """Reverse the order of the top values (``flip``).

    The ``flip`` operation: ``v1 + 2`` values; the depth stays unchanged.
    """
    c = op.v1 + 2

    def f(st, d):
        st.S[d - c:d] = st.S[d - c:d][::-1].copy()
        return d
    return f


@_builder
def k_rot(op, ctx):
    """Rotate the top values (``rotl`` / ``rotr``).

    The ``rotl`` / ``rotr`` operation: ``v1 + 1`` values by ``v2 + 1``; the depth stays unchanged.
    """
    c = op.v1 + 1
    pos = op.v2 + 1
    nxt = pos % c if op.sig == "rotl" else (c - pos % c) % c
    order = [(j + nxt) % c for j in range(c)]

    def f(st, d):
        st.S[d - c:d] = st.S[d - c:d][order]
        return d
    return f


@_builder
def k_tran(op, ctx):
    """Transpose the matrix on top of the stack (``tran``).

    The ``tran`` operation: a ``(v1 + 1) x (v2 + 1)`` matrix; the depth stays unchanged.
    """
    r, c = op.v1 + 1, op.v2 + 1
    perm = [j * c + k for k in range(c) for j in range(r)]

    def f(st, d):
        if r > 1 and c > 1:
            st.S[d - r * c:d] = st.S[d - r * c:d][perm]
        return d
    return f


@_builder
def k_solv(op, ctx):
    """Solve M x = y per pixel (``solv``, :func:`solve`).

    The ``solv`` operation: M is ``(v1 + 1) x (v2 + 1)``; the function leaves x and the flag.
    """
    r, c = op.v1 + 1, op.v2 + 1
    used = r * c + r

    def f(st, d):
        base = d - used
        x, ok = solve(st.S[base:base + r * c], st.S[base + r * c:d], r, c)
        st.S[base:base + c] = x
        st.S[base + c] = ok
        return base + c + 1
    return f


@_builder
def k_sum(op, ctx):
    """Reduce the top values by sum or product (``sum`` / ``prod``).

    The ``sum`` / ``prod`` operation: ``v1 + 2`` values; the function leaves one value.
    """
    c = op.v1 + 2
    ufunc = np.add if op.sig == "sum" else np.multiply

    def f(st, d):
        acc = st.S[d - c]
        for j in range(1, c):
            ufunc(acc, st.S[d - c + j], out=acc)
        return d - c + 1
    return f


@_builder
def k_minmax(op, ctx):
    """Reduce the top values to their minimum or maximum (``min`` / ``max``).

    The ``min`` / ``max`` operation: ``v1 + 2`` values; the function leaves one value.
    """
    c = op.v1 + 2
    lt = op.sig == "min"

    def f(st, d):
        S = st.S
        if c == 2:
            a, b = S[d - 2], S[d - 1]
            S[d - 2] = np.where(a < b, a, b) if lt else np.where(a > b, a, b)
        else:
            mv = S[d - c].copy()
            for j in range(1, c):
                x = S[d - c + j]
                mv = np.where(x < mv, x, mv) if lt else np.where(x > mv, x, mv)
            S[d - c] = mv
        return d - c + 1
    return f


@_builder
def k_andor(op, ctx):
    """Reduce the top values by logical and / or (``and`` / ``or``).

    The ``and`` / ``or`` operation: ``v1 + 2`` values; the function leaves one value.
    """
    c = op.v1 + 2
    is_and = op.sig == "and"

    def f(st, d):
        # the reference breaks on s < 0.5 (and) / s >= 0.5 (or): NaN counts as true
        # for 'and' and as false for 'or'
        if is_and:
            r = ~(st.S[d - c:d] < F32(0.5)).any(axis=0)
        else:
            r = (st.S[d - c:d] >= F32(0.5)).any(axis=0)
        st.S[d - c] = r.astype(F32)
        return d - c + 1
    return f


@_builder
def k_binary(op, ctx):
    """An element-wise binary operation on the top two vectors (:func:`binary`).

    The binary operation: vectors of ``v1 + 1`` values; the function leaves one vector.
    """
    c = op.v1 + 1
    s = op.sig
    ufunc = ARITH.get(s)
    if ufunc is not None:
        def f(st, d):
            lo = st.S[d - 2 * c:d - c]
            ufunc(lo, st.S[d - c:d], out=lo)
            return d - c
        return f

    def f(st, d):
        st.S[d - 2 * c:d - c] = binary(s, st.S[d - 2 * c:d - c], st.S[d - c:d])
        return d - c
    return f


@_builder
def k_polar(op, ctx):
    """Cartesian to polar or back (``ctop`` / ``ptoc``).

    The ``ctop`` / ``ptoc`` operation: ``v1 + 1`` pairs; the depth stays unchanged.
    """
    c = op.v1 + 1
    fn = ctop if op.sig == "ctop" else ptoc

    def f(st, d):
        a, b = fn(st.S[d - 2 * c:d - c], st.S[d - c:d])
        st.S[d - 2 * c:d - c] = a
        st.S[d - c:d] = b
        return d
    return f


@_builder
def k_scalar(op, ctx):
    """A vector with one scalar operand (``gama``, ``sadd``, ..., :func:`scalar`).

    The scalar operation: ``v1 + 1`` values and the operand; the function leaves the values.
    """
    c = op.v1 + 1
    s = op.sig

    def f(st, d):
        st.S[d - c - 1:d - 1] = scalar(s, st.S[d - c - 1:d - 1], st.S[d - 1])
        return d - 1
    return f


@_builder
def k_unary(op, ctx):
    """An element-wise unary operation on the top vector (:func:`unary`).

    The unary operation: ``v1 + 1`` values; the depth stays unchanged.
    """
    c = op.v1 + 1
    s = op.sig

    def f(st, d):
        st.S[d - c:d] = unary(s, st.S[d - c:d])
        return d
    return f


@_builder
def k_triple(op, ctx):
    """XYZ to L*a*b* or back on triples (``tLab`` / ``tXYZ``).

    The ``tLab`` / ``tXYZ`` operation: ``v1 + 1`` triples; the depth stays unchanged.
    """
    c = op.v1 + 1
    fn = to_lab if op.sig == "tLab" else to_xyz

    def f(st, d):
        S = st.S
        x, y, z = fn(S[d - 3 * c:d - 2 * c], S[d - 2 * c:d - c], S[d - c:d])
        S[d - 3 * c:d - 2 * c], S[d - 2 * c:d - c], S[d - c:d] = x, y, z
        return d
    return f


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

    def f(st, d):
        lo = st.S[d - c - 1:d - 1]
        if sig == "gama":
            if p == F32(2.0):
                np.multiply(lo, lo, out=lo)
            elif p == F32(1.0):
                pass
            elif p == F32(3.0):
                x = lo.astype(np.float64)
                lo[...] = (x * x * x).astype(F32)
            else:
                lo[...] = pow_ref(lo, np.float64(p)).astype(F32)
        elif sig == "sadd":
            np.add(lo, p, out=lo)
        elif sig == "ssub":
            np.subtract(lo, p, out=lo)
        elif sig == "smul":
            np.multiply(lo, p, out=lo)
        else:
            np.divide(lo, p, out=lo)
        return d - 1
    return f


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
        def f(st, d):
            lo = st.S[d - 2 * c:d - c]
            ufunc(col, st.S[d - c:d], out=lo)
            return d - c
    else:
        def f(st, d):
            lo = st.S[d - 2 * c:d - c]
            ufunc(lo, col, out=lo)
            return d - c
    return f
