"""Benchmark: start-up of ``appear`` (issue #12), one colour and ``--help`` against bare numpy.

Goal: one colour (a one-line colour data file) through ``appear apply`` stays within 2x the
time of ``python -c "import numpy"``, and ``appear --help`` as fast. Each command runs in a
fresh interpreter, ``--repeat`` rounds interleaved (numpy, help, one colour, numpy, ...),
the best of each kept and the ratios printed with the machine's load.

Bytecode caching is switched on for the measured runs (``PYTHONPYCACHEPREFIX`` pointing to a
temporary folder, ``PYTHONDONTWRITEBYTECODE`` removed) and one untimed round fills it first:
an installed copy has its ``.pyc`` files, and a measurement that compiles every module from
source each time measures the compiler, not the start-up.

    python benchmarks/bench_startup.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROFILE = ROOT / "fixtures" / "golden" / "spectral-pca-d65-10deg.xml"
ONE_COLOUR = "'XYZ '\t; Data Format\nicEncodeFloat\t; Encoding\n\n0.4 0.5 0.3\n"
APPEAR = "from appear_cli.cli import main; import sys; sys.argv = ['appear', *sys.argv[1:]]; main()"


def _time(cmd: list[str], env: dict) -> float:
    """Wall time of one run of ``cmd`` (which must succeed)."""
    t = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"benchmark step failed: {cmd}\n{proc.stderr[-2000:]}")
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7, help="interleaved rounds, best kept (7)")
    a = ap.parse_args()
    load = lambda: " ".join(f"{v:.2f}" for v in os.getloadavg())  # noqa: E731
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as d:
        env = dict(os.environ, PYTHONPYCACHEPREFIX=str(Path(d) / "pyc"))
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        data = Path(d) / "one.txt"
        data.write_text(ONE_COLOUR)
        out = Path(d) / "out.txt"
        runs = {
            'python -c "import numpy"': [sys.executable, "-c", "import numpy"],
            "appear --help": [sys.executable, "-c", APPEAR, "--help"],
            "appear apply (one colour)": [sys.executable, "-c", APPEAR, "apply", str(PROFILE),
                                          str(data), str(out), "-q"],
        }
        print(f"start-up, best of {a.repeat} interleaved, bytecode cached; load {load()}")
        for cmd in runs.values():  # fill the bytecode cache, untimed
            _time(cmd, env)
        best = {k: float("inf") for k in runs}
        for _ in range(a.repeat):
            for k, cmd in runs.items():
                best[k] = min(best[k], _time(cmd, env))
        base = best['python -c "import numpy"']
        for k, v in best.items():
            print(f"  {k:28s} {v:6.3f} s  x{v / base:.2f} numpy")
        print(f"  load after: {load()}; goal: one colour and --help within x2.00 numpy")


if __name__ == "__main__":
    main()
