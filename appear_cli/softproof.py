"""Input images of the 2.5D soft proof, read by row ranges: colour maps, height maps, normal maps.

Every source has ``height``, ``width``, ``path`` and ``rows(y0, y1)``; TIFF files stream
through :mod:`appear_cli.io.tiff`, PNG files are decoded whole by Pillow (after a size
check against the TIFF reader's cap).

* Colour map (seed 3.1.4: "a TIFF file containing XYZ values"): a float TIFF with three
  samples holds XYZ (``xyz_scale`` 1 or 100); an 8/16-bit RGB or CMYK TIFF or PNG is
  converted with its ICC profile by littleCMS (Pillow ImageCms) to CIELAB D50 (8 bits per
  channel: Pillow's CMS works on 8-bit images), then to XYZ relative to D50, Bradford-adapted
  to the white the primaries were fitted under. Rows come out as XYZ on the **Y = 1** scale.
* Height map: one channel, 8/16/32-bit, values in "height units" (GUIDE.md).
* Normal map: three channels, :func:`appear_cli.normals.decode_normal_map`.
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
                    raise AppearError("an RGB or CMYK colour map needs its ICC profile "
                                      "(--color-profile)", where=self.path)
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


def _lab_transform(profile, mode):
    from PIL import ImageCms

    try:
        src = ImageCms.getOpenProfile(str(profile))
    except Exception as exc:
        raise AppearError(f"not a readable ICC profile ({exc})", where=str(profile)) from None
    try:
        return ImageCms.buildTransform(src, ImageCms.createProfile("LAB", 5000), mode, "LAB",
                                       renderingIntent=ImageCms.Intent.RELATIVE_COLORIMETRIC)
    except Exception as exc:
        raise AppearError(f"cannot build a {mode} to Lab transform with this profile ({exc})",
                          where=str(profile)) from None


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
    distinct_colours: int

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
                     extra_metadata: dict | None = None) -> AppearanceSummary:
    """Stream colour and relief maps into an appearance TIFF (seed 3.1.4, Fig. 3.1).

    Per pixel: the normal (from the height map, or the normal map), its slope angle
    ``acos(N_z)``, then ``aib(xyz_Y1 (n, 3), slope_deg (n,)) -> params (n, P)``: the AIB
    step (slope-adjusted XYZ, then interpolated BRDF parameters), see :class:`AIB`.
    """
    from appear_cli.io.appearance import AppearanceWriter, appearance_metadata
    from appear_cli.normals import slope_angle
    from appear_cli.progress import Progress

    check_same_size(colour, surface)
    meta = appearance_metadata(aib.model.name, aib.model.parameters, aib.white, aib.illuminant,
                               **(extra_metadata or {}))
    s_min, s_max, s_sum, n = np.inf, -np.inf, 0.0, 0
    with Progress("appearance image (rows)", total=colour.height, quiet=quiet) as prog, \
            AppearanceWriter(out_path, colour.width, colour.height, meta, inputs=inputs) as out:
        for y0, normals in surface_normals(surface, scale, rows):
            h = normals.shape[0]
            xyz = colour.rows(y0, y0 + h)
            slope = slope_angle(normals)
            params = aib(xyz.reshape(-1, 3), slope.reshape(-1)).reshape(h, colour.width, -1)
            out.write(params, normals)
            s_min, s_max = min(s_min, float(slope.min())), max(s_max, float(slope.max()))
            s_sum += float(slope.sum())
            n += slope.size
            prog.advance(h)
    return AppearanceSummary(str(out_path), colour.width, colour.height, aib.model.name,
                             tuple(aib.model.parameters), s_min, s_max, s_sum / n,
                             aib.distinct_evaluated)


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
    clipped_fraction: float
    y_min: float
    y_max: float
    y_mean: float
    engine: str

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def preview_rgb8(xyz, white) -> tuple:
    """8-bit sRGB preview (adapted from ``white`` to D65) and the clipped pixel count."""
    from appear_cli.colorimetry import xyz_to_srgb

    rgb, frac = xyz_to_srgb(xyz, white)
    return np.rint(rgb * 255.0).astype(np.uint8), frac


def write_png(path, rgb8: np.ndarray, inputs: tuple = ()) -> None:
    """Write an 8-bit RGB array as PNG atomically (no timestamp: same pixels, same bytes)."""
    from PIL import Image

    from appear_cli.fileio import atomic_output

    with atomic_output(path, inputs) as tmp:
        Image.fromarray(np.ascontiguousarray(rgb8), "RGB").save(tmp, format="PNG", optimize=False)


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

    ``renderer(params, normals, light, view) -> XYZ (Y = 1)``: :class:`ProfileRenderer` (the
    emitted MID and MVIS profiles run by our engine, the default when ``renderer`` is None
    the caller must build one) or :class:`ModelRenderer`. Writes a float32 XYZ TIFF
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
        preview = np.empty((src.height, src.width, 3), np.uint8) if png_out is not None else None
        clipped = 0.0
        y_min, y_max, y_sum = np.inf, -np.inf, 0.0
        writer = (TiffWriter(xyz_out, src.width, src.height, 3, np.float32, metadata=meta,
                             inputs=inputs) if xyz_out is not None else None)
        with Progress(f"rendering light {light[0]:g},{light[1]:g}", total=src.height,
                      quiet=quiet) as prog:
            if writer is not None:
                writer.__enter__()
            try:
                for y0, params, normals in src.blocks(rows=rows):
                    xyz = np.asarray(renderer(params, normals, light, view), dtype=np.float64)
                    if writer is not None:
                        writer.write(xyz.astype(np.float32))
                    if preview is not None:
                        rgb8, frac = preview_rgb8(xyz, white)
                        preview[y0:y0 + xyz.shape[0]] = rgb8
                        clipped += frac * xyz.shape[0]
                    Y = xyz[..., 1]
                    y_min, y_max = min(y_min, float(Y.min())), max(y_max, float(Y.max()))
                    y_sum += float(Y.sum())
                    prog.advance(xyz.shape[0])
            except BaseException as exc:
                if writer is not None:
                    writer.__exit__(type(exc), exc, None)
                raise
            if writer is not None:
                writer.__exit__(None, None, None)
        if preview is not None:
            write_png(png_out, preview, inputs)
        n = src.height * src.width
    return RenderSummary(light, view, None if xyz_out is None else str(xyz_out),
                         None if png_out is None else str(png_out),
                         clipped / src.height if preview is not None else float("nan"),
                         y_min, y_max, y_sum / n, renderer.engine)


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
                             squeeze=False)
    for k, ax in enumerate(axes.ravel()):
        ax.set_axis_off()
        if k < n:
            ax.imshow(images[k][::step, ::step], interpolation="nearest")
            ax.set_title(titles[k], fontsize=9)
    if heading:
        fig.suptitle(heading, fontsize=11)
    fig.tight_layout()
    with atomic_output(path, inputs) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
