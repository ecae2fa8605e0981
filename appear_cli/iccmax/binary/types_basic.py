"""Basic tag types: texts, signatures, XYZ numbers and numeric arrays (ICC.2 clause 10).

XML forms are the reference's (``IccTagXml.cpp``): ``<TextData>`` (or ``<HexTextData>``)
for ``textType`` / ``utf8Type`` / ``utf16Type``; ``<LocalizedText LanguageCountry="enUS">``
for ``multiLocalizedUnicodeType``; ``<Signature>``; ``<XYZNumber X= Y= Z=/>``; ``<Data>``
(also ``<Array>``) of numbers for the number arrays (``Data File=`` names a data file).
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.binary.numbers import (atof, f16_to_float, fmt_floats, parse_numbers,
                                               to_s15f16, to_u16f16)
from appear_cli.iccmax.binary.registry import Codec, KeepRaw, register_tag_type
from appear_cli.iccmax.binary.xmlutil import (cdata, elements, hex_data, new, sig_text,
                                              sig_value, sub, xyz_attrs)

# -- texts ---------------------------------------------------------------------------------


def _xml_safe(text: str) -> bool:
    return "]]>" not in text and all(c in "\t\n\r" or ord(c) >= 0x20 for c in text) and \
        not any(0xD800 <= ord(c) <= 0xDFFF or ord(c) in (0xFFFE, 0xFFFF) for c in text)


def text_node(parent, raw: bytes, encoding: str = "utf-8") -> None:
    """``<TextData>`` (CDATA) when the text is XML-safe, else ``<HexTextData>``.

    Parameters
    ----------
    parent : lxml.etree._Element
        The element the child is added to.
    raw : bytes
        The text's bytes as the tag stores them.
    encoding : str, optional
        The encoding they are decoded with (bytes that do not decode are written as hex).
    """
    try:
        text = raw.decode(encoding)
    except UnicodeDecodeError:
        text = None
    if text is not None and _xml_safe(text):
        sub(parent, "TextData").text = cdata(text)
    else:
        sub(parent, "HexTextData", raw.hex().upper())


def parse_text(node, ctx, encoding: str = "utf-8") -> bytes:
    """The bytes of ``<TextData>`` / ``<HexTextData>`` children (``icXmlParseTextString``).

    Parameters
    ----------
    node : lxml.etree._Element
        The element holding the children; a ``TextData File=`` is read inside the
        profile's folder only.
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`).
    encoding : str, optional
        As :func:`text_node`, for encoding the text.

    Returns
    -------
    bytes
        The children's bytes joined, each cut at its first NUL.
    """
    out = b""
    for el in elements(node):
        if el.tag == "HexTextData" and el.text:
            data = hex_data(el.text)
            out += data.split(b"\0", 1)[0]
        elif el.tag == "TextData":
            name = el.get("File")
            if name:
                from appear_cli.iccmax.xmlsafe import resolve_inside

                path = resolve_inside(ctx.base_dir or ".", name, ctx.where)
                out += path.read_bytes().split(b"\0", 1)[0]
            elif el.text:
                out += el.text.encode(encoding, errors="replace")
    return out


def _read_cstring(r, what: str) -> bytes:
    raw = r.raw(r.remaining, what)
    return raw.split(b"\0", 1)[0]


def _read_text(r, ctx):
    node = new("textType")
    text_node(node, _read_cstring(r, "text"), "latin-1")
    return node


def _write_text(w, node, ctx, start):
    w.raw(parse_text(node, ctx, "latin-1") + b"\0")


def _read_utf8(r, ctx):
    node = new("utf8TextType")
    text_node(node, _read_cstring(r, "utf8 text"))
    return node


def _write_utf8(w, node, ctx, start):
    w.raw(parse_text(node, ctx) + b"\0")


def _read_utf16(r, ctx):
    node = new("utf16Type")
    raw = r.raw(r.remaining - r.remaining % 2, "utf16 text")
    text_node(node, raw.decode("utf-16-be", errors="replace").split("\0", 1)[0].encode())
    return node


def _write_utf16(w, node, ctx, start):
    w.raw(parse_text(node, ctx).decode("utf-8", errors="replace").encode("utf-16-be"))


register_tag_type(Codec("text", "textType", _read_text, _write_text))
register_tag_type(Codec("utf8", "utf8TextType", _read_utf8, _write_utf8, ("utf8Type",)))
register_tag_type(Codec("ut16", "utf16Type", _read_utf16, _write_utf16, ("utf16TextType",)))


def _read_mluc(r, ctx):
    node = new("multiLocalizedUnicodeType")
    count = r.u32("mluc record count")
    rec_size = r.u32("mluc record size")
    if rec_size < 12:
        r.fail(f"mluc record size {rec_size}, at least 12 expected")
    r.check_count(count, rec_size, "mluc records")
    for i in range(count):
        rec = r.pos
        lang, country = r.u16(), r.u16()
        length, offset = r.u32(), r.u32()
        r.pos = rec + rec_size
        text = r.sub(offset, length, f"mluc string {i}").raw(length - length % 2)
        s = text.decode("utf-16-be", errors="surrogatepass")
        if not _xml_safe(s):
            raise KeepRaw(f"mluc string {i}")
        el = sub(node, "LocalizedText", LanguageCountry=sig_text((lang << 16) | country))
        el.text = cdata(s)
    return node


def _write_mluc(w, node, ctx, start):
    strings: list = []
    for el in elements(node):
        if el.tag != "LocalizedText" or el.get("LanguageCountry") is None:
            continue
        lc = sig_value(el.get("LanguageCountry"))
        data = (el.text or "").encode("utf-16-be", errors="surrogatepass")
        for i, (code, _) in enumerate(strings):
            if code == lc:
                strings[i] = (lc, data)
                break
        else:
            strings.append((lc, data))
    if not strings:
        ctx.fail("multiLocalizedUnicodeType without a LocalizedText")
    w.u32(len(strings))
    w.u32(12)
    pos = 16 + 12 * len(strings)
    for lc, data in strings:
        w.u16(lc >> 16)
        w.u16(lc & 0xFFFF)
        w.u32(len(data))
        w.u32(pos)
        pos += len(data)
    for _, data in strings:
        w.raw(data)


register_tag_type(Codec("mluc", "multiLocalizedUnicodeType", _read_mluc, _write_mluc))


def _read_sig(r, ctx):
    node = new("signatureType")
    sub(node, "Signature", sig_text(r.sig()))
    return node


def _write_sig(w, node, ctx, start):
    el = node.find("Signature")
    if el is None:
        ctx.fail("signatureType without <Signature>")
    w.sig(sig_value(el.text))


register_tag_type(Codec("sig ", "signatureType", _read_sig, _write_sig))

# -- XYZ -----------------------------------------------------------------------------------


def _read_xyz(r, ctx):
    node = new("XYZType")
    n = r.remaining // 12
    raw = r.array("i32", 3 * n, "XYZ numbers")
    for i in range(n):
        x, y, z = (int(v) / 65536.0 for v in raw[3 * i:3 * i + 3])
        sub(node, "XYZNumber", X=_fixed(x), Y=_fixed(y), Z=_fixed(z))
    return node


def _fixed(v: float) -> str:
    return repr(v) if v != int(v) else str(int(v))


def _write_xyz(w, node, ctx, start):
    nums = node.findall("XYZNumber")
    if not nums:
        ctx.fail("XYZType without an XYZNumber")
    for el in nums:
        if any(el.get(k) is None for k in "XYZ"):
            ctx.fail("XYZNumber needs X, Y and Z")
        for k in "XYZ":
            w.s15f16(atof(el.get(k)))


register_tag_type(Codec("XYZ ", "XYZType", _read_xyz, _write_xyz, ("XYZArrayType",)))

# -- number arrays -------------------------------------------------------------------------


def read_data_values(node, ctx, what: str = "Data") -> np.ndarray | None:
    """The numbers of a ``<Data>`` (or ``<Array>``) child: its text, or the file it names.

    A file is named by ``File=`` / ``Filename=``, with ``Format="text"|"binary"`` and
    ``Encoding=``, and read inside the profile's folder only.

    Parameters
    ----------
    node : lxml.etree._Element
        The element holding the child.
    ctx : Context
        As :func:`parse_text`.
    what : str, optional
        The child's name.

    Returns
    -------
    ndarray or None
        The numbers as float64; None without the child.

    Raises
    ------
    AppearError
        A file outside the profile's folder or unreadable, or more numbers than the cap.
    """
    from appear_cli.errors import AppearError
    from appear_cli.iccmax.binary.caps import MAX_VALUES

    data = node.find(what)
    if data is None:
        return None
    name = data.get("Filename") or data.get("File")
    if name:
        from appear_cli.iccmax.xmlsafe import read_data_file, resolve_inside

        path = resolve_inside(ctx.base_dir or ".", name, ctx.where)
        fmt = (data.get("Format") or "text").lower()
        return read_data_file(path, fmt, data.get("Encoding") or "float32", ctx.where).astype(
            np.float64)
    try:
        return parse_numbers(data.text, MAX_VALUES)
    except ValueError as exc:
        raise AppearError(str(exc), where=ctx.where) from None


def _array_codec(sig: str, xml: str, aliases: tuple, code: str):
    size = {"u8": 1, "u16": 2, "u32": 4, "u64": 8, "f16": 2, "f32": 4, "f64": 8,
            "s15": 4, "u16f": 4}[code]

    def read(r, ctx):
        n = r.remaining // size
        node = new(xml)
        if code == "s15":
            vals = [int(v) / 65536.0 for v in r.array("i32", n, "s15Fixed16 array")]
            sub(node, "Array", " ".join(_fixed(v) for v in vals))
        elif code == "u16f":
            vals = [int(v) / 65536.0 for v in r.array("u32", n, "u16Fixed16 array")]
            sub(node, "Array", " ".join(_fixed(v) for v in vals))
        elif code == "f16":
            sub(node, "Data", fmt_floats(f16_to_float(r.array("f16", n, "float16 array"))))
        elif code in ("f32",):
            sub(node, "Data", fmt_floats(r.array("f32", n, "float32 array")))
        elif code == "f64":
            sub(node, "Data", " ".join(repr(float(v)) for v in r.array("f64", n,
                                                                       "float64 array")))
        else:
            sub(node, "Data", " ".join(str(int(v)) for v in r.array(code, n, f"{xml}")))
        return node

    def write(w, node, ctx, start):
        vals = read_data_values(node, ctx, "Array" if code in ("s15", "u16f") else "Data")
        if vals is None and code not in ("s15", "u16f"):
            vals = read_data_values(node, ctx, "Array")
        if vals is None or vals.size == 0:
            ctx.fail(f"{node.tag} without numbers")
        if code == "s15":
            for v in vals:
                w.u32(to_s15f16(v))
        elif code == "u16f":
            for v in vals:
                w.u32(to_u16f16(v))
        elif code in ("f16", "f32"):
            w.array(code, vals.astype(np.float32))
        elif code == "f64":
            w.array("f64", vals)
        else:
            with np.errstate(invalid="ignore"):
                ints = np.where(np.isfinite(vals), np.trunc(vals), 0).astype(np.int64)
            w.array(code, ints.astype({"u8": np.uint8, "u16": np.uint16, "u32": np.uint32,
                                       "u64": np.uint64}[code]))

    register_tag_type(Codec(sig, xml, read, write, aliases))


for _sig, _xml, _aliases, _code in (
        ("ui08", "uInt8NumberType", ("uInt8ArrayType",), "u8"),
        ("ui16", "uInt16NumberType", ("uInt16ArrayType",), "u16"),
        ("ui32", "uInt32NumberType", ("uInt32ArrayType",), "u32"),
        ("ui64", "uInt64NumberType", ("uInt64ArrayType",), "u64"),
        ("fl16", "float16NumberType", ("float16ArrayType",), "f16"),
        ("fl32", "float32NumberType", ("float32ArrayType",), "f32"),
        ("fl64", "float64NumberType", ("float64ArrayType",), "f64"),
        ("sf32", "s15Fixed16NumberType", ("s15Fixed16ArrayType",), "s15"),
        ("uf32", "u16Fixed16NumberType", ("u16Fixed16ArrayType",), "u16f")):
    _array_codec(_sig, _xml, _aliases, _code)

# -- chromaticityType (ICC.1 10.2) ---------------------------------------------------------

COLORANTS = {"ITU-R BT.709": 1, "SMPTE RP145-1994": 2, "EBU Tech.3213-E": 3, "P22": 4}
_COLORANT_NAMES = {v: k for k, v in COLORANTS.items()}


def _write_chrm(w, node, ctx, start):
    col = node.find("Colorant")
    if col is None:
        ctx.fail("chromaticityType without <Colorant>")
    chans = [el for el in elements(node) if el.tag == "Channel"]
    if not chans:
        ctx.fail("chromaticityType without <Channel>")
    w.u16(len(chans))
    w.u16(COLORANTS.get(col.text or "", 0))
    for el in chans:
        if el.get("x") is None or el.get("y") is None:
            ctx.fail("Channel needs x and y")
        w.u16f16(atof(el.get("x")))
        w.u16f16(atof(el.get("y")))


def _read_chrm(r, ctx):
    n, kind = r.u16("channel count"), r.u16("colorant type")
    raw = r.array("u32", 2 * n, "chromaticities")
    if kind not in _COLORANT_NAMES and kind != 0:
        raise KeepRaw(f"colorant type {kind}")
    node = new("chromaticityType")
    sub(node, "Colorant", _COLORANT_NAMES.get(kind, "Unknown"))
    for i in range(n):
        sub(node, "Channel", x=_fixed(int(raw[2 * i]) / 65536.0),
            y=_fixed(int(raw[2 * i + 1]) / 65536.0))
    return node


register_tag_type(Codec("chrm", "chromaticityType", _read_chrm, _write_chrm))

# -- textDescriptionType (ICC.1:2001 6.5.17, v2 'desc') -------------------------------------


def _write_desc(w, node, ctx, start):
    first = node.find("TextData")
    if first is None:
        ctx.fail("textDescriptionType without <TextData>")
    if first.get("File"):
        ctx.fail("textDescriptionType TextData File= is not supported")
    siblings = [el for el in elements(node)]
    text = parse_text(node, ctx, "latin-1") if siblings else b""
    w.u32(len(text) + 1)
    w.raw(text + b"\0")
    w.u32(0)                       # the reference's XML reader leaves the language code 0
    uni = node.find("Unicode")
    units = b""
    if uni is not None and uni.text:
        units = uni.text.encode("utf-16-be", errors="surrogatepass")
    if units:
        w.u32(len(units) // 2 + 1)
        w.raw(units + b"\0\0")
    else:
        w.u32(0)
    script = node.find("MacScript")
    code, data = 0, b""
    if script is not None and script.get("ScriptCode"):
        from appear_cli.iccmax.binary.xmlutil import hex_prefix

        code = hex_prefix(script.get("ScriptCode")) & 0xFFFF
        data = hex_data(script.text, 67) if script.text else b""
    w.u16(code)
    w.u8(len(data))
    w.raw(data.ljust(67, b"\0"))


def _read_desc(r, ctx):
    from appear_cli.iccmax.binary.stream import ByteWriter

    body_start = r.pos
    n = r.u32("ASCII count")
    ascii_ = r.raw(n, "ASCII text")
    r.u32("Unicode language code")
    m = r.u32("Unicode count")
    r.check_count(m, 2, "Unicode text")
    units = r.raw(2 * m, "Unicode text")
    code, size = r.u16("script code"), r.u8("script size")
    script = r.raw(67, "Mac script text")
    node = new("textDescriptionType")
    text = ascii_.split(b"\0", 1)[0].decode("latin-1")
    if not _xml_safe(text):
        raise KeepRaw("ASCII text")
    sub(node, "TextData").text = cdata(text)
    if m > 1:
        u = units.decode("utf-16-be", errors="surrogatepass").split("\0", 1)[0]
        if not _xml_safe(u):
            raise KeepRaw("Unicode text")
        sub(node, "Unicode", LanguageCode="").text = cdata(u)
    if size:
        sub(node, "MacScript", script[:min(size, 67)].hex().upper(), ScriptCode=f"{code:04x}")
    # the XML above must give back these bytes; anything it cannot carry keeps them raw
    w = ByteWriter()
    _write_desc(w, node, ctx, 0)
    if w.getvalue() != bytes(r.data[body_start:r.end]):
        raise KeepRaw("text description")
    return node


register_tag_type(Codec("desc", "textDescriptionType", _read_desc, _write_desc))
