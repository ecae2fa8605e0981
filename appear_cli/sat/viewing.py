"""Viewing conditions a sensor adjustment transform maps between (seed 2.3, 3.1.2).

A :class:`Viewing` is what a SAT may know about one side of the transform: the adopted white
(always; XYZ on the Y = 100 scale), the observer, and, when it is known, the illuminant's
spectral power distribution and the wavelength grid on which reflectances are rendered.
CATs need only the white (eq. 2.10-2.15); MATs look their matrices up by illuminant name and
observer (eq. 2.16-2.17); spectral-estimation SATs need the SPD of both sides.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from appear_cli.colorimetry import (DEFAULT_GRID, Grid, Illuminant, get_illuminant, observer_name,
                                    weighting_matrix, white_xyz)
from appear_cli.errors import AppearError


def illuminant_key(name: str) -> str:
    """A canonical key for an illuminant name: ``F11`` and ``FL11`` -> ``F11``, ``IllumA`` -> ``A``.

    Used to match illuminants across sources that spell them differently (colour-science,
    the ICC's profile names, the Breneman notes).

    Parameters
    ----------
    name : str
        An illuminant name.

    Returns
    -------
    str
        The key (upper case, no spaces, underscores or stars).
    """
    n = re.sub(r"[\s_*]", "", str(name)).upper()
    if n.startswith("ILLUM"):
        n = n[5:]
    m = re.fullmatch(r"FL?(\d+(?:\.\d+)?)", n)
    if m:
        n = "F" + m.group(1)
    if n.startswith("LED") and not n.startswith("LED-"):
        n = "LED-" + n[3:]
    return n


@dataclass(frozen=True, eq=False)
class Viewing:
    """One viewing condition: ``name``, adopted ``white`` (Y = 100), ``observer``, optional SPD.

    Parameters
    ----------
    name : str
        The illuminant's name.
    white : ndarray, shape (3,)
        The adopted white, XYZ with Y = 100.
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    illuminant : Illuminant, optional
        The SPD; ``None`` when only the white is known (for example the projector light of a
        corresponding-colour experiment): transforms that need the SPD then do not apply.
    grid : Grid, optional
        The wavelength grid on which reflectances are rendered.
    """

    name: str
    white: np.ndarray
    observer: str = "2"
    illuminant: Illuminant | None = None
    grid: Grid = DEFAULT_GRID

    @property
    def key(self) -> str:
        """The :func:`illuminant_key` of the name."""
        return illuminant_key(self.name)

    @property
    def weights(self) -> np.ndarray:
        """ASTM weighting matrix ``(grid.n, 3)`` of this condition (Y = 100 scale).

        Raises
        ------
        AppearError
            The condition has no SPD.
        """
        if self.illuminant is None:
            raise AppearError(f"viewing condition {self.name!r} has no spectral power distribution")
        return weighting_matrix(self.grid, self.illuminant, self.observer)


def standard_viewing(name: str | Viewing, observer: str = "2", grid: Grid = DEFAULT_GRID) -> Viewing:
    """The viewing condition of a CIE illuminant (or SPD file) ``name``: white from the SPD.

    Parameters
    ----------
    name : str or Viewing
        Illuminant name or SPD file (a :class:`Viewing` is returned as it is).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    grid : Grid, optional
        The wavelength grid.

    Returns
    -------
    Viewing
        With the SPD and its white (Y = 100).
    """
    if isinstance(name, Viewing):
        return name
    obs = observer_name(observer)
    ill = get_illuminant(name)
    white = np.asarray(white_xyz(ill, obs, grid), dtype=float)
    white.setflags(write=False)
    return Viewing(name=str(name), white=white, observer=obs, illuminant=ill, grid=grid)


def white_viewing(name: str, white, observer: str = "2", illuminant: Illuminant | None = None,
                  grid: Grid = DEFAULT_GRID) -> Viewing:
    """A viewing condition from a measured white.

    Parameters
    ----------
    name : str
        The condition's name.
    white : array_like, shape (3,)
        XYZ of the white, any scale (rescaled here to Y = 100).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    illuminant : Illuminant, optional
        The SPD, when known.
    grid : Grid, optional
        The wavelength grid.

    Returns
    -------
    Viewing
        The condition.

    Raises
    ------
    AppearError
        A non-finite white or one with Y <= 0.
    """
    w = np.asarray(white, dtype=float).reshape(3)
    if not np.all(np.isfinite(w)) or w[1] <= 0:
        raise AppearError(f"white of {name!r} must be finite with Y > 0, got {w.tolist()}")
    w = 100.0 * w / w[1]
    w.setflags(write=False)
    return Viewing(name=str(name), white=w, observer=observer_name(observer), illuminant=illuminant, grid=grid)
