"""Trace chosen pixels through a transform chain in the reference's ``-debugcalc`` format.

The reference CMM (``iccApplyNamedCmm -debugcalc``) prints, for every pixel, the stack
after each operation of every calculator element the pixel passes through
(:mod:`appear_cli.iccmax.calc.trace` writes that format). A chain holds several profiles,
each with element chains (A2Bx, B2Ax, D2Bx, M2Bx, ..., and the c2sp / s2cp chains of the
PCS connection), so :class:`ChainTracer` names every top-level calculator block by a
comment line before it::

    ; pixel 1 (x 1, y 0): in 0 0 0.25
    ; argbCalc.xml A2B1 element 0 (CalculatorElement)
    ; Begin Calc Apply
    ;       in[0,3]     0 0 0.25
    ...
    ; End Calculator Apply
    ;
    ; pixel 1: out 0.00892528426 0.00356995757 0.0470069572

Comment lines sit outside the Begin / End blocks, so a reader of the reference's traces
(``tools.replay.parse_trace_lines``, the conformance harness) sees exactly the blocks the
reference prints. The chain's pipeline runs the pixel through the same stages the untraced
chain uses (:meth:`~appear_cli.iccmax.cmm.pipeline.Pipeline.trace`: each element on a
one-pixel channel-first float32 block through ``apply_cf``, calculators with this tracer),
so the traced values are the ones the image gets.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.calc.trace import Tracer, fmt_value


class ChainTracer(Tracer):
    """A calculator :class:`~appear_cli.iccmax.calc.trace.Tracer` that also writes comment lines.

    The pipeline's stages name each calculator block with :meth:`comment`; ``lines``
    collects the text unless ``stream`` takes it as it comes (the constructor is the
    Tracer's).
    """

    def comment(self, text: str) -> None:
        """Write ``; text``, a line outside the Begin / End blocks.

        Parameters
        ----------
        text : str
            The comment, without the leading ``;``.
        """
        self._emit(f"; {text}")

    def values(self, label: str, values) -> None:
        """Write a comment of ``label`` and the values in the trace's number format.

        Parameters
        ----------
        label : str
            What the values are (``pixel 3: in``).
        values : array_like
            The values, flattened.
        """
        self.comment(label + " " + " ".join(fmt_value(v) for v in np.ravel(values)))
