"""appear_cli.parallel: independent blocks on threads give the result of one thread; errors
reach the caller."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from appear_cli.parallel import default_threads, for_each_block


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("n,block", [(0, 4), (1, 4), (10, 3), (1000, 64)])
def test_every_block_once_whatever_the_threads(n, block, threads):
    x = np.arange(n, dtype=float)
    out = np.full(n, np.nan)
    seen = []
    lock = threading.Lock()

    def fn(a, b):
        out[a:b] = np.sqrt(x[a:b])
        with lock:
            seen.append((a, b))

    for_each_block(fn, n, block, threads)
    assert out.tobytes() == np.sqrt(x).tobytes()
    assert sorted(seen) == [(a, min(a + block, n)) for a in range(0, n, block)]


def test_blocks_run_on_pool_threads_and_errors_reach_the_caller():
    names = set()

    def fn(a, b):
        names.add(threading.current_thread().name)
        if a == 30:
            raise ValueError("block at 30")

    with pytest.raises(ValueError, match="block at 30"):
        for_each_block(fn, 100, 10, threads=2)
    assert names and all(n.startswith("appear-block") for n in names)
    assert default_threads() >= 1
