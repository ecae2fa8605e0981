"""The iccMAX conformance kit, case by case: our CMM against the reference's recorded outputs.

Every case must match within 1e-5 absolute (Lab in real units). The cases listed in
:data:`KNOWN` do not, for the reason given; they are strict xfails, so a fix (here or in
the engine) shows up as an XPASS failure and the entry must then be removed. README.md
and docs/cmm.md explain each one. The four Named cases run on inputs the runner rebuilds
(the kit records no colour names; ``conformance.named_inputs``) and must match like the rest.
"""

from __future__ import annotations

import pytest

from tools import conformance
from tests.conftest import SHARED

KIT = SHARED / "iccmax-conformance"

_REF_SPECTRAL_PAD = ("reference quirk: the chain declares the spectral PCS as output but the "
                     "tag used is the colorimetric A2B3, so the reference pads 3 XYZ values "
                     "(in its internal encoding) with zeros to 33; we return the XYZ")
_REF_XYZ_TO_SPECTRAL = ("reference quirk: XYZ data is fed to a B2Dx tag that takes the "
                        "spectral PCS (36 or 33 channels), reading past the 3 values given; "
                        "we refuse this chain with an error")

#: case name -> reason it does not match (strict xfail).
KNOWN = {
    "Calc/CameraModel/fwd_A2B3_i3": _REF_SPECTRAL_PAD,
    "Calc/CameraModel/rev_B2D3_i3": _REF_XYZ_TO_SPECTRAL,
    "SpecRef/SixChanCameraRef/rev_B2D3_i3": _REF_XYZ_TO_SPECTRAL,
    "chains/srgbCalcTest_to_sRGBv4/chain": ("the chain's second profile, "
                                            "sRGB_v4_ICC_preference.xml, is absent from the kit"),
}


def _cases():
    if not (KIT / "cases").is_dir():
        return [pytest.param(None, marks=pytest.mark.skip(reason=f"{KIT} is absent"))]
    params = []
    for path in conformance.case_files(KIT):
        name = str(path.relative_to(KIT / "cases").with_suffix(""))
        marks = []
        if name in KNOWN:
            marks.append(pytest.mark.xfail(strict=True, reason=KNOWN[name]))
        params.append(pytest.param(path, id=name, marks=marks))
    return params


@pytest.mark.parametrize("path", _cases())
def test_case_matches_reference(path):
    result = conformance.run_case(path, KIT)
    assert result.error is None, result.error
    assert result.matched == result.total, (
        f"{result.matched}/{result.total} rows match, max error {result.max_error:.3g}, "
        f"first bad row {result.first_bad}")


def test_known_list_names_real_cases():
    if not (KIT / "cases").is_dir():
        pytest.skip(f"{KIT} is absent")
    names = {str(p.relative_to(KIT / "cases").with_suffix("")) for p in conformance.case_files(KIT)}
    assert set(KNOWN) <= names
    assert len(names) == 175


def test_compare_rules():
    import numpy as np

    ours = np.array([[0.0, np.nan, np.inf, 1.0]])
    ref = np.array([[5e-6, -np.nan, np.inf, 1.00002]])
    rows, err = conformance.compare(ours, ref)
    assert not rows[0] and err == pytest.approx(2e-5)
    rows, _ = conformance.compare(ours[:, :3], ref[:, :3])
    assert rows[0]
    # Lab in the reference's internal form is compared in real units: 1e-7 internal on a*
    # is 2.55e-5 in a*, a mismatch
    rows, _ = conformance.compare(np.array([[0.5, 0.5, 0.5]]), np.array([[0.5, 0.5 + 1e-7, 0.5]]),
                                  lab_internal=True)
    assert not rows[0]


def test_the_harnesses_are_tools_not_shipped():
    """The conformance harnesses live in the checkout's tools/ package, which the wheel's
    package list (pyproject.toml) leaves out; the library no longer holds them."""
    import importlib.util
    import tomllib
    from pathlib import Path

    import setuptools

    root = Path(__file__).resolve().parents[1]
    find = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    shipped = setuptools.find_packages(str(root), include=find["include"])
    assert "appear_cli.iccmax.cmm" in shipped
    assert not [p for p in shipped if p.split(".")[0] in ("tools", "tests")]
    assert {"conformance", "binary_conformance", "replay"} <= {p.stem for p in (root / "tools").glob("*.py")}
    for gone in ("appear_cli.iccmax.conformance", "appear_cli.iccmax.binary.conformance",
                 "appear_cli.iccmax.calc.replay"):
        assert importlib.util.find_spec(gone) is None
