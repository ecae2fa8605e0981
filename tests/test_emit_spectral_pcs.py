"""make-profile spectral-pcs (issue #16): an XYZ input profile whose D2B0 estimates reflectance into
a spectral PCS; chains with the kit's SpecRef profile through our CMM, appear apply and, where
found, the ICC reference tools."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.iccmax.cmm import Chain, Link
from appear_cli.iccmax.emit import make_profile_report
from appear_cli.iccmax.profile import load_profile
from appear_cli.iccmax.xmlsafe import parse_xml_string
from appear_cli.spectral import demo_training_set, fit_estimator
from tests.conftest import shared_path

XYZ = np.array([[0.45, 0.52, 0.60], [0.20, 0.19, 0.16], [0.90, 0.95, 0.80], [0.05, 0.04, 0.09]])
DEVICE = np.array([[0.2, 0.3, 0.4, 0.1, 0.5, 0.6], [0.9, 0.8, 0.7, 0.6, 0.5, 0.4]])
REF_XYZ_OUT = 1.0 + 32767.0 / 32768.0  # the reference's float output scaling of XYZ data (docs/profiles.md)


@pytest.fixture(scope="module", params=["poly3", "wpi"])
def emitted(request, tmp_path_factory):
    est = fit_estimator(request.param, demo_training_set())
    model = est.to_model()
    text, report = make_profile_report("spectral-pcs", model, {"clut_points": 9} if request.param == "wpi" else {})
    path = tmp_path_factory.mktemp(f"spcs-{request.param}") / "spectral-pcs.xml"
    path.write_text(text, encoding="utf-8")
    return path, est, report


def _kit_matrix(tag: str) -> np.ndarray:
    """A MatrixElement of the kit's SixChanCameraRef (read here with lxml, not our profile reader)."""
    root = parse_xml_string(shared_path("iccmax-conformance", "profiles", "SpecRef", "SixChanCameraRef.xml")
                            .read_text(encoding="utf-8"), "SixChanCameraRef.xml")
    for el in root.iter("multiProcessElementType"):
        if el.findtext("TagSignature") == tag:
            m = el.find(".//MatrixElement")
            vals = np.array(m.findtext("MatrixData").split(), float)
            return vals.reshape(int(m.get("OutputChannels")), int(m.get("InputChannels")))
    raise AssertionError(tag)


def _kit_profile():
    return shared_path("iccmax-conformance", "profiles", "SpecRef", "SixChanCameraRef.xml")


def test_header_and_tags(emitted):
    path, est, report = emitted
    prof = load_profile(path)
    h = prof.header
    assert (h.device_class, h.colour_space, h.pcs, h.spectral_pcs) == ("scnr", "XYZ ", "XYZ ", "rs0024")
    sr = h.spectral_range
    assert (sr.start, sr.end, sr.steps) == (380.0, 730.0, 36)
    for tag in ("D2B0", "B2D0", "A2B0", "B2A0", "svcn", "wtpt", "desc"):
        assert tag in prof.tags, tag
    assert report["spectral_pcs"] == "rs0024" and report["kind"] == "spectral-pcs"


def test_d2b0_is_the_estimator_and_b2d0_the_colorimetry(emitted):
    import colour

    path, est, report = emitted
    white = est.A.sum(axis=0) / 100
    if report["encoding"] == "clut":  # wpi: a 9^3 CLUT sampled from the estimator: exact at its nodes
        nodes = np.array([[2, 3, 1], [4, 4, 4], [6, 5, 3], [1, 1, 5], [8, 8, 7]]) / 8.0
        xyz = nodes * white
    else:  # poly3: the calculator computes the estimator anywhere (float32)
        xyz = XYZ
    R = np.asarray(Chain([Link(str(path), 0)], src_space="XYZ ").run(xyz), float)
    assert np.abs(R - est.predict(xyz * 100)).max() < 1e-4
    # B2D0 against colour-science's ASTM E308 integration of one spectrum (Y = 100 -> 1)
    prof = load_profile(path)
    chain = prof.transform("B2D0")
    r = demo_training_set().reflectance[7]
    got = np.asarray(chain.apply(r[None, :]), float)[0]
    wl = demo_training_set().grid.wavelengths
    with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
        want = colour.sd_to_XYZ(colour.SpectralDistribution(r, wl), colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"],
                                colour.SDS_ILLUMINANTS["D50"], method="ASTM E308") / 100
    assert np.allclose(got, want, atol=2e-3)


def test_chain_with_specref_through_appear_apply(emitted, tmp_path):
    """XYZ -> spectral-pcs (D2B0) -> SpecRef SixChanCameraRef (B2D3) -> 6 channels, and back
    6 channels -> SixChanCameraRef (D2B3) -> spectral-pcs (B2D0) -> XYZ, by `appear apply`,
    against the kit's matrices applied to the estimator by hand."""
    path, est, _ = emitted
    kit = _kit_profile()
    src = tmp_path / "xyz.csv"
    src.write_text("X,Y,Z\n" + "\n".join(",".join(f"{v:.9g}" for v in row) for row in XYZ) + "\n")
    out = tmp_path / "six.csv"
    r = CliRunner().invoke(main, ["apply", str(path), str(kit), str(src), str(out), "--quiet"])
    assert r.exit_code == 0, r.output
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    R = np.asarray(Chain([Link(str(path), 0)], src_space="XYZ ").run(XYZ), float)  # the profile's own estimate
    assert np.allclose(got, R @ _kit_matrix("B2D3").T, atol=2e-5)
    if est.name == "poly3":
        assert np.allclose(got, est.predict(XYZ * 100) @ _kit_matrix("B2D3").T, atol=2e-4)
    dev = tmp_path / "dev.csv"
    dev.write_text("a,b,c,d,e,f\n" + "\n".join(",".join(f"{v:.9g}" for v in row) for row in DEVICE) + "\n")
    back = tmp_path / "back.csv"
    r = CliRunner().invoke(main, ["apply", str(kit), str(path), str(dev), str(back), "--quiet"])
    assert r.exit_code == 0, r.output
    want = (DEVICE @ _kit_matrix("D2B3").T) @ est.A / 100
    assert np.allclose(np.loadtxt(back, delimiter=",", skiprows=1), want, atol=2e-5)


def test_chain_agrees_with_the_icc_reference_tools(emitted, tmp_path):
    from tests import reftools

    reftools.tool("iccFromXml")
    path, est, _ = emitted
    icc = reftools.compile_xml(path, tmp_path / "spectral-pcs.icc")
    kit = shared_path("iccmax-conformance", "binary", "SpecRef", "SixChanCameraRef.icc")
    ours = np.asarray(Chain([Link(str(path), 0), Link(str(_kit_profile()), 3)], src_space="XYZ ").run(XYZ), float)
    ref = reftools.apply_named_cmm(tmp_path, "XYZ ", XYZ, [(icc, 0, {}), (kit, 3, {})], 6)
    assert np.allclose(ref, ours, atol=2e-5)
    spec = reftools.apply_named_cmm(tmp_path, "XYZ ", XYZ, [(icc, 0, {})], 36)
    assert np.allclose(spec, Chain([Link(str(path), 0)], src_space="XYZ ").run(XYZ), atol=5e-5)
    # the way back ends in XYZ data: the reference's float output of XYZ data is scaled by
    # 1 + 32767/32768 (its PCS-style XYZ encoding), ours is the XYZ itself
    ours_back = np.asarray(Chain([Link(str(_kit_profile()), 3), Link(str(path), 0)], src_space="6CLR").run(DEVICE),
                           float)
    ref_back = reftools.apply_named_cmm(tmp_path, "6CLR", DEVICE, [(kit, 3, {}), (icc, 0, {})], 3)
    assert np.allclose(ref_back, ours_back * REF_XYZ_OUT, rtol=2e-5, atol=1e-6)


def test_make_profile_cli_and_golden_registered(tmp_path):
    from tests.golden import CASES

    assert {c for c, (kind, _, _) in CASES.items() if kind.startswith("spectral-pcs")} == {
        "spectral-pcs-poly3-d50", "spectral-pcs-wpi-d50-clut5", "spectral-pcs-lab-poly3-d50"}
    model = tmp_path / "poly3.json"
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "-m", "poly3", "-o", str(model)])
    assert r.exit_code == 0, r.output
    out = tmp_path / "p.xml"
    r = CliRunner().invoke(main, ["make-profile", "spectral-pcs", "--model", str(model), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "<SpectralPCS>rs0024</SpectralPCS>" in out.read_text()
    r = CliRunner().invoke(main, ["make-profile", "spectral-pcs-lab", "--model", str(model), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "<DataColourSpace>Lab </DataColourSpace>" in out.read_text()
    bad = tmp_path / "brdf.json"
    bad.write_text('{"format": "appear-brdf-fit", "version": 1}')
    r = CliRunner().invoke(main, ["make-profile", "spectral-pcs", "--model", str(bad), "-o", str(tmp_path / "q.xml")])
    assert r.exit_code == 2 and "appear-spectral-model" in r.output and not (tmp_path / "q.xml").exists()


@pytest.fixture(scope="module")
def emitted_lab(tmp_path_factory):
    est = fit_estimator("poly3", demo_training_set())
    text, report = make_profile_report("spectral-pcs-lab", est.to_model(), {})
    path = tmp_path_factory.mktemp("spcs-lab") / "spectral-pcs-lab.xml"
    path.write_text(text, encoding="utf-8")
    return path, est, report


def _lab(xyz, white):
    """CIELAB written out (CIE 15), independent of the profile's calculators."""
    t = xyz / white
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])], axis=1)


def test_lab_data(emitted_lab, tmp_path):
    """Lab data (real units, the estimation white): D2B0 = the estimator of the XYZ, dark colours
    (the linear branch) included; B2D0 = the Lab of the spectrum's XYZ; the SpecRef chain both
    ways through appear apply."""
    path, est, report = emitted_lab
    prof = load_profile(path)
    assert (prof.header.colour_space, prof.header.pcs, prof.header.spectral_pcs) == ("Lab ", "Lab ", "rs0024")
    white = est.A.sum(axis=0) / 100
    lab = _lab(XYZ, white)
    R = np.asarray(Chain([Link(str(path), 0)], src_space="Lab ").run(lab), float)
    assert np.abs(R - est.predict(XYZ * 100)).max() < 1e-4
    spectra = demo_training_set().reflectance[[3, 40, 77]]
    got = np.asarray(prof.transform("B2D0").apply(spectra), float)
    assert np.allclose(got, _lab(spectra @ est.A / 100, white), atol=2e-3)
    src = tmp_path / "lab.csv"
    src.write_text("L,a,b\n" + "\n".join(",".join(f"{v:.9g}" for v in row) for row in lab) + "\n")
    out = tmp_path / "six.csv"
    r = CliRunner().invoke(main, ["apply", str(path), str(_kit_profile()), str(src), str(out), "--quiet"])
    assert r.exit_code == 0, r.output
    assert np.allclose(np.loadtxt(out, delimiter=",", skiprows=1), R @ _kit_matrix("B2D3").T, atol=2e-5)
    dev = tmp_path / "dev.csv"
    dev.write_text("a,b,c,d,e,f\n" + "\n".join(",".join(f"{v:.9g}" for v in row) for row in DEVICE) + "\n")
    back = tmp_path / "back.csv"
    r = CliRunner().invoke(main, ["apply", str(_kit_profile()), str(path), str(dev), str(back), "--quiet"])
    assert r.exit_code == 0, r.output
    want = _lab((DEVICE @ _kit_matrix("D2B3").T) @ est.A / 100, white)
    assert np.allclose(np.loadtxt(back, delimiter=",", skiprows=1), want, atol=2e-3)


def test_lab_chain_agrees_with_the_icc_reference_tools(emitted_lab, tmp_path):
    """Lab data needs no scaling either way: the reference and ours agree forward and back."""
    from tests import reftools

    reftools.tool("iccFromXml")
    path, est, _ = emitted_lab
    icc = reftools.compile_xml(path, tmp_path / "spectral-pcs-lab.icc")
    kit = shared_path("iccmax-conformance", "binary", "SpecRef", "SixChanCameraRef.icc")
    lab = _lab(XYZ, est.A.sum(axis=0) / 100)
    ours = np.asarray(Chain([Link(str(path), 0), Link(str(_kit_profile()), 3)], src_space="Lab ").run(lab), float)
    assert np.allclose(reftools.apply_named_cmm(tmp_path, "Lab ", lab, [(icc, 0, {}), (kit, 3, {})], 6), ours,
                       atol=2e-5)
    back = np.asarray(Chain([Link(str(_kit_profile()), 3), Link(str(path), 0)], src_space="6CLR").run(DEVICE), float)
    assert np.allclose(reftools.apply_named_cmm(tmp_path, "6CLR", DEVICE, [(kit, 3, {}), (icc, 0, {})], 3), back,
                       atol=5e-4)
