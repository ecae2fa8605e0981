"""``appear apply --scheduler``: a chain over a TIFF image's tiles as tasks on a Dask cluster.

The client (this process) opens the input's header, builds the chain once to check it and to
know its output, and cuts the image into task tiles (:func:`task_tiles`). The chain reaches
every worker ONCE, as a :class:`ChainPlugin` (a ``distributed.WorkerPlugin``): it carries a
:class:`ChainSpec` (the profiles' absolute paths, each file's SHA-256, its environment and
intent) and builds the :class:`~appear_cli.iccmax.cmm.chain.Chain` when the worker starts it,
also on workers that join later (a restarted one). Profiles are XML or binary (iccMAX v5 and
ICC v2/v4, told by their first bytes, run natively in float as in the local path: each worker
loads the files itself, :func:`~appear_cli.iccmax.cmm.profile.load_profile`). Chains hold
parsed XML and do not pickle; the spec does, and the plugin's name is the spec's digest, so a
second image with the same chain (``--batch``) reuses the built chain.

Each task (:func:`run_tile`) reads its tile window from the input (``TiffReader.window``:
the workers must see the input and the profiles under the same paths), runs the chain and
returns the encoded block (and its share of the preview thumbnail). The client submits tasks
in reading order, at most one band of tiles across the image plus a look-ahead of two per
worker thread in flight, and writes each band of tiles to the output TIFF when all of it has
arrived: memory stays that of about one band whatever the image size, and the output is
byte-identical to the local ``apply_profiles``' (same values, same writer).

Fault tolerance is Dask's: a task whose worker dies is rerun on another worker (the
scheduler's ``allowed-failures``); a task that kills workers that often is reported as an
error. Progress on stderr counts the tiles written, the workers and the tasks the scheduler
reports running.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from distributed import Client, LocalCluster, WorkerPlugin, as_completed, get_worker

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm.chain import Chain, Link
from appear_cli.iccmax.cmm.formats import BLOCK_PIXELS, OUTPUT_ENCODINGS
from appear_cli.iccmax.cmm.zarr_output import check_store_path, is_zarr

#: Side of a task's tile in pixels (rounded up to whole tiles of a tiled input).
TASK_SIDE = 512
#: Largest band (one row of task tiles across the image, output samples) the client holds.
BAND_BYTES = 64 << 20
#: Tasks in flight per worker thread beyond one band.
LOOKAHEAD_PER_THREAD = 2
#: Seconds to reach a scheduler and to wait for its first worker.
CONNECT_TIMEOUT = 30
#: Largest N of ``local:N``.
MAX_LOCAL_WORKERS = 256
#: Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers' environment; an explicit
#: malloc tuning switches off glibc's dynamic mmap threshold, so every array above 128 kB
#: is mmap'ed and unmapped anew and the chain ran 3-4 times slower in a worker than here
#: (measured on one 512 x 512 MID -> MVIS tile). Our local clusters unset it (None).
LOCAL_WORKER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
#: Without a dashboard the scheduler still serves its health and metrics routes, by default
#: on port 8787 (a second cluster then warns on stderr): a free port on 127.0.0.1 instead.
LOCAL_SCHEDULER_KWARGS = {"dashboard_address": "127.0.0.1:0"}


def parse_scheduler(address: str) -> tuple[str, int | None]:
    """``--scheduler`` -> ("local", N) or (address, None).

    ``local`` starts as many worker processes as this process may use cores; ``local:N``
    starts N; anything else must be a scheduler address ``tcp://host:port`` (or another
    Dask protocol, ``tls://...``).

    Parameters
    ----------
    address : str
        The ``--scheduler`` value.

    Returns
    -------
    tuple of (str, int or None)
        ``("local", N)`` or ``(address, None)``.

    Raises
    ------
    AppearError
        ``local:N`` with N outside 1 to :data:`MAX_LOCAL_WORKERS`, or not an address.
    """
    text = str(address).strip()
    if text == "local" or text.startswith("local:"):
        n = text.partition(":")[2]
        if not n:
            return "local", len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
                else (os.cpu_count() or 1)
        try:
            count = int(n)
        except ValueError:
            count = 0
        if not 1 <= count <= MAX_LOCAL_WORKERS:
            raise AppearError(f"--scheduler {text}: local:N takes a number of worker processes "
                              f"from 1 to {MAX_LOCAL_WORKERS}")
        return "local", count
    scheme, sep, rest = text.partition("://")
    host, colon, port = rest.rpartition(":")
    if not sep or not scheme or not colon or not host or not port.isdigit():
        raise AppearError(f"--scheduler {text!r}: give a Dask scheduler address such as "
                          "tcp://10.0.0.5:8786, or local / local:N for a cluster on this machine")
    return text, None


@contextlib.contextmanager
def connect(address: str, quiet: bool = True, timeout: float = CONNECT_TIMEOUT):
    """A ``distributed.Client`` for ``--scheduler address`` (see :func:`parse_scheduler`).

    ``local[:N]``: a ``LocalCluster`` of N worker processes of one thread each, scheduler and
    workers listening on 127.0.0.1 only, no dashboard, closed on exit. An address: the
    scheduler there, reached and with a worker within ``timeout`` seconds.

    Parameters
    ----------
    address : str
        As :func:`parse_scheduler`.
    quiet : bool, optional
        Dask's log messages at level ERROR only (else WARNING).
    timeout : float, optional
        Seconds to reach the scheduler and to wait for its first worker.

    Yields
    ------
    distributed.Client
        The client, closed on exit (and a local cluster with it).

    Raises
    ------
    AppearError
        A bad address, a scheduler that cannot be reached, or one without a worker.
    """
    target, n = parse_scheduler(address)
    level = logging.ERROR if quiet else logging.WARNING
    if n is not None:
        import dask

        with dask.config.set(LOCAL_WORKER_CONFIG):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", scheduler_port=0, dashboard_address=None,
                                   silence_logs=level, scheduler_kwargs=LOCAL_SCHEDULER_KWARGS)
        try:
            with Client(cluster, timeout=timeout) as client:
                yield client
        finally:
            cluster.close()
        return
    logger = logging.getLogger("distributed")
    old_level = logger.level
    logger.setLevel(level)
    try:
        client = Client(target, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        logger.setLevel(old_level)
        raise AppearError(f"cannot reach the Dask scheduler at {target} ({exc})") from None
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise AppearError(f"the Dask scheduler at {target} has no worker "
                              f"(waited {timeout:g} s)") from None
        yield client
    finally:
        client.close()
        logger.setLevel(old_level)


def _sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass(frozen=True)
class ChainSpec:
    """What a worker needs to build a chain; pickles (a :class:`Chain` holds parsed XML and does not).

    Parameters
    ----------
    profiles : tuple of tuple
        Per profile ``(absolute path, SHA-256 of the file, env items, intent, pcc path or
        None, pcc SHA-256 or None)``.
    first_input : bool
        The first profile's direction (True: device -> PCS).
    """

    profiles: tuple
    first_input: bool

    @classmethod
    def from_links(cls, links: list[Link], first_input: bool) -> "ChainSpec":
        """The spec of a chain's links (their files hashed here, on the client).

        Parameters
        ----------
        links : list of Link
            The chain's links.
        first_input : bool
            As :class:`ChainSpec`.

        Returns
        -------
        ChainSpec
            The spec.
        """
        items = []
        for link in links:
            path = Path(str(getattr(link.profile, "path", link.profile))).resolve()
            pcc = None if link.pcc is None else \
                Path(str(getattr(link.pcc, "path", link.pcc))).resolve()
            items.append((str(path), _sha256(path), tuple(sorted(link.env.items())),
                          link.intent, None if pcc is None else str(pcc),
                          None if pcc is None else _sha256(pcc)))
        return cls(tuple(items), bool(first_input))

    @property
    def digest(self) -> str:
        """SHA-256 of the spec (hexadecimal): the plugin's name, the same for the same chain."""
        return hashlib.sha256(repr((self.profiles, self.first_input)).encode()).hexdigest()

    def build(self) -> Chain:
        """The chain, after checking that every profile file here has the client's bytes.

        Returns
        -------
        Chain
            The chain built on this worker.

        Raises
        ------
        AppearError
            A profile (or PCC) file whose SHA-256 differs from the client's.
        """
        links = []
        for path, digest, env, intent, pcc, pcc_digest in self.profiles:
            for p, d in ((path, digest), (pcc, pcc_digest)):
                if p is not None and _sha256(p) != d:
                    raise AppearError("this worker sees another file under the profile's "
                                      "path than the client (workers must share the paths)",
                                      where=p)
            links.append(Link(path, intent, dict(env), pcc))
        return Chain(links, first_input=self.first_input)


class ChainPlugin(WorkerPlugin):
    """Builds a :class:`ChainSpec`'s chain once per worker (``setup``).

    Tasks find it by name in ``get_worker().plugins``. Idempotent: registering the same chain
    again is a no-op.

    Parameters
    ----------
    spec : ChainSpec
        The chain to build.
    """

    idempotent = True

    def __init__(self, spec: ChainSpec):
        self.spec = spec
        self.name = f"appear-chain-{spec.digest[:20]}"
        self.chain = None

    def setup(self, worker):
        """Build the chain on ``worker`` (Dask calls this when the worker starts the plugin).

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused: the chain is kept on the plugin).
        """
        self.chain = self.spec.build()


def run_tile(plugin_name: str, input_path: str, input_size: int, window: tuple,
             out_dtype: str, step: int | None, store: str | None = None):
    """One task: the chain over the input's pixels ``window = (y0, y1, x0, x1)``.

    Returns ``(block, thumb)``: the tile in ``out_dtype`` (None when it was written into the
    Zarr array ``store`` here) and, with a preview step, the float result at the pixels
    whose row and column are multiples of ``step`` (else None). The chain runs on chunks of
    about BLOCK_PIXELS pixels, as the local path does.

    Parameters
    ----------
    plugin_name : str
        The :class:`ChainPlugin`'s name on the worker.
    input_path : str
        The input TIFF's absolute path.
    input_size : int
        Its size in bytes on the client (a worker seeing another file is refused).
    window : tuple of int
        ``(y0, y1, x0, x1)``, end exclusive.
    out_dtype : str
        The output sample type.
    step : int or None
        The preview's subsampling step, None without a preview.
    store : str, optional
        :attr:`~appear_cli.iccmax.cmm.zarr_output.ZarrStore.array_path` to write the tile
        into, None to return it.

    Returns
    -------
    block : ndarray, shape (y1 - y0, x1 - x0, n_out) or None
        The encoded tile.
    thumb : ndarray or None
        The preview samples of the tile.

    Raises
    ------
    AppearError
        The worker sees another input file than the client.
    RuntimeError
        The worker has no such chain plugin.
    """
    from appear_cli.io.tiff import from_unit_float, open_tiff, to_unit_float

    plugin = get_worker().plugins.get(plugin_name)
    if plugin is None or plugin.chain is None:
        raise RuntimeError(f"worker has no chain {plugin_name}")
    chain = plugin.chain
    y0, y1, x0, x1 = window
    if _file_size(input_path) != input_size:
        raise AppearError("this worker sees another file under the input's path than the "
                          "client (workers must share the paths)", where=input_path)
    with open_tiff(input_path) as reader:
        block = reader.window(y0, y1, x0, x1)
    h, w, c = block.shape
    out = np.empty((h, w, chain.n_out), dtype=out_dtype)
    thumbs = []
    chunk = max(1, BLOCK_PIXELS // w)
    cols = (np.arange(x0, x1) % step == 0) if step else None
    for c0 in range(0, h, chunk):
        part = block[c0:c0 + chunk]
        y = chain.run(to_unit_float(part).reshape(-1, c), "icEncodeFloat",
                      "icEncodeFloat").reshape(part.shape[0], w, chain.n_out)
        out[c0:c0 + part.shape[0]] = from_unit_float(y, out_dtype)
        if step:
            rows = (np.arange(y0 + c0, y0 + c0 + part.shape[0]) % step) == 0
            thumbs.append(y[rows][:, cols])
    thumb = np.concatenate(thumbs) if step else None
    if store is not None:
        from appear_cli.iccmax.cmm.zarr_output import write_block

        write_block(store, window, out)
        return None, thumb
    return out, thumb


def _file_size(path) -> int:
    """The input's size: each task compares it with the client's (same file everywhere)."""
    return os.stat(path).st_size


def task_tiles(reader, n_out: int, out_dtype: str, side: int | None = None) -> tuple[int, int]:
    """(rows, columns) of a task's tile, a band across the image under :data:`BAND_BYTES`.

    ``side`` (default :data:`TASK_SIDE`) rounded up to whole tiles of a tiled input; rows
    reduced (to whole input tiles, at least 16) so that one band across the image stays under
    :data:`BAND_BYTES`.

    Parameters
    ----------
    reader : TiffReader
        The open input.
    n_out : int
        Output channels.
    out_dtype : str
        The output sample type.
    side : int, optional
        ``--task-size``, pixels (at least 16).

    Returns
    -------
    tuple of (int, int)
        Rows and columns, at most the image's.

    Raises
    ------
    AppearError
        A side under 16.
    """
    side = int(side or TASK_SIDE)
    if side < 16:
        raise AppearError(f"--task-size {side}: a task tile is at least 16 pixels a side")
    th, tw = side, side
    if reader.tiled:
        ih, iw = reader.segment_rows, reader._tile_width
        th, tw = -(-th // ih) * ih, -(-tw // iw) * iw
    row_bytes = reader.width * n_out * np.dtype(out_dtype).itemsize
    cap = max(16, BAND_BYTES // max(row_bytes, 1))
    if th > cap:
        unit = reader.segment_rows if reader.tiled else 16
        th = max(unit, cap // unit * unit)
    return min(th, reader.height), min(tw, reader.width)


def _worker_threads(client) -> tuple[int, int]:
    """(workers, threads) the scheduler knows now."""
    nthreads = client.nthreads()
    return len(nthreads), sum(int(n) for n in nthreads.values())


class ClusterApply:
    """A chain on a Dask cluster, for one or many images (``--batch``).

    The chain is built here (to check it and to know its output) and registered once as a
    :class:`ChainPlugin`; :meth:`image` runs it over one TIFF.

    Parameters
    ----------
    client : distributed.Client
        The cluster's client (:func:`connect`).
    profiles, intent, direction, encoding
        As :func:`~appear_cli.iccmax.cmm.apply.apply_profiles`.

    Raises
    ------
    AppearError
        An unknown direction or encoding, a chain that cannot be built, or a worker that
        could not build it.
    """

    def __init__(self, client, profiles, intent=None, direction=None, encoding=None):
        from appear_cli.iccmax.cmm.apply import DIRECTIONS, as_links

        if direction not in DIRECTIONS:
            raise AppearError(f"unknown direction {direction!r} (forward or reverse)")
        if encoding is not None and encoding not in OUTPUT_ENCODINGS:
            raise AppearError(f"unknown output encoding {encoding!r}; one of "
                              + ", ".join(OUTPUT_ENCODINGS))
        self.client = client
        self.links = as_links(profiles, intent)
        first_input = True if direction is None else direction == "forward"
        self.chain = Chain(self.links, first_input=first_input)
        self.encoding = encoding
        self.plugin = ChainPlugin(ChainSpec.from_links(self.links, first_input))
        try:
            client.register_plugin(self.plugin, name=self.plugin.name)
        except AppearError:
            raise
        except Exception as exc:  # a worker could not build the chain
            raise AppearError(f"a Dask worker could not build the chain ({exc})") from None

    def image(self, input_path, output_path, quiet: bool = True, preview=None, tile=None,
              compress: bool = False, planar: bool = False, task_size: int | None = None) -> dict:
        """The chain over one TIFF on the cluster; the same output file as the local path.

        Or an OME-Zarr store written by the workers when ``output_path`` ends in ``.zarr``
        (:mod:`~appear_cli.iccmax.cmm.zarr_output`).

        Parameters
        ----------
        input_path : str or os.PathLike
            The input TIFF (the workers must see it under the same path).
        output_path : str or os.PathLike
            A TIFF, or a ``.zarr`` store.
        quiet, preview, tile, compress, planar
            As :func:`~appear_cli.iccmax.cmm.apply.apply_profiles` (``tile``, ``compress``
            and ``planar`` are refused for a Zarr store).
        task_size : int, optional
            As ``side`` of :func:`task_tiles`.

        Returns
        -------
        dict
            The summary of ``apply_profiles`` plus ``tasks``, ``task_tile``, ``workers``.

        Raises
        ------
        AppearError
            Names of the wrong kind, channels that do not fit the chain, a preview of an
            output that is not XYZ or Lab, TIFF layouts for a Zarr store, a task that killed
            its workers.
        """
        from appear_cli.iccmax.cmm.output import (tiff_layout, tiff_metadata, write_preview,
                                                  tiff_output_dtype)
        from appear_cli.io.tiff import TiffWriter, open_tiff
        from appear_cli.progress import Progress

        chain = self.chain
        check_names(input_path, output_path)
        inputs = tuple(str(getattr(l.profile, "path", l.profile)) for l in self.links) + \
            (str(input_path),)
        with open_tiff(input_path) as reader:
            if reader.channels != chain.n_in:
                raise AppearError(f"the image has {reader.channels} channels, the chain "
                                  f"takes {chain.n_in} ({chain.src_space.strip() or 'MCS'})",
                                  where=str(input_path))
            width, height = reader.width, reader.height
            out_dtype = tiff_output_dtype(chain, reader.dtype, self.encoding)
            th, tw = task_tiles(reader, chain.n_out, out_dtype, task_size)
        if preview is not None and chain.dst_space not in ("XYZ ", "Lab "):
            raise AppearError("a preview needs XYZ or Lab output, the chain gives "
                              f"{chain.dst_space!r}", where=str(preview))
        meta = tiff_metadata(self.links, chain, out_dtype)
        zarr_out = is_zarr(output_path)
        if zarr_out:
            given = [n for n, v in (("--tile", tile), ("--compress", compress),
                                    ("--planar", planar)) if v]
            if given:
                raise AppearError(f"{', '.join(given)}: TIFF layouts; a Zarr store is chunked "
                                  "by task tile (--task-size)", where=str(output_path))
        layout = tiff_layout(tile, compress, planar, output_path)
        step = max(1, -(-max(width, height) // 1024)) if preview is not None else None
        windows = [(y0, min(y0 + th, height), x0, min(x0 + tw, width))
                   for y0 in range(0, height, th) for x0 in range(0, width, tw)]
        across = -(-width // tw)
        path = str(Path(input_path).resolve())
        size = _file_size(path)
        n_workers, threads = _worker_threads(self.client)
        in_flight = across + LOOKAHEAD_PER_THREAD * max(1, threads)
        prefix = f"appear-tile-{uuid.uuid4().hex[:12]}"
        progress = Progress(f"apply on {n_workers} Dask workers: tiles", total=len(windows),
                            quiet=quiet)
        thumb_rows = []
        pending: dict = {}
        done: dict[int, tuple] = {}
        queue = as_completed()
        submitted = written = 0

        def submit():
            nonlocal submitted
            f = self.client.submit(run_tile, self.plugin.name, path, size, windows[submitted],
                                   out_dtype, step, store, key=f"{prefix}-{submitted}",
                                   pure=False)
            pending[f] = submitted
            queue.add(f)
            submitted += 1

        last_status = 0.0
        try:
            if zarr_out:
                from appear_cli.iccmax.cmm.zarr_output import ZarrStore

                sink = ZarrStore(output_path, chain.n_out, height, width, (th, tw), out_dtype,
                                 meta, inputs)
            else:
                sink = TiffWriter(output_path, width, height, chain.n_out, out_dtype,
                                  metadata=meta, inputs=inputs, **layout)
            with sink as writer:
                store = writer.array_path if zarr_out else None
                while submitted < min(in_flight, len(windows)):
                    submit()
                for future in queue:
                    index = pending.pop(future)
                    done[index] = _result(future, windows[index], input_path)
                    future.release()
                    while written < len(windows) and all(
                            i in done for i in range(written, min(written + across, len(windows)))):
                        band = [done.pop(i) for i in range(written, written + across)]
                        if not zarr_out:   # a store's tiles are written by the workers
                            writer.write(np.concatenate([b for b, _ in band], axis=1))
                        if step:
                            thumb_rows.append(np.concatenate([t for _, t in band], axis=1))
                        written += across
                    while submitted < len(windows) and submitted - written < in_flight:
                        submit()
                    now = time.perf_counter()
                    if not quiet and now - last_status >= progress.min_interval:
                        last_status = now
                        progress.label = _status_label(self.client, prefix)
                    progress.advance(1)
        except BaseException:
            if pending:
                self.client.cancel(list(pending))
            raise
        progress.close()
        summary = {"chain": [repr(x) for x in chain.xforms], "src": chain.src_space,
                   "dst": chain.dst_space, "pixels": width * height, "traced": 0,
                   "tasks": len(windows), "task_tile": [th, tw], "workers": n_workers}
        if preview is not None:
            summary["preview_clipped"] = write_preview(
                preview, np.concatenate(thumb_rows), chain, inputs + (str(output_path),))
        return summary


def check_names(input_path, output_path) -> None:
    """A TIFF in and a TIFF or Zarr store out (checked before a cluster is reached).

    Parameters
    ----------
    input_path, output_path : str or os.PathLike
        The names given.

    Raises
    ------
    AppearError
        An input that is not a TIFF, or an output that is neither a TIFF nor a ``.zarr`` store.
    """
    from appear_cli.iccmax.cmm.formats import is_tiff

    if not is_tiff(input_path):
        raise AppearError("--scheduler runs over TIFF images; colour data files run "
                          "locally", where=str(input_path))
    if not (is_tiff(output_path) or is_zarr(output_path)):
        raise AppearError("the output of a TIFF input is a TIFF (.tif) or, with --scheduler, "
                          "a Zarr store (.zarr)", where=str(output_path))


def _result(future, window, input_path):
    """A task's result; a worker death it caused too often becomes an AppearError."""
    from distributed import KilledWorker

    try:
        return future.result()
    except KilledWorker as exc:
        y0, y1, x0, x1 = window
        raise AppearError(f"the task of tile rows {y0}-{y1 - 1}, columns {x0}-{x1 - 1} was "
                          f"running on every worker that died ({exc})",
                          where=str(input_path)) from None


def _status_label(client, prefix: str) -> str:
    """The progress label from the scheduler's counts: workers and our tasks running."""
    try:
        processing = client.processing()
    except Exception:  # a status line is not worth failing the run
        return "apply on Dask: tiles"
    running = sum(1 for keys in processing.values() for k in keys if str(k).startswith(prefix))
    return f"apply on {len(processing)} Dask workers ({running} running): tiles"


def apply_distributed(profiles, input_path, output_path, scheduler: str,
                      intent: int | None = None, direction: str | None = None,
                      encoding: str | None = None, quiet: bool = True, preview=None,
                      tile: int | None = None, compress: bool = False, planar: bool = False,
                      task_size: int | None = None) -> dict:
    """:func:`~appear_cli.iccmax.cmm.apply.apply_profiles` over a TIFF, its tiles as Dask tasks.

    The output file is the same as the local path's. Outputs are checked before a cluster is
    reached.

    Parameters
    ----------
    profiles : list
        As :func:`~appear_cli.iccmax.cmm.apply.apply_profiles`.
    input_path, output_path
        As :meth:`ClusterApply.image`.
    scheduler : str
        ``tcp://host:port``, ``local`` or ``local:N`` (see :func:`connect`).
    intent, direction, encoding
        As :class:`ClusterApply`.
    quiet, preview, tile, compress, planar, task_size
        As :meth:`ClusterApply.image`.

    Returns
    -------
    dict
        As :meth:`ClusterApply.image`.

    Raises
    ------
    AppearError
        As :func:`check_names`, :func:`parse_scheduler`, :func:`connect` and
        :class:`ClusterApply`, or an output refused.
    """
    from appear_cli.fileio import check_output, require_file

    check_names(input_path, output_path)   # the cheap mistakes before a cluster starts
    require_file(input_path, "image")
    for out in (output_path, preview):
        if out is not None and is_zarr(out):
            check_store_path(out, (str(input_path),))
        elif out is not None:
            check_output(out, (str(input_path),))
    parse_scheduler(scheduler)
    with connect(scheduler, quiet) as client:
        run = ClusterApply(client, profiles, intent, direction, encoding)
        return run.image(input_path, output_path, quiet=quiet, preview=preview, tile=tile,
                         compress=compress, planar=planar, task_size=task_size)
