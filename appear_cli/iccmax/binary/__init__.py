"""Binary ICC profiles (ICC.2 iccMAX v5 and ICC.1 v2/v4): one object model, two encodings.

The object model is the reference XML tree (lxml) that :mod:`appear_cli.iccmax.profile`
loads and runs. :func:`decode` turns the bytes of a binary profile into that tree;
:func:`encode` turns a tree into the bytes the ICC reference's ``iccFromXml`` writes from it
(same tag order, padding, alignment and profile ID). XML -> binary -> XML -> binary is the
identity. See docs/binary.md.

Codecs for tag types and multi-process elements live in one module per concern and
register into :data:`TAG_TYPES` / :data:`ELEMENTS` (:mod:`.registry`); importing this
package imports them all.
"""

from __future__ import annotations

from pathlib import Path

from appear_cli.iccmax.binary.profile import (decode, encode, is_binary, read_tag,
                                              read_tag_table, write_tag)
from appear_cli.iccmax.binary.registry import (ELEMENTS, TAG_TYPES, Codec, Context,
                                               register_element, register_tag_type)

# codec modules register themselves on import (order does not matter)
from appear_cli.iccmax.binary import (calc, mpe, types_basic, types_composite,  # noqa: F401,E402
                                      types_gamut, types_icc1, types_lut, types_spectral)

try:  # developer binary-B's ICC.1 LUT types
    from appear_cli.iccmax.binary import legacy_luts  # noqa: F401
except ImportError as _exc:  # pragma: no cover - only while that module does not exist
    if "legacy_luts" not in str(_exc):
        raise

__all__ = ["decode", "encode", "is_binary", "read_tag", "write_tag", "read_tag_table",
           "TAG_TYPES", "ELEMENTS", "Codec", "Context", "register_tag_type",
           "register_element", "decode_file", "encode_file", "sniff_file", "legacy_binary"]


def sniff_file(path) -> bool:
    """True when the file at ``path`` starts like a binary ICC profile.

    Parameters
    ----------
    path : str or pathlib.Path
        The file; only its first 40 bytes are read.

    Returns
    -------
    bool
        As :func:`~appear_cli.iccmax.binary.profile.is_binary`.
    """
    with open(path, "rb") as fh:
        return is_binary(fh.read(40))


def decode_file(path):
    """The XML tree of the binary profile at ``path`` (errors name the file).

    Parameters
    ----------
    path : str or pathlib.Path
        The binary profile.

    Returns
    -------
    lxml.etree._Element
        As :func:`decode`.

    Raises
    ------
    AppearError
        A missing file, one larger than
        :data:`~appear_cli.iccmax.binary.caps.MAX_PROFILE_BYTES`, or a bad profile.
    """
    from appear_cli.errors import AppearError
    from appear_cli.fileio import require_file
    from appear_cli.iccmax.binary.caps import MAX_PROFILE_BYTES

    p = require_file(path, "profile")
    if p.stat().st_size > MAX_PROFILE_BYTES:
        raise AppearError(f"profile larger than {MAX_PROFILE_BYTES} bytes", where=str(p))
    return decode(p.read_bytes(), str(p))


def encode_file(path, now: tuple | None = None) -> bytes:
    """The binary form of the XML profile at ``path`` (imports resolve in its folder).

    Parameters
    ----------
    path : str or pathlib.Path
        The XML profile.
    now : tuple of int or None, optional
        As :func:`encode`.

    Returns
    -------
    bytes
        The binary profile.

    Raises
    ------
    AppearError
        Bad XML or a profile that does not encode.
    """
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    p = Path(path)
    root = parse_xml_file(p)
    return encode(root, base_dir=p.parent, where=str(p), now=now)


def legacy_binary(path) -> bool:
    """True when ``path`` is a binary ICC.1 profile (version 2 or 4, 'acsp' at byte 36).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    bool
        False for iccMAX (v5) binaries, XML and unreadable files.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(40)
    except OSError:
        return False
    return is_binary(head) and head[8] < 5
