"""Every shell example of the README runs as printed, in order, from a checkout-like folder.

The README says its examples run in order from the root of a checkout with ``../shared``
beside it and write under ``out/``. This test builds such a folder (``fixtures`` linked from
the repository, ``../shared`` linked to the data), makes ``appear-demo`` the way the soft-proof
example expects (``appear demo``, small size), runs each ``sh`` block with ``bash -euo
pipefail`` and checks that every block succeeds, that no block overwrites a file an earlier
block wrote (each example has names of its own), and that nothing is written outside ``out/``
and ``appear-demo/``. The first block's numbers are checked by ``test_readme_workflow``.
It takes minutes (every example, evaluate-spectral included): marked ``slow``, run by
``make test`` and CI, left out while developing with ``-m "not slow"``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import shared_path

ROOT = Path(__file__).resolve().parent.parent

#: Blocks not run here: the two make targets (they install; CI runs them itself) and the demo
#: command (run once, small, before the blocks).
SKIP_FIRST_WORDS = ("make ", "appear demo ")


def readme_blocks() -> list[tuple[int, str]]:
    """``(line, script)`` of every ```sh block of the README, in order."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r"```sh\n(.*?)```", text, re.S):
        out.append((text[:m.start()].count("\n") + 1, m.group(1)))
    return out


def _runnable(script: str) -> bool:
    first = next((ln for ln in script.splitlines() if ln.strip() and not ln.startswith("#")), "")
    return not first.startswith(SKIP_FIRST_WORDS)


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.stat().st_mtime_ns
            for p in folder.rglob("*") if p.is_file() and not p.is_symlink()}


def test_readme_names_are_under_out():
    """Static check: every output option of the examples names a path under out/ (or the demo)."""
    bad = []
    for line, script in readme_blocks():
        if not _runnable(script):
            continue
        for m in re.finditer(r"(?:^|\s)(?:-o|--output|--json|--plots|--predictions|--truth|--preview|--xyz-out|"
                             r"--appearance-out|--trace-out|--viewer|--out-dir|>)\s+(\S+)", script):
            target = m.group(1).strip("'\"")
            if not (target.startswith("out/") or target.startswith("appear-demo") or target == "-"):
                bad.append(f"README line {line}: {m.group(0).strip()}")
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_readme_examples_run_in_order_without_collisions(tmp_path, small_demo):
    shared = shared_path()
    work = tmp_path / "checkout"
    work.mkdir()
    (work / "fixtures").symlink_to(ROOT / "fixtures")
    (work / "appear-demo").symlink_to(small_demo)   # the session's small demo, read only here
    (tmp_path / "shared").symlink_to(Path(shared).resolve())
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    seen: dict[str, tuple[int, int]] = {}
    before = set(_snapshot(work))
    for line, script in readme_blocks():
        if not _runnable(script):
            continue
        # a guard against a hang, not a speed limit: on the loaded shared machine the apply
        # block took 320 s and the make-profile block 280 s at a load average of 17
        res = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=work, env=env,
                             capture_output=True, text=True, timeout=1800)
        assert res.returncode == 0, f"README block at line {line} failed:\n{script}\n{res.stderr[-3000:]}"
        now = _snapshot(work)
        for name, mtime in now.items():
            if name in seen and seen[name][1] != mtime:
                pytest.fail(f"README block at line {line} overwrote {name}, written by the block at "
                            f"line {seen[name][0]}")
            if name not in seen and name not in before:
                seen[name] = (line, mtime)
    stray = sorted(n for n in seen if not (n.startswith("out/") or n.startswith("appear-demo/")))
    assert not stray, f"written outside out/: {stray}"
