"""Benchmark of ``appear apply --scheduler``: 1 and 2 local Dask workers against the local path.

The chain is the golden Ward MID -> MVIS pair (``fixtures/golden/mid-ward.xml``,
``mvis-ward.xml``, light 30 / view 10 degrees) over a tiled 5-channel float32 image
(default 1500 x 1500, ``--full``: 3000 x 3000). Two ``distributed.LocalCluster``s run side by
side on 127.0.0.1 (1 worker process of 1 thread, and 2 of 1 thread each); the local path is
``apply_profiles`` (its own threads where the build has them). The three runs are
interleaved, ``--repeat`` times, and the best time of each is kept; cluster start-up is timed
apart (it is paid once per command or batch).

Also measured on the 2-worker cluster: the scheduling overhead per task (``client.map`` of a
no-op over 2000 keys, wall time / task) and the client's serial cost per task of the
apply loop (a task returning a 512 x 512 x 3 float32 block the client receives and releases:
what the client does per tile besides writing). From those and the per-tile compute time
(the 1-worker run / tasks) the modelled throughput for N workers is

    Mpx/s(N) = pixels / max(tasks * compute / N, tasks * (receive + write))

(receive: the client's cost per returned block; write: writing the output TIFF, per tile,
timed alone)

printed for N = 1, 2, 4, 8, 16, 32. ``uptime``'s load is printed before and after: the machine
is shared, so only ratios measured in this run mean anything.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

GOLDEN = ROOT / "fixtures" / "golden"
CHAIN = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", {"tI": 30.0, "tR": 10.0})]


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def _noop(i):
    return i


def _block(i):
    return np.full((512, 512, 3), float(i), np.float32)


def make_image(path, side):
    import tifffile

    rng = np.random.default_rng(0)
    tifffile.imwrite(path, rng.uniform(0.05, 0.95, (side, side, 5)).astype(np.float32),
                     photometric="minisblack", planarconfig="contig", tile=(256, 256))


def per_task_costs(client, n=2000):
    """(scheduling overhead per no-op task, client cost per received 3 MB block), seconds."""
    from distributed import as_completed, wait

    t0 = time.perf_counter()
    futures = client.map(_noop, range(n), pure=False)
    wait(futures)
    overhead = (time.perf_counter() - t0) / n
    del futures
    m = 60
    t0 = time.perf_counter()
    futures = client.map(_block, range(m), pure=False)
    for f in as_completed(futures):
        f.result()
        f.release()
    per_block = (time.perf_counter() - t0) / m
    return overhead, per_block


def write_cost(path, side, tasks) -> float:
    """Seconds per tile for the client to write the side x side XYZ float32 output."""
    from appear_cli.io.tiff import TiffWriter

    band = np.zeros((512, side, 3), np.float32)
    t0 = time.perf_counter()
    with TiffWriter(path, side, side, 3, np.float32) as w:
        for y0 in range(0, side, 512):
            w.write(band[:min(512, side - y0)])
    return (time.perf_counter() - t0) / tasks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true", help="3000 x 3000 instead of 1500 x 1500")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repetitions (best kept)")
    args = ap.parse_args()
    import dask
    from distributed import Client, LocalCluster

    from appear_cli.iccmax.cmm import apply_profiles
    from appear_cli.iccmax.cmm.distributed import (LOCAL_SCHEDULER_KWARGS, LOCAL_WORKER_CONFIG,
                                                   ClusterApply)

    side = 3000 if args.full else 1500
    print(f"{side} x {side} MID -> MVIS (Ward, 5 channels float32, 256-pixel tiles); {load()}")
    with tempfile.TemporaryDirectory(prefix="bench-dask-") as tmp:
        src = Path(tmp) / "in.tif"
        make_image(src, side)
        starts, clusters = {}, {}
        try:
            for n in (1, 2):
                t0 = time.perf_counter()
                with dask.config.set(LOCAL_WORKER_CONFIG):   # as `--scheduler local:N`
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           host="127.0.0.1", scheduler_port=0,
                                           dashboard_address=None,
                                           scheduler_kwargs=LOCAL_SCHEDULER_KWARGS)
                client = Client(cluster)
                client.wait_for_workers(n)
                starts[n] = time.perf_counter() - t0
                clusters[n] = (cluster, client, ClusterApply(client, CHAIN))
            best = {"local": np.inf, 1: np.inf, 2: np.inf}
            tasks = None
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                apply_profiles(CHAIN, src, Path(tmp) / "local.tif", quiet=True)
                best["local"] = min(best["local"], time.perf_counter() - t0)
                for n in (1, 2):
                    t0 = time.perf_counter()
                    s = clusters[n][2].image(src, Path(tmp) / f"dask{n}.tif", quiet=True)
                    best[n] = min(best[n], time.perf_counter() - t0)
                    tasks = s["tasks"]
            same = all((Path(tmp) / f"dask{n}.tif").read_bytes() ==
                       (Path(tmp) / "local.tif").read_bytes() for n in (1, 2))
            overhead, per_block = per_task_costs(clusters[2][1])
            write = write_cost(Path(tmp) / "w.tif", side, tasks)
        finally:
            for cluster, client, _ in clusters.values():
                client.close()
                cluster.close()
        mpx = side * side / 1e6
        print(f"{'run':<28} {'seconds':>8} {'Mpx/s':>7} {'vs local':>9}")
        print(f"{'local (apply_profiles)':<28} {best['local']:8.2f} {mpx / best['local']:7.2f} {1.0:9.2f}")
        for n in (1, 2):
            print(f"{f'dask, {n} worker(s) x 1 thread':<28} {best[n]:8.2f} {mpx / best[n]:7.2f} "
                  f"{best['local'] / best[n]:9.2f}")
        print(f"2 workers / 1 worker speed-up: {best[1] / best[2]:.2f}; outputs byte-identical to "
              f"local: {same}")
        print(f"cluster start (once per command): 1 worker {starts[1]:.1f} s, 2 workers "
              f"{starts[2]:.1f} s")
        compute = best[1] / tasks
        print(f"{tasks} tasks of 512 x 512; per task: compute {1e3 * compute:.1f} ms (1-worker run), "
              f"scheduling overhead {1e3 * overhead:.2f} ms (no-op), client receive of a 3 MB "
              f"block {1e3 * per_block:.2f} ms, client write of a tile {1e3 * write:.2f} ms")
        client_cost = per_block + write
        print("modelled Mpx/s for N workers (compute / N, bounded by the client's per-task cost):")
        print("  " + ", ".join(f"N={n}: {mpx / max(tasks * compute / n, tasks * client_cost):.2f}"
                               for n in (1, 2, 4, 8, 16, 32)))
        print(f"  saturation near N = {compute / client_cost:.0f} workers; {load()}")


if __name__ == "__main__":
    main()
