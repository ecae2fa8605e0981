"""``tagArrayType`` ('tary') and ``tagStructType`` ('tstr') (ICC.2 10.29, 10.30).

XML (the form the kit and ``appear make-profile`` write): ``<ArraySignature>`` then
``<ArrayTags>`` with one type element per entry; ``<StructureSignature>`` then
``<MemberTags>`` with type elements carrying ``<TagSignature>`` (several signatures share
one member) or ``<PrivateSubTag TagSignature= [SameAs=...]>``; ``iccToXml``'s by-name
forms are read too: ``<namedColorArray><ArrayTags>``, ``<namedColorStructure><MemberTags>``
with members ``<nmclPcsDataMbr><float16ArrayType>`` (:mod:`.structnames`). Members and
entries are whole tags written by :func:`~.profile.write_tag`, each padded to 4 bytes, at
offsets from the array / structure's start. The reference records a repeated array entry's size as its
offset (``tagPos[i].size = tagPos[j].offset``); it cannot arise from XML.
"""

from __future__ import annotations

from appear_cli.iccmax.binary.caps import MAX_TAGS
from appear_cli.iccmax.binary.positions import read_table, reserve_table, write_parts
from appear_cli.iccmax.binary.registry import Codec, register_tag_type
from appear_cli.iccmax.binary.structnames import ARRAY_NAMES, MEMBER_NAMES, STRUCT_NAMES
from appear_cli.iccmax.binary.xmlutil import elements, new, sig_text, sig_value, sub


def _named_container(node, names: dict, sig_name: str, what: str, ctx):
    """The signature of an array or structure element and the element holding its entries.

    The signature is ``<ArraySignature>`` / ``<StructureSignature>`` beside the entries, or
    given by ``iccToXml``'s by-name wrapper (``<namedColorArray>``), or by a
    ``<privateArray>`` / ``<privateStruct>``'s attribute.

    Parameters
    ----------
    node : lxml.etree._Element
        The ``tagArrayType`` / ``tagStructType`` element.
    names : dict
        The by-name wrappers: :data:`~.structnames.ARRAY_NAMES` or
        :data:`~.structnames.STRUCT_NAMES`.
    sig_name : str
        ``"ArraySignature"`` or ``"StructureSignature"``.
    what : str
        The type's name, for the error.
    ctx : Context
        The conversion context.

    Returns
    -------
    tuple
        ``(signature as int, element holding the entries)``.

    Raises
    ------
    AppearError
        No signature in any of the forms.
    """
    sig_node = node.find(sig_name)
    if sig_node is not None:
        return sig_value(sig_node.text), node
    for el in elements(node):
        if el.tag in names:
            return sig_value(names[el.tag]), el
        if el.tag in ("privateArray", "privateStruct"):
            return sig_value(el.get("StructSignature") or el.get("ArraySignature") or ""), el
    ctx.fail(f"{what} without {sig_name}")


def _write_array(w, node, ctx, start):
    """Encode a ``tagArrayType`` (ICC.2 10.29): signature, count, position table, the entries.

    Parameters
    ----------
    w : ByteWriter
        The tag's writer, positioned after its type signature and reserved field.
    node : lxml.etree._Element
        The element; its ``<ArrayTags>`` children are written as whole tags.
    ctx : Context
        The conversion context; the entries get a nested one (depth-capped).
    start : int
        The tag's first byte in the file: the table's offsets are relative to it.

    Raises
    ------
    AppearError
        No array signature or no ``<ArrayTags>``, or an entry that cannot be written.
    """
    from appear_cli.iccmax.binary.profile import write_tag

    sig, holder = _named_container(node, ARRAY_NAMES, "ArraySignature", "tagArrayType", ctx)
    tags_node = holder.find("ArrayTags")
    if tags_node is None:
        ctx.fail("tagArrayType without ArrayTags")
    items = elements(tags_node)
    w.u32(sig)
    w.u32(len(items))
    table = reserve_table(w, len(items))
    ictx = ctx.nested("tag array")
    write_parts(w, table, range(len(items)), lambda i: write_tag(w, items[i], ictx), start)


def _read_array(r, ctx):
    """Decode a ``tagArrayType`` body: each entry of its position table read as a whole tag.

    Parameters
    ----------
    r : ByteReader
        The tag's reader, positioned after its type signature and reserved field; the
        entries' offsets are relative to its window.
    ctx : Context
        The conversion context; the entries get a nested one.

    Returns
    -------
    lxml.etree._Element
        ``<tagArrayType>`` with ``<ArraySignature>`` and ``<ArrayTags>``.
    """
    from appear_cli.iccmax.binary.profile import read_tag

    node = new("tagArrayType")
    sub(node, "ArraySignature", sig_text(r.u32("array signature")))
    count = r.u32("array count")
    positions = read_table(r, count, "tag array positions", MAX_TAGS * 64)
    tags = sub(node, "ArrayTags")
    ictx = ctx.nested("tag array")
    for i, (off, size) in enumerate(positions):
        tags.append(read_tag(r.sub(off, size, f"array entry {i}"), ictx))
    return node


register_tag_type(Codec("tary", "tagArrayType", _read_array, _write_array))


def _members(node, ctx) -> tuple[list, list]:
    """The member table of a structure element, in the order the reference attaches members.

    A member may carry several ``<TagSignature>`` children (one element, several entries),
    be a ``<PrivateSubTag TagSignature=>`` or a by-name member (:data:`~.structnames.MEMBER_NAMES`),
    and refer to an earlier member with ``SameAs``; a signature seen again keeps its first member.

    Parameters
    ----------
    node : lxml.etree._Element
        The ``tagStructType`` element (``<MemberTags>`` directly or in a by-name wrapper).
    ctx : Context
        The conversion context.

    Returns
    -------
    tuple of list
        ``(entries, nodes)``: ``entries`` the ``(signature, index into nodes)`` pairs in
        table order, ``nodes`` the type elements to write, each once.

    Raises
    ------
    AppearError
        No ``<MemberTags>``, a member without signature or type element, or a ``SameAs``
        naming no earlier member.
    """
    mt = node.find("MemberTags")
    if mt is None:
        _, holder = _named_container(node, STRUCT_NAMES, "StructureSignature",
                                     "tagStructType", ctx)
        mt = holder.find("MemberTags")
    if mt is None:
        ctx.fail("tagStructType without MemberTags")
    entries: list = []
    nodes: list = []
    by_sig: dict = {}

    def attach(sig, idx):
        if all(s != sig for s, _ in entries):
            entries.append((sig, idx))
        by_sig.setdefault(sig, idx)

    for m in elements(mt):
        if m.tag == "PrivateSubTag" or m.tag in MEMBER_NAMES:
            sig = sig_value(m.get("TagSignature") or "") if m.tag == "PrivateSubTag" \
                else sig_value(MEMBER_NAMES[m.tag])
            if not sig:
                ctx.fail("PrivateSubTag without TagSignature")
            same = m.get("SameAs")
            if same:
                psig = sig_value(MEMBER_NAMES[same]) if same in MEMBER_NAMES else \
                    sig_value(m.get("SameAsSignature") or "")
                if psig not in by_sig:
                    ctx.fail(f"SameAs member {m.get('SameAs')} does not exist")
                attach(sig, by_sig[psig])
                continue
            inner = elements(m)
            if not inner:
                ctx.fail("PrivateSubTag without a type element")
            nodes.append(inner[0])
            attach(sig, len(nodes) - 1)
            continue
        nodes.append(m)
        sigs = m.findall("TagSignature")
        if not sigs:
            ctx.fail(f"structure member <{m.tag}> without TagSignature (members by name are "
                     "not supported)")
        for s in sigs:
            attach(sig_value(s.text), len(nodes) - 1)
    return entries, nodes


def _write_struct(w, node, ctx, start):
    """Encode a ``tagStructType`` (ICC.2 10.30): signature, count, member table, the members.

    Parameters
    ----------
    w : ByteWriter
        As :func:`_write_array`.
    node : lxml.etree._Element
        The element; members shared by several signatures are written once (:func:`_members`).
    ctx : Context
        As :func:`_write_array`.
    start : int
        As :func:`_write_array`.
    """
    from appear_cli.iccmax.binary.profile import write_tag

    sig, _ = _named_container(node, STRUCT_NAMES, "StructureSignature", "tagStructType", ctx)
    entries, nodes = _members(node, ctx)
    w.u32(sig)
    w.u32(len(entries))
    table = reserve_table(w, len(entries), signatures=True)
    mctx = ctx.nested("tag structure")
    write_parts(w, table, [idx for _, idx in entries], lambda i: write_tag(w, nodes[i], mctx),
                start, signatures=[s for s, _ in entries])


def _read_struct(r, ctx):
    """Decode a ``tagStructType`` body; table entries at one position become one member.

    Parameters
    ----------
    r : ByteReader
        As :func:`_read_array`.
    ctx : Context
        As :func:`_read_array`.

    Returns
    -------
    lxml.etree._Element
        ``<tagStructureType>`` with ``<StructureSignature>`` and ``<MemberTags>``, each member
        led by its ``<TagSignature>`` elements.
    """
    from appear_cli.iccmax.binary.profile import read_tag

    node = new("tagStructureType")
    sub(node, "StructureSignature", sig_text(r.u32("structure signature")))
    count = r.u32("member count")
    entries = read_table(r, count, "structure members", MAX_TAGS * 64, signatures=True)
    members = sub(node, "MemberTags")
    mctx = ctx.nested("tag structure")
    seen: dict = {}
    for sig, off, size in entries:
        if (off, size) in seen:
            m = seen[(off, size)]
            m.findall("TagSignature")[-1].addnext(new("TagSignature", sig_text(sig)))
            continue
        m = read_tag(r.sub(off, size, f"member {sig_text(sig)}"), mctx)
        m.insert(0, new("TagSignature", sig_text(sig)))
        members.append(m)
        seen[(off, size)] = m
    return node


register_tag_type(Codec("tstr", "tagStructureType", _read_struct, _write_struct,
                        ("tagStructType",)))
