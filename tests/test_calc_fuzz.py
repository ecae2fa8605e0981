"""Random calculator functions never crash the engine: they run, or raise AppearError."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.ops import BINARY, SCALAR, TRIPLE, UNARY
from appear_cli.iccmax.mpe.calculator import calculator_from_text

EDGE = np.array([np.nan, np.inf, -np.inf, -1000.5, 1000.5, -1.0, 0.0, 1.0], dtype=np.float32)
SUB = ('<MatrixElement InputChannels="2" OutputChannels="1"><MatrixData>1 2</MatrixData></MatrixElement>'
       '<CLutElement InputChannels="2" OutputChannels="2"><GridPoints>2 2</GridPoints>'
       "<TableData>0 0 1 0 0 1 1 1</TableData></CLutElement>"
       '<TintArrayElement InputChannels="1" OutputChannels="2"><float32NumberType><Data>0 1 2 3'
       "</Data></float32NumberType></TintArrayElement>")
WORDS = (list(UNARY) + list(BINARY) + list(SCALAR) + list(TRIPLE)
         + ["sum", "prod", "min", "max", "and", "or", "flip", "copy", "posd", "pop", "rotl",
            "rotr", "tran", "solv", "in", "out", "tget", "tput", "tsav", "mtx", "clut", "tint",
            "elem", "curv", "pi", "NaN", "+INF", "-INF", "env", "if", "sel", "1", "0.5", "-2",
            "{", "}", "else", "case", "dflt", "bogus"])


def random_function(rng) -> str:
    parts = ["{", "in(0,4)"]
    for _ in range(rng.integers(1, 12)):
        w = WORDS[rng.integers(len(WORDS))]
        r = rng.random()
        if w == "env":
            parts.append("env(tI)")
        elif r < 0.4:
            parts.append(f"{w}({rng.integers(0, 5)})")
        elif r < 0.7:
            parts.append(f"{w}[{rng.integers(0, 4)},{rng.integers(1, 4)}]")
        else:
            parts.append(w)
        if w in ("if", "case", "dflt", "else"):
            parts.append("{ 1 }" if rng.random() < 0.7 else "{ pop 2 3 }")
    parts += ["out(0,2)", "}"]
    return " ".join(parts)


@pytest.mark.parametrize("seed", range(6))
def test_random_functions_never_crash(seed):
    rng = np.random.default_rng(seed)
    accepted = 0
    x = np.stack([np.roll(EDGE, k) for k in range(4)], axis=1)
    for _ in range(400):
        f = random_function(rng)
        try:
            e = calculator_from_text(f, 4, 2, sub_elements_xml=SUB)
        except AppearError:
            continue
        accepted += 1
        y = e.apply(x, env={"tI": 2.0})
        assert y.shape == (8, 2) and y.dtype == np.float32
        # the same pixels one at a time agree with the block (masked branches)
        for i in (0, 5):
            z = e.apply(x[i:i + 1], env={"tI": 2.0})
            assert np.array_equal(np.isnan(z[0]), np.isnan(y[i]))
            assert np.array_equal(np.nan_to_num(z[0]), np.nan_to_num(y[i]))
    assert accepted > 10


def test_deep_nesting_refused():
    f = "{ in(0) " + "1 if { " * 300 + "1 " + "} " * 300 + "out(0) }"
    with pytest.raises(AppearError, match="nested more than"):
        calculator_from_text(f, 1, 1)
