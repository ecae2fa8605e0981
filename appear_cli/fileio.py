"""Safe output files: written to a temporary file beside the target, renamed on success.

No command leaves a partial output file behind, and no input is ever modified.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Iterator

from appear_cli.errors import AppearError


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, inputs: tuple = ()) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` only on success.

    ``inputs`` are paths the command reads: writing onto one of them is refused, so that
    an input is never modified.
    """
    target = Path(path)
    parent = check_output(target, inputs)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent)
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp creates the file 0600; give it the permissions an ordinary new file gets.
    os.chmod(tmp_path, 0o666 & ~_umask())
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def require_file(path: str | os.PathLike, what: str = "file") -> Path:
    """``path`` as a :class:`Path` if it is an existing regular file; otherwise an
    :class:`AppearError` naming it that says whether it is missing or a directory."""
    p = Path(path)
    if p.is_dir():
        article = "an" if what[:1].lower() in "aeiou" else "a"
        raise AppearError(f"is a directory, not {article} {what}", where=str(p))
    if not p.is_file():
        raise AppearError(f"{what} not found", where=str(p))
    return p


def check_output(path: str | os.PathLike, inputs: tuple = ()) -> Path:
    """Refuse ``path`` as an output (AppearError) if it is one of ``inputs`` or its folder is
    missing; returns the folder. Commands with several outputs check them all before writing
    the first, so that a bad second output leaves no first one behind."""
    target = Path(path)
    for src in inputs:
        try:
            if Path(src).resolve() == target.resolve():
                raise AppearError("output would overwrite an input file", where=str(target))
        except OSError:
            pass
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise AppearError("output folder does not exist", where=str(parent))
    return parent


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike, text: str, inputs: tuple = ()) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    with atomic_output(path, inputs) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")


def dumps_json(obj) -> str:
    """Deterministic JSON: sorted keys, 2-space indent, floats as repr (round-trip)."""
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, obj, inputs: tuple = ()) -> None:
    """Write ``obj`` as deterministic JSON to ``path`` atomically."""
    write_text(path, dumps_json(obj), inputs)
