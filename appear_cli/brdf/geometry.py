"""In-plane measurement geometry: angles to vectors, sign conventions, regions.

GUIDE.md convention ("ours"): incidence ``theta_i >= 0`` with the light at azimuth 180
degrees, reflection ``theta_r`` signed, positive on the side opposite the light, so the
mirror direction is ``theta_r = +theta_i`` and the half angle is
``delta = (theta_r - theta_i) / 2``. The seed's gonio tables (Articles IV, V, VIII) use the
opposite sign for one of the two angles (for example incidence -45 with specular at +45,
or incidence 45 with the specular reflection at -45); :func:`to_ours` converts.

Regions (GUIDE.md): ``specular`` where ``theta_r == theta_i``, ``near_specular`` where
``0 < |theta_r - theta_i| <= 10``, ``diffuse`` where ``|theta_r - theta_i| > 10`` (degrees).
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError

#: Sign conventions accepted by readers and commands.
CONVENTIONS = ("guide", "seed")

REGIONS = ("diffuse", "near_specular", "specular")

#: Tolerance (degrees) for "equal angles" when classifying regions.
_ANGLE_TOL = 1e-6


def to_ours(theta_i, theta_r, convention: str = "guide"):
    """Angles in the GUIDE.md convention from angles given in ``convention``.

    Parameters
    ----------
    theta_i : array_like
        Incidence angles, degrees.
    theta_r : array_like
        Reflection angles, degrees (broadcast against ``theta_i``).
    convention : str, optional
        ``"guide"`` or ``"seed"`` (:data:`CONVENTIONS`).

    Returns
    -------
    theta_i, theta_r : ndarray
        The angles in the GUIDE.md convention, degrees.

    Raises
    ------
    AppearError
        An unknown convention.

    Notes
    -----
    ``"guide"``: returned as given. ``"seed"``: the seed's tables give incidence and
    reflection with the mirror direction at ``theta_r = -theta_i``; incidence is reported
    as a magnitude and the reflection angle is mirrored, so that the specular direction
    becomes ``theta_r = +theta_i``. When the seed's incidence is negative (Article IV writes
    ``(-45, 45)`` for the specular geometry) both signs flip, which gives the same result:
    ``theta_i' = |theta_i|``, ``theta_r' = -theta_r * sign(theta_i)`` (``sign(0) = +1``).
    """
    ti = np.asarray(theta_i, dtype=float)
    tr = np.asarray(theta_r, dtype=float)
    if convention == "guide":
        return ti, tr
    if convention == "seed":
        s = np.where(ti < 0, -1.0, 1.0)
        return np.abs(ti), -tr * s
    raise AppearError(f"unknown sign convention {convention!r}; use one of {', '.join(CONVENTIONS)}")


def from_ours(theta_i, theta_r, convention: str = "guide"):
    """Inverse of :func:`to_ours` for non-negative incidence (seed: ``theta_r -> -theta_r``).

    Parameters
    ----------
    theta_i : array_like
        Incidence angles in the GUIDE.md convention, degrees (>= 0).
    theta_r : array_like
        Reflection angles in the GUIDE.md convention, degrees.
    convention : str, optional
        ``"guide"`` or ``"seed"`` (:data:`CONVENTIONS`).

    Returns
    -------
    theta_i, theta_r : ndarray
        The angles in ``convention``, degrees.

    Raises
    ------
    AppearError
        An unknown convention.
    """
    ti = np.asarray(theta_i, dtype=float)
    tr = np.asarray(theta_r, dtype=float)
    if convention == "guide":
        return ti, tr
    if convention == "seed":
        return ti, -tr
    raise AppearError(f"unknown sign convention {convention!r}; use one of {', '.join(CONVENTIONS)}")


def inplane_vectors(theta_i, theta_r):
    """Unit light and view vectors ``L, V`` for in-plane angles in degrees.

    ``L = (-sin theta_i, 0, cos theta_i)``, ``V = (sin theta_r, 0, cos theta_r)``, normal +z:
    the mirror direction of ``L`` is ``theta_r = theta_i``.

    Parameters
    ----------
    theta_i, theta_r
        As :func:`to_ours` (GUIDE.md convention).

    Returns
    -------
    L, V : ndarray, shape (..., 3)
        Unit vectors to the light and to the viewer.
    """
    ti = np.radians(np.asarray(theta_i, dtype=float))
    tr = np.radians(np.asarray(theta_r, dtype=float))
    ti, tr = np.broadcast_arrays(ti, tr)
    zero = np.zeros_like(ti)
    L = np.stack([-np.sin(ti), zero, np.cos(ti)], axis=-1)
    V = np.stack([np.sin(tr), zero, np.cos(tr)], axis=-1)
    return L, V


def vectors_3d(theta_i, phi_i, theta_r, phi_r):
    """Unit ``L, V`` from zenith/azimuth angles in degrees (azimuth from +x towards +y).

    In-plane data: ``phi_i = 180`` and ``phi_r = 0`` give :func:`inplane_vectors`.

    Parameters
    ----------
    theta_i : array_like
        Light zenith, degrees.
    phi_i : array_like
        Light azimuth, degrees.
    theta_r : array_like
        View zenith, degrees.
    phi_r : array_like
        View azimuth, degrees.

    Returns
    -------
    L, V : ndarray, shape (..., 3)
        Unit vectors to the light and to the viewer (the angles broadcast).
    """
    ti, pi_, tr, pr = (np.radians(np.asarray(a, dtype=float)) for a in (theta_i, phi_i, theta_r, phi_r))
    L = np.stack(np.broadcast_arrays(np.sin(ti) * np.cos(pi_), np.sin(ti) * np.sin(pi_), np.cos(ti)), axis=-1)
    V = np.stack(np.broadcast_arrays(np.sin(tr) * np.cos(pr), np.sin(tr) * np.sin(pr), np.cos(tr)), axis=-1)
    return L, V


def region_of(theta_i, theta_r) -> np.ndarray:
    """Region name per geometry (GUIDE.md convention): an array of :data:`REGIONS` strings.

    Parameters
    ----------
    theta_i, theta_r
        As :func:`to_ours`.

    Returns
    -------
    regions : ndarray of object
        ``"specular"`` (``theta_r == theta_i``), ``"near_specular"`` (within 10 degrees) or
        ``"diffuse"``.
    """
    d = np.abs(np.asarray(theta_r, dtype=float) - np.asarray(theta_i, dtype=float))
    out = np.full(d.shape, "diffuse", dtype=object)
    out[d <= 10.0 + _ANGLE_TOL] = "near_specular"
    out[d <= _ANGLE_TOL] = "specular"
    return out
