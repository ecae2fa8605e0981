"""ICC.1 ``lut8Type`` ('mft1') and ``lut16Type`` ('mft2') (ICC.1:2010 10.10, 10.11).

In binary and in the XML form the reference's ``iccToXml`` writes (``icMBBToXml``)::

    <lut16Type>
      <Channels InputChannels="3" OutputChannels="4"/>
      <Matrix e1= ... e9=/>          (only when it is not the identity)
      <BCurves> <Curve> ... </Curve> ... </BCurves>     (the input tables)
      <CLUT GridGranularity="17"> <TableData> ... </TableData> </CLUT>
      <ACurves> ... </ACurves>                           (the output tables)
    </lut16Type>

The reference keeps the input tables as its "B" curves and the output tables as its "A"
curves (``CIccTagLut16::Read``). Entries are 16-bit integers (lut16) or 8-bit integers
(lut8), in curves and table alike; an identity table is written ``<Curve
IdentitySize="n"/>``. The 3x3 matrix applies only when the tag's input is PCSXYZ (the
reference writes it then even when it is the identity; we write it whenever it is not).
The binary stores one entry count for all input tables and one for all output tables
(lut8: 256 each), so tables of one set must have equal lengths.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.binary.mpe import clut_grid, clut_points
from appear_cli.iccmax.binary.numbers import atof, atoi, parse_numbers, to_s15f16
from appear_cli.iccmax.binary.registry import Codec, register_tag_type
from appear_cli.iccmax.binary.xmlutil import elements, new, sub

#: Largest table in a lut16Type (its u16 entry counts); lut8Type tables have 256 entries.
MAX_TABLE_ENTRIES = 4096
_IDENTITY = (1 << 16, 0, 0, 0, 1 << 16, 0, 0, 0, 1 << 16)


def _ramp(n: int, top: int) -> np.ndarray:
    """The identity table of ``n`` entries from 0 to ``top``, rounded as the reference rounds it.

    Parameters
    ----------
    n : int
        The number of entries (at least 1).
    top : int
        The largest entry: 255 (lut8) or 65535 (lut16).

    Returns
    -------
    ndarray of int64, shape (n,)
        ``floor(i * top / (n - 1) + 0.5)``.
    """
    return np.floor(np.arange(n, dtype=np.float64) * top / max(n - 1, 1) + 0.5).astype(np.int64)


def _curve_text(vals: np.ndarray, top: int, parent, name: str) -> None:
    """Add one set of tables as ``<name><Curve>...</Curve>...</name>`` (``<BCurves>``, ``<ACurves>``).

    Parameters
    ----------
    vals : ndarray of int, shape (channels, entries)
        The tables, one row a channel, in integer entries.
    top : int
        As :func:`_ramp`; a table equal to the identity ramp is written ``<Curve
        IdentitySize="n"/>``.
    parent : lxml.etree._Element
        The type's element.
    name : str
        The set's element name.
    """
    el = sub(parent, name)
    for v in vals:
        if v.size >= 2 and np.array_equal(v, _ramp(v.size, top)):
            sub(el, "Curve", IdentitySize=v.size)
        else:
            sub(el, "Curve", " ".join(map(str, v.tolist())))


def _read(r, ctx, name: str, eight: bool):
    """Decode a ``lut8Type`` / ``lut16Type`` body (ICC.1:2010 10.10, 10.11) into its XML element.

    The body: input and output channels, grid points, a reserved byte, the 3x3 matrix
    (s15Fixed16), for lut16 the input and output entry counts (lut8: 256 each), then the input
    tables, the CLUT (grid points to the power of the inputs, times the outputs) and the
    output tables, all 8-bit (lut8) or 16-bit (lut16) integers.

    Parameters
    ----------
    r : ByteReader
        The tag's reader, positioned after its type signature and reserved field
        (:mod:`appear_cli.iccmax.binary.registry`).
    ctx : Context
        The conversion context.
    name : str
        ``"lut8Type"`` or ``"lut16Type"``, the element made.
    eight : bool
        Whether the entries are 8-bit (lut8).

    Returns
    -------
    lxml.etree._Element
        ``<Channels>``, ``<Matrix>`` (unless the identity), ``<BCurves>``, ``<CLUT>``,
        ``<ACurves>``.

    Raises
    ------
    AppearError
        Channel counts outside 1-15, fewer than 2 grid points, table lengths outside
        2-:data:`MAX_TABLE_ENTRIES`, or a body shorter than its counts say.
    """
    node = new(name)
    n_in, n_out, grid = r.u8("input channels"), r.u8("output channels"), r.u8("grid points")
    r.u8("reserved")
    matrix = [int(v) for v in r.array("i32", 9, "matrix")]
    if eight:
        n_itab = n_otab = 256
    else:
        n_itab, n_otab = r.u16("input table entries"), r.u16("output table entries")
    if not 1 <= n_in <= 15 or not 1 <= n_out <= 15:
        r.fail(f"{name} with {n_in} inputs and {n_out} outputs (1 to 15 each)")
    if grid < 2:
        r.fail(f"{name} with {grid} grid points (at least 2)")
    for n, what in ((n_itab, "input"), (n_otab, "output")):
        if not 2 <= n <= MAX_TABLE_ENTRIES:
            r.fail(f"{name}: {n} {what} table entries (2 to {MAX_TABLE_ENTRIES})")
    code, top = ("u8", 255) if eight else ("u16", 65535)
    sub(node, "Channels", InputChannels=n_in, OutputChannels=n_out)
    if tuple(matrix) != _IDENTITY:
        sub(node, "Matrix", **{f"e{i + 1}": repr(v / 65536.0) for i, v in enumerate(matrix)})
    itab = r.array(code, n_in * n_itab, "input tables").astype(np.int64).reshape(n_in, n_itab)
    points = clut_points([grid] * n_in, n_out, r)
    table = r.array(code, points * n_out, "CLUT table")
    otab = r.array(code, n_out * n_otab, "output tables").astype(np.int64).reshape(n_out, n_otab)
    _curve_text(itab, top, node, "BCurves")
    clut = sub(node, "CLUT", GridGranularity=grid)
    sub(clut, "TableData", " ".join(map(str, table.tolist())))   # Python ints: one C pass
    _curve_text(otab, top, node, "ACurves")
    return node


def _numbers(text, cap: int, ctx, what: str) -> np.ndarray:
    """The numbers of an element's text, at most ``cap - 1`` of them.

    Parameters
    ----------
    text : str or None
        The element's text.
    cap : int
        One more than the largest count accepted (so that a longer text is told apart).
    ctx : Context
        The conversion context, for the error.
    what : str
        What the numbers belong to, for the error.

    Returns
    -------
    ndarray of float64
        The numbers.
    """
    try:
        return parse_numbers(text, cap)
    except ValueError:
        ctx.fail(f"{what}: more than {cap - 1} numbers")


def _tables(node, ctx, name: str, count: int, top: int, fixed: int | None) -> np.ndarray:
    """The integer tables of one ``<BCurves>`` / ``<ACurves>`` set, for the binary form.

    Parameters
    ----------
    node : lxml.etree._Element
        The ``lut8Type`` / ``lut16Type`` element.
    ctx : Context
        The conversion context.
    name : str
        ``"BCurves"`` (input tables) or ``"ACurves"`` (output tables).
    count : int
        The curves the set must hold (the input or output channels).
    top : int
        As :func:`_ramp`; entries are truncated and clipped to 0-``top``.
    fixed : int or None
        The entries every table must have (256 for lut8), None for any one length.

    Returns
    -------
    ndarray of int64, shape (count, entries)
        The tables.

    Raises
    ------
    AppearError
        The set is missing, holds another number of curves, a table's length is outside
        2-:data:`MAX_TABLE_ENTRIES`, or the tables differ in length (the binary stores one
        count for all).
    """
    el = node.find(name)
    if el is None:
        ctx.fail(f"{node.tag} without <{name}>")
    curves = [c for c in elements(el) if c.tag == "Curve"]
    if len(curves) != count:
        ctx.fail(f"{node.tag} <{name}> has {len(curves)} curves, {count} needed")
    out = []
    for c in curves:
        if c.get("IdentitySize") is not None and not (c.text or "").strip():
            n = atoi(c.get("IdentitySize"))
            if not 2 <= n <= MAX_TABLE_ENTRIES:
                ctx.fail(f"{node.tag}: IdentitySize {n} (2 to {MAX_TABLE_ENTRIES})")
            vals = _ramp(n, top)
        else:
            vals = _numbers(c.text, MAX_TABLE_ENTRIES + 1, ctx, node.tag)
            if not 2 <= vals.size <= MAX_TABLE_ENTRIES:
                ctx.fail(f"{node.tag}: a table of {vals.size} entries (2 to "
                         f"{MAX_TABLE_ENTRIES})")
            vals = np.clip(np.nan_to_num(np.trunc(vals)), 0, top).astype(np.int64)
        out.append(vals)
    sizes = {v.size for v in out}
    if len(sizes) != 1 or (fixed is not None and sizes != {fixed}):
        want = f"{fixed} entries each" if fixed else "one length"
        ctx.fail(f"{node.tag} <{name}>: tables of {sorted(sizes)} entries; the binary "
                 f"form holds {want}")
    return np.stack(out)


def _write(w, node, ctx, eight: bool):
    """Encode a ``lut8Type`` / ``lut16Type`` element as the body :func:`_read` reads.

    Parameters
    ----------
    w : ByteWriter
        The tag's writer, positioned after its type signature and reserved field.
    node : lxml.etree._Element
        The element.
    ctx : Context
        The conversion context.
    eight : bool
        As :func:`_read`.

    Raises
    ------
    AppearError
        No ``<Channels>`` or ``<CLUT>``, channel counts outside 1-15, a grid of unequal
        sizes, a CLUT of the wrong length, or bad tables (:func:`_tables`).
    """
    ch = node.find("Channels")
    if ch is None or ch.get("InputChannels") is None or ch.get("OutputChannels") is None:
        ctx.fail(f"{node.tag} needs <Channels InputChannels= OutputChannels=>")
    n_in, n_out = atoi(ch.get("InputChannels")), atoi(ch.get("OutputChannels"))
    if not 1 <= n_in <= 15 or not 1 <= n_out <= 15:
        ctx.fail(f"{node.tag} with {n_in} inputs and {n_out} outputs (1 to 15 each)")
    code, top = ("u8", 255) if eight else ("u16", 65535)
    fixed = 256 if eight else None
    clut = node.find("CLUT")
    if clut is None:
        ctx.fail(f"{node.tag} without <CLUT>")
    grid = clut_grid(clut, ctx, n_in)
    if len(set(grid)) != 1:
        ctx.fail(f"{node.tag}: grid {grid}; lut8 / lut16 have one size for every input")
    points = clut_points(grid, n_out, ctx)
    data = clut.find("TableData")
    if data is None:
        ctx.fail(f"{node.tag} CLUT without TableData")
    table = _numbers(data.text, points * n_out + 1, ctx, node.tag)
    if table.size != points * n_out:
        ctx.fail(f"{node.tag} CLUT TableData has {table.size} values, the grid needs "
                 f"{points * n_out}")
    itab = _tables(node, ctx, "BCurves", n_in, top, fixed)
    otab = _tables(node, ctx, "ACurves", n_out, top, fixed)
    m = node.find("Matrix")
    w.u8(n_in)
    w.u8(n_out)
    w.u8(grid[0])
    w.u8(0)
    for i in range(9):
        v = None if m is None else m.get(f"e{i + 1}")
        w.u32(to_s15f16(atof(v)) if v is not None else _IDENTITY[i])
    if not eight:
        w.u16(itab.shape[1])
        w.u16(otab.shape[1])
    w.array(code, itab.ravel())
    w.array(code, np.clip(np.nan_to_num(np.trunc(table)), 0, top).astype(np.int64))
    w.array(code, otab.ravel())


register_tag_type(Codec("mft1", "lut8Type", lambda r, c: _read(r, c, "lut8Type", True),
                        lambda w, n, c, s: _write(w, n, c, True)))
register_tag_type(Codec("mft2", "lut16Type", lambda r, c: _read(r, c, "lut16Type", False),
                        lambda w, n, c, s: _write(w, n, c, False)))
