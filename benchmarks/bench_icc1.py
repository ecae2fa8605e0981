"""Benchmark of ICC v2/v4 profiles run natively (``cmm/icc1.py``) against littleCMS (issue #11).

A CMYK output profile of the usual build (v2, ``lut16Type`` A2B0: 256-entry input tables,
a 17^4 CLUT, identity output tables) into Pillow's sRGB profile (matrix/TRC), over an
8-bit CMYK TIFF (default 1000 x 1000, smooth ramps with a little noise, as an image is:
``np.interp``'s search starts from the previous pixel's entry), 8-bit RGB out, file to file:

* native: ``apply_profiles(..., cmm="native", threads=1)``, float arithmetic;
* littleCMS: ``apply_profiles(..., cmm="lcms")`` (Pillow's ImageCms, 8-bit, one thread).

Best of ``--repeat`` runs, interleaved; CPU and wall seconds per Mpx and the ratio
native / littleCMS measured in this run (the machine is shared: never compare with a
figure measured elsewhere); the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

GRID = 17
ENTRIES = 256


def _ints(values) -> str:
    return " ".join(str(int(v)) for v in np.floor(np.clip(values, 0, 1) * 65535 + 0.5).ravel())


def cmyk_lut16_xml() -> str:
    """A v2 CMYK -> Lab printer profile: lut16 A2B0 (gamma-1.5 input tables, a smooth
    non-linear CLUT), a B2A0 of the same build (3 -> 4, grid 17)."""
    axes = np.linspace(0.0, 1.0, GRID)
    c, m, y, k = np.meshgrid(axes, axes, axes, axes, indexing="ij")
    ink = 1 - (1 - 0.8 * c) * (1 - 0.7 * m) * (1 - 0.6 * y) * (1 - 0.95 * k)
    lab = np.stack([1 - 0.9 * ink, 0.5 + 0.3 * (m - c) * (1 - k), 0.5 + 0.3 * (y - m) * (1 - k)],
                   axis=-1)
    g3 = np.stack(np.meshgrid(axes, axes, axes, indexing="ij"), -1).reshape(-1, 3)
    cmyk = np.clip(np.stack([1 - g3[:, 0], g3[:, 1], g3[:, 2], 0.5 * (1 - g3[:, 0])], -1), 0, 1)
    curve = f"<Curve>{_ints(np.linspace(0, 1, ENTRIES) ** 1.5)}</Curve>"
    ident = '<Curve IdentitySize="2"/>'

    def lut(n_in, n_out, table, b):
        return (f'<Channels InputChannels="{n_in}" OutputChannels="{n_out}"/>'
                f"<BCurves>{b * n_in}</BCurves><CLUT GridGranularity=\"{GRID}\">"
                f"<TableData>{_ints(table)}</TableData></CLUT><ACurves>{ident * n_out}</ACurves>")

    return f"""<?xml version="1.0" encoding="UTF-8"?>
<IccProfile><Header><PreferredCMMType></PreferredCMMType><ProfileVersion>2.40</ProfileVersion>
<ProfileDeviceClass>prtr</ProfileDeviceClass><DataColourSpace>CMYK</DataColourSpace>
<PCS>Lab </PCS><CreationDateTime>2026-01-01T00:00:00</CreationDateTime>
<RenderingIntent>Perceptual</RenderingIntent>
<PCSIlluminant><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></PCSIlluminant></Header>
<Tags>
<multiLocalizedUnicodeType><TagSignature>desc</TagSignature><LocalizedText LanguageCountry="enUS"><![CDATA[bench CMYK lut16]]></LocalizedText></multiLocalizedUnicodeType>
<XYZType><TagSignature>wtpt</TagSignature><XYZNumber X="0.9642" Y="1.0" Z="0.8249"/></XYZType>
<lut16Type><TagSignature>A2B0</TagSignature>{lut(4, 3, lab, curve)}</lut16Type>
<lut16Type><TagSignature>B2A0</TagSignature>{lut(3, 4, cmyk, ident)}</lut16Type>
</Tags></IccProfile>"""


def make_inputs(folder: Path, side: int) -> tuple[Path, Path, Path]:
    from PIL import ImageCms
    import tifffile

    from appear_cli.iccmax import binary
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    cmyk = folder / "cmyk-lut16.icc"
    cmyk.write_bytes(binary.encode(parse_xml_string(cmyk_lut16_xml()), ".", "bench",
                                   now=(2026, 1, 1, 0, 0, 0)))
    srgb = folder / "srgb.icc"
    srgb.write_bytes(ImageCms.ImageCmsProfile(ImageCms.createProfile("sRGB")).tobytes())
    yy, xx = np.mgrid[0:side, 0:side] / (side - 1)
    img = np.stack([xx, yy, (xx + yy) / 2, xx * yy], -1)
    img = np.clip(img + np.random.default_rng(3).normal(0, 0.01, img.shape), 0, 1)
    src = folder / "cmyk8.tif"
    tifffile.imwrite(src, np.floor(img * 255 + 0.5).astype(np.uint8), photometric="separated")
    return cmyk, srgb, src


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1000, help="image side in pixels")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dir", default=None, help="folder for the images (default: temporary)")
    args = ap.parse_args(argv)

    from appear_cli.iccmax.cmm import apply_profiles

    print(f"load average at the start: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        folder = Path(tmp)
        cmyk, srgb, src = make_inputs(folder, args.size)
        chain = [(cmyk, {}), (srgb, {})]
        best = {"native": [np.inf, np.inf], "littleCMS": [np.inf, np.inf]}
        for _ in range(args.repeat):
            for name, cmm in (("native", "native"), ("littleCMS", "lcms")):
                out = folder / f"{cmm}.tif"
                out.unlink(missing_ok=True)
                w, c = time.perf_counter(), time.process_time()
                kw = {"threads": 1} if cmm == "native" else {}
                apply_profiles(chain, src, out, quiet=True, encoding="8", cmm=cmm, **kw)
                w, c = time.perf_counter() - w, time.process_time() - c
                best[name] = [min(best[name][0], c), min(best[name][1], w)]
    mpx = args.size * args.size / 1e6
    print(f"{args.size} x {args.size} 8-bit CMYK -> sRGB, lut16 grid {GRID}, best of "
          f"{args.repeat}:")
    for name, (c, w) in best.items():
        print(f"  {name:10s} {c / mpx:6.2f} s CPU per Mpx   {w / mpx:6.2f} s wall per Mpx")
    print(f"  native / littleCMS: {best['native'][0] / best['littleCMS'][0]:.1f}x CPU, "
          f"{best['native'][1] / best['littleCMS'][1]:.1f}x wall")
    print(f"load average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
