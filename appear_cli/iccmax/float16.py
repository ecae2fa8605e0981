"""Half floats (float16) as the ICC reference converts them, for the engine and the codec.

Shared by the engine and the binary codec.

The reference stores float16 values (``ExtCLutElement`` / sampled curves with
``StorageType`` 1, ``float16NumberType``, spectral ranges) through ``icFtoF16`` and reads
them back through ``icF16toF`` (``IccProfLib/IccUtil.cpp``). ``icFtoF16`` is not IEEE
round-to-nearest-even, which numpy's ``astype(np.float16)`` is: it truncates the float32
mantissa to 10 bits and adds one when bit 12 (the first dropped bit) is set, so a value
exactly half-way between two half floats is rounded *away from zero*, not to even (the
carry into the exponent gives the next binade, or infinity). Besides: float32 subnormals
become a signed zero, results below the smallest half subnormal round the same way at
bit ``13 - exp``, overflow is a signed infinity, every NaN is 0xFE00. ``icF16toF`` is exact.

The conformance kit's README does not list this rounding among the reference's quirks, so
it is the behaviour to match: an XML's values are rounded here exactly as the reference's
``iccFromXml`` writes them into the binary, and the XML and its binary run to the same bit
(``mcs/18ChanWithSpots-MVIS/mcs_i80`` has one such tie).
"""

from __future__ import annotations

import numpy as np


def to_f16_bits(values) -> np.ndarray:
    """Values -> uint16 half-float patterns the way ``icFtoF16`` makes them.

    Parameters
    ----------
    values : array_like
        The values, any shape; first rounded to float32 (``icFloat32Number``).

    Returns
    -------
    ndarray
        The uint16 bit patterns, of the shape of ``values`` (ties rounded away from zero,
        as the module's documentation describes).
    """
    v = np.ascontiguousarray(values, dtype=np.float32)
    flt = v.view(np.uint32).astype(np.int64)
    sgn = (flt >> 16) & 0x8000
    fexp = flt & 0x7F800000
    mnt = flt & 0x007FFFFF
    exp = (fexp >> 23) - 127 + 15
    out = np.zeros(v.shape, dtype=np.int64)
    # normalised results: 10 mantissa bits, plus one when bit 12 is set (may carry on)
    norm = (exp > 0) & (exp < 0x1F)
    normal = sgn | (np.clip(exp, 0, 31) << 10) | (mnt >> 13)
    normal = normal + ((mnt & 0x1000) != 0)
    out = np.where(norm, normal, out)
    # overflow to a signed infinity
    out = np.where(exp >= 0x1F, sgn | 0x7C00, out)
    # underflow to a half subnormal (the hidden bit included, rounded on the first dropped bit)
    sh = np.clip(14 - exp, 0, 40)
    full = mnt | 0x00800000
    sub = np.where(14 - exp > 24, 0, (full >> np.clip(sh, 0, 31)) +
                   ((full >> np.clip(13 - exp, 0, 31)) & 1))
    out = np.where(exp <= 0, sgn | sub, out)
    # float32 zero / subnormal -> signed zero; inf; NaN
    out = np.where(fexp == 0, sgn, out)
    out = np.where((fexp == 0x7F800000) & (mnt == 0), sgn | 0x7C00, out)
    out = np.where((fexp == 0x7F800000) & (mnt != 0), 0xFE00, out)
    out = np.where((flt & 0x7FFFFFFF) == 0, flt >> 16, out)
    return (out & 0xFFFF).astype(np.uint16)


def from_f16_bits(bits) -> np.ndarray:
    """uint16 half-float patterns -> float32 (``icF16toF``: exact; NaN stays NaN).

    Parameters
    ----------
    bits : array_like
        The uint16 bit patterns, any shape.

    Returns
    -------
    ndarray
        float32 values of the same shape.
    """
    return np.asarray(bits, dtype=np.uint16).view(np.float16).astype(np.float32)


def round_f16(values) -> np.ndarray:
    """Values as a float16 store holds them: ``icF16toF(icFtoF16((float)v))``, float32.

    Parameters
    ----------
    values : array_like
        As :func:`to_f16_bits`.

    Returns
    -------
    ndarray
        float32 values of the same shape.
    """
    return from_f16_bits(to_f16_bits(values))
