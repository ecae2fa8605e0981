"""Reading iccMAX XML profiles: headers, plain tags, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.errors import AppearError
from appear_cli.iccmax.profile import load_profile
from tests.conftest import shared_path


def _kit(*parts):
    return shared_path("iccmax-conformance", "profiles", *parts)


def test_every_kit_profile_reads():
    root = _kit()
    paths = [p for p in sorted(root.rglob("*.xml")) if "invalid" not in p.parts]
    n = 0
    for p in paths:
        if p.read_text(errors="replace").lstrip().find("<IccProfile") < 0:
            continue  # calculator import fragments
        prof = load_profile(p)
        assert prof.header.device_class
        prof.viewing_conditions, prof.named_colours  # parse the plain tags too
        n += 1
    assert n >= 120


def test_mid_header_and_channel_names():
    prof = load_profile(_kit("mcs", "6ChanSelect-MID.xml"))
    h = prof.header
    assert (h.device_class, h.colour_space, h.pcs, h.mcs) == ("mid ", "nc0006", "", "mc0006")
    assert h.colour_channels == 6 and h.mcs_channels == 6
    assert prof.channel_names() == ["Process Cyan", "Violet", "Orange", "White", "Blue", "Gold"]
    assert prof.description.startswith("Channel selection")
    assert prof.is_transform("A2M0") and not prof.is_transform("A2B0")


def test_mvis_header_defaults_and_white():
    prof = load_profile(_kit("mcs", "18ChanWithSpots-MVIS.xml"))
    assert prof.header.device_class == "mvis" and prof.header.pcs == "XYZ "
    assert prof.header.mcs_channels == 18
    np.testing.assert_array_equal(prof.numbers("mdv "), np.zeros(18))
    # as a binary profile holds it: s15Fixed16
    assert prof.media_white == pytest.approx((0.841281646704631, 1.0, 0.963726140000727),
                                             abs=1 / 65536)
    assert all(v * 65536 == round(v * 65536) for v in prof.media_white)
    assert len(prof.channel_names()) == 18


def test_spectral_header_and_viewing_conditions():
    prof = load_profile(_kit("PCC", "Spec400_10_700-D50_2deg.xml"))
    h = prof.header
    assert h.spectral_pcs == "rs001F" and h.colour_space == "nc001F"
    assert (h.spectral_range.start, h.spectral_range.end, h.spectral_range.steps) == (400, 700, 31)
    assert h.rendering_intent == 3
    vc = prof.viewing_conditions
    assert vc.std_illuminant == "Illuminant D50" and vc.colour_temperature == 5000
    assert vc.observer.shape == (3, 81) and vc.illuminant.shape == (81,)
    # the tag's illuminant XYZ is the observer applied to the SPD (683-free, Y = 160 here)
    xyz = vc.observer @ vc.illuminant
    np.testing.assert_allclose(xyz / xyz[1], np.array(vc.illuminant_xyz) / vc.illuminant_xyz[1],
                               rtol=2e-4)
    assert prof.is_transform("c2sp") and prof.is_transform("s2cp")


def test_named_colours():
    prof = load_profile(_kit("Named", "NamedColor.xml"))
    named = prof.named_colours
    assert "" in named  # the tint-zero entry
    np.testing.assert_array_equal(named["Gray"].pcs, [50, 0, 0])
    # float16 members hold float16 values, as the binary tag does
    np.testing.assert_array_equal(named["Gray"].spectral, np.full(36, np.float16(0.2)))
    np.testing.assert_array_equal(named["Black"].tint, [0.0, 1.0])


@pytest.mark.parametrize("text,match", [
    ("<IccProfile><Header>", "not well-formed"),
    ("<Other/>", "<IccProfile> expected"),
    ("<IccProfile><Header><ProfileDeviceClass>zzzz</ProfileDeviceClass></Header></IccProfile>",
     "unknown profile class"),
    ("<IccProfile><Header><ProfileDeviceClass>spac</ProfileDeviceClass>"
     "<DataColourSpace>qq12</DataColourSpace></Header></IccProfile>", "unknown data colour space"),
    ("<IccProfile><Header><ProfileDeviceClass>spac</ProfileDeviceClass>"
     "<SpectralPCS>rs001F</SpectralPCS></Header></IccProfile>", "without a SpectralRange"),
])
def test_bad_profiles(tmp_path, text, match):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(AppearError, match=match) as err:
        load_profile(path)
    assert "bad.xml" in str(err.value)


def test_entities_are_not_expanded(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    path = tmp_path / "x.xml"
    path.write_text(f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e SYSTEM "file://{secret}">]>'
                    "<IccProfile><Header><ProfileDeviceClass>spac</ProfileDeviceClass>"
                    "</Header><Tags><multiLocalizedUnicodeType><TagSignature>desc</TagSignature>"
                    "<LocalizedText>&e;</LocalizedText></multiLocalizedUnicodeType></Tags>"
                    "</IccProfile>")
    prof = load_profile(path)
    assert "TOPSECRET" not in (prof.description or "")


def test_missing_profile(tmp_path):
    with pytest.raises(AppearError, match="not found"):
        load_profile(tmp_path / "none.xml")
