"""``appear apply ... OUT.zarr --scheduler ...``: the output as an OME-Zarr store written by
the Dask workers themselves, for images too large for one TIFF or for the client to assemble.

Layout (OME-NGFF 0.5 on Zarr v3): the store's group ``zarr.json`` holds the attributes
``{"ome": {"version": "0.5", "multiscales": [...]}, "appear": <the TIFF's JSON description>}``;
one array ``0`` of shape ``(channels, height, width)`` (axes ``c``, ``y``, ``x``), the output
encoding's dtype, one chunk per task tile (``(channels, rows, columns)``, zstd level 3), so no
two tasks write the same chunk and a rerun task rewrites its chunk whole. A single scale level
(no pyramid).

The store is written under a hidden temporary name beside the target and renamed into place
when every task succeeded (an existing store of that name is replaced then, anything else
there is refused); a failed run removes it. The workers must see the output folder under the
same path (a shared file system).

A folder cannot be created unnamed (``O_TMPFILE`` makes files only), so a run killed by
SIGKILL leaves its ``.NAME.zarr.xxxxxxxxxxxx.tmp`` folder. Each such folder holds a lock file
(:data:`LOCK_NAME`) on which the writing run holds an ``fcntl.flock`` for its whole life; the
kernel releases it when the process dies, however it dies. Every later run writing a store
into the same folder first removes the temporaries whose lock is free
(:func:`remove_stale_stores`), never one whose lock a live run holds; an old store moved aside
while being replaced (``.old``) is put back when the new one never arrived, else removed.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import time
import uuid
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: Output names written as a Zarr store.
ZARR_SUFFIX = ".zarr"
#: zstd level of the chunks.
ZSTD_LEVEL = 3
#: The lock file inside a store being written (flock held by the writing run).
LOCK_NAME = ".appear-writing.lock"
#: A temporary store folder without a lock file (made by a version before the locks, or a
#: run killed in the microseconds between making the folder and its lock) is removed when
#: older than this (seconds).
STALE_UNLOCKED_S = 3600

_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.(?P<tag>[0-9a-f]{12})\.(?P<kind>tmp|old)$")


def is_zarr(path) -> bool:
    """Whether an output name is written as a Zarr store (it ends in :data:`ZARR_SUFFIX`).

    Parameters
    ----------
    path : str or os.PathLike
        The output name (a trailing ``/`` ignored, case-insensitive).

    Returns
    -------
    bool
        True for ``OUT.zarr``.
    """
    return str(path).lower().rstrip("/").endswith(ZARR_SUFFIX)


def check_store_path(path, inputs=()) -> Path:
    """The store's target, checked before anything is written.

    Its folder exists, it is no input, and what is there already (if anything) is a Zarr
    store (replaced on success).

    Parameters
    ----------
    path : str or os.PathLike
        The store's name.
    inputs : tuple, optional
        The run's input paths.

    Returns
    -------
    Path
        The target, without a trailing ``/``.

    Raises
    ------
    AppearError
        A missing folder, an input, or something there that is not a Zarr store.
    """
    target = Path(str(path).rstrip("/"))
    if not target.parent.is_dir():
        raise AppearError("the output's folder does not exist", where=str(target))
    if any(target.resolve() == Path(p).resolve() for p in inputs):
        raise AppearError("the output would overwrite an input", where=str(target))
    if target.exists() and not (target.is_dir() and (target / "zarr.json").is_file()):
        raise AppearError("exists and is not a Zarr store; it is not replaced",
                          where=str(target))
    return target


def ome_attributes(name: str, metadata: dict) -> dict:
    """The group's attributes: OME-NGFF 0.5 multiscales (c, y, x; one level) and ours.

    Parameters
    ----------
    name : str
        The multiscale's name (the store's file name).
    metadata : dict
        The TIFF's JSON description (:func:`~appear_cli.iccmax.cmm.output.tiff_metadata`),
        kept under ``"appear"``.

    Returns
    -------
    dict
        ``{"ome": {...}, "appear": metadata}``.
    """
    axes = [{"name": "c", "type": "channel"}, {"name": "y", "type": "space"},
            {"name": "x", "type": "space"}]
    return {"ome": {"version": "0.5", "multiscales": [{
        "name": name, "axes": axes,
        "datasets": [{"path": "0", "coordinateTransformations": [
            {"type": "scale", "scale": [1.0, 1.0, 1.0]}]}]}]},
        "appear": metadata}


def _try_lock(path: Path):
    """An fd of ``path`` holding an exclusive flock, or None when a live run holds it (or it
    is gone)."""
    import fcntl

    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def _take_lock(folder: Path) -> int:
    """Create ``folder/LOCK_NAME`` and hold an exclusive flock on it (returns the fd). A
    cleaner that removed the folder between its creation and the lock is noticed (the lock
    file is no longer the one opened) and reported as an OSError."""
    import fcntl

    lock = folder / LOCK_NAME
    fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)        # waits for a cleaner holding it (then it is gone)
        if os.stat(lock).st_ino != os.fstat(fd).st_ino:
            raise FileNotFoundError(errno.ENOENT, "the temporary store was removed", str(lock))
    except BaseException:
        os.close(fd)
        raise
    return fd


def remove_stale_stores(folder: Path) -> list[str]:
    """Remove the temporary stores (``.NAME.xxxxxxxxxxxx.tmp``) in ``folder`` left by killed runs.

    Those whose lock file's flock is free (a live run holds its own), and those without a
    lock file older than :data:`STALE_UNLOCKED_S`. An old store moved aside for replacement
    (``.NAME.xxxxxxxxxxxx.old``) whose run is dead is put back under ``NAME`` when no store
    of that name exists (the new one never arrived), else removed.

    Parameters
    ----------
    folder : Path
        The output folder.

    Returns
    -------
    list of str
        The names removed or restored, in sorted order (temporaries first).
    """
    done = []
    try:
        entries = sorted(os.listdir(folder))
    except OSError:
        return done
    now = time.time()
    for kind in ("tmp", "old"):               # temporaries first: an .old's run is then known dead
        for entry in entries:
            m = _TEMP_RE.match(entry)
            if not m or m.group("kind") != kind or not m.group("name").lower().endswith(ZARR_SUFFIX):
                continue
            path = folder / entry
            if path.is_symlink() or not path.is_dir():
                continue
            tag, name = m.group("tag"), m.group("name")
            if kind == "tmp":
                locks = [path / LOCK_NAME]
            else:   # the run's lock is in its .tmp, or in the target once renamed
                locks = [folder / f".{name}.{tag}.tmp" / LOCK_NAME, folder / name / LOCK_NAME]
            live = [lk for lk in locks if lk.exists()]
            fds = []
            try:
                for lk in live:
                    fd = _try_lock(lk)
                    if fd is None:
                        break
                    fds.append(fd)
                else:
                    if not live and kind == "tmp":   # (an .old's run holds a lock while it lives)
                        with contextlib.suppress(OSError):
                            if now - path.stat().st_mtime <= STALE_UNLOCKED_S:
                                continue
                    if kind == "old" and not (folder / name).exists():
                        with contextlib.suppress(OSError):
                            path.rename(folder / name)
                            done.append(entry)
                        continue
                    shutil.rmtree(path, ignore_errors=True)
                    done.append(entry)
            finally:
                for fd in fds:
                    os.close(fd)
    return done


class ZarrStore:
    """A store being written (a context manager, like ``TiffWriter``).

    ``array_path`` is the array the tasks write into (:func:`write_block`). Entering it first
    removes the stale temporaries of killed runs beside it (:func:`remove_stale_stores`).

    Parameters
    ----------
    path : str or os.PathLike
        The store's name (checked by :func:`check_store_path`).
    channels, height, width : int
        The array's shape ``(channels, height, width)``.
    chunk : tuple of int
        ``(rows, columns)`` of a task tile: one chunk per tile.
    dtype : numpy dtype or str
        The output encoding's sample type.
    metadata : dict
        As :func:`ome_attributes`.
    inputs : tuple, optional
        As :func:`check_store_path`.

    Raises
    ------
    AppearError
        As :func:`check_store_path`.
    """

    def __init__(self, path, channels: int, height: int, width: int, chunk: tuple, dtype,
                 metadata: dict, inputs=()):
        self.target = check_store_path(path, inputs)
        self.shape = (int(channels), int(height), int(width))
        self.chunks = (int(channels), int(chunk[0]), int(chunk[1]))
        self.dtype = np.dtype(dtype)
        self.metadata = metadata
        self.tag = uuid.uuid4().hex[:12]
        self.tmp = self.target.with_name(f".{self.target.name}.{self.tag}.tmp")
        self.array_path = str(self.tmp / "0")
        self._lock = None

    def __enter__(self) -> "ZarrStore":
        import zarr
        from zarr.codecs import ZstdCodec

        remove_stale_stores(self.target.parent)
        try:
            self.tmp.mkdir()
            self._lock = _take_lock(self.tmp)
            group = zarr.open_group(str(self.tmp), mode="a", zarr_format=3,
                                    attributes=ome_attributes(self.target.name, self.metadata))
            group.create_array("0", shape=self.shape, chunks=self.chunks, dtype=self.dtype,
                               compressors=[ZstdCodec(level=ZSTD_LEVEL)], fill_value=0,
                               dimension_names=["c", "y", "x"])
        except BaseException:
            self._release()
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        return self

    def _release(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self._release()
            return False
        try:
            old = None
            if self.target.exists():
                check_store_path(self.target)
                old = self.target.with_name(f".{self.target.name}.{self.tag}.old")
                self.target.rename(old)
            self.tmp.rename(self.target)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
            with contextlib.suppress(OSError):   # the store is complete: its lock file goes
                (self.target / LOCK_NAME).unlink()
        finally:
            self._release()
        return False


def write_block(array_path: str, window: tuple, block: np.ndarray) -> None:
    """Write one task's tile ``block (h, w, channels)`` at ``window = (y0, y1, x0, x1)``.

    Parameters
    ----------
    array_path : str
        :attr:`ZarrStore.array_path`.
    window : tuple of int
        ``(y0, y1, x0, x1)``, the tile's rows and columns (end exclusive).
    block : ndarray, shape (y1 - y0, x1 - x0, channels)
        The tile, pixel-major.
    """
    import zarr

    y0, y1, x0, x1 = window
    array = zarr.open_array(array_path, mode="r+")
    array[:, y0:y1, x0:x1] = np.moveaxis(block, -1, 0)
