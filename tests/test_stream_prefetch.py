"""appear_cli.iccmax.cmm.stream.prefetched: the source's items in order, computed ahead on a
thread; errors raised at the item they replaced; leaving early stops the thread and closes
the source."""

from __future__ import annotations

import threading
import time

import pytest

from appear_cli.iccmax.cmm.stream import prefetched


def test_items_in_order_computed_on_another_thread():
    threads = set()

    def source():
        for i in range(50):
            threads.add(threading.current_thread().name)
            yield i * i

    assert list(prefetched(source(), depth=3)) == [i * i for i in range(50)]
    assert threads == {"appear-prefetch"}
    assert list(prefetched(iter([]))) == []


def test_at_most_depth_items_are_ahead():
    made = []

    def source():
        for i in range(20):
            made.append(i)
            yield i

    it = prefetched(source(), depth=2)
    assert next(it) == 0
    time.sleep(0.3)  # the producer runs until the queue is full: 2 waiting, 1 in its hand
    assert len(made) <= 4
    assert list(it) == list(range(1, 20))


def test_an_error_is_raised_at_its_item():
    def source():
        yield 1
        yield 2
        raise ValueError("bad block 3")

    got = []
    with pytest.raises(ValueError, match="bad block 3"):
        for x in prefetched(source()):
            got.append(x)
    assert got == [1, 2]


def test_leaving_early_stops_the_thread_and_closes_the_source():
    closed = threading.Event()

    def source():
        try:
            i = 0
            while True:
                yield i
                i += 1
        finally:
            closed.set()

    before = threading.active_count()
    it = prefetched(source(), depth=2)
    assert [next(it) for _ in range(5)] == [0, 1, 2, 3, 4]
    it.close()  # what a for loop left by an exception does
    assert closed.is_set()
    assert threading.active_count() == before
