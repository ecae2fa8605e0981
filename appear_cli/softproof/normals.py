"""Height maps to surface normals, normal-map encodings and per-pixel slope angles.

The 2.5D framework of the seed (section 3.1.4, Article VIII; Fig. 3.1) needs, for every
pixel of a relief, the surface normal (carried in the appearance image) and the slope
angle (which drives the slope adjustment of the colour).

Conventions (GUIDE.md, "Appearance image format"):

* Image axes: ``x`` runs along the columns to the right, ``y`` runs **up** the image
  (towards row 0), ``z`` out of the print towards the viewer. This is the OpenGL
  normal-map convention (green = +y = up); DirectX normal maps have ``y`` pointing down.
* From a height map ``h`` (stored values, one per pixel) the normal is
  ``n = normalise(-s dh/dx, -s dh/dy, 1)`` with ``s = height_unit / pixel_pitch``, the
  derivatives in stored units per pixel: central differences inside, one-sided
  differences on the first and last row and column.
* The slope angle of a pixel is ``acos(n_z)`` in degrees (0 = flat).

Large maps are streamed in row blocks: :func:`normals_from_blocks` keeps one row of halo
above and below each block so that the result is identical to the whole-array result.
"""

from __future__ import annotations

from typing import Iterable, Iterator

import numpy as np

from appear_cli.errors import AppearError

#: Normal-map conventions: the sign of the y (green) component relative to OpenGL.
CONVENTIONS = {"opengl": 1.0, "directx": -1.0}


def convention_sign(convention: str) -> float:
    """The sign of a normal map's y (green) component relative to OpenGL's.

    Parameters
    ----------
    convention : str
        ``"opengl"`` or ``"directx"`` (any case, blanks ignored).

    Returns
    -------
    float
        1.0 or -1.0.

    Raises
    ------
    AppearError
        Another convention.
    """
    key = str(convention).strip().lower()
    if key not in CONVENTIONS:
        raise AppearError(f"unknown normal-map convention {convention!r}; use opengl or directx")
    return CONVENTIONS[key]


def check_finite(height: np.ndarray, y0: int = 0, where: str | None = None) -> None:
    """Raise :class:`AppearError` naming the first non-finite pixel (row, column) of a height block.

    Parameters
    ----------
    height : ndarray, shape (h, W)
        The block's heights.
    y0 : int, optional
        Its first row in the whole map (for the message).
    where : str or None, optional
        The file, for the message.

    Raises
    ------
    AppearError
        A NaN or infinite height.
    """
    bad = ~np.isfinite(height)
    if bad.any():
        r, c = np.argwhere(bad)[0][:2]
        raise AppearError(f"height map has a non-finite value ({height[r, c]}) at row {y0 + r}, "
                          f"column {c}; fill the holes before making normals", where=where)


def _diff_axis(a: np.ndarray, axis: int) -> np.ndarray:
    """Derivative along ``axis`` per pixel: central inside, one-sided at both ends (0 if length 1)."""
    n = a.shape[axis]
    if n < 2:
        return np.zeros_like(a)
    return np.gradient(a, axis=axis, edge_order=1)


def _normals_from_extended(ext: np.ndarray, first: int, count: int, scale: float,
                           dtype=np.float32) -> np.ndarray:
    """Normals of rows ``first:first+count`` of ``ext`` (float64 heights, halo rows included)."""
    d_row = _diff_axis(ext, 0)[first:first + count]
    d_col = _diff_axis(ext[first:first + count], 1)
    gx = -scale * d_col          # -s dh/dx, x to the right
    gy = scale * d_row           # -s dh/dy with y up = +s dh/drow
    inv = 1.0 / np.sqrt(gx * gx + gy * gy + 1.0)
    out = np.empty((count, ext.shape[1], 3), dtype=dtype)
    out[..., 0] = gx * inv
    out[..., 1] = gy * inv
    out[..., 2] = inv
    return out


def _as_2d(block: np.ndarray) -> np.ndarray:
    b = np.asarray(block)
    if b.ndim == 3:
        if b.shape[2] != 1:
            raise AppearError(f"a height map has one channel; this image has {b.shape[2]}")
        b = b[..., 0]
    if b.ndim != 2:
        raise AppearError("a height map must be a 2-D image")
    return b.astype(np.float64)


def height_to_normals(height, scale: float, where: str | None = None, dtype=np.float32) -> np.ndarray:
    """Unit normals ``(H, W, 3)`` (OpenGL) of a whole height map ``(H, W)``.

    Parameters
    ----------
    height : array_like, shape (H, W)
        Stored heights.
    scale : float
        ``s = height_unit / pixel_pitch`` (GUIDE.md; :func:`height_scale`), > 0.
    where : str or None, optional
        The file, for messages.
    dtype : dtype, optional
        Of the result.

    Returns
    -------
    ndarray, shape (H, W, 3)

    Raises
    ------
    AppearError
        A non-finite height or a scale that is not positive.
    """
    h = _as_2d(height)
    check_finite(h, 0, where)
    return _normals_from_extended(h, 0, h.shape[0], _check_scale(scale), dtype)


def _check_scale(scale: float) -> float:
    s = float(scale)
    if not np.isfinite(s) or s <= 0:
        raise AppearError(f"height scale (height unit / pixel pitch) must be positive, got {scale}")
    return s


def normals_from_blocks(blocks: Iterable[tuple[int, np.ndarray]], scale: float,
                        where: str | None = None, dtype=np.float32) -> Iterator[tuple[int, np.ndarray]]:
    """Stream normals from successive height row blocks ``(y0, block)``, top to bottom.

    Each output block ``(y0, normals (h, W, 3))`` equals the same rows of
    :func:`height_to_normals` on the whole map: one row of the neighbouring blocks is
    kept as halo, so only two blocks are ever held.

    Parameters
    ----------
    blocks : iterable of tuple
        ``(y0, heights (h, W))`` in order.
    scale, where, dtype
        As :func:`height_to_normals`.

    Yields
    ------
    tuple
        ``(y0, normals (h, W, 3))``.

    Raises
    ------
    AppearError
        As :func:`height_to_normals`, or blocks of different widths.
    """
    s = _check_scale(scale)
    above = None      # last row of the block before the pending one
    pending = None    # (y0, block) waiting for its lower neighbour
    for y0, block in blocks:
        b = _as_2d(block)
        check_finite(b, y0, where)
        if pending is not None:
            py0, pb = pending
            if b.shape[1] != pb.shape[1]:
                raise AppearError("height blocks differ in width", where=where)
            yield py0, _emit(above, pb, b[:1], s, dtype)
            above = pb[-1:]
        pending = (y0, b)
    if pending is not None:
        py0, pb = pending
        yield py0, _emit(above, pb, None, s, dtype)


def _emit(above, block, below, scale, dtype):
    parts = [p for p in (above, block, below) if p is not None]
    ext = np.concatenate(parts, axis=0) if len(parts) > 1 else block
    first = 0 if above is None else 1
    return _normals_from_extended(ext, first, block.shape[0], scale, dtype)


def slope_angle(normals) -> np.ndarray:
    """Slope angle in degrees of unit normals ``(..., 3)``: ``acos(n_z)``.

    Parameters
    ----------
    normals : array_like, shape (..., 3)
        Unit normals.

    Returns
    -------
    ndarray, shape (...)
        Degrees, 0 = flat.
    """
    n = np.asarray(normals, dtype=np.float64)
    return np.degrees(np.arccos(np.clip(n[..., 2], -1.0, 1.0)))


def normalise(v, where: str | None = None) -> np.ndarray:
    """Unit vectors along ``v (..., 3)``; zero-length vectors are an error.

    Parameters
    ----------
    v : array_like, shape (..., 3)
        Vectors.
    where : str or None, optional
        The file, for the message.

    Returns
    -------
    ndarray, shape (..., 3)

    Raises
    ------
    AppearError
        A zero-length or non-finite vector.
    """
    v = np.asarray(v, dtype=np.float64)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if (norm <= 1e-12).any() or not np.isfinite(norm).all():
        raise AppearError("normal map has zero-length or non-finite normals", where=where)
    return v / norm


#: The earlier, American spelling of :func:`normalise` (issue #17 item 7), kept for callers.
normalize = normalise


def decode_normal_map(block, convention: str = "opengl", where: str | None = None) -> np.ndarray:
    """Unit normals (OpenGL) from a normal-map block ``(h, w, 3+)``.

    Integer images (8 or 16 bit) encode a component ``c`` as ``(c + 1) / 2`` of full
    scale; float images hold the components themselves. A DirectX map has its y
    (green) component flipped. The result is renormalised (quantisation).

    Parameters
    ----------
    block : array_like, shape (h, w, 3+)
        Stored values (integer or float); channels after the third are ignored.
    convention : {"opengl", "directx"}, optional
        The map's y axis.
    where : str or None, optional
        The file and rows, for messages.

    Returns
    -------
    ndarray, shape (h, w, 3)
        float64 unit normals, OpenGL axes.

    Raises
    ------
    AppearError
        Fewer than three channels, zero-length normals or normals with n_z < 0.
    """
    b = np.asarray(block)
    if b.ndim != 3 or b.shape[2] < 3:
        raise AppearError("a normal map needs three channels (x, y, z)", where=where)
    b = b[..., :3]
    if np.issubdtype(b.dtype, np.integer):
        v = b.astype(np.float64) / float(np.iinfo(b.dtype).max) * 2.0 - 1.0
    else:
        v = b.astype(np.float64)
    v[..., 1] *= convention_sign(convention)
    n = normalise(v, where)
    if (n[..., 2] < 0).any():
        raise AppearError("normal map has normals pointing into the surface (n_z < 0)", where=where)
    return n


def encode_normal_map(normals, dtype=np.uint8, convention: str = "opengl") -> np.ndarray:
    """Encode unit normals ``(..., 3)`` (OpenGL) as a normal-map image of ``dtype``.

    Integer dtypes: ``round((c + 1) / 2 * max)``; float dtypes: the components.

    Parameters
    ----------
    normals : array_like, shape (..., 3)
        Unit normals, OpenGL axes.
    dtype : dtype, optional
        Of the image (uint8, uint16 or a float type).
    convention : {"opengl", "directx"}, optional
        The y axis written.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    n = np.array(normals, dtype=np.float64)
    n[..., 1] *= convention_sign(convention)
    dt = np.dtype(dtype)
    if np.issubdtype(dt, np.integer):
        top = float(np.iinfo(dt).max)
        return np.clip(np.rint((n + 1.0) * 0.5 * top), 0, top).astype(dt)
    return n.astype(dt)


#: Length units accepted by :func:`parse_length`, in millimetres.
LENGTH_UNITS_MM = {"nm": 1e-6, "um": 1e-3, "µm": 1e-3, "mm": 1.0, "cm": 10.0, "m": 1000.0,
                   "in": 25.4, "mil": 0.0254, "pt": 25.4 / 72.0}


def parse_length(text, what: str = "length") -> float:
    """A length in millimetres from ``"0.1mm"``, ``"100um"``, ``"1 cm"``, ``"0.5in"`` or ``"600dpi"``.

    ``dpi`` (also ``ppi``) gives the pitch of that resolution, 25.4 / dpi mm. A bare number
    is refused: the unit must be said.

    Parameters
    ----------
    text : str
        The length with its unit (:data:`LENGTH_UNITS_MM`, or ``dpi`` / ``ppi``).
    what : str, optional
        What the length is, for the message.

    Returns
    -------
    float
        Millimetres.

    Raises
    ------
    AppearError
        No unit, an unknown unit, or a length that is not positive.
    """
    import re

    s = str(text).strip().lower().replace(" ", "")
    m = re.fullmatch(r"([0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?)([a-zµ]+)", s)
    if not m:
        raise AppearError(f"{what} {text!r}: expected a number with a unit, e.g. 0.1mm, 100um, 600dpi")
    value, unit = float(m.group(1)), m.group(2)
    if unit in ("dpi", "ppi"):
        if value <= 0:
            raise AppearError(f"{what} {text!r}: resolution must be positive")
        return 25.4 / value
    if unit not in LENGTH_UNITS_MM:
        raise AppearError(f"{what} {text!r}: unknown unit {unit!r}; use one of "
                          f"{', '.join(sorted(LENGTH_UNITS_MM))} or dpi")
    mm = value * LENGTH_UNITS_MM[unit]
    if not (mm > 0 and np.isfinite(mm)):
        raise AppearError(f"{what} {text!r} must be positive")
    return mm


def height_scale(pitch, height_unit) -> float:
    """``s = height_unit / pixel_pitch`` (GUIDE.md) from two lengths (text with units or mm).

    Parameters
    ----------
    pitch : str or float
        The pixel pitch (:func:`parse_length`), or millimetres.
    height_unit : str or float
        The height of one stored unit, likewise.

    Returns
    -------
    float

    Raises
    ------
    AppearError
        An unreadable length or a scale that is not positive.
    """
    p = parse_length(pitch, "pixel pitch") if isinstance(pitch, str) else float(pitch)
    u = parse_length(height_unit, "height unit") if isinstance(height_unit, str) else float(height_unit)
    return _check_scale(u / p)
