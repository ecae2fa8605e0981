"""``MatrixElement``: y = M x + c (M has OutputChannels rows of InputChannels values).

As in the reference, fewer listed values than the matrix size leave zeros, more are an
error; a missing ``MatrixData`` is an all-zero matrix; ``InvertMatrix="true"`` inverts a
square matrix. Arithmetic is float32.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import node_numbers, where_of

F32 = np.float32


class MatrixElement(Element):
    kind = "MatrixElement"

    def __init__(self, matrix: np.ndarray, offset: np.ndarray, name=None, where=""):
        super().__init__(matrix.shape[1], matrix.shape[0], name, where)
        self.matrix = matrix.astype(F32)
        self.offset = offset.astype(F32)
        self._has_offset = bool(np.any(self.offset != 0))

    def apply_cf(self, X, env=None, tracer=None):
        Y = self.matrix @ X
        if self._has_offset:
            Y += self.offset[:, None]
        return Y.astype(F32, copy=False)


def _fill(values: np.ndarray, size: int, what: str, where: str) -> np.ndarray:
    if values.size > size:
        raise AppearError(f"{what} has {values.size} values, at most {size} expected", where=where)
    out = np.zeros(size, dtype=F32)
    out[:values.size] = values
    return out


def parse_matrix(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> MatrixElement:
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in * n_out > limits.max_samples:
        raise AppearError(f"matrix larger than {limits.max_samples} values", where=w)
    data = node.find("MatrixData")
    if data is not None:
        m = _fill(node_numbers(data, where_of(data)), n_in * n_out, "MatrixData", where_of(data))
        m = m.reshape(n_out, n_in)
        if str(data.get("InvertMatrix", "false")).lower() == "true":
            if n_in != n_out:
                raise AppearError("InvertMatrix needs a square matrix", where=where_of(data))
            try:
                m = np.linalg.inv(m.astype(np.float64)).astype(F32)
            except np.linalg.LinAlgError:
                raise AppearError("matrix cannot be inverted", where=where_of(data)) from None
    else:
        m = np.zeros((n_out, n_in), dtype=F32)
    cdata = node.find("ConstantData")
    c = np.zeros(n_out, dtype=F32)
    if cdata is not None:
        c = _fill(node_numbers(cdata, where_of(cdata)), n_out, "ConstantData", where_of(cdata))
    return MatrixElement(m, c, node.get("Name"), w)
