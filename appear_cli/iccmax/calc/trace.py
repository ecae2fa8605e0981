"""Trace mode: the stack after every operation, in the reference's ``-debugcalc`` format.

For each pixel and each calculator element applied (sub-calculators nest their own
blocks)::

    ; Begin Calc Apply
    ;       in[0,3]     0 0 0.25
    ;          data     0 0 0.25 2.19921875
    ; Start:     if     0 0 0 1
    ; End:       if     0 0 0
    ;
    ; End Calculator Apply
    ;

An operation line is ``;``, the operation right-aligned in 14 columns (``Start:`` /
``End:`` prefixes for ``if`` and ``sel``), four spaces, then each stack value as `` %.9g``
(float32 printed through double, so it round-trips).
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.mpe.base import env_table


def fmt_value(v) -> str:
    """One value as the reference's ``-debugcalc`` prints it (``%.9g``; nan, -nan, inf, -inf).

    Parameters
    ----------
    v : float
        The value.

    Returns
    -------
    str
        Its text.
    """
    x = float(v)
    if x != x:
        return "-nan" if np.signbit(x) else "nan"
    if x == float("inf"):
        return "inf"
    if x == float("-inf"):
        return "-inf"
    return f"{x:.9g}"


class Tracer:
    """Collects trace lines (``lines``), or writes them to ``stream`` as they come.

    Parameters
    ----------
    stream : text stream or None
        Where the lines go as they come; None: kept in ``lines``.
    """

    def __init__(self, stream=None):
        self.lines: list[str] = []
        self.stream = stream

    def _emit(self, line: str) -> None:
        if self.stream is not None:
            self.stream.write(line + "\n")
        else:
            self.lines.append(line)

    def begin(self) -> None:
        """Open a calculator element's block (``; Begin Calc Apply``)."""
        self._emit("; Begin Calc Apply")

    def end(self) -> None:
        """Close the block (``; End Calculator Apply`` and a blank comment line)."""
        self._emit("; End Calculator Apply")
        self._emit("; ")

    def blank(self) -> None:
        """A blank comment line (``; ``)."""
        self._emit("; ")

    def op(self, prefix: str, desc: str, stack) -> None:
        """One operation's line: its description right-aligned, then the stack after it.

        Parameters
        ----------
        prefix : str
            The nesting prefix of sub-blocks ('' at the top level).
        desc : str
            The operation as the reference describes it (``add``, ``in(0,3)``, ...).
        stack : iterable of float
            The stack's values after the operation, bottom first.
        """
        label = f"; {prefix}" if prefix else ";"
        field = desc.rjust(15 - len(label))
        values = "".join(" " + fmt_value(v) for v in stack)
        self._emit(f"{label}{field}    {values}")


def trace(element, x, env=None, stream=None, pixels=None) -> list[str]:
    """Run ``element`` pixel by pixel on ``x`` and return (or write) the trace.

    Parameters
    ----------
    element : CalculatorElement
        The calculator element.
    x : array_like
        (..., n_in) input values.
    env : dict or None
        Environment variables (name -> value) the element's ``env`` operations read.
    stream : text stream or None
        The lines are written as they come (and the returned list is empty), so a long
        trace needs no memory.
    pixels : array_like of int or None
        The pixels to trace (indices into the flattened pixels of ``x``); None: all.

    Returns
    -------
    list of str
        The trace lines (empty with ``stream``).
    """
    tracer = Tracer(stream)
    table = env_table(env)
    x = np.asarray(x, dtype=np.float32).reshape(-1, element.n_in)
    if pixels is not None:
        x = x[np.asarray(pixels, dtype=np.int64)]
    for row in x:
        element.apply_cf(np.ascontiguousarray(row[:, None]), table, tracer)
    return tracer.lines
