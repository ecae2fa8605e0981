"""Small ICC.1 tag types: ``dateTimeType``, ``measurementType``, ``viewingConditionsType``.

The signatures 'dtim', 'meas' and 'view' (ICC.1 10.7, 10.14, 10.28), in the reference's XML
(``CIccTagXmlDateTime``, ``CIccTagXmlMeasurement``, ``CIccTagXmlViewingConditions``).

Enumerations go by the reference's names; a value without a name, or any other detail the
XML cannot give back byte for byte, keeps the tag raw (each reader checks that its XML
encodes to the bytes it read).
"""

from __future__ import annotations

import re

from appear_cli.iccmax.binary.numbers import atof
from appear_cli.iccmax.binary.registry import Codec, KeepRaw, register_tag_type
from appear_cli.iccmax.binary.stream import ByteWriter
from appear_cli.iccmax.binary.types_spectral import (ILLUMINANT_NAMES, OBSERVER_NAMES,
                                                     ILLUMINANTS, OBSERVERS)
from appear_cli.iccmax.binary.xmlutil import elements, new, sub

#: ``measurementType`` geometry names, as the reference writes them -> the encoded value (ICC.1 10.14).
GEOMETRIES = {"Geometry Unknown": 0, "Geometry 0-45 or 45-0": 1, "Geometry 0-d or d-0": 2}
#: ``measurementType`` flare names -> the encoded value (0 % and 100 %, ICC.1 10.14).
FLARES = {"Flare 0": 0, "Flare 100": 1}


def _verified(read_fn, write_fn):
    """A reader that keeps the tag raw unless its XML writes back the same bytes.

    Parameters
    ----------
    read_fn : callable
        The type's reader, ``read_fn(r, ctx) -> element``.
    write_fn : callable
        The type's writer, ``write_fn(w, node, ctx, start)``, run on what ``read_fn`` made.

    Returns
    -------
    callable
        ``read(r, ctx) -> element``, raising :class:`~.registry.KeepRaw` when the round trip
        gives other bytes than the tag's.
    """
    def read(r, ctx):
        start = r.pos
        node = read_fn(r, ctx)
        w = ByteWriter()
        write_fn(w, node, ctx, 0)
        if w.getvalue() != bytes(r.data[start:r.end]):
            raise KeepRaw(node.tag)
        return node
    return read


def _fixed(v: int) -> str:
    """An s15Fixed16Number's text: its value, without ``.0`` when whole.

    Parameters
    ----------
    v : int
        The number's 32 bits as an unsigned integer (two's complement).

    Returns
    -------
    str
        ``repr`` of ``v / 65536`` (signed), or the integer when it is whole.
    """
    x = (v - (1 << 32) if v >= 1 << 31 else v) / 65536.0
    return repr(x) if x != int(x) else str(int(x))


def _xyz_attrs(r, what):
    """Read an XYZNumber (three s15Fixed16Number) as the attributes ``X``, ``Y``, ``Z``.

    Parameters
    ----------
    r : ByteReader
        The reader, at the number.
    what : str
        What the number is, for errors.

    Returns
    -------
    dict
        ``{"X": text, "Y": text, "Z": text}`` (:func:`_fixed`).
    """
    return dict(zip("XYZ", (_fixed(r.u32(what)) for _ in range(3))))


def _write_xyz(w, el):
    """Write an XYZNumber from an element's ``X``, ``Y``, ``Z`` attributes (0 when missing).

    Parameters
    ----------
    w : ByteWriter
        The writer.
    el : lxml.etree._Element or None
        The element (``<MeasurementBacking>``, ``<IlluminantXYZ>``); None writes zeros.
    """
    for k in "XYZ":
        w.s15f16(atof(el.get(k)) if el is not None and el.get(k) is not None else 0.0)


# -- dateTimeType ----------------------------------------------------------------------------

def _write_dtim(w, node, ctx, start):
    """Encode a ``dateTimeType``: year, month, day, hours, minutes, seconds as uInt16.

    Parameters
    ----------
    w : ByteWriter
        The tag's writer, positioned after its type signature and reserved field.
    node : lxml.etree._Element
        The element; ``<DateTime>`` holds ``YYYY-MM-DDTHH:MM:SS`` (zeros when it does not parse,
        as the reference writes them).
    ctx : Context
        Names the tag when ``<DateTime>`` is missing.
    start : int
        The tag's first byte in the file; a date holds no offsets, so it is not used.

    Raises
    ------
    AppearError
        No ``<DateTime>``.
    """
    el = node.find("DateTime")
    if el is None:
        ctx.fail("dateTimeType without <DateTime>")
    m = re.match(r"\s*(\d+)-(\d+)-(\d+)T(\d+):(\d+):(\d+)", el.text or "")
    for v in (tuple(int(g) for g in m.groups()) if m else (0,) * 6):
        w.u16(v)


def _read_dtim(r, ctx):
    """Decode a ``dateTimeType`` body (six uInt16) into ``<DateTime>YYYY-MM-DDTHH:MM:SS``.

    Parameters
    ----------
    r : ByteReader
        At the year, month, day, hours, minutes and seconds; a tag too short fails through it.
    ctx : Context
        Not needed by this type (the registry passes it to every reader).

    Returns
    -------
    lxml.etree._Element
        ``<dateTimeType>``, the date without a time zone, as ``CIccTagXmlDateTime`` writes it.
    """
    y, mo, d, h, mi, s = (r.u16("date") for _ in range(6))
    node = new("dateTimeType")
    sub(node, "DateTime", f"{y}-{mo:02d}-{d:02d}T{h:02d}:{mi:02d}:{s:02d}")
    return node


register_tag_type(Codec("dtim", "dateTimeType", _verified(_read_dtim, _write_dtim),
                        _write_dtim))

# -- measurementType -------------------------------------------------------------------------


def _write_meas(w, node, ctx, start):
    """Encode a ``measurementType``: observer, backing XYZ, geometry, flare, illuminant.

    The elements are looked for in that order, each after the previous one, as the
    reference's ``icXmlFindNode`` chain does; what is missing or unnamed encodes as 0.

    Parameters
    ----------
    w : ByteWriter
        As :func:`_write_dtim`.
    node : lxml.etree._Element
        The element: ``<StandardObserver>``, ``<MeasurementBacking X= Y= Z=>``, ``<Geometry>``,
        ``<Flare>``, ``<StandardIlluminant>`` by the names of :data:`OBSERVERS`,
        :data:`GEOMETRIES`, :data:`FLARES` and :data:`ILLUMINANTS`.
    ctx : Context
        Unused: every value has a default.
    start : int
        Unused, as for :func:`_write_dtim`.
    """
    # the reference looks for each element after the previous one (icXmlFindNode chain)
    kids = elements(node)
    names = [k.tag for k in kids]
    order = ["StandardObserver", "MeasurementBacking", "Geometry", "Flare", "StandardIlluminant"]
    found, pos = {}, 0
    for name in order:
        if name in names[pos:]:
            i = names.index(name, pos)
            found[name] = kids[i]
            pos = i
        else:
            break
    text = lambda n: (found[n].text or "") if n in found else None  # noqa: E731
    w.u32(OBSERVERS.get(text("StandardObserver") or "", 0))
    _write_xyz(w, found.get("MeasurementBacking"))
    w.u32(GEOMETRIES.get(text("Geometry") or "", 0))
    w.u32(FLARES.get(text("Flare") or "", 0))
    w.u32(ILLUMINANTS.get(text("StandardIlluminant") or "", 0))


def _read_meas(r, ctx):
    """Decode a ``measurementType`` body (ICC.1 10.14) into the reference's named elements.

    Parameters
    ----------
    r : ByteReader
        At the observer (uInt32), the backing's XYZNumber, then geometry, flare and
        illuminant (uInt32 each).
    ctx : Context
        Passed by the registry; an unnamed value keeps the tag raw rather than failing.

    Returns
    -------
    lxml.etree._Element
        ``<measurementType>`` with its five elements in the order :func:`_write_meas` reads.

    Raises
    ------
    KeepRaw
        An observer, geometry, flare or illuminant value the reference has no name for.
    """
    obs = r.u32("standard observer")
    backing = _xyz_attrs(r, "measurement backing")
    geo, flare, ill = r.u32("geometry"), r.u32("flare"), r.u32("illuminant")
    names = {v: k for k, v in GEOMETRIES.items()}, {v: k for k, v in FLARES.items()}
    if obs not in OBSERVER_NAMES or geo not in names[0] or flare not in names[1] or \
            ill not in ILLUMINANT_NAMES:
        raise KeepRaw("measurement enumeration")
    node = new("measurementType")
    sub(node, "StandardObserver", OBSERVER_NAMES[obs])
    sub(node, "MeasurementBacking", **backing)
    sub(node, "Geometry", names[0][geo])
    sub(node, "Flare", names[1][flare])
    sub(node, "StandardIlluminant", ILLUMINANT_NAMES[ill])
    return node


register_tag_type(Codec("meas", "measurementType", _verified(_read_meas, _write_meas),
                        _write_meas))

# -- viewingConditionsType -------------------------------------------------------------------


def _write_view(w, node, ctx, start):
    """Encode a ``viewingConditionsType``: illuminant XYZ, surround XYZ, illuminant type.

    Parameters
    ----------
    w : ByteWriter
        As :func:`_write_dtim`.
    node : lxml.etree._Element
        ``<IlluminantXYZ>``, ``<SurroundXYZ>`` (absolute, cd/m^2) and ``<IllumType>`` by its
        :data:`ILLUMINANTS` name.
    ctx : Context
        Unused, as for :func:`_write_meas`.
    start : int
        Unused, as for :func:`_write_dtim`.
    """
    _write_xyz(w, node.find("IlluminantXYZ"))
    _write_xyz(w, node.find("SurroundXYZ"))
    el = node.find("IllumType")
    w.u32(ILLUMINANTS.get(el.text or "", 0) if el is not None and el.text else 0)


def _read_view(r, ctx):
    """Decode a ``viewingConditionsType`` body (ICC.1 10.28).

    Parameters
    ----------
    r : ByteReader
        At the illuminant and surround XYZNumbers, then the illuminant type (uInt32).
    ctx : Context
        As for :func:`_read_meas`.

    Returns
    -------
    lxml.etree._Element
        ``<viewingConditionsType>``: ``<IlluminantXYZ>``, ``<SurroundXYZ>``, ``<IllumType>``.

    Raises
    ------
    KeepRaw
        An illuminant type the reference has no name for.
    """
    ill = _xyz_attrs(r, "illuminant XYZ")
    sur = _xyz_attrs(r, "surround XYZ")
    kind = r.u32("illuminant type")
    if kind not in ILLUMINANT_NAMES:
        raise KeepRaw("illuminant type")
    node = new("viewingConditionsType")
    sub(node, "IlluminantXYZ", **ill)
    sub(node, "SurroundXYZ", **sur)
    sub(node, "IllumType", ILLUMINANT_NAMES[kind])
    return node


register_tag_type(Codec("view", "viewingConditionsType", _verified(_read_view, _write_view),
                        _write_view))
