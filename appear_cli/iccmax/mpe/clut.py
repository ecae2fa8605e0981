"""``CLutElement`` and ``ExtCLutElement``: n-dimensional colour look-up tables.

The grid (``GridPoints``, one count per input, or ``GridGranularity``) is checked against
:class:`~appear_cli.iccmax.mpe.base.Limits` before the table is allocated. Inputs are
clipped to [0, 1] (the reference's ``UnitClip``; NaN stays NaN and gives NaN, as the
reference's arithmetic does). Interpolation is the reference's ``CIccCLUT``: n-linear
(``Interp1d`` ... ``Interp6d``, ``InterpND``: corner weights multiplied in float32, corners
summed in the reference's order, first input = least significant corner bit) or, for three
inputs when asked, tetrahedral (``Interp3dTetra``). The first input varies slowest in the
table. An ``ExtCLutElement`` with ``StorageType`` 1 / 2 / 3 holds its table as float16 /
uint16 / uint8, as a binary profile would.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.mpe.curves import quantise
from appear_cli.iccmax.xmlsafe import node_numbers, read_data_file, resolve_inside, where_of

F32 = np.float32
INTERPOLATIONS = ("linear", "tetrahedral")


class CLutElement(Element):
    """An n-dimensional colour look-up table, interpolated as the reference's ``CIccCLUT``.

    Parameters
    ----------
    grid : tuple of int
        Grid points per input (2-255), the first input varying slowest in the table.
    table : numpy.ndarray
        The values, shape (points, n_out) or flattened (taken as float32).
    n_out : int
        The output channels.
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    interpolation : str, optional
        ``"linear"`` (n-linear) or ``"tetrahedral"`` (three inputs; :data:`INTERPOLATIONS`).
    """

    kind = "CLutElement"

    def __init__(self, grid: tuple[int, ...], table: np.ndarray, n_out: int, name=None,
                 where="", interpolation: str = "linear"):
        super().__init__(len(grid), n_out, name, where)
        self.grid = tuple(int(g) for g in grid)
        # held as (n_out, points), contiguous: each corner gathers one row per output
        self._table_t = np.ascontiguousarray(table.astype(F32).reshape(-1, n_out).T)
        self.interpolation = interpolation
        strides = []
        s = 1
        for g in reversed(self.grid):
            strides.append(s)
            s *= g
        self.strides = np.array(list(reversed(strides)), dtype=np.int64)   # in points

    def set_interpolation(self, mode: str) -> None:
        if mode not in INTERPOLATIONS:
            raise AppearError(f"unknown CLUT interpolation {mode!r} (one of {', '.join(INTERPOLATIONS)})",
                              where=self.where or None)
        self.interpolation = mode

    def _cell(self, X):
        """Base point index and fractions per input (reference rules)."""
        n = X.shape[1]
        base = np.zeros(n, dtype=np.int64)
        fr = []
        with np.errstate(invalid="ignore"):
            for k, g in enumerate(self.grid):
                m = F32(g - 1)
                v = X[k]
                # (float32 in, float32 out: astype(copy=False) only guards other dtypes)
                v = np.where(v < 0, F32(0.0), np.where(v > 1, F32(1.0), v))
                v = v.astype(F32, copy=False)
                x = (v * m).astype(F32, copy=False)
                nan = np.isnan(x)
                i = np.floor(np.where(nan, F32(0.0), x)).astype(np.int64)
                u = (x - i.astype(F32)).astype(F32, copy=False)
                top = i >= g - 1
                i = np.where(top, g - 2, i)
                u = np.where(top, F32(1.0), u).astype(F32)
                base += i * self.strides[k]
                fr.append(u)
        return base, fr

    def apply_cf(self, X, env=None, tracer=None):
        base, fr = self._cell(X)
        if self.n_in == 3 and self.interpolation == "tetrahedral":
            return self._tetra(base, fr)
        nd = self.n_in
        # Corner weights: the product of each input's fraction or its complement, last input
        # first (as the reference multiplies), in float32. Corners that share their last
        # inputs share that partial product, so the products are built a level (an input)
        # at a time: the same float32 operations in the same order, 2^(n+1) - 4 multiplies
        # instead of n 2^n. weights[c] belongs to corner c (bit k = input k's upper point).
        one_minus = [(F32(1.0) - f).astype(F32, copy=False) for f in fr]
        weights = [one_minus[nd - 1], fr[nd - 1]]
        offsets = [0, int(self.strides[nd - 1])]
        for k in range(nd - 2, -1, -1):
            weights = [(w * f).astype(F32, copy=False) for w in weights
                       for f in (one_minus[k], fr[k])]
            offsets = [o + bit * int(self.strides[k]) for o in offsets for bit in (0, 1)]
        # each level appends input k's bit below the others, so entry c is corner c
        table_t = self._table_t
        out = np.zeros((self.n_out, X.shape[1]), dtype=F32)
        idx = np.empty_like(base)
        vals = np.empty((self.n_out, X.shape[1]), dtype=F32)
        for w, off in zip(weights, offsets):    # corners summed in the reference's order
            np.add(base, off, out=idx)
            np.take(table_t, idx, axis=1, out=vals)
            vals *= w
            out += vals
        return out

    @property
    def table(self) -> np.ndarray:
        """The table, (points, n_out) float32 (a view)."""
        return self._table_t.T

    def _tetra(self, base, fr):
        v, u, t = fr      # first, second, third input fractions (reference names)
        s0, s1, s2 = (int(s) for s in self.strides)
        T = self._table_t
        p = lambda a, b, c: T[:, base + a * s0 + b * s1 + c * s2]   # noqa: E731
        n000, n001, n010, n011 = p(0, 0, 0), p(1, 0, 0), p(0, 1, 0), p(1, 1, 0)
        n100, n101, n110, n111 = p(0, 0, 1), p(1, 0, 1), p(0, 1, 1), p(1, 1, 1)
        c1 = (t < u) & (t > v)
        c2 = (t < u) & ~(t > v) & (u < v)
        c3 = (t < u) & ~(t > v) & ~(u < v)
        c4 = ~(t < u) & (t < v)
        c5 = ~(t < u) & ~(t < v) & (u < v)
        out = n000 + t * (n100 - n000) + u * (n110 - n100) + v * (n111 - n110)
        out = np.where(c5, n000 + t * (n100 - n000) + u * (n111 - n101) + v * (n101 - n100), out)
        out = np.where(c4, n000 + t * (n101 - n001) + u * (n111 - n101) + v * (n001 - n000), out)
        out = np.where(c3, n000 + t * (n111 - n011) + u * (n010 - n000) + v * (n011 - n010), out)
        out = np.where(c2, n000 + t * (n111 - n011) + u * (n011 - n001) + v * (n001 - n000), out)
        out = np.where(c1, n000 + t * (n110 - n010) + u * (n010 - n000) + v * (n111 - n110), out)
        return out.astype(F32)


class ExtCLutElement(CLutElement):
    """An extended CLUT: as :class:`CLutElement`, its table stored as ``StorageType`` says.

    The values are quantised by :func:`~appear_cli.iccmax.mpe.curves.quantise` when parsed
    (float16 / uint16 / uint8 for storage 1 / 2 / 3), as a binary profile holds them.
    """

    kind = "ExtCLutElement"


_FILE_ENC = {"int8": "uint8", "int16": "uint16", "float": "float32"}


def parse_clut(node, base_dir, limits: Limits = DEFAULT_LIMITS):
    """Parse a ``CLutElement`` or ``ExtCLutElement``, the grid checked before allocating.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`; ``TableData`` inline or in a file
        of ``base_dir`` (``FileEncoding`` int8 / int16 / float).

    Returns
    -------
    CLutElement or ExtCLutElement
        As the node's tag.

    Raises
    ------
    AppearError
        Too many inputs, no or bad grid sizes (integers 2..255, one per input), a grid over
        ``limits.max_clut_values``, no ``TableData`` or not as many values as the grid needs,
        a bad ``StorageType``.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in > limits.max_clut_inputs:
        raise AppearError(f"{node.tag} with {n_in} inputs (at most {limits.max_clut_inputs})",
                          where=w)
    gnode = node.find("GridPoints")
    if gnode is not None:
        grid = node_numbers(gnode, where_of(gnode), np.float64, limit=n_in,
                            what=f"GridPoints of {n_in} inputs")
        if grid.size != n_in:
            raise AppearError(f"GridPoints lists {grid.size} sizes for {n_in} inputs",
                              where=where_of(gnode))
    elif node.get("GridGranularity") is not None:
        try:
            grid = np.full(n_in, float(int(node.get("GridGranularity"))))
        except ValueError:
            raise AppearError("GridGranularity must be an integer", where=w) from None
    else:
        raise AppearError(f"{node.tag} without GridPoints", where=w)
    if np.any(grid != np.floor(grid)) or np.any(grid < 2) or np.any(grid > 255):
        raise AppearError(f"grid sizes must be integers 2..255, got {grid.tolist()}", where=w)
    points = 1
    for g in grid:
        points *= int(g)
        if points * n_out > limits.max_clut_values:
            raise AppearError(f"CLUT of {'x'.join(str(int(x)) for x in grid)} points x {n_out} "
                              f"outputs exceeds the cap of {limits.max_clut_values} values",
                              where=w)
    table_node = node.find("TableData")
    if table_node is None:
        raise AppearError(f"{node.tag} without TableData", where=w)
    tw = where_of(table_node)
    fname = table_node.get("Filename") or table_node.get("File")
    if fname:
        path = resolve_inside(base_dir, fname, tw)
        enc = _FILE_ENC.get(table_node.get("FileEncoding", "float"), None)
        if enc is None:
            raise AppearError(f"unknown FileEncoding {table_node.get('FileEncoding')!r}", where=tw)
        values = read_data_file(path, table_node.get("Format", "text"), enc, tw,
                                table_node.get("Endian", "big"), limit=points * n_out,
                                what=f"the {points} x {n_out} CLUT")
    else:
        values = node_numbers(table_node, tw, limit=points * n_out,
                              what=f"the {points} x {n_out} CLUT")
    if values.size != points * n_out:
        raise AppearError(f"TableData has {values.size} values, the grid needs {points * n_out}",
                          where=tw)
    cls = ExtCLutElement if node.tag == "ExtCLutElement" else CLutElement
    if cls is ExtCLutElement:
        try:
            storage = int(node.get("StorageType", "0"))
        except ValueError:
            raise AppearError("StorageType must be an integer", where=w) from None
        values = quantise(values, storage, w)
    return cls(tuple(int(g) for g in grid), values, n_out, node.get("Name"), w)
