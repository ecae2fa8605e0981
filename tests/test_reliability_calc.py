"""Calculator functions: caps checked while reading (text, token, operation and
macro-expansion counts) and number literals read as the reference's C ``strtod`` does."""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import random

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc import parser as calc_parser
from appear_cli.iccmax.calc import flatten as calc_flatten
from appear_cli.iccmax.calc.tokenizer import MAX_FUNCTION_CHARS, MAX_TOKEN_CHARS
from appear_cli.iccmax.mpe.calculator import calculator_from_text
from appear_cli.iccmax.xmlsafe import parse_xml_string
from appear_cli.iccmax.mpe import parse_element

_LIBC = ctypes.CDLL(ctypes.util.find_library("c"))
_LIBC.strtod.restype = ctypes.c_double
_LIBC.strtod.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p)]


def c_strtod(text: str) -> float:
    """The C library's strtod: the independent oracle for ``CIccFuncTokenizer::GetValue``."""
    return _LIBC.strtod(text.encode("ascii"), None)


def _run(function: str, n_out: int = 1, env=None) -> np.ndarray:
    e = calculator_from_text(function, 1, n_out)
    return e.apply(np.zeros((1, 1), np.float32), env=env).ravel()


@pytest.mark.parametrize("literal, value", [
    ("1.2.3", np.float32(1.2)), ("1e", 1.0), ("0x1F", 31.0), ("1_0", 1.0), (".", 0.0),
    ("-", 0.0), (".5e-1x", np.float32(0.05)), ("0x1.8p1", 3.0), ("-inf", -math.inf),
    ("1e39", math.inf), ("-0x", -0.0), ("007", 7.0),
])
def test_literals_read_as_the_reference_reads_them(literal, value):
    got = _run(f"{{ {literal} out(0) }}")[0]
    with np.errstate(over="ignore"):
        assert got == np.float32(c_strtod(literal)) == np.float32(value)
        assert math.copysign(1, got) == math.copysign(1, c_strtod(literal))


def test_env_with_empty_name_is_the_four_space_signature():
    # GetEnvSig pads a name shorter than 4 characters with spaces: env() is '    '
    assert list(_run("{ env() out(0,2) }", 2, env={"": 7.0})) == [7.0, 1.0]
    assert list(_run("{ env() out(0,2) }", 2, env={"tI": 7.0})) == [0.0, 0.0]


def test_strtod_matches_libc_on_random_literals():
    rng = random.Random(13)
    alphabet = "0123456789.eE+-xXpPabcdfinINFtyAN_"
    for _ in range(3000):
        tok = rng.choice("0123456789.-") + "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 12)))
        ours, ref = calc_parser._strtod(tok), c_strtod(tok)
        with np.errstate(over="ignore"):
            a, b = np.float32(ours), np.float32(ref)
        assert (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b)), tok


def test_six_megabyte_function_refused_at_once():
    text = "{ " + "in(0) 1.5 add out(0) " * 300_000 + "}"
    assert len(text) > MAX_FUNCTION_CHARS
    # refused from its length, before tokenizing (the message names the read cap); no timing here:
    # speed goals live in benchmarks, and a loaded machine must not fail this test
    with pytest.raises(AppearError, match=r"<function>.*characters: more than the 2,097,152 read"):
        calculator_from_text(text, 1, 1)


def test_huge_number_literal_refused_quickly():
    with pytest.raises(AppearError, match=f"at most {MAX_TOKEN_CHARS} are read"):
        calculator_from_text("{ " + "1" * 100_000 + " out(0) }", 1, 1)


def test_long_argument_list_refused():
    with pytest.raises(AppearError, match="a token of 5,004 characters"):
        calculator_from_text("{ in(" + "0" * 5000 + ") out(0) }", 1, 1)
    # the function parser's own tokenizer (plain mode) caps argument lists too
    with pytest.raises(AppearError, match="f.xml: an argument list longer than 256"):
        calc_parser.parse_function("{ in(" + "0" * 5000 + ") out(0) }", "f.xml")
    with pytest.raises(AppearError, match="without its closing"):
        calc_parser.parse_function("{ in(" + "0" * 5000 + " }", "f.xml")


def test_operation_count_is_capped_while_parsing(monkeypatch):
    monkeypatch.setattr(calc_parser, "MAX_OPS", 1000)
    calculator_from_text("{ " + "1 pop " * 450 + "in(0) out(0) }", 1, 1)        # 902 ops
    with pytest.raises(AppearError, match="more than 1,000 operations"):
        calculator_from_text("{ in(0) " + "if { 1 pop } " * 400 + "out(0) }", 1, 1)


def _macro_bomb(levels: int) -> str:
    macros = "<Macro Name='m0'>1 pop</Macro>" + "".join(
        f"<Macro Name='m{i}'>{' '.join(['call{m%d}' % (i - 1)] * 10)}</Macro>" for i in range(1, levels))
    return (f"<CalculatorElement InputChannels='1' OutputChannels='1'><Macros>{macros}</Macros>"
            f"<MainFunction>{{ call{{m{levels - 1}}} in(0) out(0) }}</MainFunction></CalculatorElement>")


def test_macro_bomb_refused_while_expanding():
    # 10^11 tokens: finishing at all shows the expansion stopped at the cap
    with pytest.raises(AppearError, match="tokens once its macros are expanded"):
        parse_element(parse_xml_string(_macro_bomb(12), "bomb.xml"), ".")


def test_macro_expansion_under_the_cap_still_works(monkeypatch):
    monkeypatch.setattr(calc_flatten, "MAX_TOKENS", 5000)
    e = parse_element(parse_xml_string(_macro_bomb(3), "m.xml"), ".")           # 200 tokens
    assert e.apply(np.array([[0.25]], np.float32))[0, 0] == np.float32(0.25)


def test_empty_index_part_is_its_default():
    # in(0,) : sscanf("(%u,%u)") reads 0 and leaves the count at its default (1 channel)
    assert list(_run("{ in(0,) out(0) }")) == [0.0]
