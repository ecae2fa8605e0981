"""The ICC reference tools, for optional cross-checks (DEVELOPERS.md).

They are looked for in the folder named by ``$APPEAR_ICC_TOOLS``, else on ``PATH`` (no
machine-specific default); a test that needs one skips, saying so, when it is absent.
Nothing in the project depends on them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest


def tool_folder(env_var: str = "APPEAR_ICC_TOOLS") -> Path | None:
    """The folder named by ``env_var``, or None (then tools are looked for on PATH)."""
    value = os.environ.get(env_var)
    return Path(value) if value else None


def find_tool(name: str, folder: Path | None = None) -> Path | None:
    """Path of reference tool ``name`` in ``folder`` (default: ``$APPEAR_ICC_TOOLS``, else PATH)."""
    folder = Path(folder) if folder is not None else tool_folder()
    if folder is not None:
        path = folder / name
        return path if (path.is_file() and os.access(path, os.X_OK)) else None
    found = shutil.which(name)
    return Path(found) if found else None


def tool(name: str, folder: Path | None = None) -> Path:
    """Path of reference tool ``name``; skips the calling test when it is not there."""
    path = find_tool(name, folder)
    if path is None:
        where = folder or tool_folder() or "PATH"
        pytest.skip(f"ICC reference tool {name} not found in {where} (set APPEAR_ICC_TOOLS)")
    return path


def icc_from_xml(xml_path: Path, icc_path: Path, folder: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``iccFromXml`` in the XML's own folder (it resolves imports from the working folder)."""
    return subprocess.run([str(tool("iccFromXml", folder)), str(Path(xml_path).resolve()), str(Path(icc_path).resolve())],
                          capture_output=True, text=True, timeout=120, cwd=Path(xml_path).resolve().parent)


def compile_xml(xml_path: Path, icc_path: Path, folder: Path | None = None) -> Path:
    """``iccFromXml`` that must succeed; returns ``icc_path``."""
    res = icc_from_xml(xml_path, icc_path, folder)
    assert res.returncode == 0 and Path(icc_path).exists(), res.stdout + res.stderr
    return Path(icc_path)


def apply_named_cmm(work: Path, space: str, rows, chain, n_out: int, folder: Path | None = None,
                    encoding: str = "3:9") -> np.ndarray:
    """Run ``iccApplyNamedCmm`` on ``rows`` (float data in colour space ``space``, e.g. ``'nc0008'``)
    through ``chain`` = ``[(icc_path, intent, env), ...]``, each ``env`` given with ``-ENV:`` before
    its profile; returns the outputs, shape ``(len(rows), n_out)``."""
    data = Path(work) / "reftools-in.txt"
    lines = [f"'{space}'\t; Data Format", "icEncodeFloat\t; Encoding", ""]
    lines += [" ".join(f"{v:.9g}" for v in row) for row in np.asarray(rows, dtype=float)]
    data.write_text("\n".join(lines) + "\n")
    cmd = [str(tool("iccApplyNamedCmm", folder)), str(data), encoding, "0"]
    for icc, intent, env in chain:
        for k, v in (env or {}).items():
            cmd += [f"-ENV:{k}", v if isinstance(v, str) else f"{v:.9g}"]
        cmd += [str(icc), str(intent)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "Invalid" not in res.stdout, res.stdout[-2000:] + res.stderr
    out = []
    for line in res.stdout.splitlines():
        if ";" not in line or line.lstrip().startswith(";"):
            continue
        try:
            vals = [float(t) for t in line.split(";")[0].split()]
        except ValueError:
            continue
        if len(vals) == n_out:
            out.append(vals)
    assert len(out) == len(rows), res.stdout[-2000:]
    return np.array(out)
