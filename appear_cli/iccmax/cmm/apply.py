"""A chain over a TIFF image or a colour data file: :func:`apply_profiles` (``appear
apply``), streaming block by block, with chosen pixels traced (:meth:`Chain.trace
<appear_cli.iccmax.cmm.chain.Chain.trace>`).

:func:`apply_profiles` checks the options common to both inputs and dispatches:
:func:`apply_tiff` streams an image block by block, :func:`apply_data` runs the colours
of a data file (the reference's text format or CSV). Every user mistake raises
:class:`~appear_cli.errors.AppearError`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm.chain import Chain, Link
from appear_cli.iccmax.cmm.formats import OUTPUT_ENCODINGS, is_tiff
from appear_cli.iccmax.binary import legacy_binary
from appear_cli.iccmax.cmm.lcms import apply_icc
from appear_cli.iccmax.cmm.trace import check_trace_pixels, trace_stream
from appear_cli.iccmax.cmm.output import (channel_labels, write_preview, tiff_layout,
                                          tiff_metadata, tiff_output_dtype)

#: The values of ``direction``: None (the input decides; TIFF and CSV: forward).
DIRECTIONS = (None, "forward", "reverse")
#: The values of ``cmm``.
CMMS = ("native", "lcms")


def as_links(profiles, intent: int | None = None) -> list[Link]:
    """The chain's links from ``profiles`` as :func:`apply_profiles` takes them.

    Parameters
    ----------
    profiles
        Items each a :class:`Link` (kept; its intent is ``intent`` when it has none),
        a ``(path, env)`` pair (env: name -> value for that profile alone; ``(path,)``
        and an env of None mean no values) or a path or loaded profile.
    intent
        The reference's intent number for every link without one (None: each
        profile's header intent).

    Returns
    -------
    list of Link
        One link per item, in order.
    """
    links = []
    for item in profiles:
        if isinstance(item, Link):
            links.append(item if item.intent is not None or intent is None
                         else Link(item.profile, intent, item.env, item.pcc))
        elif isinstance(item, (tuple, list)):
            path, env = item[0], (item[1] if len(item) > 1 else {}) or {}
            links.append(Link(path, intent, dict(env)))
        else:
            links.append(Link(item, intent, {}))
    return links


def apply_profiles(profiles, input_path, output_path, *, intent: int | None = None,
                   direction: str | None = None, encoding: str | None = None,
                   quiet: bool = True, block_rows: int | None = None,
                   preview=None, tile: int | None = None, compress: bool = False,
                   planar: bool = False, trace=None, trace_out=None,
                   threads: int | None = None, embed: bool = False,
                   cmm: str = "native", wavelengths=None) -> dict:
    """Run a chain of iccMAX profiles over a TIFF image or a colour data file.

    Checks the options common to both kinds of input, sends a chain holding a binary
    ICC v2 / v4 profile to littleCMS when ``cmm="lcms"``, then dispatches to
    :func:`apply_tiff` or :func:`apply_data` by the input's name. ICC.1 v2 / v4 profiles
    otherwise run natively in float (:mod:`~appear_cli.iccmax.cmm.icc1`).

    Parameters
    ----------
    profiles
        ``[(path, env), ...]`` (env: name -> value for that profile alone) or
        :class:`Link` objects (see :func:`as_links`).
    input_path, output_path
        A TIFF image (8/16-bit or float32) or a colour data file (the reference's text
        format, ``.txt``, or CSV); the output is of the same kind.
    intent
        The reference's intent number for every profile (None: each profile's header
        intent).
    direction
        'forward' (device -> PCS first) or 'reverse' (PCS -> device first) for TIFF and
        CSV input; a reference-format data file declaring its colour space decides the
        direction itself (a PCS space goes through B2Ax). None: forward.
    encoding
        Output 'float32', '16' or '8' (:data:`~appear_cli.iccmax.cmm.formats.OUTPUT_ENCODINGS`;
        TIFF: unit values x 65535 or x 255, rounded and clipped; data files: the
        reference's 16- and 8-bit encodings). None: for TIFF float32 when the output is a
        PCS (XYZ, Lab, spectral) or the input is float, else the input's bit depth; for
        data files icEncodeFloat.
    quiet
        No progress on stderr.
    block_rows, preview, tile, compress, planar
        TIFF only (see :func:`apply_tiff`); a data file with ``preview``, ``tile``,
        ``compress`` or ``planar`` is refused.
    trace
        Pixel indices in reading order (TIFF: ``y * width + x``; data files: the
        colour's line, from 0) whose calculator trace (:meth:`Chain.trace`, the
        reference's ``-debugcalc`` format) is written while the input is processed.
    trace_out
        Where the trace goes: a path (written atomically) or a text stream; None: stderr.
    threads, embed
        TIFF only (see :func:`apply_tiff`); a data file with ``embed`` is refused.
    cmm
        'native' or 'lcms' (littleCMS for chains holding a binary ICC v2 / v4 profile,
        8-bit images; no ``embed``, no ``trace``).
    wavelengths
        The output channels' wavelengths (``--wavelengths``: a
        :class:`~appear_cli.colorimetry.Grid` or ``START:END:STEP``), which name them in the
        TIFF's description or the data file's header; None: as
        :func:`~appear_cli.iccmax.cmm.output.channel_labels` finds them. Checked against the
        output channels.

    Returns
    -------
    dict
        A summary: ``chain`` (each transform's repr), ``src`` and ``dst`` spaces,
        ``pixels`` (TIFF) or ``colours`` (data file), ``traced``; for TIFF also
        ``encoding``, ``clipped_samples`` and, with a preview, ``preview_clipped``.

    Raises
    ------
    AppearError
        A user mistake: an unknown option value, channels that do not match the chain,
        a trace pixel outside the input, TIFF-only options for a data file, an output
        that would overwrite an input.
    """
    if direction not in DIRECTIONS:
        raise AppearError(f"unknown direction {direction!r} (forward or reverse)")
    if encoding is not None and encoding not in OUTPUT_ENCODINGS:
        raise AppearError(f"unknown output encoding {encoding!r}; one of "
                          + ", ".join(OUTPUT_ENCODINGS))
    links = as_links(profiles, intent)
    inputs = tuple(str(l.profile) for l in links if not hasattr(l.profile, "header"))
    inputs = inputs + (str(input_path),)
    if links and cmm not in CMMS:
        raise AppearError(f"unknown CMM {cmm!r} (native or lcms)")
    for l in links:
        p = str(getattr(l.profile, "path", l.profile))
        if cmm == "lcms" and legacy_binary(p):   # binary ICC.1 (v2/v4) through littleCMS
            if embed:
                raise AppearError("--embed is available with the native CMM only", where=p)
            if trace:
                raise AppearError("--trace follows iccMAX calculator elements; ICC v2/v4 "
                                  "profiles (littleCMS) have none", where=p)
            if wavelengths is not None:
                raise AppearError("--wavelengths names spectral output; littleCMS runs ICC "
                                  "v2/v4 profiles, which have none", where=p)
            return apply_icc([str(getattr(x.profile, "path", x.profile)) for x in links],
                             input_path, output_path, intent=intent, encoding=encoding,
                             quiet=quiet, planar=planar)
    first_input = None if direction is None else direction == "forward"
    pixels = None if trace is None else np.unique(np.asarray(list(trace), dtype=np.int64))
    if trace_out is not None and not hasattr(trace_out, "write") and \
            Path(trace_out).resolve() == Path(output_path).resolve():
        raise AppearError("the trace and the output would be the same file",
                          where=str(trace_out))
    if is_tiff(input_path):
        return apply_tiff(links, input_path, output_path, inputs=inputs,
                          first_input=first_input, encoding=encoding, quiet=quiet,
                          block_rows=block_rows, preview=preview, tile=tile,
                          compress=compress, planar=planar, pixels=pixels,
                          trace_out=trace_out, threads=threads, embed=embed,
                          wavelengths=wavelengths)
    if embed:
        raise AppearError("--embed writes the profile into a TIFF output; the input is a "
                          "colour data file", where=str(input_path))
    tiff_only = [name for name, given in (("--preview", preview is not None), ("--tile", tile is not None),
                                          ("--compress", compress), ("--planar", planar)) if given]
    if tiff_only:  # they were silently ignored for a data file
        raise AppearError(f"{', '.join(tiff_only)}: only for TIFF images; this input is a colour data file",
                          where=str(input_path))
    return apply_data(links, input_path, output_path, inputs=inputs, first_input=first_input,
                      encoding=encoding, pixels=pixels, trace_out=trace_out,
                      wavelengths=wavelengths)


def apply_tiff(links: list[Link], input_path, output_path, *, inputs: tuple,
               first_input: bool | None = None, encoding: str | None = None,
               quiet: bool = True, block_rows: int | None = None, preview=None,
               tile: int | None = None, compress: bool = False, planar: bool = False,
               pixels: np.ndarray | None = None, trace_out=None, threads: int | None = None,
               embed: bool = False, wavelengths=None) -> dict:
    """Run a chain over a TIFF image, block by block (:func:`apply_profiles`' TIFF path).

    Pixels are read as unit values (8-bit / 255, 16-bit / 65535, float as is), run in
    chunks of rows (on threads, :func:`~appear_cli.iccmax.cmm.stream.run_tiff`) and
    written chunk by chunk to a temporary file renamed on success, so memory does not
    grow with the image. Every output is checked before any is written.

    Parameters
    ----------
    links
        The chain's links (:func:`as_links`).
    input_path, output_path
        TIFF images.
    inputs
        The run's input files (profiles and image), which no output may replace.
    first_input
        True: the first profile runs device -> PCS (forward); False: PCS -> device.
        None: forward.
    encoding
        As :func:`apply_profiles`.
    quiet
        No progress on stderr.
    block_rows
        Rows per chunk (default about :data:`~appear_cli.iccmax.cmm.stream.CHUNK_PIXELS`).
    preview
        Also write a PNG of an XYZ or Lab result (sRGB, Bradford-adapted from the PCS
        white to D65, at most 1024 pixels a side, every k-th pixel).
    tile
        Write square tiles of that size (a multiple of 16) instead of strips.
    compress
        zlib-compress the tiles (tiled output, 256 when no size is given).
    planar
        One plane per channel (uncompressed).
    pixels
        Sorted unique pixel indices (``y * width + x``) to trace, or None.
    trace_out
        As :func:`apply_profiles`.
    threads
        Chunks run on this many threads (None: every core); the output is the same
        bytes whatever the number (:mod:`~appear_cli.iccmax.cmm.stream`).
    embed
        Write the chain's last profile into the output (binary, tag 34675;
        :mod:`~appear_cli.iccmax.cmm.embed`).
    wavelengths
        As :func:`apply_profiles`.

    Returns
    -------
    dict
        ``chain``, ``src``, ``dst``, ``pixels``, ``traced``, ``encoding``,
        ``clipped_samples`` and, with a preview, ``preview_clipped`` (the fraction of
        preview pixels clipped to the sRGB gamut).
    """
    from appear_cli.fileio import check_output
    from appear_cli.iccmax.cmm.stream import run_tiff
    from appear_cli.io.tiff import TIFF_SUFFIXES, TiffWriter, open_tiff
    from appear_cli.progress import Progress

    # every output checked before any is written (a bad --preview replaced the image)
    check_output(output_path, inputs, suffixes=TIFF_SUFFIXES)
    if preview is not None:
        check_output(preview, inputs + (str(output_path),), suffixes=(".png",))
    if trace_out is not None and not hasattr(trace_out, "write"):
        check_output(trace_out, inputs)

    chain = Chain(links, first_input=True if first_input is None else first_input)
    with open_tiff(input_path) as reader:
        if reader.channels != chain.n_in:
            raise AppearError(f"the image has {reader.channels} channels, the chain "
                              f"takes {chain.n_in} ({chain.src_space.strip() or 'MCS'})",
                              where=str(input_path))
        out_dtype = tiff_output_dtype(chain, reader.dtype, encoding)
        meta = tiff_metadata(links, chain, out_dtype, wavelengths)
        progress = Progress("apply", total=reader.height, quiet=quiet)
        step = max(1, -(-max(reader.width, reader.height) // 1024))
        thumb = []
        if preview is not None and chain.dst_space not in ("XYZ ", "Lab "):
            raise AppearError("a preview needs XYZ or Lab output, the chain gives "
                              f"{chain.dst_space!r}", where=str(preview))
        layout = tiff_layout(tile, compress, planar, output_path)
        if embed:
            from appear_cli.iccmax.cmm.embed import profile_bytes

            last = chain.xforms[-1].profile
            layout["icc_profile"] = profile_bytes(last)
            if last.header.colour_space == "CMYK" and chain.n_out == 4:
                layout["photometric"] = "separated"     # as the profile says
        width = reader.width
        check_trace_pixels(pixels, width * reader.height, "pixels", input_path)
        with trace_stream(trace_out, inputs) as stream, \
                TiffWriter(output_path, width, reader.height, chain.n_out, out_dtype,
                           metadata=meta, inputs=inputs, **layout) as writer:

            def before(y0, x):
                p0 = y0 * width
                sel = pixels[(pixels >= p0) & (pixels < p0 + x.shape[0])]
                if sel.size:
                    chain.trace(x[sel - p0], [f"pixel {i} (x {i % width}, y {i // width})"
                                              for i in sel], stream=stream)

            def keep(y0, y):
                rows = np.arange(y0, y0 + y.shape[0])
                thumb.append(y[(rows % step) == 0][:, ::step])

            stats = run_tiff(chain, reader, writer, out_dtype, threads=threads,
                             block_rows=block_rows, before=None if pixels is None else before,
                             keep=None if preview is None else keep, progress=progress)
        progress.close()
    summary = {"chain": [repr(x) for x in chain.xforms], "src": chain.src_space,
               "dst": chain.dst_space, "pixels": reader.width * reader.height,
               "traced": 0 if pixels is None else int(pixels.size),
               "encoding": out_dtype, "clipped_samples": stats["clipped_samples"]}
    if preview is not None:
        summary["preview_clipped"] = write_preview(
            preview, np.concatenate(thumb), chain, inputs + (str(output_path),))
    return summary


def apply_data(links: list[Link], input_path, output_path, *, inputs: tuple,
               first_input: bool | None = None, encoding: str | None = None,
               pixels: np.ndarray | None = None, trace_out=None, wavelengths=None) -> dict:
    """Run a chain over the colours of a data file (:func:`apply_profiles`' data path).

    A file declaring its colour space (the reference's text format) decides the chain's
    direction and its input encoding; otherwise (CSV) the values are floats run in the
    direction ``first_input``. Named colours (``nmcl``) go through the chain's named
    colour profile by name.

    Parameters
    ----------
    links
        The chain's links (:func:`as_links`).
    input_path, output_path
        Colour data files (``.txt``: the reference's format, or ``.csv``).
    inputs
        The run's input files, which the output may not replace.
    first_input
        As :func:`apply_tiff`; used only when the file declares no colour space.
    encoding
        Output '8', '16' or 'float32' (the reference's icEncode8Bit, icEncode16Bit,
        icEncodeFloat); None: icEncodeFloat.
    pixels
        Sorted unique line indices (from 0) to trace, or None.
    trace_out, wavelengths
        As :func:`apply_profiles`.

    Returns
    -------
    dict
        ``chain``, ``src``, ``dst``, ``colours``, ``traced``.
    """
    from appear_cli.iccmax.cmm.data_stream import run_colour_data

    # streamed: a block of colours at a time, whatever the file's length (issue #13)
    return run_colour_data(links, first_input, input_path, output_path, inputs, encoding,
                           pixels, trace_out, wavelengths=wavelengths)
