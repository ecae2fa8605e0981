"""AIB: slope-adjusted XYZ, then interpolated BRDF parameters (Article VIII, Table 3.2).

:class:`AIB` evaluates the BRDF area's slope adjustment (:mod:`appear_cli.brdf.slope`, the
GUIDE.md decision for Article VIII) and the Article V interpolation
(:mod:`appear_cli.brdf.interpolate`) once per distinct value, memoised across blocks (seed
3.1.4, Fig. 3.1). The sampled variant is :class:`appear_cli.softproof.aib_table.AIBTable`.
"""

from __future__ import annotations

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError


#: Quantum of the flat XYZ (Y = 100 scale) and of the slope angle (degrees) under which two
#: pixels share their AIB parameters. 1e-4 in XYZ is far below a just-noticeable difference
#: (Delta E00 ~ 1e-3); 0.05 degree of slope changes the slope-adjusted XYZ by < 1e-3.
XYZ_QUANTUM = 1e-4
SLOPE_QUANTUM = 0.05


class AIB:
    """Per-pixel BRDF parameters from flat XYZ and slope angle (seed 3.1.4, Fig. 3.1).

    ``adjust(xyz100 (n, 3), slope_deg (n,)) -> xyz100`` is the slope adjustment (GUIDE.md
    decision for Article VIII, in :mod:`appear_cli.brdf.slope`), ``interpolate(xyz100) ->
    params (n, P)`` the Article V interpolation over the primaries
    (:mod:`appear_cli.brdf.interpolate`). Without slopes (``adjust=None``) this is the IB path.

    Pixels are grouped by value (flat XYZ to :data:`XYZ_QUANTUM`, slope to
    :data:`SLOPE_QUANTUM`) and each distinct value is evaluated once; results are memoised by
    value across blocks (``distinct_evaluated`` counts them).

    Parameters
    ----------
    model : BRDFModel
        The BRDF model of the primaries (:mod:`appear_cli.brdf.models`).
    white : array_like, shape (3,)
        The light's white, XYZ on the Y = 1 scale.
    illuminant : str
        Name of the illuminant of the fit (e.g. ``"D50"``).
    interpolate : callable
        ``interpolate(xyz100 (n, 3)) -> params (n, P)``, the Article V interpolation.
    adjust : callable or None, optional
        ``adjust(xyz100 (n, 3), slope_deg (n,)) -> xyz100``, the slope adjustment; None for
        the IB path (no slopes).
    max_cache : int, optional
        Most distinct values memoised; beyond it new values are evaluated but not kept.
    fit : dict or None, optional
        The fit file of the primaries, kept for the renderers that emit profiles from it.
    """

    def __init__(self, model, white, illuminant, interpolate, adjust=None, max_cache: int = 2_000_000,
                 fit: dict | None = None):
        self.model = model
        self.fit = fit
        self.white = np.asarray(white, dtype=float)
        self.illuminant = str(illuminant)
        self._interpolate = interpolate
        self._adjust = adjust
        self._hashes = None    # memo: sorted 64-bit hashes (appear_cli.rowkeys) of the keys,
        self._keys = None      # the keys (quantised X, Y, Z, slope; int32)
        self._values = None    # and their parameters
        self._max_cache = int(max_cache)
        self.distinct_evaluated = 0
        self.method = "exact"
        self.slope_range = None         # measured slopes (min, max), degrees, when adjusting
        self.xyz_primaries = None       # (K, 3) 45:0 XYZ of the primaries, Y = 100

    @classmethod
    def from_files(cls, primaries, slopes=None) -> "AIB":
        """The AIB of a fit file of the primaries (``appear fit-brdf``) and a slopes file.

        Parameters
        ----------
        primaries : str, Path or dict
            The fit file of the primaries, or its parsed content.
        slopes : str, Path, dict or None, optional
            The slopes file (:mod:`appear_cli.brdf.slope`) or its content; None for the IB path.

        Returns
        -------
        AIB
            Through :meth:`from_dicts`, errors naming the files.

        Raises
        ------
        AppearError
            An unreadable file or one that is not a fit of the primaries, naming the file.
        """
        from appear_cli.fileio import read_json

        def load(path, what):
            return read_json(path, f"{what} file")

        prim = load(primaries, "primaries") if not isinstance(primaries, dict) else primaries
        slo = None
        if slopes is not None:
            slo = load(slopes, "slopes") if not isinstance(slopes, dict) else slopes
        return cls.from_dicts(prim, slo, where=None if isinstance(primaries, dict) else str(primaries),
                              slopes_where=None if slopes is None or isinstance(slopes, dict) else str(slopes))

    @classmethod
    def from_dicts(cls, primaries: dict, slopes: dict | None = None, where=None, slopes_where=None) -> "AIB":
        """The AIB of parsed fit and slopes content (what :meth:`from_files` reads).

        Parameters
        ----------
        primaries : dict
            The fit of the primaries (``model``, ``samples``, optional ``white``, ``illuminant``).
        slopes : dict or None, optional
            The slope adjustment's content; None for the IB path.
        where, slopes_where : str or None, optional
            Where each came from, for error messages.

        Returns
        -------
        AIB

        Raises
        ------
        AppearError
            Content that is not a fit of the primaries or not a slope adjustment.
        """
        from appear_cli.brdf import interpolate as interp_mod
        from appear_cli.brdf import slope as slope_mod
        from appear_cli.brdf.models import get_model

        if not isinstance(primaries, dict) or "model" not in primaries or "samples" not in primaries:
            raise AppearError("not a BRDF fit file of the primaries (needs 'model' and 'samples')",
                              where=where)
        interpolator = interp_mod.Interpolator.from_fit(primaries, where=where)  # errors name the file
        model = get_model(primaries["model"])
        white = primaries.get("white", PCS_WHITE)
        adjust = None
        if slopes is not None:
            adjuster = slope_mod.SlopeAdjustment.from_dict(slopes, where=slopes_where)
            adjust = adjuster.adjust
        aib = cls(model, white, primaries.get("illuminant", "D50"), interpolator.interpolate, adjust,
                  fit=primaries)
        aib.slope_range = None if slopes is None else (float(adjuster.slopes[0]), float(adjuster.slopes[-1]))
        aib.xyz_primaries = interpolator.xyz
        return aib

    def __call__(self, xyz_y1, slope_deg) -> np.ndarray:
        from appear_cli.rowkeys import unique_rows

        # the quantised keys, computed in place in one float64 buffer (no temporaries)
        q = np.multiply(xyz_y1, 100.0, dtype=np.float64)
        np.clip(q, -1e5, 1e5, out=q)
        q /= XYZ_QUANTUM
        keys = np.empty((q.shape[0], 4), dtype=np.int32)
        keys[:, :3] = np.rint(q, out=q)
        if self._adjust is not None:
            s = np.divide(slope_deg, SLOPE_QUANTUM, dtype=np.float64)
            keys[:, 3] = np.rint(s, out=s)
        else:
            keys[:, 3] = 0
        first, inverse, hashes = unique_rows(keys)
        uniq = np.take(keys, first, axis=0)
        out = np.empty((uniq.shape[0], self.model.n_parameters))
        # memoised values: hash-sorted keys and their parameters (searchsorted, no Python loop;
        # a hit needs the whole key equal, not only its hash)
        hit = np.zeros(uniq.shape[0], dtype=bool)
        if hashes is not None and self._hashes is not None and len(self._hashes):
            pos = np.minimum(np.searchsorted(self._hashes, hashes), len(self._hashes) - 1)
            hit = (self._hashes[pos] == hashes) & (self._keys[pos] == uniq).all(axis=1)
            out[hit] = self._values[pos[hit]]
        todo = np.flatnonzero(~hit)
        if len(todo):
            sel = uniq[todo]
            flat = sel[:, :3] * XYZ_QUANTUM
            adjusted = flat if self._adjust is None else self._adjust(flat, sel[:, 3] * SLOPE_QUANTUM)
            params = np.asarray(self._interpolate(adjusted), dtype=np.float64)
            out[todo] = params
            self.distinct_evaluated += len(todo)
            if hashes is not None:
                self._remember(hashes[todo], sel, params)
        # np.take: the fast row gather (fancy indexing of a 2-D array is ~7x slower here)
        return np.take(out, inverse, axis=0)

    def _remember(self, hashes, keys, values) -> None:
        if self._hashes is None:
            self._hashes = hashes[:0]
            self._keys, self._values = keys[:0], np.empty((0, values.shape[1]))
        if len(self._hashes) + len(hashes) > self._max_cache:
            return
        # ``hashes`` come sorted (np.unique) and are new: insert them in order, no re-sort
        pos = np.searchsorted(self._hashes, hashes)
        self._hashes = np.insert(self._hashes, pos, hashes)
        self._keys = np.insert(self._keys, pos, keys, axis=0)
        self._values = np.insert(self._values, pos, values, axis=0)
