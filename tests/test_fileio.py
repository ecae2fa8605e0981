"""Safe outputs: checked before writing, unnamed temporary file linked into place on
success, nothing left by a failure, SIGINT or SIGKILL, write faults reported."""

import contextlib
import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from appear_cli.errors import AppearError
from appear_cli.fileio import atomic_output, check_output, dumps_json, require_file, write_json

LINUX_TMPFILE = hasattr(os, "O_TMPFILE") and Path("/proc/self/fd").is_dir()


def _umask():
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_success_links_with_ordinary_permissions(tmp_path):
    target = tmp_path / "out.txt"
    with atomic_output(target) as tmp:
        tmp.write_text("x")
        assert not target.exists()
        assert list(tmp_path.iterdir()) == [] if LINUX_TMPFILE else len(list(tmp_path.iterdir())) == 1
    assert target.read_text() == "x"
    assert (target.stat().st_mode & 0o777) == (0o666 & ~_umask())
    assert list(tmp_path.iterdir()) == [target]


@pytest.mark.skipif(not LINUX_TMPFILE, reason="O_TMPFILE is Linux-only")
def test_linux_uses_an_unnamed_file(tmp_path):
    with atomic_output(tmp_path / "o.bin") as tmp:
        assert str(tmp).startswith("/proc/self/fd/")
        with open(tmp, "wb") as fh:               # reopened by name, truncated, rewritten
            fh.write(b"first")
        with open(tmp, "r+b") as fh:
            fh.write(b"F")
        assert os.listdir(tmp_path) == []
    assert (tmp_path / "o.bin").read_bytes() == b"First"


def test_replaces_an_existing_file_atomically(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with atomic_output(target) as tmp:
        tmp.write_text("new")
        assert target.read_text() == "old"
    assert target.read_text() == "new"
    assert os.listdir(tmp_path) == ["out.txt"]


def test_failure_leaves_nothing_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    target.write_text("kept")
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == ["out.txt"] and target.read_text() == "kept"


def test_fallback_without_o_tmpfile_cleans_up(tmp_path, monkeypatch):
    monkeypatch.delattr(os, "O_TMPFILE", raising=False)
    target = tmp_path / "out.txt"
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(target) as tmp:
            assert tmp.parent == tmp_path and tmp.name.startswith(".out.txt.")
            tmp.write_text("partial")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    with atomic_output(target) as tmp:
        tmp.write_text("done")
    assert os.listdir(tmp_path) == ["out.txt"]
    assert (target.stat().st_mode & 0o777) == (0o666 & ~_umask())


def test_symlink_output_is_written_through(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_json(link, {"a": 1})
    assert link.is_symlink() and json.loads(real.read_text()) == {"a": 1}


def test_refuses_to_overwrite_an_input(tmp_path):
    src = tmp_path / "in.json"
    src.write_text("{}")
    with pytest.raises(AppearError, match="overwrite an input"):
        write_json(src, {"a": 1}, inputs=(src,))
    assert src.read_text() == "{}"


def _fifo(tmp_path):
    p = tmp_path / "fifo"
    os.mkfifo(p)
    return p


def _link_to_null(tmp_path):
    p = tmp_path / "null-link"
    p.symlink_to("/dev/null")
    return p


def _loop(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.symlink_to(b)
    b.symlink_to(a)
    return a


def _read_only(tmp_path):
    p = tmp_path / "ro.txt"
    p.write_text("precious")
    p.chmod(0o444)
    return p


@pytest.mark.parametrize("make, needle", [
    (lambda t: Path("."), "folder"),
    (lambda t: t, "is a directory"),
    (lambda t: str(t / "new") + "/", "folder"),
    (lambda t: Path("/dev/null"), "is a device"),
    (_link_to_null, "is a device"),
    (_fifo, "FIFO"),
    (_loop, "symlink loop"),
    (_read_only, "read-only"),
    (lambda t: t / ("x" * 5000), "too long"),
    (lambda t: t / ("é" * 200), "too long"),
    (lambda t: t / "missing" / "o.txt", "folder does not exist"),
    (lambda t: t / "ro.txt" / "o.txt" if _read_only(t) else None, "folder does not exist"),
], ids=["dot", "folder", "slash", "device", "link-to-device", "fifo", "loop", "read-only",
        "5000-chars", "long-utf8", "missing-folder", "file-as-folder"])
def test_bad_outputs_refused_before_writing(tmp_path, make, needle):
    target = make(tmp_path)
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(AppearError, match=needle) as info:
        write_json(target, {"a": 1})
    assert len(str(info.value)) < 600                  # a long name is shortened
    assert sorted(os.listdir(tmp_path)) == before
    if needle == "read-only":
        assert Path(target).read_text() == "precious"
    assert Path("/dev/null").is_char_device()


def test_suffix_must_match_the_written_format(tmp_path):
    for name in ("o.csv", "o.png", "o"):
        with pytest.raises(AppearError, match=r"written as TIFF.*\.tif or \.tiff"):
            check_output(tmp_path / name, suffixes=(".tif", ".tiff"))
    assert check_output(tmp_path / "o.TIF", suffixes=(".tif", ".tiff")) == tmp_path


def test_json_is_deterministic():
    assert dumps_json({"b": 1, "a": [1.5, 2]}) == dumps_json({"a": [1.5, 2], "b": 1})


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), 1e308 * 10])
def test_json_never_holds_nan_or_infinity(tmp_path, value):
    target = tmp_path / "r.json"
    target.write_text("{}\n")
    with pytest.raises(AppearError, match=r"non-finite number .* at results\[1\]\.dE"):
        write_json(target, {"results": [{"dE": 1.0}, {"dE": value}]})
    assert target.read_text() == "{}\n" and os.listdir(tmp_path) == ["r.json"]


def test_write_fault_inside_becomes_an_error_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "o.txt"
    target.write_text("old")
    with pytest.raises(AppearError, match="No space left"):
        with atomic_output(target):
            try:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            except OSError as exc:                 # as the TIFF writer thread wraps it
                raise RuntimeError("TIFF writer failed") from exc
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["o.txt"]


@contextlib.contextmanager
def _tmpfs(path: Path, options: str):
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                       capture_output=True)
    if r.returncode:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], capture_output=True)


def test_full_disk_is_an_error_and_keeps_the_old_file(tmp_path):
    with _tmpfs(tmp_path / "small", "size=64k") as small:
        target = small / "big.txt"
        target.write_text("old")
        with pytest.raises(AppearError, match="No space left on device"):
            write_json(target, {"x": "y" * 400_000})
        assert target.read_text() == "old"
        assert os.listdir(small) == ["big.txt"]


def test_read_only_file_system_refused(tmp_path):
    with _tmpfs(tmp_path / "ro", "ro,size=64k") as ro:
        with pytest.raises(AppearError, match="not writable"):
            write_json(ro / "o.json", {})


def test_require_file_names_the_problem(tmp_path):
    with pytest.raises(AppearError, match="is a device"):
        require_file("/dev/null", "profile")
    with pytest.raises(AppearError, match="FIFO"):
        require_file(_fifo(tmp_path), "table")
    with pytest.raises(AppearError, match="symlink loop"):
        require_file(_loop(tmp_path), "table")
    with pytest.raises(AppearError, match="too long") as info:
        require_file(tmp_path / ("n" * 5000), "table")
    assert len(str(info.value)) < 600


# -- real signals in real subprocesses -------------------------------------------------------

_WRITER = textwrap.dedent("""
    import os, sys, time
    from appear_cli.fileio import atomic_output
    target, fallback = sys.argv[1], sys.argv[2] == "1"
    if fallback:
        del os.O_TMPFILE
    with atomic_output(target) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(b"x" * 4_000_000)
            fh.flush()
            print("ready", flush=True)
            while True:                         # keep writing until killed
                fh.write(b"y" * 65536)
                time.sleep(0.001)
""")


def _sigint_as_python_default():
    """For ``preexec_fn``: SIGINT back to its default in the child before it starts.

    A background job of a non-interactive shell (``make test &``) starts with SIGINT ignored,
    its children inherit that, and a Python started with SIGINT ignored installs no
    KeyboardInterrupt handler: the signal of these tests would then do nothing (the writer
    runs on, apply finishes) instead of interrupting the run under test.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _writer(tmp_path, fallback):
    target = tmp_path / "out.bin"
    target.write_bytes(b"previous")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target), "1" if fallback else "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            preexec_fn=_sigint_as_python_default)
    assert proc.stdout.readline().strip() == b"ready"
    time.sleep(0.05)
    return proc, target


@pytest.mark.skipif(not LINUX_TMPFILE, reason="O_TMPFILE is Linux-only")
def test_sigkill_leaves_nothing(tmp_path):
    proc, target = _writer(tmp_path, fallback=False)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert os.listdir(tmp_path) == ["out.bin"] and target.read_bytes() == b"previous"


@pytest.mark.parametrize("fallback", [False, True], ids=["o_tmpfile", "named-fallback"])
def test_sigint_cleans_up(tmp_path, fallback):
    if not fallback and not LINUX_TMPFILE:
        pytest.skip("O_TMPFILE is Linux-only")
    proc, target = _writer(tmp_path, fallback)
    proc.send_signal(signal.SIGINT)
    proc.wait(10)
    assert proc.returncode != 0 and b"KeyboardInterrupt" in proc.stderr.read()
    assert os.listdir(tmp_path) == ["out.bin"] and target.read_bytes() == b"previous"


@pytest.mark.parametrize("preview, needle", [("missing/p.png", "output folder does not exist"),
                                             ("p.jpg", "written as PNG"), (".", "folder")])
def test_apply_checks_the_preview_before_writing_the_image(tmp_path, preview, needle):
    import numpy as np
    from click.testing import CliRunner

    from appear_cli.cli import main
    from appear_cli.io import tiff

    profile = Path(__file__).resolve().parents[1] / "fixtures" / "golden" / "mvis-ward.xml"
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.full((4, 4, 5), 0.3, np.float32))
    out = tmp_path / "out.tif"
    out.write_bytes(b"previous result")
    target = preview if preview == "." else str(tmp_path / preview)
    r = CliRunner().invoke(main, ["apply", str(profile), str(src), str(out), "--preview", target])
    assert r.exit_code == 2 and needle in r.output, r.output
    assert out.read_bytes() == b"previous result"
    assert sorted(os.listdir(tmp_path)) == ["in.tif", "out.tif"]


def test_apply_refuses_a_tiff_result_under_another_format_name(tmp_path):
    import numpy as np
    from click.testing import CliRunner

    from appear_cli.cli import main
    from appear_cli.io import tiff

    profile = Path(__file__).resolve().parents[1] / "fixtures" / "golden" / "mvis-ward.xml"
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.full((4, 4, 5), 0.3, np.float32))
    for name in ("o.png", "o.csv"):
        r = CliRunner().invoke(main, ["apply", str(profile), str(src), str(tmp_path / name)])
        assert r.exit_code == 2 and "written as TIFF" in r.output, r.output
    assert sorted(os.listdir(tmp_path)) == ["in.tif"]


def test_stale_temporaries_of_killed_runs_are_removed(tmp_path):
    """A named temporary is removed by the next success when no live run holds its flock
    (whatever its age); one a live run holds is kept, and so are other outputs'."""
    import fcntl

    old = tmp_path / ".out.txt.abcd1234.tmp"          # as mkstemp names them
    old.write_bytes(b"x" * 1000)
    unlocked = tmp_path / ".out.txt.ijkl9012.tmp"     # a killed run's, seconds old: removed
    unlocked.write_bytes(b"w")
    live = tmp_path / ".out.txt.efgh5678.tmp"         # a run writing right now: kept
    live.write_bytes(b"y")
    other = tmp_path / ".other.txt.abcd1234.tmp"      # another output's: kept
    other.write_bytes(b"z")
    fd = os.open(live, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)                # as the live run holds it
        write_json(tmp_path / "out.txt", {"a": 1})
    finally:
        os.close(fd)
    assert sorted(os.listdir(tmp_path)) == [".other.txt.abcd1234.tmp", ".out.txt.efgh5678.tmp",
                                            "out.txt"]


def test_sigkilled_named_fallback_temporary_is_removed_by_the_next_run(tmp_path):
    """Without O_TMPFILE the temporary has a name, which SIGKILL leaves; its flock dies with
    the run, so the next run writing that output removes it."""
    proc, target = _writer(tmp_path, fallback=True)
    left = [n for n in os.listdir(tmp_path) if n.endswith(".tmp")]
    assert len(left) == 1                              # the live run's, locked
    write_json(tmp_path / "other.json", {"b": 2})      # another output: not its business
    write_json(tmp_path / "out.bin.json", {"b": 2})
    assert left[0] in os.listdir(tmp_path)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert left[0] in os.listdir(tmp_path)             # SIGKILL left it
    write_json(target, {"c": 3})
    assert sorted(os.listdir(tmp_path)) == ["other.json", "out.bin", "out.bin.json"]
    assert json.loads(target.read_text()) == {"c": 3}


@pytest.mark.parametrize("delay", [0.3, 1.0, 2.5])
def test_sigint_to_apply_at_any_moment_leaves_the_old_output_or_a_whole_new_one(tmp_path, delay):
    """The issue's case: SIGINT near the last block left hundreds of MB of .NAME.xxxx.tmp."""
    import numpy as np
    import tifffile

    from appear_cli.io import tiff

    profile = Path(__file__).resolve().parents[1] / "fixtures" / "golden" / "mvis-ward.xml"
    src = tmp_path / "in.tif"
    tiff.write_tiff(src, np.full((600, 400, 5), 0.3, np.float32))
    out = tmp_path / "out.tif"
    out.write_bytes(b"previous result")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-m", "appear_cli", "apply", str(profile), str(src),
                             str(out), "--block-rows", "16"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_sigint_as_python_default)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    proc.wait(120)
    assert sorted(os.listdir(tmp_path)) == ["in.tif", "out.tif"]
    if out.read_bytes() != b"previous result":      # it had finished: a whole image
        assert tifffile.imread(out).shape[:2] == (600, 400)


@pytest.mark.parametrize("name", ["o.tif", "o.png", "o.json"])
def test_apply_refuses_a_colour_data_result_under_another_format_name(tmp_path, name):
    from click.testing import CliRunner

    from appear_cli.cli import main

    profile = Path(__file__).resolve().parents[1] / "fixtures" / "golden" / "mvis-ward.xml"
    data = tmp_path / "in.csv"
    data.write_text("Rd_X,Rd_Y,Rd_Z,ks,m\n0.4,0.4,0.3,0.05,0.2\n")
    r = CliRunner().invoke(main, ["apply", str(profile), str(data), str(tmp_path / name)])
    assert r.exit_code == 2 and "written as CSV (.csv) or the reference's text format" in r.output
    assert os.listdir(tmp_path) == ["in.csv"]


def test_read_json_is_the_one_careful_loader(tmp_path):
    """read_json: missing, folder, not UTF-8, empty, deep nesting, NaN: errors naming the file."""
    import pytest

    from appear_cli.errors import AppearError
    from appear_cli.fileio import read_json

    good = tmp_path / "a.json"
    good.write_text('{"x": [1, 2.5]}')
    assert read_json(good) == {"x": [1, 2.5]}
    cases = [(tmp_path / "missing.json", None, "not found"),
             (tmp_path, None, "is a directory"),
             (tmp_path / "latin.json", "\u00e9".encode("latin-1"), "not UTF-8"),
             (tmp_path / "empty.json", b"  \n", "is empty"),
             (tmp_path / "deep.json", b"[" * 100_000 + b"]" * 100_000, "nested more than"),
             (tmp_path / "nan.json", b'{"x": NaN}', "NaN is not a JSON number"),
             (tmp_path / "bad.json", b'{"x": 1,\n}', "bad.json:2: not valid JSON")]
    for path, data, needle in cases:
        if data is not None:
            path.write_bytes(data)
        with pytest.raises(AppearError, match=needle) as e:
            read_json(path, "fit file")
        assert str(path) in str(e.value) or path == tmp_path
