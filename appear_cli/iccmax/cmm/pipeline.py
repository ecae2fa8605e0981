"""One stage pipeline for a whole chain, built once and optimised once (issue #17 item 2).

A chain (:class:`~appear_cli.iccmax.cmm.chain.Chain`) is flattened into one list of
:class:`Stage` objects: every element of every profile's tag (``A2Bx``, ``B2Ax``, ``M2Bx``,
...), the encoding conversions at a profile's PCS side (``icXyzFromPcs``, ``icLabToPcs``),
the absolute-intent media white scaling (``AdjustPCS``), the PCS connection steps
(:mod:`appear_cli.iccmax.pcs`: Lab <-> XYZ, matrices, spectral resampling) with the c2sp /
s2cp element chains, and the MCS channel routing. The reference CMM has the same pieces
spread over ``CIccXformMpe::Apply`` and ``CIccPcsXform``; littleCMS keeps one
``cmsPipeline`` per transform and optimises it once (``_cmsOptimizePipeline``); this module
does the latter for the former.

One calling convention: **channel-first blocks** ``X`` of shape ``(channels, pixels)``. The
elements work that way already (each channel a contiguous row, which the calculator's
stack slots are), so the pixel-major data of a TIFF or a data file is transposed once on
the way in and once on the way out, not at every profile. Values keep the numeric type the
reference's arithmetic gives them: float32 out of elements and most PCS steps, float64
where a step computes in double (``AdjustPCS``; the values equal today's to the bit, see
:func:`optimise`).

:func:`optimise` is the once-per-chain pass. It only makes changes that leave every value
identical (so every conformance case, trace and golden result is unchanged):

* identity stages are dropped (identity routes, empty tags); a pass-through calculator
  ``in(0,n) out(0,n)`` (an MID profile's A2M0 often is one) becomes a float32 cast, which
  disappears before a stage that rounds its input to float32 first (an element, a PCS
  matrix, Lab <-> XYZ);
* adjacent MCS routes are composed into one (pure selection, exact).

Joining two float32 matrices into one changes the rounding (``(A B) x`` is not ``A (B x)``
in float32), so it is not done between stages; inside a PCS connection the reference
itself joins them (``CIccPcsXform::Optimize``), and :class:`pcs.Steps` does so there.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.mpe.base import env_table

F32 = np.float32


class Stage:
    """One step of a chain's pipeline, on channel-first blocks.

    ``run(X)`` maps a channel-first block ``(n_in, m)`` to a new ``(n_out, m)`` block.

    Parameters
    ----------
    n_in, n_out : int
        The channels in and out.
    label : str
        Names the stage in ``describe`` and traces.
    """

    kind = "stage"

    def __init__(self, n_in: int, n_out: int, label: str = ""):
        self.n_in, self.n_out, self.label = int(n_in), int(n_out), label

    def run(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Run the stage on a channel-first block.

        Parameters
        ----------
        X : numpy.ndarray
            ``(n_in, m)`` values.

        Returns
        -------
        numpy.ndarray
            ``(n_out, m)`` values.
        """
        raise NotImplementedError

    def trace(self, X: np.ndarray, tracer) -> np.ndarray:
        """``run`` for one traced pixel (calculator stages print their operations).

        Parameters
        ----------
        X : numpy.ndarray
            ``(n_in, 1)`` values.
        tracer : ChainTracer
            The trace being written (:class:`~appear_cli.iccmax.cmm.trace.ChainTracer`).

        Returns
        -------
        numpy.ndarray
            ``(n_out, 1)`` values.
        """
        return self.run(X)

    def is_identity(self) -> bool:
        """Whether the stage leaves every value exactly as it is."""
        return False

    def simplified(self) -> "Stage":
        """An equal, cheaper stage (itself when there is none)."""
        return self

    def join(self, nxt: "Stage") -> "Stage | None":
        """One stage computing exactly ``self`` then ``nxt``, or None.

        Parameters
        ----------
        nxt : Stage
            The stage after this one.

        Returns
        -------
        Stage or None
            The joined stage.
        """
        return None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.label or self.kind} {self.n_in}->{self.n_out}>"


class ElementStage(Stage):
    """One multi-processing element with its profile's environment.

    Parameters
    ----------
    element
        The element (:mod:`appear_cli.iccmax.mpe`).
    env : dict
        Name -> value, turned into the engine's signature table once.
    label : str
        The transform's label (``profile tag``).
    index : int
        The element's position in its tag.
    """

    kind = "element"

    def __init__(self, element, env: dict, label: str, index: int):
        super().__init__(element.n_in, element.n_out, f"{label} element {index}")
        self.element = element
        self.env = env_table(env)

    def run(self, X):
        return self.element.apply_cf(np.ascontiguousarray(X, dtype=F32), self.env)

    def trace(self, X, tracer):
        from appear_cli.iccmax.mpe import CalculatorElement

        e = self.element
        X = np.ascontiguousarray(X, dtype=F32)
        if isinstance(e, CalculatorElement):
            name = f" {e.name!r}" if e.name else ""
            tracer.comment(f"{self.label} ({e.kind}{name})")
            return e.apply_cf(X, self.env, tracer)
        return e.apply_cf(X, self.env, None)

    def simplified(self) -> Stage:
        """A pass-through calculator becomes a float32 cast (what it does to values)."""
        return CastStage(self.n_in, self.label) if _pass_through(self.element) else self


class CastStage(Stage):
    """Round to float32 (what an element does to its input before any arithmetic).

    Parameters
    ----------
    n : int
        The channels.
    label : str
        Its name.
    """

    kind = "cast"

    def __init__(self, n: int, label: str = "float32"):
        super().__init__(n, n, label)

    def run(self, X):
        return np.asarray(X, dtype=F32)

    def join(self, nxt):
        # the next stage rounds its input to float32 first anyway: the cast is redundant
        if isinstance(nxt, (CastStage, ElementStage)) or (
                isinstance(nxt, StepStage) and isinstance(nxt.step, _ROUNDING_STEPS)):
            return nxt
        return None


def _pass_through(element) -> bool:
    """A calculator whose whole program is ``in(0,n) out(0,n)`` (an MID profile's A2M0
    often is): the identity, exactly."""
    ops = getattr(element, "ops", None)
    if ops is None or element.n_in != element.n_out or len(ops) != 2:
        return False
    last = element.n_in - 1
    return [(getattr(op, "sig", None), getattr(op, "v1", None), getattr(op, "v2", None))
            for op in ops] == [("in", 0, last), ("out", 0, last)]


class ChainStage(Stage):
    """A transform that is not a list of elements, run pixel-major as a whole.

    A legacy ``lutAtoB`` / ``lutBtoA`` tag on the internal encoding (``internal_pcs``,
    like ``CIccXform3DLut``: float64 out), or an empty tag's identity (float32 in and out).

    Parameters
    ----------
    chain
        The tag's transform (``apply``, ``n_in``, ``n_out``).
    label : str
        Its name.
    env : dict or None
        The profile's environment variables.
    """

    kind = "transform"

    def __init__(self, chain, label: str, env: dict | None = None):
        super().__init__(chain.n_in, chain.n_out, label)
        self.chain = chain
        self.internal = bool(getattr(chain, "internal_pcs", False))
        self.env = dict(env or {})

    def run(self, X):
        if self.internal:
            return np.asarray(self.chain.apply(X.T), dtype=np.float64).T
        return self.chain.apply(np.asarray(X.T, dtype=F32), env=self.env).T


class FunctionStage(Stage):
    """A pixel-wise conversion given as a function of pixel-major arrays.

    The encodings of :mod:`appear_cli.iccmax.pcs`, ``AdjustPCS``; run on the transposed
    view, so the arithmetic is the function's own.

    Parameters
    ----------
    fn : callable
        ``(m, n) -> (m, n)``.
    n : int
        The channels in and out.
    label : str
        Its name.
    """

    kind = "convert"

    def __init__(self, fn, n: int, label: str):
        super().__init__(n, n, label)
        self.fn = fn

    def run(self, X):
        return np.asarray(self.fn(X.T)).T


#: PCS steps whose first operation rounds the input to float32.
_ROUNDING_STEPS = (pcs.Matrix, pcs.LabToXYZ, pcs.XYZToLab)


class StepStage(Stage):
    """One PCS connection step (:class:`pcs.Step`: matrix, Lab <-> XYZ, MCS route).

    Parameters
    ----------
    step : pcs.Step
        The step.
    n_in, n_out : int
        The channels in and out.
    label : str
        Its name.
    """

    kind = "pcs"

    def __init__(self, step, n_in: int, n_out: int, label: str):
        super().__init__(n_in, n_out, label)
        self.step = step

    def run(self, X):
        return self.step.apply(X.T).T

    def is_identity(self) -> bool:
        """Whether the step leaves every value exactly as it is."""
        return self.n_in == self.n_out and self.step.is_identity()

    def join(self, nxt):
        a, b = self.step, getattr(nxt, "step", None)
        if isinstance(a, pcs.RouteMcs) and isinstance(b, pcs.RouteMcs):
            # b picks from a's outputs: compose the selections (a default stays a default)
            index = np.empty(b.index.size, dtype=np.int64)
            defaults = np.array(b.defaults, dtype=np.float64, copy=True)
            for i, j in enumerate(b.index):
                if j < 0:
                    index[i] = -1
                elif a.index[j] < 0:
                    index[i], defaults[i] = -1, a.defaults[j]
                else:
                    index[i] = a.index[j]
            return StepStage(pcs.RouteMcs(index, defaults), self.n_in, nxt.n_out,
                             f"{self.label} + {nxt.label}")
        return None


def step_stages(steps, n_in: int) -> list[Stage]:
    """The stages of a :class:`pcs.Steps` list (already optimised as the reference does).

    An element chain step (c2sp / s2cp) becomes its elements.

    Parameters
    ----------
    steps : pcs.Steps
        The connection's steps.
    n_in : int
        The channels the first step takes.

    Returns
    -------
    list of Stage
        In order.
    """
    out: list[Stage] = []
    n = int(n_in)
    for step in steps.steps:
        if isinstance(step, pcs.ElementStep):
            out.extend(element_stages(step.chain, step.env,
                                      getattr(step, "label", "PCS connection")))
            n = step.chain.n_out
            continue
        if isinstance(step, pcs.Matrix):
            m, label = step.m.shape[0], "PCS matrix"
        elif isinstance(step, pcs.RouteMcs):
            m, label = step.index.size, "MCS route"
        else:
            m, label = 3, type(step).__name__
        out.append(StepStage(step, n, m, label))
        n = m
    return out


def element_stages(chain, env: dict, label: str) -> list[Stage]:
    """One stage per element of an element chain.

    An empty tag rounds its input to float32, as running no element does; a transform
    that is not a list of elements is one :class:`ChainStage`.

    Parameters
    ----------
    chain
        The tag's element chain.
    env : dict
        The profile's environment variables.
    label : str
        The transform's label.

    Returns
    -------
    list of Stage
        In order.
    """
    elements = getattr(chain, "elements", None)
    if elements is None:
        return [ChainStage(chain, label, env)]
    if not elements:
        return [CastStage(chain.n_in, f"{label} (empty)")]
    return [ElementStage(e, env, label, k) for k, e in enumerate(elements)]


def optimise(stages: list[Stage]) -> list[Stage]:
    """Drop identities and join stages where the result is exactly the same (module docstring).

    Repeated until nothing changes.

    Parameters
    ----------
    stages : list of Stage
        A chain's stages (:func:`~appear_cli.iccmax.cmm.connect.connect`).

    Returns
    -------
    list of Stage
        Fewer or equal stages computing the same values, bit for bit.
    """
    stages = [s.simplified() for s in stages if not s.is_identity()]
    changed = True
    while changed:
        changed = False
        out: list[Stage] = []
        for s in stages:
            if out:
                joined = out[-1].join(s)
                if joined is not None:
                    changed = True
                    if joined.is_identity():
                        out.pop()
                    else:
                        out[-1] = joined
                    continue
            out.append(s)
        stages = out
    return stages


class Pipeline:
    """The optimised stages of a chain, run on channel-first blocks.

    ``run_cf(X)``: ``(n_in, m)`` -> ``(n_out, m)``; ``run(x)``: pixel-major ``(m, n_in)``
    -> ``(m, n_out)`` (one transposed view in, one out); ``trace(X, tracer)``: one pixel,
    calculators traced. Stateless between calls, so threads may share one pipeline.

    Parameters
    ----------
    stages : list of Stage
        The optimised stages (:func:`optimise`).
    n_in, n_out : int
        The chain's channels in and out.
    """

    def __init__(self, stages: list[Stage], n_in: int, n_out: int):
        self.stages = list(stages)
        self.n_in, self.n_out = int(n_in), int(n_out)

    def __len__(self) -> int:
        return len(self.stages)

    def __iter__(self):
        return iter(self.stages)

    def run_cf(self, X: np.ndarray) -> np.ndarray:
        """Run the chain on a channel-first block.

        Parameters
        ----------
        X : numpy.ndarray
            ``(n_in, m)`` values, one column per pixel.

        Returns
        -------
        numpy.ndarray
            ``(n_out, m)`` values, one column per pixel.
        """
        for s in self.stages:
            X = s.run(X)
        return X

    def run(self, x: np.ndarray) -> np.ndarray:
        """Run the chain on pixel-major values (one transposed view in, one out).

        Parameters
        ----------
        x : array_like, shape (m, n_in)
            Pixels as rows (transposed to :meth:`run_cf`'s layout, a view).

        Returns
        -------
        numpy.ndarray, shape (m, n_out)
            A view of the channel-first result, pixels as rows.
        """
        return self.run_cf(np.asarray(x).T).T

    def trace(self, X: np.ndarray, tracer) -> np.ndarray:
        """Run one pixel through every stage, calculators traced.

        Parameters
        ----------
        X, tracer
            As :meth:`Stage.trace`: the pixel, channel-first, and the trace being written.

        Returns
        -------
        numpy.ndarray
            The chain's output for the pixel, ``(n_out, 1)``.
        """
        for s in self.stages:
            X = s.trace(X, tracer)
        return X

    def describe(self) -> list[str]:
        """One line per stage: ``label n_in->n_out``."""
        return [f"{s.label or s.kind} ({s.kind}) {s.n_in}->{s.n_out}" for s in self.stages]
