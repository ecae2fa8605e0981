"""Benchmark of spectral estimation: predict N XYZ with poly3 and wpi (trained on 1,617 samples),
and the whole Test 1 (5-fold) on 1,617 samples for every method.

Training data: APTEC PC11 (1,617 patches) when ``../shared`` is present, else 1,617 smooth
synthetic reflectances. Prints samples per second and ratios against plain numpy matrix
products of the same sizes measured in the same run:

* ``affine``: ``(N, 3) @ (3, 36)`` (what an affine estimator costs at least);
* ``poly3``: ``(N, 20) @ (20, 36)`` (the polynomial's own product);
* ``wpi``: ``(N, 1617) @ (1617, 36)`` (one product over the training set, the floor of any
  method that weights every training sample per test sample).

Default N = 100,000 (the machine is shared); ``--full`` uses the issue's N = 1,000,000.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from appear_cli.colorimetry import DEFAULT_GRID, weighting_matrix  # noqa: E402
from appear_cli.io.spectra import SpectralSet, read_spectra  # noqa: E402
from appear_cli.spectral import METHOD_ORDER, fit_estimator  # noqa: E402
from appear_cli.spectral.evaluation import evaluate  # noqa: E402

PC11 = ROOT.parent / "shared" / "data" / "spectra" / "aptec_pc10_pc11" / "APTEC_PC11_CCNB_2023_v1_Spectral.txt"


def training(n: int = 1617) -> SpectralSet:
    if PC11.is_file():
        return read_spectra(PC11)
    wl = DEFAULT_GRID.wavelengths
    rng = np.random.default_rng(0)
    R = np.clip(0.45 + sum(rng.normal(0, 0.12, (n, 1)) * np.cos(k * np.pi * (wl - 380) / 350) for k in range(6)),
                0.02, 0.95)
    return SpectralSet(names=[str(i) for i in range(n)], reflectance=R, grid=DEFAULT_GRID, source="synthetic")


def best(fn, reps: int) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="N = 1,000,000 (the issue's size)")
    ap.add_argument("-n", type=int, default=None, help="number of XYZ to predict")
    args = ap.parse_args()
    n = args.n or (1_000_000 if args.full else 100_000)
    sset = training()
    N_tr = len(sset)
    W = weighting_matrix(sset.grid, "D50", "2")
    xyz_tr = sset.reflectance @ W
    rng = np.random.default_rng(1)
    xyz = xyz_tr[rng.integers(0, N_tr, n)] * rng.uniform(0.9, 1.1, (n, 1))
    nb = sset.grid.n
    print(f"training: {N_tr} samples ({sset.source}); predicting {n:,} XYZ")

    a3, b3 = rng.random((n, 3)), rng.random((3, nb))
    a20, b20 = rng.random((n, 20)), rng.random((20, nb))
    t_affine = best(lambda: a3 @ b3, 3)
    t_poly_mm = best(lambda: a20 @ b20, 3)
    m_small = min(n, 100_000)
    aw, bw = rng.random((m_small, N_tr)), rng.random((N_tr, nb))
    t_wpi_mm = best(lambda: aw @ bw, 2) * (n / m_small)
    print(f"baselines: (N,3)@(3,{nb}) {t_affine:.4f} s; (N,20)@(20,{nb}) {t_poly_mm:.4f} s; "
          f"(N,{N_tr})@({N_tr},{nb}) {t_wpi_mm:.3f} s")

    for method, base, label in (("poly3", t_poly_mm, "poly3 product"), ("wpi", t_wpi_mm, "training-set product")):
        est = fit_estimator(method, sset)
        est.predict(xyz[:1000])
        t = best(lambda: est.predict(xyz), 1 if method == "wpi" else 3)
        print(f"predict {method:5s}: {t:8.3f} s  {n / t:12,.0f} samples/s  x{t / t_affine:8.1f} affine product  "
              f"x{t / base:6.2f} {label}")

    evaluate(sset, None, 5, ["pi"], seed=0)  # warm caches
    a, b = rng.random((N_tr, 3)), rng.random((3, nb))
    t_mm = best(lambda: a @ b, 20)
    total = 0.0
    print(f"Test 1 (5-fold, {N_tr} samples, 5 illuminants, all metrics); baseline ({N_tr},3)@(3,{nb}) "
          f"{t_mm * 1e6:.1f} us:")
    t_pi = None
    for m in METHOD_ORDER:
        t = best(lambda: evaluate(sset, None, 5, [m], seed=0), 1)
        total += t
        t_pi = t_pi or t
        print(f"  {m:9s} {t:7.3f} s  {N_tr / t:10,.0f} samples/s  x{t / t_pi:6.2f} pi  x{t / t_mm:10,.0f} product")
    print(f"  all methods {total:.3f} s  x{total / t_mm:,.0f} product")


if __name__ == "__main__":
    main()
