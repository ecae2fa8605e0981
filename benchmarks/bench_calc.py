"""Benchmark of the calculator engine: the seed's Listing B.2 (third-order polynomial
spectral estimation, 3 inputs -> 20 polynomial terms -> matrix -> 36 outputs) as a
calculator program, against a hand-written blocked-numpy version of the same arithmetic
measured in the same run (the "numpy floor"). Target: within 1.5x of the floor.

    python benchmarks/bench_calc.py            # 1 M pixels
    python benchmarks/bench_calc.py --full     # 4 M pixels, the issue's size
"""

from __future__ import annotations

import argparse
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="4 M pixels (default 1 M)")
    ap.add_argument("--pixels", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=5)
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
