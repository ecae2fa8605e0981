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
(:func:`appear_cli.iccmax.calc.replay.parse_trace_lines`) sees exactly the blocks the
reference prints. Elements run one pixel at a time on channel-first float32 blocks
through the same ``apply_cf`` the untraced chain uses, so the traced values are the ones
the image gets.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.calc.trace import Tracer, fmt_value
from appear_cli.iccmax.mpe.base import env_table

F32 = np.float32


class ChainTracer(Tracer):
    """A :class:`~appear_cli.iccmax.calc.trace.Tracer` that also names the elements it
    traces; ``lines`` collects the text unless ``stream`` takes it as it comes."""

    def comment(self, text: str) -> None:
        self._emit(f"; {text}")

    def values(self, label: str, values) -> None:
        self.comment(label + " " + " ".join(fmt_value(v) for v in np.ravel(values)))

    def run_elements(self, chain, x, env, label: str) -> np.ndarray:
        """One pixel ``x`` (n_in,) or (1, n_in) through an element chain -> (1, n_out)
        float32, each calculator element traced after a comment ``label element k``."""
        from appear_cli.iccmax.mpe import CalculatorElement

        elements = getattr(chain, "elements", None)
        if elements is None:  # not an element chain (legacy lut tags): nothing to trace
            return np.asarray(chain.apply(x, env=env))
        table = env_table(env)
        X = np.ascontiguousarray(np.asarray(x, dtype=F32).reshape(-1, chain.n_in).T)
        for k, element in enumerate(elements):
            if isinstance(element, CalculatorElement):
                name = f" {element.name!r}" if element.name else ""
                self.comment(f"{label} element {k} ({element.kind}{name})")
                X = element.apply_cf(X, table, self)
            else:
                X = element.apply_cf(X, table, None)
        return np.ascontiguousarray(X.T, dtype=F32)
