"""A chain over a TIFF image, chunk by chunk on threads (issue #12).

The image is read by blocks of rows (whole strips or tiles) in the calling thread, cut into
chunks of about :data:`CHUNK_PIXELS` pixels (a few rows: small enough that a chunk and the
pipeline's intermediate blocks stay in the L2 cache), and the chunks run through the chain
on a pool of threads: numpy releases the GIL in its loops, so the cores compute different
chunks at once. Results are encoded in the worker (one transposing copy from the chain's
channel-first blocks straight into the output chunk) and handed to the
:class:`~appear_cli.io.tiff.TiffWriter` in image order; its own thread writes them, so
reading, computing and writing overlap. At most ``2 * threads + 2`` chunks are in flight:
memory does not grow with the image.

Each chunk's values are what :meth:`~appear_cli.iccmax.cmm.chain.Chain.run` gives for those
pixels alone (every stage is pixel-wise), so the output is byte-identical whatever the
number of threads or the chunk size.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from appear_cli.parallel import default_threads

#: Pixels per chunk a thread runs through the chain (measured: docs/cmm.md).
CHUNK_PIXELS = 1 << 14

#: Pixels per block read from the input (rounded up to whole strips or tiles).
READ_PIXELS = 1 << 18


def one_blas_thread():
    """A context running BLAS on one thread: the chunks are the parallelism.

    OpenBLAS's own threads on top of them (or beside other processes' work) made a 36 x 20
    float32 matrix product on 8192 pixels 30 times slower (1.6 ms -> 46 ms at load 9,
    docs/cmm.md).

    Returns
    -------
    threadpoolctl.threadpool_limits
        The context manager.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def run_tiff(chain, reader, writer, out_dtype, *, threads: int | None = None,
             block_rows: int | None = None, chunk_pixels: int = CHUNK_PIXELS,
             before=None, keep=None, progress=None) -> dict:
    """Run a chain over every pixel of a TIFF into a TIFF writer, chunk by chunk on threads.

    Parameters
    ----------
    chain : Chain
        The transform chain (:class:`~appear_cli.iccmax.cmm.chain.Chain`), run on unit
        floats (``icEncodeFloat`` in and out).
    reader : TiffReader
        The input image (:func:`appear_cli.io.tiff.open_tiff`), read by blocks of rows.
    writer : TiffWriter
        The output (:class:`~appear_cli.io.tiff.TiffWriter`), given the chunks in order.
    out_dtype : str or numpy.dtype
        The output samples' type (``float32``, ``uint16``, ``uint8``).
    threads : int or None, optional
        Worker threads (None: :func:`default_threads`; 1 runs the chain in the calling
        thread).
    block_rows : int or None, optional
        Rows per chunk (default about ``chunk_pixels`` pixels).
    chunk_pixels : int, optional
        Pixels per chunk when ``block_rows`` is not given.
    before : callable or None, optional
        ``before(y0, x)``: called in order in the calling thread with each chunk's first row
        and its unit-float pixels, shape (h * width, channels), before it runs (the trace).
    keep : callable or None, optional
        ``keep(y0, y)``: called in order with each chunk's float result, shape
        (h, width, n_out) (the preview).
    progress : Progress or None, optional
        Advanced by the rows written (:class:`~appear_cli.progress.Progress`).

    Returns
    -------
    dict
        ``{"clipped_samples": n}``: for an integer ``out_dtype``, how many output samples
        lay outside [0, 1] (or were NaN) and were clipped to the encoding's range.
    """
    from appear_cli.io.tiff import from_unit_float, to_unit_float

    threads = default_threads() if threads is None else max(1, int(threads))
    width, channels, n_out = reader.width, reader.channels, chain.n_out
    rows = max(1, int(block_rows) if block_rows else chunk_pixels // width)
    read_rows = max(rows, READ_PIXELS // width)

    integer = np.dtype(out_dtype).kind in "ui"
    clipped = [0]

    def work(part: np.ndarray):
        h = part.shape[0]
        x = to_unit_float(part).reshape(-1, channels)
        y = chain.run(x, "icEncodeFloat", "icEncodeFloat").reshape(h, width, n_out)
        n_clip = int(np.count_nonzero(~((y >= 0.0) & (y <= 1.0)))) if integer else 0
        out = np.ascontiguousarray(from_unit_float(y, out_dtype))
        return out, (y if keep is not None else None), n_clip

    def finish(y0: int, result) -> None:
        out, y, n_clip = result
        clipped[0] += n_clip
        writer.write(out, handover=True)
        if keep is not None:
            keep(y0, y)
        if progress is not None:
            progress.advance(out.shape[0])

    def chunks():
        for y0, block in reader.blocks(rows=read_rows):
            for c0 in range(0, block.shape[0], rows):
                part = block[c0:c0 + rows]
                if before is not None:
                    before(y0 + c0, to_unit_float(part).reshape(-1, channels))
                yield y0 + c0, part

    with one_blas_thread():
        run_ordered(work, finish, chunks(), threads)
    return {"clipped_samples": clipped[0]}


def run_ordered(work, finish, items, threads: int) -> None:
    """Run work items on a pool of threads and finish their results in the items' order.

    At most ``2 * threads + 2`` results wait, so memory does not grow with the input; on an
    error the waiting items are cancelled and the error raised.

    Parameters
    ----------
    work : callable
        ``work(item) -> result``, run on the pool's threads.
    finish : callable
        ``finish(key, result)``, called in the calling thread in the items' order (so
        outputs are written in order).
    items : iterable of tuple
        ``(key, item)`` pairs.
    threads : int
        Worker threads; 1 or fewer runs everything in the calling thread.
    """
    if threads <= 1:
        for key, item in items:
            finish(key, work(item))
        return
    from concurrent.futures import ThreadPoolExecutor

    pending: deque = deque()
    limit = 2 * threads + 2
    with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="appear-apply") as pool:
        try:
            for y0, part in items:
                pending.append((y0, pool.submit(work, part)))
                while len(pending) >= limit:
                    y, fut = pending.popleft()
                    finish(y, fut.result())
            while pending:
                y, fut = pending.popleft()
                finish(y, fut.result())
        except BaseException:
            for _, fut in pending:
                fut.cancel()
            raise


def prefetched(items, depth: int = 2):
    """Iterate ``items`` with up to ``depth`` of the next ones computed ahead on a thread.

    For a pipeline whose later step must run in order on the calling thread (the soft proof's
    AIB, with its memo of distinct colours): the earlier, per-block step (reading, normals)
    runs meanwhile on its own thread (numpy releases the GIL). The items and their order are
    those of ``items``; an error there is raised here, at the item it replaced; leaving the
    loop early stops the thread and closes ``items`` (before this generator returns).

    Parameters
    ----------
    items : iterable
        The source (a generator is closed on its thread when done or stopped).
    depth : int, optional
        Items computed ahead at most (memory: ``depth + 1`` items alive).

    Yields
    ------
    object
        The items of ``items``, in order.
    """
    import queue
    import threading

    box: queue.Queue = queue.Queue(maxsize=max(1, int(depth)))
    stop = threading.Event()
    end = object()

    def put(entry) -> bool:
        while not stop.is_set():
            try:
                box.put(entry, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        try:
            for item in items:
                if not put((True, item)):
                    return
            put((True, end))
        except BaseException as exc:  # handed to the consumer, raised there
            put((False, exc))
        finally:
            close = getattr(items, "close", None)
            if close is not None:
                close()

    thread = threading.Thread(target=produce, name="appear-prefetch", daemon=True)
    thread.start()
    try:
        while True:
            ok, item = box.get()
            if not ok:
                raise item
            if item is end:
                return
            yield item
    finally:
        stop.set()
        thread.join()
