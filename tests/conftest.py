"""Shared test fixtures.

``shared_dir`` is ``../shared`` beside the checkout (measured data, iccMAX conformance kit);
tests that need it skip, saying why, where it is absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"
FIXTURES = ROOT / "fixtures"


def shared_path(*parts: str) -> Path:
    """Path below ``../shared``; skips the calling test when it does not exist."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent (the shared data folder beside the checkout is needed)")
    return path


@pytest.fixture
def shared_dir() -> Path:
    return shared_path()


@pytest.fixture
def fixtures_dir() -> Path:
    return FIXTURES


@pytest.fixture(scope="session")
def small_demo(tmp_path_factory) -> Path:
    """``appear demo --size small`` run once per test session (several test files read it;
    none may write into it)."""
    from click.testing import CliRunner

    from appear_cli.cli import main

    out = tmp_path_factory.mktemp("demo") / "appear-demo"
    r = CliRunner().invoke(main, ["demo", "-o", str(out), "--size", "small", "-q"], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    assert "open " in r.output
    return out
