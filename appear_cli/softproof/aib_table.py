"""The AIB sampled on a table (Article V's lookup-table suggestion; seed 3.1.4, Table 3.2).

For images with many distinct colours: :class:`AIBTable` tabulates an exact
:class:`appear_cli.softproof.aib.AIB` on cube-root-spaced flat XYZ nodes times slope angles and
interpolates quadrilinearly; :meth:`AIBTable.check` measures its agreement with the exact path.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.softproof.aib import AIB
from appear_cli.softproof.model import render_model


#: Pixels per piece of a table lookup (its gathered rows and sums stay in the L2 cache).
LOOKUP_PIECE = 16384


class AIBTable:
    """The AIB sampled on a table, for images with many distinct colours.

    Article V suggests a lookup table for the same purpose: flat X, Y, Z on nodes spaced by the
    cube root (as L* is) up to 1.1 x the brightest primary, and the slope angle every
    ``slope_step`` degrees over the measured slopes (the adjustment clamps beyond them);
    parameters in between by quadrilinear interpolation. Beyond the table the flat XYZ is
    clamped. ``check`` compares it with the exact path.

    Parameters
    ----------
    aib : AIB
        The exact AIB that is tabulated.
    points : int, optional
        Nodes per XYZ axis, 2..65.
    slope_step : float, optional
        Interval of the slope nodes, degrees.

    Raises
    ------
    AppearError
        ``points`` outside 2..65.
    """

    method = "table"

    def __init__(self, aib: AIB, points: int = 33, slope_step: float = 5.0):
        if not 2 <= int(points) <= 65:
            raise AppearError(f"AIB table points must be 2..65, got {points}")
        self.exact = aib
        self.model, self.white, self.illuminant, self.fit = aib.model, aib.white, aib.illuminant, aib.fit
        self.g = int(points)
        prim = aib.xyz_primaries if aib.xyz_primaries is not None else 100.0 * aib.white[None, :]
        self.xyz_max = 1.1 * np.max(np.asarray(prim, dtype=float), axis=0)
        if aib._adjust is not None and aib.slope_range is not None:
            lo, hi = aib.slope_range
            n = max(2, int(np.ceil((hi - lo) / float(slope_step))) + 1)
            self.slopes = np.linspace(lo, hi, n)
        else:
            self.slopes = np.zeros(1)
        t = (np.arange(self.g) / (self.g - 1.0)) ** 3
        nodes = t[:, None] * self.xyz_max[None, :]                       # (g, 3)
        X, Y, Z, S = np.meshgrid(nodes[:, 0], nodes[:, 1], nodes[:, 2], self.slopes, indexing="ij")
        flat = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)
        adjusted = flat if aib._adjust is None else aib._adjust(flat, S.ravel())
        self.table = np.asarray(aib._interpolate(adjusted), dtype=np.float64)   # (g^3 S, P)
        self.distinct_evaluated = len(self.table)
        self._pairs = None

    def __call__(self, xyz_y1, slope_deg) -> np.ndarray:
        g, ns = self.g, len(self.slopes)
        P = self.table.shape[1]
        if self._pairs is None:
            # each row holds the parameters at two neighbouring slope nodes: 8 gathers, not 16
            t = self.table.reshape(g * g * g, ns, P)
            t2 = np.concatenate([t[:, :-1], t[:, 1:]], axis=2) if ns > 1 else np.concatenate([t, t], axis=2)
            self._pairs = np.ascontiguousarray(t2.reshape(-1, 2 * P), dtype=np.float32)
        nsp = max(ns - 1, 1)
        u = np.cbrt(np.clip(np.asarray(xyz_y1, dtype=np.float64) * 100.0 / self.xyz_max, 0.0, 1.0)) * (g - 1)
        i0 = np.minimum(u.astype(np.int64), g - 2)
        f = (u - i0).astype(np.float32)
        if ns > 1:
            v = (np.clip(np.asarray(slope_deg, dtype=np.float64), self.slopes[0], self.slopes[-1])
                 - self.slopes[0]) / (self.slopes[1] - self.slopes[0])
            j0 = np.minimum(v.astype(np.int64), ns - 2)
            fs = (v - j0).astype(np.float32)
        else:
            j0 = np.zeros(u.shape[0], np.int64)
            fs = np.zeros(u.shape[0], np.float32)
        origin = ((i0[:, 0] * g + i0[:, 1]) * g + i0[:, 2]) * nsp + j0
        n = u.shape[0]
        out = np.empty((n, P), dtype=np.float64)
        # pieces of LOOKUP_PIECE pixels: each corner's rows are gathered (one row a pixel) and
        # turned channel-first, so that every operation runs on contiguous float32 rows in the
        # cache, in the order of the formula out += w * (lo + fs * (hi - lo)) over the 8
        # corners: the same values as the whole-array expression, 1.7-2.3x faster
        fT = np.ascontiguousarray(f.T)
        gT = 1.0 - fT
        for a in range(0, n, LOOKUP_PIECE):
            b = min(n, a + LOOKUP_PIECE)
            fa, ga, fsa, oa = fT[:, a:b], gT[:, a:b], fs[a:b], origin[a:b]
            acc = np.zeros((P, b - a), dtype=np.float32)
            for dx in (0, 1):
                wx = fa[0] if dx else ga[0]
                for dy in (0, 1):
                    wxy = wx * (fa[1] if dy else ga[1])
                    for dz in (0, 1):
                        w = wxy * (fa[2] if dz else ga[2])
                        corner = ((dx * g + dy) * g + dz) * nsp
                        pair = np.ascontiguousarray(self._pairs.take(oa + corner, axis=0).T)
                        lo, hi = pair[:P], pair[P:]
                        hi -= lo
                        hi *= fsa
                        hi += lo
                        hi *= w
                        acc += hi
            out[a:b] = acc.T
        return out

    def check(self, xyz_y1, slope_deg) -> dict:
        """Table against the exact AIB on the given pixels: Delta E00 of the 45:0 colour.

        Parameters
        ----------
        xyz_y1 : array_like, shape (n, 3)
            Flat XYZ of the pixels, Y = 1 scale.
        slope_deg : array_like, shape (n,)
            Slope angles, degrees.

        Returns
        -------
        dict
            ``points``, ``slopes``, ``n`` and the mean, 95th percentile and maximum Delta E00.
        """
        from appear_cli.colorimetry import delta_e_xyz

        a = self(xyz_y1, slope_deg)
        b = self.exact(xyz_y1, slope_deg)
        up = np.array([0.0, 0.0, 1.0])
        ya = render_model(self.model, a, up, (45.0, 180.0), (0.0, 0.0), self.white)
        yb = render_model(self.model, b, up, (45.0, 180.0), (0.0, 0.0), self.white)
        de = delta_e_xyz(ya * 100, yb * 100, self.white * 100, "de00")
        return {"points": self.g, "slopes": [float(x) for x in self.slopes], "n": int(len(de)),
                "de00_mean": float(np.mean(de)), "de00_p95": float(np.percentile(de, 95)),
                "de00_max": float(np.max(de))}
