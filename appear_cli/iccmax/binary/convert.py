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
    """``"xml"`` or ``"icc"`` for an output path (``to`` overrides the extension); any
    other extension is refused (``hint`` ends the message)."""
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
    """``YYYY-MM-DDTHH:MM:SS`` -> a 6-tuple; ``now``: the current UTC time; None: None."""
    if text is None:
        return None
    if text.strip().lower() == "now":
        return tuple(time.gmtime()[:6])
    m = re.fullmatch(r"(\d{4})-(\d{2})-(\d{2})(?:T(\d{2}):(\d{2}):(\d{2}))?", text.strip())
    if not m:
        raise AppearError(f"bad date {text!r}: YYYY-MM-DD[THH:MM:SS] or now expected")
    return tuple(int(g) if g else 0 for g in m.groups())


def default_now() -> tuple:
    """The date written for ``CreationDateTime`` "now": ``SOURCE_DATE_EPOCH`` (UTC) when set,
    else 2000-01-01T00:00:00, so that the same input gives the same bytes."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return tuple(time.gmtime(int(epoch))[:6])
    return (2000, 1, 1, 0, 0, 0)


def xml_bytes(root) -> bytes:
    """The XML text of a profile tree (UTF-8, declaration, indented)."""
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def read_any(path):
    """(tree, kind) of a profile file, XML or binary, told by its first bytes."""
    from appear_cli.fileio import require_file
    from appear_cli.iccmax.binary import decode_file, sniff_file
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    p = require_file(path, "profile")
    if sniff_file(p):
        return decode_file(p), "icc"
    return parse_xml_file(p), "xml"


def convert_file(src, dst, to: str | None = None, now: tuple | None = None) -> dict:
    """Convert the profile ``src`` into ``dst`` (atomically; ``src`` is never overwritten).

    Returns ``{"input": "xml"|"icc", "output": ..., "bytes": n}``.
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
    """Encode profile XML text and write the binary to ``output`` atomically; returns its
    length. ``CreationDateTime`` "now" becomes the current UTC time (the writer asked for
    it); any other date is written as the XML says."""
    from appear_cli.fileio import atomic_output
    from appear_cli.iccmax.binary import encode
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    where = where or str(output)
    root = parse_xml_string(text, where)
    data = encode(root, base_dir=base_dir, where=where, now=parse_date("now"))
    with atomic_output(output, inputs) as tmp:
        tmp.write_bytes(data)
    return len(data)
