"""Which tag a profile contributes to a chain: the reference's ``CIccXform::Create`` choice
of A2Bx / B2Ax / D2Bx / B2Dx for colour lookups and A2M0 / M2Sx / M2Bx / M2A0 for MCS
lookups, with its fall-backs between intents.

Every family is searched with one ladder (:func:`_climb`): a list of steps, each naming the
intent suffixes tried and what finding one of them makes of the intent (kept, relative
colorimetric, or absolute colorimetric computed from the relative data, ``abs_to_rel``).
The ladders of the families differ only in their steps (:func:`_forward_steps` for A2Bx,
D2Bx, M2Sx and M2Bx; :func:`_backward_steps` for B2Dx and B2Ax).
"""

from __future__ import annotations

from appear_cli.iccmax.cmm.spaces import ABSOLUTE, RELATIVE

#: What a step's find makes of the intent: kept as asked.
_KEEP = None


def _find(profile, *sigs):
    """The first of ``sigs`` the profile holds as a transform tag, else None."""
    for s in sigs:
        if profile.is_transform(s):
            return s
    return None


def _climb(profile, prefix: str, steps, intent: int):
    """Search a tag family's fall-back ladder.

    Parameters
    ----------
    profile : Profile
        The profile searched (:meth:`~appear_cli.iccmax.cmm.profile.Profile.is_transform`).
    prefix : str
        The family, e.g. ``"A2B"``.
    steps : list of tuple
        ``(suffixes, becomes)`` in order: the intent digits tried (the first held wins) and
        the intent a find there gives: ``_KEEP`` (``intent``), :data:`RELATIVE`, or
        :data:`ABSOLUTE` (then computed from relative data, ``abs_to_rel``).
    intent : int
        The rendering intent asked for, 0-3.

    Returns
    -------
    tuple
        ``(tag, tag_intent, abs_to_rel, step)``: the tag signature or None, the intent it
        stands for, whether absolute is computed from relative data, and the index of the
        step that found it (None without a tag).
    """
    for i, (suffixes, becomes) in enumerate(steps):
        tag = _find(profile, *(f"{prefix}{s}" for s in suffixes))
        if tag:
            if becomes is _KEEP:
                return tag, intent, False, i
            return tag, becomes, becomes == ABSOLUTE, i
    return None, intent, False, None


def _forward_steps(intent: int, absolute_after_any: bool):
    """The ladder of A2Bx, D2Bx (``absolute_after_any`` False) and M2Sx / M2Bx (True).

    Parameters
    ----------
    intent : int
        The rendering intent asked for, 0-3.
    absolute_after_any : bool
        The absolute tag is tried second after any intent but absolute (MCS lookups); else
        only after relative colorimetric.

    Returns
    -------
    list of tuple
        The steps of :func:`_climb`: the intent's own tag; for absolute the relative one
        (relative data), for relative (or any, see above) the absolute one; then the
        perceptual or relative tag (intent kept); then the absolute one.
    """
    steps = [((intent,), _KEEP)]
    if intent == ABSOLUTE:
        steps.append(((1,), RELATIVE))
    elif intent == RELATIVE or absolute_after_any:
        steps.append(((3,), ABSOLUTE))
    return steps + [((0, 1), _KEEP), ((3,), ABSOLUTE)]


def _backward_steps(intent: int, relative_first: bool):
    """The ladder of B2Dx (``relative_first`` False) and B2Ax (True).

    Parameters
    ----------
    intent : int
        The rendering intent asked for, 0-3.
    relative_first : bool
        For absolute intent the relative tag is tried before the perceptual one (B2Ax).

    Returns
    -------
    list of tuple
        The steps of :func:`_climb`: the intent's own tag, (the relative one), the
        perceptual one (intent kept), the relative one, the absolute one.
    """
    steps = [((intent,), _KEEP)]
    if relative_first and intent == ABSOLUTE:
        steps.append(((1,), RELATIVE))
    return steps + [((0,), _KEEP), ((1,), RELATIVE), ((3,), ABSOLUTE)]


def select_colour_tag(profile, is_input: bool, intent: int, kind: str, use_d2b: bool):
    """Choose a profile's colour transform tag, as the reference's ``CIccXform::Create``.

    An input profile tries D2Bx (when ``use_d2b`` and it has a spectral PCS, for a
    non-colorimetric kind), then A2Bx; an output profile B2Dx (when ``use_d2b``, for a
    non-colorimetric kind), then B2Ax; each family with its fall-backs between intents.

    Parameters
    ----------
    profile : Profile
        The profile (:class:`~appear_cli.iccmax.cmm.profile.Profile`).
    is_input : bool
        True: device -> PCS (A2Bx / D2Bx); False: PCS -> device (B2Ax / B2Dx).
    intent : int
        The rendering intent, 0-3.
    kind : str
        The lookup kind of :func:`~appear_cli.iccmax.cmm.spaces.decode_intent`
        ('colour', 'colorimetric', 'spectral' ...); 'spectral' uses only the spectral tags.
    use_d2b : bool
        D2Bx / B2Dx tags may be used.

    Returns
    -------
    tuple
        ``(tag, tag_intent, spectral, abs_to_rel)``: the tag signature (None when the
        profile has none that serves), the intent the tag stands for, whether the tag
        connects through the spectral PCS, and whether absolute colorimetric is computed
        from relative data.
    """
    h = profile.header
    use_colorimetric = True
    if kind == "spectral":
        use_d2b, use_colorimetric = True, False
    tag, tag_intent, abs_to_rel, use_spectral = None, intent, False, False
    if is_input:
        if use_d2b and h.spectral_pcs and kind != "colorimetric":
            steps = _forward_steps(intent, False)
            tag, tag_intent, abs_to_rel, step = _climb(profile, "D2B", steps, intent)
            # Only the intent's own tag and its intent fall-back are taken as spectral, not
            # the last two steps (perceptual / relative, absolute).
            use_spectral = step is not None and step < len(steps) - 2
        if use_colorimetric and tag is None:
            tag, tag_intent, abs_to_rel, _ = _climb(
                profile, "A2B", _forward_steps(intent, False), intent)
    else:
        if use_d2b and kind != "colorimetric":
            tag, tag_intent, abs_to_rel, step = _climb(
                profile, "B2D", _backward_steps(intent, False), intent)
            use_spectral = step is not None
        if use_colorimetric and tag is None:
            tag, tag_intent, abs_to_rel, _ = _climb(
                profile, "B2A", _backward_steps(intent, True), intent)
    return tag, tag_intent, use_spectral, abs_to_rel


def select_mcs_tag(profile, intent: int):
    """Choose a profile's MCS transform tag: A2M0 (MID, scanner), M2Sx / M2Bx (MVIS), M2A0.

    Parameters
    ----------
    profile : Profile
        The profile (:class:`~appear_cli.iccmax.cmm.profile.Profile`).
    intent : int
        The rendering intent, 0-3 (M2Sx / M2Bx fall back between intents as
        :func:`select_colour_tag`'s A2Bx).

    Returns
    -------
    tuple
        ``(tag, is_input, mcs, tag_intent, spectral, abs_to_rel)``: the tag signature or
        None, whether the profile runs as input, ``"to"`` / ``"from"`` the MCS (None for a
        class without MCS tags), the intent the tag stands for, whether it connects through
        the spectral PCS (M2Sx), and whether absolute is computed from relative data.
    """
    h = profile.header
    cls = h.device_class
    if cls in ("mid ", "scnr"):
        return _find(profile, "A2M0"), True, "to", intent, False, False
    if cls == "mvis":
        for prefix, spectral, pcs in (("M2S", True, h.spectral_pcs), ("M2B", False, h.pcs)):
            if not pcs:
                continue
            tag, tag_intent, abs_to_rel, _ = _climb(
                profile, prefix, _forward_steps(intent, True), intent)
            if tag is not None:
                return tag, True, "from", tag_intent, spectral, abs_to_rel
        return None, True, "from", intent, False, False
    if cls == "mlnk":
        return _find(profile, "M2A0"), False, "from", intent, False, False
    return None, True, None, intent, False, False
