"""Streaming TIFF images: read and write row blocks of strips or tiles.

Images are read segment by segment (strips or tiles, contiguous or planar, 8/16-bit
unsigned integers, float32 or float64, any number of channels) so that a whole large
image is never in memory; the writer takes successive row blocks and hands them to
tifffile through an iterator, so memory stays flat whatever the image size.

Every size implied by a file header is checked against a cap before anything is
allocated. Metadata travels as a JSON object in the ImageDescription tag.

Pixel blocks are always shaped ``(rows, width, channels)``. Conversions to and from unit
floats: 8-bit values are divided by 255, 16-bit by 65535, floats are taken as they are
(:func:`to_unit_float`, :func:`from_unit_float`, which rounds to nearest and clips to the
integer range).
"""

from __future__ import annotations

import json
import queue
import threading
from pathlib import Path
from typing import Iterator

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.fileio import atomic_output, require_file

#: Largest width or height accepted (pixels).
MAX_DIMENSION = 1 << 20
#: Largest number of samples (width x height x channels) an image header may announce.
MAX_SAMPLES = 1 << 36
#: Largest number of channels.
MAX_CHANNELS = 4096
#: Largest decoded segment (strip or tile) in bytes.
MAX_SEGMENT_BYTES = 256 << 20
#: Largest row block a read needs at least (one strip or row of tiles, all channels;
#: one image row for uncompressed strips), in bytes: a small file whose tile rows imply
#: gigabytes is refused when it is opened.
MAX_ROW_BLOCK_BYTES = 512 << 20
#: Largest image :meth:`TiffReader.read` loads whole (bytes, native dtype).
MAX_READ_BYTES = 512 << 20
#: TIFF tag of an embedded ICC profile (InterColorProfile, TIFF/EP; ICC.1 Annex B.4) and
#: the largest one read.
ICC_PROFILE_TAG = 34675
MAX_ICC_BYTES = 64 << 20
#: Target size of one block yielded by :meth:`TiffReader.blocks` (bytes, native dtype).
BLOCK_BYTES = 32 << 20

SUPPORTED_DTYPES = ("uint8", "uint16", "float32", "float64")

_INT_SCALE = {"uint8": 255.0, "uint16": 65535.0}


def to_unit_float(block: np.ndarray) -> np.ndarray:
    """float32 copy of ``block`` on the unit scale: uint8 / 255, uint16 / 65535, floats as is.

    Parameters
    ----------
    block : ndarray
        Samples of any shape, uint8, uint16 or float.

    Returns
    -------
    ndarray of float32
        The unit-scale values, shape of ``block``.
    """
    name = block.dtype.name
    if name in _INT_SCALE:
        return block.astype(np.float32) * np.float32(1.0 / _INT_SCALE[name])
    return np.asarray(block, dtype=np.float32)


#: Names a TIFF output may have (another extension is refused: the format follows the name).
TIFF_SUFFIXES = (".tif", ".tiff")

#: Image formats that are not TIFF: named in the error instead of being read as a text table.
OTHER_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".webp")


def refuse_other_image(path) -> None:
    """AppearError for a PNG/JPEG/... where an XYZ TIFF image or a table is read.

    Parameters
    ----------
    path : str or path_like
        The input.

    Raises
    ------
    AppearError
        Its extension is one of :data:`OTHER_IMAGE_SUFFIXES`.
    """
    suffix = Path(path).suffix.lower()
    if suffix in OTHER_IMAGE_SUFFIXES:
        raise AppearError(f"a {suffix[1:].upper()} image: XYZ images are read as float or 8/16-bit "
                          "TIFF (.tif)", where=str(path))


def require_finite(block: np.ndarray, y0: int, path) -> None:
    """AppearError naming the first NaN or infinite pixel of a row block.

    Parameters
    ----------
    block : ndarray, shape (h, width, channels)
        The row block.
    y0 : int
        The image row it starts at.
    path : str or path_like
        The file, named in the error.

    Raises
    ------
    AppearError
        A non-finite sample (its row, column and channel in the image).
    """
    if block.dtype.kind == "f" and not np.isfinite(block).all():
        r, c, k = np.argwhere(~np.isfinite(block))[0]
        raise AppearError(f"non-finite value {block[r, c, k]} at row {y0 + r}, column {c}, channel {k}",
                          where=str(path))


def from_unit_float(block: np.ndarray, dtype) -> np.ndarray:
    """Encode unit floats as ``dtype``: round(x * 255) or round(x * 65535) clipped, floats as is.

    Parameters
    ----------
    block : array_like
        Unit-scale values; NaN encodes as 0 in the integer encodings.
    dtype : dtype_like
        ``uint8``, ``uint16``, ``float32`` or ``float64``.

    Returns
    -------
    ndarray
        The encoded samples.

    Raises
    ------
    AppearError
        Another dtype.
    """
    name = np.dtype(dtype).name
    if name in _INT_SCALE:
        scale = _INT_SCALE[name]
        x = np.nan_to_num(np.asarray(block, dtype=np.float64) * scale, nan=0.0)
        return np.clip(np.rint(x), 0.0, scale).astype(name)
    if name not in ("float32", "float64"):
        raise AppearError(f"unsupported output encoding {name!r}")
    return np.asarray(block, dtype=name)


def _parse_metadata(description: str | None) -> dict:
    """Our JSON ImageDescription as a dict; anything else (or tifffile's own shape note) gives {}."""
    if not description:
        return {}
    try:
        value = json.loads(description)
    except (ValueError, TypeError, RecursionError):    # deep nesting: not our metadata
        return {}
    if not isinstance(value, dict) or set(value) <= {"shape", "axes"}:
        return {}
    return value


class TiffReader:
    """Read one TIFF image (its first page) by row blocks.

    Use :func:`open_tiff`.

    Parameters
    ----------
    path : str or path_like
        The TIFF file.

    Attributes
    ----------
    height, width, channels : int
        The image's size.
    dtype : numpy.dtype
        The samples' type (uint8, uint16, float32 or float64).
    metadata : dict
        Our JSON ImageDescription, else ``{}``.
    tiled, planar : bool
        The layout.
    segment_rows : int
        Rows per strip or tile.

    Raises
    ------
    AppearError
        A missing, unreadable or damaged file, or header sizes above the caps.
    """

    def __init__(self, path):
        import tifffile

        self.path = require_file(path)
        try:
            self._tif = tifffile.TiffFile(str(self.path))
        except FileNotFoundError:
            raise AppearError("file not found", where=str(path)) from None
        except Exception as exc:  # tifffile raises several kinds on a damaged file
            raise AppearError(f"not a readable TIFF file ({exc})", where=str(path)) from None
        try:
            self._setup()
        except AppearError:
            self._tif.close()
            raise
        except (TypeError, ValueError, ZeroDivisionError, IndexError, KeyError) as exc:
            # a header value of a damaged file that tifffile passed on as it found it
            self._tif.close()
            raise AppearError(f"damaged TIFF header ({type(exc).__name__}: {exc})",
                              where=str(path)) from None
        except BaseException:
            self._tif.close()
            raise

    def _setup(self) -> None:
        where = str(self.path)
        if not self._tif.pages:
            raise AppearError("TIFF file has no image", where=where)
        page = self._tif.pages.first
        self._page = page
        separate, depth, height, width, contig = page.shaped
        if depth != 1:
            raise AppearError("volumetric TIFF images are not supported", where=where)
        bits = page.bitspersample
        if isinstance(bits, tuple):
            if len(set(bits)) != 1:
                raise AppearError(f"samples of different bit depths {bits} are not supported",
                                  where=where)
            bits = bits[0]
        bits = int(bits)
        if page.dtype is not None and page.dtype.name in SUPPORTED_DTYPES \
                and bits != 8 * page.dtype.itemsize:
            # tifffile widens 12-bit samples to uint16 and 7-bit to uint8: their unit scale
            # (4095, 127) is not the container's and packed rows are not whole bytes
            raise AppearError(f"{bits}-bit samples are not supported; use 8 or 16-bit "
                              f"unsigned, or 32 or 64-bit float", where=where)
        if page.dtype is None or page.dtype.name not in SUPPORTED_DTYPES:
            kind = {1: "unsigned", 2: "signed", 3: "float"}.get(int(page.sampleformat),
                                                                 f"sample format {int(page.sampleformat)}")
            raise AppearError(f"{bits}-bit {kind} samples are not supported; use 8 or 16-bit "
                              f"unsigned, or 32 or 64-bit float", where=where)
        self.width = int(width)
        self.height = int(height)
        self.channels = int(separate * contig)
        self.dtype = np.dtype(page.dtype.name)
        if self.width <= 0 or self.height <= 0:
            raise AppearError(f"image has zero {'width' if self.width <= 0 else 'height'} "
                              f"({self.width} x {self.height} pixels)", where=where)
        if not (self.width <= MAX_DIMENSION and self.height <= MAX_DIMENSION):
            raise AppearError(f"image size {self.width} x {self.height} exceeds the cap "
                              f"of {MAX_DIMENSION} pixels a side", where=where)
        if not 0 < self.channels <= MAX_CHANNELS:
            raise AppearError(f"{self.channels} channels exceed the cap of {MAX_CHANNELS}",
                              where=where)
        if self.width * self.height * self.channels > MAX_SAMPLES:
            raise AppearError("image exceeds the sample cap", where=where)
        self.planar = separate > 1
        self._contig = int(contig)
        self._separate = int(separate)
        self.tiled = bool(page.is_tiled)
        if self.tiled:
            self.segment_rows = int(page.tilelength)
            self._tile_width = int(page.tilewidth)
            if self.segment_rows <= 0 or self._tile_width <= 0:
                raise AppearError(f"tile size {self._tile_width} x {self.segment_rows} is not "
                                  f"positive", where=where)
            self._tiles_across = -(-self.width // self._tile_width)
            seg_bytes = self.segment_rows * self._tile_width * self._contig * self.dtype.itemsize
        else:
            self.segment_rows = int(min(page.rowsperstrip or self.height, self.height))
            self._tile_width = self.width
            self._tiles_across = 1
            seg_bytes = self.segment_rows * self.width * self._contig * self.dtype.itemsize
        self._segments_down = -(-self.height // self.segment_rows)
        # uncompressed strips are read row by row straight from the file
        self._raw_rows = (not self.tiled) and page.compression == 1 and page.fillorder == 1
        if not self._raw_rows and seg_bytes > MAX_SEGMENT_BYTES:
            raise AppearError(f"one {'tile' if self.tiled else 'strip'} would decode to "
                              f"{seg_bytes} bytes, above the cap of {MAX_SEGMENT_BYTES}",
                              where=where)
        # the least a row-block read allocates: one image row (uncompressed strips) or one
        # whole strip / row of tiles, all channels; checked here, before any read
        least_rows = 1 if self._raw_rows else self.segment_rows
        row_block = least_rows * self.width * self.channels * self.dtype.itemsize
        if row_block > MAX_ROW_BLOCK_BYTES:
            what = "one image row" if self._raw_rows else \
                ("one row of tiles" if self.tiled else "one strip")
            raise AppearError(f"{what} ({least_rows} x {self.width} pixels x {self.channels} "
                              f"channels) would take {row_block:,} bytes, above the cap of "
                              f"{MAX_ROW_BLOCK_BYTES:,}", where=where)
        expected = self._separate * self._segments_down * self._tiles_across
        if min(len(page.dataoffsets), len(page.databytecounts)) < expected:
            raise AppearError(f"TIFF lists {len(page.dataoffsets)} segments and "
                              f"{len(page.databytecounts)} byte counts, {expected} expected",
                              where=where)
        self._file_dtype = np.dtype(self.dtype).newbyteorder(self._tif.byteorder)
        self.metadata = _parse_metadata(page.description)

    @property
    def icc_profile(self) -> bytes | None:
        """The embedded ICC profile (tag 34675, InterColorProfile) as bytes, else None.

        Its size is checked against :data:`MAX_ICC_BYTES` before it is read.
        """
        tag = self._page.tags.get(ICC_PROFILE_TAG)
        if tag is None:
            return None
        if tag.count > MAX_ICC_BYTES:
            raise AppearError(f"embedded ICC profile of {tag.count} bytes exceeds the cap of "
                              f"{MAX_ICC_BYTES}", where=str(self.path))
        value = tag.value
        if isinstance(value, (tuple, list)):
            value = bytes(value)
        if not isinstance(value, (bytes, bytearray)):
            raise AppearError("embedded ICC profile tag does not hold bytes",
                              where=str(self.path))
        return bytes(value)

    # -- reading -----------------------------------------------------------------------

    def _read_bytes(self, offset: int, count: int) -> bytes:
        fh = self._tif.filehandle
        fh.seek(offset)
        data = fh.read(count)
        if len(data) != count:
            raise AppearError("TIFF file is truncated", where=str(self.path))
        return data

    def _segment(self, index: int):
        page = self._page
        offset, count = page.dataoffsets[index], page.databytecounts[index]
        if count == 0:
            return None
        try:
            seg, _, _ = page.decode(self._read_bytes(offset, count), index,
                                    _fullsize=self.tiled)
        except AppearError:
            raise
        except Exception as exc:
            raise AppearError(f"cannot decode segment {index} ({exc})",
                              where=str(self.path)) from None
        return seg

    def _raw_strip_rows(self, plane: int, y0: int, y1: int) -> np.ndarray:
        """Rows [y0, y1) of one plane (all contiguous samples) from uncompressed strips."""
        page = self._page
        row_bytes = self.width * self._contig * self._file_dtype.itemsize
        out = np.empty((y1 - y0, self.width, self._contig), dtype=self.dtype)
        y = y0
        while y < y1:
            strip = y // self.segment_rows
            s_end = min((strip + 1) * self.segment_rows, y1, self.height)
            index = plane * self._segments_down + strip
            start = page.dataoffsets[index] + (y - strip * self.segment_rows) * row_bytes
            data = self._read_bytes(start, (s_end - y) * row_bytes)
            out[y - y0:s_end - y0] = np.frombuffer(data, self._file_dtype).reshape(
                s_end - y, self.width, self._contig)
            y = s_end
        return out

    def _segment_rows_block(self, plane: int, row: int) -> np.ndarray:
        """One row of segments (a strip, or a row of tiles) of one plane, cropped to the image."""
        y0 = row * self.segment_rows
        y1 = min(y0 + self.segment_rows, self.height)
        out = np.zeros((y1 - y0, self.width, self._contig), dtype=self.dtype)
        for tx in range(self._tiles_across):
            index = (plane * self._segments_down + row) * self._tiles_across + tx
            seg = self._segment(index)
            if seg is None:
                continue
            seg = seg.reshape(seg.shape[-3:])
            x0 = tx * self._tile_width
            x1 = min(x0 + self._tile_width, self.width)
            out[:, x0:x1] = seg[: y1 - y0, : x1 - x0]
        return out

    def rows(self, y0: int, y1: int) -> np.ndarray:
        """Rows ``[y0, y1)`` of the image in the native dtype.

        Parameters
        ----------
        y0 : int
            First row.
        y1 : int
            Row after the last (``0 <= y0 <= y1 <= height``).

        Returns
        -------
        ndarray, shape (y1 - y0, width, channels)
            The pixels.

        Raises
        ------
        ValueError
            Rows outside the image.
        """
        if not 0 <= y0 <= y1 <= self.height:
            raise ValueError(f"rows {y0}:{y1} outside 0:{self.height}")
        out = np.empty((y1 - y0, self.width, self.channels), dtype=self.dtype)
        for plane in range(self._separate):
            cs = slice(plane * self._contig, (plane + 1) * self._contig)
            if self._raw_rows:
                out[:, :, cs] = self._raw_strip_rows(plane, y0, y1)
                continue
            r0, r1 = y0 // self.segment_rows, -(-y1 // self.segment_rows)
            for r in range(r0, r1):
                seg = self._segment_rows_block(plane, r)
                s0 = r * self.segment_rows
                a, b = max(y0, s0), min(y1, s0 + seg.shape[0])
                out[a - y0:b - y0, :, cs] = seg[a - s0:b - s0]
        return out

    def window(self, y0: int, y1: int, x0: int, x1: int) -> np.ndarray:
        """Pixels ``[y0, y1) x [x0, x1)``, native dtype.

        Tiled files decode only the tiles the window overlaps; striped files read the window's rows
        (uncompressed strips straight from the file) and keep its columns. A task of a distributed
        run reads its tile this way.

        Parameters
        ----------
        y0, y1 : int
            The rows.
        x0, x1 : int
            The columns.

        Returns
        -------
        ndarray, shape (y1 - y0, x1 - x0, channels)
            The pixels.

        Raises
        ------
        ValueError
            A window outside the image.
        """
        if not (0 <= y0 <= y1 <= self.height and 0 <= x0 <= x1 <= self.width):
            raise ValueError(f"window {y0}:{y1}, {x0}:{x1} outside {self.height} x {self.width}")
        if not self.tiled:
            return np.ascontiguousarray(self.rows(y0, y1)[:, x0:x1])
        th, tw = self.segment_rows, self._tile_width
        out = np.zeros((y1 - y0, x1 - x0, self.channels), dtype=self.dtype)
        for plane in range(self._separate):
            cs = slice(plane * self._contig, (plane + 1) * self._contig)
            for ty in range(y0 // th, -(-y1 // th)):
                for tx in range(x0 // tw, -(-x1 // tw)):
                    seg = self._segment((plane * self._segments_down + ty)
                                        * self._tiles_across + tx)
                    if seg is None:
                        continue
                    seg = seg.reshape(seg.shape[-3:])
                    a, b = max(y0, ty * th), min(y1, (ty + 1) * th)
                    c, d = max(x0, tx * tw), min(x1, (tx + 1) * tw)
                    out[a - y0:b - y0, c - x0:d - x0, cs] = \
                        seg[a - ty * th:b - ty * th, c - tx * tw:d - tx * tw]
        return out

    def block_rows(self, rows: int | None = None) -> int:
        """Rows per block: ``rows`` (default: about :data:`BLOCK_BYTES`) rounded up to whole segments.

        Parameters
        ----------
        rows : int, optional
            Rows wanted per block.

        Returns
        -------
        int
            Rows per block, at most the image height.
        """
        row_bytes = self.width * self.channels * self.dtype.itemsize
        if rows is None or rows <= 0:
            rows = max(1, BLOCK_BYTES // max(row_bytes, 1))
        if not self._raw_rows:
            rows = -(-rows // self.segment_rows) * self.segment_rows
        return int(min(rows, self.height))

    def blocks(self, rows: int | None = None) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(y0, block)`` top to bottom.

        ``rows`` is rounded up to whole strips or tiles (compressed files decode whole segments);
        without it a block holds about :data:`BLOCK_BYTES`.

        Parameters
        ----------
        rows : int, optional
            Rows wanted per block.

        Yields
        ------
        y0 : int
            First row of the block.
        block : ndarray, shape (h, width, channels)
            The pixels, native dtype.
        """
        step = self.block_rows(rows)
        for y0 in range(0, self.height, step):
            yield y0, self.rows(y0, min(y0 + step, self.height))

    def read(self) -> np.ndarray:
        """The whole image; refused above :data:`MAX_READ_BYTES`.

        Returns
        -------
        ndarray, shape (height, width, channels)
            The pixels, native dtype.

        Raises
        ------
        AppearError
            An image too large to load whole.
        """
        size = self.width * self.height * self.channels * self.dtype.itemsize
        if size > MAX_READ_BYTES:
            raise AppearError(f"image of {size} bytes is too large to load whole "
                              f"(cap {MAX_READ_BYTES}); read it by blocks", where=str(self.path))
        return self.rows(0, self.height)

    def close(self) -> None:
        """Close the file."""
        self._tif.close()

    def __enter__(self) -> "TiffReader":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False


def open_tiff(path) -> TiffReader:
    """Open a TIFF for block reading (a context manager).

    Parameters
    ----------
    path : str or path_like
        The TIFF file.

    Returns
    -------
    TiffReader
        The reader.
    """
    return TiffReader(path)


_END = object()


class TiffWriter:
    """Write a TIFF from successive row blocks, atomically.

    ``with TiffWriter(path, width, height, channels, dtype) as w: w.write(block)`` with blocks
    top to bottom; the file appears at ``path`` only when all ``height`` rows were written and
    the block exits without an exception.

    Parameters
    ----------
    path : str or path_like
        The file written.
    width, height : int
        The image size in pixels (at most :data:`MAX_DIMENSION`).
    channels : int
        Samples per pixel (at most :data:`MAX_CHANNELS`).
    dtype : dtype_like
        ``uint8``, ``uint16``, ``float32`` or ``float64``.
    metadata : dict, optional
        Written as JSON in the ImageDescription tag.
    inputs : tuple of path_like, optional
        Input files the output must not overwrite.
    tile : tuple of int, optional
        ``(th, tw)``, multiples of 16: tiles instead of strips.
    compression : str, optional
        ``"zlib"`` compresses tiles (tiled output only).
    rows_per_strip : int, optional
        Strip height (default: about 256 kB a strip).
    planar : bool, optional
        One plane per channel (PLANARCONFIG_SEPARATE, uncompressed; ignored for one channel).
    photometric : str, optional
        ``"separated"`` marks 4-channel data as CMYK (the default is RGB for three channels, else
        min-is-black).
    dpi : float, optional
        Resolution tags, pixels per inch.
    icc_profile : bytes, optional
        A binary ICC profile embedded as tag 34675.

    Raises
    ------
    AppearError
        An unsupported sample type, a bad size, or planar with compression.
    ValueError
        Bad tile sizes or compression.

    Notes
    -----
    Contiguous output: tifffile pulls segments from an iterator; a worker thread runs it
    while ``write`` pushes blocks through a bounded queue, so at most a few blocks are in
    memory. Planar output: tifffile first lays out the whole uncompressed file (header,
    tags and a sparse data area), then each row block is written at its offsets in every
    plane; the file is never mapped, so memory stays that of one block.
    """

    def __init__(self, path, width: int, height: int, channels: int, dtype,
                 metadata: dict | None = None, inputs: tuple = (), tile=None,
                 compression: str | None = None, rows_per_strip: int | None = None,
                 planar: bool = False, photometric: str | None = None, dpi: float | None = None,
                 icc_profile: bytes | None = None):
        self.path = Path(path)
        #: ``icc_profile``: bytes of a binary ICC profile embedded as tag 34675.
        self.icc_profile = None if icc_profile is None else bytes(icc_profile)
        #: ``photometric="separated"`` marks 4-channel data as CMYK (the default is RGB for
        #: three channels, else min-is-black); ``dpi`` writes resolution tags (pixels per inch).
        self.photometric = photometric
        self.dpi = dpi
        self.width, self.height, self.channels = int(width), int(height), int(channels)
        self.dtype = np.dtype(dtype)
        if self.dtype.name not in SUPPORTED_DTYPES:
            raise AppearError(f"unsupported TIFF sample type {self.dtype.name}", where=str(path))
        if not (0 < self.width <= MAX_DIMENSION and 0 < self.height <= MAX_DIMENSION
                and 0 < self.channels <= MAX_CHANNELS):
            raise AppearError(f"bad image size {width} x {height} x {channels}", where=str(path))
        if tile is not None:
            tile = (int(tile[0]), int(tile[1]))
            if tile[0] % 16 or tile[1] % 16 or min(tile) <= 0:
                raise ValueError("tile sizes must be positive multiples of 16")
        if compression not in (None, "none", "zlib"):
            raise ValueError(f"unsupported compression {compression!r}")
        if compression == "zlib" and tile is None:
            raise ValueError("zlib compression is available for tiled output only")
        self.tile = tile
        self.compression = None if compression in (None, "none") else compression
        self.planar = bool(planar) and self.channels > 1
        if self.planar and self.compression:
            raise AppearError("planar TIFF output is written uncompressed (a compressed "
                              "planar file cannot be streamed top to bottom); drop the "
                              "compression or the planar layout", where=str(path))
        row_bytes = self.width * self.channels * self.dtype.itemsize
        self.rows_per_strip = int(rows_per_strip or max(1, (256 << 10) // row_bytes))
        self.metadata = metadata
        self.inputs = tuple(inputs)
        self.rows_written = 0
        self._pending: list[np.ndarray] = []
        self._pending_rows = 0
        self._tile_rows_done = 0
        self._queue: queue.Queue = queue.Queue(maxsize=4)
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._atomic = None
        self._fh = None
        self._offsets: tuple = ()
        self._file_dtype = self.dtype

    # -- the worker --------------------------------------------------------------------

    def _items(self):
        while True:
            item = self._queue.get()
            if item is _END:
                return
            if isinstance(item, BaseException):
                raise item
            yield item

    def _tifffile_options(self) -> dict:
        """tifffile.TiffWriter.write arguments of this image (without the data)."""
        description = (json.dumps(self.metadata, sort_keys=True, allow_nan=False)
                       if self.metadata is not None else None)
        photometric = self.photometric or ("rgb" if self.channels == 3 else "minisblack")
        kwargs = dict(dtype=self.dtype, photometric=photometric,
                      description=description, metadata=None, software=False)
        if self.dpi:
            kwargs.update(resolution=(float(self.dpi), float(self.dpi)), resolutionunit="INCH")
        if self.icc_profile is not None:
            kwargs.update(iccprofile=self.icc_profile)
        if self.channels == 1:
            kwargs.update(shape=(self.height, self.width))
        elif self.planar:
            kwargs.update(shape=(self.channels, self.height, self.width),
                          planarconfig="separate")
        else:
            kwargs.update(shape=(self.height, self.width, self.channels),
                          planarconfig="contig")
        if self.tile:
            kwargs.update(tile=self.tile, compression=self.compression)
        else:
            kwargs.update(rowsperstrip=self.rows_per_strip)
        return kwargs

    def _run(self, tmp: Path) -> None:
        import tifffile

        try:
            kwargs = self._tifffile_options()
            # an open handle: tifffile would resolve the name of fileio's unnamed
            # temporary file (/proc/self/fd/N) to a new file "#inode (deleted)"
            with open(tmp, "wb") as fh, tifffile.TiffWriter(fh) as tw:
                tw.write(self._items(), **kwargs)
        except BaseException as exc:  # reported to the writing thread
            self._error = exc
            # drain so that a blocked producer wakes up
            while True:
                try:
                    self._queue.get_nowait()
                except queue.Empty:
                    break

    def _put(self, item) -> None:
        while True:
            if self._error is not None:
                raise RuntimeError(f"TIFF writer failed: {self._error}") from self._error
            try:
                self._queue.put(item, timeout=0.1)
                return
            except queue.Full:
                if not self._thread.is_alive():
                    raise RuntimeError(f"TIFF writer failed: {self._error}")

    def __enter__(self) -> "TiffWriter":
        self._atomic = atomic_output(self.path, inputs=self.inputs, suffixes=TIFF_SUFFIXES)
        tmp = self._atomic.__enter__()
        if self.planar:
            try:
                self._lay_out(tmp)
            except BaseException as exc:
                self._close_fh()
                self._atomic.__exit__(type(exc), exc, None)
                raise
            return self
        self._thread = threading.Thread(target=self._run, args=(tmp,), daemon=True)
        self._thread.start()
        return self

    # -- planar output -----------------------------------------------------------------

    def _lay_out(self, tmp: Path) -> None:
        """Let tifffile write the whole planar file with an empty (sparse) data area, then
        read back where each strip or tile lies and open the file for writing in place."""
        import tifffile

        with open(tmp, "wb") as fh, tifffile.TiffWriter(fh) as tw:    # a handle: see _run
            tw.write(None, **self._tifffile_options())
        with open(tmp, "rb") as fh, tifffile.TiffFile(fh) as tif:
            page = tif.pages.first
            self._offsets = tuple(int(o) for o in page.dataoffsets)
            self._file_dtype = self.dtype.newbyteorder(tif.byteorder)
        down = -(-self.height // (self.tile[0] if self.tile else self.rows_per_strip))
        across = -(-self.width // self.tile[1]) if self.tile else 1
        if len(self._offsets) != self.channels * down * across:
            raise RuntimeError(f"planar layout has {len(self._offsets)} segments, "
                               f"{self.channels * down * across} expected")
        self._segments_down, self._tiles_across = down, across
        self._fh = open(tmp, "r+b")

    def _close_fh(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def _write_at(self, offset: int, array: np.ndarray) -> None:
        self._fh.seek(offset)
        self._fh.write(np.ascontiguousarray(array, dtype=self._file_dtype).tobytes())

    def _write_planar_rows(self, block: np.ndarray, y0: int) -> None:
        """Rows [y0, y0 + h) of every plane into their strips."""
        rps = self.rows_per_strip
        row_bytes = self.width * self.dtype.itemsize
        y1 = y0 + block.shape[0]
        for plane in range(self.channels):
            y = y0
            while y < y1:
                strip = y // rps
                end = min((strip + 1) * rps, y1)
                offset = (self._offsets[plane * self._segments_down + strip]
                          + (y - strip * rps) * row_bytes)
                self._write_at(offset, block[y - y0:end - y0, :, plane])
                y = end

    def _write_planar_tiles(self, tiles: np.ndarray, row: int) -> None:
        """One row of tiles ``(th, across * tw, channels)`` (padded) into every plane."""
        tw = self.tile[1]
        for plane in range(self.channels):
            for tx in range(self._tiles_across):
                index = (plane * self._segments_down + row) * self._tiles_across + tx
                self._write_at(self._offsets[index], tiles[:, tx * tw:(tx + 1) * tw, plane])

    def write(self, block: np.ndarray, handover: bool = False) -> None:
        """Append rows; converted to the file's dtype as is.

        Parameters
        ----------
        block : array_like, shape (h, width, channels)
            The next rows (``(h, width)`` for one channel).
        handover : bool, optional
            The caller will not touch ``block`` again, so a contiguous strip block is queued as it
            is instead of as a copy.

        Raises
        ------
        ValueError
            A block of another width or channel count, or more rows than the height.
        """
        block = np.asarray(block)
        if block.ndim == 2 and self.channels == 1:
            block = block[:, :, None]
        if block.ndim != 3 or block.shape[1:] != (self.width, self.channels):
            raise ValueError(f"block of shape {block.shape} does not fit an image "
                             f"{self.width} wide with {self.channels} channels")
        if self.rows_written + block.shape[0] > self.height:
            raise ValueError("more rows written than the image height")
        block = np.ascontiguousarray(block, dtype=self.dtype)
        y0 = self.rows_written
        self.rows_written += block.shape[0]
        if self.tile is None and self.planar:
            self._write_planar_rows(block, y0)
            return
        if self.tile is None:
            # contiguous uncompressed strips: tifffile writes the bytes in order
            if block.size:
                self._put(block if handover else block.copy())
            return
        self._pending.append(block)
        self._pending_rows += block.shape[0]
        th = self.tile[0]
        while self._pending_rows >= th or (self.rows_written == self.height
                                           and self._pending_rows > 0):
            self._emit_tile_row(min(th, self._pending_rows))

    def _emit_tile_row(self, rows: int) -> None:
        th, tw = self.tile
        buf = np.concatenate(self._pending) if len(self._pending) > 1 else self._pending[0]
        head, rest = buf[:rows], buf[rows:]
        self._pending = [rest] if rest.shape[0] else []
        self._pending_rows = rest.shape[0]
        if self.planar:
            padded = np.zeros((th, self._tiles_across * tw, self.channels), dtype=self.dtype)
            padded[:rows, :self.width] = head
            self._write_planar_tiles(padded, self._tile_rows_done)
            self._tile_rows_done += 1
            return
        for x0 in range(0, self.width, tw):
            t = np.zeros((th, tw, self.channels), dtype=self.dtype)
            part = head[:, x0:x0 + tw]
            t[: part.shape[0], : part.shape[1]] = part
            self._put(t if self.channels > 1 else t[:, :, 0])

    def __exit__(self, exc_type, exc, tb) -> bool:
        failure = exc
        if failure is None and self.rows_written != self.height:
            failure = AppearError(f"only {self.rows_written} of {self.height} rows written",
                                  where=str(self.path))
        if self.planar:
            try:
                self._close_fh()
            except OSError as err:
                failure = failure or err
            return self._finish(failure, exc)
        try:
            if failure is None:
                self._put(_END)
            else:
                self._put_abort()
        except RuntimeError as err:
            failure = failure or err
        self._thread.join()
        if failure is None and self._error is not None:
            failure = RuntimeError(f"TIFF writer failed: {self._error}")
        return self._finish(failure, exc)

    def _finish(self, failure, exc) -> bool:
        """Rename the temporary file into place, or remove it and raise ``failure``."""
        if failure is None:
            self._atomic.__exit__(None, None, None)
            return False
        self._atomic.__exit__(type(failure), failure, None)  # removes the temporary file
        if exc is None:
            raise failure
        return False

    def _put_abort(self) -> None:
        abort = RuntimeError("aborted")
        while self._thread.is_alive():
            try:
                self._queue.put(abort, timeout=0.1)
                return
            except queue.Full:
                continue


def write_tiff(path, array: np.ndarray, metadata: dict | None = None, inputs: tuple = (),
               **options) -> None:
    """Write a whole array as a TIFF (atomically).

    Parameters
    ----------
    path : str or path_like
        The file written.
    array : array_like, shape (height, width) or (height, width, channels)
        The pixels; their dtype is the file's.
    metadata : dict, optional
        JSON metadata (ImageDescription).
    inputs : tuple of path_like, optional
        Input files the output must not overwrite.
    **options
        Keywords of :class:`TiffWriter` (``tile``, ``compression``, ``planar``, ...).
    """
    array = np.asarray(array)
    if array.ndim == 2:
        array = array[:, :, None]
    h, w, c = array.shape
    with TiffWriter(path, w, h, c, array.dtype, metadata=metadata, inputs=inputs,
                    **options) as writer:
        step = max(1, BLOCK_BYTES // max(1, w * c * array.dtype.itemsize))
        for y0 in range(0, h, step):
            writer.write(array[y0:y0 + step])
