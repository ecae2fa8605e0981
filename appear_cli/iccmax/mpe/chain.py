"""``ElementChain``: the elements of a ``multiProcessElementType`` tag applied in order."""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import Element

F32 = np.float32


class ElementChain(Element):
    """Elements applied one after the other; channel counts must agree.

    Parameters
    ----------
    elements : list of Element
        In order; empty for a tag without elements, which passes its channels through (the
        reference applies no element).
    n_in, n_out : int or None, optional
        The tag's declared channel counts (None: the first element's input, the last
        one's output).
    where : str, optional
        Named in errors.

    Raises
    ------
    AppearError
        Counts that do not agree between neighbouring elements or with the declared ones.
    """

    kind = "MultiProcessElements"

    def __init__(self, elements: list[Element], n_in: int | None = None,
                 n_out: int | None = None, where: str = ""):
        if not elements:
            # an empty tag passes its channels through (the reference applies no element)
            if n_in is None or n_in != (n_out if n_out is not None else n_in):
                raise AppearError("multiProcessElementType without elements and with different "
                                  "input and output channel counts", where=where or None)
            super().__init__(n_in, n_in, None, where)
            self.elements = []
            return
        n_in = elements[0].n_in if n_in is None else n_in
        n_out = elements[-1].n_out if n_out is None else n_out
        if elements[0].n_in != n_in:
            raise AppearError(f"first element {elements[0]!r} takes {elements[0].n_in} channels, "
                              f"the tag declares {n_in}", where=where or None)
        for a, b in zip(elements, elements[1:]):
            if a.n_out != b.n_in:
                raise AppearError(f"{a!r} gives {a.n_out} channels but {b!r} takes {b.n_in}",
                                  where=b.where or where or None)
        if elements[-1].n_out != n_out:
            raise AppearError(f"last element {elements[-1]!r} gives {elements[-1].n_out} channels, "
                              f"the tag declares {n_out}", where=where or None)
        super().__init__(n_in, n_out, None, where)
        self.elements = list(elements)

    def __iter__(self):
        return iter(self.elements)

    def __len__(self):
        return len(self.elements)

    def __getitem__(self, i):
        return self.elements[i]

    def set_interpolation(self, mode: str) -> None:
        for e in self.elements:
            e.set_interpolation(mode)

    def apply_cf(self, X, env=None, tracer=None):
        Y = X
        for e in self.elements:
            Y = e.apply_cf(Y, env, tracer)
        return Y
