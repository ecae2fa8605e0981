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
"""

from __future__ import annotations

import shutil
import uuid
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: Output names written as a Zarr store.
ZARR_SUFFIX = ".zarr"
#: zstd level of the chunks.
ZSTD_LEVEL = 3


def is_zarr(path) -> bool:
    return str(path).lower().rstrip("/").endswith(ZARR_SUFFIX)


def check_store_path(path, inputs=()) -> Path:
    """The store's target: its folder exists, it is no input, and what is there already (if
    anything) is a Zarr store (replaced on success)."""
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
    """The group's attributes: OME-NGFF 0.5 multiscales (c, y, x; one level) and ours."""
    axes = [{"name": "c", "type": "channel"}, {"name": "y", "type": "space"},
            {"name": "x", "type": "space"}]
    return {"ome": {"version": "0.5", "multiscales": [{
        "name": name, "axes": axes,
        "datasets": [{"path": "0", "coordinateTransformations": [
            {"type": "scale", "scale": [1.0, 1.0, 1.0]}]}]}]},
        "appear": metadata}


class ZarrStore:
    """A store being written (a context manager, like ``TiffWriter``): ``array_path`` is
    the array the tasks write into (:func:`write_block`)."""

    def __init__(self, path, channels: int, height: int, width: int, chunk: tuple, dtype,
                 metadata: dict, inputs=()):
        self.target = check_store_path(path, inputs)
        self.shape = (int(channels), int(height), int(width))
        self.chunks = (int(channels), int(chunk[0]), int(chunk[1]))
        self.dtype = np.dtype(dtype)
        self.metadata = metadata
        self.tmp = self.target.with_name(f".{self.target.name}.{uuid.uuid4().hex[:12]}.tmp")
        self.array_path = str(self.tmp / "0")

    def __enter__(self) -> "ZarrStore":
        import zarr
        from zarr.codecs import ZstdCodec

        try:
            group = zarr.open_group(str(self.tmp), mode="w-", zarr_format=3,
                                    attributes=ome_attributes(self.target.name, self.metadata))
            group.create_array("0", shape=self.shape, chunks=self.chunks, dtype=self.dtype,
                               compressors=[ZstdCodec(level=ZSTD_LEVEL)], fill_value=0,
                               dimension_names=["c", "y", "x"])
        except BaseException:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        old = None
        if self.target.exists():
            check_store_path(self.target)
            old = self.target.with_name(f".{self.target.name}.{uuid.uuid4().hex[:12]}.old")
            self.target.rename(old)
        self.tmp.rename(self.target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False


def write_block(array_path: str, window: tuple, block: np.ndarray) -> None:
    """Write one task's tile ``block (h, w, channels)`` at ``window = (y0, y1, x0, x1)``."""
    import zarr

    y0, y1, x0, x1 = window
    array = zarr.open_array(array_path, mode="r+")
    array[:, y0:y1, x0:x1] = np.moveaxis(block, -1, 0)
