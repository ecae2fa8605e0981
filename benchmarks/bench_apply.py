"""Benchmark of ``appear apply`` (issue #12): TIFF in, profile chain, TIFF out, file to file.

The three chains of issue #12, on the golden profiles (``fixtures/golden``), over a float32
TIFF (default 2000 x 2000):

1. poly3: ``spectral-poly3-d50.xml`` B2A3, XYZ -> 36-band reflectance through a calculator
   (third-order polynomial, 20 terms), ``--reverse``;
2. PCA: ``spectral-pca-d65-10deg.xml`` B2A3, XYZ -> reflectance through a 36 x 3 matrix with
   offset, ``--reverse``;
3. Ward: ``mid-ward.xml`` -> ``mvis-ward.xml`` with ``-e tI=30 -e tR=10``, 5 -> 3 (MID ->
   MCS -> MVIS rendering to XYZ).

Each runs in a fresh process (``appear apply``, start-up included) with ``--threads 1`` and
with the default (every core), best of ``--repeat`` runs interleaved. Printed in the same run:

* floor (a): the project's TIFF code reading the input and writing an output of the same
  shape (float32, the chain's output channels), in a fresh process: the I/O alone;
* floor (b): a plain-numpy evaluation of the same math on the whole image in memory
  (float32 matrix / polynomial terms; the Ward formula through ``appear_cli.brdf``), no
  files: the arithmetic alone;
* the ICC reference CMM's ``iccApplyProfiles`` on the same profiles (compiled with
  ``iccFromXml``) and the same TIFF, when its tools are found (``APPEAR_ICC_TOOLS`` or
  PATH); it takes device data first, so it runs the Ward chain only (the spectral
  profiles' B2A3 needs XYZ input, which its TIFF front end refuses).

``--scaling`` also runs the PCA chain at 1000^2 and 4000^2 with strip and tiled (256 x 256)
input: Mpx/s and peak RSS (target: 4000^2 at least 0.8x the 1000^2 rate, RSS < 500 MB).
``--dir`` puts the images elsewhere (default: the system's temporary folder).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
GOLDEN = ROOT / "fixtures" / "golden"


def write_image(path: Path, size: int, channels: int, make, tile=None) -> None:
    """A float32 TIFF of ``make(rng, n)`` pixels, strips (or ``tile`` x ``tile`` tiles)."""
    from appear_cli.io.tiff import TiffWriter

    rows = tile or max(1, (8 << 20) // (size * channels * 4))
    rng = np.random.default_rng(7)
    with TiffWriter(path, size, size, channels, "float32",
                    tile=(tile, tile) if tile else None) as w:
        for y0 in range(0, size, rows):
            h = min(rows, size - y0)
            w.write(make(rng, h * size).reshape(h, size, channels).astype(np.float32))


def xyz_pixels(rng, n):
    return rng.uniform(0.05, 0.9, (n, 3)) * np.array([0.9642, 1.0, 0.8249])


def mid_pixels(rng, n):
    """Ward parameters Rd_X Rd_Y Rd_Z ks m (the MID profile's five channels)."""
    return np.concatenate([rng.uniform(0.05, 0.8, (n, 3)), rng.uniform(0.0, 0.3, (n, 1)),
                           rng.uniform(0.05, 0.5, (n, 1))], axis=1)


def run_cli(args: list[str]) -> tuple[float, float]:
    """(seconds, peak RSS MB) of ``appear apply ARGS`` in a fresh process."""
    code = ("import sys; from appear_cli.cli import main; "
            "sys.argv=['appear','apply']+sys.argv[1:];\n"
            "from benchmarks.bench_apply import peak_rss_kb\n"
            "try:\n main(standalone_mode=False)\nfinally:\n"
            " print(peak_rss_kb(), file=sys.stderr)")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *args, "--quiet"], cwd=ROOT,
                          capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"appear apply failed:\n{proc.stderr}")
    return dt, int(proc.stderr.strip().splitlines()[-1]) / 1024.0


def peak_rss_kb() -> int:
    """Peak resident memory of this process image in kB: VmHWM (reset by exec, so a forked
    child does not inherit its parent's size), else getrusage's ru_maxrss."""
    try:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


COPY_CODE = """
import sys, time
import numpy as np
from benchmarks.bench_apply import peak_rss_kb
from appear_cli.io.tiff import TiffWriter, open_tiff
n_out = int(sys.argv[3])
t0 = time.perf_counter()
with open_tiff(sys.argv[1]) as r, TiffWriter(sys.argv[2], r.width, r.height, n_out,
                                             "float32") as w:
    for _, block in r.blocks():
        out = np.empty(block.shape[:2] + (n_out,), np.float32)
        out[...] = block[:, :, :1]
        w.write(out, handover=True)
print(time.perf_counter() - t0, peak_rss_kb())
"""


def floor_io(src: Path, dst: Path, n_out: int) -> tuple[float, float]:
    """Floor (a): (seconds, peak RSS MB) of reading ``src`` and writing ``n_out`` float32
    channels of the same size with the project's TIFF code, in a fresh process (the time
    printed excludes the interpreter's start)."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", COPY_CODE, str(src), str(dst), str(n_out)],
                          cwd=ROOT, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    _, rss = proc.stdout.split()
    return wall, int(rss) / 1024.0


def _b2a3(path: Path):
    from appear_cli.iccmax.profile import load_profile

    return load_profile(path).transform("B2A3").elements[0]


def numpy_matrix(x: np.ndarray, element) -> None:
    """Floor (b) of the PCA chain: ``R = M XYZ + c`` in float32 (XYZ decoded as the CMM does)."""
    m, c = element.matrix, element.offset
    np.add(x.astype(np.float32) @ m.T, c)


def numpy_poly(x: np.ndarray, element) -> None:
    """Floor (b) of the polynomial chain: the 20 third-order terms of XYZ, then the 36 x 20
    matrix the calculator applies (its first sub-element), float32."""
    X, Y, Z = (x[:, i].astype(np.float32) for i in range(3))
    one = np.ones_like(X)
    terms = [one, X, Y, Z, X * Y, X * Z, Y * Z, X * X, Y * Y, Z * Z, X * Y * Z,
             X * X * Y, X * X * Z, Y * Y * X, Y * Y * Z, Z * Z * X, Z * Z * Y,
             X * X * X, Y * Y * Y, Z * Z * Z]
    sub = element.subs[0]
    np.stack(terms, axis=1) @ sub.matrix.T


def numpy_ward(x: np.ndarray, element=None) -> None:
    """Floor (b) of the Ward chain: the in-plane Ward formula at tI = 30, tR = 10 (float64
    numpy through ``appear_cli.brdf``), times cos(tI) as the MVIS rendering does."""
    from appear_cli.brdf import get_model

    rf = get_model("ward").evaluate_inplane(x.astype(np.float64), 30.0, 10.0)
    rf * np.cos(np.radians(30.0))


def floor_numpy(fn, src: Path, element, pixels: int) -> float:
    """Floor (b): seconds of ``fn`` over the whole image (read beforehand), best of 2."""
    from appear_cli.io.tiff import open_tiff

    with open_tiff(src) as r:
        x = r.read().reshape(-1, r.channels)
    best = float("inf")
    for _ in range(2):
        t0 = time.perf_counter()
        for a in range(0, pixels, 1 << 18):
            fn(x[a:a + (1 << 18)], element)
        best = min(best, time.perf_counter() - t0)
    return best


def reference_run(tool: Path, src: Path, dst: Path, iccs: list, env: dict) -> float:
    """Seconds of the reference's ``iccApplyProfiles`` (float output, linear, contiguous)."""
    args = [str(tool), str(src), str(dst), "4", "0", "0", "0", "0"]
    for k, (icc, intent) in enumerate(iccs):
        if k == len(iccs) - 1:
            for name, value in env.items():
                args += [f"-ENV:{name}", str(value)]
        args += [str(icc), str(intent)]
    t0 = time.perf_counter()
    subprocess.run(args, capture_output=True, check=True)
    return time.perf_counter() - t0


def find_tool(name: str) -> Path | None:
    import shutil

    folder = os.environ.get("APPEAR_ICC_TOOLS")
    if folder:
        path = Path(folder) / name
        return path if path.is_file() else None
    found = shutil.which(name)
    return Path(found) if found else None


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


CHAINS = [
    ("poly3 3->36 (calculator)", ["spectral-poly3-d50.xml"], 3, 36, xyz_pixels, ["--reverse"],
     numpy_poly),
    ("PCA 3->36 (matrix)", ["spectral-pca-d65-10deg.xml"], 3, 36, xyz_pixels, ["--reverse"],
     numpy_matrix),
    ("Ward MID->MVIS 5->3", ["mid-ward.xml", "-e", "tI=30", "-e", "tR=10", "mvis-ward.xml"],
     5, 3, mid_pixels, [], numpy_ward),
]


def chain_args(names: list[str]) -> list[str]:
    return [str(GOLDEN / a) if a.endswith(".xml") else a for a in names]


def scaling(tmp: Path, repeat: int) -> None:
    """Mpx/s of the PCA chain at 1000^2 and 4000^2, strip and tiled input."""
    print(f"scaling, PCA chain (load {load()}):")
    print(f"  {'input':<24} {'Mpx/s':>7} {'peak RSS MB':>12}")
    base = {}
    for size in (1000, 4000):
        for tile in (None, 256):
            src = tmp / f"scale_{size}_{tile}.tif"
            write_image(src, size, 3, xyz_pixels, tile=tile)
            out = tmp / "scale_out.tif"
            best, rss = float("inf"), 0.0
            for _ in range(repeat):
                secs, r = run_cli([str(GOLDEN / "spectral-pca-d65-10deg.xml"), str(src),
                                   str(out), "--reverse"])
                best, rss = min(best, secs), max(rss, r)
                os.remove(out)
            os.remove(src)
            rate = size * size / best / 1e6
            label = f"{size}^2 {'tiled 256' if tile else 'strips'}"
            base.setdefault(tile, rate)
            print(f"  {label:<24} {rate:>7.2f} {rss:>12.0f}   ({rate / base[tile]:.2f}x the "
                  f"1000^2 rate)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=2000, help="image side in pixels (2000)")
    ap.add_argument("--repeat", type=int, default=2, help="runs of each, best taken (2)")
    ap.add_argument("--scaling", action="store_true", help="also 1000^2 vs 4000^2")
    ap.add_argument("--dir", default=None, help="folder for the images")
    args = ap.parse_args()
    size, pixels = args.size, args.size * args.size
    tool = find_tool("iccApplyProfiles")
    from_xml = find_tool("iccFromXml")
    with tempfile.TemporaryDirectory(prefix="bench_apply_", dir=args.dir) as tmp:
        tmp = Path(tmp)
        print(f"appear apply, {size} x {size} float32 TIFF, file to file, best of "
              f"{args.repeat} interleaved; load before: {load()}")
        print(f"{'chain':<26} {'1 thread':>9} {'all':>7} {'RSS MB':>7} {'floor a':>8} "
              f"{'floor b':>8} {'ref':>6} {'all/ref':>8} {'a/all':>6}   (Mpx/s)")
        for label, names, n_in, n_out, make, extra, numpy_fn in CHAINS:
            src = tmp / f"in_{n_in}.tif"
            if not src.exists():
                write_image(src, size, n_in, make)
            out = tmp / "out.tif"
            best = {1: float("inf"), 0: float("inf")}
            rss = 0.0
            ref = float("inf")
            iccs = None
            if tool and from_xml and not extra:
                iccs = []
                for a in names:
                    if a.endswith(".xml"):
                        icc = tmp / (a[:-4] + ".icc")
                        subprocess.run([str(from_xml), str(GOLDEN / a), str(icc)],
                                       capture_output=True, check=True)
                        iccs.append((icc, 0))
                env = {k: v for k, v in (e.split("=") for e in names if "=" in e)}
            for _ in range(args.repeat):
                for threads in (1, 0):
                    opt = ["--threads", "1"] if threads == 1 else []
                    secs, r = run_cli([*chain_args(names), str(src), str(out), *extra, *opt])
                    best[threads], rss = min(best[threads], secs), max(rss, r)
                    os.remove(out)
                if iccs:
                    ref = min(ref, reference_run(tool, src, out, iccs, env))
                    os.remove(out)
            io_secs, _ = floor_io(src, out, n_out)
            os.remove(out)
            element = _b2a3(GOLDEN / names[0]) if numpy_fn is not numpy_ward else None
            np_secs = floor_numpy(numpy_fn, src, element, pixels)
            rate = {k: pixels / v / 1e6 for k, v in best.items()}
            fa, fb = pixels / io_secs / 1e6, pixels / np_secs / 1e6
            r_rate = pixels / ref / 1e6 if iccs else float("nan")
            print(f"{label:<26} {rate[1]:>9.2f} {rate[0]:>7.2f} {rss:>7.0f} {fa:>8.2f} "
                  f"{fb:>8.2f} {r_rate:>6.2f} {rate[0] / r_rate:>8.2f} {fa / rate[0]:>6.2f}")
        print(f"load after: {load()}")
        print("floor a: the project's TIFF code reading this input and writing the output's "
              "shape (fresh process); floor b: plain numpy on the image in memory; ref: "
              "iccApplyProfiles (device input only)")
        if args.scaling:
            scaling(tmp, args.repeat)


if __name__ == "__main__":
    main()
