"""Exact distinct rows of small fixed-width numeric arrays, fast: 64-bit hashes, verified.

``np.unique`` of rows (``axis=0``, or a ``np.void`` view) sorts with a generic byte
comparison, several times slower than sorting one 64-bit integer per row. The soft proof
groups every pixel by value twice (:func:`appear_cli.softproof.pipeline.count_colours` over the
colour map's raw samples, :class:`appear_cli.softproof.aib.AIB` over its quantised keys), so
here each row (its bytes as 32-bit words) is hashed to one ``uint64``, the hashes are made unique by an
integer sort, and the grouping is then *verified* against the rows themselves: if two
different rows ever share a hash (about 2^-64 per pair), the exact byte-wise path is taken
instead. The result is the same grouping as ``np.unique`` of the rows' bytes (two rows are
equal when all their bytes are: ``-0.0 != 0.0`` and NaN payloads count), in hash order.

Rows of images come in runs (a patch of a chart is one colour along a row; quantised keys
repeat over several pixels): a row equal to the one before it joins that row's group without
being hashed or sorted. Only the starts of runs are grouped, which is exact (each row equals
its run's start, byte for byte, by the comparison that found the run).
"""

from __future__ import annotations

import numpy as np

#: Odd 64-bit multipliers of the row hash (splitmix64's and the golden ratio's).
_MIX = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB))


def _words(rows: np.ndarray) -> np.ndarray:
    """``(n, k)`` uint32 words of the rows' bytes: a view for 4- and 8-byte items, widened for
    1- and 2-byte items (equal rows, and only they, give equal words)."""
    a = np.ascontiguousarray(rows)
    if a.ndim != 2:
        raise ValueError(f"rows must be a 2-D array, got shape {a.shape}")
    size = a.dtype.itemsize
    if size in (4, 8):
        return a.view(np.uint32)
    if size in (1, 2):
        return a.view(np.uint8 if size == 1 else np.uint16).astype(np.uint32)
    raise ValueError(f"rows of {a.dtype} items are not supported")


def row_hashes(rows: np.ndarray) -> np.ndarray:
    """One ``uint64`` per row of a 2-D numeric array.

    A multiply-xorshift mix of the row's 32-bit words: equal rows give equal hashes; different
    rows almost never collide.

    Parameters
    ----------
    rows : ndarray, shape (n, k)
        Items of 1, 2, 4 or 8 bytes.

    Returns
    -------
    ndarray, shape (n,)
        uint64.

    Raises
    ------
    ValueError
        An array that is not 2-D, or items of another size.
    """
    w = _words(rows)
    h = np.full(w.shape[0], _MIX[0], dtype=np.uint64)
    with np.errstate(over="ignore"):
        for j in range(w.shape[1]):
            h ^= w[:, j].astype(np.uint64)
            h *= _MIX[1]
            h ^= h >> np.uint64(31)
        h *= _MIX[2]
        h ^= h >> np.uint64(29)
    return h


def _voids(w: np.ndarray) -> np.ndarray:
    """One ``np.void`` item per row of uint32 words (what ``np.unique`` sorts byte-wise)."""
    return np.ascontiguousarray(w).view(np.dtype((np.void, 4 * w.shape[1]))).ravel()


def _bytewise(w: np.ndarray):
    _, first, inverse = np.unique(_voids(w), return_index=True, return_inverse=True)
    return first, inverse.reshape(-1)


def _unique_hashes(h: np.ndarray):
    """``np.unique(h, return_index=True, return_inverse=True)`` with one unstable integer sort.

    ``np.unique`` asks for a stable sort when indices are wanted (the *first* occurrence); any
    occurrence serves here (the rows of a group are verified equal), and numpy's quicksort of
    ``uint64`` is about 3x its stable sort (8.5 against 29 ms for 250,000 keys): the whole
    grouping takes half the time. Deterministic all the same: the same hashes give the same
    permutation.
    """
    perm = np.argsort(h)
    s = h[perm]
    new = np.empty(len(s), dtype=bool)
    new[:1] = True
    np.not_equal(s[1:], s[:-1], out=new[1:])
    inverse = np.empty(len(h), dtype=np.intp)
    inverse[perm] = np.cumsum(new) - 1
    return s[new], perm[new], inverse


def _run_starts(w: np.ndarray) -> np.ndarray:
    """Flags of the rows of ``(n, k)`` words that differ from the row before them (the first
    row is a start)."""
    if w.shape[1] % 2 == 0 and w.flags.c_contiguous:
        w = w.view(np.uint64)  # half as many comparisons; the same equality
    new = np.empty(w.shape[0], dtype=bool)
    new[:1] = True
    if w.shape[0] > 1:
        np.not_equal(w[1:, 0], w[:-1, 0], out=new[1:])
        for j in range(1, w.shape[1]):
            new[1:] |= w[1:, j] != w[:-1, j]
    return new


def unique_rows(rows: np.ndarray, hashes: np.ndarray | None = None):
    """The distinct rows of a 2-D array, grouped by hash and verified byte for byte.

    Parameters
    ----------
    rows : ndarray, shape (n, k)
        As :func:`row_hashes`.
    hashes : ndarray, shape (n,), optional
        The rows' hashes when already computed (:func:`row_hashes`).

    Returns
    -------
    first : ndarray of int
        Index of one row of each distinct value.
    inverse : ndarray of int, shape (n,)
        Index of each row's value in that list (``rows[first][inverse]`` equals ``rows``
        byte for byte).
    hashes_of_unique : ndarray of uint64 or None
        The distinct values' hashes, sorted; None after a collision, when the exact byte-wise
        grouping of ``np.unique`` was used instead.
    """
    w = _words(rows)
    if hashes is None:
        runs = _runs(w)
        if runs is not None:  # runs: group their starts, each row joins its run's
            new, starts = runs
            first, inverse, uh = _grouped(np.take(w, starts, axis=0), None)
            return np.take(starts, first), np.take(inverse, np.cumsum(new) - 1), uh
    return _grouped(w, hashes)


def _runs(w: np.ndarray):
    """``(flags, indices)`` of the run starts of ``(n, k)`` words, or None when runs are too
    few to be worth it (more than half the rows start one)."""
    if w.shape[0] < 2:
        return None
    new = _run_starts(w)
    starts = np.flatnonzero(new)
    return (new, starts) if 2 * len(starts) <= w.shape[0] else None


def _grouped(w: np.ndarray, hashes: np.ndarray | None):
    """:func:`unique_rows` of ``(n, k)`` words without looking for runs."""
    h = row_hashes(w) if hashes is None else hashes
    uh, first, inverse = _unique_hashes(h)
    # np.take: fancy indexing of 2-D rows is ~6x slower (17 against 2.7 ms for 256k rows)
    if np.array_equal(np.take(np.take(w, first, axis=0), inverse, axis=0), w):
        return first, inverse, uh
    first, inverse = _bytewise(w)
    return first, inverse, None


class DistinctRows:
    """A growing set of distinct rows, counted exactly.

    :meth:`add` blocks, :attr:`count` so far (rows of one dtype and width). Hash-sorted with
    the rows kept to verify every match.
    """

    def __init__(self):
        self._h = np.empty(0, dtype=np.uint64)
        self._rows = None
        self._exact = None      # np.void set once a hash collision was seen

    @property
    def count(self) -> int:
        if self._exact is not None:
            return int(len(self._exact))
        return int(len(self._h))

    def add(self, rows: np.ndarray) -> int:
        """Add a block of rows; returns the count of distinct rows seen so far.

        Parameters
        ----------
        rows : ndarray, shape (n, k)
            As :func:`row_hashes`, of the dtype and width of the earlier blocks.

        Returns
        -------
        int
        """
        w = _words(rows)
        if self._exact is not None:
            self._exact = np.union1d(self._exact, np.unique(_voids(w)))
            return self.count
        runs = _runs(w)  # the distinct rows only (no inverse wanted): of the run starts
        if runs is not None:
            w = np.take(w, runs[1], axis=0)
        first, _, uh = _grouped(w, None)
        block = np.take(w, first, axis=0)
        if uh is not None:
            allrows = block if self._rows is None else np.concatenate([self._rows, block])
            allh = np.concatenate([self._h, uh])
            f, inv, u = unique_rows(allrows, allh)
            if u is not None:
                self._h, self._rows = u, allrows[f]
                return self.count
        # a collision somewhere: count byte-wise from here on (exact, slower)
        old = np.empty((0, w.shape[1]), np.uint32) if self._rows is None else self._rows
        self._exact = np.unique(_voids(np.concatenate([old, block])))
        return self.count
