"""``TintArrayElement``: one input (a tint in [0, 1]) interpolated along a list of vectors.

The array is a number-array tag (``float16NumberType``, ``float32NumberType``,
``float64NumberType``, the ``...ArrayType`` spellings, ``UInt8NumberType`` /
``UInt16NumberType``) holding ``k`` vectors of OutputChannels values. As in the reference
(``CIccTagFloatNum::Interpolate``) the tint is clipped to [0, 1], positions are float32,
and NaN gives NaN.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.float16 import round_f16
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import node_numbers, read_data_file, resolve_inside, where_of

F32 = np.float32
_TYPES = {
    "float16": (np.float16, None), "float32": (np.float32, None), "float64": (np.float64, None),
    "uint8": (np.uint8, 255.0), "uint16": (np.uint16, 65535.0),
}


def _array_type(tag: str):
    low = tag.lower()
    for key in _TYPES:
        if low.startswith(key):
            return key
    return None


class TintArrayElement(Element):
    """A tint array: one input (a tint in [0, 1], clipped) interpolated along vectors.

    Parameters
    ----------
    values : numpy.ndarray
        The vectors, flattened (at least 2 of ``n_out``), float32 or float64.
    n_out : int
        The output channels (the length of one vector).
    double : bool
        Interpolate in float64 (a float64 array), else in float32 as the reference.
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "TintArrayElement"

    def __init__(self, values: np.ndarray, n_out: int, double: bool, name=None, where=""):
        super().__init__(1, n_out, name, where)
        self.vectors = values.reshape(-1, n_out)
        self.double = double

    def apply_cf(self, X, env=None, tracer=None):
        v = X[0]
        nvec = self.vectors.shape[0]
        with np.errstate(invalid="ignore"):
            pos = np.where(v < 0, F32(0.0), np.where(v > 1, F32(1.0), v)).astype(F32)
            fpos = (F32(nvec - 1) * pos).astype(F32)
            i = np.where(np.isnan(fpos), 0, np.floor(np.where(np.isnan(fpos), 0, fpos))).astype(np.int64)
            x = (fpos - i.astype(F32)).astype(F32)
            top = i >= nvec - 1
            i = np.where(top, nvec - 2, i)
            x = np.where(top, F32(1.0), x).astype(F32)
            invx = np.where(top, F32(0.0), (F32(1.0) - x)).astype(F32)
            lo = self.vectors[i].T
            hi = self.vectors[i + 1].T
            if self.double:
                out = lo * invx.astype(np.float64) + hi * x.astype(np.float64)
            else:
                out = lo * invx + hi * x
        return out.astype(F32)


def parse_tint(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> TintArrayElement:
    """Parse a ``TintArrayElement`` (values inline or in a file beside the profile).

    Parameters
    ----------
    node : lxml.etree._Element
        The element; its array child's type (``float16``..``uint16``) sets the storage
        (integers are scaled to [0, 1], float16 rounded as icFtoF16).
    base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`.

    Returns
    -------
    TintArrayElement
        The element.

    Raises
    ------
    AppearError
        Not one input, no values or an unknown type, more than the cap, fewer than two
        vectors or a count not a multiple of the outputs.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in != 1:
        raise AppearError("TintArrayElement must have one input channel", where=w)
    arr = next((c for c in node if isinstance(c.tag, str)), None)
    if arr is None:
        raise AppearError("TintArrayElement without tint values", where=w)
    key = _array_type(arr.tag)
    if key is None:
        raise AppearError(f"invalid data type <{arr.tag}> for a tint array", where=where_of(arr))
    data = arr.find("Data")
    if data is None:
        data = arr.find("Array")
    fname = data.get("Filename") or data.get("File") if data is not None else None
    if fname:
        dw = where_of(data)
        fmt = data.get("Format", "text")
        values = read_data_file(resolve_inside(base_dir, fname, dw), fmt,
                                "float32" if key != "float16" or fmt == "text" else "float16", dw,
                                data.get("Endian", "big"), limit=limits.max_samples,
                                what="the cap on tint values").astype(np.float64)
    else:
        values = node_numbers(data if data is not None else arr, where_of(arr), np.float64,
                              limit=limits.max_samples, what="the cap on tint values")
    if values.size > limits.max_samples:
        raise AppearError(f"more than {limits.max_samples} tint values", where=w)
    dtype, scale = _TYPES[key]
    if scale is not None:
        values = np.clip(np.round(values), 0, scale) / scale
    values = round_f16(values) if key == "float16" else values.astype(dtype)   # icFtoF16
    if values.size % n_out or values.size // n_out < 2:
        raise AppearError(f"tint array of {values.size} values is not at least 2 vectors of "
                          f"{n_out}", where=w)
    double = key == "float64"
    return TintArrayElement(values.astype(np.float64 if double else F32), n_out, double,
                            node.get("Name"), w)
