"""Compile a validated calculator function into block-wise array code, and run it.

The program is compiled (:func:`compile_program`) into a tree of instructions: each
operation becomes the function its op-table entry builds (:data:`.ops.OPS`, kernels in
:mod:`.kernels`) over a block state whose stack is a float32 array of *slots*
``S[depth, pixels]`` (numexpr's idea: the validator bounds the depth, so every slot is a
preallocated row and the program is straight-line array code). Temporary memory ``T``,
inputs ``I`` and outputs ``O`` are rows of the same kind; only the temporary indices the
program uses are stored (compacted intervals), so ``tget[65000]`` costs one row.

**Constant folding over the environment.** For each binding of the CMM environment the
program is specialised once (cached): an abstract interpretation tracks which stack slots
and temporary rows hold values known at compile time (constants, ``env()``, temporaries
never written, and everything computed from those). Pure operations on known values are
computed once, on a one-pixel state with the very kernels the runtime uses (so the result
is bit-identical); ``if``/``sel`` on a known condition keep only the branch taken; known
values are written into a slot only when a per-pixel operation reads them, and an
``add``/``sub``/``mul``/``div``/``gama``/``sadd``... with a known operand takes it as a
scalar. The trace mode runs the unspecialised program (one trace line per operation).

**Branches are masked selections, with per-pixel stack depths.** At ``if`` / ``sel`` the
choice of every pixel is known; when all pixels agree the branch simply runs; otherwise
each group of pixels is gathered, runs its branch, and is scattered back. The reference
runs every pixel on its own stack (``CIccCalculatorFunc::ApplySequence``), so branches may
leave different depths (its validator checks the minimum over the branches for underflow
and the maximum for overflow): here the groups are then re-aligned on their tops, the
common top is the deepest, and each pixel records how many slots it lacks below the
common top (``State.lack``). An operation needing more values than a pixel has fails that
pixel, as the reference's ``Exec`` returning false does: all its outputs are -1. Only the
slots the rest of the function can still read (its *reach*, computed statically) are
gathered, scattered and re-aligned, and only the temporary, input and output rows a branch
touches, so divergent branches cost about what the branch itself costs.

Runs happen in blocks of at most ``block`` pixels (measured: a few thousand pixels, so the
slots stay in the 2 MB L2 cache). A trace mode runs one pixel and prints the stack after
every operation in the reference's ``-debugcalc`` format (see :mod:`.trace`).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from appear_cli.iccmax.calc import kernels as K
from appear_cli.iccmax.calc.ops import ENV_NDEF, ENV_TRUE, OPS, Op
from appear_cli.iccmax.calc.validate import Validated, validate_ops

F32 = np.float32
#: Default pixels per block (benchmarks/bench_calc.py --blocks measures it: 4096-8192
#: pixels are best for the kit's and the project's programs on a 2 MB L2 cache).
BLOCK = 8192
#: Memory budget of one block's slots (bytes); the block shrinks for deep stacks.
BLOCK_BYTES = 4 * 1024 * 1024
#: Smallest block (very deep stacks).
MIN_BLOCK = 256
#: Environment bindings whose specialised code a program keeps.
ENV_CACHE = 8


@dataclass
class State:
    """Slots of one block of pixels (or of the group of pixels running a branch).

    Parameters
    ----------
    S : numpy.ndarray
        Stack slots, (capacity, n) float32.
    T : numpy.ndarray
        Compacted temporary memory, (rows, n).
    O : numpy.ndarray
        Outputs, (n_out, n).
    I : numpy.ndarray
        Inputs, (n_in, n), read only.
    env : dict
        The environment table the ``env`` operations read.
    tracer : Tracer or None
        The trace being written, or None.
    n : int
        The pixels of the block.
    scratch : numpy.ndarray or None
        A (rows, >= n) buffer for sub-element results.
    lack : numpy.ndarray or None
        Per pixel: the common top minus the pixel's own depth (masked branches).
    maxlack : int
        The largest ``lack``.
    failed : numpy.ndarray or None
        Per pixel: an operation ran short (its outputs become -1).
    """

    S: np.ndarray            # stack slots (capacity, n)
    T: np.ndarray            # compacted temporary memory (rows, n)
    O: np.ndarray            # outputs (n_out, n)
    I: np.ndarray            # inputs (n_in, n), read only
    env: dict
    tracer: object = None
    n: int = 0
    scratch: object = None   # (rows, >= n) buffer for sub-element results
    lack: np.ndarray | None = None     # per pixel: common top minus the pixel's depth
    maxlack: int = 0
    failed: np.ndarray | None = None   # per pixel: an operation ran short (outputs -1)

    def fail(self, mask: np.ndarray) -> None:
        """Pixels of ``mask`` fail; they keep computing (their outputs become -1).

        Parameters
        ----------
        mask : numpy.ndarray
            (n,) bool: the failing pixels.
        """
        if self.failed is None:
            self.failed = np.zeros(self.n, dtype=bool)
        self.failed |= mask
        if self.lack is not None:
            self.lack[mask] = 0
            self.maxlack = int(self.lack.max())


class Seq:
    """A straight run of instructions (a function body or a branch).

    Parameters
    ----------
    code : list of Instr or None
        The instructions (None: none yet).
    post : int
        The depth change of folded operations at the end.
    """

    __slots__ = ("code", "post", "t_rw", "t_w", "o_w", "i_r")

    def __init__(self, code=None, post=0):
        self.code = code if code is not None else []
        self.post = post           # depth change of folded operations at the end
        self.t_rw = self.t_w = self.o_w = self.i_r = ()


class Instr:
    """One instruction: an operation (``fn``) or a branch point (``kind`` if / sel).

    Parameters
    ----------
    fn : callable or None
        ``f(state, depth) -> depth`` (None for a branch point).
    desc : str
        The operation as the trace describes it.
    used : int
        The values the instruction takes (underflow check).
    net : int
        Its depth change.
    span : int or None
        The slots below the top it touches (None: ``used``).
    kind : str
        'op', 'if' or 'sel'.
    branches : sequence of Seq
        A branch point's bodies.
    rows : tuple or None
        ``(temporaries read, temporaries written, outputs written, inputs read)``.
    """

    __slots__ = ("fn", "desc", "used", "net", "span", "pre", "kind", "branches",
                 "reach_after", "reach_in", "t_r", "t_w", "o_w", "i_r", "tag")

    def __init__(self, fn, desc, used, net, span=None, kind="op", branches=(), rows=None):
        self.fn = fn
        self.desc = desc
        self.used = used           # values the instruction takes (underflow check)
        self.net = net             # depth change
        self.span = used if span is None else span   # slots below the top it touches
        self.pre = 0               # depth change of folded operations before it
        self.kind = kind
        self.branches = list(branches)
        self.reach_after = 0
        self.reach_in = []
        t_r, t_w, o_w, i_r = rows if rows is not None else ((), (), (), ())
        self.t_r, self.t_w, self.o_w, self.i_r = t_r, t_w, o_w, i_r
        self.tag = ()              # what the peephole fusion of the folder matches


def _temp_map(ranges) -> tuple[dict, int]:
    """Compact the temporary indices used into intervals: first index -> row."""
    spans = []
    for first, count in sorted(ranges):
        a, b = first, first + count
        if spans and a <= spans[-1][1]:
            spans[-1][1] = max(spans[-1][1], b)
        else:
            spans.append([a, b])
    base = {}
    rows = 0
    bases = []
    for a, b in spans:
        bases.append((a, b, rows))
        rows += b - a
    for first, count in ranges:
        for a, b, r in bases:
            if a <= first < b:
                base[first] = r + (first - a)
                break
    return base, rows


def layout(ops: list[Op], start: int, n: int, i: int):
    """The bodies of the ``if`` / ``sel`` at ``ops[start + i]`` (the parser's layout).

    Parameters
    ----------
    ops : list of Op
        The function's operations.
    start : int
        The first operation of the sequence holding the branch.
    n : int
        The sequence's length.
    i : int
        The branch's position in the sequence.

    Returns
    -------
    tuple
        ``(bodies, has_default, next_i)``: ``bodies`` are ``(first, length)`` index
        ranges (for ``if``: the true body, then the else body when ``has_default``; for
        ``sel``: the cases, then the ``dflt`` body when ``has_default``).
    """
    op = ops[start + i]
    if op.sig == "if":
        if i + 1 < n and ops[start + i + 1].sig == "else":
            p = i + 2
            p2 = p + op.size
            other = ops[start + i + 1].size
            bodies = [(start + p, min(n - p, op.size)),
                      (start + p2, min(max(n - p2, 0), other))]
            return bodies, True, i + 2 + op.size + other
        p = i + 1
        return [(start + p, min(n - p, op.size))], False, i + 1 + op.size
    k = 0
    while i + 1 + k < n and ops[start + i + 1 + k].sig == "case":
        k += 1
    has_dflt = i + 1 + k < n and ops[start + i + 1 + k].sig == "dflt"
    heads = ops[start + i + 1: start + i + 1 + k + (1 if has_dflt else 0)]
    pos = i + 1 + len(heads)
    bodies = []
    for h in heads:
        bodies.append((start + pos, max(0, min(n - pos, h.size))))
        pos += h.size
    return bodies, has_dflt, pos


def _sel_index(v: np.ndarray) -> np.ndarray:
    """``sel``'s case number: (int)(a + 0.5) for a >= 0, else (int)(a - 0.5) (x86 int)."""
    a = v.astype(np.float64)
    return np.where(a >= 0.0, K.to_int(a + 0.5), K.to_int(a - 0.5))


def _choice(kind: str, v: np.ndarray, ncase: int) -> np.ndarray:
    """Branch index per pixel: if -> 0 (true) / 1 (else); sel -> case or ``ncase``."""
    if kind == "if":
        return np.where(v >= F32(0.5), 0, 1)
    sel = _sel_index(v)
    return np.where((sel >= 0) & (sel < ncase), sel, ncase).astype(np.int64)


def _groups(kind: str, v: np.ndarray, ncase: int) -> list:
    """``[(branch, pixels)]`` of the branches taken: pixel indices, or a boolean mask
    (``if``), or None when one branch takes every pixel."""
    if kind == "if":
        mask = v >= F32(0.5)
        k = int(np.count_nonzero(mask))
        if k == v.size or k == 0:
            return [(0 if k else 1, None)]
        return [(0, mask), (1, ~mask)]
    choice = _choice(kind, v, ncase)
    counts = np.bincount(choice, minlength=ncase + 1)
    present = np.flatnonzero(counts)
    if present.size == 1:
        return [(int(present[0]), None)]
    return [(int(k), np.flatnonzero(choice == k)) for k in present]


EMPTY = Seq()


class Program:
    """A compiled calculator function: ``run(I, env)`` maps inputs (n_in, n) to (n_out, n).

    Parameters
    ----------
    ops : list of Op
        The validated operations.
    n_in, n_out : int
        The element's channels.
    subs
        The element's sub-elements.
    info : Validated
        What validation found (stack capacity, temporary ranges).
    where : str
        The profile's location, for errors.
    fuse : bool
        Fold constants and fuse kernels (False: one plain kernel per operation, as traced).
    """

    def __init__(self, ops: list[Op], n_in: int, n_out: int, subs, info: Validated,
                 where: str, fuse: bool = True):
        self.ops = ops
        self.n_in = n_in
        self.n_out = n_out
        self.subs = subs
        self.where = where
        self.depth = max(info.capacity, 1)
        self.tbase, self.trows = _temp_map(info.temp_ranges)
        rows = self.depth + self.trows + n_in + n_out
        self.block = int(max(MIN_BLOCK, min(BLOCK, BLOCK_BYTES // (4 * rows))))
        self.scratch_rows = 0        # rows of the sub-element result buffer
        self.fuse = fuse
        self.env_sigs = tuple(sorted({op.size for op in ops if op.sig == "env"}
                                     - {ENV_TRUE, ENV_NDEF}))
        self._codes: OrderedDict = OrderedDict()
        self._plain = None
        if not fuse:
            self._plain = self._compile_plain()
        else:
            self.code_for(None)       # compile now: errors and costs at load time

    def need_scratch(self, rows: int) -> None:
        """Make the sub-element result buffer at least ``rows`` rows.

        Parameters
        ----------
        rows : int
            The rows a sub-element operation needs.
        """
        self.scratch_rows = max(self.scratch_rows, rows)

    @property
    def trace_code(self) -> Seq:
        """The program without folding or fused kernels (one trace line per operation)."""
        if self._plain is None:
            self._plain = self._compile_plain()
        return self._plain

    @property
    def code(self) -> Seq:
        """The program specialised for an empty environment."""
        return self.code_for(None)

    def code_for(self, env) -> Seq:
        """The program specialised (constant folded) for the environment ``env``.

        Parameters
        ----------
        env : dict or None
            The environment table (cached per binding of the variables read).

        Returns
        -------
        Seq
            The compiled code.
        """
        if not self.fuse:
            return self.trace_code
        key = tuple((s, None if not env or s not in env else F32(env[s]).tobytes())
                    for s in self.env_sigs)
        code = self._codes.get(key)
        if code is None:
            code = _Folder(self, env).compile()
            _annotate(code, 0)
            self._codes[key] = code
            while len(self._codes) > ENV_CACHE:
                self._codes.popitem(last=False)
        else:
            self._codes.move_to_end(key)
        return code

    # -- compilation without folding (trace mode) -----------------------------------

    def _compile_plain(self) -> Seq:
        seq = self._plain_seq(0, len(self.ops))
        _annotate(seq, 0)
        return seq

    def _plain_seq(self, start: int, n: int) -> Seq:
        ops = self.ops
        out = Seq()
        i = 0
        while i < n:
            op = ops[start + i]
            s = op.sig
            if s == "data":
                j = i
                while j < n and ops[start + j].sig == "data":
                    j += 1
                consts = np.array([ops[start + k].num for k in range(i, j)], dtype=F32)
                out.code.append(Instr(_push(consts), "data", 0, consts.size))
                i = j
                continue
            if s in ("if", "sel"):
                bodies, has_default, nxt = layout(ops, start, n, i)
                branches = [self._plain_seq(a, m) for a, m in bodies]
                if not has_default:
                    branches.append(EMPTY)
                out.code.append(Instr(None, s, 1, -1, kind=s, branches=branches))
                i = nxt
                continue
            out.code.append(self._instr(op))
            i += 1
        return out

    def _instr(self, op: Op) -> Instr:
        d = OPS[op.sig]
        used, pushed = d.used(op, self.subs), d.pushed(op, self.subs)
        return Instr(d.kernel(op, self), op.describe(), used, pushed - used,
                     rows=self._rows(op))

    def _rows(self, op: Op):
        """(temporary rows read, written, output rows written, input rows read)."""
        s, c = op.sig, op.v2 + 1
        if s in ("tget", "tput", "tsav"):
            rows = tuple(range(self.tbase[op.v1], self.tbase[op.v1] + c))
            return (rows, (), (), ()) if s == "tget" else ((), rows, (), ())
        if s == "out":
            return ((), (), tuple(range(op.v1, op.v1 + c)), ())
        if s == "in":
            return ((), (), (), tuple(range(op.v1, op.v1 + c)))
        return None

    # -- running ----------------------------------------------------------------------

    def run(self, I: np.ndarray, env: dict | None = None, tracer=None,
            out: np.ndarray | None = None) -> np.ndarray:
        """Run on inputs ``I`` of shape (n_in, n) float32; returns (n_out, n) float32.

        Parameters
        ----------
        I : numpy.ndarray
            (n_in, n) float32 inputs, channel-first.
        env : dict or None
            The environment table.
        tracer : Tracer or None
            Trace every operation (the plain code runs).
        out : numpy.ndarray or None
            Any (n_out, n) float32 view to write into (for instance the transpose of a
            pixel-major result array, so outputs land in place without a transposing copy).

        Returns
        -------
        numpy.ndarray
            (n_out, n) float32 outputs (``out`` when given).
        """
        n = I.shape[1]
        if out is None:
            out = np.empty((self.n_out, n), dtype=F32)
        code = self.trace_code if tracer is not None else self.code_for(env)
        width = min(n, self.block)
        S = np.empty((self.depth, width), dtype=F32)        # reused by every block
        T = np.empty((self.trows, width), dtype=F32)
        W = np.empty((self.scratch_rows, width), dtype=F32) if self.scratch_rows else None
        with np.errstate(all="ignore"):
            for a in range(0, n, self.block):
                b = min(n, a + self.block)
                m = b - a
                T[:, :m] = 0.0
                st = State(S[:, :m], T[:, :m], out[:, a:b],
                           np.ascontiguousarray(I[:, a:b], dtype=F32), env, tracer, m, W)
                st.O[...] = 0.0
                if tracer is not None:
                    tracer.begin()
                if self._exec(code, st, 0) is None:
                    st.O[...] = F32(-1.0)
                elif st.failed is not None:
                    st.O[:, st.failed] = F32(-1.0)
                if tracer is not None:
                    tracer.end()
        return out

    def _exec(self, seq: Seq, st: State, d: int):
        """Run ``seq`` on ``st`` from common depth ``d``; the depth after, or None when
        every pixel of ``st`` ran short of values."""
        tracer = st.tracer
        for ins in seq.code:
            d += ins.pre
            u = ins.used
            if u > d - st.maxlack:
                if u > d:
                    return None
                st.fail(st.lack > d - u)
            if ins.kind == "op":
                d = ins.fn(st, d)
                if tracer is not None:
                    tracer.op("", ins.desc, st.S[:d, 0])
                continue
            if tracer is not None:
                tracer.op("Start:", ins.desc, st.S[:d, 0])
            d -= 1
            targets = ins.branches
            groups = _groups(ins.kind, st.S[d], len(targets) - 1)
            if len(groups) == 1:
                d = self._exec(targets[groups[0][0]], st, d)
            else:
                d = self._split(ins, groups, st, d)
            if d is None:
                return None
            if tracer is not None:
                tracer.op("End:", ins.desc, st.S[:d, 0])
                tracer.blank()
        return d + seq.post

    def _split(self, ins: Instr, chosen, st: State, d: int):
        """Pixels disagree: each group runs its branch on its own pixels, then the groups
        are scattered back, re-aligned on the deepest top."""
        groups = []
        for k, idx in chosen:
            br = ins.branches[k]
            if not br.code and not br.post:
                groups.append((idx, br, None, d))          # pixels stay where they are
                continue
            if idx.dtype == bool:
                idx = np.flatnonzero(idx)
            sub = _take(st, idx, d, ins.reach_in[k], br)
            groups.append((idx, br, sub, self._exec(br, sub, d)))
        live = [g for g in groups if g[3] is not None]
        for idx, _, _, dk in groups:
            if dk is None:
                st.fail(idx if idx.dtype == bool else _mask(st.n, idx))
        if not live:
            return None
        D = max(g[3] for g in live)
        r = ins.reach_after
        S = st.S
        for idx, br, sub, dk in live:
            m = min(dk, r)
            shift = D - dk
            if sub is None:
                if shift and m:
                    if idx.dtype == bool:
                        idx = np.flatnonzero(idx)
                    S[D - m:D, idx] = S[dk - m:dk][:, idx]
            else:
                if m:
                    S[D - m:D, idx] = sub.S[dk - m:dk]
                if br.t_w:
                    w = np.asarray(br.t_w)
                    st.T[w[:, None], idx] = sub.T[w]
                if br.o_w:
                    w = np.asarray(br.o_w)
                    st.O[w[:, None], idx] = sub.O[w]
                if sub.failed is not None:
                    if st.failed is None:
                        st.failed = np.zeros(st.n, dtype=bool)
                    st.failed[idx] |= sub.failed
        # per-pixel lack: only where a pixel's own depth is below the reach (a later
        # operation may then need slots it does not have); elsewhere it cannot matter
        parts = []
        for idx, _, sub, dk in live:
            if sub is None:
                worst = st.maxlack
            else:
                worst = sub.maxlack if sub.lack is not None else 0
            if dk - worst < r and (D != dk or worst):
                parts.append((idx, sub, D - dk))
        if parts:
            lack = np.zeros(st.n, dtype=np.int64)
            for idx, sub, shift in parts:
                if sub is None:
                    own = st.lack[idx] if st.lack is not None else 0
                else:
                    own = sub.lack if sub.lack is not None else 0
                lack[idx] = own + shift
            if st.failed is not None:
                lack[st.failed] = 0
            st.lack, st.maxlack = lack, int(lack.max())
        else:
            st.lack, st.maxlack = None, 0
        return D


def _mask(n: int, idx: np.ndarray) -> np.ndarray:
    m = np.zeros(n, dtype=bool)
    m[idx] = True
    return m


def _take(st: State, idx: np.ndarray, d: int, reach: int, br: Seq) -> State:
    """The state of the pixels ``idx`` for running branch ``br`` (only what it reads)."""
    m = idx.size
    S = np.empty((st.S.shape[0], m), dtype=F32)
    lo = max(0, d - reach)
    if d > lo:
        S[lo:d] = np.take(st.S[lo:d], idx, axis=1)
    T = np.empty((st.T.shape[0], m), dtype=F32)
    if br.t_rw:
        rows = np.asarray(br.t_rw)
        T[rows] = st.T[rows[:, None], idx]
    O = np.empty((st.O.shape[0], m), dtype=F32)
    if br.o_w:
        rows = np.asarray(br.o_w)
        O[rows] = st.O[rows[:, None], idx]
    I = np.empty((st.I.shape[0], m), dtype=F32)
    if br.i_r:
        rows = np.asarray(br.i_r)
        I[rows] = st.I[rows[:, None], idx]
    sub = State(S, T, O, I, st.env, st.tracer, m, st.scratch)
    if st.lack is not None:
        sub.lack = st.lack[idx]
        sub.maxlack = int(sub.lack.max()) if m else 0
    if st.failed is not None:
        sub.failed = st.failed[idx]
    return sub


def _annotate(seq: Seq, cont: int) -> int:
    """Static facts of ``seq``: rows its instructions touch and, backward, the *reach*
    (slots below the top the rest of the function can read) at every branch point.
    ``cont`` is the reach after the sequence; returns the reach at its start."""
    t_r, t_w, o_w, i_r = set(), set(), set(), set()
    r = max(0, cont - seq.post)
    for ins in reversed(seq.code):
        if ins.kind != "op":
            ins.reach_after = r
            ins.reach_in = [_annotate(b, r) for b in ins.branches]
            r = 1 + max(ins.reach_in)
            rows = [set(), set(), set(), set()]
            for b in ins.branches:
                rows[0] |= set(b.t_rw)
                rows[1] |= set(b.t_w)
                rows[2] |= set(b.o_w)
                rows[3] |= set(b.i_r)
            ins.t_r, ins.t_w, ins.o_w, ins.i_r = (tuple(sorted(x)) for x in rows)
        else:
            r = max(ins.span, r - ins.net)
        r = max(0, r - ins.pre)
        t_r |= set(ins.t_r)
        t_w |= set(ins.t_w)
        o_w |= set(ins.o_w)
        i_r |= set(ins.i_r)
    if seq is not EMPTY:
        seq.t_rw = tuple(sorted(t_r | t_w))
        seq.t_w = tuple(sorted(t_w))
        seq.o_w = tuple(sorted(o_w))
        seq.i_r = tuple(sorted(i_r))
    return r


def _push(consts: np.ndarray):
    k = consts.size
    col = consts[:, None]

    def f(st, d):
        st.S[d:d + k] = col
        return d + k
    return f


def _fill(entries):
    """Write known values into slots: ``entries`` of (slots below the top - 1, value)."""
    if len(entries) == 1:
        k, v = entries[0]

        def f(st, d):
            st.S[d - 1 - k] = v
            return d
        return f

    def f(st, d):
        for k, v in entries:
            st.S[d - 1 - k] = v
        return d
    return f


def _temp_product(ra: int, rb: int):
    """``tget(a) tget(b) mul``: T[a] * T[b] (float32) pushed in one pass."""
    def f(st, d):
        np.multiply(st.T[ra], st.T[rb], out=st.S[d])
        return d + 1
    return f


def _temp_power(r: int, k: int):
    """``tget(a) 2 gama`` / ``tget(a) 3 gama``: x*x in float32 (exact as pow rounded), or
    x*x*x in double rounded to float32 (as :func:`.kernels.k_scalar_const`)."""
    if k == 2:
        def f(st, d):
            np.multiply(st.T[r], st.T[r], out=st.S[d])
            return d + 1
        return f

    def f(st, d):
        x = st.T[r].astype(np.float64)
        st.S[d] = (x * x * x).astype(F32)
        return d + 1
    return f


def _fill_temps(entries):
    def f(st, d):
        for row, v in entries:
            st.T[row] = v
        return d
    return f


class _Folder:
    """Compile ``program.ops`` for one environment binding, folding known values.

    The abstract stack ``stack`` lists the slots pushed since the last point where the
    stack became opaque (function start, or the merge after a per-pixel branch): each is
    ``None`` (a per-pixel value, in ``S``) or ``[value, written]`` (known; ``written``
    when the slot of ``S`` holds it). ``temps`` maps temporary rows to ``[value,
    written]`` for known rows (every row is a known 0 at the start of a pixel).
    """

    def __init__(self, program: Program, env):
        self.p = program
        self.env = env

    def compile(self) -> Seq:
        temps = {row: [F32(0.0), True] for row in range(self.p.trows)}
        seq = Seq()
        self.stack, self.temps, self.pending = [], temps, 0
        self._seq(seq, 0, len(self.p.ops))
        self._close(seq)
        return seq

    # -- emission -------------------------------------------------------------------

    def _emit(self, seq: Seq, ins: Instr) -> None:
        ins.pre = self.pending
        self.pending = 0
        code = seq.code
        # peephole: tget(a) tget(b) mul / prod(2), tget(a) 2 gama, tget(a) 3 gama become
        # one pass reading the temporary rows (the same float32 / double arithmetic)
        if ins.tag == ("mul2",) and ins.pre == 0 and len(code) >= 2 and code[-1].pre == 0 \
                and code[-1].tag[:1] == ("tget1",) and code[-2].tag[:1] == ("tget1",):
            ra, rb = code[-2].tag[1], code[-1].tag[1]
            fused = Instr(_temp_product(ra, rb), ins.desc, 0, 1, rows=((ra, rb), (), (), ()))
            fused.pre = code[-2].pre
            code[-2:] = [fused]
            return
        if ins.tag[:1] == ("power",) and ins.pre == 1 and code and code[-1].tag[:1] == ("tget1",):
            r = code[-1].tag[1]
            fused = Instr(_temp_power(r, ins.tag[1]), ins.desc, 0, 1, rows=((r,), (), (), ()))
            fused.pre = code[-1].pre
            code[-1] = fused
            return
        code.append(ins)

    def _close(self, seq: Seq) -> None:
        seq.post = self.pending
        self.pending = 0

    def _write(self, seq: Seq, k: int, skip: int = 0) -> None:
        """Make sure the ``k`` known slots below the top ``skip`` are written in ``S``."""
        entries = []
        for j in range(skip, min(skip + k, len(self.stack))):
            e = self.stack[-1 - j]
            if e is not None and not e[1]:
                entries.append((j, e[0]))
                e[1] = True
        if entries:
            self._emit(seq, Instr(_fill(entries), "fill", 0, 0,
                                  span=max(j for j, _ in entries) + 1))

    def _write_temps(self, seq: Seq, rows) -> None:
        entries = []
        for row in rows:
            e = self.temps.get(row)
            if e is not None and not e[1]:
                entries.append((row, e[0]))
                e[1] = True
        if entries:
            w = tuple(sorted(r for r, _ in entries))
            self._emit(seq, Instr(_fill_temps(entries), "fill", 0, 0, rows=((), w, (), ())))

    def _write_all(self, seq: Seq) -> None:
        self._write(seq, len(self.stack))
        self._write_temps(seq, list(self.temps))

    def _pop(self, k: int) -> None:
        del self.stack[max(0, len(self.stack) - k):]

    def _known(self, k: int):
        """Values of the top ``k`` slots (bottom first) when all are known, else None."""
        if k > len(self.stack):
            return None
        top = self.stack[len(self.stack) - k:]
        if any(e is None for e in top):
            return None
        return [e[0] for e in top]

    def _push_known(self, values) -> None:
        for v in values:
            self.stack.append([F32(v), False])
        self.pending += len(values)

    # -- the walk -----------------------------------------------------------------------

    def _seq(self, seq: Seq, start: int, n: int) -> None:
        ops = self.p.ops
        i = 0
        while i < n:
            op = ops[start + i]
            s = op.sig
            if s in ("if", "sel"):
                i = self._branch(seq, start, n, i)
                continue
            self._op(seq, op)
            i += 1

    def _op(self, seq: Seq, op: Op) -> None:
        p = self.p
        s = op.sig
        d = OPS[s]
        used, pushed = d.used(op, p.subs), d.pushed(op, p.subs)
        if s == "data":
            self._push_known([op.num])
            return
        if s == "env":
            v, ok = K.env_value(op.size, self.env)
            self._push_known([v, ok])
            return
        if s == "tget":
            rows = range(p.tbase[op.v1], p.tbase[op.v1] + op.v2 + 1)
            if all(r in self.temps for r in rows):
                self._push_known([self.temps[r][0] for r in rows])
                return
            self._write_temps(seq, rows)
        elif s in ("tput", "tsav"):
            rows = range(p.tbase[op.v1], p.tbase[op.v1] + op.v2 + 1)
            vals = self._known(used)
            if vals is not None:
                for r, v in zip(rows, vals):
                    self.temps[r] = [v, False]
                if s == "tput":
                    self._pop(used)
                    self.pending -= used
                return
            self._write(seq, used)
            for r in rows:
                self.temps.pop(r, None)
        elif d.fold and d.kernel is not None:
            vals = self._known(used)
            if vals is not None:
                self._pop(used)
                self._push_known(_evaluate(d.kernel(op, p), vals, pushed))
                self.pending -= used
                return
            if self._fused(seq, op, used):
                return
        self._write(seq, used)
        ins = p._instr(op)
        if s == "tget" and op.v2 == 0:
            ins.tag = ("tget1", p.tbase[op.v1])
        elif s in ("prod", "mul") and op.v1 == 0:
            ins.tag = ("mul2",)
        self._emit(seq, ins)
        self._pop(used)
        self.stack.extend([None] * pushed)

    def _fused(self, seq: Seq, op: Op, used: int) -> bool:
        """A scalar or arithmetic operation with one known operand: a kernel taking the
        constant as a scalar (its slots are never written)."""
        s = op.sig
        c = op.v1 + 1
        tag = ()
        if s in K.SCALAR_FUNCS:
            known = self._known(1)
            if known is None:
                return False
            self._write(seq, c, skip=1)          # the operand's own slot stays unwritten
            fn = K.k_scalar_const(s, c, known[0])
            if s == "gama" and c == 1 and known[0] in (F32(2.0), F32(3.0)):
                tag = ("power", int(known[0]))
        elif s in K.ARITH:
            upper, lower = self._known(c), None
            if upper is None:
                if len(self.stack) < 2 * c:
                    return False
                below = self.stack[len(self.stack) - 2 * c:len(self.stack) - c]
                if any(e is None for e in below):
                    return False
                lower = [e[0] for e in below]
                self._write(seq, c)
                fn = K.k_arith_const(s, c, lower, True)
            else:
                self._write(seq, c, skip=c)
                fn = K.k_arith_const(s, c, upper, False)
        else:
            return False
        ins = Instr(fn, op.describe(), used, OPS[s].pushed(op, self.p.subs) - used)
        ins.tag = tag
        self._emit(seq, ins)
        self._pop(used)
        self.stack.extend([None] * c)
        return True

    def _branch(self, seq: Seq, start: int, n: int, i: int) -> int:
        ops = self.p.ops
        op = ops[start + i]
        bodies, has_default, nxt = layout(ops, start, n, i)
        cond = self._known(1)
        if cond is not None:               # known condition: keep only the branch taken
            self._pop(1)
            self.pending -= 1
            k = int(_choice(op.sig, np.array([cond[0]], dtype=F32), len(bodies) - (
                1 if has_default else 0))[0])
            if k < len(bodies):
                a, m = bodies[k]
                self._seq(seq, a, m)
            return nxt
        self._write_all(seq)
        pre, self.pending = self.pending, 0
        entry_temps = {r: [v[0], True] for r, v in self.temps.items()}
        ends = []
        branches = []
        for a, m in bodies:
            self.stack, self.temps = [], {r: list(v) for r, v in entry_temps.items()}
            b = Seq()
            self._seq(b, a, m)
            self._write_all(b)
            self._close(b)
            branches.append(b)
            ends.append(self.temps)
        if not has_default:
            branches.append(EMPTY)
            ends.append(entry_temps)
        ins = Instr(None, op.sig, 1, -1, kind=op.sig, branches=branches)
        ins.pre = pre
        seq.code.append(ins)
        self.stack, self.pending = [], 0
        merged = {}
        for r, v in ends[0].items():
            if all(r in e and e[r][0].tobytes() == v[0].tobytes() for e in ends[1:]):
                merged[r] = [v[0], True]
        self.temps = merged
        return nxt


def _evaluate(fn, values, pushed: int) -> list:
    """Run a kernel on one pixel whose stack holds ``values``: the values it leaves."""
    u = len(values)
    S = np.zeros((max(u, pushed) + 2, 1), dtype=F32)
    S[:u, 0] = values
    st = State(S, np.zeros((0, 1), F32), np.zeros((0, 1), F32), np.zeros((0, 1), F32),
               None, None, 1)
    with np.errstate(all="ignore"):
        d = fn(st, u)
    return [F32(v) for v in S[:d, 0]]


def compile_program(ops: list[Op], n_in: int, n_out: int, subs, where: str) -> Program:
    """Validate and compile ``ops``.

    Parameters
    ----------
    ops : list of Op
        The parsed operations.
    n_in, n_out : int
        The element's channels.
    subs
        The element's sub-elements.
    where : str
        The profile's location, for errors.

    Returns
    -------
    Program
        The compiled function.

    Raises
    ------
    AppearError
        Invalid operations (:func:`~appear_cli.iccmax.calc.validate.validate_ops`).
    """
    info = validate_ops(ops, n_in, n_out, subs, where)
    return Program(ops, n_in, n_out, subs, info, where)
