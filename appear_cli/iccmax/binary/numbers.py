"""Number encodings of binary profiles, rounded exactly as the ICC reference rounds them.

- s15Fixed16 / u16Fixed16 / u8Fixed8: the value is first a float32 (``icFloatNumber``), then
  scaled in double and rounded half away from zero (``icDtoF``, ``icDtoUF``, ``icDtoUCF``,
  ``icRoundOffset``), clipped to the type's range; read back as ``(float)(n / 65536.0)``.
- float16: ``icFtoF16`` rounds the mantissa half up on bit 12 (not to even as IEEE and numpy
  do), flushes float32 subnormals to a signed zero and writes every NaN as 0xFE00.
- Text: numbers in XML are parsed as the C library's ``atof`` (:func:`atof`), then cast.
- :func:`fmt_float` prints a float32 with the fewest digits that read back to the same
  float32, so XML written by :func:`appear_cli.iccmax.binary.decode` converts back to the same
  bytes.
"""

from __future__ import annotations

import math
import re

import numpy as np

from appear_cli.iccmax.float16 import from_f16_bits, to_f16_bits


def _round_offset(v: float) -> int:
    return int(v - 0.5) if v < 0 else int(v + 0.5)


def f32(v: float) -> float:
    """``v`` rounded to float32 (as a Python float).

    Parameters
    ----------
    v : float
        Any value a float32 can be made from.

    Returns
    -------
    float
        The nearest float32, as ``(icFloatNumber)v``.
    """
    return float(np.float32(v))


def _clipped(v: float, lo: float, hi: float) -> float:
    """The value as the reference stores it before scaling: float32, NaN as 0, clipped."""
    x = f32(v)
    return min(max(0.0 if math.isnan(x) else x, lo), hi)


def to_s15f16(v: float) -> int:
    """``icDtoF((icFloatNumber)v)`` as an unsigned 32-bit pattern.

    Parameters
    ----------
    v : float
        The value; NaN is 0, clipped to [-32768, 32767].

    Returns
    -------
    int
        The s15Fixed16 bits, rounded half away from zero (``icRoundOffset``).
    """
    return _round_offset(_clipped(v, -32768.0, 32767.0) * 65536.0) & 0xFFFFFFFF


def from_s15f16(n: int) -> float:
    """An s15Fixed16 bit pattern read back as the reference reads it, ``(float)(n / 65536.0)``.

    Parameters
    ----------
    n : int
        The unsigned 32-bit pattern (or the signed value).

    Returns
    -------
    float
        The value, rounded to float32.
    """
    if n >= 1 << 31:
        n -= 1 << 32
    return f32(n / 65536.0)


def to_u16f16(v: float) -> int:
    """``icDtoUF``: unsigned 16.16.

    Parameters
    ----------
    v : float
        The value; NaN is 0, clipped to [0, 65535].

    Returns
    -------
    int
        The u16Fixed16 bits, rounded as :func:`to_s15f16`.
    """
    return _round_offset(_clipped(v, 0.0, 65535.0) * 65536.0) & 0xFFFFFFFF


def from_u16f16(n: int) -> float:
    """A u16Fixed16 bit pattern read back, ``(float)(n / 65536.0)``.

    Parameters
    ----------
    n : int
        The unsigned 32-bit pattern.

    Returns
    -------
    float
        The value, rounded to float32.
    """
    return f32(n / 65536.0)


def to_u8f8(v: float) -> int:
    """``icDtoUCF``: unsigned 8.8, the product rounded to float32 first.

    Parameters
    ----------
    v : float
        As :func:`to_u16f16`, clipped to [0, 255] instead.

    Returns
    -------
    int
        The u8Fixed8 bits (16 bits), rounded as :func:`to_s15f16`.
    """
    return _round_offset(f32(_clipped(v, 0.0, 255.0) * 256.0)) & 0xFFFF


def from_u8f8(n: int) -> float:
    """A u8Fixed8 bit pattern read back, ``(float)(n / 256.0)``.

    Parameters
    ----------
    n : int
        The unsigned 16-bit pattern.

    Returns
    -------
    float
        The value, rounded to float32.
    """
    return f32(n / 256.0)


#: ``icFtoF16`` / ``icF16toF``: one implementation, shared with the engine (``float16.py``).
float_to_f16 = to_f16_bits
f16_to_float = from_f16_bits


_ATOF = re.compile(r"\s*([-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan))",
                   re.IGNORECASE)


def atof(text: str | None) -> float:
    """The number C's ``atof`` reads at the start of ``text`` (0.0 when there is none).

    Parameters
    ----------
    text : str or None
        The text; leading white space is skipped, what follows the number ignored.

    Returns
    -------
    float
        The number (``inf``, ``infinity`` and ``nan`` read as C reads them).
    """
    m = _ATOF.match(text or "")
    return float(m.group(1)) if m else 0.0


def atoi(text: str | None) -> int:
    """The integer C's ``atoi`` reads at the start of ``text`` (0 when there is none).

    Parameters
    ----------
    text : str or None
        As :func:`atof`.

    Returns
    -------
    int
        The integer.
    """
    m = re.match(r"\s*([-+]?\d+)", text or "")
    return int(m.group(1)) if m else 0


def fmt_float(v: float) -> str:
    """A float32 printed with the fewest digits that read back to the same float32.

    Parameters
    ----------
    v : float
        The value (taken as float32).

    Returns
    -------
    str
        Integers without a point, ``-0``, ``nan``, ``inf`` / ``-inf``; positional notation
        for magnitudes in [1e-5, 1e16), else scientific.
    """
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v) and abs(v) < 1e15:
        return str(int(v)) if not (v == 0 and math.copysign(1, v) < 0) else "-0"
    return np.format_float_positional(np.float32(v), unique=True, trim="-") \
        if 1e-5 <= abs(v) < 1e16 else np.format_float_scientific(np.float32(v), unique=True,
                                                                  trim="-")


def fmt_floats(values) -> str:
    """float32 values, space separated, each with 9 significant digits.

    ``%.9g`` is always enough to read back the same float32; trailing zeros are dropped.
    NaN is ``nan``; infinities are ``1e39`` / ``-1e39``, which overflow to them. One
    C-level format per value: this is the hot loop of
    :func:`~appear_cli.iccmax.binary.decode`.

    Parameters
    ----------
    values : array_like
        The values, any shape (flattened, taken as float32).

    Returns
    -------
    str
        The numbers separated by single spaces.
    """
    v = np.asarray(values, dtype=np.float32).ravel()
    with np.errstate(all="ignore"):
        d = v.astype(np.float64).tolist()
    text = ("%.9g " * len(d) % tuple(d))[:-1]    # one format call: 2.5x a join of each
    if "inf" in text:   # the reference's array parser reads no "inf"; 1e39 overflows to it
        text = " ".join("1e39" if t == "inf" else "-1e39" if t == "-inf" else t
                        for t in text.split(" "))
    return text


_TOKEN = re.compile(r"[0-9.+\-ena]+")
_PREFIX = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _token_value(tok: str) -> float:
    if tok.startswith(("nan", "-nan")):
        return float("nan")
    m = _PREFIX.match(tok)
    return float(m.group(0)) if m else 0.0


def parse_numbers(text: str | None, cap: int | None = None) -> np.ndarray:
    """Numbers of an XML text as ``CIccXmlArrayType::ParseText`` reads them (float64).

    A number is a run of the characters ``0-9 . + - e n a``; anything else separates
    numbers; each run is read by ``atof`` (``nan`` / ``-nan`` give NaN).

    Parameters
    ----------
    text : str or None
        The element's text (``#QNAN`` removed first).
    cap : int or None, optional
        The most numbers accepted; None: no limit.

    Returns
    -------
    ndarray, shape (n,)
        The numbers as float64.

    Raises
    ------
    ValueError
        More than ``cap`` numbers.
    """
    text = (text or "").replace("#QNAN", "")
    tokens = _TOKEN.findall(text)
    if cap is not None and len(tokens) > cap:
        raise ValueError(f"{len(tokens)} numbers exceed the cap of {cap}")
    try:
        return np.array(tokens, dtype=np.float64) if tokens else np.zeros(0)
    except ValueError:
        return np.array([_token_value(t) for t in tokens], dtype=np.float64)
