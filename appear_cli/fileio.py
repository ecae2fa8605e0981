"""Safe output files: every output checked before anything is written, written to a
temporary file in the target's folder, linked into place only on success.

No command leaves a partial output file behind, and no input is ever modified:

- :func:`check_output` refuses, before any work, an output path that is an input, a folder
  (``.``, ``out/``), a device, FIFO or socket (or a symlink to one), a read-only file, a
  folder that is missing or not writable, a name the file system cannot hold, or a name
  whose extension says another format than the one written (``suffixes=``).
- :func:`atomic_output` writes into an *unnamed* file on Linux (``O_TMPFILE``), linked into
  place with ``linkat`` through ``/proc/self/fd`` when the work succeeded: a run that is
  killed (even ``SIGKILL``) leaves nothing. Where ``O_TMPFILE`` is not available (other
  systems, some file systems) a named ``.NAME.xxxx.tmp`` beside the target is used and
  removed on any exception, ``KeyboardInterrupt`` (SIGINT) included; only a ``SIGKILL``
  can leave that one behind. On success an existing target is replaced by ``rename``, so
  readers never see a half-written file; a symlink target is written through (the file
  it points to is replaced, the link kept).
- Write faults (no space left, read-only file system, quota, I/O error) while writing
  become an :class:`AppearError` naming the output; the previous file is kept.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import stat
import tempfile
from pathlib import Path
from typing import Iterator

from appear_cli.errors import AppearError

#: errno values of write faults reported as user errors (the output is not replaced).
_WRITE_FAULTS = {errno.ENOSPC, errno.EROFS, errno.EDQUOT, errno.EIO, errno.EFBIG,
                 errno.EACCES, errno.EPERM, errno.ENAMETOOLONG, errno.ELOOP}


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, inputs: tuple = (),
                  suffixes: tuple[str, ...] | None = None) -> Iterator[Path]:
    """Yield a temporary path to write; it becomes ``path`` only on success.

    ``inputs`` are paths the command reads: writing onto one of them is refused.
    ``suffixes`` (``(".tif", ".tiff")``) are the extensions the written format may have;
    another is refused. The yielded path may be opened, truncated and reopened by name
    any number of times (on Linux it is ``/proc/self/fd/N`` of an unnamed file).

    Parameters
    ----------
    path : str or os.PathLike
        The output file (a symlink is written through).
    inputs : tuple, optional
        Paths the command reads.
    suffixes : tuple of str, optional
        The extensions allowed, lower case with the dot.

    Yields
    ------
    Path
        The temporary file to write.

    Raises
    ------
    AppearError
        What :func:`check_output` refuses, and a write fault (no space left, read-only file
        system, quota, I/O error), naming ``path``; the previous file is kept.
    """
    parent = check_output(path, inputs, suffixes)
    target = Path(path)
    final = _final_target(target)
    where = str(target)
    tmp = _TempFile(final.parent if final != target else parent, final.name, where)
    try:
        yield tmp.path
        tmp.commit(final)
        _remove_stale_temporaries(final)
    except BaseException as exc:
        tmp.discard()
        fault = _write_fault(exc)
        if fault is not None:
            raise AppearError(f"cannot write the output: {fault}", where=where) from None
        raise


class _TempFile:
    """An unnamed (``O_TMPFILE``) or named temporary file in ``folder``."""

    def __init__(self, folder: Path, name: str, where: str):
        self.folder, self.name, self.where = folder, name, where
        self.fd: int | None = None
        self.lock_fd: int | None = None
        self.named: Path | None = None
        mode = 0o666                      # the umask applies, as for any new file
        flag = getattr(os, "O_TMPFILE", 0)
        if flag and Path("/proc/self/fd").is_dir():
            try:
                self.fd = os.open(folder, flag | os.O_WRONLY | getattr(os, "O_CLOEXEC", 0), mode)
                self.path = Path(f"/proc/self/fd/{self.fd}")
                _lock(self.fd)     # held by the name it is linked under while replacing
                return
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL, errno.ENOENT):
                    raise _open_error(exc, where) from None
        self.named = self._mkstemp()
        self.path = self.named

    def _mkstemp(self) -> Path:
        """A named temporary file on which this run holds an ``fcntl.flock`` until it is
        committed or discarded (the kernel drops it when the process dies, even by SIGKILL):
        a later run removes such a file only when its lock is free
        (:func:`_remove_stale_temporaries`). A cleaner that removed it between its creation
        and the lock is noticed (the name no longer leads to the file locked) and a new one
        is made."""
        for _ in range(100):
            try:
                fd, tmp = tempfile.mkstemp(prefix=f".{self.name[:64]}.", suffix=".tmp",
                                           dir=self.folder)
            except OSError as exc:
                raise _open_error(exc, self.where) from None
            _lock(fd, wait=True)
            try:
                same = os.stat(tmp).st_ino == os.fstat(fd).st_ino
            except OSError:
                same = False
            if same:
                break
            os.close(fd)
        else:
            raise _open_error(OSError(errno.EEXIST, "no temporary file could be kept"), self.where)
        self.lock_fd = fd
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes it 0600
        return Path(tmp)

    def commit(self, final: Path) -> None:
        """Link or rename into place with SIGINT/SIGTERM held back, so that an interrupt leaves
        the old file or the whole new one and no named temporary file (a signal that came meanwhile
        is delivered when this returns)."""
        with _signals_held():
            self._commit(final)

    def _commit(self, final: Path) -> None:
        if self.fd is not None:
            os.fsync(self.fd)
            src = f"/proc/self/fd/{self.fd}"
            try:
                _linkat(src, final)
            except FileExistsError:
                # replacing an existing file: link under a fresh temporary name, then rename
                # (only between these two calls does a named temporary file exist)
                for attempt in range(100):
                    name = Path(tempfile.mktemp(prefix=f".{self.name[:64]}.", suffix=".tmp",
                                                dir=self.folder))
                    self.named = name      # before linking: discard() removes it whatever happens
                    try:
                        _linkat(src, name)
                    except FileExistsError:
                        self.named = None
                        continue
                    break
                else:
                    raise FileExistsError(errno.EEXIST, "no free temporary name", str(final))
                os.replace(self.named, final)
                self.named = None
            os.close(self.fd)
            self.fd = None
            return
        os.replace(self.named, final)
        self.named = None
        self._unlock()

    def _unlock(self) -> None:
        if self.lock_fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.lock_fd)
            self.lock_fd = None

    def discard(self) -> None:
        if self.named is not None:       # unlinked while this run still holds its lock
            with contextlib.suppress(OSError):
                self.named.unlink()
            self.named = None
        self._unlock()
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = None


@contextlib.contextmanager
def _signals_held():
    """Block SIGINT and SIGTERM in this thread for the duration (pending ones arrive after)."""
    import signal

    held = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    except (AttributeError, OSError, ValueError):   # no pthread_sigmask here
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _lock(fd: int, wait: bool = False) -> bool:
    """Take an exclusive ``fcntl.flock`` on ``fd`` (without waiting unless ``wait``); False
    when another open file holds it (or locks are not available here)."""
    try:
        import fcntl

        fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        return True
    except (ImportError, OSError):
        return False


#: Age after which a named temporary file that cannot be locked (a file system without
#: flock) is taken as left by a killed run.
STALE_TEMPORARY_S = 3600


def _remove_stale_temporaries(final: Path) -> None:
    """Remove the ``.NAME.xxxxxxxx.tmp`` files beside ``final`` left by killed runs: a live
    run holds an ``fcntl.flock`` on its own (:meth:`_TempFile._mkstemp`, and on the unnamed
    file it links under such a name while replacing), so a file whose lock this process can
    take belongs to no live run. Where locks are not available, files older than an hour."""
    import re as _re
    import time

    pattern = _re.compile(_re.escape(f".{final.name[:64]}.") + r"[A-Za-z0-9_]{8}\.tmp")
    now = time.time()
    try:
        with os.scandir(final.parent if str(final.parent) else ".") as it:
            for entry in it:
                if not pattern.fullmatch(entry.name):
                    continue
                with contextlib.suppress(OSError):
                    if not entry.is_file(follow_symlinks=False):
                        continue
                    fd = os.open(entry.path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0) | os.O_NOFOLLOW)
                    try:
                        try:
                            import fcntl

                            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                            free = True
                        except BlockingIOError:
                            continue          # a live run's
                        except (ImportError, OSError):
                            free = now - os.fstat(fd).st_mtime > STALE_TEMPORARY_S
                        if free:
                            os.unlink(entry.path)
                    finally:
                        os.close(fd)
    except OSError:
        pass


def _linkat(src: str, dst: Path) -> None:
    """``linkat(AT_FDCWD, src, dirfd, name, AT_SYMLINK_FOLLOW)``: give the unnamed file
    behind ``/proc/self/fd/N`` a name. A directory fd is passed because CPython calls plain
    ``link()`` (which does not follow the magic link: EXDEV) without one."""
    folder = os.open(dst.parent if str(dst.parent) else ".", os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.link(src, dst.name, dst_dir_fd=folder, follow_symlinks=True)
    finally:
        os.close(folder)


def _open_error(exc: OSError, where: str) -> AppearError:
    return AppearError(f"cannot write the output: {exc.strerror or exc}", where=where)


def _write_fault(exc: BaseException) -> str | None:
    """The strerror of a write fault (ENOSPC, EROFS...) behind ``exc``, else None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, AppearError):
            return None
        if isinstance(exc, OSError) and exc.errno in _WRITE_FAULTS:
            return exc.strerror or str(exc)
        exc = exc.__cause__ or exc.__context__
    return None


def _final_target(target: Path) -> Path:
    """Where the file is linked: a symlink's target (written through), else ``target``."""
    if target.is_symlink():
        return Path(os.path.realpath(target))
    return target


def require_file(path: str | os.PathLike, what: str = "file") -> Path:
    """``path`` as a :class:`Path` if it is an existing regular file.

    Parameters
    ----------
    path : str or os.PathLike
        The input file.
    what : str, optional
        What the file is, in the message (``"gonio file"``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    AppearError
        Naming it, saying whether it is missing, a directory, a device, a symlink loop or a
        name too long.
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise AppearError(f"{what} not found", where=str(p)) from None
        if exc.errno == errno.ELOOP:
            raise AppearError(f"{what} is a symlink loop", where=_short(p)) from None
        if exc.errno == errno.ENAMETOOLONG:
            raise AppearError(f"{what} name is too long for the file system", where=_short(p)) from None
        raise AppearError(f"cannot read the {what}: {exc.strerror}", where=_short(p)) from None
    if stat.S_ISDIR(st.st_mode):
        article = "an" if what[:1].lower() in "aeiou" else "a"
        raise AppearError(f"is a directory, not {article} {what}", where=str(p))
    if not stat.S_ISREG(st.st_mode):
        raise AppearError(f"is a {_kind(st.st_mode)}, not a regular file ({what})", where=str(p))
    return p


def _short(p) -> str:
    """A path for messages: very long names are shortened (a 5,000-character name)."""
    s = str(p)
    return s if len(s) <= 240 else f"{s[:120]}...{s[-100:]} ({len(s)} characters)"


def _kind(mode: int) -> str:
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "device"
    if stat.S_ISFIFO(mode):
        return "FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "socket"
    if stat.S_ISDIR(mode):
        return "directory"
    return "special file"


def check_output(path: str | os.PathLike, inputs: tuple = (),
                 suffixes: tuple[str, ...] | None = None) -> Path:
    """Refuse ``path`` as an output (AppearError) before anything is written; returns the folder.

    Commands with several outputs check them all before writing the first, so that a bad
    second output leaves no first one behind.

    Refused: an input (``inputs``), a folder or a name ending in ``/``, a device, FIFO or
    socket (or a symlink to one), a symlink loop, an existing read-only file, a missing or
    non-writable folder, a name too long for the file system, and, with ``suffixes``, an
    extension naming another format.

    Parameters
    ----------
    path, inputs, suffixes
        As :func:`atomic_output`.

    Returns
    -------
    Path
        The folder of ``path`` (``.`` for a bare name).

    Raises
    ------
    AppearError
        One of the refusals above.
    """
    raw = os.fspath(path)
    target = Path(raw)
    where = _short(target)
    if not raw or raw.endswith(("/", os.sep)) or target.name in ("", ".", ".."):
        raise AppearError("names a folder, not an output file", where=where or "''")
    if suffixes is not None and target.suffix.lower() not in suffixes:
        raise AppearError(f"the output is written as {_format_name(suffixes)}: give a name "
                          f"ending in {' or '.join(suffixes)} (got {target.suffix or 'no extension'!r})",
                          where=where)
    for src in inputs:
        try:
            if Path(src).resolve() == target.resolve():
                raise AppearError("output would overwrite an input file", where=where)
        except (OSError, RuntimeError):
            pass
    try:
        st = target.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise AppearError("output is a symlink loop", where=where) from None
        if exc.errno == errno.ENAMETOOLONG:
            raise AppearError("output name is too long for the file system", where=where) from None
        if exc.errno == errno.ENOTDIR:
            raise AppearError("output folder does not exist (a part of it is a file)",
                              where=where) from None
        raise AppearError(f"cannot use the output: {exc.strerror}", where=where) from None
    final = target
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise AppearError("is a directory, not an output file", where=where)
        if not stat.S_ISREG(st.st_mode):
            raise AppearError(f"is a {_kind(st.st_mode)}: refusing to replace it with a "
                              f"regular file", where=where)
        if not st.st_mode & 0o222 or not os.access(target, os.W_OK):
            # a file without write permission is kept even for root, as it was protected
            raise AppearError("output file is read-only", where=where)
        final = _final_target(target)
    elif target.is_symlink():
        final = _final_target(target)      # a dangling link: written where it points
    parent = final.parent if str(final.parent) else Path(".")
    try:
        if not parent.is_dir():
            raise AppearError("output folder does not exist", where=_short(parent))
    except OSError as exc:
        raise AppearError(f"output folder cannot be used: {exc.strerror}", where=_short(parent)) from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise AppearError("output folder is not writable", where=_short(parent))
    try:
        name_max = os.pathconf(parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    if len(os.fsencode(final.name)) > name_max:
        raise AppearError(f"output name is too long for the file system (more than {name_max} "
                          f"bytes)", where=where)
    return Path(target.parent) if str(target.parent) else Path(".")


def _format_name(suffixes: tuple[str, ...]) -> str:
    names = {".tif": "TIFF", ".tiff": "TIFF", ".png": "PNG", ".json": "JSON", ".csv": "CSV",
             ".txt": "CGATS / text", ".xml": "XML", ".icc": "an ICC profile"}
    return names.get(suffixes[0], suffixes[0])


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike, text: str, inputs: tuple = ()) -> None:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    text : str
        Its content.
    inputs : tuple, optional
        As :func:`atomic_output`.
    """
    with atomic_output(path, inputs) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")


def dumps_json(obj, where: str | None = None) -> str:
    """Deterministic JSON: sorted keys, 2-space indent, floats as repr (round-trip).

    NaN and infinities are never written (JSON has no such numbers): a value that is one
    raises an :class:`AppearError` naming its key path (``results.patch 3.dE00``), so a
    computation that overflowed is reported instead of written as invalid JSON.

    Parameters
    ----------
    obj : object
        Dicts, lists, strings, numbers, booleans and None.
    where : str, optional
        The output named in an error.

    Returns
    -------
    str
        The JSON text, ending with a line end.

    Raises
    ------
    AppearError
        A NaN or infinity in ``obj``.
    """
    try:
        return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"
    except ValueError:
        bad = _non_finite(obj, "")
        if bad is None:
            raise
        raise AppearError(f"the result holds a non-finite number ({bad[1]}) at {bad[0] or 'top level'}: "
                          f"not written (an input value overflowed?)", where=where) from None


def _non_finite(obj, key: str):
    """``(key path, value)`` of the first NaN / infinity in ``obj`` (sorted order)."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else (key, obj)
    if isinstance(obj, dict):
        for k in sorted(obj, key=str):
            hit = _non_finite(obj[k], f"{key}.{k}" if key else str(k))
            if hit:
                return hit
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            hit = _non_finite(v, f"{key}[{i}]")
            if hit:
                return hit
    return None


#: Deepest nesting of arrays / objects read from a JSON input file.
MAX_JSON_DEPTH = 256
#: Most digits of an integer (Python's own limit for int conversion is 4300).
MAX_JSON_DIGITS = 4000

_JSON_STRUCT = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]')


def parse_json(text: str, where: str):
    """Parse JSON from an input file safely: every problem is an :class:`AppearError`.

    The error reads ``where:line: ...`` (never a traceback): syntax errors, nesting deeper
    than :data:`MAX_JSON_DEPTH` (100,000 brackets), integers of more than
    :data:`MAX_JSON_DIGITS` digits, numbers that overflow to infinity and the non-JSON
    constants ``NaN`` / ``Infinity``.

    Parameters
    ----------
    text : str
        The JSON text.
    where : str
        The file named in an error.

    Returns
    -------
    object
        The decoded value.

    Raises
    ------
    AppearError
        One of the problems above.
    """
    from appear_cli.errors import located

    if text.count("[") + text.count("{") > MAX_JSON_DEPTH:
        depth = 0
        for m in _JSON_STRUCT.finditer(text):
            c = m.group(0)
            if c in "[{":
                depth += 1
                if depth > MAX_JSON_DEPTH:
                    line = text.count("\n", 0, m.start()) + 1
                    raise AppearError(f"JSON nested more than {MAX_JSON_DEPTH} levels deep",
                                      where=located(where, line))
            elif c in "]}":
                depth -= 1

    def big_int(s: str):
        if len(s.lstrip("-")) > MAX_JSON_DIGITS:
            raise _JsonValue(f"an integer of {len(s.lstrip('-')):,} digits")
        return int(s)

    def finite(s: str):
        v = float(s)
        if not math.isfinite(v):
            raise _JsonValue(f"a number that overflows ({s[:30]}{'...' if len(s) > 30 else ''})")
        return v

    def constant(s: str):
        raise _JsonValue(f"{s} is not a JSON number")

    try:
        return json.loads(text, parse_int=big_int, parse_float=finite, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise AppearError(f"not valid JSON: {exc.msg}", where=located(where, exc.lineno)) from None
    except _JsonValue as exc:
        raise AppearError(f"not accepted in JSON: {exc}", where=where) from None
    except RecursionError:
        raise AppearError("JSON nested too deeply", where=where) from None


class _JsonValue(ValueError):
    """A JSON value refused by :func:`parse_json`."""


#: Largest JSON input file read (model, fit, slopes and primaries files are kilobytes).
MAX_JSON_FILE_BYTES = 256 * 1024 * 1024


def read_json(path: str | os.PathLike, what: str = "JSON file"):
    """The JSON value of an input file: the one JSON loader of the project.

    :func:`require_file`, a size cap (:data:`MAX_JSON_FILE_BYTES`), UTF-8, then
    :func:`parse_json` (depth, digits, NaN refused).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.
    what : str, optional
        What the file is, in messages.

    Returns
    -------
    object
        As :func:`parse_json`.

    Raises
    ------
    AppearError
        Every problem, naming the file (and line).
    """
    p = require_file(path, what)
    size = p.stat().st_size
    if size > MAX_JSON_FILE_BYTES:
        raise AppearError(f"{what} of {size:,} bytes, more than the {MAX_JSON_FILE_BYTES:,} read",
                          where=str(p))
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise AppearError(f"not a {what} (not UTF-8 text)", where=str(p)) from None
    except OSError as exc:
        raise AppearError(f"cannot read the {what}: {exc.strerror or exc}", where=str(p)) from None
    if not text.strip():
        raise AppearError(f"the {what} is empty", where=str(p))
    return parse_json(text, str(p))


def write_json(path: str | os.PathLike, obj, inputs: tuple = ()) -> None:
    """Write ``obj`` as deterministic JSON to ``path`` atomically.

    NaN / inf are refused before the output is touched (see :func:`dumps_json`).

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    obj : object
        As :func:`dumps_json`.
    inputs : tuple, optional
        As :func:`atomic_output`.
    """
    text = dumps_json(obj, where=str(path))
    write_text(path, text, inputs)
