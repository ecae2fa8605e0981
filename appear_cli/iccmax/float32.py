"""Float32 functions of the C library the ICC reference CMM runs on, shared by the engine
and the PCS code.

The reference (DemoIccMAX / iccDEV) takes every cube root through ``ICC_CBRTF``, which is
``cbrtf`` (IccProfLibConf.h): the calculator's ``cbrt`` operation (``CIccOpDefCubeRoot``),
and ``icCubeth`` (IccUtil.cpp), i.e. the f(t) of CIELAB (CIE 15; the seed's Lab PCS, section 2.1)
in the calculator's ``tLab`` and in the CMM's XYZ -> Lab PCS step. The reference here
is linked with glibc 2.36, whose ``cbrtf`` is not correctly rounded, so :func:`cbrtf`
reproduces that algorithm bit for bit rather than rounding the double cube root.

One implementation, two users: :mod:`appear_cli.iccmax.calc.kernels` (``cbrt``, ``tLab``)
and :mod:`appear_cli.iccmax.pcs` (``XYZToLab``). The inverse, ``icICubeth`` (f^-1 of
CIELAB), is :func:`icubeth`, for the calculator's ``tXYZ`` (float32) and the PCS's
Lab -> XYZ (float64) alike.
"""

from __future__ import annotations

import numpy as np

_CBRT2 = 1.2599210498948731648
_SQR_CBRT2 = 1.5874010519681994748
#: Scale of the mantissa's cube root by the exponent's remainder modulo 3 (-2 .. 2).
_CBRT_FACTOR = np.array([1.0 / _SQR_CBRT2, 1.0 / _CBRT2, 1.0, _CBRT2, _SQR_CBRT2])

#: icCubeth's break point and linear segment (7.787... = (29/6)^2 / 3, 16/116).
CUBETH_BREAK = 0.008856
CUBETH_SLOPE = 7.787037037037037037037037037037
CUBETH_OFFSET = 16.0 / 116.0
#: icICubeth's break point, 6/29 (the f value of :data:`CUBETH_BREAK`), as the reference writes it.
ICUBETH_BREAK = 0.20689303448275862068965517241379


def cbrtf(x) -> np.ndarray:
    """Float32 cube root computed as glibc's ``cbrtf`` does (the reference is linked with it).

    glibc's cbrtf (sysdeps/ieee754/flt-32/s_cbrtf.c before 2.41) is not correctly rounded:
    it differs from the rounded double cube root by one float32 step on about 10 % of
    inputs, which shows in Lab at the 1e-5 level. Frexp, a quadratic first guess, one
    Halley step in double, ldexp. Zeros, infinities and NaN come back as ``x + x`` (their
    own value, -0 kept); negative numbers give the real (negative) cube root.

    Parameters
    ----------
    x : array_like
        Values, taken as float32.

    Returns
    -------
    numpy.ndarray
        float32 cube roots, bit for bit glibc's.
    """
    x = np.asarray(x, dtype=np.float32)
    with np.errstate(all="ignore"):
        xm, xe = np.frexp(np.abs(x))
        xm = xm.astype(np.float32)
        xmd = xm.astype(np.float64)
        u = (0.492659620528969547 + (0.697570460207922770 - 0.191502161678719066 * xmd)
             * xmd).astype(np.float32)
        t2 = (u * u * u).astype(np.float32)
        t2d, ud = t2.astype(np.float64), u.astype(np.float64)
        rem = np.fmod(xe, 3).astype(np.int64)  # C's % truncates toward zero
        ym = (ud * (t2d + 2.0 * xmd) / (2.0 * t2d + xmd) * _CBRT_FACTOR[2 + rem]).astype(
            np.float32)
        out = np.ldexp(np.where(x > 0, ym, -ym), np.trunc(xe / 3).astype(np.int64))
        out = out.astype(np.float32)
    return np.where((x == 0) | ~np.isfinite(x), x + x, out)


def cubeth(v) -> np.ndarray:
    """``icCubeth``, the f(t) of CIELAB (CIE 15; the seed's Lab PCS, section 2.1), on float32 values.

    :func:`cbrtf` above 0.008856, else the linear segment 7.787 v + 16/116 in double
    rounded to float32. The comparison is made in double, as C promotes ``v > 0.008856``.

    Parameters
    ----------
    v : array_like
        Values, taken as float32 (XYZ divided by the white).

    Returns
    -------
    numpy.ndarray
        float32 f(v).
    """
    v = np.asarray(v, dtype=np.float32)
    lin = (CUBETH_SLOPE * v.astype(np.float64) + CUBETH_OFFSET).astype(np.float32)
    with np.errstate(invalid="ignore"):
        return np.where(v.astype(np.float64) > CUBETH_BREAK, cbrtf(v), lin).astype(np.float32)


def icubeth(v) -> np.ndarray:
    """``icICubeth``, the inverse of :func:`cubeth` (f^-1 of CIELAB) with the reference's clipping.

    v^3 above 6/29, the linear segment (v - 16/116) / 7.787 above 16/116, else 0 (CIE 15;
    the seed's Lab PCS, section 2.1).

    Parameters
    ----------
    v : array_like
        float32 values (the calculator's ``tXYZ``) or anything else, taken as float64
        (the PCS's Lab -> XYZ, :func:`appear_cli.iccmax.cmm.pcs.lab_to_xyz`).

    Returns
    -------
    numpy.ndarray
        In the dtype of ``v`` (float32, or float64): the cube and the comparisons in
        that dtype, the linear segment in double rounded to it.

    Notes
    -----
    C compares the float ``v`` with the double 6/29; float32 comparisons here differ from
    that at one value only, float32(6/29) (7e-9 above 6/29), where the reference takes
    v^3 and this the linear segment, one float32 step lower (kept: the calculator's traces
    match the reference's, which hold no such value).
    """
    v = np.asarray(v)
    if v.dtype != np.float32:
        v = v.astype(np.float64)
    t = v.dtype.type
    cube = v * v * v
    lin = ((v.astype(np.float64) - CUBETH_OFFSET) / CUBETH_SLOPE).astype(v.dtype)
    with np.errstate(invalid="ignore"):
        return np.where(v > t(ICUBETH_BREAK), cube,
                        np.where(v > t(CUBETH_OFFSET), lin, t(0.0))).astype(v.dtype)
