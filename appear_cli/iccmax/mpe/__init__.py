"""Multi-processing elements (iccMAX ``multiProcessElementType``) as array functions.

``parse_element(node, base_dir, limits=None)`` reads any element node of the reference XML
format (the registry :data:`ELEMENTS`: name -> parser); ``parse_mpe(tag_node, base_dir)``
reads a ``multiProcessElementType`` tag (or its ``MultiProcessElements`` child) into an
:class:`ElementChain`. Every element has ``n_in``, ``n_out`` and
``apply(x, env=None)``: ``x`` of shape (..., n_in) -> (..., n_out) float32, ``env`` a
mapping of CMM environment variables (``{"tI": 30.0}``). Parsing compiles calculator
programs once; problems raise :class:`~appear_cli.errors.AppearError` naming the file, line
and element.
"""

from __future__ import annotations

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, env_table
from appear_cli.iccmax.mpe.calculator import CalculatorElement, parse_calculator
from appear_cli.iccmax.mpe.cam import JabToXYZElement, XYZToJabElement, parse_cam
from appear_cli.iccmax.mpe.chain import ElementChain
from appear_cli.iccmax.mpe.clut import CLutElement, ExtCLutElement, parse_clut
from appear_cli.iccmax.mpe.curves import CurveSetElement, parse_curve_set
from appear_cli.iccmax.mpe.matrix import MatrixElement, parse_matrix
from appear_cli.iccmax.mpe.spectral import EmissionMatrixElement, InvEmissionMatrixElement, parse_emission
from appear_cli.iccmax.mpe.tint import TintArrayElement, parse_tint
from appear_cli.iccmax.mpe.tonemap import ToneMapElement, parse_tonemap
from appear_cli.iccmax.xmlsafe import where_of

#: Element name in the XML -> parser(node, base_dir, limits).
ELEMENTS = {
    "CalculatorElement": parse_calculator,
    "CurveSetElement": parse_curve_set,
    "MatrixElement": parse_matrix,
    "CLutElement": parse_clut,
    "ExtCLutElement": parse_clut,
    "TintArrayElement": parse_tint,
    "JabToXYZElement": parse_cam,
    "XYZToJabElement": parse_cam,
    "ToneMapElement": parse_tonemap,
    "EmissionMatrixElement": parse_emission,
    "InvEmissionMatrixElement": parse_emission,
}


def parse_element(node, base_dir, limits: Limits | None = None) -> Element:
    """Parse one element node (``CalculatorElement``, ``CurveSetElement``, ...).

    Every parser of :data:`ELEMENTS` takes these parameters.

    Parameters
    ----------
    node : lxml.etree._Element
        The element's XML (its tag names the element).
    base_dir : pathlib.Path
        The profile's folder, where files the element imports resolve (and only there).
    limits : Limits or None, optional
        The size caps checked before allocating (None: ``DEFAULT_LIMITS``).

    Returns
    -------
    Element
        The parsed element.

    Raises
    ------
    AppearError
        An unsupported element, or one that is not well formed or exceeds the caps.
    """
    limits = limits or DEFAULT_LIMITS
    parser = ELEMENTS.get(node.tag)
    if parser is None:
        raise AppearError(f"unsupported multi-processing element <{node.tag}> (supported: "
                          f"{', '.join(sorted(ELEMENTS))})", where=where_of(node))
    return parser(node, base_dir, limits)


def parse_mpe(tag_node, base_dir, limits: Limits | None = None) -> ElementChain:
    """Parse a ``multiProcessElementType`` tag (or ``MultiProcessElements``) into a chain.

    Parameters
    ----------
    tag_node : lxml.etree._Element
        The tag's type element, or its ``MultiProcessElements``.
    base_dir, limits
        As :func:`parse_element`.

    Returns
    -------
    ElementChain
        The elements in order, with the tag's channel counts.

    Raises
    ------
    AppearError
        No ``MultiProcessElements``, channel counts that are not integers or do not agree,
        an element that does not parse.
    """
    node = tag_node
    if node.tag != "MultiProcessElements":
        node = tag_node.find("MultiProcessElements")
        if node is None:
            raise AppearError(f"<{tag_node.tag}> has no MultiProcessElements", where=where_of(tag_node))
    w = where_of(node)
    try:
        n_in = int(node.get("InputChannels")) if node.get("InputChannels") else None
        n_out = int(node.get("OutputChannels")) if node.get("OutputChannels") else None
    except ValueError:
        raise AppearError("InputChannels / OutputChannels must be integers", where=w) from None
    elems = [parse_element(c, base_dir, limits) for c in node if isinstance(c.tag, str)]
    return ElementChain(elems, n_in, n_out, w)


__all__ = [
    "CLutElement", "CalculatorElement", "CurveSetElement", "ELEMENTS", "Element", "ElementChain",
    "EmissionMatrixElement", "InvEmissionMatrixElement",
    "ExtCLutElement", "JabToXYZElement", "Limits", "MatrixElement", "TintArrayElement", "ToneMapElement",
    "XYZToJabElement", "env_table", "parse_element", "parse_mpe",
]
