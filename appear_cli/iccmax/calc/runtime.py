"""Compile a validated calculator function into block-wise array code, and run it.

The program is compiled once (:func:`compile_program`): each operation becomes a small
function over a block state whose stack is a float32 array of *slots* ``S[depth, pixels]``
(numexpr's idea: the validator bounds the depth, so every slot is a preallocated row and
the program is straight-line array code). Temporary memory ``T``, inputs ``I`` and outputs
``O`` are rows of the same kind; only the temporary indices the program uses are stored
(compacted intervals), so ``tget[65000]`` costs one row, not 65001.

Conditionals are masked selections: at ``if`` / ``sel`` the block is split by the
condition (when all pixels agree no split happens), each branch runs on its pixels, and the
results are scattered back. The reference allows branches that leave different stack
depths (it validates with the minimum and the maximum over the branches); when that happens
each group of pixels continues with its own depth to the end of the function.

Runs happen in blocks of at most ``block`` pixels (64k by default, fewer when the stack is
deep), so the working set stays in cache-sized pieces. A trace mode runs one pixel and
prints the stack after every operation in the reference's ``-debugcalc`` format (see
:mod:`appear_cli.iccmax.calc.trace`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from appear_cli.iccmax.calc import kernels as K
from appear_cli.iccmax.calc.ops import BINARY, SCALAR, SUB_TYPES, TRIPLE, UNARY, Op
from appear_cli.iccmax.calc.validate import Validated, validate_ops

F32 = np.float32
#: Default pixels per block.
BLOCK = 65536
#: Memory budget of one block's slots (bytes); the block shrinks for deep stacks.
BLOCK_BYTES = 96 * 1024 * 1024


class _Underflow(Exception):
    """A path left fewer values than an operation needs (possible only after branches that
    leave different depths); the reference then fails the pixel and outputs -1."""


@dataclass
class State:
    """Slots of one block of pixels."""

    S: np.ndarray            # stack slots (capacity, n)
    T: np.ndarray            # compacted temporary memory (rows, n)
    O: np.ndarray            # outputs (n_out, n)
    I: np.ndarray            # inputs (n_in, n), read only
    env: dict
    tracer: object = None
    n: int = 0
    scratch: object = None   # (rows, n) buffer for sub-element results, reused per block

    def take(self, idx: np.ndarray, depth: int) -> "State":
        S = np.empty((self.S.shape[0], idx.size), dtype=F32)
        S[:depth] = self.S[:depth][:, idx]
        return State(S, self.T[:, idx], self.O[:, idx], self.I[:, idx], self.env,
                     self.tracer, idx.size)

    def put(self, idx: np.ndarray, sub: "State", depth: int) -> None:
        if depth:
            self.S[:depth, idx] = sub.S[:depth]
        self.T[:, idx] = sub.T
        self.O[:, idx] = sub.O


@dataclass
class Instr:
    fn: object               # f(state, depth) -> depth, or None for control
    desc: str
    used: int
    kind: str = "op"         # op | if | sel
    branches: list = field(default_factory=list)
    default: object = None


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


class Program:
    """A compiled calculator function: ``run(I, env)`` maps inputs (n_in, n) to (n_out, n)."""

    def __init__(self, ops: list[Op], n_in: int, n_out: int, subs, info: Validated,
                 where: str, fuse: bool = True):
        self.ops = ops
        self.n_in = n_in
        self.n_out = n_out
        self.subs = subs
        self.where = where
        self.depth = max(info.max_depth, 1)
        self.tbase, self.trows = _temp_map(info.temp_ranges)
        rows = self.depth + self.trows + n_in + n_out
        self.block = int(max(256, min(BLOCK, BLOCK_BYTES // (4 * rows))))
        self.scratch_rows = 0        # rows of the sub-element result buffer (set by _op)
        self.fuse = fuse
        self.code = self._compile(0, len(ops), fuse)
        self._trace_code = None if fuse else self.code

    @property
    def trace_code(self) -> list:
        """The program without fused kernels (one trace line per operation), built on use."""
        if self._trace_code is None:
            self._trace_code = self._compile(0, len(self.ops), False)
        return self._trace_code

    # -- compilation ------------------------------------------------------------------

    def _compile(self, start: int, n: int, fuse: bool) -> list[Instr]:
        ops = self.ops
        out: list[Instr] = []
        i = 0
        while i < n:
            op = ops[start + i]
            s = op.sig
            if s == "data":
                j = i
                while j < n and ops[start + j].sig == "data":
                    j += 1
                consts = np.array([ops[start + k].num for k in range(i, j)], dtype=F32)
                nxt = ops[start + j] if j < n else None
                if fuse and nxt is not None and nxt.sig in ("gama", "sadd", "ssub", "smul", "sdiv"):
                    # constant operand of a scalar operation: fold it into the kernel
                    if consts.size > 1:
                        out.append(Instr(_push(consts[:-1]), "data", 0))
                    out.append(Instr(_scalar_const(nxt.sig, nxt.v1 + 1, consts[-1]),
                                     nxt.describe(), nxt.v1 + 1))
                    i = j + 1
                    continue
                out.append(Instr(_push(consts), "data", 0))
                i = j
                continue
            if s == "if":
                has_else = i + 1 < n and ops[start + i + 1].sig == "else"
                if has_else:
                    p = i + 2
                    t = self._compile(start + p, min(n - p, op.size), fuse)
                    p2 = p + op.size
                    f = self._compile(start + p2, min(max(n - p2, 0), ops[start + i + 1].size), fuse)
                    i += 2 + op.size + ops[start + i + 1].size
                else:
                    p = i + 1
                    t = self._compile(start + p, min(n - p, op.size), fuse)
                    f = []
                    i += 1 + op.size
                out.append(Instr(None, "if", 1, kind="if", branches=[t, f]))
                continue
            if s == "sel":
                k = 0
                while i + 1 + k < n and ops[start + i + 1 + k].sig == "case":
                    k += 1
                has_dflt = i + 1 + k < n and ops[start + i + 1 + k].sig == "dflt"
                heads = ops[start + i + 1: start + i + 1 + k + (1 if has_dflt else 0)]
                pos = i + 1 + len(heads)
                bodies = []
                for h in heads:
                    bodies.append(self._compile(start + pos, min(n - pos, h.size), fuse))
                    pos += h.size
                cases = bodies[:k]
                dflt = bodies[k] if has_dflt else None
                out.append(Instr(None, "sel", 1, kind="sel", branches=cases, default=dflt))
                i = pos
                continue
            out.append(Instr(self._op(op), op.describe(), op.args_used(self.subs)))
            i += 1
        return out

    def _op(self, op: Op):
        s, v1, v2 = op.sig, op.v1, op.v2
        if s == "in":
            a, c = v1, v2 + 1

            def f(st, d):
                st.S[d:d + c] = st.I[a:a + c]
                return d + c
            return f
        if s == "out":
            a, c = v1, v2 + 1

            def f(st, d):
                st.O[a:a + c] = st.S[d - c:d]
                return d - c
            return f
        if s in ("tget", "tput", "tsav"):
            a, c = self.tbase[v1], v2 + 1
            if s == "tget":
                def f(st, d):
                    st.S[d:d + c] = st.T[a:a + c]
                    return d + c
            elif s == "tput":
                def f(st, d):
                    st.T[a:a + c] = st.S[d - c:d]
                    return d - c
            else:
                def f(st, d):
                    st.T[a:a + c] = st.S[d - c:d]
                    return d
            return f
        if s == "env":
            sig = op.size
            from appear_cli.iccmax.calc.ops import env_signature
            true_sig, ndef_sig = env_signature("true"), env_signature("ndef")

            def f(st, d):
                if sig == true_sig:
                    v, ok = 1.0, 1.0
                elif sig == ndef_sig:
                    v, ok = 0.0, 0.0
                elif st.env is not None and sig in st.env:
                    v, ok = float(st.env[sig]), 1.0
                else:
                    v, ok = 0.0, 0.0
                st.S[d] = F32(v)
                st.S[d + 1] = F32(ok)
                return d + 2
            return f
        if s in SUB_TYPES:
            elem = self.subs[v1]
            ni, no = elem.n_in, elem.n_out

            into = getattr(elem, "apply_into", None)
            self.scratch_rows = max(self.scratch_rows, no if into else 0)

            def f(st, d):
                X = st.S[d - ni:d]
                if into is not None and st.scratch is not None:
                    y = into(X, st.scratch[:no])        # no fresh allocation per block
                else:
                    y = elem.apply_cf(X, st.env, st.tracer)
                st.S[d - ni:d - ni + no] = y
                return d - ni + no
            return f
        if s in ("pi", "+INF", "-INF", "NaN"):
            v = {"pi": F32(np.pi), "+INF": F32(np.inf), "-INF": F32(-np.inf),
                 "NaN": np.array([0x7FC00000], dtype=np.uint32).view(F32)[0]}[s]

            def f(st, d):
                st.S[d] = v
                return d + 1
            return f
        if s == "pop":
            c = v1 + 1
            return lambda st, d: d - c
        if s == "copy":
            c, t = v1 + 1, v2 + 1

            def f(st, d):
                src = st.S[d - c:d]
                for k in range(t):
                    st.S[d + k * c:d + (k + 1) * c] = src
                return d + c * t
            return f
        if s == "posd":
            c, t = v1 + 1, v2 + 1

            def f(st, d):
                st.S[d:d + t] = st.S[d - c]
                return d + t
            return f
        if s == "flip":
            c = v1 + 2

            def f(st, d):
                st.S[d - c:d] = st.S[d - c:d][::-1].copy()
                return d
            return f
        if s in ("rotl", "rotr"):
            c = v1 + 1
            pos = v2 + 1
            nxt = pos % c if s == "rotl" else (c - pos % c) % c
            order = [(j + nxt) % c for j in range(c)]

            def f(st, d):
                st.S[d - c:d] = st.S[d - c:d][order]
                return d
            return f
        if s == "tran":
            r, c = v1 + 1, v2 + 1
            perm = [j * c + k for k in range(c) for j in range(r)]

            def f(st, d):
                if r > 1 and c > 1:
                    st.S[d - r * c:d] = st.S[d - r * c:d][perm]
                return d
            return f
        if s == "solv":
            r, c = v1 + 1, v2 + 1
            used = r * c + r

            def f(st, d):
                base = d - used
                x, ok = K.solve(st.S[base:base + r * c], st.S[base + r * c:d], r, c)
                st.S[base:base + c] = x
                st.S[base + c] = ok
                return base + c + 1
            return f
        if s in ("sum", "prod"):
            c = v1 + 2
            ufunc = np.add if s == "sum" else np.multiply

            def f(st, d):
                acc = st.S[d - c]
                for j in range(1, c):
                    ufunc(acc, st.S[d - c + j], out=acc)
                return d - c + 1
            return f
        if s in ("min", "max"):
            c = v1 + 2
            lt = s == "min"

            def f(st, d):
                S = st.S
                if c == 2:
                    a, b = S[d - 2], S[d - 1]
                    S[d - 2] = np.where(a < b, a, b) if lt else np.where(a > b, a, b)
                else:
                    mv = S[d - c].copy()
                    for j in range(1, c):
                        x = S[d - c + j]
                        mv = np.where(x < mv, x, mv) if lt else np.where(x > mv, x, mv)
                    S[d - c] = mv
                return d - c + 1
            return f
        if s in ("and", "or"):
            c = v1 + 2
            is_and = s == "and"

            def f(st, d):
                # the reference breaks on s < 0.5 (and) / s >= 0.5 (or): NaN counts as true
                # for 'and' and as false for 'or'
                if is_and:
                    r = ~(st.S[d - c:d] < F32(0.5)).any(axis=0)
                else:
                    r = (st.S[d - c:d] >= F32(0.5)).any(axis=0)
                st.S[d - c] = r.astype(F32)
                return d - c + 1
            return f
        if s in ("add", "sub", "mul", "div"):
            c = v1 + 1
            ufunc = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "div": np.divide}[s]

            def f(st, d):
                lo = st.S[d - 2 * c:d - c]
                ufunc(lo, st.S[d - c:d], out=lo)
                return d - c
            return f
        if s in ("ctop", "ptoc"):
            c = v1 + 1
            fn = K.ctop if s == "ctop" else K.ptoc

            def f(st, d):
                a, b = fn(st.S[d - 2 * c:d - c], st.S[d - c:d])
                st.S[d - 2 * c:d - c] = a
                st.S[d - c:d] = b
                return d
            return f
        if s in BINARY:
            c = v1 + 1

            def f(st, d):
                st.S[d - 2 * c:d - c] = K.binary(s, st.S[d - 2 * c:d - c], st.S[d - c:d])
                return d - c
            return f
        if s in SCALAR:
            c = v1 + 1

            def f(st, d):
                st.S[d - c - 1:d - 1] = K.scalar(s, st.S[d - c - 1:d - 1], st.S[d - 1])
                return d - 1
            return f
        if s in UNARY:
            c = v1 + 1

            def f(st, d):
                st.S[d - c:d] = K.unary(s, st.S[d - c:d])
                return d
            return f
        if s in TRIPLE:
            c = v1 + 1
            fn = K.to_lab if s == "tLab" else K.to_xyz

            def f(st, d):
                S = st.S
                x, y, z = fn(S[d - 3 * c:d - 2 * c], S[d - 2 * c:d - c], S[d - c:d])
                S[d - 3 * c:d - 2 * c], S[d - 2 * c:d - c], S[d - c:d] = x, y, z
                return d
            return f
        raise AssertionError(f"no kernel for {s}")

    # -- running ----------------------------------------------------------------------

    def run(self, I: np.ndarray, env: dict | None = None, tracer=None,
            out: np.ndarray | None = None) -> np.ndarray:
        """Run on inputs ``I`` of shape (n_in, n) float32; returns (n_out, n) float32.

        ``out`` may be given, any (n_out, n) float32 view (for instance the transpose of a
        pixel-major result array, so outputs land in place without a transposing copy).
        """
        n = I.shape[1]
        if out is None:
            out = np.empty((self.n_out, n), dtype=F32)
        code = self.trace_code if tracer is not None else self.code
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
                           np.ascontiguousarray(I[:, a:b], dtype=F32), env, tracer, m,
                           W[:, :m] if W is not None else None)
                st.O[...] = 0.0
                if tracer is not None:
                    tracer.begin()
                self._run_guarded([[code, 0, None]], st, 0)
                if tracer is not None:
                    tracer.end()
        return out

    def _run_guarded(self, frames, st: State, d: int) -> None:
        try:
            self._run(frames, st, d)
        except _Underflow:
            st.O[:] = F32(-1.0)

    def _run(self, frames, st: State, d: int) -> int:
        tracer = st.tracer
        while frames:
            top = frames[-1]
            seq, pc = top[0], top[1]
            if pc >= len(seq):
                frames.pop()
                if top[2] is not None and tracer is not None:
                    tracer.op("End:", top[2], st.S[:d, 0])
                    tracer.blank()
                continue
            ins = seq[pc]
            top[1] = pc + 1
            if d < ins.used:
                raise _Underflow()
            if ins.kind == "op":
                d = ins.fn(st, d)
                if tracer is not None:
                    tracer.op("", ins.desc, st.S[:d, 0])
                continue
            if tracer is not None:
                tracer.op("Start:", ins.desc, st.S[:d, 0])
            v = st.S[d - 1]
            d -= 1
            if ins.kind == "if":
                choice = np.where(v >= F32(0.5), 0, 1)
                targets = ins.branches
            else:
                a = v.astype(np.float64)
                sel = np.where(a >= 0.0, K.to_int(a + 0.5), K.to_int(a - 0.5))
                ncase = len(ins.branches)
                choice = np.where((sel >= 0) & (sel < ncase), sel, ncase).astype(np.int64)
                targets = list(ins.branches) + [ins.default if ins.default is not None else []]
            first = int(choice[0])
            if st.n == 1 or bool((choice == first).all()):
                frames.append([targets[first], 0, ins.desc])
                continue
            # pixels disagree: run each branch on its own pixels (masked selection)
            groups = []
            for k in np.unique(choice):
                idx = np.flatnonzero(choice == k)
                sub = st.take(idx, d)
                try:
                    dk = self._run([[targets[int(k)], 0, None]], sub, d)
                except _Underflow:
                    sub.O[:] = F32(-1.0)
                    dk = None
                groups.append((idx, sub, dk))
            depths = {g[2] for g in groups}
            if len(depths) == 1 and None not in depths:
                dk = depths.pop()
                for idx, sub, _ in groups:
                    st.put(idx, sub, dk)
                d = dk
                continue
            # branches left different depths: each group finishes the function on its own
            for idx, sub, dk in groups:
                if dk is not None:
                    rest = [[f[0], f[1], f[2]] for f in frames]
                    try:
                        self._run(rest, sub, dk)
                    except _Underflow:
                        sub.O[:] = F32(-1.0)
                st.O[:, idx] = sub.O
            return d
        return d


def _push(consts: np.ndarray):
    k = consts.size
    col = consts[:, None]

    def f(st, d):
        st.S[d:d + k] = col
        return d + k
    return f


def _scalar_const(sig: str, c: int, p: np.float32):
    """``<p> gama(c)`` and friends with the constant folded in (fast paths for x^2, x^3)."""
    p = F32(p)

    def f(st, d):
        lo = st.S[d - c:d]
        if sig == "gama":
            if p == F32(2.0):
                np.multiply(lo, lo, out=lo)
            elif p == F32(1.0):
                pass
            elif p == F32(3.0):
                x = lo.astype(np.float64)
                lo[...] = (x * x * x).astype(F32)
            else:
                lo[...] = np.power(lo.astype(np.float64), float(p)).astype(F32)
        elif sig == "sadd":
            np.add(lo, p, out=lo)
        elif sig == "ssub":
            np.subtract(lo, p, out=lo)
        elif sig == "smul":
            np.multiply(lo, p, out=lo)
        else:
            np.divide(lo, p, out=lo)
        return d
    return f


def compile_program(ops: list[Op], n_in: int, n_out: int, subs, where: str) -> Program:
    """Validate and compile ``ops`` (raises :class:`AppearError` when invalid)."""
    info = validate_ops(ops, n_in, n_out, subs, where)
    return Program(ops, n_in, n_out, subs, info, where)
