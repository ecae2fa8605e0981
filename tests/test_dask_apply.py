"""``apply`` on a real ``distributed.LocalCluster`` (2 worker processes, 1 thread each, on
127.0.0.1), compared pixel for pixel and byte for byte with the local ``apply_profiles``:
a tiled 3000 x 3000 MID -> MVIS chain (the golden Ward profiles, light 30 / view 10
degrees), a spectral chain (XYZ -> 36-band reflectance), a worker SIGKILLed mid-run, a batch,
and the errors. Every wait has a timeout (SIGALRM) so that nothing hangs."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import tifffile

pytest.importorskip("distributed")

from distributed import LocalCluster  # noqa: E402

from appear_cli.errors import AppearError  # noqa: E402
from appear_cli.iccmax.cmm import Link, apply_profiles  # noqa: E402
from appear_cli.iccmax.cmm import distributed  # noqa: E402
from appear_cli.iccmax.cmm.distributed import (ClusterApply, ChainPlugin, ChainSpec,  # noqa: E402
                                               connect, parse_scheduler, task_tiles)
from appear_cli.iccmax.cmm.batch import apply_batch  # noqa: E402
from appear_cli.io.tiff import open_tiff  # noqa: E402

GOLDEN = Path(__file__).resolve().parent.parent / "fixtures" / "golden"
MID = [(GOLDEN / "mid-ward.xml", {}), (GOLDEN / "mvis-ward.xml", {"tI": 30.0, "tR": 10.0})]
SPECTRAL = [(GOLDEN / "spectral-pi-d50.xml", {})]
SIDE = 3000


@pytest.fixture
def deadline():
    """Fail (instead of hanging) a test still running after the given seconds."""
    def handler(signum, frame):
        raise TimeoutError("test deadline passed")

    old = signal.signal(signal.SIGALRM, handler)

    def arm(seconds):
        signal.alarm(int(seconds))
    yield arm
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="module")
def client():
    """The library's ``local:2``: a LocalCluster of 2 worker processes, 1 thread each."""
    with connect("local:2", timeout=60) as c:
        c.wait_for_workers(2, timeout=60)
        assert isinstance(c.cluster, LocalCluster) and len(c.cluster.workers) == 2
        assert c.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(w.startswith("tcp://127.0.0.1:") for w in c.nthreads())
        assert set(c.nthreads().values()) == {1}
        assert c.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_")) == dict.fromkeys(c.nthreads())
        yield c
        cluster = c.cluster
    assert cluster.status.name == "closed"


def _mid_image(path, side=SIDE, tile=256):
    """A tiled 16-bit 5-channel MID image, values in [0.05, 0.95]: bands of smooth ramps
    alternating with bands of a 10 x 10-pixel random pattern (compresses well, still
    side^2 pixels of distinct work)."""
    rng = np.random.default_rng(15)
    t = np.linspace(0.05, 0.95, side, dtype=np.float32)
    coarse = rng.uniform(0.05, 0.95, size=(side // 10 + 1, side // 10 + 1, 5)).astype(np.float32)
    image = np.empty((side, side, 5), np.uint16)
    for y0 in range(0, side, 100):
        y1 = min(y0 + 100, side)
        if (y0 // 100) % 2:
            block = np.repeat(np.repeat(coarse[y0 // 10:-(-y1 // 10)], 10, 0), 10, 1)
            block = block[:y1 - y0, :side]
        else:
            yy, xx = t[y0:y1, None], t[None, :]
            block = np.stack(np.broadcast_arrays(xx, yy, (xx + yy) / 2, 1 - xx, xx * yy / 0.95),
                             axis=-1)
        image[y0:y1] = np.rint(block * 65535)
    tifffile.imwrite(path, image, photometric="minisblack", planarconfig="contig",
                     tile=(tile, tile), compression="zlib", compressionargs={"level": 1})
    return path


@pytest.fixture(scope="module")
def mid_case(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dask-mid")
    src = _mid_image(folder / "mid.tif")
    ref = folder / "local.tif"
    apply_profiles(MID, src, ref, quiet=True)
    return src, ref


def _same(out, ref):
    with open_tiff(out) as a, open_tiff(ref) as b:
        x, y = a.read(), b.read()
        assert np.isfinite(y).all() and np.array_equal(x, y)
    assert Path(out).read_bytes() == Path(ref).read_bytes()


def test_mid_to_mvis_3000_tiled_equals_local(client, mid_case, tmp_path, deadline):
    deadline(300)
    src, ref = mid_case
    run = ClusterApply(client, MID)
    out = tmp_path / "dask.tif"
    summary = run.image(src, out, quiet=True)
    assert summary["tasks"] == 36 and summary["task_tile"] == [512, 512]
    assert summary["workers"] == 2 and summary["pixels"] == SIDE * SIDE
    _same(out, ref)
    with open_tiff(out) as r:  # the chain really ran: XYZ, not a copy of the input
        assert (r.channels, r.dtype.name) == (3, "float32")
        y = r.window(0, 64, 0, 64)[..., 1]
        assert 0 < y.min() and y.max() < 5 and y.std() > 0


def test_spectral_chain_equals_local_tiles_not_aligned(client, tmp_path, deadline):
    deadline(240)
    rng = np.random.default_rng(2)
    xyz = (rng.random((417, 389, 3)) * [0.95, 1.0, 0.82]).astype(np.float32)
    src = tmp_path / "xyz.tif"
    tifffile.imwrite(src, xyz, photometric="rgb", rowsperstrip=37)
    ref, out = tmp_path / "local.tif", tmp_path / "dask.tif"
    apply_profiles(SPECTRAL, src, ref, direction="reverse", quiet=True, tile=64)
    run = ClusterApply(client, SPECTRAL, direction="reverse")
    summary = run.image(src, out, quiet=True, tile=64, task_size=100)
    assert summary["tasks"] == 20 and summary["dst"] == "nc0024"
    _same(out, ref)
    with open_tiff(out) as r:
        assert r.channels == 36 and r.tiled


def _kill_a_busy_worker(client, prefix, done, killed):
    """Wait until a worker runs one of our tasks, then SIGKILL that worker's process."""
    pids = client.run(os.getpid)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not done.is_set():
        busy = [w for w, keys in client.processing().items()
                if any(str(k).startswith(prefix) for k in keys)]
        if busy:
            time.sleep(0.3)  # let it get into the task
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(pids[busy[0]])
            return
        time.sleep(0.05)


def test_worker_killed_mid_run_gives_the_same_output(client, tmp_path, deadline):
    deadline(480)
    src, ref = _mid_image(tmp_path / "mid.tif", 800, tile=64), tmp_path / "local.tif"
    apply_profiles(MID, src, ref, quiet=True)
    before = client.run(os.getpid)
    run = ClusterApply(client, MID)
    done, killed = threading.Event(), []
    killer = threading.Thread(target=_kill_a_busy_worker,
                              args=(client, "appear-tile-", done, killed), daemon=True)
    killer.start()
    out = tmp_path / "dask.tif"
    try:
        summary = run.image(src, out, quiet=True, task_size=128)
    finally:
        done.set()
        killer.join(30)
    assert summary["tasks"] == 49   # task tiles of 128 (two 64-pixel input tiles)
    assert killed and killed[0] in before.values()
    _same(out, ref)
    client.wait_for_workers(2, timeout=240)  # the nanny restarted it (slow on a loaded machine)
    assert killed[0] not in client.run(os.getpid).values()


def test_batch_on_the_cluster_equals_local_batch(client, tmp_path, deadline):
    deadline(240)
    folder = tmp_path / "in"
    folder.mkdir()
    for i, side in enumerate((96, 130, 300)):
        _mid_image(folder / f"im{i}.tif", side, tile=32)
    lines = []
    local = apply_batch(MID, str(folder / "*.tif"), tmp_path / "local", quiet=True)
    with pytest.MonkeyPatch.context() as mp:  # the batch's own cluster is our fixture's
        mp.setattr(distributed, "connect", lambda address, quiet=True: _borrowed(client))
        remote = apply_batch(MID, str(folder / "*.tif"), tmp_path / "dask", scheduler="local",
                             quiet=True, echo=lines.append, task_size=64)
    assert [r["output"] for r in local] == [str(tmp_path / "local" / f"im{i}.tif") for i in range(3)]
    for i in range(3):
        _same(tmp_path / "dask" / f"im{i}.tif", tmp_path / "local" / f"im{i}.tif")
    assert [r["tasks"] for r in remote] == [4, 9, 25]
    assert len(lines) == 3 and lines[2].startswith(str(tmp_path / "dask" / "im2.tif") + ": 90000 pixels")


class _borrowed:
    def __init__(self, client):
        self.client = client

    def __enter__(self):
        return self.client

    def __exit__(self, *exc):
        return False


def test_errors_leave_nothing_behind(client, tmp_path, deadline):
    deadline(120)
    src = tmp_path / "rgb.tif"
    tifffile.imwrite(src, np.zeros((40, 40, 3), np.float32), photometric="rgb")
    run = ClusterApply(client, MID)
    with pytest.raises(AppearError, match="the image has 3 channels, the chain takes 5"):
        run.image(src, tmp_path / "out.tif")
    with pytest.raises(AppearError, match="colour data files run locally"):
        run.image(tmp_path / "x.csv", tmp_path / "out.csv")
    with pytest.raises(AppearError, match="a preview needs XYZ or Lab"):
        ClusterApply(client, SPECTRAL, direction="reverse").image(
            src, tmp_path / "out.tif", preview=tmp_path / "p.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rgb.tif"]


def test_a_task_error_on_a_worker_is_reported_and_the_output_not_written(client, tmp_path,
                                                                        deadline):
    """The client sees another input size than the workers (the file changed under them):
    each task checks it, and its AppearError comes back to the client."""
    deadline(120)
    src = tmp_path / "mid.tif"
    _mid_image(src, 200)
    run = ClusterApply(client, MID)
    real = distributed._file_size
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(distributed, "_file_size", lambda p: real(p) + 1)
        with pytest.raises(AppearError, match="another file under the input's path"):
            run.image(src, tmp_path / "out.tif", quiet=True, task_size=64)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mid.tif"]


def test_a_worker_seeing_another_profile_is_refused(client, tmp_path, deadline):
    deadline(120)
    prof = tmp_path / "mvis.xml"
    prof.write_bytes((GOLDEN / "mvis-ward.xml").read_bytes())
    spec = ChainSpec.from_links([Link(GOLDEN / "mid-ward.xml"), Link(prof)], True)
    prof.write_bytes(prof.read_bytes().replace(b"<", b" <", 1))  # same profile, other bytes
    with pytest.raises(AppearError, match="another file under the profile's path"):
        spec.build()
    plugin = ChainPlugin(spec)
    try:
        with pytest.raises(Exception, match="another file under the profile's path"):
            client.register_plugin(plugin)
    finally:
        client.unregister_worker_plugin(plugin.name)


def test_parse_scheduler_and_task_tiles(tmp_path):
    assert parse_scheduler("local:3") == ("local", 3)
    assert parse_scheduler("tcp://127.0.0.1:8786") == ("tcp://127.0.0.1:8786", None)
    assert parse_scheduler("local")[1] >= 1
    for bad in ("local:0", "local:x", "127.0.0.1:8786", "tcp://host", "tcp://:8786", "foo"):
        with pytest.raises(AppearError):
            parse_scheduler(bad)
    src = tmp_path / "t.tif"
    tifffile.imwrite(src, np.zeros((1000, 700, 5), np.uint16), photometric="minisblack",
                     planarconfig="contig", tile=(192, 96))
    with open_tiff(src) as r:
        assert task_tiles(r, 3, "float32") == (576, 576)      # whole input tiles
        assert task_tiles(r, 3, "float32", 100) == (192, 192)
    wide = tmp_path / "w.tif"
    tifffile.imwrite(wide, np.zeros((600, 60000), np.uint8), rowsperstrip=600)
    with open_tiff(wide) as r:
        th, tw = task_tiles(r, 3, "float32")   # one band across stays under 64 MB
        assert (th, tw) == (80, 512) and th * 60000 * 3 * 4 <= 64 << 20 < (th + 16) * 60000 * 12
        assert task_tiles(r, 36, "float32") == (16, 512)   # at least 16 rows
    with pytest.raises(AppearError):
        connect("tcp://nowhere").__enter__()


def test_zarr_store_written_by_the_workers(client, tmp_path, deadline):
    """``OUT.zarr``: an OME-Zarr store (NGFF 0.5, c/y/x, one chunk per task tile) whose array
    equals the local TIFF's pixels; a second run replaces it; a failing run leaves nothing."""
    zarr = pytest.importorskip("zarr")
    deadline(240)
    src = _mid_image(tmp_path / "mid.tif", 700, tile=64)
    ref = tmp_path / "local.tif"
    apply_profiles(MID, src, ref, quiet=True, encoding="16")
    run = ClusterApply(client, MID, encoding="16")
    out = tmp_path / "out.zarr"
    for _ in range(2):
        summary = run.image(src, out, quiet=True, task_size=192)
        assert summary["tasks"] == 16 and summary["task_tile"] == [192, 192]
    group = zarr.open_group(str(out), mode="r")
    ome = group.attrs["ome"]
    assert ome["version"] == "0.5"
    assert [a["name"] for a in ome["multiscales"][0]["axes"]] == ["c", "y", "x"]
    assert ome["multiscales"][0]["datasets"][0]["path"] == "0"
    with open_tiff(ref) as r:
        assert group.attrs["appear"] == r.metadata
        local = r.read()
    array = group["0"]
    assert array.shape == (3, 700, 700) and array.chunks == (3, 192, 192)
    assert array.dtype == np.uint16
    assert np.array_equal(np.moveaxis(array[:], 0, -1), local)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["local.tif", "mid.tif", "out.zarr"]
    real = distributed._file_size
    with pytest.MonkeyPatch.context() as mp:   # every task fails: the old store stays as it was
        mp.setattr(distributed, "_file_size", lambda p: real(p) + 1)
        with pytest.raises(AppearError, match="another file under the input's path"):
            run.image(src, tmp_path / "new.zarr", quiet=True, task_size=192)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["local.tif", "mid.tif", "out.zarr"]
    (tmp_path / "plain.zarr").write_text("not a store")
    with pytest.raises(AppearError, match="is not a Zarr store"):
        run.image(src, tmp_path / "plain.zarr", quiet=True)
    with pytest.raises(AppearError, match="TIFF layouts"):
        run.image(src, tmp_path / "t.zarr", tile=64)
