"""Zarr stores (``apply ... OUT.zarr``): a folder cannot be O_TMPFILE, so a SIGKILLed run
leaves its temporary store; its lock file's flock is then free, and the next run writing
beside it removes it, never one a live run holds (issue #13, class 6)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

zarr = pytest.importorskip("zarr")

from appear_cli.iccmax.cmm import zarr_output as zo  # noqa: E402

# a writer that opens a store, writes one block, says so and waits (for its SIGKILL)
HOLDER = textwrap.dedent("""
    import sys
    import numpy as np
    from appear_cli.iccmax.cmm.zarr_output import ZarrStore, write_block
    with ZarrStore(sys.argv[1], 3, 64, 64, (32, 32), "float32", {"test": 1}) as store:
        write_block(store.array_path, (0, 32, 0, 32), np.ones((32, 32, 3), np.float32))
        print(store.tmp, flush=True)
        sys.stdin.read()          # until killed (or stdin closes)
""")


def _holder(target):
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(target)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()      # the store's temporary folder, now written
    assert line, "the writer did not start"
    return proc, line


def _write(target, value=2.0):
    with zo.ZarrStore(target, 3, 64, 64, (32, 32), "float32", {"test": 2}) as store:
        zo.write_block(store.array_path, (0, 64, 0, 64), np.full((64, 64, 3), value, np.float32))


def _temporaries(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_sigkilled_store_is_removed_by_the_next_run(tmp_path):
    proc, tmp = _holder(tmp_path / "a.zarr")
    assert os.path.isdir(tmp) and os.path.isfile(os.path.join(tmp, zo.LOCK_NAME))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert _temporaries(tmp_path) == [os.path.basename(tmp)]      # SIGKILL left it
    _write(tmp_path / "b.zarr")                                    # another store beside it
    assert _temporaries(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.zarr"]
    arr = zarr.open_array(str(tmp_path / "b.zarr" / "0"), mode="r")
    assert float(arr[0, 0, 0]) == 2.0
    assert not (tmp_path / "b.zarr" / zo.LOCK_NAME).exists()       # a finished store has no lock


def test_a_live_runs_temporary_is_never_removed(tmp_path):
    proc, tmp = _holder(tmp_path / "a.zarr")
    try:
        _write(tmp_path / "b.zarr")
        assert zo.remove_stale_stores(tmp_path) == []
        assert os.path.isdir(tmp) and os.path.isfile(os.path.join(tmp, "zarr.json"))
    finally:
        proc.stdin.close()            # the holder finishes and renames its store into place
        assert proc.wait() == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr", "b.zarr"]


def test_store_moved_aside_is_put_back_when_the_new_one_never_arrived(tmp_path):
    _write(tmp_path / "a.zarr", 5.0)
    tag = "0123456789ab"
    # the state of a run killed between moving the old store aside and renaming its own
    os.rename(tmp_path / "a.zarr", tmp_path / f".a.zarr.{tag}.old")
    (tmp_path / f".a.zarr.{tag}.tmp").mkdir()
    (tmp_path / f".a.zarr.{tag}.tmp" / zo.LOCK_NAME).write_text("")
    done = zo.remove_stale_stores(tmp_path)
    assert sorted(done) == [f".a.zarr.{tag}.old", f".a.zarr.{tag}.tmp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr"]
    assert float(zarr.open_array(str(tmp_path / "a.zarr" / "0"), mode="r")[0, 0, 0]) == 5.0
    # killed after the rename: the new store is there, the old one goes
    os.makedirs(tmp_path / f".a.zarr.{tag}.old")
    assert zo.remove_stale_stores(tmp_path) == [f".a.zarr.{tag}.old"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zarr"]


def test_unlocked_temporary_removed_only_when_old(tmp_path):
    young = tmp_path / ".x.zarr.aaaaaaaaaaaa.tmp"
    old = tmp_path / ".y.zarr.bbbbbbbbbbbb.tmp"
    other = tmp_path / ".notes.txt.cccccccccccc.tmp"        # not a store: never touched
    for p in (young, old, other):
        p.mkdir()
    past = os.stat(old).st_mtime - 2 * zo.STALE_UNLOCKED_S
    os.utime(old, (past, past))
    assert zo.remove_stale_stores(tmp_path) == [old.name]
    assert young.is_dir() and other.is_dir() and not old.exists()
