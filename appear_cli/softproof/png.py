"""A streaming 8-bit RGB PNG writer (previews and normal maps of the soft proof, seed 5.3).

:class:`PngWriter` encodes row blocks as they come (Sub filter, deflate, deterministic bytes,
atomic output) and keeps a thumbnail for contact sheets; :func:`write_png` writes a whole array.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError


class PngWriter:
    """Write an 8-bit RGB PNG row block by row block (no whole image in memory), atomically.

    Rows are filtered with PNG's "Sub" filter and deflated as they come (zlib level 6); the
    bytes depend only on the pixels. A thumbnail (every ``step``-th row and column, at most
    ``thumb_side`` pixels a side) is kept for contact sheets.

    Parameters
    ----------
    path : path
        The PNG file (written on a successful exit only).
    width, height : int
        Image size, pixels.
    inputs : tuple of str, optional
        Input paths the output may not overwrite.
    thumb_side : int, optional
        Largest side of the kept thumbnail, pixels.

    Raises
    ------
    AppearError
        Fewer rows written than ``height`` when the block ends.
    """

    def __init__(self, path, width: int, height: int, inputs: tuple = (), thumb_side: int = 960):
        self.path, self.width, self.height, self.inputs = path, int(width), int(height), inputs
        self.step = max(1, int(np.ceil(max(self.width, self.height) / thumb_side)))
        self.thumb = np.zeros((-(-self.height // self.step), -(-self.width // self.step), 3), np.uint8)
        self.rows_written = 0

    def __enter__(self):
        import zlib

        from appear_cli.fileio import atomic_output

        self._atomic = atomic_output(self.path, self.inputs)
        tmp = self._atomic.__enter__()
        self._fh = open(tmp, "wb")
        self._z = zlib.compressobj(6)
        self._fh.write(b"\x89PNG\r\n\x1a\n")
        self._chunk(b"IHDR", self.width.to_bytes(4, "big") + self.height.to_bytes(4, "big") + bytes([8, 2, 0, 0, 0]))
        return self

    def _chunk(self, kind: bytes, data: bytes) -> None:
        import zlib

        self._fh.write(len(data).to_bytes(4, "big") + kind + data
                       + (zlib.crc32(kind + data) & 0xFFFFFFFF).to_bytes(4, "big"))

    def write(self, rgb8: np.ndarray, lines: np.ndarray | None = None) -> None:
        """Append rows ``(h, width, 3)`` uint8.

        Parameters
        ----------
        rgb8 : array_like, shape (h, width, 3)
            The next rows, 8-bit RGB.
        lines : ndarray, optional
            ``filter_rows(rgb8)`` when already computed (e.g. on a worker thread, so that only
            the deflate, which has to run in order, is left here).

        Raises
        ------
        ValueError
            A block of another width or running past ``height``.
        """
        a = np.ascontiguousarray(rgb8, dtype=np.uint8)
        if a.ndim != 3 or a.shape[1:] != (self.width, 3) or self.rows_written + a.shape[0] > self.height:
            raise ValueError(f"block {a.shape} does not fit a {self.width} x {self.height} RGB image")
        y0 = self.rows_written
        sel = np.arange(-(-y0 // self.step) * self.step, y0 + a.shape[0], self.step)
        self.thumb[sel // self.step] = a[sel - y0, ::self.step]
        data = self._z.compress(filter_rows(a) if lines is None else lines)
        if data:
            self._chunk(b"IDAT", data)
        self.rows_written += a.shape[0]

    def __exit__(self, exc_type, exc, tb):
        failure = exc
        if failure is None and self.rows_written != self.height:
            failure = AppearError(f"only {self.rows_written} of {self.height} rows written", where=str(self.path))
        try:
            if failure is None:
                self._chunk(b"IDAT", self._z.flush())
                self._chunk(b"IEND", b"")
        finally:
            self._fh.close()
        if failure is None:
            self._atomic.__exit__(None, None, None)
            return False
        self._atomic.__exit__(type(failure), failure, None)
        if exc is None:
            raise failure
        return False


def filter_rows(rgb8: np.ndarray) -> np.ndarray:
    """PNG scanlines of 8-bit RGB rows with the "Sub" filter, ready to deflate.

    Filter type 1: each byte minus the byte 3 to its left, modulo 256 (PNG 9.2).

    Parameters
    ----------
    rgb8 : ndarray, shape (h, width, 3)
        uint8 rows.

    Returns
    -------
    ndarray, shape (h, 1 + 3 width)
        uint8, contiguous: the filter type byte, then the filtered bytes, per row.
    """
    a = np.ascontiguousarray(rgb8, dtype=np.uint8)
    flat = a.reshape(a.shape[0], -1)
    lines = np.empty((a.shape[0], flat.shape[1] + 1), np.uint8)
    lines[:, 0] = 1
    lines[:, 1:4] = flat[:, :3]
    np.subtract(flat[:, 3:], flat[:, :-3], out=lines[:, 4:])
    return lines


def write_png(path, rgb8: np.ndarray, inputs: tuple = ()) -> None:
    """Write a whole 8-bit RGB array as PNG atomically (see :class:`PngWriter`).

    Parameters
    ----------
    path : path
        The PNG file.
    rgb8 : array_like, shape (height, width, 3)
        The image, 8-bit RGB.
    inputs : tuple of str, optional
        As :class:`PngWriter`.
    """
    rgb8 = np.asarray(rgb8)
    with PngWriter(path, rgb8.shape[1], rgb8.shape[0], inputs) as w:
        for y0 in range(0, rgb8.shape[0], 256):
            w.write(rgb8[y0:y0 + 256])
