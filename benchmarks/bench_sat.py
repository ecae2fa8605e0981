"""Benchmark of ``compare-sat``: all 20 ordered pairs of the 5 evaluation illuminants, all methods,
1,269 samples (the UEF Munsell set when ``../shared`` is present, else 1,269 smooth synthetic
reflectances), 5-fold for the spectral-estimation SATs.

Prints seconds per method and for the whole run, and ratios against a baseline measured in the
same run: the bare colorimetry of the protocol (XYZ under every illuminant and the Delta E00 of
every pair, no transform). ``--full`` repeats the whole run three times and reports the best.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from appear_cli.colorimetry import DEFAULT_GRID, EVALUATION_ILLUMINANTS, delta_e_xyz, reflectance_to_xyz, white_xyz  # noqa: E402
from appear_cli.io.spectra import SpectralSet, read_spectra  # noqa: E402
from appear_cli.sat import DEFAULT_METHODS, compare_sat  # noqa: E402

MUNSELL = ROOT.parent / "shared" / "data" / "spectra" / "munsell_uef_matt" / "munsell_uef_matt_1269_380-780_5nm.csv"


def samples(n: int = 1269) -> SpectralSet:
    if MUNSELL.is_file():
        return read_spectra(MUNSELL)
    wl = DEFAULT_GRID.wavelengths
    rng = np.random.default_rng(0)
    centres, widths = rng.uniform(380, 730, (n, 2)), rng.uniform(30, 120, (n, 2))
    R = 0.05 + 0.85 * np.clip(sum(rng.uniform(0.2, 1.0, (n, 1)) * np.exp(-0.5 * ((wl - centres[:, [i]])
                                                                            / widths[:, [i]]) ** 2)
                                  for i in range(2)), 0, 1)
    return SpectralSet(names=[str(i) for i in range(n)], reflectance=R, grid=DEFAULT_GRID, source="synthetic")


def baseline(sset) -> float:
    t = time.perf_counter()
    xyz = {i: reflectance_to_xyz(sset.reflectance, sset.grid, i) for i in EVALUATION_ILLUMINANTS}
    for s in EVALUATION_ILLUMINANTS:
        for d in EVALUATION_ILLUMINANTS:
            if s != d:
                delta_e_xyz(xyz[s], xyz[d], white_xyz(d), "de00")
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="three repetitions, best time")
    args = ap.parse_args()
    sset = samples()
    reps = 3 if args.full else 1
    compare_sat(sset, pairs="A:D65", methods="cat02")  # warm caches (weighting matrices, imports)
    base = min(baseline(sset) for _ in range(reps))
    print(f"samples: {sset.reflectance.shape[0]} ({sset.source}), pairs: 20, methods: {len(DEFAULT_METHODS)}")
    print(f"baseline (XYZ + Delta E00 of all pairs, no transform): {base:.3f} s")
    for m in DEFAULT_METHODS:
        t = time.perf_counter()
        compare_sat(sset, methods=m)
        dt = time.perf_counter() - t
        print(f"  {m:<12} {dt:7.3f} s   {dt / base:7.1f} x baseline")
    best = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        compare_sat(sset, methods="all")
        best = min(best, time.perf_counter() - t)
    print(f"compare-sat, all pairs and methods: {best:.2f} s  ({best / base:.1f} x baseline)")


if __name__ == "__main__":
    main()
