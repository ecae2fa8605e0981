"""``appear apply --scheduler`` / ``--batch`` from the command line: a ``local:2`` cluster, a
``dask scheduler`` + ``dask worker`` pair started as separate processes on 127.0.0.1 (a free
port, terminated afterwards), the local batch, the local path not importing Dask, and the
option errors (exit 2, nothing written). Outputs are compared byte for byte with the local
``appear apply``'s."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tifffile
from click.testing import CliRunner

from appear_cli.cli import main

GOLDEN = Path(__file__).resolve().parent.parent / "fixtures" / "golden"
CHAIN = [str(GOLDEN / "mid-ward.xml"), "-e", "tI=30", "-e", "tR=10", str(GOLDEN / "mvis-ward.xml")]
TIMEOUT = 240


def _image(path, side=240, seed=0):
    rng = np.random.default_rng(seed)
    tifffile.imwrite(path, rng.uniform(0.05, 0.95, (side, side + 7, 5)).astype(np.float32),
                     photometric="minisblack", planarconfig="contig", tile=(48, 48))
    return path


def _appear(*args, timeout=TIMEOUT):
    return subprocess.run([sys.executable, "-m", "appear_cli", "apply", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _cli(*args):
    return CliRunner().invoke(main, ["apply", *map(str, args)])


def test_local_cluster_from_the_command_line(tmp_path):
    src = _image(tmp_path / "in.tif")
    local = _appear(*CHAIN, src, tmp_path / "local.tif", "--preview", tmp_path / "local.png")
    assert local.returncode == 0, local.stderr
    dist = _appear(*CHAIN, src, tmp_path / "dask.tif", "--scheduler", "local:2",
                   "--task-size", "96", "--preview", tmp_path / "dask.png")
    assert dist.returncode == 0, dist.stderr
    assert (tmp_path / "dask.tif").read_bytes() == (tmp_path / "local.tif").read_bytes()
    assert (tmp_path / "dask.png").read_bytes() == (tmp_path / "local.png").read_bytes()
    assert "apply on 2 Dask workers" in dist.stderr and "tiles: 9/9 (100%)" in dist.stderr
    assert f"{tmp_path / 'dask.tif'}: 59280 pixels, nc0005 -> XYZ" in dist.stderr


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)   # dask's processes shut down cleanly on SIGINT
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def test_dask_scheduler_and_worker_processes(tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    log = open(tmp_path / "dask.log", "w")
    scheduler = subprocess.Popen(dask + ["scheduler", "--host", "127.0.0.1", "--port", str(port),
                                         "--no-dashboard"], stdout=log, stderr=log)
    worker = None
    try:
        (tmp_path / "dask-config").mkdir()   # as docs/cmm.md advises for your own workers
        (tmp_path / "dask-config" / "appear.yaml").write_text(
            "distributed:\n  nanny:\n    pre-spawn-environ:\n      MALLOC_TRIM_THRESHOLD_: null\n")
        env = dict(os.environ, DASK_CONFIG=str(tmp_path / "dask-config"))
        env.pop("MALLOC_TRIM_THRESHOLD_", None)
        worker = subprocess.Popen(dask + ["worker", address, "--host", "127.0.0.1",
                                          "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                  stdout=log, stderr=log, env=env)
        src = _image(tmp_path / "in.tif", 200, seed=1)
        local = _cli(*CHAIN, src, tmp_path / "local.tif", "--quiet")
        assert local.exit_code == 0, local.output
        dist = _appear(*CHAIN, src, tmp_path / "dask.tif", "--scheduler", address,
                       "--task-size", "64")
        assert dist.returncode == 0, dist.stderr + (tmp_path / "dask.log").read_text()
        assert (tmp_path / "dask.tif").read_bytes() == (tmp_path / "local.tif").read_bytes()
        assert "apply on 1 Dask workers" in dist.stderr
        from distributed import Client

        with Client(address, timeout=30) as client:   # the worker runs without Dask's malloc tuning
            assert list(client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_")).values()) == [None]
        # the batch over the same cluster: one line per image, the same files
        (tmp_path / "in2.tif").write_bytes(src.read_bytes())
        batch = _appear(*CHAIN, "--batch", tmp_path / "in*.tif", "--out-dir", tmp_path / "out",
                        "--scheduler", address, "--quiet")
        assert batch.returncode == 0 and batch.stderr == "", batch.stderr   # --quiet
        lines = batch.stdout.splitlines()
        assert [l.split(":")[0] for l in lines[:2]] == [str(tmp_path / "out" / n)
                                                         for n in ("in.tif", "in2.tif")]
        assert lines[2].startswith("2 images, 82800 pixels")
        for n in ("in.tif", "in2.tif"):
            assert (tmp_path / "out" / n).read_bytes() == (tmp_path / "local.tif").read_bytes()
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)
        log.close()
    assert scheduler.returncode is not None and worker.returncode is not None


def test_unreachable_scheduler_is_an_error(tmp_path):
    from appear_cli.errors import AppearError
    from appear_cli.iccmax.cmm.distributed import connect

    port = _free_port()   # nobody listens there
    t0 = time.monotonic()
    with pytest.raises(AppearError, match=f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}"):
        with connect(f"tcp://127.0.0.1:{port}", timeout=2):
            pass
    assert time.monotonic() - t0 < 60


def test_local_batch_does_not_import_dask(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for i in range(3):
        _image(folder / f"b{i}.tif", 50 + 10 * i, seed=i)
    code = ("import sys; from click.testing import CliRunner; from appear_cli.cli import main; "
            f"r = CliRunner().invoke(main, ['apply', *{CHAIN!r}, '--batch', {str(folder / '*.tif')!r}, "
            f"'--out-dir', {str(tmp_path / 'out')!r}, '--quiet']); print(r.output, end=''); "
            "assert r.exit_code == 0, r.output; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=TIMEOUT)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[-1] == "[]"
    assert lines[-2].startswith("3 images, 12260 pixels")
    for i in range(3):
        one = _cli(*CHAIN, folder / f"b{i}.tif", tmp_path / f"one{i}.tif", "--quiet")
        assert one.exit_code == 0, one.output
        assert (tmp_path / "out" / f"b{i}.tif").read_bytes() == (tmp_path / f"one{i}.tif").read_bytes()
        assert lines[i].startswith(f"{tmp_path / 'out' / f'b{i}.tif'}: {(50 + 10 * i) * (57 + 10 * i)} pixels, nc0005 -> XYZ")


@pytest.mark.parametrize("args, message", [
    (["--batch", "x/*.tif"], "--batch PATTERN and --out-dir DIR go together"),
    (["--out-dir", "o"], "--batch PATTERN and --out-dir DIR go together"),
    (["in.tif", "o.tif", "--task-size", "64"], "--task-size sets the tiles of --scheduler tasks"),
    (["in.tif", "o.tif", "--scheduler", "local", "--trace", "3"], "--trace is not available with --scheduler"),
    (["--batch", "in.tif", "--out-dir", "o", "--preview", "p.png"], "--preview is not available with --batch"),
    (["in.tif", "o.tif", "--scheduler", "local:0"], "local:N takes a number of worker processes"),
    (["in.tif", "o.tif", "--scheduler", "10.0.0.1:8786"], "give a Dask scheduler address"),
    (["in.tif", "o.csv", "--scheduler", "local"], "the output of a TIFF input is a TIFF"),
    (["in.csv", "o.csv", "--scheduler", "local"], "colour data files run locally"),
    (["in.tif", "nofolder/o.tif", "--scheduler", "local"], "nofolder"),
    (["--batch", "none*.tif", "--out-dir", "o"], "matches no file"),
    (["--batch", "*.tif", "--out-dir", "."], "would overwrite an input"),
    (["--batch", "*", "--out-dir", "o"], "--batch runs over TIFF images"),
    (["in.tif", "o.zarr"], "a Zarr store is written by Dask workers: add --scheduler"),
    (["in.tif", "nofolder/o.zarr", "--scheduler", "local"], "the output's folder does not exist"),
])
def test_option_errors_exit_2_and_write_nothing(tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    _image(tmp_path / "in.tif", 20)
    (tmp_path / "in.csv").write_text("a,b,c,d,e\n0,0,0,0,0\n")
    before = sorted(os.listdir(tmp_path))
    r = _cli(*CHAIN, *args)
    assert r.exit_code == 2, r.output
    assert message in r.output and "Traceback" not in r.output
    assert sorted(os.listdir(tmp_path)) == before
    assert "distributed" not in r.output.lower() or "dask" in message.lower()
