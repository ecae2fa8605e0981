"""Sampling a function onto an iccMAX CLUT grid, and evaluating such a table.

A CLUT of ``d`` inputs with ``g`` points per input holds ``g**d`` rows in the ICC order: the
first input varies slowest, the last fastest (as in the reference's CLutElement TableData).
Inputs are on [0, 1]; node ``k`` of an input sits at ``k / (g - 1)``. Between nodes the
element interpolates multilinearly (trilinear for three inputs), which is what
:func:`interpolate` computes, independently of the engine.
"""

from __future__ import annotations

import itertools

import numpy as np

from appear_cli.errors import AppearError

#: Cap on the number of table entries (grid points x outputs) a profile may hold.
MAX_TABLE_ENTRIES = 4_000_000


def check_grid(points: int, n_in: int, n_out: int) -> None:
    """Refuse grids below 2 points or tables above :data:`MAX_TABLE_ENTRIES` before allocating.

    Parameters
    ----------
    points : int
        Grid points per input.
    n_in : int
        Number of inputs.
    n_out : int
        Number of outputs.

    Raises
    ------
    AppearError
        Fewer than 2 points, not a whole number, or too many entries.
    """
    if int(points) != points or points < 2:
        raise AppearError(f"CLUT grid: {points!r} points per input; need a whole number >= 2")
    entries = int(points) ** n_in * n_out
    if entries > MAX_TABLE_ENTRIES:
        raise AppearError(f"CLUT grid {points}^{n_in} x {n_out} outputs = {entries} entries is above "
                          f"the cap of {MAX_TABLE_ENTRIES}; choose fewer grid points")


def nodes(points: int, n_in: int) -> np.ndarray:
    """The grid nodes on [0, 1]^n_in in ICC table order (first input slowest).

    Parameters
    ----------
    points, n_in
        As :func:`check_grid`.

    Returns
    -------
    nodes : ndarray, shape (points**n_in, n_in)
        The nodes.
    """
    axis = np.linspace(0.0, 1.0, int(points))
    mesh = np.meshgrid(*([axis] * n_in), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


def sample(function, points: int, n_in: int, n_out: int, block: int = 65536) -> np.ndarray:
    """A function sampled on every node of a CLUT grid, in ICC order.

    Parameters
    ----------
    function : callable
        ``function(unit_inputs (k, n_in)) -> (k, n_out)``.
    points, n_in, n_out
        As :func:`check_grid`.
    block : int, optional
        Nodes per call of ``function``.

    Returns
    -------
    table : ndarray, shape (points**n_in, n_out)
        The samples.

    Raises
    ------
    AppearError
        A refused grid (:func:`check_grid`), a wrong shape returned, or a non-finite value.
    """
    check_grid(points, n_in, n_out)
    x = nodes(points, n_in)
    out = np.empty((x.shape[0], n_out), dtype=float)
    for s in range(0, x.shape[0], block):
        y = np.asarray(function(x[s:s + block]), dtype=float)
        if y.shape != (min(block, x.shape[0] - s), n_out):
            raise AppearError(f"CLUT sampling: function returned shape {y.shape}, expected (k, {n_out})")
        out[s:s + block] = y
    if not np.all(np.isfinite(out)):
        k = int(np.argwhere(~np.isfinite(out))[0][0])
        raise AppearError(f"CLUT sampling: the function is not finite at node {list(x[k])}")
    return out


def interpolate(table: np.ndarray, points: int, x: np.ndarray) -> np.ndarray:
    """Multilinear interpolation of an ICC-ordered ``table`` at unit inputs (clipped to [0, 1] first).

    Parameters
    ----------
    table : array_like, shape (points**n_in, n_out)
        The CLUT in ICC order.
    points : int
        Grid points per input.
    x : array_like, shape (..., n_in)
        Inputs on [0, 1].

    Returns
    -------
    ndarray, shape (..., n_out)
        The interpolated outputs, as the CLUT element computes them.
    """
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    n_in = x.shape[-1]
    g = int(points)
    grid = np.asarray(table, dtype=float).reshape((g,) * n_in + (-1,))
    pos = x * (g - 1)
    i0 = np.minimum(np.floor(pos).astype(int), g - 2)
    frac = pos - i0
    out = np.zeros(x.shape[:-1] + (grid.shape[-1],))
    for corner in itertools.product((0, 1), repeat=n_in):
        w = np.ones(x.shape[:-1])
        idx = []
        for d, c in enumerate(corner):
            w = w * (frac[..., d] if c else 1.0 - frac[..., d])
            idx.append(i0[..., d] + c)
        out += w[..., None] * grid[tuple(idx)]
    return out
