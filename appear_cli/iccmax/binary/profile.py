"""Whole profiles: header, tag table with shared tags, tags; both directions.

Writing follows ``CIccProfile::Write``: the header, the tag count, the tag table in the
order the tags were attached, then each distinct tag at the next position, each followed by
zero padding to a multiple of 4 bytes; the size field is the whole length (the last tag's
padding included); the MD5 profile ID is written when the XML gives a non-zero
``ProfileID`` (``iccFromXml``'s ``icAlwaysWriteID``) and otherwise for version 4 and later,
except the 'cenc' class.

Tags are attached as ``CIccProfileXml::ParseTag`` attaches them: in document order; a
type element may carry several ``TagSignature`` children (one tag shared by several
signatures); the by-name form ``<AToB0Tag><multiProcessElementType>`` and
``<BToA0Tag SameAs="AToB0Tag"/>`` (``PrivateTag TagSignature=`` / ``SameAsSignature=``) is
read too. A signature attached twice keeps its first tag.

Reading checks the header size field against the file, every tag-table entry against the
file, and decodes each distinct (offset, size) once; entries sharing the same bytes become
one XML element with several ``TagSignature`` children.
"""

from __future__ import annotations

from appear_cli.errors import AppearError
from appear_cli.iccmax.binary.caps import MAX_PROFILE_BYTES, MAX_TAGS
from appear_cli.iccmax.binary.header import (CLASS_CENC, HEADER_BYTES, MAGIC, VERSION_V4,
                                             decode_header, encode_header, header_info,
                                             profile_id, read_header_fields)
from appear_cli.iccmax.binary.registry import (TAG_TYPES, TAG_TYPES_BY_XML, Codec, Context,
                                               KeepRaw, sig_str)
from appear_cli.iccmax.binary.stream import ByteReader, ByteWriter
from appear_cli.iccmax.binary.tagnames import TAG_NAMES
from appear_cli.iccmax.binary.xmlutil import elements, hex_data, new, sig_text, sig_value, sub

#: XML element of a tag whose type has no codec (kept as raw bytes, as the reference does).
UNKNOWN_TYPE_XML = "PrivateType"


def is_binary(data: bytes) -> bool:
    """True when ``data`` starts like a binary ICC profile ('acsp' at byte 36).

    Parameters
    ----------
    data : bytes
        The file's first bytes (at least 40 for a True answer).

    Returns
    -------
    bool
        Whether the header's magic number is there.
    """
    return len(data) >= 40 and data[36:40] == b"acsp"


# -- tags ----------------------------------------------------------------------------------


def _type_codec(node, ctx: Context) -> tuple[Codec | None, int]:
    if node.tag == UNKNOWN_TYPE_XML:
        return None, sig_value(node.get("type") or "")
    codec = TAG_TYPES_BY_XML.get(node.tag)
    if codec is not None:
        return codec, codec.sig
    sig = sig_value(node.get("type")) if node.get("type") is not None else 0
    codec = TAG_TYPES.get(sig_str(sig)) if sig else None
    if codec is None and node.find("UnknownData") is None:
        ctx.fail(f"unknown tag type <{node.tag}>")
    return codec, sig


def write_tag(w: ByteWriter, node, ctx: Context) -> None:
    """Write one tag (type signature, reserved, body) from its XML type element.

    Parameters
    ----------
    w : ByteWriter
        The profile's writer, at the tag's first byte.
    node : lxml.etree._Element
        The tag type element (``PrivateType`` with ``UnknownData``: raw bytes).
    ctx : Context
        The conversion context, naming the tag.

    Raises
    ------
    AppearError
        An unknown tag type without ``UnknownData``, or what the type's codec refuses.
    """
    start = w.tell()
    codec, sig = _type_codec(node, ctx)
    w.sig(sig)
    if codec is None:  # raw bytes after the type signature (reserved field included)
        w.raw(hex_data(node.findtext("UnknownData") or ""))
        return
    reserved = node.get("reserved")
    w.u32(int(reserved) if reserved and reserved.strip().isdigit() else 0)
    codec.write(w, node, ctx, start)


def read_tag(r: ByteReader, ctx: Context):
    """Read one tag from a reader whose window is exactly the tag.

    A type without a codec, or one whose codec raises
    :class:`~appear_cli.iccmax.binary.registry.KeepRaw`, is kept as
    ``<PrivateType><UnknownData>`` (as the reference does).

    Parameters
    ----------
    r : ByteReader
        A reader over the tag's bytes.
    ctx : Context
        As :func:`write_tag`.

    Returns
    -------
    lxml.etree._Element
        The tag type's XML element, without ``TagSignature``.

    Raises
    ------
    AppearError
        The tag is truncated or its data is inconsistent.
    """
    r.need(8, "tag type signature and reserved field")
    sig = r.sig("tag type signature")
    codec = TAG_TYPES.get(sig_str(sig))
    if codec is not None:
        reserved = r.u32("reserved field")
        try:
            node = codec.read(r, ctx)
        except KeepRaw:
            node = None
    if codec is None or node is None:
        r.seek(4, "tag data")
        node = new(UNKNOWN_TYPE_XML, type=sig_text(sig) or "00000000h")
        sub(node, "UnknownData", r.raw(r.remaining, "unknown tag data").hex().upper())
        return node
    if reserved:
        node.set("reserved", str(reserved))
    return node


# -- encode --------------------------------------------------------------------------------


def _attach(entries: list, sig: int, tag_id: int) -> None:
    for s, t in entries:
        if s == sig:
            return
    entries.append((sig, tag_id))


def _collect_tags(tags_node, ctx: Context) -> tuple[list, list]:
    """(entries [(sig, tag index)], tag nodes) in the reference's attach order."""
    entries: list = []
    nodes: list = []
    by_sig: dict[int, int] = {}
    for node in elements(tags_node):
        name = node.tag
        tag_sig = TAG_NAMES.get(name)
        if tag_sig is not None or name == "PrivateTag":
            if name == "PrivateTag":
                sig = sig_value(node.get("TagSignature") or "")
                if not sig:
                    ctx.fail("PrivateTag without a TagSignature")
            else:
                sig = int.from_bytes(tag_sig.encode("latin-1"), "big")
            same = node.get("SameAs")
            if same:
                parent = TAG_NAMES.get(same)
                psig = int.from_bytes(parent.encode("latin-1"), "big") if parent else 0
                if same == "PrivateTag" or not psig:
                    psig = sig_value(node.get("SameAsSignature") or "")
                if psig not in by_sig:
                    ctx.fail(f"SameAs tag {same} for {name} does not exist")
                _attach(entries, sig, by_sig[psig])
                by_sig.setdefault(sig, by_sig[psig])
                continue
            inner = elements(node)
            if not inner:
                ctx.fail(f"no tag type element in <{name}>")
            nodes.append(inner[0])
            idx = len(nodes) - 1
            _attach(entries, sig, idx)
            by_sig.setdefault(sig, idx)
            continue
        nodes.append(node)
        idx = len(nodes) - 1
        for sig_node in node.findall("TagSignature"):
            sig = sig_value(sig_node.text)
            _attach(entries, sig, idx)
            by_sig.setdefault(sig, idx)
    return entries, nodes


def encode(root, base_dir=None, where: str = "<xml>", now: tuple | None = None) -> bytes:
    """The binary profile ``iccFromXml`` writes from the XML tree ``root``.

    Parameters
    ----------
    root : lxml.etree._Element
        The ``<IccProfile>`` element.
    base_dir : pathlib.Path or None, optional
        Folder of the XML (imports and data files resolve inside it).
    where : str, optional
        The file named in errors.
    now : tuple of int or None, optional
        The date (year, month, day, hour, minute, second) written for ``CreationDateTime``
        "now"; None: 2000-01-01T00:00:00, so that the output is deterministic.

    Returns
    -------
    bytes
        The whole profile, size field and (where written) profile ID filled.

    Raises
    ------
    AppearError
        No ``<IccProfile>`` root or ``Header``, a bad tag, or a profile larger than
        :data:`~appear_cli.iccmax.binary.caps.MAX_PROFILE_BYTES`.
    """
    if root is None or root.tag != "IccProfile":
        raise AppearError(f"root element is <{getattr(root, 'tag', None)}>, <IccProfile> "
                          "expected", where=where)
    ctx = Context(where=where, base_dir=base_dir, now=tuple(now or (2000, 1, 1, 0, 0, 0)))
    head = root.find("Header")
    if head is None:
        raise AppearError("profile has no Header", where=where)
    header, fields = encode_header(head, ctx)
    ctx = Context(where=where, base_dir=base_dir, header=header_info(fields), now=ctx.now)
    entries, nodes = _collect_tags(root.find("Tags"), ctx)
    w = ByteWriter()
    w.raw(header)
    w.u32(len(entries))
    dirpos = w.tell()
    w.zeros(12 * len(entries))
    placed: dict[int, tuple[int, int]] = {}
    table = []
    for sig, idx in entries:
        if idx not in placed:
            node = nodes[idx]
            tctx = ctx.at(f"{where} (tag {sig_text(sig) or '0'})")
            start = w.tell()
            write_tag(w, node, tctx)
            placed[idx] = (start, w.tell() - start)
            w.align4()
            if w.tell() > MAX_PROFILE_BYTES:
                raise AppearError(f"profile larger than {MAX_PROFILE_BYTES} bytes", where=where)
        table.append((sig, *placed[idx]))
    for i, (sig, off, size) in enumerate(table):
        w.put_u32(dirpos + 12 * i, sig)
        w.put_u32(dirpos + 12 * i + 4, off)
        w.put_u32(dirpos + 12 * i + 8, size)
    w.put_u32(0, w.tell())
    # iccFromXml: an XML that gives a profile ID always gets the computed one; otherwise
    # version 4 and later do, except the colour-encoding class
    if any(fields["id"]) or (fields["version"] >= VERSION_V4 and fields["class"] != CLASS_CENC):
        w.buf[84:100] = profile_id(w.buf)
    return w.getvalue()


# -- decode --------------------------------------------------------------------------------


def read_tag_table(data: bytes, where: str) -> tuple[dict, list]:
    """Header fields and the tag table [(sig, offset, size)], every entry checked.

    Parameters
    ----------
    data : bytes
        The whole binary profile.
    where : str
        The file named in errors.

    Returns
    -------
    tuple of (dict, list)
        The fields of :func:`~appear_cli.iccmax.binary.header.read_header_fields` and the
        table's entries in file order.

    Raises
    ------
    AppearError
        Not a profile, a size field that differs from the file's length, too many tags, or
        an entry lying outside the file.
    """
    if len(data) > MAX_PROFILE_BYTES:
        raise AppearError(f"profile larger than {MAX_PROFILE_BYTES} bytes", where=where)
    r = ByteReader(data, where)
    if len(data) < HEADER_BYTES + 4:
        r.fail(f"truncated: {len(data)} bytes, a profile has at least {HEADER_BYTES + 4} "
               "(header and tag count)")
    f = read_header_fields(r)
    if f["magic"] != MAGIC:
        r.fail("not an ICC profile: no 'acsp' signature at byte 36")
    if f["size"] != len(data):
        r.fail(f"header size field says {f['size']} bytes, the file has {len(data)}")
    count = r.u32("tag count")
    r.check_count(count, 12, "tag table", MAX_TAGS)
    table = []
    for i in range(count):
        sig, off, size = r.u32(), r.u32(), r.u32()
        if off < HEADER_BYTES or size < 8 or off > len(data) or size > len(data) - off:
            r.fail(f"tag {sig_text(sig) or i} at offset {off}, {size} bytes, lies outside "
                   f"the file's {len(data)} bytes")
        table.append((sig, off, size))
    return f, table


def decode(data: bytes, where: str = "<binary>"):
    """The XML tree of a binary profile (the object model ``load_profile`` runs).

    Parameters
    ----------
    data : bytes
        The whole binary profile.
    where : str, optional
        The file named in errors.

    Returns
    -------
    lxml.etree._Element
        The ``<IccProfile>`` element; tags sharing the same bytes are one element with
        several ``TagSignature`` children.

    Raises
    ------
    AppearError
        As :func:`read_tag_table`, or a bad tag.
    """
    f, table = read_tag_table(data, where)
    ctx = Context(where=where, header=header_info(f))
    root = new("IccProfile")
    root.append(decode_header(f))
    tags = sub(root, "Tags")
    groups: dict[tuple[int, int], object] = {}
    for sig, off, size in table:
        key = (off, size)
        if key in groups:
            node = groups[key]
            last = node.findall("TagSignature")[-1]
            extra = new("TagSignature", sig_text(sig))
            last.addnext(extra)
            continue
        tctx = ctx.at(f"{where} (tag {sig_text(sig)})")
        node = read_tag(ByteReader(data, tctx.where, off, off + size), tctx)
        node.insert(0, new("TagSignature", sig_text(sig)))
        tags.append(node)
        groups[key] = node
    return root
