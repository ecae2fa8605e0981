"""Registries of the binary codecs: tag types and multi-process elements.

A codec knows one binary type signature and the XML element that stands for it in the
object model (the reference XML tree, see :mod:`appear_cli.iccmax.binary`):

- ``read(r, ctx) -> element``: ``r`` is a :class:`~.stream.ByteReader` whose window is the
  whole tag (or element) and whose position is just after the 8-byte type signature and
  reserved field (after the 12 bytes of signature, reserved and channel counts for an MPE
  element); it returns the XML element of the type, without ``TagSignature``.
- ``write(w, node, ctx, start)``: ``w`` is the :class:`~.stream.ByteWriter`, positioned just
  after the signature and reserved field the framework wrote; ``start`` is the absolute
  position of the tag's (element's) first byte, to which its internal offsets are relative.

Codecs register with :func:`register_tag_type` / :func:`register_element` when their
module is imported; :mod:`appear_cli.iccmax.binary` imports every codec module (the legacy
LUT types of ``legacy_luts`` included). Unknown type signatures are errors naming the tag.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

from appear_cli.errors import AppearError
from appear_cli.iccmax.binary.caps import MAX_DEPTH


def sig_int(text: str) -> int:
    """A 4-character signature as its 32-bit value ('mpet' -> 0x6D706574).

    Parameters
    ----------
    text : str
        The signature, 4 latin-1 characters.

    Returns
    -------
    int
        The big-endian value.
    """
    return int.from_bytes(text.encode("latin-1"), "big")


def sig_str(value: int) -> str:
    """A 32-bit signature as 4 characters (latin-1); the inverse of :func:`sig_int`.

    Parameters
    ----------
    value : int
        The signature's value.

    Returns
    -------
    str
        The 4 characters.
    """
    return value.to_bytes(4, "big").decode("latin-1")


class KeepRaw(Exception):
    """Raised by a reader whose tag cannot be written as the reference's XML.

    Such a tag holds what a text XML cannot; it is then kept as raw bytes, as for an
    unknown type.
    """


@dataclass(frozen=True)
class Codec:
    """One binary type: its signature, its XML element names and its two functions.

    Parameters
    ----------
    signature : str
        The type signature, 4 characters.
    xml_name : str
        The XML element name decode writes.
    read : callable
        ``read(r, ctx) -> element``, as the module's documentation describes.
    write : callable
        ``write(w, node, ctx, start)``, as the module's documentation describes.
    xml_aliases : tuple of str, optional
        Other XML names encode accepts for it.
    """

    signature: str
    xml_name: str
    read: Callable
    write: Callable
    xml_aliases: tuple = ()

    @property
    def sig(self) -> int:
        """The signature's 32-bit value (:func:`sig_int`)."""
        return sig_int(self.signature)


#: Tag types: 4-character type signature -> codec.
TAG_TYPES: dict[str, Codec] = {}
#: Tag types by XML element name (canonical names and aliases).
TAG_TYPES_BY_XML: dict[str, Codec] = {}
#: Multi-process elements: 4-character element signature -> codec.
ELEMENTS: dict[str, Codec] = {}
#: Multi-process elements by XML element name.
ELEMENTS_BY_XML: dict[str, Codec] = {}


def _register(codec: Codec, by_sig: dict, by_xml: dict) -> Codec:
    if len(codec.signature) != 4:
        raise ValueError(f"type signature {codec.signature!r} is not 4 characters")
    by_sig[codec.signature] = codec
    for name in (codec.xml_name, *codec.xml_aliases):
        by_xml[name] = codec
    return codec


def register_tag_type(codec: Codec) -> Codec:
    """Add a tag-type codec (a later registration of the same signature replaces it).

    Parameters
    ----------
    codec : Codec
        The codec.

    Returns
    -------
    Codec
        ``codec``, so that a module can keep it.

    Raises
    ------
    ValueError
        The signature is not 4 characters.
    """
    return _register(codec, TAG_TYPES, TAG_TYPES_BY_XML)


def register_element(codec: Codec) -> Codec:
    """Add a multi-process-element codec.

    Parameters
    ----------
    codec : Codec
        As :func:`register_tag_type`.

    Returns
    -------
    Codec
        ``codec``.
    """
    return _register(codec, ELEMENTS, ELEMENTS_BY_XML)


@dataclass(frozen=True)
class Context:
    """What codecs need besides the bytes or the node.

    Parameters
    ----------
    where : str
        The file (and tag) named in errors.
    base_dir : pathlib.Path or None, optional
        The folder that files named by an XML profile (imports, data files) are resolved in
        (encoding only).
    header : dict, optional
        The profile header's fields as :func:`appear_cli.iccmax.binary.header.header_info`
        gives them (colour spaces for lut and named-colour types).
    now : tuple of int, optional
        The date (year, month, day, hour, minute, second) written for ``CreationDateTime``
        "now".
    depth : int, optional
        Nesting of tag arrays / structures / sub-elements.
    """

    where: str
    base_dir: Path | None = None
    header: dict = field(default_factory=dict)
    now: tuple = (2000, 1, 1, 0, 0, 0)
    depth: int = 0

    def nested(self, what: str) -> "Context":
        """One level deeper; refuses beyond :data:`~.caps.MAX_DEPTH`.

        Parameters
        ----------
        what : str
            What is nested, named in the error.

        Returns
        -------
        Context
            A copy with ``depth`` one more.

        Raises
        ------
        AppearError
            The nesting would exceed ``MAX_DEPTH``.
        """
        if self.depth + 1 > MAX_DEPTH:
            raise AppearError(f"{what} nested deeper than {MAX_DEPTH} levels", where=self.where)
        return replace(self, depth=self.depth + 1)

    def at(self, where: str) -> "Context":
        """A copy naming another place in errors.

        Parameters
        ----------
        where : str
            The file and tag, e.g. ``"profile.icc: tag 'A2B0'"``.

        Returns
        -------
        Context
            The copy.
        """
        return replace(self, where=where)

    def fail(self, message: str):
        """Raise the error of a bad profile at ``where`` (an :class:`AppearError`, always).

        Parameters
        ----------
        message : str
            As :meth:`~appear_cli.iccmax.binary.stream.ByteReader.fail`.
        """
        raise AppearError(message, where=self.where)
