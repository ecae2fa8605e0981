"""Benchmark of the calculator engine, every figure a ratio measured in the same run
(interleaved, best of ``--repeat``; the machine is shared: the load is printed).

1. The seed's Listing B.2 (third-order polynomial spectral estimation, 3 inputs -> 20
   polynomial terms -> matrix -> 36 outputs) as a calculator program, against a
   hand-written blocked-numpy version of the same arithmetic (the "numpy floor").
   Target: within 1.5x of the floor.
2. A PCA-style calculator with three matrix sub-elements (3 -> 3 -> 3 -> 36), against the
   same three matrix products in numpy.
3. Constant folding over the environment: the MVIS Ward program of
   ``fixtures/golden/mvis-ward.xml`` with tI = 30, tR = 10, specialised (cos / tan of the
   angles computed once) against the unspecialised program; bit-identical.
4. Divergent branches (issue #13): 16 consecutive ``if`` s leaving different stack depths,
   then 300 operations, on 256 x 256 pixels, against the same 300 operations without the
   ``if`` s and against ``if`` / ``else`` leaving the same depth. Target: at most 2x.
5. ``--blocks``: pixels per block for each program (the runtime's ``BLOCK``).

    python benchmarks/bench_calc.py            # 1 M pixels for 1-3
    python benchmarks/bench_calc.py --full     # 4 M pixels, the issue's size
    python benchmarks/bench_calc.py --blocks   # also the block-size sweep
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from appear_cli.iccmax.mpe import parse_element          # noqa: E402
from appear_cli.iccmax.xmlsafe import parse_xml_string   # noqa: E402

F = np.float32
N_OUT = 36
#: Listing B.2's macro: the 20 terms of the third-order polynomial (seed, Table 2.1 order).
POLY3 = """
  1
  tget(0,1)
  tget(1,1)
  tget(2,1)
  tget(0,1) 2 gama(1)
  tget(1,1) 2 gama(1)
  tget(2,1) 2 gama(1)
  tget(0,1) tget(1,1) prod(2)
  tget(0,1) tget(2,1) prod(2)
  tget(1,1) tget(2,1) prod(2)
  tget(0,1) 3 gama(1)
  tget(1,1) 3 gama(1)
  tget(2,1) 3 gama(1)
  tget(0,1) 2 gama(1) tget(1,1) prod(2)
  tget(0,1) 2 gama(1) tget(2,1) prod(2)
  tget(1,1) 2 gama(1) tget(0,1) prod(2)
  tget(2,1) 2 gama(1) tget(0,1) prod(2)
  tget(1,1) 2 gama(1) tget(2,1) prod(2)
  tget(2,1) 2 gama(1) tget(1,1) prod(2)
  tget(0,1) tget(1,1) tget(2,1) prod(3)
"""


def listing_b2(M: np.ndarray) -> str:
    rows = "\n".join(" ".join(repr(float(v)) for v in row) for row in M)
    return f"""<CalculatorElement InputChannels="3" OutputChannels="{N_OUT}">
  <Macros><Macro Name="Poly3Expansion">{POLY3}</Macro></Macros>
  <SubElements>
    <MatrixElement Name="M" InputChannels="20" OutputChannels="{N_OUT}"><MatrixData>{rows}</MatrixData></MatrixElement>
  </SubElements>
  <MainFunction>{{
    in(0,3)
    tput(2,1) tput(1,1) tput(0,1)
    call{{Poly3Expansion}}
    mtx{{M}}
    out(0,{N_OUT})
  }}</MainFunction>
</CalculatorElement>"""


def numpy_floor(xyz: np.ndarray, M: np.ndarray, block: int = 65536) -> np.ndarray:
    """The same arithmetic written by hand with numpy, in blocks of 64k pixels."""
    out = np.empty((xyz.shape[0], N_OUT), dtype=F)
    M32 = M.astype(F)
    for a in range(0, xyz.shape[0], block):
        b = min(a + block, xyz.shape[0])
        X, Y, Z = (np.ascontiguousarray(xyz[a:b, k]) for k in range(3))
        X2, Y2, Z2 = X * X, Y * Y, Z * Z
        T = np.stack([np.ones_like(X), X, Y, Z, X2, Y2, Z2, X * Y, X * Z, Y * Z,
                      X2 * X, Y2 * Y, Z2 * Z, X2 * Y, X2 * Z, Y2 * X, Z2 * X, Y2 * Z, Z2 * Y,
                      X * Y * Z], axis=1)
        np.matmul(T, M32.T, out=out[a:b])
    return out


def timed(fn, repeat: int):
    best = float("inf")
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


ROOT = Path(__file__).resolve().parent.parent


def pca_calculator(rng) -> tuple[str, list]:
    """A calculator with three matrix sub-elements: XYZ / white, the inverse of the PCA
    system, the basis with the mean as offset (3 -> 3 -> 3 -> 36)."""
    W = np.diag(1.0 / np.array([0.9642, 1.0, 0.8249]))
    A = rng.normal(size=(3, 3)) + 3 * np.eye(3)
    V = rng.normal(scale=0.2, size=(N_OUT, 3))
    mean = rng.uniform(0.2, 0.6, size=N_OUT)

    def mtx(M, off=None):
        rows = "\n".join(" ".join(repr(float(v)) for v in row) for row in M)
        o = f"<ConstantData>{' '.join(repr(float(v)) for v in off)}</ConstantData>" if off is not None else ""
        return (f'<MatrixElement InputChannels="{M.shape[1]}" OutputChannels="{M.shape[0]}">'
                f"<MatrixData>{rows}</MatrixData>{o}</MatrixElement>")

    xml = (f'<CalculatorElement InputChannels="3" OutputChannels="{N_OUT}"><SubElements>'
           f"{mtx(W)}{mtx(np.linalg.inv(A))}{mtx(V, mean)}</SubElements>"
           f"<MainFunction>{{ in(0,3) mtx(0) mtx(1) mtx(2) out(0,{N_OUT}) }}</MainFunction>"
           "</CalculatorElement>")
    return xml, [W, np.linalg.inv(A), V, mean]


def pca_floor(xyz, mats, block: int = 65536) -> np.ndarray:
    W, Ai, V, mean = (m.astype(F) for m in mats)
    out = np.empty((xyz.shape[0], N_OUT), dtype=F)
    for a in range(0, xyz.shape[0], block):
        b = min(a + block, xyz.shape[0])
        np.matmul(xyz[a:b] @ W.T @ Ai.T, V.T, out=out[a:b])
        out[a:b] += mean
    return out


def mvis_ward():
    from appear_cli.iccmax.xmlsafe import parse_xml_file
    node = parse_xml_file(ROOT / "fixtures" / "golden" / "mvis-ward.xml").find(
        ".//CalculatorElement")
    return parse_element(node, ROOT / "fixtures" / "golden")


def unfolded(program):
    """The same program compiled without folding (what the runtime ran before)."""
    from appear_cli.iccmax.calc.runtime import Program
    from appear_cli.iccmax.calc.validate import validate_ops
    info = validate_ops(program.ops, program.n_in, program.n_out, program.subs, "")
    return Program(program.ops, program.n_in, program.n_out, program.subs, info, "", fuse=False)


def divergent_programs() -> dict:
    """16 ifs leaving different depths then 300 operations; the same without the ifs; the
    same with if / else leaving the same depth."""
    from appear_cli.iccmax.mpe.calculator import calculator_from_text
    tail = "in(0) " + " ".join(["in(1) add sin"] * 100) + " out(0)"
    div = " ".join(f"in({k % 3}) {0.05 + 0.05 * k:.2f} gt if {{ {k} }}" for k in range(16))
    same = " ".join(f"in({k % 3}) {0.05 + 0.05 * k:.2f} gt if {{ {k} }} else {{ {k + 1} }}"
                    for k in range(16))
    return {name: calculator_from_text(f"{{ {body} {tail} }}", 3, 1)
            for name, body in (("without ifs", ""), ("same depths", same),
                               ("different depths", div))}


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def best_interleaved(fns: dict, repeat: int) -> dict:
    best = {k: float("inf") for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="4 M pixels (default 1 M)")
    ap.add_argument("--pixels", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--blocks", action="store_true", help="also sweep the block size")
    args = ap.parse_args(argv)
    n = args.pixels or (4_000_000 if args.full else 1_000_000)
    rng = np.random.default_rng(20240513)               # fixed, reported seed
    M = rng.normal(scale=0.2, size=(N_OUT, 20))
    xyz = rng.uniform(0.0, 1.0, size=(n, 3)).astype(F)

    t0 = time.perf_counter()
    elem = parse_element(parse_xml_string(listing_b2(M)), ".")
    t_compile = time.perf_counter() - t0
    # interleaved runs, best of each: the machine is shared and noisy
    t_engine = t_floor = float("inf")
    paired = []
    for _ in range(args.repeat):
        te, y_engine = timed(lambda: elem.apply(xyz), 1)
        tf, y_floor = timed(lambda: numpy_floor(xyz, M), 1)
        t_engine, t_floor = min(t_engine, te), min(t_floor, tf)
        paired.append(te / tf)
    diff = float(np.max(np.abs(y_engine - y_floor)))

    print(f"Listing B.2 polynomial, {n} pixels, 3 -> {N_OUT} channels, seed 20240513")
    print(f"  compile once           {1e3 * t_compile:8.1f} ms ({len(elem.ops)} operations)")
    print(f"  calculator engine      {n / t_engine / 1e6:8.2f} Mpx/s  ({t_engine:.3f} s)")
    print(f"  numpy floor (blocked)  {n / t_floor / 1e6:8.2f} Mpx/s  ({t_floor:.3f} s)")
    print(f"  ratio engine/floor     {t_engine / t_floor:8.2f} x   (best of each; target <= 1.5)")
    print(f"  median paired ratio    {float(np.median(paired)):8.2f} x   ({len(paired)} interleaved pairs)")
    print(f"  max |engine - floor|   {diff:.2e}")
    print(f"  ({load()})")

    # 2. PCA calculator with three matrix sub-elements
    xml, mats = pca_calculator(rng)
    pca = parse_element(parse_xml_string(xml), ".")
    t = best_interleaved({"engine": lambda: pca.apply(xyz), "floor": lambda: pca_floor(xyz, mats)},
                         args.repeat)
    print(f"PCA calculator, three matrix sub-elements, {n} pixels, 3 -> {N_OUT}")
    print(f"  calculator engine      {n / t['engine'] / 1e6:8.2f} Mpx/s")
    print(f"  numpy floor            {n / t['floor'] / 1e6:8.2f} Mpx/s")
    print(f"  ratio engine/floor     {t['engine'] / t['floor']:8.2f} x   ({load()})")

    # 3. constant folding over the environment (MVIS Ward, tI = 30, tR = 10)
    from appear_cli.iccmax.mpe.base import env_table
    ward = mvis_ward()
    env = env_table({"tI": 30.0, "tR": 10.0})
    plain = unfolded(ward.program)
    m = min(n, 1_000_000)
    X5 = np.ascontiguousarray(rng.uniform(0.0, 1.0, size=(5, m)).astype(F))
    same_bits = np.array_equal(ward.program.run(X5, env).view(np.uint32),
                               plain.run(X5, env).view(np.uint32))
    t = best_interleaved({"folded": lambda: ward.program.run(X5, env),
                          "unfolded": lambda: plain.run(X5, env)}, args.repeat)
    print(f"MVIS Ward (fixtures/golden/mvis-ward.xml), tI=30 tR=10, {m} pixels, 5 -> 3")
    print(f"  folded over env        {m / t['folded'] / 1e6:8.2f} Mpx/s")
    print(f"  unfolded               {m / t['unfolded'] / 1e6:8.2f} Mpx/s")
    print(f"  speed-up               {t['unfolded'] / t['folded']:8.2f} x   bit-identical: "
          f"{same_bits}   ({load()})")

    # 4. divergent branches
    progs = divergent_programs()
    xd = rng.uniform(0.0, 1.0, size=(256 * 256, 3)).astype(F)
    t = best_interleaved({k: (lambda e=e: e.apply(xd)) for k, e in progs.items()}, args.repeat)
    base = t["without ifs"]
    print("Divergent branches: 16 ifs then 300 operations, 256 x 256 pixels")
    for k, v in t.items():
        print(f"  {k:18s}     {v:8.3f} s   {v / base:6.2f} x   (target <= 2 for different depths)")
    print(f"  ({load()})")

    # 5. block sizes
    if args.blocks:
        import appear_cli.iccmax.calc.runtime as R
        progs = {"B.2 polynomial": (elem.program, np.ascontiguousarray(xyz.T), None),
                 "PCA 3 matrices": (pca.program, np.ascontiguousarray(xyz.T), None),
                 "MVIS Ward": (ward.program, X5, env)}
        sizes = (1024, 2048, 4096, 8192, 16384, 65536)
        print(f"Block sizes (pixels per block; default {R.BLOCK}): Mpx/s")
        print("  " + " " * 16 + "".join(f"{b:>9d}" for b in sizes))
        for name, (prog, X, e) in progs.items():
            saved = prog.block
            row = []
            for b in sizes:
                prog.block = b
                tb = best_interleaved({"x": lambda: prog.run(X, e)}, args.repeat)["x"]
                row.append(X.shape[1] / tb / 1e6)
            prog.block = saved
            print(f"  {name:16s}" + "".join(f"{v:9.2f}" for v in row))
        print(f"  ({load()})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
