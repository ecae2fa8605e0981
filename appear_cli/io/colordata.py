"""The earlier, American spellings of :mod:`appear_cli.io.colourdata` (issue #17 item 7).

The colour data reader and writer now live in :mod:`appear_cli.io.colourdata` under British
names. This module keeps the earlier import path and names working for scripts and notebooks
written against them: every name here is the very object of the new module, not a copy.

============================  ==================================
Earlier spelling              Now
============================  ==================================
``ColorData``                 ``ColourData``
``ColorDataStream``           ``ColourDataStream``
``ColorDataWriter``           ``ColourDataWriter``
``read_color_data``           ``read_colour_data``
``write_color_data``          ``write_colour_data``
``color_data_writer``         ``colour_data_writer``
``check_color_data_output``   ``check_colour_data_output``
``NOT_COLOR_DATA_SUFFIXES``   ``NOT_COLOUR_DATA_SUFFIXES``
============================  ==================================

The names that had no American spelling (``space_channels``, ``read_csv``, ``CHUNK_ROWS``, ...)
are re-exported unchanged. New code imports :mod:`appear_cli.io.colourdata`.
"""

from __future__ import annotations

from appear_cli.io.colourdata import (CHUNK_ROWS, ENCODINGS, MAX_CHANNELS, MAX_ROWS, NAMED,
                                      NOT_COLOUR_DATA_SUFFIXES, ColourData, ColourDataStream,
                                      ColourDataWriter, check_colour_data_output,
                                      colour_data_writer, format_csv, format_reference_text,
                                      is_number, read_colour_data, read_csv, read_reference_text,
                                      space_channels, write_colour_data)

#: The earlier spelling of each renamed name -> the name it is now in :mod:`appear_cli.io.colourdata`.
EARLIER_SPELLINGS = {
    "ColorData": "ColourData",
    "ColorDataStream": "ColourDataStream",
    "ColorDataWriter": "ColourDataWriter",
    "read_color_data": "read_colour_data",
    "write_color_data": "write_colour_data",
    "color_data_writer": "colour_data_writer",
    "check_color_data_output": "check_colour_data_output",
    "NOT_COLOR_DATA_SUFFIXES": "NOT_COLOUR_DATA_SUFFIXES",
}

ColorData = ColourData
ColorDataStream = ColourDataStream
ColorDataWriter = ColourDataWriter
read_color_data = read_colour_data
write_color_data = write_colour_data
color_data_writer = colour_data_writer
check_color_data_output = check_colour_data_output
NOT_COLOR_DATA_SUFFIXES = NOT_COLOUR_DATA_SUFFIXES

__all__ = ["CHUNK_ROWS", "ENCODINGS", "MAX_CHANNELS", "MAX_ROWS", "NAMED", "format_csv",
           "format_reference_text", "is_number", "read_csv", "read_reference_text",
           "space_channels", *EARLIER_SPELLINGS, *EARLIER_SPELLINGS.values()]
