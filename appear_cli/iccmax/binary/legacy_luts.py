"""ICC.1 ``lut8Type`` ('mft1') and ``lut16Type`` ('mft2') (ICC.1:2010 10.10, 10.11), in
binary and in the XML form the reference's ``iccToXml`` writes (``icMBBToXml``)::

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

from appear_cli.iccmax.binary.mpe import _grid, clut_points
from appear_cli.iccmax.binary.numbers import atof, atoi, parse_numbers, to_s15f16
from appear_cli.iccmax.binary.registry import Codec, register_tag_type
from appear_cli.iccmax.binary.xmlutil import elements, new, sub

#: Largest table in a lut16Type (its u16 entry counts); lut8Type tables have 256 entries.
MAX_TABLE_ENTRIES = 4096
_IDENTITY = (1 << 16, 0, 0, 0, 1 << 16, 0, 0, 0, 1 << 16)


def _ramp(n: int, top: int) -> np.ndarray:
    return np.floor(np.arange(n, dtype=np.float64) * top / max(n - 1, 1) + 0.5).astype(np.int64)


def _curve_text(vals: np.ndarray, top: int, parent, name: str) -> None:
    el = sub(parent, name)
    for v in vals:
        if v.size >= 2 and np.array_equal(v, _ramp(v.size, top)):
            sub(el, "Curve", IdentitySize=v.size)
        else:
            sub(el, "Curve", " ".join(map(str, v.tolist())))


def _read(r, ctx, name: str, eight: bool):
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
    try:
        return parse_numbers(text, cap)
    except ValueError:
        ctx.fail(f"{what}: more than {cap - 1} numbers")


def _tables(node, ctx, name: str, count: int, top: int, fixed: int | None) -> np.ndarray:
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
    grid = _grid(clut, ctx, n_in)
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
