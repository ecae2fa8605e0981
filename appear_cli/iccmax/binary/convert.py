"""Conversion between the two encodings of a profile (``appear convert``).

The input's encoding is told by its first bytes ('acsp' at byte 36: binary; otherwise
XML), never by its name; the output's by ``to`` or else by its extension (``.xml``;
``.icc`` / ``.icm``). Binary output is what ``iccFromXml`` writes; XML output is the tree
:func:`~appear_cli.iccmax.binary.decode` gives, which converts back to the same bytes.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

from lxml import etree

from appear_cli.errors import AppearError

#: Output extensions and the encoding each one means.
EXTENSIONS = {".xml": "xml", ".icc": "icc", ".icm": "icc"}


def output_format(path, to: str | None = None, hint: str = "; name it so or give --to xml|icc"
                  ) -> str:
    """``"xml"`` or ``"icc"`` for an output path (``to`` overrides the extension).

    Parameters
    ----------
    path : str or pathlib.Path
        The output path; its extension is one of :data:`EXTENSIONS`.
    to : str or None, optional
        ``"xml"`` or ``"icc"``; None: told by the extension.
    hint : str, optional
        The end of the message for any other extension.

    Returns
    -------
    str
        ``"xml"`` or ``"icc"``.

    Raises
    ------
    AppearError
        An unknown ``to``, or an extension that says neither.
    """
    if to is not None:
        if to not in ("xml", "icc"):
            raise AppearError(f"unknown output format {to!r} (xml or icc)", where=str(path))
        return to
    fmt = EXTENSIONS.get(Path(path).suffix.lower())
    if fmt is None:
        raise AppearError("the output's extension says neither XML (.xml) nor binary "
                          f"(.icc, .icm){hint}", where=str(path))
    return fmt


def parse_date(text: str | None) -> tuple | None:
    """``YYYY-MM-DDTHH:MM:SS`` -> a 6-tuple; ``now``: the current UTC time; None: None.

    Parameters
    ----------
    text : str or None
        ``YYYY-MM-DD``, ``YYYY-MM-DDTHH:MM:SS`` or ``now``.

    Returns
    -------
    tuple of int or None
        (year, month, day, hour, minute, second), the time zero for a date alone.

    Raises
    ------
    AppearError
        Any other text.
    """
    if text is None:
        return None
    if text.strip().lower() == "now":
        return tuple(time.gmtime()[:6])
    m = re.fullmatch(r"(\d{4})-(\d{2})-(\d{2})(?:T(\d{2}):(\d{2}):(\d{2}))?", text.strip())
    if not m:
        raise AppearError(f"bad date {text!r}: YYYY-MM-DD[THH:MM:SS] or now expected")
    return tuple(int(g) if g else 0 for g in m.groups())


def default_now() -> tuple:
    """The date written for ``CreationDateTime`` "now", fixed so that output is deterministic.

    ``SOURCE_DATE_EPOCH`` (UTC) when set, else 2000-01-01T00:00:00, so that the same input
    gives the same bytes.

    Returns
    -------
    tuple of int
        (year, month, day, hour, minute, second).
    """
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return tuple(time.gmtime(int(epoch))[:6])
    return (2000, 1, 1, 0, 0, 0)


def xml_bytes(root) -> bytes:
    """The XML text of a profile tree (UTF-8, declaration, indented).

    Parameters
    ----------
    root : lxml.etree._Element
        The ``<IccProfile>`` element (indented in place).

    Returns
    -------
    bytes
        The document, ending with a newline.
    """
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def read_any(path):
    """(tree, kind) of a profile file, XML or binary, told by its first bytes.

    Parameters
    ----------
    path : str or pathlib.Path
        The profile file.

    Returns
    -------
    tuple of (lxml.etree._Element, str)
        The XML tree and ``"icc"`` or ``"xml"``.

    Raises
    ------
    AppearError
        A missing file, bad XML or a bad binary profile.
    """
    from appear_cli.fileio import require_file
    from appear_cli.iccmax.binary import decode_file, sniff_file
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    p = require_file(path, "profile")
    if sniff_file(p):
        return decode_file(p), "icc"
    return parse_xml_file(p), "xml"


def convert_file(src, dst, to: str | None = None, now: tuple | None = None) -> dict:
    """Convert the profile ``src`` into ``dst`` (atomically; ``src`` is never overwritten).

    XML to XML goes through the binary form, so the output is normalised.

    Parameters
    ----------
    src : str or pathlib.Path
        The input profile, XML or binary (:func:`read_any`).
    dst : str or pathlib.Path
        The output file.
    to : str or None, optional
        As :func:`output_format`.
    now : tuple of int or None, optional
        The date for ``CreationDateTime`` "now"; None: :func:`default_now`.

    Returns
    -------
    dict
        ``{"input": "xml"|"icc", "output": "xml"|"icc", "bytes": n}``.

    Raises
    ------
    AppearError
        A bad input, an output that would overwrite the input, or an unknown format.
    """
    from appear_cli.fileio import atomic_output, check_output
    from appear_cli.iccmax.binary import encode

    fmt = output_format(dst, to)
    check_output(dst, (src,))
    root, kind = read_any(src)
    if fmt == "icc":
        data = encode(root, base_dir=Path(src).parent, where=str(src),
                      now=now or default_now())
    else:
        if kind == "xml":  # XML to XML: through the binary form, normalised
            from appear_cli.iccmax.binary import decode

            root = decode(encode(root, base_dir=Path(src).parent, where=str(src),
                                 now=now or default_now()), str(src))
        data = xml_bytes(root)
    with atomic_output(dst, (src,)) as tmp:
        tmp.write_bytes(data)
    return {"input": kind, "output": fmt, "bytes": len(data)}


def write_binary_from_xml(text: str, output, inputs: tuple = (), where: str | None = None,
                          base_dir=None) -> int:
    """Encode profile XML text and write the binary to ``output`` atomically.

    ``CreationDateTime`` "now" becomes the current UTC time (the writer asked for it); any
    other date is written as the XML says.

    Parameters
    ----------
    text : str
        The profile's XML.
    output : str or pathlib.Path
        The binary file written.
    inputs : tuple, optional
        Paths the output must not overwrite.
    where : str or None, optional
        The name in errors; None: ``output``.
    base_dir : pathlib.Path or None, optional
        As :func:`~appear_cli.iccmax.binary.encode`.

    Returns
    -------
    int
        The binary's length in bytes.

    Raises
    ------
    AppearError
        Bad XML or a profile that does not encode.
    """
    from appear_cli.fileio import atomic_output
    from appear_cli.iccmax.binary import encode
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    where = where or str(output)
    root = parse_xml_string(text, where)
    data = encode(root, base_dir=base_dir, where=where, now=parse_date("now"))
    with atomic_output(output, inputs) as tmp:
        tmp.write_bytes(data)
    return len(data)
