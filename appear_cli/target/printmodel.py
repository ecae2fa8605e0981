"""A print model for the target: CMYK -> XYZ, Yule-Nielsen modified Neugebauer (Demichel weights).

``X^(1/n) = sum_i w_i(c, m, y) X_i^(1/n)`` over the 8 CMY Neugebauer primaries (the seed's
weights of Article V, :func:`appear_cli.brdf.synthetic.neugebauer_weights`, in the order W, C,
M, Y, B=CM, G=CY, R=MY, K=CMY), then the black ink as a fourth colourant blending towards the
black solid in the same space: ``X^(1/n) <- (1 - k) X^(1/n) + k X_K^(1/n)`` (the solid black
is taken as the primaries' darkest entry, ``K``, when no separate black is given).
``n = 2`` by default (Yule-Nielsen's factor for halftone prints on paper; ``n = 1`` is the plain
Neugebauer model). XYZ on the scale of the primaries (the demo passes Y = 1).

The default primaries (:func:`default_primaries`) are the demo's synthetic ink set
(:mod:`appear_cli.brdf.synthetic`: made-up smooth ink spectra on a white substrate), so
``make-target``'s preview and the demo's target colour map need no measured data.
"""

from __future__ import annotations

import numpy as np

from appear_cli.brdf.synthetic import PRIMARIES, neugebauer_weights
from appear_cli.errors import AppearError

ORDER = tuple(PRIMARIES)  # W, C, M, Y, B, G, R, K
DEFAULT_N = 2.0


def default_primaries(illuminant="D50", observer="2") -> dict:
    """XYZ (Y = 1) of the synthetic ink set's 8 primaries under ``illuminant``.

    Parameters
    ----------
    illuminant : str, optional
        The illuminant (D50 by default).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    dict
        Primary name (``W, C, M, Y, B, G, R, K``) -> ndarray of shape (3,).
    """
    from appear_cli.brdf.synthetic import primary_reflectances
    from appear_cli.colorimetry import DEFAULT_GRID, weighting_matrix

    W = weighting_matrix(DEFAULT_GRID, illuminant, observer)
    xyz = primary_reflectances(DEFAULT_GRID) @ W / 100.0
    return {name: xyz[i] for i, name in enumerate(ORDER)}


def cmyk_to_xyz(cmyk_percent, primaries: dict, n: float = DEFAULT_N, black=None) -> np.ndarray:
    """XYZ of CMYK coverages: Yule-Nielsen modified Neugebauer plus black (see the module text).

    Parameters
    ----------
    cmyk_percent : array_like, shape (..., 4)
        Coverages in percent (clipped to 0-100).
    primaries : dict
        XYZ of the 8 Neugebauer primaries ``W, C, M, Y, B, G, R, K``, all positive.
    n : float, optional
        The Yule-Nielsen factor, at least 1 (1: plain Neugebauer).
    black : array_like, shape (3,), optional
        XYZ of the solid black (default: the ``K`` primary).

    Returns
    -------
    ndarray, shape (..., 3)
        XYZ on the scale of the primaries.

    Raises
    ------
    AppearError
        ``n < 1``, a missing primary or a primary without positive XYZ.
    """
    if not n >= 1:
        raise AppearError(f"Yule-Nielsen n must be at least 1, got {n}")
    missing = [p for p in ORDER if p not in primaries]
    if missing:
        raise AppearError(f"the print model needs the primaries {', '.join(ORDER)}; missing {', '.join(missing)}")
    P = np.array([np.asarray(primaries[p], float) for p in ORDER])
    if (P <= 0).any():
        raise AppearError("the print model's primaries must have positive XYZ")
    K = np.asarray(primaries["K"] if black is None else black, float)
    v = np.clip(np.asarray(cmyk_percent, float) / 100.0, 0.0, 1.0)
    w = neugebauer_weights(v[..., :3])
    q = w @ (P ** (1.0 / n))
    k = v[..., 3:4]
    q = (1.0 - k) * q + k * K ** (1.0 / n)
    return q ** n
