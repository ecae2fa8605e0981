"""The AIB sampled on a table (Article V's lookup-table suggestion; seed 3.1.4, Table 3.2).

For images with many distinct colours: :class:`AIBTable` tabulates an exact
:class:`appear_cli.softproof.aib.AIB` on cube-root-spaced flat XYZ nodes times slope angles and
interpolates quadrilinearly; :meth:`AIBTable.check` measures its agreement with the exact path.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.parallel import for_each_block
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

    The nodes are evaluated when pixels first fall in a cell they bound (most of the XYZ cube
    is no printable colour: the 4000^2 continuous-tone benchmark touches a fraction of the
    467,181 nodes of 33^3 x 13 slopes); each node's value is the exact AIB's at it, so the
    lookups are those of the whole table. ``distinct_evaluated`` counts the nodes evaluated.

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
        self._nodes = t[:, None] * self.xyz_max[None, :]                 # (g, 3)
        g, ns = self.g, len(self.slopes)
        nsp = max(ns - 1, 1)
        P = aib.model.n_parameters
        # filled as pixels need them (a node's value does not depend on which others are
        # computed: the same table, only the nodes an image touches are evaluated)
        self.table = np.full((g ** 3 * ns, P), np.nan)                   # (g^3 S, P)
        self._node_done = np.zeros(g ** 3 * ns, dtype=bool)
        # each row holds the parameters at two neighbouring slope nodes: 8 gathers, not 16
        self._pairs = np.zeros((g ** 3 * nsp, 2 * P), dtype=np.float32)
        self._cell_done = np.zeros(g ** 3 * nsp, dtype=bool)
        # the 8 corners' offsets from a cell's first pair row, in (dx, dy, dz) order
        self._corners = np.array([((dx * g + dy) * g + dz) * nsp
                                  for dx in (0, 1) for dy in (0, 1) for dz in (0, 1)])
        self.distinct_evaluated = 0

    def _evaluate_nodes(self, ids: np.ndarray) -> None:
        """Evaluate the exact AIB at table nodes ``ids`` (flat indices of (g, g, g, S))."""
        g, ns = self.g, len(self.slopes)
        ix, iy, iz, j = np.unravel_index(ids, (g, g, g, ns))
        flat = np.stack([self._nodes[ix, 0], self._nodes[iy, 1], self._nodes[iz, 2]], axis=-1)
        aib = self.exact
        adjusted = flat if aib._adjust is None else aib._adjust(flat, self.slopes[j])
        self.table[ids] = np.asarray(aib._interpolate(adjusted), dtype=np.float64)
        self._node_done[ids] = True
        self.distinct_evaluated += len(ids)

    def _prepare(self, origin: np.ndarray) -> None:
        """Make the pair rows of the cells at ``origin`` ready (their corner nodes evaluated)."""
        ns = len(self.slopes)
        nsp, P = max(ns - 1, 1), self.table.shape[1]
        mark = np.zeros(len(self._cell_done), dtype=bool)
        mark[origin] = True
        cells = np.flatnonzero(mark & ~self._cell_done)
        if not len(cells):
            return
        rows = np.unique((cells[:, None] + self._corners[None, :]).ravel())
        m, j = np.divmod(rows, nsp)
        lo = m * ns + j
        hi = lo + 1 if ns > 1 else lo
        need = np.unique(np.concatenate([lo, hi]))
        need = need[~self._node_done[need]]
        if len(need):
            self._evaluate_nodes(need)
        self._pairs[rows, :P] = self.table[lo]
        self._pairs[rows, P:] = self.table[hi]
        self._cell_done[cells] = True

    def __call__(self, xyz_y1, slope_deg) -> np.ndarray:
        g, ns = self.g, len(self.slopes)
        P = self.table.shape[1]
        nsp = max(ns - 1, 1)
        xyz = np.asarray(xyz_y1, dtype=np.float64)
        slope = np.asarray(slope_deg, dtype=np.float64)
        n = xyz.shape[0]
        fT = np.empty((3, n), dtype=np.float32)     # cell fractions, channel-first
        fs = np.empty(n, dtype=np.float32)          # slope fraction
        origin = np.empty(n, dtype=np.int64)        # the cell's first pair row

        def cells(a: int, b: int) -> None:  # per pixel: on threads, the same values
            u = np.cbrt(np.clip(xyz[a:b] * 100.0 / self.xyz_max, 0.0, 1.0)) * (g - 1)
            i0 = np.minimum(u.astype(np.int64), g - 2)
            fT[:, a:b] = (u - i0).astype(np.float32).T
            if ns > 1:
                v = (np.clip(slope[a:b], self.slopes[0], self.slopes[-1])
                     - self.slopes[0]) / (self.slopes[1] - self.slopes[0])
                j0 = np.minimum(v.astype(np.int64), ns - 2)
                fs[a:b] = (v - j0).astype(np.float32)
            else:
                j0 = 0
                fs[a:b] = 0.0
            origin[a:b] = ((i0[:, 0] * g + i0[:, 1]) * g + i0[:, 2]) * nsp + j0

        for_each_block(cells, n, LOOKUP_PIECE)
        self._prepare(origin)  # in order: the nodes the new cells need
        out = np.empty((n, P), dtype=np.float64)
        # pieces of LOOKUP_PIECE pixels: each corner's rows are gathered (one row a pixel) and
        # turned channel-first, so that every operation runs on contiguous float32 rows in the
        # cache, in the order of the formula out += w * (lo + fs * (hi - lo)) over the 8
        # corners: the same values as the whole-array expression, 1.7-2.3x faster

        def piece(a: int, b: int) -> None:  # pieces are independent: on threads, the same values
            fa, fsa, oa = fT[:, a:b], fs[a:b], origin[a:b]
            ga = 1.0 - fa
            acc = np.zeros((P, b - a), dtype=np.float32)
            for dx in (0, 1):
                wx = fa[0] if dx else ga[0]
                for dy in (0, 1):
                    wxy = wx * (fa[1] if dy else ga[1])
                    for dz in (0, 1):
                        w = wxy * (fa[2] if dz else ga[2])
                        corner = self._corners[(dx * 2 + dy) * 2 + dz]
                        pair = np.ascontiguousarray(self._pairs.take(oa + corner, axis=0).T)
                        lo, hi = pair[:P], pair[P:]
                        hi -= lo
                        hi *= fsa
                        hi += lo
                        hi *= w
                        acc += hi
            out[a:b] = acc.T

        for_each_block(piece, n, LOOKUP_PIECE)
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
