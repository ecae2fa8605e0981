"""Which tag a profile contributes to a chain: the reference's ``CIccXform::Create`` choice
of A2Bx / B2Ax / D2Bx / B2Dx for colour lookups and A2M0 / M2Sx / M2Bx / M2A0 for MCS
lookups, with its fall-backs between intents."""

from __future__ import annotations

from appear_cli.iccmax.cmm.spaces import ABSOLUTE, RELATIVE


def _find(profile, *sigs):
    for s in sigs:
        if profile.is_transform(s):
            return s
    return None


def select_colour_tag(profile, is_input: bool, intent: int, kind: str, use_d2b: bool):
    """The reference's CIccXform::Create for colour lookups: (tag, tag_intent, spectral, abs_to_rel)."""
    h = profile.header
    tag_intent = intent
    use_spectral = False
    abs_to_rel = False
    use_colorimetric = True
    if kind == "spectral":
        use_d2b, use_colorimetric = True, False
    tag = None
    if is_input:
        if use_d2b:
            if h.spectral_pcs and kind != "colorimetric":
                tag = _find(profile, f"D2B{tag_intent}")
                if tag is None and tag_intent == ABSOLUTE:
                    tag = _find(profile, "D2B1")
                    if tag:
                        tag_intent = RELATIVE
                elif tag is None and tag_intent == RELATIVE:
                    tag = _find(profile, "D2B3")
                    if tag:
                        tag_intent, abs_to_rel = ABSOLUTE, True
                if tag:
                    use_spectral = True
                if tag is None:
                    tag = _find(profile, "D2B0", "D2B1")
                if tag is None:
                    tag = _find(profile, "D2B3")
                    if tag:
                        tag_intent, abs_to_rel = ABSOLUTE, True
        if use_colorimetric:
            if tag is None:
                tag = _find(profile, f"A2B{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, "A2B1")
                if tag:
                    tag_intent = RELATIVE
            elif tag is None and tag_intent == RELATIVE:
                tag = _find(profile, "A2B3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is None:
                tag = _find(profile, "A2B0", "A2B1")
            if tag is None:
                tag = _find(profile, "A2B3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
    else:
        if kind == "colorimetric":
            use_d2b = False
        if use_d2b:
            tag = _find(profile, f"B2D{tag_intent}")
            if tag is None:
                tag = _find(profile, "B2D0")
            if tag is None:
                tag = _find(profile, "B2D1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2D3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag:
                use_spectral = True
        if use_colorimetric:
            if tag is None:
                tag = _find(profile, f"B2A{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, "B2A1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2A0")
            if tag is None:
                tag = _find(profile, "B2A1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2A3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
    return tag, tag_intent, use_spectral, abs_to_rel


def select_mcs_tag(profile, intent: int):
    """MCS lookups: (tag, is_input, mcs, tag_intent, spectral, abs_to_rel)."""
    h = profile.header
    cls = h.device_class
    tag_intent, use_spectral, abs_to_rel = intent, False, False
    if cls in ("mid ", "scnr"):
        return _find(profile, "A2M0"), True, "to", tag_intent, False, False
    if cls == "mvis":
        tag = None
        for prefix, spectral in (("M2S", True), ("M2B", False)):
            if tag is not None:
                break
            if spectral and not h.spectral_pcs:
                continue
            if not spectral and not h.pcs:
                continue
            tag = _find(profile, f"{prefix}{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, f"{prefix}1")
                if tag:
                    tag_intent = RELATIVE
            elif tag is None and tag_intent != ABSOLUTE:
                tag = _find(profile, f"{prefix}3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is None:
                tag = _find(profile, f"{prefix}0", f"{prefix}1")
            if tag is None:
                tag = _find(profile, f"{prefix}3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is not None:
                use_spectral = spectral
        return tag, True, "from", tag_intent, use_spectral, abs_to_rel
    if cls == "mlnk":
        return _find(profile, "M2A0"), False, "from", tag_intent, False, False
    return None, True, None, tag_intent, False, False
