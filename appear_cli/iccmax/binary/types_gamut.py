"""``gamutBoundaryDescType`` ('gbd ', ICC.2 10.11) and ``sparseMatrixArrayType`` ('smat', 10.27).

A gamut boundary: vertices (PCS and optional device values) and triangles of vertex indices.

XML: ``<Vertices><PCSValues channels=n>...</PCSValues>[<DeviceValues channels=m>]``,
``<Triangles><T>i j k</T>...``; as the reference reads it, the vertex count is the PCS
value count divided by the channels (at least 4) and the device values must give as many.
Binary: channels (2 x u16), vertex and triangle counts, the triangles, the PCS values, then
the device values (float32).
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.binary.caps import MAX_VALUES
from appear_cli.iccmax.binary.numbers import atoi, fmt_floats, parse_numbers
from appear_cli.iccmax.binary.registry import Codec, register_tag_type
from appear_cli.iccmax.binary.xmlutil import elements, new, sub


def _write_gbd(w, node, ctx, start):
    """Encode a ``gamutBoundaryDescType``: counts, triangles, PCS values, device values.

    Parameters
    ----------
    w : ByteWriter
        The tag's writer, positioned after its type signature and reserved field.
    node : lxml.etree._Element
        The element (``<Vertices>``, ``<Triangles>``, as the module describes).
    ctx : Context
        Names the tag in the errors below.
    start : int
        The tag's first byte; the boundary's arrays follow its counts, so no offset is written.

    Raises
    ------
    AppearError
        Missing parts or channel counts, fewer than 4 vertices, device values for another
        number of vertices, or a triangle without 3 indices.
    """
    verts = node.find("Vertices")
    if verts is None:
        ctx.fail("gamutBoundaryDescType without Vertices")
    pcs = verts.find("PCSValues")
    if pcs is None:
        ctx.fail("gamutBoundaryDescType without PCSValues")
    n_pcs = atoi(pcs.get("channels") or "0")
    if not n_pcs:
        ctx.fail("PCSValues without channels")
    pv = parse_numbers(pcs.text, MAX_VALUES).astype(np.float32)
    n_vert = pv.size // n_pcs
    if n_vert < 4:
        ctx.fail("a gamut boundary needs at least 4 vertices")
    dev = verts.find("DeviceValues")
    n_dev, dv = 0, np.zeros(0, dtype=np.float32)
    if dev is not None:
        n_dev = atoi(dev.get("channels") or "0")
        if not n_dev:
            ctx.fail("DeviceValues without channels")
        dv = parse_numbers(dev.text, MAX_VALUES).astype(np.float32)
        if dv.size // n_dev != n_vert:
            ctx.fail(f"DeviceValues give {dv.size // n_dev} vertices, PCSValues {n_vert}")
    tri = node.find("Triangles")
    if tri is None:
        ctx.fail("gamutBoundaryDescType without Triangles")
    triangles = []
    for t in elements(tri):
        if t.tag != "T":
            continue
        ids = parse_numbers(t.text)
        if ids.size != 3:
            ctx.fail("a triangle <T> needs 3 vertex numbers")
        triangles.append([int(v) & 0xFFFFFFFF for v in ids])
    w.u16(n_pcs)
    w.u16(n_dev)
    w.u32(n_vert)
    w.u32(len(triangles))
    w.array("u32", np.array(triangles, dtype=np.uint32).ravel())
    w.array("f32", pv[:n_vert * n_pcs])
    if n_dev:
        w.array("f32", dv[:n_vert * n_dev])


def _read_gbd(r, ctx):
    """Decode a ``gamutBoundaryDescType`` body, the counts checked against the bytes left.

    Parameters
    ----------
    r : ByteReader
        At the PCS and device channel counts (uInt16), the vertex and triangle counts (uInt32),
        then the triangles, PCS values and device values; errors go through it.
    ctx : Context
        Not used: a boundary nests no other tag.

    Returns
    -------
    lxml.etree._Element
        ``<gamutBoundaryDescType>`` with ``<Vertices>`` (``<PCSValues>``, ``<DeviceValues>``
        when the device channels are not 0) and ``<Triangles>``.

    Raises
    ------
    AppearError
        No PCS channels, or counts the tag's bytes cannot hold.
    """
    node = new("gamutBoundaryDescType")
    n_pcs, n_dev = r.u16("PCS channels"), r.u16("device channels")
    n_vert, n_tri = r.u32("vertex count"), r.u32("triangle count")
    if not n_pcs:
        r.fail("gamut boundary without PCS channels")
    r.check_count(n_tri, 12, "triangles")
    tris = r.array("u32", 3 * n_tri, "triangles")
    r.check_count(n_vert, 4 * (n_pcs + n_dev), "vertices")
    pv = r.array("f32", n_vert * n_pcs, "PCS values")
    verts = sub(node, "Vertices")
    sub(verts, "PCSValues", fmt_floats(pv), channels=n_pcs)
    if n_dev:
        sub(verts, "DeviceValues", fmt_floats(r.array("f32", n_vert * n_dev, "device values")),
            channels=n_dev)
    t = sub(node, "Triangles")
    for i in range(n_tri):
        sub(t, "T", " ".join(str(int(v)) for v in tris[3 * i:3 * i + 3]))
    return node


register_tag_type(Codec("gbd ", "gamutBoundaryDescType", _read_gbd, _write_gbd))


# -- sparseMatrixArrayType ('smat', ICC.2 10.27) ---------------------------------------------

_SPARSE_STORAGE = {1: "u8", 2: "u16", 3: "f16", 4: "f32"}


def _sparse_matrices(node, ctx, channels: int) -> list:
    """The matrices of a ``<SparseMatrixArray>`` as ``CIccTagXmlSparseMatrixArray`` fills them.

    ``<FullMatrix>`` keeps the entries whose magnitude exceeds 1e-8; ``<SparseMatrix>`` lists
    ``<SparseRow>`` elements of ``<ColIndices>`` and ``<ColData>``.

    Parameters
    ----------
    node : lxml.etree._Element
        The ``<SparseMatrixArray>`` element.
    ctx : Context
        The conversion context.
    channels : int
        The output channels of each matrix: its storage (``channels`` x 4 bytes) caps the
        entries it may hold.

    Returns
    -------
    list of tuple
        ``(rows, cols, row_starts, columns, values)`` a matrix: ``row_starts`` the rows + 1
        positions into ``columns`` and ``values`` (float32).

    Raises
    ------
    AppearError
        A matrix without rows or cols, a FullMatrix of the wrong size, a row whose indices
        and data differ in length, or more entries than the channels hold.
    """
    out = []
    for m in elements(node):
        if m.tag not in ("SparseMatrix", "FullMatrix"):
            continue
        if m.get("rows") is None or m.get("cols") is None:
            ctx.fail(f"<{m.tag}> needs rows and cols")
        rows, cols = atoi(m.get("rows")) & 0xFFFF, atoi(m.get("cols")) & 0xFFFF
        max_entries = (channels * 4 - 4 - 4 * (rows + 1) - 3) // 6
        starts, columns, values = [], [], []
        if m.tag == "FullMatrix":
            data = parse_numbers(m.text, MAX_VALUES).astype(np.float32)
            if data.size != rows * cols:
                ctx.fail(f"FullMatrix holds {data.size} values, {rows * cols} expected")
            for r in range(rows):
                starts.append(len(columns))
                for c in range(cols):
                    v = data[r * cols + c]
                    if v > 1e-8 or v < -1e-8:
                        columns.append(c)
                        values.append(v)
        else:
            rows_seen = 0
            for row in elements(m):
                if row.tag != "SparseRow":
                    continue
                idx, dat = row.find("ColIndices"), row.find("ColData")
                starts.append(len(columns))
                if idx is not None and dat is not None:
                    ci = parse_numbers(idx.text)
                    cd = parse_numbers(dat.text).astype(np.float32)
                    if ci.size != cd.size:
                        ctx.fail("SparseRow ColIndices and ColData differ in length")
                    columns += [int(v) & 0xFFFF for v in ci]
                    values += list(cd)
                rows_seen += 1
            starts += [len(columns)] * max(rows - rows_seen, 0)
            starts = starts[:rows]
        if len(columns) > max_entries:
            ctx.fail(f"sparse matrix of {len(columns)} entries exceeds the {max_entries} that "
                     f"{channels} channels hold")
        starts.append(len(columns))
        out.append((rows, cols, starts, columns, np.array(values, dtype=np.float32)))
    return out


def _write_smat(w, node, ctx, start):
    """Encode a ``sparseMatrixArrayType`` (ICC.2 10.27): channels, type, count, the matrices.

    Parameters
    ----------
    w : ByteWriter
        As :func:`_write_gbd`; each matrix's index arrays and values are padded to 4 bytes.
    node : lxml.etree._Element
        The element (``<SparseMatrixArray outputChannels= matrixType=>``).
    ctx : Context
        Names the tag in errors, and is passed to the storage of the values
        (:func:`~.mpe.write_stored`).
    start : int
        Unused: the matrices follow one another without offsets.

    Raises
    ------
    AppearError
        A missing attribute, an unsupported matrix type, or bad matrices (:func:`_sparse_matrices`).
    """
    from appear_cli.iccmax.binary.mpe import write_stored

    arr = node.find("SparseMatrixArray")
    if arr is None or arr.get("outputChannels") is None or arr.get("matrixType") is None:
        ctx.fail("sparseMatrixArrayType needs <SparseMatrixArray outputChannels= matrixType=>")
    channels = atoi(arr.get("outputChannels")) & 0xFFFF
    mtype = atoi(arr.get("matrixType"))
    if mtype not in _SPARSE_STORAGE:
        ctx.fail(f"sparse matrix type {mtype} is not supported")
    mats = _sparse_matrices(arr, ctx, channels)
    w.u16(channels)
    w.u16(mtype)
    w.u32(len(mats))
    storage = {1: 3, 2: 2, 3: 1, 4: 0}[mtype]
    for rows, cols, starts, columns, values in mats:
        w.u16(rows)
        w.u16(cols)
        w.array("u16", np.array(starts, dtype=np.uint16))
        w.array("u16", np.array(columns, dtype=np.uint16))
        w.align4()
        write_stored(w, values, storage, ctx)
        w.align4()


def _read_smat(r, ctx):
    """Decode a ``sparseMatrixArrayType`` body into ``<SparseMatrix>`` rows.

    Parameters
    ----------
    r : ByteReader
        At the channels per matrix and the matrix type (uInt16), the matrix count (uInt32),
        then each matrix: rows, columns, row starts, column indices, values.
    ctx : Context
        Unused; the values' storage type (:data:`_SPARSE_STORAGE`) comes from the body.

    Returns
    -------
    lxml.etree._Element
        ``<sparseMatrixArrayType>`` with one ``<SparseMatrix rows= cols=>`` a matrix and one
        ``<SparseRow>`` of ``<ColIndices>`` and ``<ColData>`` a row.

    Raises
    ------
    AppearError
        An unsupported matrix type, row starts not increasing from 0, or counts the bytes
        cannot hold.
    """
    from appear_cli.iccmax.binary.mpe import read_stored

    channels, mtype = r.u16("channels per matrix"), r.u16("matrix type")
    count = r.u32("matrix count")
    if mtype not in _SPARSE_STORAGE:
        r.fail(f"sparse matrix type {mtype} is not supported")
    r.check_count(count, 8, "sparse matrices")
    node = new("sparseMatrixArrayType")
    arr = sub(node, "SparseMatrixArray", outputChannels=channels, matrixType=mtype)
    storage = {1: 3, 2: 2, 3: 1, 4: 0}[mtype]
    for _ in range(count):
        rows, cols = r.u16("rows"), r.u16("columns")
        starts = r.array("u16", rows + 1, "row starts")
        n = int(starts[-1]) if rows + 1 else 0
        if np.any(np.diff(starts.astype(np.int64)) < 0) or (rows and starts[0] != 0):
            r.fail("sparse matrix row starts are not increasing from 0")
        columns = r.array("u16", n, "column indices")
        r.skip(min(-r.offset % 4, r.remaining))
        values = read_stored(r, n, storage, "sparse matrix values")
        r.skip(min(-r.offset % 4, r.remaining))
        m = sub(arr, "SparseMatrix", rows=rows, cols=cols)
        for i in range(rows):
            a, b = int(starts[i]), int(starts[i + 1])
            row = sub(m, "SparseRow")
            sub(row, "ColIndices", " ".join(str(int(c)) for c in columns[a:b]))
            sub(row, "ColData", fmt_floats(values[a:b]))
    return node


register_tag_type(Codec("smat", "sparseMatrixArrayType", _read_smat, _write_smat))
