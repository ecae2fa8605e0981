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

import contextlib

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.trace import Tracer, fmt_value


def check_trace_pixels(pixels, total: int, what: str, input_path) -> None:
    """Refuse ``--trace`` indices outside the input.

    Parameters
    ----------
    pixels : ndarray of int or None
        The sorted pixel (or colour) indices to trace; None or empty for none.
    total : int
        How many pixels (colours) the input holds, or has read so far.
    what : str
        Their name in the message (``"pixels"``, ``"colours"``).
    input_path : path
        The input, named in the error.

    Raises
    ------
    AppearError
        An index below 0 or at least ``total``.
    """
    if pixels is not None and pixels.size and (pixels[0] < 0 or pixels[-1] >= total):
        bad = int(pixels[-1] if pixels[-1] >= total else pixels[0])
        raise AppearError(f"--trace: pixel {bad} is outside the input's {total} {what} "
                          f"(indices 0 to {total - 1})", where=str(input_path))


@contextlib.contextmanager
def trace_stream(trace_out, inputs: tuple):
    """The text stream a trace goes to.

    Parameters
    ----------
    trace_out : str, path, text stream or None
        A stream (used as it is), a path (written atomically: it appears only when the run
        succeeds) or None (standard error).
    inputs : tuple of path
        The run's inputs, which the trace file may not replace.

    Yields
    ------
    text stream
    """
    import sys

    from appear_cli.fileio import atomic_output

    if trace_out is None:
        yield sys.stderr
    elif hasattr(trace_out, "write"):
        yield trace_out
    else:
        with atomic_output(trace_out, inputs=inputs) as tmp, \
                open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            yield fh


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
