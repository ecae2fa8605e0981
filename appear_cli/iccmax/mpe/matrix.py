"""``MatrixElement``: y = M x + c (M has OutputChannels rows of InputChannels values).

As in the reference, fewer listed values than the matrix size leave zeros, more are an
error; a missing ``MatrixData`` is an all-zero matrix; ``InvertMatrix="true"`` inverts a
3 x 3 matrix with :func:`invert3x3`, the reference's ``icMatrixInvert3x3`` in float32 (its
default ``IIccMatrixInverter`` inverts 3 x 3 matrices only; the binary encoder uses the same
function, so an XML and its binary hold the same matrix to the bit). Arithmetic is float32 in the reference's order (products summed left to
right; the constant first, or last for the 3x3 / 3x4 / 4x3 / 4x4 shapes) for up to eight
inputs; wider matrices use float32 BLAS (same precision, another summation order).
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import node_numbers, where_of

F32 = np.float32


def invert3x3(values) -> np.ndarray | None:
    """The inverse of a row-major 3 x 3 matrix as ``icMatrixInvert3x3`` computes it.

    Adjugate (cofactors) over the determinant, every product, difference and quotient
    rounded to float32 in the reference's order (``IccProfLib/IccUtil.cpp``). A float64
    inverse rounded to float32 differs from this in the last bit of some entries, which the
    Rec2100 HLG profiles' ``rev_B2A1`` cases show.

    Parameters
    ----------
    values : array_like
        The 9 entries, row-major (taken as float32).

    Returns
    -------
    numpy.ndarray or None
        The 9 float32 entries of the inverse, row-major; None when ``|det| < 1e-8`` (the
        reference's epsilon: it then refuses the matrix).
    """
    M = [F32(v) for v in np.asarray(values, dtype=F32).reshape(9)]
    with np.errstate(all="ignore"):
        m48, m75, m38 = M[4] * M[8], M[7] * M[5], M[3] * M[8]
        m65, m37, m64 = M[6] * M[5], M[3] * M[7], M[6] * M[4]
        det = M[0] * (m48 - m75) - M[1] * (m38 - m65) + M[2] * (m37 - m64)
        eps = F32(1e-8)
        if -eps < det < eps:                     # as the reference (a NaN passes)
            return None
        co = [m48 - m75, -(m38 - m65), m37 - m64,
              -(M[1] * M[8] - M[7] * M[2]), M[0] * M[8] - M[6] * M[2],
              -(M[0] * M[7] - M[6] * M[1]),
              M[1] * M[5] - M[4] * M[2], -(M[0] * M[5] - M[3] * M[2]),
              M[0] * M[4] - M[3] * M[1]]
        order = (0, 3, 6, 1, 4, 7, 2, 5, 8)      # the transposed cofactors
        return np.array([co[k] / det for k in order], dtype=F32)


class MatrixElement(Element):
    """A matrix element: y = M x + c, in the reference's float32 order.

    Parameters
    ----------
    matrix : numpy.ndarray
        M, shape (n_out, n_in).
    offset : numpy.ndarray
        c, shape (n_out,).
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "MatrixElement"

    def __init__(self, matrix: np.ndarray, offset: np.ndarray, name=None, where=""):
        super().__init__(matrix.shape[1], matrix.shape[0], name, where)
        self.matrix = matrix.astype(F32)
        self.offset = offset.astype(F32)
        self._has_offset = bool(np.any(self.offset != 0))

    #: Up to this many inputs the reference's float32 summation order is reproduced exactly;
    #: wider matrices go to float32 BLAS (same rounding size, another summation order).
    EXACT_INPUTS = 8

    def apply_into(self, X, out):
        """:meth:`apply_cf` writing into ``out`` when BLAS is used.

        Parameters
        ----------
        X : numpy.ndarray
            float32, shape (n_in, n).
        out : numpy.ndarray
            float32, shape (n_out, n): written when ``n_in`` exceeds :attr:`EXACT_INPUTS`.

        Returns
        -------
        numpy.ndarray
            The result: ``out``, or a new array on the exact path.
        """
        if self.n_in <= self.EXACT_INPUTS:
            return self.apply_cf(X)
        np.matmul(self.matrix, X, out=out)
        if self._has_offset:
            out += self.offset[:, None]
        return out

    def apply_cf(self, X, env=None, tracer=None):
        M = self.matrix
        if self.n_in > self.EXACT_INPUTS:
            Y = M @ X
            if self._has_offset:
                Y += self.offset[:, None]
            return Y
        small = (self.n_in, self.n_out) in ((3, 3), (3, 4), (4, 3), (4, 4))
        offset_first = self._has_offset and not small
        # one output channel at a time: its running sum and the product term are vectors of
        # one block row, which stay in cache (whole (n_out, n) temporaries did not); the same
        # float32 operations in the same order, so the same bits
        dtype = np.result_type(M, X)           # float32 in the engine; kept for other inputs
        n = X.shape[1]
        Y = np.empty((self.n_out, n), dtype=F32 if offset_first else dtype)
        term = np.empty(n, dtype=dtype)
        c = self.offset
        with np.errstate(all="ignore"):
            for j in range(self.n_out):
                y = Y[j]
                if offset_first:
                    y.fill(c[j])                                          # c, then += terms
                    start = 0
                else:
                    np.multiply(X[0], M[j, 0], out=y)
                    start = 1
                for i in range(start, self.n_in):
                    np.multiply(X[i], M[j, i], out=term)
                    y += term
                if self._has_offset and small:
                    y += c[j]                                             # terms, then + c
        return Y


def _fill(values: np.ndarray, size: int, what: str, where: str) -> np.ndarray:
    if values.size > size:
        raise AppearError(f"{what} has {values.size} values, at most {size} expected", where=where)
    out = np.zeros(size, dtype=F32)
    out[:values.size] = values
    return out


def parse_matrix(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> MatrixElement:
    """Parse a ``MatrixElement`` (``MatrixData``, optionally inverted, and ``ConstantData``).

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`.

    Returns
    -------
    MatrixElement
        Missing values are zero.

    Raises
    ------
    AppearError
        Too many values, ``InvertMatrix`` on a matrix that is not 3 x 3 or is singular.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in * n_out > limits.max_samples:
        raise AppearError(f"matrix larger than {limits.max_samples} values", where=w)
    data = node.find("MatrixData")
    if data is not None:
        m = _fill(node_numbers(data, where_of(data), limit=n_in * n_out,
                               what=f"a {n_out} x {n_in} MatrixData"),
                  n_in * n_out, "MatrixData", where_of(data))
        m = m.reshape(n_out, n_in)
        if str(data.get("InvertMatrix", "false")).lower() == "true":
            if (n_in, n_out) != (3, 3):
                raise AppearError("InvertMatrix is supported for 3 x 3 matrices only (as the "
                                  "reference)", where=where_of(data))
            inv = invert3x3(m)
            if inv is None:
                raise AppearError("matrix cannot be inverted", where=where_of(data))
            m = inv.reshape(3, 3)
    else:
        m = np.zeros((n_out, n_in), dtype=F32)
    cdata = node.find("ConstantData")
    c = np.zeros(n_out, dtype=F32)
    if cdata is not None:
        c = _fill(node_numbers(cdata, where_of(cdata), limit=n_out,
                               what=f"ConstantData of {n_out} outputs"),
                  n_out, "ConstantData", where_of(cdata))
    return MatrixElement(m, c, node.get("Name"), w)
