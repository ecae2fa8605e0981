"""Benchmark of ``appear apply``: TIFF in, profile chain, TIFF out, streamed.

Two chains over a float32 TIFF:

1. spectral: a 3 -> 36 spectral-estimation profile (data space nc0024, PCS XYZ; its B2A3
   maps XYZ to reflectance through a 36 x 3 matrix), run with
   ``--reverse`` on a 3-channel XYZ image;
2. BRDF: MID -> MVIS with 8 channels per pixel (Ward parameters Rd_X Rd_Y Rd_Z ks m and the
   normal Nx Ny Nz), the #8 developer's brdf-mid / brdf-mvis-normal profiles.

The spectral chain runs a second time with ``--planar`` (36 planes written in place): its
peak RSS must stay that of the contiguous run, and its time is printed as a ratio to it.

For each: Mpx/s end to end (the CLI in a subprocess), the subprocess's peak RSS, and the
engine alone on an in-memory array of the same pixels per second; the ratio
engine / end-to-end is the I/O and streaming overhead, measured in the same run.

Default image 1000 x 1000 (a minute on a shared 2-core machine); ``--full`` runs the
issue's 4000 x 4000. Peak RSS target: under 500 MB whatever the size.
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

SPECTRAL_XML = """<?xml version="1.0" encoding="UTF-8"?>
<IccProfile>
  <Header>
    <ProfileVersion>5.00</ProfileVersion>
    <ProfileDeviceClass>spac</ProfileDeviceClass>
    <DataColourSpace>nc0024</DataColourSpace>
    <PCS>XYZ </PCS>
    <RenderingIntent>Absolute Colorimetric</RenderingIntent>
    <PCSIlluminant><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></PCSIlluminant>
  </Header>
  <Tags>
    <multiProcessElementType>
      <TagSignature>B2A3</TagSignature>
      <MultiProcessElements InputChannels="3" OutputChannels="36">
        <MatrixElement InputChannels="3" OutputChannels="36">
          <MatrixData>{matrix}</MatrixData>
          <ConstantData>{offset}</ConstantData>
        </MatrixElement>
      </MultiProcessElements>
    </multiProcessElementType>
    <multiProcessElementType>
      <TagSignature>A2B3</TagSignature>
      <MultiProcessElements InputChannels="36" OutputChannels="3">
        <MatrixElement InputChannels="36" OutputChannels="3">
          <MatrixData>{weights}</MatrixData>
        </MatrixElement>
      </MultiProcessElements>
    </multiProcessElementType>
  </Tags>
</IccProfile>
"""


def spectral_profile(path: Path) -> None:
    """A 3 -> 36 estimation matrix from a smooth basis (data generated from known parameters)."""
    from appear_cli.colorimetry import DEFAULT_GRID, get_illuminant, weighting_matrix

    w = weighting_matrix(DEFAULT_GRID, get_illuminant("D50"), "2") / 100.0  # (36, 3), Y = 1
    lam = np.linspace(0, 1, 36)
    basis = np.stack([np.ones(36), lam, lam ** 2], axis=1)  # smooth reflectances
    m = basis @ np.linalg.inv(w.T @ basis)  # R = M XYZ reproduces XYZ exactly
    fmt = lambda a: " ".join(f"{v:.9g}" for v in np.ravel(a))  # noqa: E731
    path.write_text(SPECTRAL_XML.format(matrix=fmt(m), offset=fmt(np.zeros(36)), weights=fmt(w.T)))


def brdf_profiles(folder: Path) -> tuple[Path, Path]:
    from appear_cli.iccmax.emit import make_profile

    mid, mvis = folder / "brdf-mid.xml", folder / "brdf-mvis.xml"
    mid.write_text(make_profile("brdf-mid", {"model": "ward"}, {"normal": True}))
    mvis.write_text(make_profile("brdf-mvis-normal", {"model": "ward"}, {}))
    return mid, mvis


def write_image(path: Path, size: int, channels: int, make) -> None:
    from appear_cli.io.tiff import TiffWriter

    rows = max(1, (8 << 20) // (size * channels * 4))
    rng = np.random.default_rng(7)
    with TiffWriter(path, size, size, channels, "float32") as w:
        for y0 in range(0, size, rows):
            h = min(rows, size - y0)
            w.write(make(rng, h * size).reshape(h, size, channels).astype(np.float32))


def xyz_pixels(rng, n):
    return rng.uniform(0.05, 0.9, (n, 3)) * np.array([0.9642, 1.0, 0.8249])


def ward_pixels(rng, n):
    rd = rng.uniform(0.05, 0.8, (n, 3))
    ks = rng.uniform(0.0, 0.3, (n, 1))
    m = rng.uniform(0.05, 0.5, (n, 1))
    nrm = rng.normal(size=(n, 3)) * [0.2, 0.2, 1.0]
    nrm[:, 2] = np.abs(nrm[:, 2]) + 0.5
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return np.concatenate([rd, ks, m, nrm], axis=1)


def run_cli(args: list[str]) -> tuple[float, float]:
    """(seconds, peak RSS MB) of ``appear apply ARGS`` in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    code = ("import sys; from appear_cli.cli import main; "
            "sys.argv=['appear','apply']+sys.argv[1:];\n"
            "from benchmarks.bench_apply import peak_rss_kb\n"
            "try:\n main(standalone_mode=False)\nfinally:\n"
            " print(peak_rss_kb(), file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", code, *args, "--quiet"], cwd=ROOT,
                          capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"appear apply failed:\n{proc.stderr}")
    rss_kb = int(proc.stderr.strip().splitlines()[-1])
    del before
    return dt, rss_kb / 1024.0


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
from benchmarks.bench_apply import peak_rss_kb
from appear_cli.io.tiff import TiffWriter, open_tiff
t0 = time.perf_counter()
with open_tiff(sys.argv[1]) as r, TiffWriter(sys.argv[2], r.width, r.height, r.channels,
                                             r.dtype, tile=(256, 256)) as w:
    for _, block in r.blocks(rows=64):
        w.write(block)
print(time.perf_counter() - t0, peak_rss_kb())
"""


def tiff_copy(src: Path, dst: Path) -> tuple[float, float]:
    """(seconds, peak RSS MB) of reading ``src`` by blocks and writing it tiled (I/O only)."""
    proc = subprocess.run([sys.executable, "-c", COPY_CODE, str(src), str(dst)], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    secs, rss = proc.stdout.split()
    return float(secs), int(rss) / 1024.0


def engine_rate(links, first_input: bool, pixels: np.ndarray, block: int = 1 << 16) -> float:
    """Mpx/s of the chain on an in-memory array, in blocks (no file I/O)."""
    from appear_cli.iccmax.cmm import Chain

    chain = Chain(links, first_input=first_input)
    chain.run(pixels[:1024])  # compile once
    t0 = time.perf_counter()
    for i in range(0, len(pixels), block):
        chain.run(pixels[i:i + block])
    return len(pixels) / (time.perf_counter() - t0) / 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="4000 x 4000 (the issue's size)")
    ap.add_argument("--size", type=int, default=None, help="image side in pixels")
    args = ap.parse_args()
    size = args.size or (4000 if args.full else 1000)
    from appear_cli.iccmax.cmm import Link
    from appear_cli.io import tiff

    with tempfile.TemporaryDirectory(prefix="bench_apply_") as tmp:
        tmp = Path(tmp)
        spec = tmp / "spectral.xml"
        spectral_profile(spec)
        mid, mvis = brdf_profiles(tmp)
        rows = []
        for label, profiles, channels, make, extra in (
                ("spectral 3->36", [spec], 3, xyz_pixels, ["--reverse"]),
                ("BRDF MID->MVIS 8ch", [mid, mvis], 8, ward_pixels, [])):
            src = tmp / f"in_{channels}.tif"
            write_image(src, size, channels, make)
            out = tmp / "out.tif"
            secs, rss = run_cli([*map(str, profiles), str(src), str(out), *extra])
            mpx = size * size / secs / 1e6
            sample = make(np.random.default_rng(3), min(size * size, 1 << 20)).astype(np.float32)
            eng = engine_rate([Link(p) for p in profiles], first_input="--reverse" not in extra,
                              pixels=sample.astype(np.float64))
            rows.append((label, mpx, rss, eng, eng / mpx))
            os.remove(out)
            if channels == 3:  # the same chain writing 36 planes (--planar)
                secs_p, rss_p = run_cli([*map(str, profiles), str(src), str(out), *extra,
                                         "--planar"])
                mpx_p = size * size / secs_p / 1e6
                rows.append((label + " planar", mpx_p, rss_p, eng, eng / mpx_p))
                planar_ratio = secs_p / secs
                os.remove(out)
            if channels == 3:  # the TIFF module alone: one uncompressed strip per image
                import tifffile

                one = tmp / "one_strip.tif"
                with tiff.open_tiff(src) as r:
                    tifffile.imwrite(one, r.read() if size <= 2000 else
                                     np.zeros((size, size, 3), np.float32))
                secs_copy, rss_copy = tiff_copy(one, out)
                copy_row = (size * size / secs_copy / 1e6, rss_copy,
                            one.stat().st_size / 2 ** 20)
                os.remove(one)
                os.remove(out)
            os.remove(src)
    print(f"appear apply, {size} x {size} float32 TIFF, one process per run")
    print(f"{'chain':<20} {'end-to-end Mpx/s':>17} {'peak RSS MB':>12} {'engine Mpx/s':>13} "
          f"{'engine / e2e':>13}")
    for label, mpx, rss, eng, ratio in rows:
        print(f"{label:<20} {mpx:>17.2f} {rss:>12.0f} {eng:>13.2f} {ratio:>13.2f}")
    print(f"{'TIFF copy, I/O only':<20} {copy_row[0]:>17.2f} {copy_row[1]:>12.0f}"
          f"   (one-strip {copy_row[2]:.0f} MB file read by 64-row blocks, written tiled)")
    print(f"planar / contiguous output time (spectral chain, 36 planes): {planar_ratio:.2f}")
    print("target: peak RSS < 500 MB at any size; engine / e2e is the I/O overhead factor")


if __name__ == "__main__":
    main()
