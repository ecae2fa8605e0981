"""The renderer: float32 round-trip numbers, escaping, signatures, strict templates."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.templates import cdata, f32, f32_list, f32_rows, render, sig_count, xml_text


def test_f32_round_trips_float32_exactly():
    rng = np.random.default_rng(1)
    values = np.concatenate([rng.normal(0, 1, 3000), rng.normal(0, 1, 1000) * 10.0 ** rng.integers(-12, 12, 1000),
                             [0.0, -0.0, 1.0, -1.0, 1e-30, 3.4e38, 0.1, 1 / 3]])
    for v in values:
        text = f32(v)
        assert "e" not in text.lower()          # positional: no exponent for calc tokenizers
        assert np.float32(float(text)) == np.float32(v), (v, text)


def test_f32_is_short_and_stable():
    assert f32(0.1) == "0.1"
    assert f32(1.0) == "1"
    assert f32(100) == "100"
    assert f32(-2.5e-6) == "-0.0000025"
    assert f32(-0.0) == "0"
    assert f32(np.float64(0.9642)) == "0.9642"


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 1e39])
def test_f32_refuses_non_finite(bad):
    with pytest.raises(AppearError, match="matrix"):
        f32(bad, "matrix")


def test_lists_and_rows():
    assert f32_list([1, 0.5, -2]) == "1 0.5 -2"
    assert f32_rows([[1, 2], [3, 4]], "  ") == "  1 2\n  3 4"
    with pytest.raises(AppearError, match=r"m\[1\]\[0\]"):
        f32_rows([[1, 2], [np.nan, 4]], where="m")


def test_escaping():
    assert xml_text('a<b & "c">') == "a&lt;b &amp; &quot;c&quot;&gt;"
    assert cdata("x]]>y") == "x]]]]><![CDATA[>y"


def test_signatures_are_hexadecimal_counts():
    # the reference's own files: 36 bands -> nc0024, 17 MCS channels -> mc0011
    assert sig_count("nc", 36) == "nc0024"
    assert sig_count("mc", 17) == "mc0011"
    assert sig_count("nc", 31) == "nc001F"
    with pytest.raises(AppearError):
        sig_count("nc", 0)


def test_strict_undefined(tmp_path):
    (tmp_path / "t.j2").write_text("{{ present }} {{ missing }}")
    with pytest.raises(AppearError, match="missing"):
        render("t.j2", {"present": 1}, template_dir=tmp_path)
    assert render("t.j2", {"present": 1, "missing": 2}, template_dir=tmp_path) == "1 2\n"
