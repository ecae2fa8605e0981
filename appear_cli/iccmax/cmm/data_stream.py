"""``appear apply`` on a colour data file (CSV or the reference's text format), streamed:
:func:`run_colour_data` reads, runs and writes :data:`~appear_cli.io.colourdata.CHUNK_ROWS`
colours at a time (:class:`~appear_cli.io.colourdata.ColourDataStream`,
:func:`~appear_cli.io.colourdata.colour_data_writer`), so memory does not grow with the
file's length; the output (and a ``--trace`` file) appears only when every colour has run.
The bytes are those of the whole-file computation: every colour runs on its own.
"""

from __future__ import annotations

import contextlib

import numpy as np

from appear_cli.errors import AppearError


def run_colour_data(links, first_input, input_path, output_path, inputs: tuple, encoding=None,
                    pixels=None, trace_out=None, chunk_rows: int | None = None,
                    wavelengths=None) -> dict:
    """Run the chain of ``links`` over a colour data file, a block of colours at a time.

    The output is checked before the data is read; the colours are streamed in blocks of
    ``chunk_rows`` (:class:`~appear_cli.io.colourdata.ColourDataStream`), so memory does not
    grow with the file's length.

    Parameters
    ----------
    links, first_input, input_path, output_path, inputs, encoding, pixels, trace_out
        As :func:`appear_cli.iccmax.cmm.apply.apply_data`.
    chunk_rows : int, optional
        Colours per block (None: :data:`appear_cli.io.colourdata.CHUNK_ROWS`).
    wavelengths : optional
        As :func:`appear_cli.iccmax.cmm.apply.apply_data`: they name spectral output channels
        (:func:`~appear_cli.iccmax.cmm.output.channel_labels`).

    Returns
    -------
    dict
        The summary: ``chain``, ``src``, ``dst``, ``colours``, ``traced``.

    Raises
    ------
    AppearError
        An output refused, a malformed data file, a channel count that differs from the
        chain's, or a trace index outside the data.
    """
    from appear_cli.iccmax.cmm.trace import check_trace_pixels, trace_stream
    from appear_cli.iccmax.cmm.chain import Chain
    from appear_cli.iccmax.cmm.formats import OUTPUT_ENCODINGS
    from appear_cli.iccmax.cmm.output import channel_labels
    from appear_cli.io.colourdata import (CHUNK_ROWS, ColourData, ColourDataStream,
                                          check_colour_data_output, colour_data_writer)

    size = int(chunk_rows or CHUNK_ROWS)
    check_colour_data_output(output_path, inputs)      # before reading: o.tif, '.', a device...
    data = ColourDataStream(input_path)
    if data.space is not None:
        chain = Chain(links, src_space=data.space)
        in_encoding = data.encoding
    else:
        chain = Chain(links, first_input=True if first_input is None else first_input)
        in_encoding = "icEncodeFloat"
    named = data.space == "nmcl"
    if not named and data.n_channels != chain.n_in:
        raise AppearError(f"the data has {data.n_channels} channels, the chain takes "
                          f"{chain.n_in}", where=str(input_path))
    out_encoding = OUTPUT_ENCODINGS[encoding][1] if encoding else "icEncodeFloat"
    space, _ = chain.output_space_for_encoding()
    header = ColourData(np.empty((0, 0)), space=space, encoding=out_encoding,
                        channels=channel_labels(chain, wavelengths))
    if pixels is not None and pixels.size and pixels[0] < 0:
        check_trace_pixels(pixels, 1 << 62, "colours", input_path)
    done = 0
    with contextlib.ExitStack() as stack:
        stream = (stack.enter_context(trace_stream(trace_out, inputs))
                  if pixels is not None else None)
        writer = stack.enter_context(colour_data_writer(output_path, header, inputs=inputs))
        for block in data.chunks(size):
            k = block.values.shape[0]
            if pixels is not None:
                sel = pixels[(pixels >= done) & (pixels < done + k)]
                if sel.size:
                    labels = [f"pixel {i} (line {i + 1} of the data)" for i in sel]
                    if named:
                        chain.trace(block.values[sel - done, :1], labels, output_encoding=out_encoding,
                                    stream=stream, names=[block.names[i - done] for i in sel])
                    else:
                        chain.trace(block.values[sel - done], labels, in_encoding, out_encoding,
                                    input_space=block.space, stream=stream)
            if named:
                values = chain.run_named(block.names, block.values[:, 0], out_encoding)
            else:
                values = chain.run(block.values, in_encoding, out_encoding, input_space=block.space)
            writer.write(values)
            done += k
        # an index past the end is known once every colour was read (nothing is written then)
        check_trace_pixels(pixels, done, "colours", input_path)
    return {"chain": [repr(x) for x in chain.xforms], "src": "nmcl" if named else chain.src_space,
            "dst": chain.dst_space, "colours": done,
            "traced": 0 if pixels is None else int(pixels.size)}


#: The earlier spelling of :func:`run_colour_data` (issue #17 item 7), kept for callers.
run_color_data = run_colour_data
