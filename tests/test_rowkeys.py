"""appear_cli.rowkeys: the hashed grouping of rows equals np.unique's byte-wise grouping,
including after forced hash collisions (the exact fallback)."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli import rowkeys
from appear_cli.rowkeys import DistinctRows, unique_rows


def _bytes_groups(a):
    """Reference: np.unique over the rows' bytes -> number of groups, group id per row."""
    a = np.ascontiguousarray(a)
    v = a.view(np.dtype((np.void, a.dtype.itemsize * a.shape[1]))).ravel()
    u, inv = np.unique(v, return_inverse=True)
    return len(u), inv.reshape(-1)


def _same_partition(inv_a, inv_b) -> bool:
    """Two labelings of the same rows define the same grouping (labels may differ)."""
    pairs = np.unique(np.stack([inv_a, inv_b], 1), axis=0)
    return len(pairs) == len(np.unique(inv_a)) == len(np.unique(inv_b))


def _cases():
    rng = np.random.default_rng(3)
    yield rng.integers(-5, 5, (20000, 4)).astype(np.int32)                  # many duplicates
    yield rng.integers(0, 2**31 - 1, (5000, 4)).astype(np.int32)            # nearly all distinct
    f = rng.choice(np.array([0.0, -0.0, 1.5, np.nan, np.inf, 1e-45], np.float32), (6000, 3))
    yield f                                                                  # -0.0 != 0.0 by bytes
    yield rng.integers(0, 4, (7000, 3)).astype(np.uint8)
    yield rng.integers(0, 3, (7000, 3)).astype(np.uint16)
    yield rng.choice(np.array([0.25, -0.0, 0.0, 7.0]), (7000, 3))           # float64
    yield np.zeros((0, 3), np.float32)
    # image-like rows in runs (the run-start path): a chart's patches, quantised keys
    rows = rng.integers(-3, 3, (400, 4)).astype(np.int32)
    yield np.repeat(rows, rng.integers(1, 30, 400), axis=0)
    yield np.repeat(f[:300], rng.integers(1, 4, 300), axis=0)               # runs of ~2: both paths
    yield np.ones((1, 3), np.float32)


@pytest.mark.parametrize("a", list(_cases()), ids=lambda a: f"{a.dtype}-{a.shape[0]}")
def test_unique_rows_is_the_bytewise_grouping(a):
    n, ref = _bytes_groups(a)
    first, inverse, hashes = unique_rows(a)
    assert len(first) == n
    assert hashes is not None and len(hashes) == n and np.all(np.diff(hashes.astype(np.float64)) >= 0)
    # each row is reconstructed byte for byte from its group's representative
    assert a[first][inverse].tobytes() == a.tobytes()
    assert _same_partition(inverse, ref)


@pytest.mark.parametrize("a", list(_cases())[:4] + list(_cases())[7:9], ids=lambda a: f"{a.dtype}-{a.shape[0]}")
def test_collisions_fall_back_to_the_exact_grouping(a, monkeypatch):
    # every row hashes alike: the verification must notice and group byte-wise
    monkeypatch.setattr(rowkeys, "row_hashes", lambda rows: np.zeros(len(rows), np.uint64))
    n, ref = _bytes_groups(a)
    first, inverse, hashes = unique_rows(a)
    assert len(first) == n and a[first][inverse].tobytes() == a.tobytes()
    assert _same_partition(inverse, ref)
    if n > 1:
        assert hashes is None


@pytest.mark.parametrize("runs", [False, True])
@pytest.mark.parametrize("collide", [False, True])
def test_distinct_rows_counts_across_blocks(collide, runs, monkeypatch):
    rng = np.random.default_rng(11)
    a = rng.integers(0, 40, (30000, 3)).astype(np.float32) / 4
    if runs:  # an image's rows: the same value over several pixels (only run starts counted)
        a = np.repeat(a[:3000], rng.integers(1, 20, 3000), axis=0)[:30000]
    if collide:  # a few hash values only: collisions between blocks as well as inside them
        real = rowkeys.row_hashes
        monkeypatch.setattr(rowkeys, "row_hashes", lambda rows: real(rows) % np.uint64(7))
    seen = DistinctRows()
    counts = [seen.add(a[i:i + 4096]) for i in range(0, len(a), 4096)]
    expected = [_bytes_groups(a[:i + 4096])[0] for i in range(0, len(a), 4096)]
    assert counts == expected and seen.count == expected[-1]


def test_runs_are_grouped_from_their_starts(monkeypatch):
    # a row equal to the one before it is not hashed: only the run starts reach row_hashes
    rows = np.repeat(np.arange(30, dtype=np.int32).reshape(10, 3), 50, axis=0)
    seen = []
    real = rowkeys.row_hashes
    monkeypatch.setattr(rowkeys, "row_hashes", lambda w: seen.append(len(w)) or real(w))
    first, inverse, hashes = unique_rows(rows)
    assert seen == [10] and len(first) == 10
    assert rows[first][inverse].tobytes() == rows.tobytes()
