"""Every ``-debugcalc`` trace of the conformance kit reproduced operation by operation.

The reference printed the whole stack after each operation (``%.9g``); our trace mode must
print the same operations with the same stack values (NaN sign ignored, float32 round-off
allowed: 1e-5 relative).
"""

from __future__ import annotations

import pytest

from tools.replay import parse_trace_lines, replay
from tests.conftest import SHARED, shared_path

TRACES = sorted((SHARED / "iccmax-conformance" / "traces").glob("*.json"))


@pytest.mark.parametrize("trace_json", TRACES, ids=[t.stem for t in TRACES])
def test_trace_reproduced(trace_json):
    profiles = shared_path("iccmax-conformance", "profiles")
    matched, total, failures = replay(trace_json, profiles)
    assert not failures, failures[:3]
    assert matched == total


def test_some_traces_exist():
    shared_path("iccmax-conformance", "traces")
    assert len(TRACES) >= 40


def test_trace_format_of_a_simple_program():
    from appear_cli.iccmax.calc.trace import trace
    from appear_cli.iccmax.mpe.calculator import calculator_from_text

    e = calculator_from_text("{ in(0,2) 2 gama(2) sum 1 gt if { 1 } else { 0 } out(0) }", 2, 1)
    lines = trace(e, [[1.0, 0.5]])
    assert lines[0] == "; Begin Calc Apply"
    assert lines[1] == ";       in[0,2]     1 0.5"
    assert lines[2] == ";          data     1 0.5 2"
    assert lines[3] == ";       gama[2]     1 0.25"
    assert lines[4] == ";           sum     1.25"
    assert lines[7] == "; Start:     if     1"
    assert lines[9] == "; End:       if     1"
    assert lines[10] == "; "
    assert lines[-2:] == ["; End Calculator Apply", "; "]
    blocks = parse_trace_lines(lines)
    assert len(blocks) == 1
    two = trace(e, [[9.0, 9.0], [1.0, 0.5], [0.0, 0.0]], pixels=[1])
    assert two == lines                                   # chosen pixels only
    import io
    buf = io.StringIO()
    assert trace(e, [[1.0, 0.5]], stream=buf) == [] and buf.getvalue() == "\n".join(lines) + "\n"
