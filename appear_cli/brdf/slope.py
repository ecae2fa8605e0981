"""Article VIII: slope adjustment of flat XYZ, and the AIB path (adjust, then interpolate).

The seed gives the inputs (45:0 measurements of white and black printed on each slope) and the
purpose (predict the XYZ of a colour on a slope from its flat XYZ); the mapping is the decision
of GUIDE.md: per measured slope ``s``, channel-wise through the black and white points,

    X_s = K_s + (X_f - K_f) (W_s - K_s) / (W_f - K_f)        (and likewise Y, Z)

with ``K_f, W_f`` the flat (0 degree) black and white. Between measured slopes ``K_s`` and
``W_s`` are interpolated linearly in angle, which is the same as interpolating the adjusted XYZ
linearly (the mapping is affine in ``K_s, W_s``); outside the measured range the slope angle is
clamped to it (no extrapolation). All XYZ on the Y = 100 scale.

Slopes file (``docs/INTERFACES.md``)::

    {"format": "appear-slopes", "version": 1, "geometry": "45:0", "slopes_deg": [0, 15, 30, 45, 60],
     "white": [[X, Y, Z], ...], "black": [[X, Y, Z], ...]}

The AIB path (Table 3.2): :func:`aib` = :func:`adjust_for_slope` then the Article V
interpolation (:mod:`appear_cli.brdf.interpolate`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

SLOPES_FORMAT = "appear-slopes"
MAX_SLOPES = 64


class SlopeAdjustment:
    """Channel-wise black/white mapping from the flat surface to a slope (GUIDE.md decision).

    Parameters
    ----------
    slopes_deg : array_like, shape (J,)
        The measured slopes in degrees, strictly increasing, 0 among them; 2 to
        :data:`MAX_SLOPES`.
    white : array_like, shape (J, 3)
        45:0 XYZ of the white printed on each slope, Y = 100.
    black : array_like, shape (J, 3)
        The same for the black.

    Raises
    ------
    AppearError
        Malformed slopes, whites or blacks, no 0 slope, or a flat white and black with an equal
        channel.
    """

    def __init__(self, slopes_deg, white, black):
        self.slopes = np.asarray(slopes_deg, dtype=float)
        self.white = np.asarray(white, dtype=float)
        self.black = np.asarray(black, dtype=float)
        J = len(self.slopes)
        if not (2 <= J <= MAX_SLOPES) or self.slopes.ndim != 1:
            raise AppearError(f"slopes_deg must list 2 to {MAX_SLOPES} angles")
        if np.any(np.diff(self.slopes) <= 0):
            raise AppearError("slopes_deg must be strictly increasing")
        if self.white.shape != (J, 3) or self.black.shape != (J, 3):
            raise AppearError(f"white and black need one [X, Y, Z] per slope ({J})")
        if not (np.isfinite(self.white).all() and np.isfinite(self.black).all()):
            raise AppearError("white and black must be finite numbers")
        flat = np.flatnonzero(np.abs(self.slopes) < 1e-9)
        if len(flat) != 1:
            raise AppearError("slopes_deg must include 0 (the flat measurement)")
        self.flat = int(flat[0])
        span = self.white[self.flat] - self.black[self.flat]
        if np.any(np.abs(span) < 1e-9):
            raise AppearError("the flat white and black have equal X, Y or Z")
        self._inv_span = 1.0 / span

    @classmethod
    def from_dict(cls, d: dict, where=None) -> "SlopeAdjustment":
        """The adjustment of a parsed slopes file (module docstring).

        Parameters
        ----------
        d : dict
            ``{"format": "appear-slopes", "version": 1, "slopes_deg": ..., "white": ..., "black": ...}``.
        where : str, optional
            The file, for messages.

        Returns
        -------
        SlopeAdjustment
            The adjustment.

        Raises
        ------
        AppearError
            Another format or version, a missing key or malformed arrays.
        """
        if not isinstance(d, dict):
            raise AppearError("a slopes file is a JSON object", where=where)
        if d.get("format", SLOPES_FORMAT) != SLOPES_FORMAT:
            raise AppearError(f"format {d.get('format')!r} is not {SLOPES_FORMAT!r}", where=where)
        if d.get("version", 1) != 1:
            raise AppearError(f"{SLOPES_FORMAT} version {d.get('version')!r} is not supported", where=where)
        for k in ("slopes_deg", "white", "black"):
            if k not in d:
                raise AppearError(f"missing {k!r}", where=where)
        try:
            return cls(d["slopes_deg"], d["white"], d["black"])
        except AppearError as e:
            raise AppearError(e.message, where=where) from None
        except (TypeError, ValueError):
            raise AppearError("slopes_deg, white and black must be numeric arrays", where=where) from None

    @classmethod
    def from_file(cls, path) -> "SlopeAdjustment":
        """The adjustment of a slopes JSON file.

        Parameters
        ----------
        path : str or path_like
            The file.

        Returns
        -------
        adjustment : SlopeAdjustment
            :meth:`from_dict` of its contents.

        Raises
        ------
        AppearError
            A missing or unreadable file, bad JSON, or bad contents (``file:line``).
        """
        from appear_cli.fileio import read_json

        p = Path(path)
        return cls.from_dict(read_json(p, "JSON slopes file"), where=str(p))

    def to_dict(self) -> dict:
        """The slopes file of this adjustment.

        Returns
        -------
        dict
            JSON-able, ``format="appear-slopes"``.
        """
        return {"format": SLOPES_FORMAT, "version": 1, "geometry": "45:0",
                "slopes_deg": [float(s) for s in self.slopes],
                "white": self.white.tolist(), "black": self.black.tolist()}

    def points_at(self, slope_deg):
        """Black and white at ``slope_deg`` (linear in angle, clamped to the measured range).

        Parameters
        ----------
        slope_deg : array_like, shape (...)
            Slope angles, degrees.

        Returns
        -------
        K, W : ndarray, shape (..., 3)
            Black and white XYZ, Y = 100.
        """
        s = np.clip(np.asarray(slope_deg, dtype=float), self.slopes[0], self.slopes[-1])
        K = np.stack([np.interp(s, self.slopes, self.black[:, c]) for c in range(3)], axis=-1)
        W = np.stack([np.interp(s, self.slopes, self.white[:, c]) for c in range(3)], axis=-1)
        return K, W

    def adjust(self, xyz_flat, slope_deg) -> np.ndarray:
        """Slope XYZ for flat XYZ: ``X_s = K_s + (X_f - K_f) (W_s - K_s) / (W_f - K_f)``.

        Parameters
        ----------
        xyz_flat : array_like, shape (N, 3)
            Flat (0 degree) XYZ, Y = 100.
        slope_deg : array_like, shape (N,)
            Slope angle of each, degrees.

        Returns
        -------
        ndarray, shape (N, 3)
            XYZ on the slopes, Y = 100.
        """
        xyz = np.asarray(xyz_flat, dtype=float)
        K, W = self.points_at(slope_deg)
        Kf = self.black[self.flat]
        return K + (xyz - Kf) * (W - K) * self._inv_span


def _as_adjustment(slopes) -> SlopeAdjustment:
    if isinstance(slopes, SlopeAdjustment):
        return slopes
    if isinstance(slopes, dict):
        return SlopeAdjustment.from_dict(slopes)
    return SlopeAdjustment.from_file(slopes)


def adjust_for_slope(xyz_flat, slope_deg, slopes) -> np.ndarray:
    """Article VIII: XYZ on a slope from flat XYZ.

    Parameters
    ----------
    xyz_flat : array_like, shape (N, 3)
        Flat XYZ, Y = 100.
    slope_deg : array_like, shape (N,)
        Slope angles, degrees.
    slopes : dict or str or path_like or SlopeAdjustment
        A slopes dict, file path or :class:`SlopeAdjustment`.

    Returns
    -------
    ndarray, shape (N, 3)
        XYZ on the slopes, Y = 100.
    """
    return _as_adjustment(slopes).adjust(xyz_flat, slope_deg)


def aib(xyz_flat, slope_deg, slopes, primaries) -> np.ndarray:
    """The AIB path (Table 3.2): slope adjustment, then Article V interpolation of BRDF parameters.

    Parameters
    ----------
    xyz_flat, slope_deg, slopes
        As :func:`adjust_for_slope`.
    primaries : dict or str or path_like or Interpolator
        A ``fit-brdf`` dict (or path) of the primaries, or an
        :class:`appear_cli.brdf.interpolate.Interpolator`.

    Returns
    -------
    params : ndarray, shape (N, P)
        BRDF parameters per colour.
    """
    from appear_cli.brdf.interpolate import Interpolator, load_fit

    itp = primaries if isinstance(primaries, Interpolator) else Interpolator.from_fit(
        primaries if isinstance(primaries, dict) else load_fit(primaries))
    return itp.interpolate(adjust_for_slope(xyz_flat, slope_deg, slopes))
