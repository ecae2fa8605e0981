"""``appear make-target``: write the Appendix C target (CMYK TIFF, height TIFF, CGATS, preview).

The images stream row block by row block (:class:`appear_cli.io.tiff.TiffWriter`); every
output is checked before the first is written, so a bad folder leaves nothing behind.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.target.layout import SLOPES, WEDGE_HEIGHT_MM, build_layout, pixel_size, render_rows

FILES = {"cmyk": "target-cmyk.tif", "height": "target-height.tif", "cgats": "target.cgats",
         "preview": "target-preview.png"}
DPI_RANGE = (10.0, 1200.0)
#: Rows rendered per block (bounds memory: one block of the widest image is a few MB).
BLOCK_ROWS = 256
#: Largest preview width in pixels (the preview is rendered at a lower dpi when needed).
PREVIEW_WIDTH = 1200
CGATS_FIELDS = ["SAMPLE_ID", "PATCH", "CMYK_C", "CMYK_M", "CMYK_Y", "CMYK_K", "SLOPE_DEG", "X_MM", "Y_MM"]


def height_metadata(dpi: float, layout) -> dict:
    """The height TIFF's description: what ``appear softproof --pitch --height-unit`` takes.

    Parameters
    ----------
    dpi : float
        Pixels per inch.
    layout : Layout
        The target.

    Returns
    -------
    dict
        ``format``, ``unit``, ``height_unit``, ``pitch_mm``, ``pitch``, ``dpi``, ``source``,
        ``layout``, ``slopes_deg``.
    """
    pitch = 25.4 / dpi
    return {"format": "appear-height", "unit": "mm", "height_unit": "1mm", "pitch_mm": pitch,
            "pitch": f"{pitch:.10g}mm", "dpi": dpi, "source": "appear make-target (seed Appendix C)",
            "layout": layout.layout, "slopes_deg": list(layout.slopes)}


def cgats_rows(layout) -> list:
    """One CGATS row per printed patch.

    Parameters
    ----------
    layout : Layout
        The target.

    Returns
    -------
    list of list of str
        :data:`CGATS_FIELDS` values: CMYK in percent as Table 1 gives them; centres in mm,
        4 decimals.
    """
    rows = []
    for p in layout.patches:
        x, y = p.centre
        rows.append([str(p.sample_id), str(p.patch)] + [f"{v:g}" for v in p.cmyk]
                    + [f"{p.slope_deg:g}", f"{x:.4f}", f"{y:.4f}"])
    return rows


def make_target(out_dir, layout: str = "both", dpi: float = 300.0, slopes=SLOPES, quiet: bool = False) -> dict:
    """Write the four target files into ``out_dir`` (created if missing).

    Parameters
    ----------
    out_dir : str or path_like
        The output folder.
    layout : str, optional
        ``"wedges"``, ``"gloss"`` or ``"both"``.
    dpi : float, optional
        Pixels per inch, 10-1200.
    slopes : str or sequence of float, optional
        The slopes (:func:`~appear_cli.target.layout.parse_slopes`).
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        ``files``, ``width``, ``height`` (pixels), ``dpi``, ``pitch_mm``, ``patches``, ``layout``,
        ``slopes_deg``, ``size_mm``, ``max_height_mm``.

    Raises
    ------
    AppearError
        A bad dpi, layout or slope, an output that is not a folder or cannot be written, or an
        image larger than the TIFF cap; every output is checked before the first is written.
    """
    from appear_cli.fileio import check_output
    from appear_cli.io.cgats import write_cgats
    from appear_cli.io.tiff import TiffWriter
    from appear_cli.progress import Progress

    try:
        dpi = float(dpi)
    except (TypeError, ValueError):
        raise AppearError(f"--dpi must be a number, got {dpi!r}") from None
    if not (DPI_RANGE[0] <= dpi <= DPI_RANGE[1]):
        raise AppearError(f"--dpi must lie in {DPI_RANGE[0]:g}-{DPI_RANGE[1]:g}, got {dpi:g}")
    lay = build_layout(layout, slopes)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise AppearError("exists and is not a folder", where=str(out))
    W, H = pixel_size(lay, dpi)
    from appear_cli.io.tiff import MAX_DIMENSION

    if max(W, H) > MAX_DIMENSION:
        raise AppearError(f"the target would be {W} x {H} pixels at {dpi:g} dpi (at most {MAX_DIMENSION} a side)")
    out.mkdir(parents=True, exist_ok=True)
    paths = {k: out / v for k, v in FILES.items()}
    for p in paths.values():
        check_output(p)
    meta_cmyk = {"format": "appear-target-cmyk", "dpi": dpi, "pitch_mm": 25.4 / dpi, "layout": lay.layout,
                 "slopes_deg": list(lay.slopes), "patches": len(lay.patches),
                 "chart": "FOGRA Media Wedge CMYK V3.0 (seed Appendix C, Annexure 2, Table 1)",
                 "encoding": "8-bit CMYK, 255 = 100 %"}
    prog = Progress("make-target", total=2 * H, quiet=quiet)
    with TiffWriter(paths["cmyk"], W, H, 4, "uint8", metadata=meta_cmyk, photometric="separated", dpi=dpi) as wc:
        for r0 in range(0, H, BLOCK_ROWS):
            cmyk, _ = render_rows(lay, dpi, r0, min(H, r0 + BLOCK_ROWS))
            wc.write(cmyk)
            prog.advance(cmyk.shape[0])
    with TiffWriter(paths["height"], W, H, 1, "float32", metadata=height_metadata(dpi, lay), dpi=dpi) as wh:
        for r0 in range(0, H, BLOCK_ROWS):
            _, height = render_rows(lay, dpi, r0, min(H, r0 + BLOCK_ROWS))
            wh.write(height)
            prog.advance(height.shape[0])
    prog.close()
    write_cgats(paths["cgats"], CGATS_FIELDS, cgats_rows(lay),
                keywords=[("ORIGINATOR", "appear make-target"),
                          ("DESCRIPTOR", "FOGRA Media Wedge CMYK V3.0 on the 2.5D target of the seed's Appendix C"),
                          ("KEYWORD", "SLOPE_DEG"), ("KEYWORD", "X_MM"), ("KEYWORD", "Y_MM"),
                          ("LAYOUT", lay.layout), ("DPI", f"{dpi:g}")])
    preview_dpi = min(dpi, PREVIEW_WIDTH * 25.4 / lay.width_mm)
    write_preview(paths["preview"], lay, preview_dpi)
    return {"files": {k: str(p) for k, p in paths.items()}, "width": W, "height": H, "dpi": dpi,
            "pitch_mm": 25.4 / dpi, "patches": len(lay.patches), "layout": lay.layout,
            "slopes_deg": list(lay.slopes), "size_mm": [lay.width_mm, lay.height_mm],
            "max_height_mm": WEDGE_HEIGHT_MM if lay.prisms else 0.0}


def preview_blocks(layout, dpi: float):
    """``(y0, rgb8 block)`` of the preview, top to bottom.

    The CMYK through the shipped print model (:mod:`.printmodel`, D50; evaluated once per
    distinct colour of the block), shaded by the relief (35 % ambient plus Lambert, light from
    the top at 45 degrees). Streamed in blocks of :data:`BLOCK_ROWS` rows (the normals keep one
    row of halo), so memory stays that of a block.

    Parameters
    ----------
    layout : Layout
        The target.
    dpi : float
        Pixels per inch of the preview.

    Yields
    ------
    y0 : int
        First row of the block.
    rgb : ndarray of uint8, shape (h, W, 3)
        Encoded sRGB.
    """
    from appear_cli.colorimetry import white_xyz
    from appear_cli.softproof.normals import normals_from_blocks
    from appear_cli.softproof.render import preview_rgb8
    from appear_cli.target.printmodel import cmyk_to_xyz, default_primaries

    _, H = pixel_size(layout, dpi)
    primaries = default_primaries()
    white = white_xyz("D50") / 100.0
    light = np.array([0.0, math.sin(math.radians(45.0)), math.cos(math.radians(45.0))])  # from the top (+y up)
    pending = {}

    def heights():
        for r0 in range(0, H, BLOCK_ROWS):
            cmyk, height = render_rows(layout, dpi, r0, min(H, r0 + BLOCK_ROWS))
            pending[r0] = cmyk
            yield r0, height.astype(np.float64)

    for y0, n in normals_from_blocks(heights(), dpi / 25.4):
        cmyk = pending.pop(y0)
        colours, index = np.unique(cmyk.reshape(-1, 4), axis=0, return_inverse=True)
        xyz = cmyk_to_xyz(colours.astype(float) / 2.55, primaries)[index.reshape(-1)].reshape(cmyk.shape[:2] + (3,))
        shade = 0.35 + 0.65 * np.clip(n @ light, 0.0, None) / light[2]  # some ambient: faces turned away stay visible
        rgb, _ = preview_rgb8(xyz * shade[..., None], white)
        yield y0, rgb


def write_preview(path, layout, dpi: float) -> None:
    """The preview PNG (:func:`preview_blocks`), written block by block.

    Parameters
    ----------
    path : str or path_like
        The PNG file.
    layout : Layout
        The target.
    dpi : float
        Pixels per inch of the preview.
    """
    from appear_cli.softproof.png import PngWriter

    W, H = pixel_size(layout, dpi)
    with PngWriter(path, W, H) as w:
        for _, rgb in preview_blocks(layout, dpi):
            w.write(rgb)
