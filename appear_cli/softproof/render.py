"""Rendering an appearance TIFF for one light and view (Article VI / VII; seed 5.3, Fig. 5.2).

MID -> MCS -> MVIS with light and view at run time: :func:`render_appearance` streams the
appearance image through a renderer (:func:`make_renderer`: profiles or model) into a float32
XYZ TIFF and an sRGB preview (:func:`preview_rgb8`, :class:`~appear_cli.softproof.png.PngWriter`).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.softproof.model import ModelRenderer
from appear_cli.softproof.options import parse_direction
from appear_cli.softproof.png import PngWriter, filter_rows
from appear_cli.softproof.profile_renderer import ProfileRenderer
from appear_cli.softproof.sources import DEFAULT_ROWS


@dataclass
class RenderSummary:
    """One rendered image: geometry, outputs, clipped fraction of the preview, Y range.

    Parameters
    ----------
    light, view : tuple of float
        ``(zenith, azimuth)``, degrees.
    xyz_path, png_path : str or None
        The XYZ TIFF and the PNG preview written, if any.
    clipped_fraction : float or None
        Fraction of preview pixels clipped to the sRGB gamut (None without a preview).
    y_min, y_max, y_mean : float
        Rendered Y over the image, Y = 1 scale.
    engine : str
        ``"profiles"`` or ``"model"``.
    """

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
        """The fields as a JSON-ready dict (tuples as lists, no thumbnail)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()
                if k != "thumbnail"}


def preview_rgb8(xyz, white) -> tuple:
    """8-bit sRGB preview (adapted from ``white`` to D65) and the fraction of pixels clipped.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        XYZ, Y = 1 scale.
    white : array_like, shape (3,)
        The white of ``xyz``, Y = 1 scale.

    Returns
    -------
    tuple
        ``(rgb8 (..., 3) uint8, clipped fraction)``: the bytes of
        ``rint(xyz_to_srgb(xyz, white) * 255)`` by a table of colour-science's curve
        (:func:`appear_cli.colorimetry.xyz_to_srgb8`).
    """
    from appear_cli.colorimetry import xyz_to_srgb8

    return xyz_to_srgb8(xyz, white)


def block_outputs(xyz, white, want_xyz: bool, want_png: bool) -> tuple:
    """What one rendered block gives the outputs, in any order of blocks (threads, Dask tasks).

    Parameters
    ----------
    xyz : ndarray, shape (h, w, 3)
        The block's XYZ, float64, Y = 1.
    white : array_like, shape (3,)
        The white of ``xyz``.
    want_xyz, want_png : bool
        Whether the float32 XYZ and the 8-bit preview are wanted.

    Returns
    -------
    tuple
        ``(xyz float32 or None, rgb8 or None, clipped fraction, Y min, Y max, Y sum)``; the
        statistics are summed over blocks in order by the caller.
    """
    rgb8, frac = preview_rgb8(xyz, white) if want_png else (None, 0.0)
    Y = xyz[..., 1]
    return (xyz.astype(np.float32) if want_xyz else None, rgb8, frac,
            float(Y.min()), float(Y.max()), float(Y.sum()))


def render_appearance(appearance_path, light, view, renderer=None, xyz_out=None, png_out=None,
                      rows: int = DEFAULT_ROWS, quiet: bool = True, inputs: tuple = (),
                      threads: int | None = None) -> RenderSummary:
    """Render an appearance TIFF for one light and view direction, streamed by row blocks.

    ``appearance_path``: the TIFF, or a :class:`~appear_cli.softproof.build.StreamedAppearance`
    (the blocks built as they are rendered, no file).

    ``renderer(params, normals, light, view) -> XYZ (Y = 1)``: a :class:`ProfileRenderer` (the
    emitted MID and MVIS profiles run by our engine) or a :class:`ModelRenderer` (direct
    model evaluation); see :func:`make_renderer`. Writes a float32 XYZ TIFF
    (``xyz_out``, Y = 1 scale, description ``{"format": "appear-xyz", ...}``) and an 8-bit sRGB
    PNG preview adapted to D65 (``png_out``); either may be None. Blocks render on
    ``threads`` threads (None: every core), the outputs written in order (the same bytes
    whatever the number).

    Parameters
    ----------
    appearance_path : path or StreamedAppearance
        The appearance image.
    light, view : str or tuple of float
        Directions (:func:`~appear_cli.softproof.options.parse_direction`).
    renderer : callable
        The renderer (required; None raises ValueError).
    xyz_out, png_out : path or None, optional
        The outputs.
    rows : int, optional
        Rows per block.
    quiet : bool, optional
        No progress on stderr.
    inputs : tuple of str, optional
        Input paths the outputs may not overwrite.
    threads : int or None, optional
        Rendering threads.

    Returns
    -------
    RenderSummary
    """
    from appear_cli.iccmax.cmm.stream import one_blas_thread, run_ordered
    from appear_cli.parallel import default_threads
    from appear_cli.io.appearance import open_appearance
    from appear_cli.io.tiff import TiffWriter
    from appear_cli.progress import Progress

    light, view = parse_direction(light, "light"), parse_direction(view, "view")
    streamed = hasattr(appearance_path, "blocks")   # a StreamedAppearance: built as it is read
    inputs = tuple(inputs) + (() if streamed else (str(appearance_path),))
    threads = default_threads() if threads is None else max(1, int(threads))
    with (contextlib.nullcontext(appearance_path) if streamed else open_appearance(appearance_path)) as src:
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
                def work(block):
                    # everything that does not depend on the order of blocks runs here, on
                    # the worker (block_outputs and the PNG filtering); finish() only
                    # appends, in order
                    xyz = np.asarray(renderer(*block, light, view), dtype=np.float64)
                    out = block_outputs(xyz, white, writer is not None, preview is not None)
                    return xyz.shape[0], out, None if out[1] is None else filter_rows(out[1])

                def finish(y0, result):
                    nonlocal clipped, y_min, y_max, y_sum
                    h, (xyz32, rgb8, frac, lo, hi, total), lines = result
                    if writer is not None:
                        writer.write(xyz32)
                    if preview is not None:
                        preview.write(rgb8, lines)
                        clipped += frac * h
                    y_min, y_max = min(y_min, lo), max(y_max, hi)
                    y_sum += total
                    prog.advance(h)

                # blocks render on threads (numpy releases the GIL), written in order
                with one_blas_thread(), contextlib.closing(src.blocks(rows=rows)) as blocks:
                    run_ordered(work, finish, ((y0, (params, normals)) for y0, params, normals
                                               in blocks), threads)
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


def make_renderer(engine: str, aib, profile_dir: Path, inputs=()):
    """The renderer of ``engine``: :class:`ProfileRenderer` (emits and loads MID + MVIS) or model.

    Parameters
    ----------
    engine : {"profiles", "model"}
        Which renderer.
    aib : AIB or AIBTable
        Gives the model, white and fit.
    profile_dir : path
        Where the profiles are emitted (``"profiles"`` only).
    inputs : tuple of str, optional
        Input paths the profiles may not overwrite.

    Returns
    -------
    ProfileRenderer or ModelRenderer
    """
    if engine == "model":
        return ModelRenderer(aib.model, aib.white)
    return ProfileRenderer.emit(aib.fit, profile_dir, inputs)
