"""The README's shell-script workflow runs as printed and gives the numbers it shows."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _workflow_block() -> tuple[str, str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("A shell script from gonio measurements")
    script = re.search(r"```sh\n(.*?)```", text[start:], re.S).group(1)
    after = text[start:].split("```", 2)[2]
    return script, after.split("\n\n", 2)[1]


def test_readme_workflow_runs_and_matches(tmp_path):
    script, prose = _workflow_block()
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    res = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=1200)  # 250 s at a load average of 20
    assert res.returncode == 0, res.stderr[-2000:]
    expected = [[float(v) for v in m.split(",")] for m in re.findall(r"`([0-9.]+,[0-9.]+,[0-9.]+)`", prose)]
    assert len(expected) == 2
    lines = (tmp_path / "out" / "chain-out.csv").read_text().splitlines()
    assert lines[0] == "X,Y,Z"
    got = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)
