"""Binary profile codec: framework checks against the reference's binaries.

The reference's binary form of 141 profiles (``binary/`` of the conformance kit) is the
independent truth: the profile ID the reference wrote is the MD5 of ICC.1 7.2.18 we compute;
number encodings round as the reference's; truncated files are clear errors. (Encoding and
the decode -> encode identity on all 141: tests/test_binary_conformance.py.)
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax import binary
from appear_cli.iccmax.binary.header import profile_id
from appear_cli.iccmax.binary.numbers import float_to_f16, parse_numbers, to_s15f16
from tests.conftest import shared_path


def _manifest():
    root = shared_path("iccmax-conformance", "binary")
    return root, json.loads((root / "manifest.json").read_text())


def test_manifest_bytes_and_profile_ids():
    root, manifest = _manifest()
    assert len(manifest) == 141
    for name, entry in manifest.items():
        data = (root / name).read_bytes()
        assert hashlib.sha256(data).hexdigest() == entry["sha256"]
        assert profile_id(data) == data[84:100], name


def test_s15fixed16_and_float16_rounding():
    # icDtoF: float32 first, then round half away from zero
    assert to_s15f16(0.9642) == 0xF6D6 == round(float(np.float32(0.9642)) * 65536)
    assert to_s15f16(-1.0) == 0xFFFF0000
    assert to_s15f16(1e9) == 32767 << 16
    # icFtoF16 rounds ties up where IEEE rounds to even: 1 + 2^-11 is a tie
    tie = np.float32(1 + 2 ** -11)
    assert float_to_f16([tie])[0] == 0x3C01
    assert np.float16(tie).view(np.uint16) == 0x3C00
    assert float_to_f16([np.float32(np.nan)])[0] == 0xFE00
    rng = np.random.default_rng(5)
    x = (rng.standard_normal(20000) * 100).astype(np.float32)
    same = float_to_f16(x) == x.astype(np.float16).view(np.uint16)
    assert same.mean() > 0.999


def test_parse_numbers_like_the_reference():
    out = parse_numbers(" 1 2.5\n-3e2\tnan 1.2.3 x")
    assert out[:3].tolist() == [1.0, 2.5, -300.0]
    assert np.isnan(out[3]) and out[4] == 1.2 and out.size == 5


@pytest.mark.parametrize("cut", [0, 1, 40, 127, 128, 131, 140, 200, 400, 900, 2079])
def test_truncated_is_an_error(cut):
    root, _ = _manifest()
    data = (root / "Calc" / "CameraModel.icc").read_bytes()
    with pytest.raises(AppearError):
        binary.decode(data[:cut], "cut.icc")
