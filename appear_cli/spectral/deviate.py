"""The CIE 1964 standard deviate observer's deviation functions (CIE 80:1989, ISO 18314-4).

The standard deviate observer is the CIE 1964 10 degree observer plus the tabulated
deviations ``dx10, dy10, dz10`` (5 nm, 380-780 nm, four decimals), shipped as
``cie80_deviate_observer.csv`` beside this module with its source. colour-science 0.4.7 does
not have them. :mod:`appear_cli.colorimetry` builds the observer's weighting matrix from them
(observer key ``DEVIATE_OBSERVER``); the special metamerism index for a change of observer
is :func:`appear_cli.spectral.metrics.observer_metamerism_index`.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

TABLE = Path(__file__).with_name("cie80_deviate_observer.csv")


@functools.lru_cache(maxsize=1)
def deviation_functions() -> tuple[np.ndarray, np.ndarray]:
    """The deviation functions of the standard deviate observer, as published.

    Returns
    -------
    wavelengths : ndarray, shape (81,)
        380, 385, ..., 780 nm (read-only).
    deviations : ndarray, shape (81, 3)
        ``dx10, dy10, dz10`` (read-only).
    """
    data = np.loadtxt(TABLE, delimiter=",", comments="#", skiprows=1 + _comment_lines())
    wl, dev = data[:, 0].copy(), data[:, 1:4].copy()
    wl.setflags(write=False)
    dev.setflags(write=False)
    return wl, dev


def _comment_lines() -> int:
    with TABLE.open(encoding="ascii") as f:
        return sum(1 for line in f if line.startswith("#"))
