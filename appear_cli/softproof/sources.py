"""Input maps of the soft proof, read by row ranges (seed 3.1.4, Fig. 3.1; 5.3).

:class:`ColourSource`, :class:`HeightSource`, :class:`NormalSource`: TIFF through
:mod:`appear_cli.io.tiff`, PNG decoded whole by Pillow after a size check. A float TIFF with
three samples is 45:0 XYZ (``xyz_scale`` 1 or 100); an 8/16-bit RGB or CMYK image is converted
with its ICC profile (given, or embedded; v2 / v4 / v5, binary or XML) by the native CMM in
float (:func:`appear_cli.iccmax.cmm.embed.image_to_xyz`, relative colorimetric) to PCS XYZ
D50, Bradford-adapted to the white the primaries were fitted under. Colour rows
come out as XYZ on the **Y = 1** scale. Heights are stored values in height units (GUIDE.md);
normal maps per :func:`appear_cli.softproof.normals.decode_normal_map`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError


#: Largest PNG decoded whole (pixels).
MAX_PNG_PIXELS = 64 << 20

D50_XYZ = np.array(PCS_WHITE)  # the ICC PCS white (Y = 1)


class _Source:
    """Common part: a TIFF reader or a whole PNG array."""

    def __init__(self, path):
        self.path = str(path)
        self._tiff = None
        self._array = None
        suffix = Path(path).suffix.lower()
        if not Path(path).is_file():
            raise AppearError("file not found", where=self.path)
        if suffix in (".tif", ".tiff"):
            from appear_cli.io.tiff import open_tiff

            self._tiff = open_tiff(path)
            self.height, self.width = self._tiff.height, self._tiff.width
            self.channels, self.dtype = self._tiff.channels, np.dtype(self._tiff.dtype)
            self.metadata = self._tiff.metadata
        elif suffix == ".png":
            self._array = _read_png(path)
            self.height, self.width, self.channels = self._array.shape
            self.dtype = self._array.dtype
            self.metadata = {}
        else:
            raise AppearError(f"unsupported image type {suffix or '(none)'}; use TIFF or PNG",
                              where=self.path)

    def raw_rows(self, y0: int, y1: int) -> np.ndarray:
        if self._tiff is not None:
            return self._tiff.rows(y0, y1)
        return self._array[y0:y1]

    def close(self):
        if self._tiff is not None:
            self._tiff.close()
            self._tiff = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _read_png(path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as im:
            if im.width * im.height > MAX_PNG_PIXELS:
                raise AppearError(f"PNG of {im.width} x {im.height} pixels is above the cap of "
                                  f"{MAX_PNG_PIXELS} pixels; use a TIFF", where=str(path))
            mode = im.mode
            if mode in ("I;16", "I;16B", "I;16L"):
                a = np.asarray(im, dtype=np.uint16)
            elif mode == "I":
                a = np.asarray(im)
                a = a.astype(np.uint16) if a.min() >= 0 and a.max() <= 65535 else a.astype(np.float32)
            elif mode in ("L", "RGB", "RGBA", "CMYK", "F", "LA"):
                a = np.asarray(im)
            elif mode == "P":
                a = np.asarray(im.convert("RGB"))
            else:
                raise AppearError(f"unsupported PNG mode {mode}", where=str(path))
    except AppearError:
        raise
    except Exception as exc:
        raise AppearError(f"not a readable PNG file ({exc})", where=str(path)) from None
    if a.ndim == 2:
        a = a[:, :, None]
    if mode in ("RGBA", "LA"):
        a = a[..., :-1]
    return np.ascontiguousarray(a)


class HeightSource(_Source):
    """A height map: ``rows`` gives float64 heights ``(h, width)`` in stored units.

    Parameters
    ----------
    path : path
        A one-channel TIFF or PNG.

    Raises
    ------
    AppearError
        A missing or unreadable file, or one with more than one channel.
    """

    def __init__(self, path):
        super().__init__(path)
        if self.channels != 1:
            self.close()
            raise AppearError(f"a height map has one channel, this image has {self.channels}",
                              where=self.path)

    def rows(self, y0, y1):
        """Heights of rows ``y0`` to ``y1`` (excluded).

        Parameters
        ----------
        y0, y1 : int
            The row range.

        Returns
        -------
        ndarray, shape (y1 - y0, width)
            float64, in stored height units.
        """
        return self.raw_rows(y0, y1)[..., 0].astype(np.float64)


class NormalSource(_Source):
    """A normal map (8/16-bit encoded or float components), OpenGL or DirectX.

    Parameters
    ----------
    path : path
        A TIFF or PNG of three (or more) channels.
    convention : {"opengl", "directx"}, optional
        The map's y axis (:func:`appear_cli.softproof.normals.decode_normal_map`).

    Raises
    ------
    AppearError
        A missing or unreadable file, fewer than three channels, or an unknown convention.
    """

    def __init__(self, path, convention: str = "opengl"):
        from appear_cli.softproof.normals import convention_sign

        super().__init__(path)
        convention_sign(convention)
        self.convention = convention
        if self.channels < 3:
            self.close()
            raise AppearError(f"a normal map has three channels, this image has {self.channels}",
                              where=self.path)

    def rows(self, y0, y1):
        """Unit normals decoded from the rows ``[y0, y1)``.

        Parameters
        ----------
        y0, y1 : int
            First row and the row after the last.

        Returns
        -------
        ndarray, shape (y1 - y0, width, 3)
            float32 unit vectors, OpenGL axes.

        Raises
        ------
        AppearError
            Stored normals that do not decode (naming the rows).
        """
        from appear_cli.softproof.normals import decode_normal_map

        return decode_normal_map(self.raw_rows(y0, y1), self.convention,
                                 where=f"{self.path} (rows {y0}-{y1 - 1})").astype(np.float32)


class ColourSource(_Source):
    """A colour map giving XYZ rows on the Y = 1 scale, relative to ``white`` (Y = 1).

    Parameters
    ----------
    path : path
        A float XYZ TIFF, or an 8/16-bit RGB or CMYK TIFF or PNG.
    white : array_like, shape (3,)
        The white the primaries were fitted under, Y = 1 scale (ICC colour maps are adapted
        to it from the PCS white D50, Bradford).
    profile : path, bytes or None, optional
        ICC profile of an RGB/CMYK map; None for the embedded one.
    xyz_scale : float or None, optional
        1 or 100 for a float map; None for the scale in its description (else 1).

    Raises
    ------
    AppearError
        A map of the wrong channel count, a profile for a float map, no profile for an
        RGB/CMYK one, or an XYZ scale other than 1 or 100.
    """

    def __init__(self, path, white, profile=None, xyz_scale: float | None = None):
        super().__init__(path)
        self.white = np.asarray(white, dtype=float)
        self._transform = None
        self.profile_source = None if profile is None else str(profile)
        try:
            if np.issubdtype(self.dtype, np.floating):
                if self.channels != 3:
                    raise AppearError(f"a float colour map holds XYZ in three channels; this one "
                                      f"has {self.channels}", where=self.path)
                if profile is not None:
                    raise AppearError("a float colour map is XYZ already; --colour-profile is for "
                                      "RGB or CMYK images", where=self.path)
                scale = xyz_scale if xyz_scale is not None else self.metadata.get("xyz_scale", 1.0)
                if scale not in (1, 100, 1.0, 100.0):
                    raise AppearError(f"XYZ scale must be 1 or 100, got {scale!r}", where=self.path)
                self._scale = float(scale)
            else:
                if profile is None:
                    profile = _embedded_profile(self.path)
                    self.profile_source = "embedded"
                if profile is None:
                    raise AppearError("an RGB or CMYK colour map needs its ICC profile "
                                      "(--colour-profile, or one embedded in the image)", where=self.path)
                if self.channels not in (3, 4):
                    raise AppearError(f"an RGB colour map has 3 channels and a CMYK one 4; this "
                                      f"one has {self.channels}", where=self.path)
                self._transform = _lab_transform(profile, "RGB" if self.channels == 3 else "CMYK")
        except BaseException:
            self.close()
            raise

    def rows(self, y0, y1):
        """XYZ of the pixel rows ``y0 <= y < y1``, Y = 1 scale, relative to ``white``.

        Parameters
        ----------
        y0, y1 : int
            As :meth:`HeightSource.rows`.

        Returns
        -------
        ndarray, shape (y1 - y0, width, 3)
            float64.

        Raises
        ------
        AppearError
            A non-finite value in a float map (naming its row and column).
        """
        a = self.raw_rows(y0, y1)
        if self._transform is None:
            xyz = a.astype(np.float64) / self._scale
            if not np.isfinite(xyz).all():
                r, c = np.argwhere(~np.isfinite(xyz).all(axis=-1))[0]
                raise AppearError(f"colour map has a non-finite value at row {y0 + r}, column {c}",
                                  where=self.path)
            return xyz
        return self._icc_rows(a)

    def _icc_rows(self, a):
        from appear_cli.io.tiff import to_unit_float

        unit = to_unit_float(a).reshape(-1, a.shape[-1])
        xyz = self._transform(unit).reshape(a.shape[:-1] + (3,))
        return _adapt(xyz, D50_XYZ, self.white)


def _embedded_profile(path) -> bytes | None:
    """The ICC profile embedded in a TIFF (tag 34675) or PNG (iCCP chunk), else None."""
    suffix = Path(path).suffix.lower()
    try:
        if suffix in (".tif", ".tiff"):
            import tifffile

            with tifffile.TiffFile(str(path)) as t:
                tag = t.pages.first.tags.get(34675)
                return None if tag is None else bytes(tag.value)
        from PIL import Image

        with Image.open(path) as im:
            return im.info.get("icc_profile")
    except Exception:
        return None


def _lab_transform(profile, mode):
    """Unit device values -> XYZ D50 through the profile (native CMM, float)."""
    from appear_cli.iccmax.cmm.embed import image_to_xyz

    where = "embedded ICC profile" if isinstance(profile, bytes) else str(profile)
    return image_to_xyz(profile, 3 if mode == "RGB" else 4, where)


def _adapt(xyz, src_white, dst_white):
    """Bradford adaptation of ``xyz`` from ``src_white`` to ``dst_white`` (identity if equal)."""
    if np.allclose(src_white / src_white[1], dst_white / dst_white[1], atol=1e-4):
        return xyz * (dst_white[1] / src_white[1])
    from appear_cli.colorimetry import adapt_bradford

    return adapt_bradford(xyz, src_white, dst_white)


def open_surface(height=None, normal_map=None, convention: str = "opengl"):
    """The relief source: a :class:`HeightSource` or a :class:`NormalSource` (exactly one).

    Parameters
    ----------
    height : path or None, optional
        A height map.
    normal_map : path or None, optional
        A normal map.
    convention : {"opengl", "directx"}, optional
        As :class:`NormalSource`.

    Returns
    -------
    HeightSource or NormalSource

    Raises
    ------
    AppearError
        Neither or both given.
    """
    if (height is None) == (normal_map is None):
        raise AppearError("give a height map or a normal map (one of them)")
    if height is not None:
        return HeightSource(height)
    return NormalSource(normal_map, convention)


def check_same_size(a, b) -> None:
    """Colour and relief maps must have the same pixel size.

    Parameters
    ----------
    a, b : ColourSource, HeightSource or NormalSource
        The two maps (``a`` named in the message's location).

    Raises
    ------
    AppearError
        Different sizes.
    """
    if (a.width, a.height) != (b.width, b.height):
        raise AppearError(f"colour map is {a.width} x {a.height} pixels but {b.path} is "
                          f"{b.width} x {b.height}; the maps must have the same size", where=a.path)


#: Rows per block when streaming (a 4000-pixel-wide block of 128 rows is about 0.5 M pixels).
DEFAULT_ROWS = 128
