"""One cube root for the whole CMM, as in the reference (``ICC_CBRTF`` = ``cbrtf``).

The calculator's ``cbrt`` and ``tLab`` operations and the PCS's XYZ -> Lab step all use
:func:`appear_cli.iccmax.float32.cbrtf`; compared here with the C library's own ``cbrtf``
(glibc before 2.41, as the reference build, is not correctly rounded) and with icCubeth's
closed form.
"""

from __future__ import annotations

import ctypes
import ctypes.util

import numpy as np
import pytest

from appear_cli.iccmax import float32, pcs
from appear_cli.iccmax.calc import kernels
from appear_cli.iccmax.mpe.calculator import calculator_from_text

F = np.float32


def _values():
    rng = np.random.default_rng(11)
    return np.concatenate([rng.random(3000) * 2, rng.random(1000) * 0.02, -rng.random(500) * 9,
                           [0.0, -0.0, 1.0, 8.0, 0.008856, 27.0, np.inf]]).astype(F)


def _libm_cbrtf():
    name = ctypes.util.find_library("m")
    if name is None:
        pytest.skip("no C math library to compare with")
    libm = ctypes.CDLL(name)
    libm.cbrtf.restype = ctypes.c_float
    libm.cbrtf.argtypes = [ctypes.c_float]
    return libm.cbrtf


def test_engine_and_pcs_share_one_function():
    assert kernels.cbrtf is float32.cbrtf is pcs.cbrtf
    assert kernels.cubeth is float32.cubeth is pcs.cubeth
    assert not hasattr(kernels, "cube_root")


def test_cbrtf_is_the_c_librarys_cbrtf():
    """The one cbrtf (the PCS's XYZ -> Lab, tLab, cbrt) is the C library's, bit for bit."""
    x = _values()
    c = _libm_cbrtf()
    ref = np.array([c(float(v)) for v in x], dtype=F)
    if np.array_equal(ref, np.cbrt(x.astype(np.float64)).astype(F)):
        pytest.skip("this C library's cbrtf is correctly rounded, not the reference's")
    assert np.array_equal(float32.cbrtf(x).view(np.uint32), ref.view(np.uint32))


def test_calculator_cbrt_is_the_c_librarys_cbrtf():
    x = _values()
    c = _libm_cbrtf()
    ref = np.array([c(float(v)) for v in x], dtype=F)
    rounded = np.cbrt(x.astype(np.float64)).astype(F)
    if np.array_equal(ref, rounded):
        pytest.skip("this C library's cbrtf is correctly rounded, not the reference's")
    got = calculator_from_text("{ in(0) cbrt out(0) }", 1, 1).apply(x[:, None])[:, 0]
    assert np.array_equal(got.view(np.uint32), ref.view(np.uint32))
    assert not np.array_equal(got, rounded)   # the rounded double root would differ


def test_tlab_and_the_pcs_step_agree_bit_for_bit():
    """tLab (on XYZ already divided by the white) and the PCS's XYZToLab under a unit white
    are the same icXYZtoLab; both equal the closed form with cbrtf."""
    x = np.abs(_values()[:3000]).reshape(-1, 3)
    calc = calculator_from_text("{ in(0,3) tLab out(0,3) }", 3, 3).apply(x)
    step = pcs.XYZToLab((1.0, 1.0, 1.0)).apply(x)
    f = np.where(x.astype(np.float64) > 0.008856, float32.cbrtf(x),
                 (7.787037037037037 * x.astype(np.float64) + 16 / 116).astype(F))
    want = np.stack([(116.0 * f[:, 1].astype(np.float64) - 16).astype(F),
                     (500.0 * (f[:, 0] - f[:, 1]).astype(np.float64)).astype(F),
                     (200.0 * (f[:, 1] - f[:, 2]).astype(np.float64)).astype(F)], axis=1)
    assert np.array_equal(calc, want)
    # the step then encodes in float32: L/100, (a+128)/255, (b+128)/255
    internal = np.stack([want[:, 0] / F(100), (want[:, 1] + F(128)) / F(255),
                         (want[:, 2] + F(128)) / F(255)], axis=1)
    assert np.array_equal(step, internal)


def test_cubeth_compares_in_double_as_c_does():
    """float32(0.008856) is above the double 0.008856, so C's v > 0.008856 takes the cube
    root there; a float32 comparison would take the linear segment."""
    v = F(0.008856)
    assert float(v) > 0.008856
    assert float32.cubeth(np.array([v]))[0] == float32.cbrtf(np.array([v]))[0]
    below = np.nextafter(v, F(0))
    if float(below) <= 0.008856:
        lin = F(7.787037037037037 * float(below) + 16 / 116)
        assert float32.cubeth(np.array([below]))[0] == lin


def _icubeth_closed_form(v, t):
    """icICubeth written out per value in the arithmetic of type ``t`` (float32 or float):
    v^3 above 6/29, (v - 16/116) / 7.787 in double above 16/116, else 0."""
    if v > t(0.20689303448275862):
        return t(v * v * v)
    if v > t(16.0 / 116.0):
        return t((float(v) - 16.0 / 116.0) / 7.787037037037037)
    return t(0.0)


def test_inverse_cube_root_is_one_function():
    """f^-1 of CIELAB: the calculator's tXYZ (float32) and the PCS's Lab -> XYZ (float64)
    share float32.icubeth, each bit-equal to the closed form in its own precision."""
    assert kernels.icubeth is float32.icubeth is pcs.icubeth
    rng = np.random.default_rng(12)
    v = np.concatenate([rng.random(3000) * 1.5 - 0.2, 0.13 + rng.random(1000) * 0.1,
                        [0.0, 16 / 116, 6 / 29, 1.0, np.nan]])
    for t in (np.float32, np.float64):
        x = v.astype(t)
        got = float32.icubeth(x)
        want = np.array([_icubeth_closed_form(t(a), t) for a in x], dtype=t)
        assert got.dtype == t
        assert np.array_equal(got, want, equal_nan=True) if t is np.float64 else \
            np.array_equal(got.view(np.uint32), want.view(np.uint32))
    # the PCS's lab_to_xyz is the float64 form times the white
    lab = np.stack([rng.random(500) * 110 - 5, rng.random(500) * 300 - 150,
                    rng.random(500) * 300 - 150], axis=1)
    fy = (lab[:, 0] + 16) / 116
    f = [lab[:, 1] / 500 + fy, fy, fy - lab[:, 2] / 200]
    white = (0.9642, 1.0, 0.8249)
    want = np.stack([[_icubeth_closed_form(a, float) * w for a in fi] for fi, w in zip(f, white)], axis=1)
    assert np.array_equal(pcs.lab_to_xyz(lab, white), want)
