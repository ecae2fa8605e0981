"""Benchmark: the 2.5D soft proof end to end (normals, AIB, appearance TIFF, rendering).

Default 1000 x 1000 pixels (``--full``: 4000 x 4000, the issue's target: under 60 s and
under 1 GB peak RSS). Each configuration runs in a fresh Python process so that its peak RSS
is its own. Printed ratios are against a baseline measured in the same run: a bare numpy
soft proof of the same images loaded whole (np.gradient normals, the Ward formula, no AIB, no
profiles, no streaming), i.e. the floor of the work.

    python benchmarks/bench_softproof.py [--full] [--size N] [--engine profiles|model|both] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

MAKE_INPUTS = textwrap.dedent("""
    import json, sys
    import numpy as np
    sys.path.insert(0, {root!r})
    from tests.test_softproof_cli import primaries_fit, slopes_file
    from appear_cli.io.tiff import TiffWriter
    n, d, kind = {n}, {d!r}, {kind!r}
    fit = primaries_fit("ward")
    open(d + "/prim.json", "w").write(json.dumps(fit))
    open(d + "/slopes.json", "w").write(json.dumps(slopes_file(fit)))
    # 72 patches (a media-wedge-like chart of Neugebauer mixtures), wedges and bumps in height
    names = list(fit["samples"])
    X = np.array([fit["samples"][k]["xyz_045"] for k in names]) / 100.0
    rng = np.random.default_rng(7)
    w = rng.dirichlet(np.ones(8) * 0.4, size=72)
    patches = w @ X
    side = 12
    x = np.arange(n)
    with TiffWriter(d + "/c.tif", n, n, 3, np.float32) as cw, TiffWriter(d + "/h.tif", n, n, 1, np.float32) as hw:
        for y0 in range(0, n, 256):
            y = np.arange(y0, min(y0 + 256, n))[:, None]
            pi = (y * side // n) * 6 + (x[None, :] * 6 // n) % 6
            if kind == "chart":
                cw.write(patches[pi % 72].astype(np.float32))
            else:  # continuous tone: smooth mixtures of the primaries, every pixel its own colour
                a = (x[None, :] / n + 0 * y) % 1.0
                b = (y / n + 0 * x[None, :]) % 1.0
                wts = np.stack([(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b * 0.5, a * b * 0.5], -1)
                cw.write((wts @ X[[0, 1, 2, 3, 7]]).astype(np.float32))
            period = max(n // 8, 8)
            u = (x[None, :] % period) / period
            ramp = np.where(u < 0.5, u, 1 - u) * period * np.tan(np.radians(35.0)) * 0.1
            bumps = 2.0 * np.sin(x[None, :] / 37.0) * np.sin(y / 23.0)
            hw.write((ramp + bumps + 0 * y).astype(np.float32))
""")

RUN_PROOF = textwrap.dedent("""
    import json, resource, sys, time
    sys.path.insert(0, {root!r})
    from appear_cli.softproof import softproof
    d = {d!r}
    t = time.perf_counter()
    s = softproof(d + "/c.tif", d + "/prim.json", d + "/out.png", height=d + "/h.tif", pitch="0.1mm",
                  height_unit="0.01mm", slopes=d + "/slopes.json", light="45,180", view="0,0",
                  xyz_out=d + "/out.tif", engine={engine!r}, rows={rows}, quiet=True)
    aib = s["aib"]
    dt = time.perf_counter() - t
    print(json.dumps({{"seconds": dt, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "distinct": s["appearance"]["aib_evaluations"], "aib": aib["method"],
                      "check": aib.get("check")}}))
""")

BASELINE = textwrap.dedent("""
    import json, resource, sys, time
    import numpy as np, tifffile
    sys.path.insert(0, {root!r})
    d = {d!r}
    t = time.perf_counter()
    xyz = tifffile.imread(d + "/c.tif").astype(np.float64)
    h = tifffile.imread(d + "/h.tif").astype(np.float64)
    s = 0.01 / 0.1
    gy, gx = np.gradient(h)
    nx, ny, nz = -s * gx, s * gy, np.ones_like(h)
    inv = 1 / np.sqrt(nx * nx + ny * ny + 1)
    N = np.stack([nx * inv, ny * inv, nz * inv], -1)
    z = np.radians(45.0)
    L = np.array([-np.sin(z), 0.0, np.cos(z)]); V = np.array([0.0, 0.0, 1.0])
    H = (L + V) / np.linalg.norm(L + V)
    ci, cr, ch = N @ L, N @ V, N @ H
    ks, m = 0.05, 0.12
    t2 = (1 - ch * ch) / (ch * ch)
    spec = ks * np.exp(-t2 / (m * m)) / (4 * m * m * np.sqrt(np.clip(ci * cr, 1e-12, None)))
    out = (xyz + spec[..., None] * np.array([0.9642, 1.0, 0.8249])) * np.clip(ci, 0, None)[..., None]
    tifffile.imwrite(d + "/base.tif", out.astype(np.float32))
    dt = time.perf_counter() - t
    print(json.dumps({{"seconds": dt, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}))
""")


def _run(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    if out.returncode != 0:
        raise SystemExit(f"benchmark step failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="4000 x 4000 pixels (the issue's size)")
    ap.add_argument("--size", type=int, default=None, help="image side in pixels (default 1000)")
    ap.add_argument("--engine", choices=["profiles", "model", "both"], default="both")
    ap.add_argument("--rows", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=2,
                    help="interleaved rounds (baseline, then each engine), the best of each kept (2)")
    a = ap.parse_args()
    n = a.size or (4000 if a.full else 1000)
    configs = [("chart", "profiles"), ("chart", "model"), ("photo", "profiles")]
    if a.engine != "both":
        configs = [(k, e) for k, e in configs if e == a.engine]
    import os

    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    print(f"soft proof {n} x {n} ({n * n / 1e6:.1f} Mpx) on wedges + bumps, light 45,180, "
          f"rows {a.rows}; load {load()}")
    for kind in ("chart", "photo"):
        todo = [e for k, e in configs if k == kind]
        if not todo:
            continue
        with tempfile.TemporaryDirectory(prefix="bench-softproof-") as d:
            subprocess.run([sys.executable, "-c", MAKE_INPUTS.format(root=str(ROOT), n=n, d=d, kind=kind)],
                           check=True, cwd=ROOT)
            best: dict = {}
            for _ in range(max(1, a.repeat)):  # interleaved: the machine's drift hits all alike
                for key in ("baseline", *todo):
                    code = (BASELINE.format(root=str(ROOT), d=d) if key == "baseline" else
                            RUN_PROOF.format(root=str(ROOT), d=d, engine=key, rows=a.rows))
                    r = _run(code)
                    if key not in best or r["seconds"] < best[key]["seconds"]:
                        best[key] = r
            base = best["baseline"]
            label = "72-patch chart" if kind == "chart" else "continuous-tone colour map"
            rounds = f" (best of {a.repeat})" if a.repeat > 1 else ""
            print(f"  {label}: baseline (bare numpy, whole arrays, no AIB/profiles): "
                  f"{base['seconds']:.2f} s{rounds}, peak RSS {base['rss_mb']:.0f} MB")
            for eng in todo:
                r = best[eng]
                extra = ""
                if r.get("check"):
                    c = r["check"]
                    extra = f" (table {c['points']}^3: dE00 vs exact mean {c['de00_mean']:.3f}, max {c['de00_max']:.3f})"
                print(f"    appear softproof --engine {eng}: {r['seconds']:.2f} s "
                      f"({n * n / 1e6 / r['seconds']:.2f} Mpx/s), peak RSS {r['rss_mb']:.0f} MB, "
                      f"AIB {r['aib']} with {r['distinct']} evaluations{extra}; ratio to baseline: "
                      f"time x{r['seconds'] / base['seconds']:.1f}, RSS x{r['rss_mb'] / base['rss_mb']:.2f}")
    print(f"  load after: {load()}")
    if a.full:
        print("  targets: under 60 s and under 1024 MB at 4000 x 4000 (issue #6); the chart "
              "at most 0.5x the baseline's time (issue #12)")


if __name__ == "__main__":
    main()
