"""Small ICC.1 tag types: ``dateTimeType`` ('dtim'), ``measurementType`` ('meas') and
``viewingConditionsType`` ('view') (ICC.1 10.7, 10.14, 10.28), in the reference's XML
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
from appear_cli.iccmax.binary.types_spectral import (_ILLUMINANT_NAMES, _OBSERVER_NAMES,
                                                     ILLUMINANTS, OBSERVERS)
from appear_cli.iccmax.binary.xmlutil import elements, new, sub

GEOMETRIES = {"Geometry Unknown": 0, "Geometry 0-45 or 45-0": 1, "Geometry 0-d or d-0": 2}
FLARES = {"Flare 0": 0, "Flare 100": 1}


def _verified(read_fn, write_fn):
    """A reader that keeps the tag raw unless its XML writes back the same bytes."""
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
    x = (v - (1 << 32) if v >= 1 << 31 else v) / 65536.0
    return repr(x) if x != int(x) else str(int(x))


def _xyz_attrs(r, what):
    return dict(zip("XYZ", (_fixed(r.u32(what)) for _ in range(3))))


def _write_xyz(w, el):
    for k in "XYZ":
        w.s15f16(atof(el.get(k)) if el is not None and el.get(k) is not None else 0.0)


# -- dateTimeType ----------------------------------------------------------------------------

def _write_dtim(w, node, ctx, start):
    el = node.find("DateTime")
    if el is None:
        ctx.fail("dateTimeType without <DateTime>")
    m = re.match(r"\s*(\d+)-(\d+)-(\d+)T(\d+):(\d+):(\d+)", el.text or "")
    for v in (tuple(int(g) for g in m.groups()) if m else (0,) * 6):
        w.u16(v)


def _read_dtim(r, ctx):
    y, mo, d, h, mi, s = (r.u16("date") for _ in range(6))
    node = new("dateTimeType")
    sub(node, "DateTime", f"{y}-{mo:02d}-{d:02d}T{h:02d}:{mi:02d}:{s:02d}")
    return node


register_tag_type(Codec("dtim", "dateTimeType", _verified(_read_dtim, _write_dtim),
                        _write_dtim))

# -- measurementType -------------------------------------------------------------------------


def _write_meas(w, node, ctx, start):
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
    obs = r.u32("standard observer")
    backing = _xyz_attrs(r, "measurement backing")
    geo, flare, ill = r.u32("geometry"), r.u32("flare"), r.u32("illuminant")
    names = {v: k for k, v in GEOMETRIES.items()}, {v: k for k, v in FLARES.items()}
    if obs not in _OBSERVER_NAMES or geo not in names[0] or flare not in names[1] or \
            ill not in _ILLUMINANT_NAMES:
        raise KeepRaw("measurement enumeration")
    node = new("measurementType")
    sub(node, "StandardObserver", _OBSERVER_NAMES[obs])
    sub(node, "MeasurementBacking", **backing)
    sub(node, "Geometry", names[0][geo])
    sub(node, "Flare", names[1][flare])
    sub(node, "StandardIlluminant", _ILLUMINANT_NAMES[ill])
    return node


register_tag_type(Codec("meas", "measurementType", _verified(_read_meas, _write_meas),
                        _write_meas))

# -- viewingConditionsType -------------------------------------------------------------------


def _write_view(w, node, ctx, start):
    _write_xyz(w, node.find("IlluminantXYZ"))
    _write_xyz(w, node.find("SurroundXYZ"))
    el = node.find("IllumType")
    w.u32(ILLUMINANTS.get(el.text or "", 0) if el is not None and el.text else 0)


def _read_view(r, ctx):
    ill = _xyz_attrs(r, "illuminant XYZ")
    sur = _xyz_attrs(r, "surround XYZ")
    kind = r.u32("illuminant type")
    if kind not in _ILLUMINANT_NAMES:
        raise KeepRaw("illuminant type")
    node = new("viewingConditionsType")
    sub(node, "IlluminantXYZ", **ill)
    sub(node, "SurroundXYZ", **sur)
    sub(node, "IllumType", _ILLUMINANT_NAMES[kind])
    return node


register_tag_type(Codec("view", "viewingConditionsType", _verified(_read_view, _write_view),
                        _write_view))
