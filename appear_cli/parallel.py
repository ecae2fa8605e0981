"""Threads for independent blocks of numpy work (numpy releases the GIL in its loops).

:func:`default_threads` is the one place that says how many cores a run uses;
:func:`for_each_block` runs a function over the blocks of a range on a pool of threads, for
work whose blocks are independent (each writes its own slice of preallocated outputs), so the
result is the same, byte for byte, whatever the number of threads.
"""

from __future__ import annotations

import os


def default_threads() -> int:
    """The cores this process may run on.

    Returns
    -------
    int
        At least 1 (the scheduler affinity where the platform has one, else ``os.cpu_count()``).
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def for_each_block(fn, n: int, block: int, threads: int | None = None) -> None:
    """Call ``fn(a, b)`` for the blocks ``[a, b)`` of ``range(n)``, on threads.

    Parameters
    ----------
    fn : callable
        ``fn(a, b)``; its results are not collected (it writes its own slice of outputs).
        Blocks must be independent of each other.
    n : int
        Items in all.
    block : int
        Items per block (the last may be shorter).
    threads : int or None, optional
        Threads (None: :func:`default_threads`); one block, or 1 thread, runs in the caller.

    Raises
    ------
    Exception
        The first error of a block, after the others were cancelled or finished.
    """
    spans = [(a, min(a + block, n)) for a in range(0, n, max(1, int(block)))]
    threads = default_threads() if threads is None else max(1, int(threads))
    if len(spans) <= 1 or threads <= 1:
        for a, b in spans:
            fn(a, b)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(threads, len(spans)), thread_name_prefix="appear-block") as pool:
        futures = [pool.submit(fn, a, b) for a, b in spans]
        try:
            for f in futures:
                f.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise
