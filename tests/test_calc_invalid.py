"""Invalid calculator functions are refused with a clear AppearError, never a crash."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe import parse_mpe
from appear_cli.iccmax.mpe.calculator import calculator_from_text
from appear_cli.iccmax.xmlsafe import parse_xml_string
from tests.conftest import SHARED, shared_path

INVALID = sorted((SHARED / "iccmax-conformance" / "profiles" / "CalcTest" / "invalid").glob("*.xml"))


from tools.replay import invalid_profile_errors as _errors


def test_all_77_invalid_profiles_present():
    shared_path("iccmax-conformance", "profiles", "CalcTest", "invalid")
    assert len(INVALID) == 77


@pytest.mark.parametrize("path", INVALID, ids=[p.stem for p in INVALID])
def test_reference_invalid_profile_rejected(path):
    msgs = _errors(path)
    assert msgs, "accepted"
    text = " ".join(msgs)
    assert str(path) in text                     # names the file
    if path.stem.startswith("calcOverMem"):
        assert "temporary memory" in text
    elif path.stem in ("calcUnderStack_rotl", "calcUnderStack_rotr"):
        assert "explicit" in text
    elif "unknown operation" in text:           # fLab / tLab spellings older than iccMAX's
        assert path.stem.split("_", 1)[1] in text
    else:
        assert "stack underflow" in text


@pytest.mark.parametrize("function, n_in, n_out, needle", [
    ("{ in(0) foo out(0) }", 1, 1, "unknown operation 'foo'"),
    ("{ in(0,4) out(0) }", 3, 1, "reads past the 3 input channels"),
    ("{ in(0) out(1) }", 1, 1, "writes past the 1 output channels"),
    ("{ add }", 1, 1, "stack underflow at operation 'add'"),
    ("{ in(0) if { pop pop } out(0) }", 1, 1, "stack underflow"),
    ("{ in(0) 1 if { pop 5 } else { } out(0) }", 1, 1, None),
    ("{ in(0) if { 1 } else { pop } out(0) }", 1, 1, "stack underflow at operation 'pop"),
    ("{ in(0) in(0) if { 1 } else { } pop out(0) }", 1, 1, "stack underflow at operation 'out"),
    ("{ in(0) tget[65535,2] out(0) }", 1, 1, "temporary memory"),
    ("{ in(0) mtx(0) out(0) }", 1, 1, "no sub-element with index 0"),
    ("{ in(0) else { 1 } out(0) }", 1, 1, "without its 'if'"),
    ("{ in(0) sel 1 out(0) }", 1, 1, "case operator does not follow"),
    ("in(0) out(0)", 1, 1, "must start with '{'"),
    ("{ in(0) out(0)", 1, 1, "closing"),
    ("{ in(0) if 1 out(0) }", 1, 1, "must be followed by a { block }"),
    ("{ env out(0) }", 1, 1, "env without"),
    ("{ in(0) 2 rotl out(0) }", 1, 1, "explicit"),
    ("{ }", 1, 1, "empty"),
])
def test_invalid_functions(function, n_in, n_out, needle):
    if needle is None:                   # a valid one, for contrast
        calculator_from_text(function, n_in, n_out)
        return
    with pytest.raises(AppearError) as exc:
        calculator_from_text(function, n_in, n_out)
    assert needle in str(exc.value)


def test_stack_overflow_detected():
    text = "{ " + "1 copy(1,65535) " + "out(0) }"
    with pytest.raises(AppearError, match="stack overflow"):
        calculator_from_text(text, 1, 1)


def test_sub_element_type_checked():
    sub = '<MatrixElement InputChannels="1" OutputChannels="1"><MatrixData>2</MatrixData></MatrixElement>'
    e = calculator_from_text("{ in(0) mtx(0) out(0) }", 1, 1, sub_elements_xml=sub)
    assert e.apply(np.array([[3.0]]))[0, 0] == 6.0
    with pytest.raises(AppearError, match="is a MatrixElement, 'curv' needs a CurveSetElement"):
        calculator_from_text("{ in(0) curv(0) out(0) }", 1, 1, sub_elements_xml=sub)


def test_named_reference_unknown():
    with pytest.raises(AppearError, match="unknown sub-element reference"):
        calculator_from_text("{ in(0) mtx{nothere} out(0) }", 1, 1)


def test_macro_recursion_and_undefined():
    base = '<CalculatorElement InputChannels="1" OutputChannels="1"><Macros>{}</Macros>' \
           '<MainFunction>{{ in(0) call{{a}} out(0) }}</MainFunction></CalculatorElement>'
    from appear_cli.iccmax.mpe import parse_element
    node = parse_xml_string(base.format('<Macro Name="a">call{b}</Macro><Macro Name="b">call{a}</Macro>'))
    with pytest.raises(AppearError, match="recursion"):
        parse_element(node, ".")
    node = parse_xml_string(base.format('<Macro Name="a">call{zz}</Macro>'))
    with pytest.raises(AppearError, match="undefined macro"):
        parse_element(node, ".")


def test_chain_channel_mismatch(tmp_path):
    xml = ('<multiProcessElementType><MultiProcessElements InputChannels="3" OutputChannels="3">'
           '<MatrixElement InputChannels="3" OutputChannels="2"><MatrixData>1 0 0 0 1 0</MatrixData></MatrixElement>'
           '<MatrixElement InputChannels="3" OutputChannels="3"><MatrixData>1 0 0 0 1 0 0 0 1</MatrixData></MatrixElement>'
           '</MultiProcessElements></multiProcessElementType>')
    with pytest.raises(AppearError, match="gives 2 channels but"):
        parse_mpe(parse_xml_string(xml), tmp_path)
