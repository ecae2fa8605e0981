"""``multiProcessElementType`` and its processing elements (ICC.2 clause 11).

Layouts and XML follow the reference (``IccTagMPE.cpp``, ``IccMpeBasic.cpp``,
``IccMpeSpectral.cpp``, ``IccMpeXml.cpp``): each element is its signature, a reserved
field, 16-bit input and output channel counts and its body; the tag and the curve set
keep a position table (offset, size) of their parts, each part padded to 4 bytes.

Element codecs (registered in :data:`~.registry.ELEMENTS`) read with
``read(r, ctx, n_in, n_out) -> node`` (``r`` after the 12 element header bytes) and write
with ``write(w, node, ctx, start)`` everything after the signature and reserved field,
the channel counts included (the curve set writes its input count twice, as the reference
does).

XML numbers are read as ``CIccFloatArray::ParseArray`` reads them: at most the expected
count (more is an error, fewer leave zeros); data files named by ``File=`` /
``Filename=`` are read inside the profile's folder only.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.binary.caps import MAX_CHANNELS, MAX_ELEMENTS, MAX_VALUES
from appear_cli.iccmax.binary.numbers import (atof, atoi, f16_to_float, f32, float_to_f16,
                                               fmt_float, fmt_floats, parse_numbers)
from appear_cli.iccmax.binary.positions import (read_table, reserve_table, with_duplicates,
                                                 write_parts)
from appear_cli.iccmax.binary.registry import (ELEMENTS, ELEMENTS_BY_XML, Codec,
                                               register_element, register_tag_type, sig_int,
                                               sig_str)
from appear_cli.iccmax.binary.stream import ByteReader
from appear_cli.iccmax.binary.xmlutil import elements, function_type, new, sub
from appear_cli.iccmax.mpe.matrix import invert3x3

# -- shared helpers ----------------------------------------------------------------------

#: icValueType storage codes.
STORAGE_F32, STORAGE_F16, STORAGE_U16, STORAGE_U8 = 0, 1, 2, 3
_STORAGE_BYTES = {STORAGE_F32: 4, STORAGE_F16: 2, STORAGE_U16: 2, STORAGE_U8: 1}


def float_values(node, ctx, expected: int | None = None, what: str = "data") -> np.ndarray:
    """float32 numbers of ``node``'s text, as ``CIccFloatArray::ParseArray`` reads them.

    More than ``expected`` is an error; fewer are padded with zeros.

    Parameters
    ----------
    node : lxml.etree._Element or None
        The element whose text holds the numbers (None: no numbers).
    ctx : Context
        The conversion context (:class:`~appear_cli.iccmax.binary.registry.Context`).
    expected : int or None, optional
        The count the element needs; None: as many as there are.
    what : str, optional
        What the numbers are, named in the error.

    Returns
    -------
    ndarray, shape (expected,) or (n,)
        The numbers as float32.

    Raises
    ------
    AppearError
        More than ``expected`` numbers, or more than the cap of values.
    """
    try:
        vals = parse_numbers(node.text if node is not None else "", MAX_VALUES)
    except ValueError as exc:
        ctx.fail(f"{what}: {exc}")
    vals = vals.astype(np.float32)
    if expected is None:
        return vals
    if vals.size > expected:
        ctx.fail(f"{what} holds {vals.size} numbers, at most {expected} expected")
    out = np.zeros(expected, dtype=np.float32)
    out[:vals.size] = vals
    return out


def write_stored(w, values, storage: int, ctx) -> None:
    """Values in a storage type as ``WriteUInt8Float`` ... ``WriteFloat32Float`` write them.

    Parameters
    ----------
    w : ByteWriter
        The writer.
    values : array_like
        The values (taken as float32; for the integer types on the [0, 1] scale, NaN as 0,
        clipped and rounded half up).
    storage : int
        ``STORAGE_F32``, ``STORAGE_F16``, ``STORAGE_U16`` or ``STORAGE_U8``.
    ctx : Context
        As :func:`float_values`.

    Raises
    ------
    AppearError
        An unknown storage type.
    """
    v = np.asarray(values, dtype=np.float32)
    if storage == STORAGE_F32:
        w.array("f32", v)
    elif storage == STORAGE_F16:
        w.array("u16", float_to_f16(v))
    elif storage in (STORAGE_U16, STORAGE_U8):
        scale = 65535.0 if storage == STORAGE_U16 else 255.0
        with np.errstate(invalid="ignore"):
            c = np.where(np.isnan(v), 0.0, np.clip(v.astype(np.float64), 0.0, 1.0))
        q = np.floor(c * scale + 0.5).astype(np.int64)
        w.array("u16" if storage == STORAGE_U16 else "u8", q)
    else:
        ctx.fail(f"unknown storage type {storage}")


def read_stored(r, count: int, storage: int, what: str) -> np.ndarray:
    """``count`` values in a storage type, read back as :func:`write_stored` writes them.

    Parameters
    ----------
    r : ByteReader
        The reader.
    count : int
        How many values.
    storage : int
        As :func:`write_stored`.
    what : str
        What the values are, named in the error.

    Returns
    -------
    ndarray, shape (count,)
        float32 values (the integer types divided by 65535 or 255).

    Raises
    ------
    AppearError
        An unknown storage type, or a truncated element.
    """
    if storage not in _STORAGE_BYTES:
        r.fail(f"{what}: unknown storage type {storage}")
    if storage == STORAGE_F32:
        return r.array("f32", count, what)
    if storage == STORAGE_F16:
        return f16_to_float(r.array("u16", count, what))
    if storage == STORAGE_U16:
        return (r.array("u16", count, what) / 65535.0).astype(np.float32)
    return (r.array("u8", count, what) / 255.0).astype(np.float32)


def data_file_values(node, ctx, storage: int, text_scale: bool) -> np.ndarray | None:
    """Samples in a file named by ``Filename=`` / ``File=``, as the reference's readers load them.

    The file (``Format`` text or binary, ``Endian``) is resolved inside the profile's
    folder only, as the curve and CLUT readers of the reference load it.

    Parameters
    ----------
    node : lxml.etree._Element
        The element that may name a file.
    ctx : Context
        As :func:`float_values`; its ``base_dir`` is the profile's folder.
    storage : int
        As :func:`write_stored`: the encoding of a binary file.
    text_scale : bool
        A text file holds numbers in the storage type's encoding too; False: as floats.

    Returns
    -------
    ndarray or None
        The samples; None when the element names no file.

    Raises
    ------
    AppearError
        A file outside the profile's folder, missing or unreadable.
    """
    name = node.get("Filename") or node.get("File")
    if not name:
        return None
    from appear_cli.iccmax.xmlsafe import read_data_file, resolve_inside

    path = resolve_inside(ctx.base_dir or ".", name, ctx.where)
    fmt = node.get("Format") or "text"
    enc = {STORAGE_F32: "float32", STORAGE_F16: "float16", STORAGE_U16: "uint16",
           STORAGE_U8: "uint8"}.get(storage, "float32")
    if fmt == "text" and not text_scale:
        enc = "float32"
    return read_data_file(path, fmt, enc, ctx.where, node.get("Endian") or "big")


def element_channels(node, ctx) -> tuple[int, int]:
    """An element's ``InputChannels`` and ``OutputChannels`` (16-bit, as the binary holds them).

    Parameters
    ----------
    node : lxml element
        The element's XML.
    ctx : EncodeContext
        The encoding context (its ``fail`` raises).

    Returns
    -------
    tuple of int
        ``(n_in, n_out)``, both non-zero.
    """
    n_in = atoi(node.get("InputChannels")) & 0xFFFF
    n_out = atoi(node.get("OutputChannels")) & 0xFFFF
    if not n_in or not n_out:
        ctx.fail(f"<{node.tag}> needs InputChannels and OutputChannels")
    return n_in, n_out


def write_element_head(w, n_in: int, n_out: int) -> None:
    """Write an element's channel counts after its signature and reserved bytes (ICC.2 11.2).

    Parameters
    ----------
    w : ByteWriter
        The element's bytes.
    n_in, n_out : int
        Its input and output channels (uInt16Number each).
    """
    w.u16(n_in)
    w.u16(n_out)


def _range_f16(node) -> tuple[int, int, int]:
    return (int(float_to_f16([atof(node.get("start"))])[0]),
            int(float_to_f16([atof(node.get("end"))])[0]), atoi(node.get("steps")) & 0xFFFF)


def _range_xml(parent, rng) -> None:
    start, end = f16_to_float([rng[0], rng[1]])
    sub(parent, "Wavelengths", start=fmt_float(start), end=fmt_float(end), steps=rng[2])


# -- element framework -------------------------------------------------------------------


def read_element(r: ByteReader, ctx):
    """One element from a reader whose window is exactly the element.

    Parameters
    ----------
    r : ByteReader
        A reader over the element's bytes, at its signature.
    ctx : Context
        As :func:`float_values`.

    Returns
    -------
    lxml.etree._Element
        The element's XML node, with ``InputChannels`` / ``OutputChannels``.

    Raises
    ------
    AppearError
        An unknown element signature, or bad element data.
    """
    sig = sig_str(r.sig("element signature"))
    reserved = r.u32("element reserved field")
    n_in, n_out = r.u16("element input channels"), r.u16("element output channels")
    codec = ELEMENTS.get(sig)
    if codec is None:
        r.fail(f"unknown processing element {sig!r}")
    node = codec.read(r, ctx, n_in, n_out)
    if node.get("InputChannels") is None:
        node.set("InputChannels", str(n_in))
        node.set("OutputChannels", str(n_out))
    if reserved:
        node.set("Reserved", str(reserved))
    return node


def write_element(w, node, ctx) -> None:
    """Write one element (signature, reserved field, channel counts, body) from its XML node.

    Parameters
    ----------
    w : ByteWriter
        The writer, at the element's first byte.
    node : lxml.etree._Element
        The element's XML node.
    ctx : Context
        As :func:`float_values`.

    Raises
    ------
    AppearError
        An unknown element, or what its codec refuses.
    """
    codec = ELEMENTS_BY_XML.get(node.tag)
    if codec is None:
        ctx.fail(f"unknown processing element <{node.tag}>")
    start = w.tell()
    w.sig(codec.sig)
    reserved = node.get("Reserved")
    w.u32(atoi(reserved) if reserved else 0)
    codec.write(w, node, ctx, start)


def read_position_table(r, n: int, what: str) -> list[tuple[int, int]]:
    """An element's table of ``n`` (offset, size) pairs of its sub-elements.

    Parameters
    ----------
    r : ByteReader
        Positioned at the table.
    n : int
        How many entries.
    what : str
        The element type, named in errors (``"<what> position table"``).

    Returns
    -------
    list of (int, int)
    """
    return read_table(r, n, f"{what} position table")


# -- the tag -------------------------------------------------------------------------------


def _read_mpet(r, ctx):
    n_in, n_out = r.u16("input channels"), r.u16("output channels")
    count = r.u32("element count")
    positions = read_position_table(r, count, "multiProcessElementType")
    node = new("multiProcessElementType")
    mpe = sub(node, "MultiProcessElements", InputChannels=n_in, OutputChannels=n_out)
    ectx = ctx.nested("processing elements")
    for i, (off, size) in enumerate(positions):
        mpe.append(read_element(r.sub(off, size, f"element {i}"), ectx))
    return node


def _write_mpet(w, node, ctx, start):
    mpe = node.find("MultiProcessElements")
    if mpe is None:
        ctx.fail("multiProcessElementType without MultiProcessElements")
    if mpe.get("InputChannels") is None or mpe.get("OutputChannels") is None:
        ctx.fail("MultiProcessElements needs InputChannels and OutputChannels")
    elems = elements(mpe)
    write_element_head(w, atoi(mpe.get("InputChannels")), atoi(mpe.get("OutputChannels")))
    w.u32(len(elems))
    if elems:
        ectx = ctx.nested("processing elements")
        write_parts(w, reserve_table(w, len(elems)), range(len(elems)),
                    lambda i: write_element(w, elems[i], ectx), start)


register_tag_type(Codec("mpet", "multiProcessElementType", _read_mpet, _write_mpet))

# -- matrix --------------------------------------------------------------------------------


def _read_matrix(r, ctx, n_in, n_out):
    node = new("MatrixElement", InputChannels=n_in, OutputChannels=n_out)
    n = n_in * n_out
    if r.remaining >= 4 * (n + n_out):
        m = r.array("f32", n, "matrix")
        rows = [fmt_floats(m[j * n_in:(j + 1) * n_in]) for j in range(n_out)]
        sub(node, "MatrixData", "\n" + "\n".join(rows) + "\n")
    c = r.array("f32", n_out, "matrix constants")
    if np.any(c != 0) or np.any(np.signbit(c)):
        sub(node, "ConstantData", fmt_floats(c))
    return node


def _write_matrix(w, node, ctx, start):
    n_in, n_out = element_channels(node, ctx)
    write_element_head(w, n_in, n_out)
    data = node.find("MatrixData")
    if data is not None:
        m = float_values(data, ctx, n_in * n_out, "MatrixData")
        if (data.get("InvertMatrix") or "false").lower() == "true":
            if (n_in, n_out) != (3, 3):
                ctx.fail("InvertMatrix is supported for 3 x 3 matrices only (as the reference)")
            m = invert3x3(m)
            if m is None:
                ctx.fail("InvertMatrix: the matrix cannot be inverted")
        w.array("f32", m)
    const = node.find("ConstantData")
    w.array("f32", float_values(const, ctx, n_out, "ConstantData") if const is not None
            else np.zeros(n_out, dtype=np.float32))


register_element(Codec("matf", "MatrixElement", _read_matrix, _write_matrix))

# -- curves ----------------------------------------------------------------------------------

_FORMULA_PARAMS = {0: 4, 1: 5, 2: 5, 3: 5, 4: 5, 5: 6, 6: 7, 7: 6}
_F32_MAX = float(np.finfo(np.float32).max)


def _seg_pos(text: str | None) -> float:
    t = text or ""
    if t.startswith("-inf"):
        return -_F32_MAX
    if t.startswith("+inf"):
        return _F32_MAX
    return f32(atof(t))


def _pos_text(v: float) -> str:
    if v == -_F32_MAX:
        return "-infinity"
    if v == _F32_MAX:
        return "+infinity"
    return fmt_float(v)


def _write_segmented(w, node, ctx):
    segs = [el for el in elements(node)]
    parsed = []
    for el in segs:
        start = _seg_pos(el.get("Start"))
        if el.tag == "FormulaSegment":
            ftype = function_type(el, _FORMULA_PARAMS, "FormulaSegment", ctx)
            params = float_values(el, ctx, None, "FormulaSegment")
            n = _FORMULA_PARAMS[ftype]
            if params.size < n:
                ctx.fail(f"FormulaSegment type {ftype} needs {n} parameters, has {params.size}")
            parsed.append(("parf", start, ftype, atoi(el.get("Reserved2")), params[:n]))
        elif el.tag == "SampledSegment":
            vals = data_file_values(el, ctx, STORAGE_F32, False)
            if vals is None:
                vals = float_values(el, ctx, None, "SampledSegment")
            parsed.append(("samf", start, 0, 0, vals.astype(np.float32)))
        else:
            ctx.fail(f"unknown curve segment <{el.tag}>")
    w.sig(sig_int("curf"))
    w.u32(0)
    w.u16(len(parsed))
    w.u16(0)
    for seg in parsed[1:]:
        w.f32(seg[1])
    for kind, _, ftype, res2, vals in parsed:
        w.sig(sig_int(kind))
        w.u32(0)
        if kind == "parf":
            w.u16(ftype)
            w.u16(res2)
            w.array("f32", vals)
        else:
            n = max(vals.size - 1, 0)
            w.u32(n)
            w.array("f32", vals[1:])


def _read_segmented(r, ctx):
    node = new("SegmentedCurve")
    r.u32("curve reserved")
    n = r.u16("segment count")
    r.u16("reserved")
    if n == 0:
        r.fail("segmented curve without segments")
    breaks = r.array("f32", n - 1, "break points", MAX_ELEMENTS)
    for i in range(n):
        start = -_F32_MAX if i == 0 else float(breaks[i - 1])
        end = _F32_MAX if i == n - 1 else float(breaks[i])
        sig = sig_str(r.sig("segment signature"))
        r.u32("segment reserved")
        if sig == "parf":
            ftype = r.u16("function type")
            res2 = r.u16("reserved")
            if ftype not in _FORMULA_PARAMS:
                r.fail(f"formula segment type {ftype} is not supported")
            params = r.array("f32", _FORMULA_PARAMS[ftype], "formula parameters")
            attrs = {"Start": _pos_text(start), "End": _pos_text(end), "FunctionType": ftype}
            if res2:
                attrs["Reserved2"] = res2
            sub(node, "FormulaSegment", fmt_floats(params), **attrs)
        elif sig == "samf":
            count = r.u32("sample count")
            vals = r.array("f32", count, "segment samples")
            # the reference's first sample comes from the previous segment; it is not stored
            sub(node, "SampledSegment", fmt_floats(np.concatenate([[0.0], vals])),
                Start=_pos_text(start), End=_pos_text(end))
        else:
            r.fail(f"unknown curve segment {sig!r}")
    return node


def _write_single(w, node, ctx):
    for a in ("FirstEntry", "LastEntry"):
        if node.get(a) is None:
            ctx.fail(f"SingleSampledCurve without {a}")
    storage = atoi(node.get("StorageType")) if node.get("StorageType") is not None else 0
    ext = atoi(node.get("ExtensionType")) if node.get("ExtensionType") is not None else 0
    vals = data_file_values(node, ctx, storage, True)
    if vals is None:
        vals = float_values(node, ctx, None, "SingleSampledCurve")
    w.sig(sig_int("sngf"))
    w.u32(0)
    w.u32(vals.size)
    w.f32(f32(atof(node.get("FirstEntry"))))
    w.f32(f32(atof(node.get("LastEntry"))))
    w.u16(ext)
    w.u16(storage)
    write_stored(w, vals, storage, ctx)


def _read_single(r, ctx):
    r.u32("curve reserved")
    count = r.u32("sample count")
    first, last = r.f32("first entry"), r.f32("last entry")
    ext, storage = r.u16("extension type"), r.u16("storage type")
    vals = read_stored(r, count, storage, "curve samples")
    return new("SingleSampledCurve", fmt_floats(vals), FirstEntry=fmt_float(first),
               LastEntry=fmt_float(last), StorageType=storage, ExtensionType=ext)


def _write_sampled_calc(w, node, ctx):
    for a in ("FirstEntry", "LastEntry", "DesiredSize"):
        if node.get(a) is None:
            ctx.fail(f"SampledCalculatorCurve without {a}")
    calc = node.find("CalculatorElement")
    if calc is None:
        ctx.fail("SampledCalculatorCurve without a CalculatorElement")
    w.sig(sig_int("clcf"))
    w.u32(0)
    w.u32(atoi(node.get("DesiredSize")))
    w.f32(f32(atof(node.get("FirstEntry"))))
    w.f32(f32(atof(node.get("LastEntry"))))
    # the reference's XML reader leaves the extension type and reserved field at 0
    w.u16(atoi(node.get("ExtensionType")) if node.get("ExtensionType") else 0)
    w.u16(0)
    write_element(w, calc, ctx.nested("calculator curve"))


def _read_sampled_calc(r, ctx):
    r.u32("curve reserved")
    size = r.u32("desired size")
    first, last = r.f32("first entry"), r.f32("last entry")
    ext = r.u16("extension type")
    r.u16("reserved")
    node = new("SampledCalculatorCurve", FirstEntry=fmt_float(first),
               LastEntry=fmt_float(last), DesiredSize=size)
    if ext:
        node.set("ExtensionType", str(ext))
    node.append(read_element(r.sub(r.offset, r.remaining, "curve calculator"),
                             ctx.nested("calculator curve")))
    return node


_CURVE_WRITERS = {"SegmentedCurve": _write_segmented, "SingleSampledCurve": _write_single,
                  "SampledCalculatorCurve": _write_sampled_calc}
_CURVE_READERS = {"curf": _read_segmented, "sngf": _read_single, "clcf": _read_sampled_calc}


def write_curve(w, node, ctx) -> None:
    """Write one curve of a curve set (segmented, single sampled or sampled calculator).

    Parameters
    ----------
    w, node, ctx
        As :func:`write_element`, for a curve.

    Raises
    ------
    AppearError
        An unknown curve element, or bad curve data.
    """
    fn = _CURVE_WRITERS.get(node.tag)
    if fn is None:
        ctx.fail(f"unknown curve <{node.tag}>")
    fn(w, node, ctx)


def read_curve(r, ctx):
    """Read one curve of a curve set, dispatching on its signature.

    Parameters
    ----------
    r, ctx
        As :func:`read_element`, for a curve.

    Returns
    -------
    lxml.etree._Element
        The curve's XML node.

    Raises
    ------
    AppearError
        An unknown curve type, or bad curve data.
    """
    sig = sig_str(r.sig("curve signature"))
    fn = _CURVE_READERS.get(sig)
    if fn is None:
        r.fail(f"unknown curve type {sig!r}")
    return fn(r, ctx)


def _write_curve_set(w, node, ctx, start):
    n = atoi(node.get("InputChannels")) & 0xFFFF
    if not n or atoi(node.get("OutputChannels")) != n:
        ctx.fail("CurveSetElement needs InputChannels equal to OutputChannels")

    def curve(el):
        if el.tag not in _CURVE_WRITERS:
            ctx.fail(f"unknown curve <{el.tag}>")
        return el

    keys, curves = with_duplicates(
        node, "DuplicateCurve", n, ctx, curve, f"CurveSetElement has more than {n} curves",
        lambda el: f"DuplicateCurve Index {el.get('Index')} refers to no earlier curve")
    if len(keys) != n:
        ctx.fail(f"CurveSetElement has {len(keys)} curves for {n} channels")
    write_element_head(w, n, n)
    write_parts(w, reserve_table(w, n), keys, lambda k: write_curve(w, curves[k], ctx), start)


def _read_curve_set(r, ctx, n_in, n_out):
    node = new("CurveSetElement", InputChannels=n_in, OutputChannels=n_out)
    positions = read_position_table(r, n_in, "curve set")
    seen: dict[tuple[int, int], int] = {}
    for i, (off, size) in enumerate(positions):
        if (off, size) in seen:
            sub(node, "DuplicateCurve", Index=seen[(off, size)])
            continue
        seen[(off, size)] = i
        node.append(read_curve(r.sub(off, size, f"curve {i}"), ctx))
    return node


register_element(Codec("cvst", "CurveSetElement", _read_curve_set, _write_curve_set))

# -- CLUTs ---------------------------------------------------------------------------------


def clut_grid(node, ctx, n_in: int) -> list[int]:
    """A CLUT's grid points per input axis from ``GridPoints`` or ``GridGranularity``.

    Parameters
    ----------
    node : lxml element
        The CLUT's XML.
    ctx : EncodeContext
        The encoding context (its ``fail`` raises).
    n_in : int
        The input channels (at most 15 axes; each axis at least 2 points).

    Returns
    -------
    list of int
        One 8-bit count per axis.
    """
    g = node.find("GridPoints")
    if g is not None:
        pts = parse_numbers(g.text, 16)
        if pts.size == 0:
            ctx.fail("GridPoints without numbers")
        grid = [int(v) & 0xFF for v in pts[:n_in]]
        grid += [0] * (n_in - len(grid))
    elif node.get("GridGranularity") is not None:
        grid = [atoi(node.get("GridGranularity")) & 0xFF] * n_in
    else:
        ctx.fail(f"<{node.tag}> without GridPoints or GridGranularity")
    if n_in > 15 or any(v < 2 for v in grid):
        ctx.fail(f"<{node.tag}>: grid {grid} for {n_in} inputs")
    return grid


def clut_points(grid, n_out: int, ctx) -> int:
    """The number of grid points of a CLUT, checked against the cap before allocating.

    Parameters
    ----------
    grid : sequence of int
        The grid points on each input axis.
    n_out : int
        The output channels.
    ctx : Context
        As :func:`float_values`.

    Returns
    -------
    int
        The product of ``grid``.

    Raises
    ------
    AppearError
        Points x outputs exceed :data:`~appear_cli.iccmax.binary.caps.MAX_VALUES`.
    """
    points = 1
    for g in grid:
        points *= g
    if points * n_out > MAX_VALUES:
        ctx.fail(f"CLUT of {'x'.join(map(str, grid))} points x {n_out} outputs exceeds the cap "
                 f"of {MAX_VALUES} values")
    return points


def clut_table(node, ctx, count: int) -> np.ndarray:
    """The ``count`` values of a CLUT's ``TableData``, from its text or from a data file.

    Parameters
    ----------
    node : lxml.etree._Element
        The CLUT element.
    ctx : Context
        As :func:`data_file_values`.
    count : int
        Grid points x output channels.

    Returns
    -------
    ndarray, shape (count,)
        The table's values.

    Raises
    ------
    AppearError
        No ``TableData``, a file holding another count, or more numbers than ``count``.
    """
    table = node.find("TableData")
    if table is None:
        ctx.fail(f"<{node.tag}> without TableData")
    name = table.get("Filename") or table.get("File")
    if name:
        from appear_cli.iccmax.xmlsafe import read_data_file, resolve_inside

        path = resolve_inside(ctx.base_dir or ".", name, ctx.where)
        enc = {"int8": "uint8", "int16": "uint16", "float": "float32", "": "float32"}.get(
            table.get("FileEncoding") or "", "float32")
        fmt = table.get("Format") or "text"
        vals = read_data_file(path, fmt, enc, ctx.where, table.get("Endian") or "big")
        if vals.size != count:
            ctx.fail(f"TableData file holds {vals.size} values, the grid needs {count}")
        return vals
    return float_values(table, ctx, count, "TableData")


def _write_clut(w, node, ctx, start, ext=False):
    n_in, n_out = element_channels(node, ctx)
    write_element_head(w, n_in, n_out)
    storage = 0
    if ext:
        storage = atoi(node.get("StorageType") or "0") & 0xFFFF
        w.u16(storage)
        w.u16(atoi(node.get("Reserved2") or "0"))
    grid = clut_grid(node, ctx, n_in)
    points = clut_points(grid, n_out, ctx)
    w.raw(bytes(grid + [0] * (16 - len(grid))))
    write_stored(w, clut_table(node, ctx, points * n_out), storage, ctx)


def _read_clut(r, ctx, n_in, n_out, ext=False):
    attrs = {"InputChannels": n_in, "OutputChannels": n_out}
    storage = 0
    if ext:
        storage = r.u16("storage type")
        res2 = r.u16("reserved")
        attrs["StorageType"] = storage
        if res2:
            attrs["Reserved2"] = res2
    if n_in > 15:
        r.fail(f"CLUT with {n_in} inputs (at most 15)")
    grid = list(r.raw(16, "grid points")[:n_in])
    if any(g < 2 for g in grid):
        r.fail(f"CLUT grid {grid}: every size must be at least 2")
    points = clut_points(grid, n_out, r)
    node = new("ExtCLutElement" if ext else "CLutElement", **attrs)
    sub(node, "GridPoints", " ".join(map(str, grid)))
    vals = read_stored(r, points * n_out, storage, "CLUT table")
    sub(node, "TableData", "\n" + fmt_floats(vals) + "\n")
    return node


register_element(Codec("clut", "CLutElement", _read_clut, _write_clut))
register_element(Codec("xclt", "ExtCLutElement",
                       lambda r, c, i, o: _read_clut(r, c, i, o, True),
                       lambda w, n, c, s: _write_clut(w, n, c, s, True)))

# -- tint array ----------------------------------------------------------------------------


def _write_tint(w, node, ctx, start):
    from appear_cli.iccmax.binary.profile import write_tag

    n_in, n_out = element_channels(node, ctx)
    write_element_head(w, n_in, n_out)
    inner = elements(node)
    if not inner:
        ctx.fail("TintArrayElement without its number array")
    write_tag(w, inner[0], ctx.nested("tint array"))


def _read_tint(r, ctx, n_in, n_out):
    from appear_cli.iccmax.binary.profile import read_tag

    node = new("TintArrayElement", InputChannels=n_in, OutputChannels=n_out)
    node.append(read_tag(r.sub(r.offset, r.remaining, "tint array"), ctx.nested("tint array")))
    return node


register_element(Codec("tint", "TintArrayElement", _read_tint, _write_tint))

# -- tone map --------------------------------------------------------------------------------


def _write_tonemap(w, node, ctx, start):
    n_in, n_out = element_channels(node, ctx)
    if n_in != n_out + 1:
        ctx.fail("ToneMapElement needs InputChannels = OutputChannels + 1")
    lum = node.find("LuminanceCurve")
    lum_curve = elements(lum)[0] if lum is not None and elements(lum) else None
    if lum_curve is None:
        ctx.fail("ToneMapElement without a LuminanceCurve")
    funcs_node = node.find("ToneMapFunctions")

    def function(el):
        if el.tag != "ToneMapFunction":
            ctx.fail(f"unknown tone map function <{el.tag}>")
        if atoi(el.get("FunctionType")) != 0:
            ctx.fail("ToneMapFunction FunctionType must be 0")
        params = float_values(el, ctx, None, "ToneMapFunction")
        if params.size < 3:
            ctx.fail("ToneMapFunction needs 3 parameters")
        return atoi(el.get("Reserved2")), params[:3]

    keys, funcs = with_duplicates(funcs_node, "DuplicateFunction", n_out, ctx, function,
                                  f"ToneMapFunctions has more than {n_out} functions",
                                  lambda el: "DuplicateFunction refers to no earlier function")
    if len(keys) < n_out:
        ctx.fail(f"ToneMapFunctions has {len(keys)} functions for {n_out} channels")
    write_element_head(w, n_in, n_out)
    table = reserve_table(w, 1 + n_out)
    write_parts(w, table, [0], lambda _: write_curve(w, lum_curve, ctx), start)

    def write_function(key):
        reserved2, params = funcs[key]
        w.sig(sig_int("mapf"))
        w.u32(0)
        w.u16(0)
        w.u16(reserved2)
        w.array("f32", params)

    write_parts(w, table, keys, write_function, start, first=1)


def _read_tonemap(r, ctx, n_in, n_out):
    node = new("ToneMapElement", InputChannels=n_in, OutputChannels=n_out)
    positions = read_position_table(r, n_out + 1, "tone map")
    lum = sub(node, "LuminanceCurve")
    off, size = positions[0]
    lum.append(read_curve(r.sub(off, size, "luminance curve"), ctx))
    funcs = sub(node, "ToneMapFunctions")
    seen: dict = {}
    for i, (off, size) in enumerate(positions[1:]):
        if (off, size) in seen:
            sub(funcs, "DuplicateFunction", Index=seen[(off, size)])
            continue
        seen[(off, size)] = i
        fr = r.sub(off, size, f"tone map function {i}")
        if sig_str(fr.sig("function signature")) != "mapf":
            fr.fail("tone map function is not 'mapf'")
        fr.u32()
        ftype, res2 = fr.u16(), fr.u16()
        params = fr.array("f32", 3, "tone map parameters")
        attrs = {"FunctionType": ftype}
        if res2:
            attrs["Reserved2"] = res2
        sub(funcs, "ToneMapFunction", fmt_floats(params), **attrs)
    return node


register_element(Codec("tmap", "ToneMapElement", _read_tonemap, _write_tonemap))

# -- colour appearance (JabToXYZ / XYZToJab) -------------------------------------------------

_CAM_FIELDS = ("Luminance", "BackgroundLuminance", "ImpactSurround",
               "ChromaticInductionFactor", "AdaptationFactor")


def _write_cam(w, node, ctx, start):
    n_in, n_out = element_channels(node, ctx)
    if (n_in, n_out) != (3, 3):
        ctx.fail(f"<{node.tag}> must have 3 input and 3 output channels")
    p = node.find("ColorAppearanceParams")
    if p is None:
        ctx.fail(f"<{node.tag}> without ColorAppearanceParams")
    xyz = p.find("WhitePoint/XYZNumber")
    if xyz is None:
        ctx.fail("ColorAppearanceParams without WhitePoint")
    vals = [atof(xyz.get(k)) for k in "XYZ"]
    for name in _CAM_FIELDS:
        el = p.find(name)
        if el is None or not el.text:
            ctx.fail(f"ColorAppearanceParams without {name}")
        vals.append(atof(el.text))
    write_element_head(w, 3, 3)
    w.array("f32", np.array(vals, dtype=np.float32))


def _read_cam(r, ctx, n_in, n_out, name):
    vals = r.array("f32", 8, "colour appearance parameters")
    node = new(name, InputChannels=n_in, OutputChannels=n_out)
    p = sub(node, "ColorAppearanceParams")
    sub(sub(p, "WhitePoint"), "XYZNumber", X=fmt_float(vals[0]), Y=fmt_float(vals[1]),
        Z=fmt_float(vals[2]))
    for name_, v in zip(_CAM_FIELDS, vals[3:]):
        sub(p, name_, fmt_float(v))
    return node


register_element(Codec("JtoX", "JabToXYZElement",
                       lambda r, c, i, o: _read_cam(r, c, i, o, "JabToXYZElement"), _write_cam))
register_element(Codec("XtoJ", "XYZToJabElement",
                       lambda r, c, i, o: _read_cam(r, c, i, o, "XYZToJabElement"), _write_cam))

# -- emission matrices -----------------------------------------------------------------------


def _write_emission(w, node, ctx, start):
    n_in, n_out = element_channels(node, ctx)
    wl = node.find("Wavelengths")
    rng = (0, 0, 0)
    if wl is not None:
        rng = _range_f16(wl)
        if not rng[2]:
            ctx.fail("Wavelengths without steps")
    steps = rng[2]
    vectors = n_in if node.tag == "EmissionMatrixElement" else n_out
    write_element_head(w, n_in, n_out)
    for v in rng:
        w.u16(v)
    w.u16(0)
    for name, count in (("WhiteData", steps), ("MatrixData", vectors * steps),
                        ("OffsetData", steps)):
        el = node.find(name)
        if el is None and name != "OffsetData":
            ctx.fail(f"<{node.tag}> without {name}")
        w.array("f32", float_values(el, ctx, count, name) if el is not None
                else np.zeros(count, dtype=np.float32))


def _read_emission(r, ctx, n_in, n_out, name):
    rng = (r.u16(), r.u16(), r.u16())
    r.u16()
    steps = rng[2]
    vectors = n_in if name == "EmissionMatrixElement" else n_out
    node = new(name, InputChannels=n_in, OutputChannels=n_out)
    _range_xml(node, rng)
    sub(node, "WhiteData", fmt_floats(r.array("f32", steps, "white data")))
    sub(node, "MatrixData", fmt_floats(r.array("f32", vectors * steps, "matrix data")))
    sub(node, "OffsetData", fmt_floats(r.array("f32", steps, "offset data")))
    return node


register_element(Codec("emtx", "EmissionMatrixElement",
                       lambda r, c, i, o: _read_emission(r, c, i, o, "EmissionMatrixElement"),
                       _write_emission))
register_element(Codec("iemx", "InvEmissionMatrixElement",
                       lambda r, c, i, o: _read_emission(r, c, i, o, "InvEmissionMatrixElement"),
                       _write_emission))
