"""Start-up of ``appear apply`` (issue #12): one colour through a chain, and ``appear --help``,
load none of the heavy libraries (colour-science, scipy, matplotlib, Jinja2, Dask, Pillow,
tifffile, numba), so their import time never lands on that path. Checked on ``sys.modules``
in a fresh interpreter, not timed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("colour", "scipy", "matplotlib", "jinja2", "dask", "distributed", "PIL", "tifffile",
         "numba")

CODE = """
import json, sys
from appear_cli.cli import main
sys.argv = ["appear", *sys.argv[1:]]
try:
    main()
except SystemExit as exc:
    code = exc.code
heavy = sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(HEAVY)))
print(json.dumps({"code": code, "heavy": heavy}))
"""


def _run(args):
    proc = subprocess.run([sys.executable, "-c", CODE.replace("HEAVY", repr(json.dumps(HEAVY))),
                           *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("args", [["--help"], ["apply", "--help"]])
def test_help_imports_no_heavy_library(args):
    out = _run(args)
    assert out["code"] in (0, None) and out["heavy"] == []


def test_one_colour_through_apply_imports_no_heavy_library(tmp_path):
    data = tmp_path / "one.txt"
    data.write_text("'XYZ '\t; Data Format\nicEncodeFloat\t; Encoding\n\n0.4 0.5 0.3\n")
    out = _run(["apply", ROOT / "fixtures" / "golden" / "spectral-pca-d65-10deg.xml", data,
                tmp_path / "out.txt", "-q"])
    assert out["code"] in (0, None), out
    assert out["heavy"] == []
    lines = (tmp_path / "out.txt").read_text().splitlines()
    assert lines[0].startswith("'nc0024'") and len(lines[-1].split()) == 36
