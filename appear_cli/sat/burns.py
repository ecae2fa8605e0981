"""Burns' chromatic adaptation transform by spectral reconstruction (seed 2.3.1).

S. A. Burns (2019): with no training data and no corresponding colours,

1. reconstruct a spectral power distribution for the source white and one for the
   destination white: the smoothest strictly positive spectrum (LLSS, log space) whose
   tristimulus values under the equal-energy weights are the white;
2. reconstruct the reflectance of the source XYZ under the source SPD (LHTSS, reflectance in
   (0, 1); LLSS where LHTSS cannot reach the colour);
3. render it under the destination SPD;
4. scale the result to keep its chromaticity while matching the source's relative luminance
   Y / Y_white (the "luminance scaling" that makes it a CAT rather than a material transform).

The solver is the spectral area's (:func:`appear_cli.spectral.burns.smoothest_reflectance`).
The reconstructed SPDs exist on the working grid only, so their weights are the equal-energy
ASTM weights of :mod:`appear_cli.colorimetry` multiplied band by band by the SPD; a perfect
white then maps exactly to the destination white. Only the whites are needed, so the CAT
applies to corresponding-colour experiments whose lights have no SPD.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from appear_cli.colorimetry import weighting_matrix
from appear_cli.errors import AppearError
from appear_cli.sat.base import Adapter, SensorAdjustment
from appear_cli.sat.viewing import Viewing


def reconstruct_spd(white, grid, observer: str = "2") -> np.ndarray:
    """Smoothest positive SPD on ``grid`` (LLSS) whose XYZ under the equal-energy weights is ``white``.

    Parameters
    ----------
    white : array_like, shape (3,)
        XYZ of the white, Y = 100.
    grid : Grid
        The wavelength grid.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    ndarray, shape (grid.n,)
        The relative SPD (about 1 where the white is neutral).

    Raises
    ------
    AppearError
        No smooth positive spectrum reproduces the white.
    """
    from appear_cli.spectral.burns import smoothest_reflectance

    A = weighting_matrix(grid, "E", observer) / 100.0
    S, ok = smoothest_reflectance(np.asarray(white, float).reshape(1, 3) / 100.0, A, "llss")
    if not ok.all() or not np.all(np.isfinite(S)):
        raise AppearError(f"Burns CAT: no smooth positive spectrum reproduces the white {np.round(white, 4).tolist()}")
    return S[0]


def spd_weights(white, grid, observer: str = "2") -> np.ndarray:
    """Weights of the SPD reconstructed from ``white``: ``1 @ W = white / 100``.

    Parameters
    ----------
    white, grid, observer
        As :func:`reconstruct_spd`.

    Returns
    -------
    weights : ndarray, shape (grid.n, 3)
        Weighting matrix on the Y = 1 scale.
    """
    S = reconstruct_spd(white, grid, observer)
    return (weighting_matrix(grid, "E", observer) / 100.0) * S[:, None]


def smoothest_under(xyz, A) -> np.ndarray:
    """LHTSS reflectance of ``xyz`` under weights ``A``, LLSS where LHTSS fails.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ, Y = 100.
    A : ndarray, shape (n, 3)
        Weighting matrix on the Y = 1 scale.

    Returns
    -------
    ndarray, shape (..., n)
        The reflectances.
    """
    from appear_cli.spectral.burns import smoothest_reflectance

    t = np.asarray(xyz, float).reshape(-1, 3) / 100.0
    R, ok = smoothest_reflectance(t, A, "lhtss")
    if not ok.all():
        miss = ~ok
        R[miss], _ = smoothest_reflectance(t[miss], A, "llss")
    return R.reshape(np.shape(xyz)[:-1] + (A.shape[0],))


def burns_cat(xyz, source_white, destination_white, grid, observer: str = "2") -> np.ndarray:
    """Burns' CAT (steps 1-4 above) of XYZ on the Y = 100 scale.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ under the source white, Y = 100.
    source_white, destination_white : array_like, shape (3,)
        The two adopted whites, Y = 100.
    grid : Grid
        The wavelength grid of the reconstructions.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    xyz_destination : ndarray, shape (..., 3)
        The corresponding XYZ under the destination white.
    """
    A1 = spd_weights(source_white, grid, observer)
    A2 = spd_weights(destination_white, grid, observer)
    return _render_scaled(smoothest_under(xyz, A1), A2, np.asarray(xyz, float),
                          np.asarray(source_white, float), np.asarray(destination_white, float))


def _render_scaled(R, A2, xyz1, w1, w2) -> np.ndarray:
    xyz2 = 100.0 * (R @ A2)
    y_target = xyz1[..., 1] / w1[1] * w2[1]
    y2 = xyz2[..., 1]
    scale = np.divide(y_target, y2, out=np.zeros_like(y2), where=y2 > 0)
    return xyz2 * scale[..., None]


class _BurnsAdapter(Adapter):
    def __init__(self, source: Viewing):
        self.source = source
        self.A1 = spd_weights(source.white, source.grid, source.observer)

    def adapt(self, xyz, destinations: Sequence[Viewing]):
        xyz = np.asarray(xyz, float)
        R = smoothest_under(xyz, self.A1)
        return [_render_scaled(R, spd_weights(d.white, d.grid, d.observer), xyz, self.source.white, d.white)
                for d in destinations]


class BurnsCAT(SensorAdjustment):
    """Burns CAT: spectral reconstruction from the whites plus luminance scaling (Burns 2019).

    Needs only the two whites, one observer and one grid (no SPD, no training).
    """

    name = "burns-cat"
    kind = "CAT"

    def unavailable(self, source, destination):
        if source.observer != destination.observer:
            return "source and destination observers differ"
        if source.grid != destination.grid:
            return "source and destination wavelength grids differ"
        return None

    def from_source(self, source, training=None):
        return _BurnsAdapter(source)
