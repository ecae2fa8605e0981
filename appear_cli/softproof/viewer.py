"""The interactive 2.5D soft proof: one self-contained HTML file with a WebGL2 renderer (issue #14).

:func:`write_viewer` packs an appearance TIFF (the BRDF parameter maps and the normals, seed
3.1.4, Article VIII; Fig. 3.1) into the page ``viewer_page.html`` and writes it atomically. The
page renders the same model as the MVIS profile (``appear_cli.brdf.models``, the six models),
with the same light/view convention as ``appear softproof`` (zenith, azimuth in degrees,
azimuth from +x towards +y; rendered XYZ = cos(theta_i) x pi f_r on the Y = 1 scale) and the
same preview encoding as the PNGs (:func:`srgb_matrix`: XYZ / white_Y, Bradford from the
primaries' white to D65, linear sRGB, clipped to [0, 1], sRGB curve, 8 bit).

Packing (``docs/softproof.md``): the BRDF parameters as float16 planes, the normals as uint16
planes over [-1, 1] (step 3e-5), all planes one after the other, deflated (zlib, level 9,
deterministic) and base64url-encoded (no ``/`` in the page, so that it holds no ``//``);
the page inflates them with the browser's own ``DecompressionStream``. Maps above
:func:`pixel_limit` (2.25 Mpx, and 48 MB of planes) are subsampled by the smallest integer stride that fits (every
k-th row and column: the pixels shown are exact pixels of the map, not averages), and the
page and stderr say so.
"""

from __future__ import annotations

import base64
import json
import zlib
from importlib import resources
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: Largest map the page holds (pixels); above it the map is subsampled by an integer stride.
#: 1500 x 1500: about 36 MB of planes for a 5-parameter model before deflate.
MAX_VIEWER_PIXELS = 2_250_000

#: Largest size of the packed planes (bytes, before deflate) under the default limit: a model
#: with more parameters, or AIB and IB sets, holds fewer pixels (ct9 with IB: 1.1 Mpx).
MAX_VIEWER_BYTES = 48_000_000


def pixel_limit(n_parameters: int, n_sets: int = 1, max_pixels: int | None = None) -> int:
    """The page's pixel limit: ``max_pixels`` when given, else the default caps.

    :data:`MAX_VIEWER_PIXELS` and at most :data:`MAX_VIEWER_BYTES` of planes (2 bytes per
    parameter per set, 6 for the normal).

    Parameters
    ----------
    n_parameters : int
        The BRDF model's parameter count.
    n_sets : int, optional
        Parameter sets on the page (2 with the IB set beside the AIB one).
    max_pixels : int, optional
        The limit given (``--max-pixels``).

    Returns
    -------
    int
        The largest number of pixels the page holds.
    """
    if max_pixels is not None:
        return int(max_pixels)
    return min(MAX_VIEWER_PIXELS, MAX_VIEWER_BYTES // (2 * n_parameters * n_sets + 6))

#: Light zeniths of the page's "Y against light zenith" plot (degrees).
PLOT_ZENITHS = (0.0, 89.0, 90)

#: Model index of each model in the page's shader (``viewer_page.html``, ``MODEL_*``).
SHADER_MODELS = {"ward": 0, "ct5": 1, "ct7": 2, "ct9": 3, "blinn-phong": 4, "lafortune": 5}

_TEMPLATE = "viewer_page.html"
_SUFFIXES = (".html", ".htm")
_CONFIG_MARK = "/*APPEAR_CONFIG*/null"
_DATA_MARK = "APPEAR_DATA"


def stride_for(width: int, height: int, max_pixels: int = MAX_VIEWER_PIXELS) -> int:
    """Smallest integer ``k`` with ``ceil(w/k) * ceil(h/k) <= max_pixels`` (1: the map fits).

    Parameters
    ----------
    width, height : int
        The map's size in pixels.
    max_pixels : int, optional
        The limit (:func:`pixel_limit`).

    Returns
    -------
    int
        The stride.

    Raises
    ------
    AppearError
        A limit under 1 pixel.
    """
    if max_pixels < 1:
        raise AppearError(f"viewer size limit must be at least 1 pixel, got {max_pixels}")
    k = 1
    while -(-width // k) * -(-height // k) > max_pixels:
        k += 1
    return k


def ordinal(n: int) -> str:
    """``2`` -> ``"2nd"``, ``11`` -> ``"11th"``, ``23`` -> ``"23rd"``.

    Parameters
    ----------
    n : int
        The number.

    Returns
    -------
    str
        The English ordinal.
    """
    n = int(n)
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def srgb_matrix(white) -> np.ndarray:
    """3 x 3 matrix from XYZ (scale of ``white``) to linear sRGB, as :func:`colorimetry.xyz_to_srgb`.

    ``xyz / white_Y``, Bradford adaptation from ``white`` to D65, then the sRGB primaries:
    exactly the linear part of the PNG previews (colour-science's ``XYZ_to_sRGB``); the page
    applies it, clips to [0, 1] and applies the sRGB curve.

    Parameters
    ----------
    white : array_like, shape (3,)
        The primaries' white XYZ (any scale: the matrix is for XYZ on that scale).

    Returns
    -------
    ndarray, shape (3, 3)
        Column j is the image of the j-th unit XYZ.
    """
    from appear_cli.colorimetry import srgb_linear_matrix

    return np.array(srgb_linear_matrix(white).T)  # column j is the image of the j-th unit XYZ


def read_strided(path, stride: int = 1, rows: int = 256, quiet: bool = True):
    """An appearance TIFF's every ``stride``-th row and column, streamed by row blocks.

    Memory grows with the output only.

    Parameters
    ----------
    path : str or os.PathLike
        The appearance TIFF.
    stride : int, optional
        Keep every ``stride``-th row and column (from 0).
    rows : int, optional
        Rows per block read.
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    info : AppearanceInfo
        The image's description.
    params : ndarray, shape (h, w, P)
        The BRDF parameters, float32.
    normals : ndarray, shape (h, w, 3)
        The unit normals, float32.
    """
    from appear_cli.io.appearance import open_appearance
    from appear_cli.progress import Progress

    with open_appearance(path) as src, Progress("viewer: reading the appearance (rows)", total=src.height,
                                                quiet=quiet) as prog:
        h, w = -(-src.height // stride), -(-src.width // stride)
        P = len(src.info.parameters)
        params = np.empty((h, w, P), np.float32)
        normals = np.empty((h, w, 3), np.float32)
        for y0, p, n in src.blocks(rows=rows):
            sel = np.arange(-(-y0 // stride) * stride, y0 + p.shape[0], stride)
            params[sel // stride] = p[sel - y0, ::stride]
            normals[sel // stride] = n[sel - y0, ::stride]
            prog.advance(p.shape[0])
        return src.info, params, normals


def pack_planes(param_sets: dict, normals: np.ndarray) -> tuple:
    """Pack parameter maps (``{"AIB": (h, w, P), ...}``) and normals into one blob.

    Returns ``(layout, text)``: ``layout`` lists the planes in order (name, set, kind
    ``"f16"`` or ``"u16n"``, byte offset); ``text`` is base64url (no padding characters other
    than ``=``) of the zlib-deflated planes, little-endian. ``u16n`` stores a normal component
    ``c`` as ``round((c + 1) / 2 * 65535)``.

    Parameters
    ----------
    param_sets : dict
        Set name -> parameter maps of shape (h, w, P), in page order.
    normals : array_like, shape (h, w, 3)
        The unit normals (clipped to [-1, 1]).

    Returns
    -------
    layout : list of dict
        The planes in order.
    text : str
        The base64url blob.

    Raises
    ------
    AppearError
        A parameter plane beyond float16 or not finite.
    """
    chunks, layout, offset = [], [], 0
    for set_name, params in param_sets.items():
        params = np.asarray(params, dtype=np.float32)
        for k in range(params.shape[-1]):
            with np.errstate(over="ignore"):
                plane = params[..., k].astype("<f2")
            if not np.isfinite(plane).all():
                raise AppearError(f"{set_name} parameter plane {k} has values beyond float16 "
                                  f"(|v| > 65504) or not finite; the viewer cannot hold it")
            b = plane.tobytes()
            layout.append({"set": set_name, "index": k, "kind": "f16", "offset": offset})
            chunks.append(b)
            offset += len(b)
    n = np.clip(np.asarray(normals, dtype=np.float64), -1.0, 1.0)
    for k, name in enumerate(("N_x", "N_y", "N_z")):
        b = np.rint((n[..., k] + 1.0) * 0.5 * 65535.0).astype("<u2").tobytes()
        layout.append({"set": "normals", "index": k, "name": name, "kind": "u16n", "offset": offset})
        chunks.append(b)
        offset += len(b)
    blob = zlib.compress(b"".join(chunks), 9)
    return layout, base64.urlsafe_b64encode(blob).decode("ascii")


def unpack_planes(layout: list, text: str, width: int, height: int) -> list:
    """The planes of :func:`pack_planes` as float arrays ``(height, width)`` (the page's decoding).

    Parameters
    ----------
    layout : list of dict
        As :func:`pack_planes` returns it.
    text : str
        The base64url blob.
    width, height : int
        The planes' size.

    Returns
    -------
    list of ndarray
        One float64 plane per layout entry (normals back on [-1, 1]).
    """
    raw = zlib.decompress(base64.urlsafe_b64decode(text))
    out = []
    for entry in layout:
        a = np.frombuffer(raw, dtype="<f2" if entry["kind"] == "f16" else "<u2",
                          count=width * height, offset=entry["offset"]).reshape(height, width)
        out.append(a.astype(np.float64) if entry["kind"] == "f16" else a / 65535.0 * 2.0 - 1.0)
    return out


def page_template() -> str:
    """The page (HTML, CSS and JavaScript in one file) shipped with the package."""
    return resources.files("appear_cli.softproof").joinpath(_TEMPLATE).read_text(encoding="utf-8")


def build_page(config: dict, data_text: str) -> str:
    """The viewer page: the template with its configuration (JSON) and data blob filled in.

    Parameters
    ----------
    config : dict
        The page's configuration (written as JSON without ``<`` or ``/``).
    data_text : str
        The blob of :func:`pack_planes`.

    Returns
    -------
    str
        The HTML page.

    Raises
    ------
    RuntimeError
        A template without exactly one configuration and one data mark (a packaging fault).
    """
    template = page_template()
    if template.count(_CONFIG_MARK) != 1 or template.count(_DATA_MARK) != 1:
        raise RuntimeError("viewer template lacks its configuration or data mark")
    cfg = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)
    cfg = cfg.replace("<", "\\u003c").replace("/", "\\u002f")  # no </script>, no // in the page
    return template.replace(_CONFIG_MARK, cfg).replace(_DATA_MARK, data_text)


def write_viewer(appearance, out_html, ib=None, light=(45.0, 180.0), view=(0.0, 0.0),
                 max_pixels: int | None = None, title: str | None = None, inputs: tuple = (),
                 quiet: bool = True, rows: int = 256, name: str | None = None) -> dict:
    """Write the interactive viewer page of an appearance TIFF (and optionally its IB twin).

    ``appearance``: the appearance TIFF (AIB parameters when the proof had slopes), or a
    ``(info, params, normals)`` triple at the viewer's size; ``ib``: an appearance TIFF (or
    a params array of that size) of the same relief without slope adjustment, for the page's
    IB/AIB toggle. ``max_pixels``: the size limit (default :func:`pixel_limit`); above it
    the map is subsampled. ``light``/``view``: the page's starting directions; ``name``: what the
    page and messages call the map (default: the file's name).

    Parameters
    ----------
    appearance : str, Path or tuple
        The appearance TIFF, or ``(info, params, normals)`` at the viewer's size.
    out_html : str or os.PathLike
        The page (``.html``), written atomically.
    ib : str, Path or ndarray, optional
        The IB twin (appearance TIFF, or params array of the viewer's size).
    light, view : str or tuple of float, optional
        The page's starting directions (zenith, azimuth in degrees).
    max_pixels : int, optional
        As :func:`pixel_limit`.
    title : str, optional
        The page's title.
    inputs : tuple, optional
        Further paths the page must not overwrite.
    quiet : bool, optional
        No progress on stderr (a subsampling note is always said).
    rows : int, optional
        As :func:`read_strided`.
    name : str, optional
        What the page and messages call the map.

    Returns
    -------
    dict
        ``path``, ``width``, ``height``, ``full_size``, ``stride``, ``sets``, ``bytes``,
        ``data_bytes``, ``note``.

    Raises
    ------
    AppearError
        An output refused, channels that are not the model's parameters, an IB twin of
        another model, size or relief, or planes beyond float16.
    ValueError
        An IB params array of another shape.
    """
    from appear_cli.brdf.models import get_model
    from appear_cli.fileio import write_text
    from appear_cli.progress import info as say
    from appear_cli.softproof.options import parse_direction

    light, view = parse_direction(light, "light"), parse_direction(view, "view")
    inputs = tuple(str(p) for p in inputs) + tuple(str(p) for p in (appearance, ib)
                                                  if isinstance(p, (str, Path)))
    check_viewer_output(out_html, inputs)
    if isinstance(appearance, (str, Path)):
        from appear_cli.io.appearance import open_appearance

        from appear_cli.brdf.models import get_model as _model

        with open_appearance(appearance) as src:
            full = (src.width, src.height)
            n_par = _model(src.info.model).n_parameters
        max_pixels = pixel_limit(n_par, 2 if ib is not None else 1, max_pixels)
        stride = stride_for(*full, max_pixels)
        info, params, normals = read_strided(appearance, stride, rows, quiet)
        source_name = name or Path(appearance).name
    else:
        info, params, normals = appearance
        full, stride, source_name = (params.shape[1], params.shape[0]), 1, title or "appearance"
        max_pixels = pixel_limit(params.shape[-1], 2 if ib is not None else 1, max_pixels)
    model = get_model(info.model)
    if tuple(info.parameters) != tuple(model.parameters):
        raise AppearError(f"appearance channels {list(info.parameters)} are not the {model.name} "
                          f"model's parameters {list(model.parameters)}",
                          where=str(appearance) if isinstance(appearance, (str, Path)) else None)
    sets = {"AIB" if ib is not None else "appearance": params}
    if ib is not None:
        if isinstance(ib, (str, Path)):
            ib_info, ib_params, ib_normals = read_strided(ib, stride, rows, quiet)
            if ib_info.model != info.model or ib_params.shape != params.shape:
                raise AppearError(f"IB appearance ({ib_info.model}, {ib_params.shape[1]} x "
                                  f"{ib_params.shape[0]}) does not match {source_name} "
                                  f"({info.model}, {params.shape[1]} x {params.shape[0]})", where=str(ib))
            if not np.allclose(ib_normals, normals, atol=1e-6):
                raise AppearError(f"IB appearance has other normals than {source_name}: not the same relief",
                                  where=str(ib))
        else:
            ib_params = np.asarray(ib, dtype=np.float32)
            if ib_params.shape != params.shape:
                raise ValueError(f"IB parameters {ib_params.shape} do not match {params.shape}")
        sets["IB"] = ib_params
    h, w = params.shape[:2]
    say(f"viewer: packing {w} x {h} pixels ({', '.join(sets)} and normals)", quiet=quiet)
    try:
        layout, text = pack_planes(sets, normals)
    except AppearError as exc:
        if exc.where is not None or not isinstance(appearance, (str, Path)):
            raise
        raise AppearError(exc.message, where=str(appearance)) from None
    note = ""
    if stride > 1:
        note = (f"{source_name} is {full[0]} x {full[1]} pixels, above the viewer's limit of "
                f"{max_pixels:,} pixels: every {ordinal(stride)} row and column is shown ({w} x {h}).")
        say(f"viewer: {note}", quiet=False)
    config = {"format": "appear-viewer", "version": 1, "model": model.name,
              "model_index": SHADER_MODELS[model.name], "parameters": list(model.parameters),
              "width": w, "height": h, "full_size": list(full), "stride": stride,
              "max_pixels": int(max_pixels), "note": note, "sets": list(sets), "planes": layout,
              "white": [float(v) for v in info.white], "illuminant": info.illuminant,
              "srgb_matrix": [float(v) for v in srgb_matrix(info.white).reshape(-1)],
              "light": list(light), "view": list(view), "source": source_name,
              "title": title or f"appear soft proof: {source_name}",
              "pitch_mm": info.metadata.get("pitch_mm"), "plot_zeniths": list(PLOT_ZENITHS)}
    page = build_page(config, text)
    write_text(out_html, page, inputs)
    return {"path": str(out_html), "width": w, "height": h, "full_size": list(full), "stride": stride,
            "sets": list(sets), "bytes": len(page.encode("utf-8")), "data_bytes": len(text),
            "note": note}


def ib_parameters(colour, primaries, stride: int = 1, colour_profile=None, xyz_scale=None,
                  rows: int = 128) -> np.ndarray:
    """IB parameters of every ``stride``-th row and column of a colour map.

    Article V interpolation of the flat XYZ, no slope adjustment: the viewer's IB set beside
    an AIB proof.

    Parameters
    ----------
    colour : str or os.PathLike
        The colour map, as :func:`appear_cli.softproof.pipeline.softproof` takes it.
    primaries : str, os.PathLike or dict
        The primaries' BRDF fit.
    stride : int, optional
        As :func:`read_strided`.
    colour_profile : str or os.PathLike, optional
        The colour map's profile (RGB/CMYK maps).
    xyz_scale : float, optional
        The colour map's XYZ scale, 1 or 100 (None: as
        :class:`~appear_cli.softproof.sources.ColourSource` finds it).
    rows : int, optional
        Rows per block read.

    Returns
    -------
    ndarray, shape (h, w, P)
        float32.
    """
    from appear_cli.softproof.aib import AIB
    from appear_cli.softproof.sources import ColourSource

    ib = AIB.from_files(primaries, None)
    with ColourSource(colour, ib.white, colour_profile, xyz_scale) as source:
        h, w = -(-source.height // stride), -(-source.width // stride)
        out = np.empty((h, w, ib.model.n_parameters), np.float32)
        for y0 in range(0, source.height, rows):
            y1 = min(y0 + rows, source.height)
            sel = np.arange(-(-y0 // stride) * stride, y1, stride)
            if not len(sel):
                continue
            xyz = source.rows(y0, y1)[sel - y0, ::stride].reshape(-1, 3)
            out[sel // stride] = ib(xyz, np.zeros(len(xyz))).reshape(len(sel), w, -1)
    return out


def check_viewer_output(path, inputs: tuple = ()) -> None:
    """Refuse a viewer output that is not an ``.html`` name, is an input, or has no folder.

    Parameters
    ----------
    path : str or os.PathLike
        The page's name.
    inputs : tuple, optional
        The run's input paths.

    Raises
    ------
    AppearError
        What :func:`appear_cli.fileio.check_output` refuses, or another extension.
    """
    from appear_cli.fileio import check_output

    check_output(path, inputs)
    if Path(path).suffix.lower() not in _SUFFIXES:
        raise AppearError(f"the viewer is an HTML page: give a name ending in .html "
                          f"(got {Path(path).suffix or 'no extension'!r})", where=str(path))


def softproof_with_viewer(viewer, colour, primaries, out_png, max_pixels: int | None = None,
                          **options) -> dict:
    """:func:`appear_cli.softproof.softproof` and its viewer page ``viewer`` (``--viewer``).

    The appearance TIFF is kept in a temporary folder unless ``appearance_out`` is given; with
    ``slopes`` the page also holds the IB parameters (no slope adjustment) for its IB/AIB
    toggle. The page starts at the proof's light and view.

    Parameters
    ----------
    viewer : str or os.PathLike
        The page (``.html``).
    colour, primaries, out_png
        As :func:`appear_cli.softproof.pipeline.softproof`.
    max_pixels : int, optional
        As :func:`pixel_limit`.
    **options
        Keywords of :func:`appear_cli.softproof.pipeline.softproof` (the fields of
        :class:`~appear_cli.softproof.options.SoftProofOptions`).

    Returns
    -------
    dict
        The proof's summary with ``"viewer"`` (:func:`write_viewer`'s) added.
    """
    import tempfile

    from appear_cli.softproof.options import SoftProofOptions, path_list
    from appear_cli.softproof.pipeline import softproof

    for old, new in SoftProofOptions.ALIASES.items():      # earlier spellings (color_profile)
        if old in options:
            options[new] = options.pop(old)
    inputs = path_list(colour, options.get("height"), options.get("normal_map"), primaries,
                       options.get("slopes"), options.get("colour_profile"))
    check_viewer_output(viewer, inputs + tuple(str(p) for p in (out_png, options.get("appearance_out"),
                                                         options.get("xyz_out"), options.get("json_out"))
                                        if p is not None))
    with tempfile.TemporaryDirectory(prefix="appear-viewer-") as tmp:
        keep = options.get("appearance_out")
        app = Path(keep) if keep else Path(tmp) / "appearance.tif"
        summary = softproof(colour, primaries, out_png, **dict(options, appearance_out=app))
        if not keep:
            summary["appearance"]["path"] = None
        from appear_cli.io.appearance import open_appearance

        from appear_cli.brdf.models import get_model

        with open_appearance(app) as src:
            max_pixels = pixel_limit(get_model(src.info.model).n_parameters,
                                     2 if options.get("slopes") is not None else 1, max_pixels)
            stride = stride_for(src.width, src.height, max_pixels)
        ib = None
        if options.get("slopes") is not None:
            ib = ib_parameters(colour, primaries, stride, options.get("colour_profile"),
                               options.get("xyz_scale"))
        light = options.get("light", "45,0")
        view = options.get("view", "0,0")
        summary["viewer"] = write_viewer(app, viewer, ib=ib, light=light, view=view,
                                         max_pixels=max_pixels, inputs=inputs,
                                         name=Path(str(colour)).name, quiet=options.get("quiet", True))
    if options.get("json_out") is not None:     # the summary again, now with the viewer
        from appear_cli.fileio import write_json

        write_json(options["json_out"], summary, inputs)
    return summary
