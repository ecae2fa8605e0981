"""The whole 2.5D soft proof (seed 3.1.4, Fig. 3.1; 5.3, Fig. 5.1 and 5.2): :func:`softproof`.

Opens the maps, chooses the AIB method (``auto``: :func:`count_colours`), builds the
appearance image, renders it once or per light zenith of a sweep, and makes the contact sheet.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.fileio import check_output, write_json
from appear_cli.softproof.aib import AIB
from appear_cli.softproof.aib_table import AIBTable
from appear_cli.softproof.build import StreamedAppearance, build_appearance, surface_normals
from appear_cli.softproof.options import SoftProofOptions, parse_direction, parse_sweep, path_list
from appear_cli.softproof.render import make_renderer, render_appearance
from appear_cli.softproof.sheet import contact_sheet
from appear_cli.softproof.sources import (DEFAULT_ROWS, ColourSource, check_same_size,
                                          open_surface)


ENGINES = ("profiles", "model")
AIB_METHODS = ("auto", "exact", "table")


#: ``aib="auto"`` uses the exact path up to this many distinct colours in the colour map.
AUTO_MAX_COLOURS = 4096


def count_colours(colour: ColourSource, cap: int = AUTO_MAX_COLOURS, rows: int = DEFAULT_ROWS) -> int:
    """Distinct pixel values of a colour map, counting stops above ``cap`` (returns cap + 1).

    Parameters
    ----------
    colour : ColourSource
        The colour map (its stored values are counted, before any conversion).
    cap : int, optional
        Stop counting beyond this many.
    rows : int, optional
        Rows per block read.

    Returns
    -------
    int
        The count, or ``cap + 1``.
    """
    from appear_cli.rowkeys import DistinctRows

    seen = DistinctRows()
    for y0 in range(0, colour.height, rows):
        raw = np.ascontiguousarray(colour.raw_rows(y0, min(y0 + rows, colour.height)))
        if seen.add(raw.reshape(-1, raw.shape[-1])) > cap:
            return cap + 1
    return seen.count


def _sample_pixels(colour: ColourSource, surface, scale, rows, n: int = 4096):
    """A deterministic sample of (flat XYZ, slope) pairs from the first block (for checks)."""
    from appear_cli.softproof.normals import slope_angle

    y0, normals = next(iter(surface_normals(surface, scale, rows)))
    xyz = colour.rows(y0, y0 + normals.shape[0]).reshape(-1, 3)
    slope = slope_angle(normals).reshape(-1)
    step = max(1, len(slope) // n)
    return xyz[::step], slope[::step]


def _sweep_name(base: Path, zenith: float) -> Path:
    tag = f"{zenith:g}".replace(".", "p").replace("-", "m")
    return base.with_name(f"{base.stem}_L{tag}{base.suffix}")


def softproof(colour, primaries, out_png, options: SoftProofOptions | None = None, /,
              **keywords) -> dict:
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

    ``scheduler``: render on a Dask cluster (``tcp://host:port``, ``local``, ``local:N``;
    :mod:`appear_cli.softproof.distributed`), the same outputs; the temporary appearance image
    is then kept beside ``out_png``, where the workers read it.

    Parameters
    ----------
    colour : path
        The colour map (float XYZ TIFF, or RGB/CMYK with a profile).
    primaries : path or dict
        The primaries' BRDF fit (``appear fit-brdf``).
    out_png : path
        The sRGB preview (D65).
    options : SoftProofOptions, optional
        Everything else (:class:`~appear_cli.softproof.options.SoftProofOptions`); ``keywords``
        of the same names replace single fields (``softproof(c, p, o, light="30,0")``).
    **keywords
        Single fields of :class:`~appear_cli.softproof.options.SoftProofOptions`
        (:meth:`~appear_cli.softproof.options.SoftProofOptions.from_keywords`).

    Returns
    -------
    dict
        The summary (also what the command prints and ``json_out`` holds).
    """
    import contextlib
    import tempfile

    o = SoftProofOptions.from_keywords(options, **keywords)
    if o.engine not in ENGINES:
        raise AppearError(f"unknown rendering engine {o.engine!r}; use {' or '.join(ENGINES)}")
    if o.aib_method not in AIB_METHODS:
        raise AppearError(f"unknown AIB method {o.aib_method!r}; use {', '.join(AIB_METHODS)}")
    out_png = Path(out_png)
    light = parse_direction(o.light, "light")
    view = parse_direction(o.view, "view")
    zeniths = parse_sweep(o.sweep) if o.sweep else None
    scale = _height_scale(o)
    inputs = path_list(colour, o.height, o.normal_map, primaries, o.slopes, o.colour_profile)
    for out in (out_png, o.xyz_out, o.appearance_out, o.normals_out, o.json_out):
        if out is not None:  # all before the first is written: a bad last one leaves nothing behind
            check_output(out, inputs)
    aib = AIB.from_files(primaries, o.slopes)
    summary = {"inputs": {"colour": str(colour), "height": _optional_str(o.height),
                          "normal_map": _optional_str(o.normal_map), "primaries": str(primaries),
                          "slopes": _optional_str(o.slopes)},
               "model": aib.model.name, "engine": o.engine, "height_scale": scale}
    each = dict(rows=o.rows, quiet=o.quiet, inputs=inputs)  # what every rendering takes
    tmp_dir = {} if o.scheduler is None else {"dir": out_png.parent, "prefix": ".appear-softproof-"}
    with tempfile.TemporaryDirectory(**({"prefix": "appear-softproof-"} | tmp_dir)) as tmp, \
            contextlib.ExitStack() as stack:
        app_path = Path(o.appearance_out) if o.appearance_out else Path(tmp) / "appearance.tif"
        renderer = make_renderer(o.engine, aib, Path(o.profile_dir) if o.profile_dir else Path(tmp), inputs)
        with ColourSource(colour, aib.white, o.colour_profile, o.xyz_scale) as colour_map, \
                open_surface(o.height, o.normal_map, o.normal_convention) as surface:
            check_same_size(colour_map, surface)
            step, summary["aib"] = _aib_step(aib, colour_map, surface, scale, o)
            build = dict(scale=scale, rows=o.rows, inputs=inputs,
                         extra_metadata={"pitch_mm": None if o.pitch is None else _mm(o.pitch),
                                         "source": Path(str(colour)).name},
                         normals_out=o.normals_out, normals_convention=o.normal_convention)
            # one light, no appearance file asked for, rendered here: the appearance blocks go
            # straight to the renderer as they are built (no temporary TIFF written and read
            # back; building overlaps rendering), the same values to the bit
            streamed = o.appearance_out is None and zeniths is None and o.scheduler is None
            if streamed:
                source = StreamedAppearance(colour_map, surface, step, **build)
                summary["appearance"] = None
                r = render_appearance(source, light, view, renderer, xyz_out=o.xyz_out, png_out=out_png,
                                      **each)
                summary["appearance"] = source.summary().to_dict()
            else:
                summary["appearance"] = build_appearance(colour_map, surface, app_path, step, quiet=o.quiet,
                                                         **build).to_dict()
        if o.appearance_out is None:
            summary["appearance"]["path"] = None
        summary["profiles"] = getattr(renderer, "profiles", None)
        render = render_appearance
        if o.scheduler is not None:  # Dask only when asked for
            from appear_cli.softproof.distributed import cluster_render

            render = stack.enter_context(cluster_render(o.scheduler, o.engine, aib, renderer, o.quiet))
        if streamed:
            summary["renders"] = [r.to_dict()]
        elif zeniths is None:
            r = render(app_path, light, view, renderer, xyz_out=o.xyz_out, png_out=out_png, **each)
            summary["renders"] = [r.to_dict()]
        else:
            summary["renders"], summary["contact_sheet"] = _render_sweep(
                render, app_path, renderer, zeniths, light, view, out_png, o.xyz_out, each,
                f"{Path(str(colour)).name}: light sweep, view {view[0]:g},{view[1]:g}")
        if o.engine == "profiles":
            summary["mid_encoding"] = renderer.encoding
            summary["mid_clipped_samples"] = renderer.clipped_samples
    if o.json_out is not None:
        write_json(o.json_out, summary, inputs)
    return summary


def _optional_str(path) -> str | None:
    return None if path is None else str(path)


def _height_scale(o: SoftProofOptions) -> float | None:
    """The height scale ``s = height_unit / pitch`` of a height map (GUIDE.md; seed 3.1.4), or
    None for a normal map."""
    from appear_cli.softproof.normals import height_scale

    if o.height is None:
        return None
    if o.pitch is None or o.height_unit is None:
        raise AppearError("a height map needs --pitch and --height-unit (e.g. --pitch 0.1mm "
                          "--height-unit 1um)", where=str(o.height))
    return height_scale(o.pitch, o.height_unit)


def _aib_step(aib: AIB, colour_map: ColourSource, surface, scale, o: SoftProofOptions):
    """The AIB evaluation of ``o.aib_method`` (``auto``: by :func:`count_colours`) and its summary.

    Returns ``(step, summary)``: the :class:`AIB` itself (exact) or an :class:`AIBTable`, and
    the method, the colours counted and, for a table, its check against the exact path.
    """
    method, n_colours = o.aib_method, None
    if method == "auto":
        n_colours = count_colours(colour_map, AUTO_MAX_COLOURS, o.rows)
        method = "exact" if n_colours <= AUTO_MAX_COLOURS else "table"
    step = aib if method == "exact" else AIBTable(aib, o.aib_points)
    summary = {"method": method, "colours_counted": n_colours, "slope_adjusted": o.slopes is not None}
    if method == "table":
        summary["check"] = step.check(*_sample_pixels(colour_map, surface, scale, o.rows))
    return step, summary


def _render_sweep(render, app_path, renderer, zeniths, light, view, out_png: Path, xyz_out, each: dict,
                  heading: str):
    """One rendering per light zenith (the azimuth of ``light``) and their contact sheet.

    Returns ``(renders, sheet)``: the renders' summaries and the contact sheet's path (str).
    """
    renders, images = [], []
    for z in zeniths:
        png = _sweep_name(out_png, z)
        xyz = _sweep_name(Path(xyz_out), z) if xyz_out else None
        r = render(app_path, (z, light[1]), view, renderer, xyz_out=xyz, png_out=png, **each)
        renders.append(r.to_dict())
        images.append(r.thumbnail)
    sheet = out_png.with_name(f"{out_png.stem}_sheet.png")
    contact_sheet(sheet, images,
                  [f"light {z:g}°, azimuth {light[1]:g}°  (clipped {100 * r['clipped_fraction']:.1f}%)"
                   for z, r in zip(zeniths, renders)],
                  heading=heading, inputs=each["inputs"])
    return renders, str(sheet)


def _mm(value) -> float:
    from appear_cli.softproof.normals import parse_length

    return parse_length(value) if isinstance(value, str) else float(value)
