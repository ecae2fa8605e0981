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
    """

    def __init__(self, model, white, illuminant, interpolate, adjust=None, max_cache: int = 2_000_000,
                 fit: dict | None = None):
        self.model = model
        self.fit = fit
        self.white = np.asarray(white, dtype=float)
        self.illuminant = str(illuminant)
        self._interpolate = interpolate
        self._adjust = adjust
        self._keys = None      # memo: sorted 16-byte keys (quantised X, Y, Z, slope)
        self._values = None    # and their parameters
        self._max_cache = int(max_cache)
        self.distinct_evaluated = 0
        self.method = "exact"
        self.slope_range = None         # measured slopes (min, max), degrees, when adjusting
        self.xyz_primaries = None       # (K, 3) 45:0 XYZ of the primaries, Y = 100

    @classmethod
    def from_files(cls, primaries, slopes=None) -> "AIB":
        """The AIB of a fit file of the primaries (``appear fit-brdf``) and a slopes file."""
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
        xyz100 = np.asarray(xyz_y1, dtype=np.float64) * 100.0
        slope = np.asarray(slope_deg, dtype=np.float64)
        keys = np.empty((xyz100.shape[0], 4), dtype=np.int32)
        keys[:, :3] = np.rint(np.clip(xyz100, -1e5, 1e5) / XYZ_QUANTUM)
        keys[:, 3] = np.rint(slope / SLOPE_QUANTUM) if self._adjust is not None else 0
        void = np.ascontiguousarray(keys).view(np.dtype((np.void, 16))).ravel()
        uniq, inverse = np.unique(void, return_inverse=True)
        inverse = inverse.reshape(-1)
        out = np.empty((uniq.shape[0], self.model.n_parameters))
        # memoised values: sorted keys and their parameters (searchsorted, no Python loop)
        hit = np.zeros(uniq.shape[0], dtype=bool)
        if self._keys is not None and len(self._keys):
            pos = np.minimum(np.searchsorted(self._keys, uniq), len(self._keys) - 1)
            hit = self._keys[pos] == uniq
            out[hit] = self._values[pos[hit]]
        todo = np.flatnonzero(~hit)
        if len(todo):
            sel = uniq[todo].view(np.int32).reshape(-1, 4)
            flat = sel[:, :3] * XYZ_QUANTUM
            adjusted = flat if self._adjust is None else self._adjust(flat, sel[:, 3] * SLOPE_QUANTUM)
            params = np.asarray(self._interpolate(adjusted), dtype=np.float64)
            out[todo] = params
            self.distinct_evaluated += len(todo)
            self._remember(uniq[todo], params)
        return out[inverse]

    def _remember(self, keys, values) -> None:
        if self._keys is None:
            self._keys, self._values = keys[:0], np.empty((0, values.shape[1]))
        if len(self._keys) + len(keys) > self._max_cache:
            return
        # ``keys`` come sorted (np.unique) and are new: insert them in order, no re-sort
        pos = np.searchsorted(self._keys, keys)
        self._keys = np.insert(self._keys, pos, keys)
        self._values = np.insert(self._values, pos, values, axis=0)
