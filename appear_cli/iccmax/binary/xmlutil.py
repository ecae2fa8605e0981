"""Small helpers between XML nodes and binary values, shared by the codecs.

Signatures are read from text as the reference's ``icGetSigVal`` reads them (0 characters: 0;
1-3: padded with spaces; 4: as they are; 6: two characters and a hex number, ``nc0005``;
8-9: hex, ``6D630005h``) and written back by :func:`sig_text` in a form that reads back to
the same value.
"""

from __future__ import annotations

from lxml import etree

from appear_cli.iccmax.binary.numbers import atof, atoi, fmt_float


def sig_value(text: str | None) -> int:
    """``icGetSigVal`` of a text (the forms of the module's documentation).

    Parameters
    ----------
    text : str or None
        The signature as the XML writes it.

    Returns
    -------
    int
        The 32-bit value.
    """
    s = text or ""
    b = s.encode("latin-1", errors="replace")
    n = len(b)
    if n == 0:
        return 0
    if n <= 3:
        return int.from_bytes(b.ljust(4, b" "), "big")
    if n == 6:
        return ((b[0] << 24) + (b[1] << 16) + hex_prefix(s[2:])) & 0xFFFFFFFF
    if n in (8, 9):
        return hex_prefix(s)
    return int.from_bytes(b[:4], "big")


def hex_prefix(s: str) -> int:
    """``sscanf("%x")``: leading hex digits (after blanks and an optional 0x), else 0.

    Parameters
    ----------
    s : str
        The text.

    Returns
    -------
    int
        The value, as 32 bits.
    """
    s = s.lstrip()
    if s[:2].lower() == "0x":
        s = s[2:]
    digits = ""
    for c in s:
        if c in "0123456789abcdefABCDEF":
            digits += c
        else:
            break
    return int(digits, 16) & 0xFFFFFFFF if digits else 0


def hex_data(text: str | None, limit: int | None = None) -> bytes:
    """``icXmlGetHexData``: pairs of hex digits, other characters skipped.

    Parameters
    ----------
    text : str or None
        The hex text.
    limit : int or None, optional
        The most bytes read; None: all.

    Returns
    -------
    bytes
        The bytes.
    """
    out = bytearray()
    s = text or ""
    i, n = 0, len(s)
    hexd = "0123456789abcdefABCDEF"
    while i < n and (limit is None or len(out) < limit):
        if i + 1 < n and s[i] in hexd and s[i + 1] in hexd:
            out.append(int(s[i:i + 2], 16))
            i += 2
        else:
            i += 1
    return bytes(out)


def _printable(c: int) -> bool:
    return 0x20 <= c < 0x7F and c not in (0x3C, 0x3E, 0x26)


def sig_text(value: int) -> str:
    """A text that :func:`sig_value` reads back as ``value``.

    Parameters
    ----------
    value : int
        The 32-bit signature.

    Returns
    -------
    str
        Four characters when printable, else the two-character or ``XXXXXXXXh`` hex form;
        empty for 0.
    """
    if value == 0:
        return ""
    b = value.to_bytes(4, "big")
    if all(_printable(c) for c in b) and b[0] != 0x20:
        return b.decode("ascii")
    if _printable(b[0]) and _printable(b[1]) and b[0] != 0x20 and not (value & 0xFFFF) >> 16:
        return b[:2].decode("ascii") + f"{value & 0xFFFF:04X}"
    return f"{value:08X}h"


def node_sig(node, name: str) -> int:
    """Signature in the first text of child ``name`` (0 when absent or empty).

    Parameters
    ----------
    node : lxml.etree._Element or None
        The parent element.
    name : str
        The child's name.

    Returns
    -------
    int
        As :func:`sig_value`.
    """
    child = node.find(name) if node is not None else None
    return sig_value(child.text) if child is not None else 0


def child_text(node, name: str, default: str | None = None) -> str | None:
    """The text of child ``name`` ("" when it is empty).

    Parameters
    ----------
    node, name
        As :func:`node_sig`.
    default : str or None, optional
        Returned when there is no such child.

    Returns
    -------
    str or None
        The text.
    """
    child = node.find(name) if node is not None else None
    if child is None:
        return default
    return child.text if child.text is not None else ""


def elements(node):
    """Element children of ``node`` (comments and processing instructions skipped).

    Parameters
    ----------
    node : lxml.etree._Element or None
        The parent (None: no children).

    Returns
    -------
    list of lxml.etree._Element
        The children in document order.
    """
    return [c for c in node if isinstance(c.tag, str)] if node is not None else []


def sub(parent, name: str, text: str | None = None, **attrib) -> etree._Element:
    """Append ``<name attrib>text</name>`` to ``parent``.

    Parameters
    ----------
    parent : lxml.etree._Element
        The parent element.
    name : str
        The new element's name.
    text : str or None, optional
        Its text; None: none.
    **attrib
        Its attributes (values written with :class:`str`).

    Returns
    -------
    lxml.etree._Element
        The new element.
    """
    el = etree.SubElement(parent, name, {k: str(v) for k, v in attrib.items()})
    if text is not None:
        el.text = text
    return el


def new(name: str, text: str | None = None, **attrib) -> etree._Element:
    """A new element ``<name attrib>text</name>`` without a parent.

    Parameters
    ----------
    name, text, **attrib
        As :func:`sub`.

    Returns
    -------
    lxml.etree._Element
        The element.
    """
    el = etree.Element(name, {k: str(v) for k, v in attrib.items()})
    if text is not None:
        el.text = text
    return el


def cdata(text: str) -> etree.CDATA:
    """Text to be written as a CDATA section.

    Parameters
    ----------
    text : str
        The text (without ``]]>``).

    Returns
    -------
    lxml.etree.CDATA
        The value to assign to an element's ``text``.
    """
    return etree.CDATA(text)


def xyz_attrs(x: float, y: float, z: float) -> dict:
    """The ``X`` / ``Y`` / ``Z`` attributes of an ``<XYZNumber>``, as :func:`fmt_float` prints.

    Parameters
    ----------
    x, y, z : float
        The tristimulus values, as the tag stores them.

    Returns
    -------
    dict
        Attribute name -> text.
    """
    return {"X": fmt_float(x), "Y": fmt_float(y), "Z": fmt_float(z)}


def attr_float(node, name: str, default: float = 0.0) -> float:
    """Attribute ``name`` of ``node`` read with ``atof``.

    Parameters
    ----------
    node : lxml.etree._Element or None
        The element.
    name : str
        The attribute.
    default : float, optional
        Returned when the attribute (or the node) is absent.

    Returns
    -------
    float
        The value.
    """
    v = node.get(name) if node is not None else None
    return atof(v) if v is not None else default


def function_type(node, known, what: str, ctx) -> int:
    """The ``FunctionType`` of a ``<FormulaSegment>`` / ``<ParametricCurve>`` (``atoi``).

    Parameters
    ----------
    node : lxml.etree._Element
        The segment or curve element.
    known : container of int
        The types the writer can encode.
    what : str
        The element named in the error.
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`).

    Returns
    -------
    int
        The function type.

    Raises
    ------
    AppearError
        No ``FunctionType``, or one not among ``known``.
    """
    if node.get("FunctionType") is None:
        ctx.fail(f"{what} without FunctionType")
    ftype = atoi(node.get("FunctionType"))
    if ftype not in known:
        ctx.fail(f"{what} FunctionType {ftype} is not supported")
    return ftype
