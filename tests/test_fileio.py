"""Atomic output files: renamed into place on success only, never over an input."""

import os

import pytest

from appear_cli.errors import AppearError
from appear_cli.fileio import atomic_output, dumps_json, write_json


def test_success_renames_with_ordinary_permissions(tmp_path):
    target = tmp_path / "out.txt"
    with atomic_output(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("x")
        assert not target.exists()
    assert target.read_text() == "x"
    mask = os.umask(0o022); os.umask(mask)
    assert (target.stat().st_mode & 0o777) == (0o666 & ~mask)
    assert list(tmp_path.iterdir()) == [target]


def test_failure_leaves_nothing(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_refuses_to_overwrite_an_input(tmp_path):
    src = tmp_path / "in.json"
    src.write_text("{}")
    with pytest.raises(AppearError, match="overwrite an input"):
        write_json(src, {"a": 1}, inputs=(src,))
    assert src.read_text() == "{}"


def test_json_is_deterministic():
    assert dumps_json({"b": 1, "a": [1.5, 2]}) == dumps_json({"a": [1.5, 2], "b": 1})
