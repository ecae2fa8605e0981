"""Benchmark of the BRDF area: fitting time per sample and model evaluation speed.

1. Fitting: synthetic samples (noiseless) on the seed's geometry grid (92 geometries after
   removing the shadowed ones) per model: the W, C and K primaries with ``--starts 1`` by default
   (``--full``: all 8 primaries and the 9 test mixtures with 3 starts, as ``appear fit-brdf``
   runs). Printed: mean and largest seconds per sample, mean evaluations (projected-stage
   residuals and objective evaluations), the worst mean and worst largest dE00 reached, and the
   ratio of the mean time to Ward's measured in the same run.
2. Evaluation: ``model.evaluate`` of each of the six models over N pixels with per-pixel
   parameters and normals and one light/view pair, in Mpx/s, against a plain numpy formula of
   the same model (whole-array expressions, no blocking) in the same run: best of 5 interleaved
   runs each, the ratio numpy time / our time (above 1: ours is faster) and the largest
   relative difference between the two. Default N = 500 000 (``--full``: the issue's 4 000 000).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _angles(N, L, V):
    """cos(theta_i), cos(theta_r), cos(theta_h) and V.H of each pixel (plain numpy)."""
    H = (L + V) / np.linalg.norm(L + V)
    return N @ L, N @ V, N @ H, V @ H


def _lit(ci, cr, rf):
    """The reflectance where both light and view are above the surface, else 0."""
    return np.where(((ci > 1e-6) & (cr > 1e-6))[:, None], rf, 0.0)


def _beckmann(ch, m):
    """The Beckmann distribution of the Cook-Torrance models (without its 1/pi)."""
    m2 = m ** 2
    return np.exp(-(1 - ch ** 2) / ch ** 2 / m2) / (m2 * ch ** 4)


def _shadowing(ci, cr, ch, vh):
    """The Cook-Torrance geometric attenuation."""
    return np.minimum(1, np.minimum(2 * ch * cr / vh, 2 * ch * ci / vh))


def _schlick(P, vh):
    """The Fresnel term of ct7 / ct9 (F0 and exponent in parameters 5 and 6)."""
    return P[:, 5] + (1 - P[:, 5]) * (1 - vh) ** P[:, 6]


def _plain_ward(P, N, L, V, W):
    ci, cr, ch, _ = _angles(N, L, V)
    tan2 = (1 - ch ** 2) / ch ** 2
    m2 = P[:, 4] ** 2
    spec = P[:, 3] * np.exp(-tan2 / m2) / (4 * m2 * np.sqrt(ci * cr))
    return _lit(ci, cr, P[:, :3] + spec[:, None] * W)


def _plain_ct5(P, N, L, V, W):
    ci, cr, ch, vh = _angles(N, L, V)
    ks = P[:, 3]
    spec = ks * _beckmann(ch, P[:, 4]) * _shadowing(ci, cr, ch, vh) / (ci * cr)
    return _lit(ci, cr, (1 - ks)[:, None] * P[:, :3] + spec[:, None] * W)


def _plain_ct7(P, N, L, V, W):
    ci, cr, ch, vh = _angles(N, L, V)
    ks = P[:, 3]
    spec = ks * _schlick(P, vh) * _beckmann(ch, P[:, 4]) * _shadowing(ci, cr, ch, vh) / (ci * cr)
    return _lit(ci, cr, (1 - ks)[:, None] * P[:, :3] + spec[:, None] * W)


def _plain_ct9(P, N, L, V, W):
    ci, cr, ch, vh = _angles(N, L, V)
    ks, ks2 = P[:, 3], P[:, 7]
    lobes = ks * _beckmann(ch, P[:, 4]) + ks2 * _beckmann(ch, P[:, 8])
    spec = _schlick(P, vh) * _shadowing(ci, cr, ch, vh) * lobes / (ci * cr)
    return _lit(ci, cr, ((1 - ks) * (1 - ks2))[:, None] * P[:, :3] + spec[:, None] * W)


def _plain_blinn_phong(P, N, L, V, W):
    ci, cr, ch, _ = _angles(N, L, V)
    return _lit(ci, cr, P[:, :3] + (np.pi * P[:, 3] * ch ** P[:, 4])[:, None] * W)


def _plain_lafortune(P, N, L, V, W):
    ci, cr = N @ L, N @ V
    cxy, cz, n = P[:, 4], P[:, 5], P[:, 6]
    s = cxy * (L @ V - ci * cr) + cz * ci * cr   # Cxy (Lx Vx + Ly Vy) + Cz Lz Vz in the frame of N
    ratio = np.maximum(s, 0) / np.maximum(np.abs(cxy), np.abs(cz))
    return _lit(ci, cr, P[:, :3] + (P[:, 3] * 0.5 * (n + 2) * ratio ** n)[:, None] * W)


#: Per-model parameters of the evaluation benchmark beyond Rd (uniform ranges; n, m on a log scale
#: would not change the timing).
_EVAL_EXTRA = {
    "ward": ((0.01, 0.1), (0.05, 0.3)),
    "ct5": ((0.01, 0.1), (0.05, 0.3)),
    "ct7": ((0.01, 0.1), (0.05, 0.3), (0.02, 0.9), (2.0, 8.0)),
    "ct9": ((0.01, 0.1), (0.05, 0.3), (0.02, 0.9), (2.0, 8.0), (0.005, 0.05), (0.3, 0.6)),
    "blinn-phong": ((0.1, 5.0), (10.0, 500.0)),
    "lafortune": ((0.01, 0.1), (-1.0, -0.7), (0.7, 1.0), (10.0, 500.0)),
}
_PLAIN = {"ward": _plain_ward, "ct5": _plain_ct5, "ct7": _plain_ct7, "ct9": _plain_ct9,
          "blinn-phong": _plain_blinn_phong, "lafortune": _plain_lafortune}


def bench_fit(full: bool) -> None:
    from appear_cli import colorimetry
    from appear_cli.brdf import synthetic
    from appear_cli.brdf.fit import fit_sample
    from appear_cli.brdf.geometry import inplane_vectors
    from appear_cli.brdf.models import MODELS

    white = colorimetry.white_xyz("D65", "10")
    starts = 3 if full else 1
    mixtures = synthetic.TEST_MIXTURES if full else None
    names = None if full else ("W", "C", "K")
    print(f"fitting synthetic samples (noiseless, 92 geometries), starts={starts}")
    print(f"{'model':<12} {'n':>3} {'s/sample':>9} {'max s':>7} {'evals':>7} {'worst mean dE00':>16} "
          f"{'worst max dE00':>15} {'x ward':>7}")
    base = None
    for name in MODELS:
        ss = synthetic.generate(name, mixtures, include_primaries=True)
        picks = [k for k, n in enumerate(ss.names) if names is None or n in names]
        times, evals, objs, maxes = [], [], [], []
        for k in picks:
            rows = ss.sample_index == k
            L, V = inplane_vectors(ss.theta_i[rows], ss.theta_r[rows])
            t0 = time.perf_counter()
            r = fit_sample(name, L, V, ss.xyz[rows], white, starts=starts)
            times.append(time.perf_counter() - t0)
            evals.append(r.evaluations)
            objs.append(r.objective)
            maxes.append(float(r.de00.max()))
        dt = float(np.mean(times))
        base = dt if base is None else base
        print(f"{name:<12} {len(picks):3d} {dt:9.2f} {max(times):7.2f} {int(np.mean(evals)):7d} "
              f"{max(objs):16.2e} {max(maxes):15.2e} {dt / base:7.2f}")


def bench_eval(n: int) -> None:
    from appear_cli.brdf.models import get_model

    rng = np.random.default_rng(0)
    Rd = rng.uniform(0.1, 0.9, (n, 3))
    N = rng.normal(0, 0.15, (n, 3))
    N[:, 2] = 1.0
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    L = np.array([-np.sin(0.6), 0.0, np.cos(0.6)])
    V = np.array([0.0, 0.0, 1.0])
    W = np.array([0.9504, 1.0, 1.0888])
    print(f"model evaluation, {n} pixels (per-pixel parameters and normals), best of 5; "
          "ratio = numpy time / our time")
    print(f"{'model':<12} {'ours Mpx/s':>11} {'numpy Mpx/s':>12} {'ratio':>6} {'max rel diff':>13}")
    for name, plain in _PLAIN.items():
        model = get_model(name)
        P = np.column_stack([Rd] + [rng.uniform(lo, hi, n) for lo, hi in _EVAL_EXTRA[name]])
        best_o = best_p = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            a = model.evaluate(P, L, V, N, W)
            best_o = min(best_o, time.perf_counter() - t0)
            t0 = time.perf_counter()
            b = plain(P, N, L, V, W)
            best_p = min(best_p, time.perf_counter() - t0)
        diff = float((np.abs(a - b) / np.maximum(np.abs(b), 1e-300)).max())
        print(f"{name:<12} {n / best_o / 1e6:11.2f} {n / best_p / 1e6:12.2f} {best_p / best_o:6.2f} {diff:13.2e}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="the issue's sizes (4M pixels; 17 samples, 3 starts)")
    args = ap.parse_args(argv)
    bench_eval(4_000_000 if args.full else 500_000)
    bench_fit(args.full)


if __name__ == "__main__":
    main()
