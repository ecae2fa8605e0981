"""The 128-byte profile header and the profile ID (ICC.1 7.2, ICC.2 7.2).

:func:`encode_header` reads the XML ``<Header>`` as the reference's
``CIccProfileXml::ParseBasic`` does (unknown elements ignored, a missing element is zero,
numbers read with ``atof``); :func:`decode_header` writes a ``<Header>`` that encodes back
to the same 128 bytes. :func:`profile_id` is the MD5 of the whole profile with the profile
flags (bytes 44-47), rendering intent (64-67) and profile ID (84-99) zeroed (ICC.1 7.2.18).
"""

from __future__ import annotations

import hashlib
import re

from appear_cli.iccmax.binary.numbers import atof, atoi, f16_to_float, float_to_f16, fmt_float
from appear_cli.iccmax.binary.stream import ByteReader, ByteWriter
from appear_cli.iccmax.binary.xmlutil import elements, hex_data, new, sig_text, sig_value, sub

HEADER_BYTES = 128
MAGIC = 0x61637370  # 'acsp'
#: First version that carries a profile ID (BCD 4.0).
VERSION_V4 = 0x04000000
#: The colour-encoding class 'cenc' never gets a profile ID (reference behaviour).
CLASS_CENC = 0x63656E63

FLAG_EMBEDDED, FLAG_EMBEDDED_ONLY, FLAG_MCS_SUBSET, FLAG_EXTENDED_PCS = 1, 2, 4, 8
ATTR_TRANSPARENCY, ATTR_MATTE, ATTR_NEGATIVE, ATTR_BW = 1, 2, 4, 8

_INTENTS = {"Perceptual": 0, "Relative Colorimetric": 1, "Relative": 1, "Saturation": 2,
            "Absolute Colorimetric": 3, "Absolute": 3}
_INTENT_NAMES = {0: "Perceptual", 1: "Relative Colorimetric", 2: "Saturation",
                 3: "Absolute Colorimetric"}


def profile_id(data: bytes) -> bytes:
    """MD5 over ``data`` with flags, rendering intent and profile ID zeroed (ICC.1 7.2.18).

    Parameters
    ----------
    data : bytes
        The whole profile, header first.

    Returns
    -------
    bytes
        The 16-byte digest, bytes 44-47 (flags), 64-67 (intent) and 84-99 (ID) taken as zero.
    """
    buf = bytearray(data[:HEADER_BYTES])
    buf[44:48] = bytes(4)
    buf[64:68] = bytes(4)
    buf[84:100] = bytes(16)
    h = hashlib.md5(buf)
    h.update(memoryview(data)[HEADER_BYTES:])
    return h.digest()


def _bcd(text: str) -> int:
    val = atoi(text)
    return ((val // 10) % 10) * 16 + (val % 10) if val >= 0 else 0


def _parse_version(text: str) -> int:
    """``ProfileVersion`` as ParseBasic reads it ("5.00" -> 0x05000000)."""
    parts = re.split(r"[.,]", text or "")
    major = _bcd(parts[0]) if parts else 0
    minor = _bcd(parts[1]) if len(parts) > 1 and parts[1] else 0
    # the reference keeps only the last character of the sub-class fields
    cmaj = _bcd(parts[2][-1:]) if len(parts) > 2 and parts[2] else 0
    cmin = _bcd(parts[3][-1:]) if len(parts) > 3 and parts[3] else 0
    return (major << 24) | (minor << 16) | (cmaj << 8) | cmin


def _date(text: str | None, now: tuple) -> tuple:
    if text is None:
        return (0,) * 6
    if text.strip().lower() == "now":
        return tuple(now)
    m = re.match(r"\s*(\d+)(?:-(\d+)(?:-(\d+)(?:T(\d+)(?::(\d+)(?::(\d+))?)?)?)?)?", text)
    if not m:
        return (0,) * 6
    return tuple(int(g) if g else 0 for g in m.groups())


def _hex_bytes(text: str | None, n: int) -> bytes:
    """``icXmlGetHexData`` into an ``n``-byte field (zero filled)."""
    return hex_data(text, n).ljust(n, b"\0")


def _text(node) -> str | None:
    return node.text if node is not None and node.text is not None else None


def encode_header(node, ctx) -> tuple[bytearray, dict]:
    """The 128 header bytes (size and ID still zero) and the fields codecs need.

    Parameters
    ----------
    node : lxml.etree._Element
        The XML ``<Header>`` element, read as ``CIccProfileXml::ParseBasic`` does (unknown
        elements ignored, a missing one zero).
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`); its
        ``now`` fills a missing or ``now`` creation date.

    Returns
    -------
    tuple of (bytearray, dict)
        The header bytes and the fields by name (see :func:`header_info`).
    """
    f = {"cmm": 0, "version": 0, "class": 0, "space": 0, "pcs": 0, "date": (0,) * 6,
         "platform": 0, "flags": 0, "manufacturer": 0, "model": 0, "attributes": 0,
         "intent": 0, "illuminant": (0.0, 0.0, 0.0), "illuminant_set": False, "creator": 0,
         "id": bytes(16), "spectral_pcs": 0, "range": (0, 0, 0), "birange": (0, 0, 0),
         "mcs": 0, "subclass": 0, "reserved": bytes(4)}
    for el in elements(node):
        name, text = el.tag, _text(el)
        if name == "ProfileVersion":
            f["version"] = _parse_version(text or "")
        elif name == "ProfileSubClassVersion":
            parts = re.split(r"[.,]", text or "")
            cmaj = atoi(parts[0][-1:]) & 0xFF if parts and parts[0] else 0
            cmin = atoi(parts[1][-1:]) & 0xFF if len(parts) > 1 and parts[1] else 0
            f["version"] = (f["version"] & 0xFFFF0000) | ((cmaj << 8) | cmin)
        elif name in ("PreferredCMMType", "ProfileDeviceClass", "ProfileDeviceSubClass",
                      "DataColourSpace", "PCS", "PrimaryPlatform", "DeviceManufacturer",
                      "DeviceModel", "ProfileCreator", "SpectralPCS", "MCS"):
            key = {"PreferredCMMType": "cmm", "ProfileDeviceClass": "class",
                   "ProfileDeviceSubClass": "subclass", "DataColourSpace": "space",
                   "PCS": "pcs", "PrimaryPlatform": "platform",
                   "DeviceManufacturer": "manufacturer", "DeviceModel": "model",
                   "ProfileCreator": "creator", "SpectralPCS": "spectral_pcs",
                   "MCS": "mcs"}[name]
            f[key] = sig_value(text)
        elif name == "CreationDateTime":
            f["date"] = _date(text, ctx.now)
        elif name == "ProfileFlags":
            flags = 0
            for attr, bit in (("EmbeddedInFile", FLAG_EMBEDDED),
                              ("UseWithEmbeddedDataOnly", FLAG_EMBEDDED_ONLY),
                              ("ExtendedRangePCS", FLAG_EXTENDED_PCS),
                              ("MCSNeedsSubset", FLAG_MCS_SUBSET)):
                if el.get(attr) == "true":
                    flags |= bit
            if el.get("VendorFlags") is not None:
                flags |= _hex_int(el.get("VendorFlags"))
            f["flags"] = flags
        elif name == "DeviceAttributes":
            attrs = 0
            for attr, value, bit in (("ReflectiveOrTransparency", "transparency",
                                      ATTR_TRANSPARENCY),
                                     ("GlossyOrMatte", "matte", ATTR_MATTE),
                                     ("MediaPolarity", "negative", ATTR_NEGATIVE),
                                     ("MediaColour", "blackAndWhite", ATTR_BW)):
                if el.get(attr) == value:
                    attrs |= bit
            if el.get("VendorSpecific") is not None:
                attrs |= _hex_int(el.get("VendorSpecific"), 64)
            f["attributes"] = attrs
        elif name == "RenderingIntent":
            f["intent"] = _INTENTS.get(text or "", 0)
        elif name == "PCSIlluminant":
            xyz = el.find("XYZNumber")
            if xyz is not None and all(xyz.get(k) is not None for k in "XYZ"):
                f["illuminant"] = tuple(atof(xyz.get(k)) for k in "XYZ")
        elif name == "ProfileID":
            f["id"] = _hex_bytes(text, 16)
        elif name in ("SpectralRange", "BiSpectralRange"):
            wl = el.find("Wavelengths")
            if wl is not None and all(wl.get(k) is not None for k in ("start", "end", "steps")):
                rng = (int(float_to_f16([atof(wl.get("start"))])[0]),
                       int(float_to_f16([atof(wl.get("end"))])[0]),
                       atoi(wl.get("steps")) & 0xFFFF)
                f["range" if name == "SpectralRange" else "birange"] = rng
        elif name == "Reserved":
            f["reserved"] = _hex_bytes(text, 4)
    w = ByteWriter()
    w.u32(0)
    for key in ("cmm", "version", "class", "space", "pcs"):
        w.u32(f[key])
    for v in f["date"]:
        w.u16(v)
    w.u32(MAGIC)
    for key in ("platform", "flags", "manufacturer", "model"):
        w.u32(f[key])
    w.u64(f["attributes"])
    w.u32(f["intent"])
    for v in f["illuminant"]:
        w.s15f16(v)
    w.u32(f["creator"])
    w.raw(f["id"])
    w.u32(f["spectral_pcs"])
    for v in (*f["range"], *f["birange"]):
        w.u16(v)
    w.u32(f["mcs"])
    w.u32(f["subclass"])
    w.raw(f["reserved"])
    return w.buf, f


def _hex_int(text: str, bits: int = 32) -> int:
    m = re.match(r"\s*(?:0[xX])?([0-9a-fA-F]+)", text or "")
    return int(m.group(1), 16) & ((1 << bits) - 1) if m else 0


def read_header_fields(r: ByteReader) -> dict:
    """The header's fields from the first 128 bytes.

    Parameters
    ----------
    r : ByteReader
        A reader at the start of the profile.

    Returns
    -------
    dict
        Field name -> value (signatures as integers, the illuminant as raw s15Fixed16).

    Raises
    ------
    AppearError
        Fewer than 128 bytes.
    """
    r.need(HEADER_BYTES, "the 128-byte header")
    f = {"size": r.u32(), "cmm": r.u32(), "version": r.u32(), "class": r.u32(),
         "space": r.u32(), "pcs": r.u32(), "date": tuple(r.u16() for _ in range(6)),
         "magic": r.u32(), "platform": r.u32(), "flags": r.u32(), "manufacturer": r.u32(),
         "model": r.u32(), "attributes": r.u64(), "intent": r.u32(),
         "illuminant_raw": tuple(r.i32() for _ in range(3)), "creator": r.u32(),
         "id": r.raw(16), "spectral_pcs": r.u32(),
         "range": tuple(r.u16() for _ in range(3)),
         "birange": tuple(r.u16() for _ in range(3)), "mcs": r.u32(), "subclass": r.u32(),
         "reserved": r.raw(4)}
    return f


def _version_text(v: int) -> tuple[str, str | None]:
    major, minor = (v >> 24) & 0xFF, (v >> 16) & 0xFF
    text = f"{major >> 4}{major & 15}" if major >> 4 else f"{major & 15}"
    text += f".{minor >> 4}{minor & 15}"
    sub_v = None
    if v & 0xFFFF:
        sub_v = f"{(v >> 8) & 0xFF}.{v & 0xFF}"
    return text, sub_v


def _range_node(parent, name: str, rng: tuple) -> None:
    start, end = f16_to_float([rng[0], rng[1]])
    sub(sub(parent, name), "Wavelengths", start=fmt_float(start), end=fmt_float(end),
        steps=rng[2])


def decode_header(f: dict):
    """A ``<Header>`` element that encodes back to the same 128 bytes.

    The size and, for v4+, the profile ID are recomputed on encoding.

    Parameters
    ----------
    f : dict
        The fields as :func:`read_header_fields` returns them.

    Returns
    -------
    lxml.etree._Element
        The ``<Header>`` element.
    """
    h = new("Header")
    sub(h, "PreferredCMMType", sig_text(f["cmm"]))
    version, sub_version = _version_text(f["version"])
    sub(h, "ProfileVersion", version)
    if sub_version:
        sub(h, "ProfileSubClassVersion", sub_version)
    sub(h, "ProfileDeviceClass", sig_text(f["class"]))
    if f["subclass"]:
        sub(h, "ProfileDeviceSubClass", sig_text(f["subclass"]))
    sub(h, "DataColourSpace", sig_text(f["space"]))
    sub(h, "PCS", sig_text(f["pcs"]))
    y, mo, d, hh, mi, s = f["date"]
    sub(h, "CreationDateTime", f"{y:04d}-{mo:02d}-{d:02d}T{hh:02d}:{mi:02d}:{s:02d}")
    if f["platform"]:
        sub(h, "PrimaryPlatform", sig_text(f["platform"]))
    flags = f["flags"]
    fl = {"EmbeddedInFile": "true" if flags & FLAG_EMBEDDED else "false",
          "UseWithEmbeddedDataOnly": "true" if flags & FLAG_EMBEDDED_ONLY else "false"}
    if flags & FLAG_EXTENDED_PCS:
        fl["ExtendedRangePCS"] = "true"
    if flags & FLAG_MCS_SUBSET:
        fl["MCSNeedsSubset"] = "true"
    vendor = flags & ~0xF
    if vendor:
        fl["VendorFlags"] = f"{vendor:08x}"
    sub(h, "ProfileFlags", **fl)
    if f["manufacturer"]:
        sub(h, "DeviceManufacturer", sig_text(f["manufacturer"]))
    if f["model"]:
        sub(h, "DeviceModel", sig_text(f["model"]))
    a = f["attributes"]
    da = {"ReflectiveOrTransparency": "transparency" if a & ATTR_TRANSPARENCY else "reflective",
          "GlossyOrMatte": "matte" if a & ATTR_MATTE else "glossy",
          "MediaPolarity": "negative" if a & ATTR_NEGATIVE else "positive",
          "MediaColour": "blackAndWhite" if a & ATTR_BW else "colour"}
    if a & ~0xF:
        da["VendorSpecific"] = f"{a & ~0xF:016x}"
    sub(h, "DeviceAttributes", **da)
    intent = f["intent"]
    sub(h, "RenderingIntent", _INTENT_NAMES.get(intent, "Perceptual"))
    ill = sub(h, "PCSIlluminant")
    x, yy, z = (v / 65536.0 for v in f["illuminant_raw"])
    sub(ill, "XYZNumber", X=_fixed_text(x), Y=_fixed_text(yy), Z=_fixed_text(z))
    sub(h, "ProfileCreator", sig_text(f["creator"]))
    if any(f["id"]):
        sub(h, "ProfileID", f["id"].hex().upper())
    if f["spectral_pcs"]:
        sub(h, "SpectralPCS", sig_text(f["spectral_pcs"]))
    if any(f["range"]):
        _range_node(h, "SpectralRange", f["range"])
    if any(f["birange"]):
        _range_node(h, "BiSpectralRange", f["birange"])
    if f["mcs"]:
        sub(h, "MCS", sig_text(f["mcs"]))
    if any(f["reserved"]):
        sub(h, "Reserved", f["reserved"].hex().upper())
    return h


def _fixed_text(v: float) -> str:
    """An s15Fixed16 value as a decimal that reads back to the same fixed-point number."""
    return repr(float(v)) if v != int(v) else str(int(v))


def header_info(f: dict) -> dict:
    """Header fields codecs look at (colour spaces and ranges), from either direction.

    Parameters
    ----------
    f : dict
        The fields of :func:`encode_header` or :func:`read_header_fields`.

    Returns
    -------
    dict
        Version, class, colour spaces, spectral ranges and MCS, those present in ``f``.
    """
    return {k: f[k] for k in ("version", "class", "space", "pcs", "spectral_pcs", "range",
                              "birange", "mcs") if k in f}
