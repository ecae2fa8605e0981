"""The 2.5D soft proof (seed 3.1.4, Article VIII, Fig. 3.1; 5.3, Fig. 5.1 and 5.2).

colour map + relief -> normals and slope angles -> AIB (slope-adjusted XYZ, then the Article V
interpolation of the primaries' BRDF parameters) -> appearance TIFF -> rendering through the
emitted MID and MVIS profiles (Article VI / VII) -> XYZ TIFF and sRGB preview. The entry point
is :func:`softproof`; the sections of this module, in pipeline order:

* **Input maps** (:class:`ColourSource`, :class:`HeightSource`, :class:`NormalSource`), read
  by row ranges: TIFF through :mod:`appear_cli.io.tiff`, PNG decoded whole by Pillow after a
  size check. A float TIFF with three samples is 0:45 XYZ (``xyz_scale`` 1 or 100); an 8/16-bit
  RGB or CMYK image is converted with its ICC profile (given, or embedded) by littleCMS
  (Pillow ImageCms) to CIELAB D50 in 8 bits, then to XYZ, Bradford-adapted to the white the
  primaries were fitted under. Colour rows come out as XYZ on the **Y = 1** scale. Heights
  are stored values in height units (GUIDE.md); normal maps per
  :func:`appear_cli.normals.decode_normal_map`.
* **Appearance build** (:func:`build_appearance`): streamed, normals with a one-row halo.
* **AIB** (:class:`AIB` exact and memoised by value, :class:`AIBTable` sampled): the
  BRDF area's slope adjustment (GUIDE.md decision for Article VIII) and interpolation.
* **Rendering** (:func:`render_appearance` with a :class:`ProfileRenderer` or a
  :class:`ModelRenderer`), previews (:class:`PngWriter`), sweeps and contact sheets.

Conventions (``docs/softproof.md``): x right, y up, z out of the print (OpenGL); directions
as (zenith, azimuth) degrees, azimuth from +x towards +y; rendered XYZ = cos(theta_i) x pi f_r
on the Y = 1 scale (a perfect diffuser lit at normal incidence gives Y = 1).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: Largest PNG decoded whole (pixels).
MAX_PNG_PIXELS = 64 << 20

D50_XYZ = np.array([0.96422, 1.0, 0.82521])  # ICC PCS white (Y = 1)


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
    """A height map: ``rows`` gives float64 heights ``(h, width)`` in stored units."""

    def __init__(self, path):
        super().__init__(path)
        if self.channels != 1:
            self.close()
            raise AppearError(f"a height map has one channel, this image has {self.channels}",
                              where=self.path)

    def rows(self, y0, y1):
        return self.raw_rows(y0, y1)[..., 0].astype(np.float64)


class NormalSource(_Source):
    """A normal map (8/16-bit encoded or float components), OpenGL or DirectX."""

    def __init__(self, path, convention: str = "opengl"):
        from appear_cli.normals import _convention_sign

        super().__init__(path)
        _convention_sign(convention)
        self.convention = convention
        if self.channels < 3:
            self.close()
            raise AppearError(f"a normal map has three channels, this image has {self.channels}",
                              where=self.path)

    def rows(self, y0, y1):
        from appear_cli.normals import decode_normal_map

        return decode_normal_map(self.raw_rows(y0, y1), self.convention,
                                 where=f"{self.path} (rows {y0}-{y1 - 1})").astype(np.float32)


class ColourSource(_Source):
    """A colour map giving XYZ rows on the Y = 1 scale, relative to ``white`` (Y = 1)."""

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
                    raise AppearError("a float colour map is XYZ already; --color-profile is for "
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
                                      "(--color-profile, or one embedded in the image)", where=self.path)
                if self.channels not in (3, 4):
                    raise AppearError(f"an RGB colour map has 3 channels and a CMYK one 4; this "
                                      f"one has {self.channels}", where=self.path)
                self._transform = _lab_transform(profile, "RGB" if self.channels == 3 else "CMYK")
        except BaseException:
            self.close()
            raise

    def rows(self, y0, y1):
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
        from PIL import Image, ImageCms

        from appear_cli.colorimetry import lab_to_xyz

        if a.dtype == np.uint16:
            a = (a.astype(np.uint32) * 255 + 32767) // 65535
        a = np.ascontiguousarray(a.astype(np.uint8))
        mode = "RGB" if a.shape[2] == 3 else "CMYK"
        im = Image.frombuffer(mode, (a.shape[1], a.shape[0]), a.tobytes(), "raw", mode, 0, 1)
        lab8 = np.asarray(ImageCms.applyTransform(im, self._transform))
        lab = np.empty(lab8.shape, dtype=np.float64)
        lab[..., 0] = lab8[..., 0] * (100.0 / 255.0)
        lab[..., 1:] = lab8[..., 1:].view(np.int8)
        xyz = lab_to_xyz(lab, D50_XYZ)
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
    import io

    from PIL import ImageCms

    where = "embedded ICC profile" if isinstance(profile, bytes) else str(profile)
    try:
        src = (ImageCms.ImageCmsProfile(io.BytesIO(profile)) if isinstance(profile, bytes)
               else ImageCms.getOpenProfile(str(profile)))
    except Exception as exc:
        raise AppearError(f"not a readable ICC profile ({exc})", where=where) from None
    try:
        return ImageCms.buildTransform(src, ImageCms.createProfile("LAB", 5000), mode, "LAB",
                                       renderingIntent=ImageCms.Intent.RELATIVE_COLORIMETRIC)
    except Exception as exc:
        raise AppearError(f"cannot build a {mode} to Lab transform with this profile ({exc})",
                          where=where) from None


def _adapt(xyz, src_white, dst_white):
    """Bradford adaptation of ``xyz`` from ``src_white`` to ``dst_white`` (identity if equal)."""
    if np.allclose(src_white / src_white[1], dst_white / dst_white[1], atol=1e-4):
        return xyz * (dst_white[1] / src_white[1])
    import colour

    return colour.chromatic_adaptation(xyz, src_white, dst_white, method="Von Kries",
                                       transform="Bradford")


def open_surface(height=None, normal_map=None, convention: str = "opengl"):
    """The relief source: a :class:`HeightSource` or a :class:`NormalSource` (exactly one)."""
    if (height is None) == (normal_map is None):
        raise AppearError("give a height map or a normal map (one of them)")
    if height is not None:
        return HeightSource(height)
    return NormalSource(normal_map, convention)


def check_same_size(a, b) -> None:
    """Colour and relief maps must have the same pixel size."""
    if (a.width, a.height) != (b.width, b.height):
        raise AppearError(f"colour map is {a.width} x {a.height} pixels but {b.path} is "
                          f"{b.width} x {b.height}; the maps must have the same size", where=a.path)


def path_list(*paths) -> tuple:
    """Input paths that exist (for atomic_output's refusal to overwrite an input)."""
    return tuple(os.fspath(p) for p in paths if p is not None)


# --- the appearance image from colour + relief (AIB path, seed 3.1.4, Fig. 3.1) --------------

#: Rows per block when streaming (a 4000-pixel-wide block of 128 rows is about 0.5 M pixels).
DEFAULT_ROWS = 128


@dataclass(frozen=True)
class AppearanceSummary:
    """What :func:`build_appearance` did: sizes, slope statistics, the output path."""

    path: str
    width: int
    height: int
    model: str
    parameters: tuple
    slope_min: float
    slope_max: float
    slope_mean: float
    aib_evaluations: int

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def surface_normals(surface, scale: float | None, rows: int = DEFAULT_ROWS):
    """Yield ``(y0, normals (h, w, 3) float32)`` from a height or normal source, streamed.

    A height map needs ``scale = height_unit / pixel_pitch``; its normals are computed with a
    one-row halo (:func:`appear_cli.normals.normals_from_blocks`).
    """
    from appear_cli.normals import normals_from_blocks

    if isinstance(surface, HeightSource):
        if scale is None:
            raise AppearError("a height map needs the pixel pitch and the height unit "
                              "(--pitch, --height-unit)", where=surface.path)
        blocks = ((y0, surface.rows(y0, min(y0 + rows, surface.height)))
                  for y0 in range(0, surface.height, rows))
        yield from normals_from_blocks(blocks, scale, where=surface.path)
    else:
        for y0 in range(0, surface.height, rows):
            yield y0, surface.rows(y0, min(y0 + rows, surface.height))


def build_appearance(colour: ColourSource, surface, out_path, aib, scale: float | None = None,
                     rows: int = DEFAULT_ROWS, inputs: tuple = (), quiet: bool = True,
                     extra_metadata: dict | None = None, normals_out=None,
                     normals_convention: str = "opengl") -> AppearanceSummary:
    """Stream colour and relief maps into an appearance TIFF (seed 3.1.4, Fig. 3.1).

    Per pixel: the normal (from the height map, or the normal map), its slope angle
    ``acos(N_z)``, then ``aib(xyz_Y1 (n, 3), slope_deg (n,)) -> params (n, P)``: the AIB
    step (slope-adjusted XYZ, then interpolated BRDF parameters), see :class:`AIB`.
    ``normals_out`` also writes the normals as a normal map (16-bit TIFF streamed, or 8-bit
    PNG) in ``normals_convention``.
    """
    from appear_cli.io.appearance import AppearanceWriter, appearance_metadata
    from appear_cli.normals import slope_angle
    from appear_cli.progress import Progress

    check_same_size(colour, surface)
    meta = appearance_metadata(aib.model.name, aib.model.parameters, aib.white, aib.illuminant,
                               **(extra_metadata or {}))
    s_min, s_max, s_sum, n = np.inf, -np.inf, 0.0, 0
    nmap = _NormalMapOut(normals_out, colour.width, colour.height, normals_convention, inputs)
    with Progress("appearance image (rows)", total=colour.height, quiet=quiet) as prog, \
            AppearanceWriter(out_path, colour.width, colour.height, meta, inputs=inputs) as out, nmap:
        for y0, normals in surface_normals(surface, scale, rows):
            h = normals.shape[0]
            xyz = colour.rows(y0, y0 + h)
            slope = slope_angle(normals)
            params = aib(xyz.reshape(-1, 3), slope.reshape(-1)).reshape(h, colour.width, -1)
            out.write(params, normals)
            nmap.write(y0, normals)
            s_min, s_max = min(s_min, float(slope.min())), max(s_max, float(slope.max()))
            s_sum += float(slope.sum())
            n += slope.size
            prog.advance(h)
    return AppearanceSummary(str(out_path), colour.width, colour.height, aib.model.name,
                             tuple(aib.model.parameters), s_min, s_max, s_sum / n,
                             aib.distinct_evaluated)


class _NormalMapOut:
    """Optional normal-map output: 16-bit TIFF written block by block, or an 8-bit PNG."""

    def __init__(self, path, width, height, convention, inputs):
        from appear_cli.normals import _convention_sign

        _convention_sign(convention)
        self.path, self.convention, self.inputs = path, convention, inputs
        self._tiff = self._png = None
        if path is None:
            return
        suffix = Path(path).suffix.lower()
        if suffix in (".tif", ".tiff"):
            from appear_cli.io.tiff import TiffWriter

            self._tiff = TiffWriter(path, width, height, 3, np.uint16, inputs=inputs,
                                    metadata={"format": "appear-normal-map", "convention": convention})
        elif suffix == ".png":
            self._png = PngWriter(path, width, height, inputs)
        else:
            raise AppearError("a normal map is written as .tif (16-bit) or .png (8-bit)", where=str(path))

    def __enter__(self):
        for w in (self._tiff, self._png):
            if w is not None:
                w.__enter__()
        return self

    def write(self, y0, normals):
        from appear_cli.normals import encode_normal_map

        if self._tiff is not None:
            self._tiff.write(encode_normal_map(normals, np.uint16, self.convention))
        elif self._png is not None:
            self._png.write(encode_normal_map(normals, np.uint8, self.convention))

    def __exit__(self, *exc):
        for w in (self._tiff, self._png):
            if w is not None:
                return w.__exit__(*exc)
        return False


# --- rendering (Article VI / VII: MID -> MCS -> MVIS with light and view at run time) -------

def parse_direction(text, what: str = "direction") -> tuple:
    """``"45,0"`` -> (zenith, azimuth) in degrees; zenith in [0, 90), azimuth any."""
    if isinstance(text, (tuple, list)):
        parts = list(text)
    else:
        parts = [p for p in str(text).replace(" ", "").split(",") if p != ""]
    try:
        vals = [float(p) for p in parts]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != 2 or not all(np.isfinite(vals)):
        raise AppearError(f"{what} {text!r}: expected ZENITH,AZIMUTH in degrees, e.g. 45,0")
    if not 0.0 <= vals[0] < 90.0:
        raise AppearError(f"{what} {text!r}: zenith must be in [0, 90) degrees")
    return float(vals[0]), float(vals[1])


def direction_vector(zenith: float, azimuth: float) -> np.ndarray:
    """Unit vector of a direction (degrees): ``(sin z cos a, sin z sin a, cos z)``.

    Azimuth runs from +x (image right) towards +y (image up), as in
    :func:`appear_cli.brdf.geometry.vectors_3d`; a light at azimuth 180 and a view at
    azimuth 0 are the in-plane geometry of the flat workflow (incidence tI, view tR).
    """
    z, a = np.radians(zenith), np.radians(azimuth)
    return np.array([np.sin(z) * np.cos(a), np.sin(z) * np.sin(a), np.cos(z)])


def render_model(model, params, normals, light, view, white) -> np.ndarray:
    """Rendered XYZ (Y = 1 scale) by direct evaluation of the BRDF model (the reference).

    ``XYZ_c = (N.L) * rf_c(params, L, V, N)``: the reflectance factor ``pi f_r`` (with the
    light's white on the specular term, GUIDE.md) times the irradiance of a unit light,
    ``cos theta_i`` (GUIDE.md: a soft proof multiplies the BRDF by E cos theta_i). Shadowed
    pixels (N.L <= 0 or N.V <= 0) are black. ``light``/``view``: (zenith, azimuth) degrees.
    """
    L = direction_vector(*light)
    V = direction_vector(*view)
    N = np.asarray(normals, dtype=np.float64)
    rf = model.evaluate(np.asarray(params, dtype=np.float64), L, V, N, white)
    cos_i = np.maximum(N @ L, 0.0)
    return rf * cos_i[..., None]


@dataclass
class RenderSummary:
    """One rendered image: geometry, outputs, clipped fraction of the preview, Y range."""

    light: tuple
    view: tuple
    xyz_path: str | None
    png_path: str | None
    clipped_fraction: float | None
    y_min: float
    y_max: float
    y_mean: float
    engine: str

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()
                if k != "thumbnail"}


def preview_rgb8(xyz, white) -> tuple:
    """8-bit sRGB preview (adapted from ``white`` to D65) and the clipped pixel count."""
    from appear_cli.colorimetry import xyz_to_srgb

    rgb, frac = xyz_to_srgb(xyz, white)
    return np.rint(rgb * 255.0).astype(np.uint8), frac


class PngWriter:
    """Write an 8-bit RGB PNG row block by row block (no whole image in memory), atomically.

    Rows are filtered with PNG's "Sub" filter and deflated as they come (zlib level 6); the
    bytes depend only on the pixels. A thumbnail (every ``step``-th row and column, at most
    ``thumb_side`` pixels a side) is kept for contact sheets.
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

    def write(self, rgb8: np.ndarray) -> None:
        """Append rows ``(h, width, 3)`` uint8."""
        a = np.ascontiguousarray(rgb8, dtype=np.uint8)
        if a.ndim != 3 or a.shape[1:] != (self.width, 3) or self.rows_written + a.shape[0] > self.height:
            raise ValueError(f"block {a.shape} does not fit a {self.width} x {self.height} RGB image")
        y0 = self.rows_written
        sel = np.arange(-(-y0 // self.step) * self.step, y0 + a.shape[0], self.step)
        self.thumb[sel // self.step] = a[sel - y0, ::self.step]
        flat = a.reshape(a.shape[0], -1)
        sub = flat.copy()
        sub[:, 3:] -= flat[:, :-3]                       # Sub filter: byte minus the byte 3 left
        lines = np.empty((a.shape[0], flat.shape[1] + 1), np.uint8)
        lines[:, 0] = 1
        lines[:, 1:] = sub
        data = self._z.compress(lines.tobytes())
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


def write_png(path, rgb8: np.ndarray, inputs: tuple = ()) -> None:
    """Write a whole 8-bit RGB array as PNG atomically (see :class:`PngWriter`)."""
    rgb8 = np.asarray(rgb8)
    with PngWriter(path, rgb8.shape[1], rgb8.shape[0], inputs) as w:
        for y0 in range(0, rgb8.shape[0], 256):
            w.write(rgb8[y0:y0 + 256])


class ModelRenderer:
    """Render blocks by evaluating the BRDF model in Python (:func:`render_model`)."""

    engine = "model"

    def __init__(self, model, white):
        self.model = model
        self.white = np.asarray(white, dtype=float)

    def __call__(self, params, normals, light, view):
        return render_model(self.model, params, normals, light, view, self.white)


def render_appearance(appearance_path, light, view, renderer=None, xyz_out=None, png_out=None,
                      rows: int = DEFAULT_ROWS, quiet: bool = True, inputs: tuple = ()) -> RenderSummary:
    """Render an appearance TIFF for one light and view direction, streamed by row blocks.

    ``renderer(params, normals, light, view) -> XYZ (Y = 1)``: a :class:`ProfileRenderer` (the
    emitted MID and MVIS profiles run by our engine) or a :class:`ModelRenderer` (direct
    model evaluation); see :func:`make_renderer`. Writes a float32 XYZ TIFF
    (``xyz_out``, Y = 1 scale, description ``{"format": "appear-xyz", ...}``) and an 8-bit sRGB
    PNG preview adapted to D65 (``png_out``); either may be None.
    """
    from appear_cli.io.appearance import open_appearance
    from appear_cli.io.tiff import TiffWriter
    from appear_cli.progress import Progress

    light, view = parse_direction(light, "light"), parse_direction(view, "view")
    inputs = tuple(inputs) + (str(appearance_path),)
    with open_appearance(appearance_path) as src:
        white = np.asarray(src.info.white)
        if renderer is None:
            raise ValueError("render_appearance needs a renderer")
        meta = {"format": "appear-xyz", "version": 1, "xyz_scale": 1.0, "white": list(white),
                "illuminant": src.info.illuminant, "model": src.info.model,
                "light": list(light), "view": list(view), "engine": renderer.engine}
        preview = PngWriter(png_out, src.width, src.height, inputs) if png_out is not None else None
        clipped = 0.0
        y_min, y_max, y_sum = np.inf, -np.inf, 0.0
        writer = (TiffWriter(xyz_out, src.width, src.height, 3, np.float32, metadata=meta,
                             inputs=inputs) if xyz_out is not None else None)
        with Progress(f"rendering light {light[0]:g},{light[1]:g}", total=src.height,
                      quiet=quiet) as prog:
            if writer is not None:
                writer.__enter__()
            if preview is not None:
                preview.__enter__()
            try:
                for y0, params, normals in src.blocks(rows=rows):
                    xyz = np.asarray(renderer(params, normals, light, view), dtype=np.float64)
                    if writer is not None:
                        writer.write(xyz.astype(np.float32))
                    if preview is not None:
                        rgb8, frac = preview_rgb8(xyz, white)
                        preview.write(rgb8)
                        clipped += frac * xyz.shape[0]
                    Y = xyz[..., 1]
                    y_min, y_max = min(y_min, float(Y.min())), max(y_max, float(Y.max()))
                    y_sum += float(Y.sum())
                    prog.advance(xyz.shape[0])
            except BaseException as exc:
                if writer is not None:
                    writer.__exit__(type(exc), exc, None)
                if preview is not None:
                    preview.__exit__(type(exc), exc, None)
                raise
            if writer is not None:
                writer.__exit__(None, None, None)
            if preview is not None:
                preview.__exit__(None, None, None)
        n = src.height * src.width
    summary = RenderSummary(light, view, None if xyz_out is None else str(xyz_out),
                         None if png_out is None else str(png_out),
                         clipped / src.height if preview is not None else None,
                         y_min, y_max, y_sum / n, renderer.engine)
    summary.thumbnail = None if preview is None else preview.thumb
    return summary


def parse_sweep(text) -> list:
    """``"0:60:15"`` -> light zeniths [0, 15, 30, 45, 60] (degrees, end included)."""
    try:
        start, stop, step = (float(p) for p in str(text).split(":"))
    except ValueError:
        raise AppearError(f"sweep {text!r}: expected START:STOP:STEP in degrees, e.g. 0:60:15")
    if step <= 0 or stop < start:
        raise AppearError(f"sweep {text!r}: need STEP > 0 and STOP >= START")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    if n > 100:
        raise AppearError(f"sweep {text!r}: {n} images; at most 100")
    values = [start + k * step for k in range(n)]
    for v in values:
        parse_direction((v, 0.0), "sweep light")
    return [float(np.round(v, 9)) for v in values]


def contact_sheet(path, images, titles, heading: str = "", inputs: tuple = (),
                  max_side: int = 480) -> None:
    """A PNG grid of preview images (8-bit RGB arrays) with a title under each (matplotlib Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from appear_cli.fileio import atomic_output

    n = len(images)
    cols = min(n, 3)
    rows = -(-n // cols)
    h, w = images[0].shape[:2]
    step = max(1, int(np.ceil(max(h, w) / max_side)))
    aspect = h / w
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.6 * aspect * rows + 0.9),
                             squeeze=False, facecolor="#c8c8c8")   # grey: clipped white stays visible
    for k, ax in enumerate(axes.ravel()):
        if k < n:
            ax.imshow(images[k][::step, ::step], interpolation="nearest")
            ax.set_title(titles[k], fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_color("black")
        else:
            ax.set_axis_off()
    if heading:
        fig.suptitle(heading, fontsize=11)
    fig.tight_layout()
    with atomic_output(path, inputs) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)


# --- the whole soft proof ---------------------------------------------------------------------

ENGINES = ("profiles", "model")
AIB_METHODS = ("auto", "exact", "table")


def _sweep_name(base: Path, zenith: float) -> Path:
    tag = f"{zenith:g}".replace(".", "p").replace("-", "m")
    return base.with_name(f"{base.stem}_L{tag}{base.suffix}")


def softproof(color, primaries, out_png, height=None, normal_map=None, normal_convention="opengl",
              pitch=None, height_unit=None, slopes=None, color_profile=None, xyz_scale=None,
              light="45,0", view="0,0", sweep=None, appearance_out=None, xyz_out=None,
              engine: str = "profiles", profile_dir=None, rows: int = DEFAULT_ROWS,
              aib_method: str = "auto", aib_points: int = 33, normals_out=None,
              quiet: bool = True) -> dict:
    """The 2.5D soft proof end to end (seed 3.1.4, Fig. 3.1; 5.3, Fig. 5.2).

    colour map + (height map with ``pitch`` and ``height_unit``, or a normal map) ->
    normals and slope angles -> AIB (:class:`AIB`: slope-adjusted XYZ, interpolated BRDF
    parameters of the ``primaries`` fit file) -> appearance TIFF -> rendering for the
    ``light`` and ``view`` directions ("zenith,azimuth" in degrees) through the emitted MID and
    MVIS profiles run by our engine (``engine="profiles"``) or by direct model evaluation
    (``engine="model"``) -> sRGB PNG preview (D65) and optionally an XYZ TIFF (Y = 1).

    ``aib_method``: ``"exact"`` evaluates the AIB once per distinct (colour, slope) value,
    ``"table"`` samples it on an :class:`AIBTable` of ``aib_points`` nodes a side, ``"auto"``
    takes ``exact`` for colour maps of at most :data:`AUTO_MAX_COLOURS` colours (charts,
    patches) and ``table`` otherwise (continuous-tone images); the table's agreement with the
    exact path on a sample of pixels is reported.

    ``sweep="0:60:15"`` renders one image per light zenith (azimuth of ``light``) named
    ``<out>_L<zenith>.png`` and a contact sheet ``<out>_sheet.png``. Returns a summary
    dict (also what the command prints).
    """
    import tempfile

    from appear_cli.normals import height_scale

    if engine not in ENGINES:
        raise AppearError(f"unknown rendering engine {engine!r}; use {' or '.join(ENGINES)}")
    if aib_method not in AIB_METHODS:
        raise AppearError(f"unknown AIB method {aib_method!r}; use {', '.join(AIB_METHODS)}")
    out_png = Path(out_png)
    light = parse_direction(light, "light")
    view = parse_direction(view, "view")
    zeniths = parse_sweep(sweep) if sweep else None
    scale = None
    if height is not None:
        if pitch is None or height_unit is None:
            raise AppearError("a height map needs --pitch and --height-unit (e.g. --pitch 0.1mm "
                              "--height-unit 1um)", where=str(height))
        scale = height_scale(pitch, height_unit)
    inputs = path_list(color, height, normal_map, primaries, slopes, color_profile)
    aib = AIB.from_files(primaries, slopes)
    summary = {"inputs": {"color": str(color), "height": None if height is None else str(height),
                          "normal_map": None if normal_map is None else str(normal_map),
                          "primaries": str(primaries), "slopes": None if slopes is None else str(slopes)},
               "model": aib.model.name, "engine": engine, "height_scale": scale}
    with tempfile.TemporaryDirectory(prefix="appear-softproof-") as tmp:
        app_path = Path(appearance_out) if appearance_out else Path(tmp) / "appearance.tif"
        with ColourSource(color, aib.white, color_profile, xyz_scale) as colour, \
                open_surface(height, normal_map, normal_convention) as surface:
            check_same_size(colour, surface)
            method, n_colours = aib_method, None
            if method == "auto":
                n_colours = count_colours(colour, AUTO_MAX_COLOURS, rows)
                method = "exact" if n_colours <= AUTO_MAX_COLOURS else "table"
            step = aib if method == "exact" else AIBTable(aib, aib_points)
            summary["aib"] = {"method": method, "colours_counted": n_colours,
                              "slope_adjusted": slopes is not None}
            if method == "table":
                summary["aib"]["check"] = step.check(*_sample_pixels(colour, surface, scale, rows))
            summary["appearance"] = build_appearance(
                colour, surface, app_path, step, scale=scale, rows=rows, inputs=inputs,
                quiet=quiet, extra_metadata={"pitch_mm": None if pitch is None else _mm(pitch),
                                             "source": Path(str(color)).name},
                normals_out=normals_out, normals_convention=normal_convention).to_dict()
        if appearance_out is None:
            summary["appearance"]["path"] = None
        renderer = make_renderer(engine, aib, Path(profile_dir) if profile_dir else Path(tmp), inputs)
        summary["profiles"] = getattr(renderer, "profiles", None)
        if zeniths is None:
            r = render_appearance(app_path, light, view, renderer, xyz_out=xyz_out, png_out=out_png,
                                  rows=rows, quiet=quiet, inputs=inputs)
            summary["renders"] = [r.to_dict()]
        else:
            renders, images = [], []
            for z in zeniths:
                png = _sweep_name(out_png, z)
                xyz = _sweep_name(Path(xyz_out), z) if xyz_out else None
                r = render_appearance(app_path, (z, light[1]), view, renderer, xyz_out=xyz,
                                      png_out=png, rows=rows, quiet=quiet, inputs=inputs)
                renders.append(r.to_dict())
                images.append(r.thumbnail)
            sheet = out_png.with_name(f"{out_png.stem}_sheet.png")
            contact_sheet(sheet, images,
                          [f"light {z:g}°, azimuth {light[1]:g}°  (clipped {100 * r['clipped_fraction']:.1f}%)"
                           for z, r in zip(zeniths, renders)],
                          heading=f"{Path(str(color)).name}: light sweep, view {view[0]:g},{view[1]:g}",
                          inputs=inputs)
            summary["renders"] = renders
            summary["contact_sheet"] = str(sheet)
        if engine == "profiles":
            summary["mid_encoding"] = renderer.encoding
            summary["mid_clipped_samples"] = renderer.clipped_samples
    return summary


def _mm(value) -> float:
    from appear_cli.normals import parse_length

    return parse_length(value) if isinstance(value, str) else float(value)


def make_renderer(engine: str, aib, profile_dir: Path, inputs=()):
    """The renderer of ``engine``: :class:`ProfileRenderer` (emits and loads MID + MVIS) or model."""
    if engine == "model":
        return ModelRenderer(aib.model, aib.white)
    return ProfileRenderer.emit(aib.fit, profile_dir, inputs)


# --- AIB: slope-adjusted XYZ, then interpolated BRDF parameters (Article VIII, Table 3.2) ---

#: Quantum of the flat XYZ (Y = 100 scale) and of the slope angle (degrees) under which two
#: pixels share their AIB parameters. 1e-4 in XYZ is far below a just-noticeable difference
#: (Delta E00 ~ 1e-3); 0.05 degree of slope changes the slope-adjusted XYZ by < 1e-3.
XYZ_QUANTUM = 1e-4
SLOPE_QUANTUM = 0.05


class AIB:
    """Per-pixel BRDF parameters from flat XYZ and slope angle (seed 3.1.4, Fig. 3.1).

    ``adjust(xyz100 (n, 3), slope_deg (n,)) -> xyz100`` is the slope adjustment (GUIDE.md
    decision for Article VIII, in :mod:`appear_cli.brdf.slope`), ``interpolate(xyz100) ->
    params (n, P)`` the Article V interpolation over the primaries
    (:mod:`appear_cli.brdf.interpolate`). Without slopes (``adjust=None``) this is the IB path.

    Pixels are grouped by value (flat XYZ to :data:`XYZ_QUANTUM`, slope to
    :data:`SLOPE_QUANTUM`) and each distinct value is evaluated once; results are memoised by
    value across blocks (``distinct_evaluated`` counts them).
    """

    def __init__(self, model, white, illuminant, interpolate, adjust=None, max_cache: int = 2_000_000,
                 fit: dict | None = None):
        self.model = model
        self.fit = fit
        self.white = np.asarray(white, dtype=float)
        self.illuminant = str(illuminant)
        self._interpolate = interpolate
        self._adjust = adjust
        self._keys = None      # memo: sorted 16-byte keys (quantised X, Y, Z, slope)
        self._values = None    # and their parameters
        self._max_cache = int(max_cache)
        self.distinct_evaluated = 0
        self.method = "exact"
        self.slope_range = None         # measured slopes (min, max), degrees, when adjusting
        self.xyz_primaries = None       # (K, 3) 45:0 XYZ of the primaries, Y = 100

    @classmethod
    def from_files(cls, primaries, slopes=None) -> "AIB":
        """The AIB of a fit file of the primaries (``appear fit-brdf``) and a slopes file."""
        import json

        def load(path, what):
            try:
                with open(path, encoding="utf-8") as fh:
                    return json.load(fh)
            except FileNotFoundError:
                raise AppearError(f"{what} file not found", where=str(path)) from None
            except (OSError, ValueError) as exc:
                raise AppearError(f"not a readable JSON {what} file ({exc})", where=str(path)) from None

        prim = load(primaries, "primaries") if not isinstance(primaries, dict) else primaries
        slo = None
        if slopes is not None:
            slo = load(slopes, "slopes") if not isinstance(slopes, dict) else slopes
        return cls.from_dicts(prim, slo, where=None if isinstance(primaries, dict) else str(primaries),
                              slopes_where=None if slopes is None or isinstance(slopes, dict) else str(slopes))

    @classmethod
    def from_dicts(cls, primaries: dict, slopes: dict | None = None, where=None, slopes_where=None) -> "AIB":
        from appear_cli.brdf import interpolate as interp_mod
        from appear_cli.brdf import slope as slope_mod
        from appear_cli.brdf.models import get_model

        if not isinstance(primaries, dict) or "model" not in primaries or "samples" not in primaries:
            raise AppearError("not a BRDF fit file of the primaries (needs 'model' and 'samples')",
                              where=where)
        model = get_model(primaries["model"])
        white = primaries.get("white", (0.9642, 1.0, 0.8249))
        interpolator = interp_mod.Interpolator.from_fit(primaries, where=where)
        adjust = None
        if slopes is not None:
            adjuster = slope_mod.SlopeAdjustment.from_dict(slopes, where=slopes_where)
            adjust = adjuster.adjust
        aib = cls(model, white, primaries.get("illuminant", "D50"), interpolator.interpolate, adjust,
                  fit=primaries)
        aib.slope_range = None if slopes is None else (float(adjuster.slopes[0]), float(adjuster.slopes[-1]))
        aib.xyz_primaries = interpolator.xyz
        return aib

    def __call__(self, xyz_y1, slope_deg) -> np.ndarray:
        xyz100 = np.asarray(xyz_y1, dtype=np.float64) * 100.0
        slope = np.asarray(slope_deg, dtype=np.float64)
        keys = np.empty((xyz100.shape[0], 4), dtype=np.int32)
        keys[:, :3] = np.rint(np.clip(xyz100, -1e5, 1e5) / XYZ_QUANTUM)
        keys[:, 3] = np.rint(slope / SLOPE_QUANTUM) if self._adjust is not None else 0
        void = np.ascontiguousarray(keys).view(np.dtype((np.void, 16))).ravel()
        uniq, inverse = np.unique(void, return_inverse=True)
        inverse = inverse.reshape(-1)
        out = np.empty((uniq.shape[0], self.model.n_parameters))
        # memoised values: sorted keys and their parameters (searchsorted, no Python loop)
        hit = np.zeros(uniq.shape[0], dtype=bool)
        if self._keys is not None and len(self._keys):
            pos = np.minimum(np.searchsorted(self._keys, uniq), len(self._keys) - 1)
            hit = self._keys[pos] == uniq
            out[hit] = self._values[pos[hit]]
        todo = np.flatnonzero(~hit)
        if len(todo):
            sel = uniq[todo].view(np.int32).reshape(-1, 4)
            flat = sel[:, :3] * XYZ_QUANTUM
            adjusted = flat if self._adjust is None else self._adjust(flat, sel[:, 3] * SLOPE_QUANTUM)
            params = np.asarray(self._interpolate(adjusted), dtype=np.float64)
            out[todo] = params
            self.distinct_evaluated += len(todo)
            self._remember(uniq[todo], params)
        return out[inverse]

    def _remember(self, keys, values) -> None:
        if self._keys is None:
            self._keys, self._values = keys[:0], np.empty((0, values.shape[1]))
        if len(self._keys) + len(keys) > self._max_cache:
            return
        # ``keys`` come sorted (np.unique) and are new: insert them in order, no re-sort
        pos = np.searchsorted(self._keys, keys)
        self._keys = np.insert(self._keys, pos, keys)
        self._values = np.insert(self._values, pos, values, axis=0)


class AIBTable:
    """The AIB sampled on a table, for images with many distinct colours (Article V suggests a
    lookup table for the same purpose): flat X, Y, Z on nodes spaced by the cube root (as L*
    is) up to 1.1 x the brightest primary, and the slope angle every ``slope_step`` degrees
    over the measured slopes (the adjustment clamps beyond them); parameters in between by
    quadrilinear interpolation. Beyond the table the flat XYZ is clamped. ``check`` compares
    it with the exact path.
    """

    method = "table"

    def __init__(self, aib: AIB, points: int = 33, slope_step: float = 5.0):
        if not 2 <= int(points) <= 65:
            raise AppearError(f"AIB table points must be 2..65, got {points}")
        self.exact = aib
        self.model, self.white, self.illuminant, self.fit = aib.model, aib.white, aib.illuminant, aib.fit
        self.g = int(points)
        prim = aib.xyz_primaries if aib.xyz_primaries is not None else 100.0 * aib.white[None, :]
        self.xyz_max = 1.1 * np.max(np.asarray(prim, dtype=float), axis=0)
        if aib._adjust is not None and aib.slope_range is not None:
            lo, hi = aib.slope_range
            n = max(2, int(np.ceil((hi - lo) / float(slope_step))) + 1)
            self.slopes = np.linspace(lo, hi, n)
        else:
            self.slopes = np.zeros(1)
        t = (np.arange(self.g) / (self.g - 1.0)) ** 3
        nodes = t[:, None] * self.xyz_max[None, :]                       # (g, 3)
        X, Y, Z, S = np.meshgrid(nodes[:, 0], nodes[:, 1], nodes[:, 2], self.slopes, indexing="ij")
        flat = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)
        adjusted = flat if aib._adjust is None else aib._adjust(flat, S.ravel())
        self.table = np.asarray(aib._interpolate(adjusted), dtype=np.float64)   # (g^3 S, P)
        self.distinct_evaluated = len(self.table)
        self._pairs = None

    def __call__(self, xyz_y1, slope_deg) -> np.ndarray:
        g, ns = self.g, len(self.slopes)
        P = self.table.shape[1]
        if self._pairs is None:
            # each row holds the parameters at two neighbouring slope nodes: 8 gathers, not 16
            t = self.table.reshape(g * g * g, ns, P)
            t2 = np.concatenate([t[:, :-1], t[:, 1:]], axis=2) if ns > 1 else np.concatenate([t, t], axis=2)
            self._pairs = np.ascontiguousarray(t2.reshape(-1, 2 * P), dtype=np.float32)
        nsp = max(ns - 1, 1)
        u = np.cbrt(np.clip(np.asarray(xyz_y1, dtype=np.float64) * 100.0 / self.xyz_max, 0.0, 1.0)) * (g - 1)
        i0 = np.minimum(u.astype(np.int64), g - 2)
        f = (u - i0).astype(np.float32)
        if ns > 1:
            v = (np.clip(np.asarray(slope_deg, dtype=np.float64), self.slopes[0], self.slopes[-1])
                 - self.slopes[0]) / (self.slopes[1] - self.slopes[0])
            j0 = np.minimum(v.astype(np.int64), ns - 2)
            fs = (v - j0).astype(np.float32)[:, None]
        else:
            j0 = np.zeros(u.shape[0], np.int64)
            fs = np.zeros((u.shape[0], 1), np.float32)
        origin = ((i0[:, 0] * g + i0[:, 1]) * g + i0[:, 2]) * nsp + j0
        out = np.zeros((u.shape[0], P), dtype=np.float32)
        g1 = 1.0 - f
        for dx in (0, 1):
            wx = f[:, 0] if dx else g1[:, 0]
            for dy in (0, 1):
                wxy = wx * (f[:, 1] if dy else g1[:, 1])
                for dz in (0, 1):
                    w = (wxy * (f[:, 2] if dz else g1[:, 2]))[:, None]
                    pair = self._pairs[origin + ((dx * g + dy) * g + dz) * nsp]
                    out += w * (pair[:, :P] + fs * (pair[:, P:] - pair[:, :P]))
        return out.astype(np.float64)

    def check(self, xyz_y1, slope_deg) -> dict:
        """Table against the exact AIB on the given pixels: Delta E00 of the 45:0 colour."""
        from appear_cli.colorimetry import delta_e_xyz

        a = self(xyz_y1, slope_deg)
        b = self.exact(xyz_y1, slope_deg)
        up = np.array([0.0, 0.0, 1.0])
        ya = render_model(self.model, a, up, (45.0, 180.0), (0.0, 0.0), self.white)
        yb = render_model(self.model, b, up, (45.0, 180.0), (0.0, 0.0), self.white)
        de = delta_e_xyz(ya * 100, yb * 100, self.white * 100, "de00")
        return {"points": self.g, "slopes": [float(x) for x in self.slopes], "n": int(len(de)),
                "de00_mean": float(np.mean(de)), "de00_p95": float(np.percentile(de, 95)),
                "de00_max": float(np.max(de))}


#: ``aib="auto"`` uses the exact path up to this many distinct colours in the colour map.
AUTO_MAX_COLOURS = 4096


def count_colours(colour: ColourSource, cap: int = AUTO_MAX_COLOURS, rows: int = DEFAULT_ROWS) -> int:
    """Distinct pixel values of a colour map, counting stops above ``cap`` (returns cap + 1)."""
    seen = None
    for y0 in range(0, colour.height, rows):
        raw = np.ascontiguousarray(colour.raw_rows(y0, min(y0 + rows, colour.height)))
        v = raw.reshape(-1, raw.shape[-1]).view(np.dtype((np.void, raw.dtype.itemsize * raw.shape[-1]))).ravel()
        u = np.unique(v)
        seen = u if seen is None else np.union1d(seen, u)
        if len(seen) > cap:
            return cap + 1
    return 0 if seen is None else int(len(seen))


def _sample_pixels(colour: ColourSource, surface, scale, rows, n: int = 4096):
    """A deterministic sample of (flat XYZ, slope) pairs from the first block (for checks)."""
    from appear_cli.normals import slope_angle

    y0, normals = next(iter(surface_normals(surface, scale, rows)))
    xyz = colour.rows(y0, y0 + normals.shape[0]).reshape(-1, 3)
    slope = slope_angle(normals).reshape(-1)
    step = max(1, len(slope) // n)
    return xyz[::step], slope[::step]


class ProfileRenderer:
    """Render blocks through an emitted MID profile (A2M0: appearance channels -> MCS) and an
    MVIS profile with per-pixel normals (M2B0: MCS -> XYZ, env ``lZ, lA, vZ, vA``), linked by
    the project's CMM (:class:`appear_cli.iccmax.cmm.Chain`: MCS channels matched by name)
    and run by its engine (Article VI / VII workflow, seed Fig. 3.2 and 5.1).

    ``encoding="unit"`` (default) is what a reference CMM can carry: device and MCS values
    live in [0, 1], so each appearance sample enters as ``(v - lo) / (hi - lo)`` over the
    model's parameter bounds (normals over [-1, 1]), clipped to [0, 1] like the reference
    clips device data (the count of clipped samples is kept in ``clipped_samples``), and the
    MVIS profile decodes it. ``encoding="raw"`` passes the stored floats unclipped (the MID's
    raw encoding, through the chain's internal path). The output is XYZ on the Y = 1 scale.
    """

    engine = "profiles"

    def __init__(self, mid_path, mvis_path, lo=None, hi=None):
        from appear_cli.iccmax.profile import load_profile

        self.profiles = {"mid": str(mid_path), "mvis": str(mvis_path)}
        self._mid, self._mvis = load_profile(mid_path), load_profile(mvis_path)
        self._lo = None if lo is None else np.asarray(lo, dtype=np.float64)
        self._span = None if hi is None else np.asarray(hi, dtype=np.float64) - self._lo
        self.encoding = "raw" if lo is None else "unit"
        self.clipped_samples = 0
        self._chain = None
        self._geometry = None
        self.n_in = self._chain_for((0.0, 180.0), (45.0, 0.0)).n_in

    @classmethod
    def emit(cls, fit: dict, profile_dir: Path, inputs=(), encoding: str = "unit") -> "ProfileRenderer":
        """Emit ``brdf-mid`` (with normals) and ``brdf-mvis-normal`` for ``fit`` and load them."""
        from appear_cli.iccmax.emit import write_profile
        from appear_cli.iccmax.emit.brdf import channel_ranges
        from appear_cli.brdf.models import get_model

        if encoding not in ("unit", "raw"):
            raise AppearError(f"unknown MID encoding {encoding!r}; use unit or raw")
        profile_dir = Path(profile_dir)
        if not profile_dir.is_dir():
            profile_dir.mkdir(parents=True)
        name = fit["model"]
        mid_path = profile_dir / f"{name}-mid.xml"
        mvis_path = profile_dir / f"{name}-mvis-normal.xml"
        opts = {"encoding": encoding}
        write_profile("brdf-mid", fit, mid_path, dict(opts, normal=True), inputs=inputs)
        write_profile("brdf-mvis-normal", fit, mvis_path, opts, inputs=inputs)
        if encoding == "raw":
            return cls(mid_path, mvis_path)
        _, lo, hi = channel_ranges(get_model(name), True)
        return cls(mid_path, mvis_path, lo, hi)

    def _chain_for(self, light, view):
        from appear_cli.iccmax.cmm import Chain, Link

        geometry = (tuple(light), tuple(view))
        if self._geometry != geometry:
            env = {"lZ": float(light[0]), "lA": float(light[1]),
                   "vZ": float(view[0]), "vA": float(view[1])}
            self._chain = Chain([Link(self._mid), Link(self._mvis, env=env)], first_input=True)
            self._geometry = geometry
        return self._chain

    def __call__(self, params, normals, light, view):
        from appear_cli.iccmax import pcs

        h, w = params.shape[:2]
        x = np.concatenate([params, normals], axis=-1).reshape(-1, params.shape[-1] + 3).astype(np.float64)
        chain = self._chain_for(light, view)
        if x.shape[1] != chain.n_in:
            raise AppearError(f"the MID profile takes {chain.n_in} channels, the appearance image "
                              f"has {x.shape[1]}", where=self.profiles["mid"])
        if self.encoding == "unit":
            u = (x - self._lo) / self._span
            self.clipped_samples += int(((u < 0.0) | (u > 1.0)).sum())
            xyz = chain.run(u, "icEncodeFloat", "icEncodeFloat")      # clips device data as the reference
        else:
            y = chain.apply_internal(x)                              # raw floats, unclipped
            space, device = chain.output_space_for_encoding()
            xyz = pcs.from_internal(space, "icEncodeFloat", y, device=device)
        return np.asarray(xyz, dtype=np.float64).reshape(h, w, 3)


def get_model_of(fit: dict):
    """The BRDF model named by a fit file."""
    from appear_cli.brdf.models import get_model

    return get_model(fit["model"])
