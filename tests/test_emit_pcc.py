"""c2sp / s2cp: linear Bradford from the custom white to D50 (Article VI, "Custom PCS")."""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.emit.common import D50_PCS, bradford_matrix, is_d50, pcc_context


def test_bradford_takes_the_white_to_d50_and_matches_colour_science():
    import colour

    for white in ([0.97, 1.0, 0.484], [0.95047, 1.0, 1.08883], [1.0985, 1.0, 0.35585]):
        M = bradford_matrix(white)
        np.testing.assert_allclose(M @ np.array(white), D50_PCS, atol=1e-12)
        ref = colour.adaptation.matrix_chromatic_adaptation_VonKries(
            np.array(white), np.array(D50_PCS), transform="Bradford")
        np.testing.assert_allclose(M, ref, atol=1e-10)


def test_pcc_only_when_not_d50():
    assert pcc_context(D50_PCS) is None
    assert pcc_context([0.96424, 1.0, 0.82513]) is None  # ASTM D50 white, within 5e-4
    ctx = pcc_context([0.97, 1.0, 0.484])
    np.testing.assert_allclose(ctx["s2cp"] @ ctx["c2sp"], np.eye(3), atol=1e-12)
    assert not is_d50([0.95047, 1.0, 1.08883])


def test_article6_profile_carries_the_matrices():
    from appear_cli.iccmax.emit import make_profile
    from appear_cli.iccmax.xmlsafe import parse_xml_string

    xml = make_profile("brdf-mvis", {"model": "ward", "white": [0.97, 1.0, 0.484]}, {})
    root = parse_xml_string(xml)
    mats = {}
    for tag in root.iter("multiProcessElementType"):
        sig = tag.findtext("TagSignature")
        if sig in ("c2sp", "s2cp"):
            mats[sig] = np.array(tag.findtext(".//MatrixData").split(), float).reshape(3, 3)
    np.testing.assert_allclose(mats["c2sp"] @ [0.97, 1.0, 0.484], D50_PCS, atol=1e-6)
    np.testing.assert_allclose(mats["s2cp"] @ D50_PCS, [0.97, 1.0, 0.484], atol=1e-6)
    xml50 = make_profile("brdf-mvis", {"model": "ward"}, {})
    assert "c2sp" not in xml50 and "s2cp" not in xml50
