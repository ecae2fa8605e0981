"""Small input checks: -e names that can match no variable and values that are not plain
finite float32 numbers are refused."""

from __future__ import annotations

import os

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.ops import env_signature
from appear_cli.iccmax.mpe.base import env_assignment


@pytest.mark.parametrize("text, want", [
    ("tI=30", ("tI", 30.0)), ("bkgX=0.9505", ("bkgX", 0.9505)), (" tR = -1.5e2 ", ("tR", -150.0)),
    ("74492020=2", ("74492020", 2.0)), ("a=.5", ("a", 0.5)), ("x=3.4e38", ("x", 3.4e38)),
])
def test_accepted_assignments(text, want):
    assert env_assignment(text) == want


def test_eight_hex_digits_are_the_signature_itself():
    name, _ = env_assignment("74492020=1")
    assert env_signature(name) == env_signature("tI")      # 't' 'I' ' ' ' '


@pytest.mark.parametrize("text, needle", [
    ("é=1", "can match no environment variable"), ("abcde=1", "can match no"),
    ("123456789=1", "can match no"), ("a b=1", "can match no"), ("tI", "NAME=VALUE"),
    ("=3", "NAME=VALUE"), ("tI=1e39", "overflows float32"), ("tI=-1e39", "overflows float32"),
    ("tI=١", "is not a number"), ("tI=1_0", "is not a number"), ("tI=x", "is not a number"),
    ("tI=nan", "not a finite number"), ("tI=-inf", "not a finite number"),
    ("tI=1e999", "overflows float32"), ("tI=", "is not a number"),
])
def test_refused_assignments(text, needle):
    with pytest.raises(AppearError, match=needle):
        env_assignment(text)
    assert np.float32(3.4e38) < np.inf                         # the float32 bound used


@pytest.mark.parametrize("arg", ["é=1", "tI=1e39", "tI=١"])
def test_apply_refuses_them_before_reading(tmp_path, arg):
    profile = os.path.join(os.path.dirname(__file__), "..", "fixtures", "golden", "mvis-ward.xml")
    data = tmp_path / "in.csv"
    data.write_text("Rd_X,Rd_Y,Rd_Z,ks,m\n0.4,0.4,0.3,0.05,0.2\n")
    out = tmp_path / "out.csv"
    r = CliRunner().invoke(main, ["apply", "-e", arg, profile, str(data), str(out)])
    assert r.exit_code == 2 and r.output.startswith(f"Error: -e {arg}: "), r.output
    assert not out.exists()
