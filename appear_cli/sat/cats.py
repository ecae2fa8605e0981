"""Chromatic adaptation transforms through colour-science (seed 2.3.1, eq. 2.10-2.15).

* ``bradford``: linear Bradford, von Kries scaling in the cone space of eq. 2.11 (the ICC v4
  recommendation, without the blue non-linearity of the original Bradford transform);
* ``cat02``: von Kries in the sharpened space of eq. 2.12, full adaptation (eq. 2.13);
* ``cat16``: the same with the matrix of eq. 2.14;
* ``cat16-2step``: CAT16 through illuminant E (eq. 2.15; Li et al.), as colour-science's
  ``chromatic_adaptation_Zhai2018`` computes it with ``XYZ_wo`` = E. With full adaptation
  (D = 1 on both steps, the seed's setting) it is algebraically one-step CAT16; it differs
  when a degree of adaptation below 1 is given.

All use full adaptation by default, the adopted whites of the two viewing conditions, and XYZ
on the Y = 100 scale.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.sat.base import Adapter, SensorAdjustment
from appear_cli.sat.viewing import Viewing

#: Our CAT names -> colour-science's von Kries transform names.
VON_KRIES = {"bradford": "Bradford", "cat02": "CAT02", "cat16": "CAT16"}


def cat_matrix(source_white, destination_white, method: str = "cat16") -> np.ndarray:
    """The 3x3 von Kries matrix (eq. 2.10) of ``method`` from one white to another (colour-science).

    Parameters
    ----------
    source_white : array_like, shape (3,)
        XYZ of the source white, Y = 100.
    destination_white : array_like, shape (3,)
        XYZ of the destination white, Y = 100.
    method : str, optional
        ``"bradford"`` (eq. 2.11), ``"cat02"`` (eq. 2.12) or ``"cat16"`` (eq. 2.14).

    Returns
    -------
    ndarray, shape (3, 3)
        ``M``, applied as ``xyz @ M.T``.

    Raises
    ------
    AppearError
        An unknown method.
    """
    from colour.adaptation import matrix_chromatic_adaptation_VonKries

    if method not in VON_KRIES:
        raise AppearError(f"unknown von Kries CAT {method!r}; use one of {sorted(VON_KRIES)}")
    ws = np.asarray(source_white, float)
    wd = np.asarray(destination_white, float)
    return np.asarray(matrix_chromatic_adaptation_VonKries(ws / 100.0, wd / 100.0, transform=VON_KRIES[method]))


def cat16_two_step(xyz, source_white, destination_white, degree_source: float = 1.0,
                   degree_destination: float = 1.0) -> np.ndarray:
    """Two-step CAT16 through illuminant E (eq. 2.15), colour-science's Zhai and Luo (2018) form.

    Parameters
    ----------
    xyz, source_white, destination_white
        As :func:`appear_cli.sat.burns.burns_cat` (Y = 100).
    degree_source : float, optional
        Degree of adaptation of the first step (1: full).
    degree_destination : float, optional
        Degree of adaptation of the second step (1: full).

    Returns
    -------
    corresponding : ndarray, shape (..., 3)
        XYZ under the destination white.
    """
    from colour.adaptation import chromatic_adaptation_Zhai2018

    return np.asarray(chromatic_adaptation_Zhai2018(
        np.asarray(xyz, float), np.asarray(source_white, float), np.asarray(destination_white, float),
        D_b=degree_source, D_d=degree_destination, XYZ_wo=np.array([100.0, 100.0, 100.0]), transform="CAT16"))


class _VonKriesAdapter(Adapter):
    def __init__(self, method: str, source: Viewing):
        self.method, self.source = method, source

    def adapt(self, xyz, destinations: Sequence[Viewing]):
        xyz = np.asarray(xyz, float)
        return [xyz @ cat_matrix(self.source.white, d.white, self.method).T for d in destinations]


class _TwoStepAdapter(Adapter):
    def __init__(self, source: Viewing):
        self.source = source

    def adapt(self, xyz, destinations: Sequence[Viewing]):
        return [cat16_two_step(xyz, self.source.white, d.white) for d in destinations]


class VonKriesCAT(SensorAdjustment):
    """Von Kries CAT with full adaptation (eq. 2.10-2.14).

    Parameters
    ----------
    name : str
        ``"bradford"``, ``"cat02"`` or ``"cat16"``.

    Raises
    ------
    AppearError
        Another name.
    """

    kind = "CAT"

    def __init__(self, name: str):
        if name not in VON_KRIES:
            raise AppearError(f"unknown CAT {name!r}")
        self.name = name
        self.__doc__ = {"bradford": "Linear Bradford CAT (eq. 2.10, 2.11), full adaptation.",
                        "cat02": "CAT02 (eq. 2.12, 2.13), full adaptation.",
                        "cat16": "CAT16 (eq. 2.14), full adaptation."}[name]

    def from_source(self, source, training=None):
        return _VonKriesAdapter(self.name, source)


class TwoStepCAT16(SensorAdjustment):
    """Two-step CAT16 through illuminant E (eq. 2.15), full adaptation."""

    name = "cat16-2step"
    kind = "CAT"

    def from_source(self, source, training=None):
        return _TwoStepAdapter(source)
