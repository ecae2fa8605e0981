"""Benchmark of the binary ICC codec (issue #11): reading and writing the kit's largest
profiles, in MB/s of binary profile, against parsing the same profile from its XML, all in
the same run (interleaved, best of ``--repeat``; the machine is shared: the load is printed).

For each profile:
- ``decode``: binary bytes -> the XML tree (``appear_cli.iccmax.binary.decode``);
- ``encode``: that tree -> the bytes ``iccFromXml`` writes (``binary.encode``);
- ``xml parse``: the XML file -> its tree (lxml through ``xmlsafe.parse_xml_file``), the
  step a binary read replaces;
- ``ready bin`` / ``ready xml``: ``load_profile`` of the binary and of the XML, then every
  transform tag parsed (calculators compiled, CLUT data read: data files for the XML), the
  work ``appear apply`` does before the first pixel; ``bin/xml`` their ratio.

    python benchmarks/bench_binary.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from appear_cli.iccmax import binary                     # noqa: E402
from appear_cli.iccmax.profile import load_profile       # noqa: E402
from appear_cli.iccmax.xmlsafe import parse_xml_file     # noqa: E402


def ready(path) -> None:
    """load_profile and parse every transform (what apply does before the first pixel)."""
    prof = load_profile(path)
    for sig in prof.tags:
        if prof.is_transform(sig):
            prof.transform(sig)

KIT = Path(__file__).resolve().parents[2] / "shared" / "iccmax-conformance"
#: The kit's largest binaries (and their sources).
LARGEST = ["mcs/18ChanWithSpots-MVIS", "CalcTest/calcExercizeOps-safeclut",
           "mcs/17ChanWithSpots-MVIS", "ICS/Rec2100HlgFull-Part2"]


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if not (KIT / "binary").is_dir():
        print(f"conformance kit not found at {KIT}; skipped")
        return 0
    print(f"load average {os.getloadavg()[0]:.2f} (2 shared cores); best of {args.repeat}, "
          "interleaved")
    print(f"{'profile':<36} {'MB':>5} {'decode':>9} {'encode':>9} {'xml parse':>10} "
          f"{'ready bin':>10} {'ready xml':>10} {'bin/xml':>8}")
    for name in LARGEST:
        icc, xml = KIT / "binary" / f"{name}.icc", KIT / "profiles" / f"{name}.xml"
        data = icc.read_bytes()
        mb = len(data) / 1e6
        tree = binary.decode(data, str(icc))
        res = {k: [] for k in ("decode", "encode", "xml", "load_bin", "load_xml")}
        for _ in range(args.repeat):        # interleaved: one of each per round
            res["decode"].append(best(lambda: binary.decode(data, str(icc)), 1))
            res["encode"].append(best(lambda: binary.encode(tree, where=str(icc)), 1))
            res["xml"].append(best(lambda: parse_xml_file(xml), 1))
            res["load_bin"].append(best(lambda: ready(icc), 1))
            res["load_xml"].append(best(lambda: ready(xml), 1))
        t = {k: min(v) for k, v in res.items()}
        print(f"{name:<36} {mb:5.2f} {mb / t['decode']:6.1f}MB/s {mb / t['encode']:6.1f}MB/s "
              f"{mb / t['xml']:7.1f}MB/s {mb / t['load_bin']:7.2f}MB/s "
              f"{mb / t['load_xml']:7.2f}MB/s {t['load_xml'] / t['load_bin']:7.2f}x")
    print("MB/s are megabytes of binary profile per second; bin/xml: ready time of the XML "
          "over that of the binary (above 1: the binary is ready sooner)")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
