"""ICC.1 curve and LUT types shared by ICC.1 and ICC.2 profiles: ``curveType`` ('curv'),
``parametricCurveType`` ('para'), ``lutAtoBType`` ('mAB ') and ``lutBtoAType`` ('mBA ')
(ICC.1 10.5, 10.16, 10.12, 10.13).

XML as the reference's ``icMBBFromXml`` reads it: ``<Channels InputChannels=
OutputChannels=/>``, ``<ACurves>`` / ``<BCurves>`` / ``<MCurves>`` of ``<Curve>`` (16-bit
integers; empty: the identity of size 0; ``IdentitySize=``) or ``<ParametricCurve
FunctionType=>``, ``<Matrix e1= ... e12=/>`` (attributes; e10-e12 the offsets),
``<CLUT>`` with ``<GridPoints>`` and ``<TableData Precision="1|2">`` (8- or 16-bit
integers). Curves are written padded to 4 bytes (inside the tag, as ``CIccTagCurve::Write``
pads itself). lut8Type and lut16Type live in ``legacy_luts``.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.binary.numbers import atof, atoi, parse_numbers, to_s15f16
from appear_cli.iccmax.binary.registry import Codec, register_tag_type, sig_int, sig_str
from appear_cli.iccmax.binary.xmlutil import elements, function_type, new, sub

#: parametricCurveType parameters per function type.
PARA_PARAMS = {0: 1, 1: 3, 2: 4, 3: 5, 4: 7}


def _uint_values(text, dtype, limit: int) -> np.ndarray:
    vals = parse_numbers(text)
    with np.errstate(invalid="ignore"):
        ints = np.where(np.isfinite(vals), np.trunc(vals), 0).astype(np.int64)
    return (ints & limit).astype(dtype)


def _curve_values(node) -> np.ndarray:
    """The 16-bit entries of a ``<Curve>`` (identity ramps for ``IdentitySize``)."""
    vals = _uint_values(node.text, np.uint16, 0xFFFF) if node.text else np.zeros(0, np.uint16)
    if vals.size == 0 and node.get("IdentitySize"):
        n = atoi(node.get("IdentitySize"))
        if n < 1 or n > 1 << 20:
            raise ValueError(f"IdentitySize {n}")
        ramp = np.arange(n, dtype=np.float32) / np.float32(max(n - 1, 1))
        vals = np.floor(ramp.astype(np.float64) * 65535.0 + 0.5).astype(np.uint16)
    return vals


def write_curve(w, node, ctx) -> None:
    """A ``<Curve>`` or ``<ParametricCurve>`` as a 'curv' / 'para' record, padded to 4.

    Parameters
    ----------
    w : ByteWriter
        The writer, at the record's first byte.
    node : lxml.etree._Element
        The ``<Curve>`` (uInt16 entries) or ``<ParametricCurve FunctionType=>`` node.
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`).

    Raises
    ------
    AppearError
        Another element, bad entries, or a parameter count the function type does not take.
    """
    if node.tag == "Curve":
        try:
            vals = _curve_values(node)
        except ValueError as exc:
            ctx.fail(f"Curve: bad {exc}")
        w.sig(sig_int("curv"))
        w.u32(0)
        w.u32(vals.size)
        w.array("u16", vals)
    elif node.tag == "ParametricCurve":
        ftype = function_type(node, PARA_PARAMS, "ParametricCurve", ctx)
        params = parse_numbers(node.text).astype(np.float32)
        if params.size != PARA_PARAMS[ftype]:
            ctx.fail(f"ParametricCurve type {ftype} needs {PARA_PARAMS[ftype]} parameters")
        w.sig(sig_int("para"))
        w.u32(0)
        w.u16(ftype)
        w.u16(atoi(node.get("Reserved")) if node.get("Reserved") else 0)
        for p in params:
            w.u32(to_s15f16(p))
    else:
        ctx.fail(f"unknown curve <{node.tag}>")
    w.align4()


def read_curve(r, ctx, parent) -> None:
    """Read a 'curv' / 'para' record at ``r``'s position into ``parent``.

    The reader moves past the record and its padding.

    Parameters
    ----------
    r : ByteReader
        The reader, at the record's signature.
    ctx : Context
        As :func:`write_curve`.
    parent : lxml.etree._Element
        The element that gets the ``<Curve>`` or ``<ParametricCurve>`` child.

    Raises
    ------
    AppearError
        An unknown curve type or parametric function type, or a truncated record.
    """
    sig = sig_str(r.sig("curve signature"))
    r.u32("curve reserved")
    if sig == "curv":
        n = r.u32("curve entry count")
        vals = r.array("u16", n, "curve entries")
        sub(parent, "Curve", " ".join(str(int(v)) for v in vals) if n else None)
    elif sig == "para":
        ftype = r.u16("function type")
        res = r.u16("reserved")
        if ftype not in PARA_PARAMS:
            r.fail(f"parametric curve type {ftype} is not supported")
        params = [int(v) / 65536.0 for v in r.array("i32", PARA_PARAMS[ftype], "parameters")]
        attrs = {"FunctionType": ftype}
        if res:
            attrs["Reserved"] = res
        sub(parent, "ParametricCurve", " ".join(repr(p) for p in params), **attrs)
    else:
        r.fail(f"unknown curve type {sig!r}")
    r.skip(min(-r.offset % 4, r.remaining))


def _write_curv_tag(w, node, ctx, start):
    inner = node.find("Curve")
    if inner is None:
        ctx.fail("curveType without <Curve>")
    w.buf[-8:] = b""          # write_curve writes the signature and reserved field itself
    write_curve(w, inner, ctx)


def _write_para_tag(w, node, ctx, start):
    inner = node.find("ParametricCurve")
    if inner is None:
        ctx.fail("parametricCurveType without <ParametricCurve>")
    w.buf[-8:] = b""
    write_curve(w, inner, ctx)


def _read_curve_tag(r, ctx, name):
    node = new(name)
    r.seek(0, "curve")
    read_curve(r, ctx, node)
    return node


register_tag_type(Codec("curv", "curveType", lambda r, c: _read_curve_tag(r, c, "curveType"),
                        _write_curv_tag))
register_tag_type(Codec("para", "parametricCurveType",
                        lambda r, c: _read_curve_tag(r, c, "parametricCurveType"),
                        _write_para_tag))

# -- lutAtoB / lutBtoA -----------------------------------------------------------------------


def _counts(kind: str, n_in: int, n_out: int) -> dict:
    """Curves per set: A2B has A on the input; B2A has B and the matrix on the input."""
    if kind == "mAB ":
        return {"B": n_out, "M": n_out, "A": n_in}
    return {"B": n_in, "M": n_in, "A": n_out}


def _write_mbb(w, node, ctx, start, kind):
    ch = node.find("Channels")
    if ch is None or ch.get("InputChannels") is None or ch.get("OutputChannels") is None:
        ctx.fail(f"{node.tag} needs <Channels InputChannels= OutputChannels=>")
    n_in, n_out = atoi(ch.get("InputChannels")), atoi(ch.get("OutputChannels"))
    counts = _counts(kind, n_in, n_out)
    parts: dict = {}
    for el in elements(node):
        if el.tag in ("ACurves", "BCurves", "MCurves", "Matrix", "CLUT") and el.tag not in parts:
            parts[el.tag] = el
    w.u8(n_in)
    w.u8(n_out)
    w.u16(0)
    table = w.tell()
    w.zeros(20)
    offsets = [0] * 5

    def curves(name, slot):
        el = parts.get(name)
        if el is None:
            return
        offsets[slot] = w.tell() - start
        items = [c for c in elements(el) if c.tag in ("Curve", "ParametricCurve")]
        n = counts[name[0]]
        if len(items) < n:
            ctx.fail(f"{name} has {len(items)} curves, {n} needed")
        for c in items[:n]:
            write_curve(w, c, ctx)

    curves("BCurves", 0)
    if "Matrix" in parts:
        offsets[1] = w.tell() - start
        m = parts["Matrix"]
        for i in range(12):
            v = m.get(f"e{i + 1}")
            w.u32(to_s15f16(atof(v)) if v is not None else 0)
    curves("MCurves", 2)
    if "CLUT" in parts:
        offsets[3] = w.tell() - start
        _write_clut16(w, parts["CLUT"], ctx, n_in, n_out)
        w.align4()
    curves("ACurves", 4)
    for i, off in enumerate(offsets):
        w.put_u32(table + 4 * i, off)


def _write_clut16(w, node, ctx, n_in, n_out):
    from appear_cli.iccmax.binary.mpe import clut_grid, clut_points

    grid = clut_grid(node, ctx, n_in)
    points = clut_points(grid, n_out, ctx)
    table = node.find("TableData")
    if table is None:
        ctx.fail("CLUT without TableData")
    if table.get("Filename") or table.get("File"):
        ctx.fail("a lutAtoB / lutBtoA CLUT from a data file is not supported")
    precision = 1 if atoi(table.get("Precision")) == 1 else 2
    vals = _uint_values(table.text, np.int64, 0xFFFFFFFF)
    if vals.size != points * n_out:
        ctx.fail(f"CLUT TableData has {vals.size} values, the grid needs {points * n_out}")
    w.raw(bytes(grid + [0] * (16 - len(grid))))
    w.u8(precision)
    w.zeros(3)
    w.array("u8" if precision == 1 else "u16",
            np.clip(vals, 0, 255 if precision == 1 else 65535))


def _read_mbb(r, ctx, kind):
    name = "lutAtoBType" if kind == "mAB " else "lutBtoAType"
    node = new(name)
    n_in, n_out = r.u8("input channels"), r.u8("output channels")
    r.u16("reserved")
    offs = [r.u32(f"offset {i}") for i in range(5)]
    sub(node, "Channels", InputChannels=n_in, OutputChannels=n_out)
    counts = _counts(kind, n_in, n_out)

    def curves(name_, off):
        if not off:
            return
        r.seek(off, name_)
        el = sub(node, name_)
        for _ in range(counts[name_[0]]):
            read_curve(r, ctx, el)

    curves("BCurves", offs[0])
    if offs[1]:
        r.seek(offs[1], "matrix")
        vals = [int(v) / 65536.0 for v in r.array("i32", 12, "matrix")]
        sub(node, "Matrix", **{f"e{i + 1}": repr(v) for i, v in enumerate(vals)})
    curves("MCurves", offs[2])
    if offs[3]:
        from appear_cli.iccmax.binary.mpe import clut_points

        r.seek(offs[3], "CLUT")
        grid = list(r.raw(16, "grid points")[:n_in])
        precision = r.u8("precision")
        r.skip(3)
        if n_in > 15 or any(g < 2 for g in grid) or precision not in (1, 2):
            r.fail(f"CLUT grid {grid}, precision {precision}")
        points = clut_points(grid, n_out, r)
        vals = r.array("u8" if precision == 1 else "u16", points * n_out, "CLUT table")
        clut = sub(node, "CLUT")
        sub(clut, "GridPoints", " ".join(map(str, grid)))
        sub(clut, "TableData", " ".join(str(int(v)) for v in vals), Precision=precision)
    curves("ACurves", offs[4])
    return node


register_tag_type(Codec("mAB ", "lutAtoBType", lambda r, c: _read_mbb(r, c, "mAB "),
                        lambda w, n, c, s: _write_mbb(w, n, c, s, "mAB ")))
register_tag_type(Codec("mBA ", "lutBtoAType", lambda r, c: _read_mbb(r, c, "mBA "),
                        lambda w, n, c, s: _write_mbb(w, n, c, s, "mBA ")))
