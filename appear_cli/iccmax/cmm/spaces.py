"""Colour-space signatures in a chain: intent and lookup-kind numbers, device XYZ / Lab
aliases (``dXYZ``, ``dLab``), channel counts and the reference's space compatibility test
(``IsCompatSpace`` / ``IsNChannelCompat``)."""

from __future__ import annotations

from appear_cli.iccmax.cmm import pcs
from appear_cli.io.colourdata import space_channels

from appear_cli.errors import AppearError

#: Lookup-table kinds, numbered as the reference's intent argument (intent + 10 * kind, read by
#: ``CIccCfgProfileSequence::fromArgs``: kind 1 and 4 are flags on a colour lookup, every other
#: kind is the ``icXformLutType`` of ``IccCmm.h``): 'colour' (D2Bx / B2Dx tags for a spectral
#: PCS, else A2Bx / B2Ax), 'colour-only' (the colour tags without D2Bx / B2Dx), 'colour-bpc' (the
#: reference's black-point compensation flag: run as 'colour', no compensation is applied),
#: 'mcs' (the multiplex connection), 'colorimetric' (``icXformLutColorimetric``: A2Bx / B2Ax
#: only), 'spectral' (``icXformLutSpectral``: D2Bx / B2Dx only). Not supported, refused by
#: :func:`decode_intent`: 2 preview, 3 gamut, 5-7 the BRDF lookups.
LUT_KINDS = {0: "colour", 1: "colour-only", 4: "colour-bpc", 8: "mcs", 9: "colorimetric",
             10: "spectral"}

#: The reference's kinds this CMM does not run (named in the error).
UNSUPPORTED_KINDS = {2: "preview", 3: "gamut", 5: "BRDF parameters", 6: "BRDF direct",
                     7: "BRDF MCS parameters"}

ABSOLUTE = 3
RELATIVE = 1
PERCEPTUAL = 0


def decode_intent(intent_arg: int | None, where=None) -> tuple[int | None, str, bool]:
    """Split the reference's intent argument into rendering intent and lookup kind.

    As ``iccApplyNamedCmm``'s ``CIccCfgProfileSequence`` reads it.

    Parameters
    ----------
    intent_arg
        ``intent + 10 * kind`` (kinds: :data:`LUT_KINDS`; thousands and above, the
        reference's luminance / sub-profile flags, are ignored); None: no intent given.
    where
        The profile's location, for the error.

    Returns
    -------
    tuple
        ``(intent, kind, use_d2b)``: the rendering intent 0-3 (None when
        ``intent_arg`` is None), the kind ('colour', 'colorimetric', 'spectral' or
        'mcs') and whether D2Bx / B2Dx tags may be used (False for 'colour-only').

    Raises
    ------
    AppearError
        A kind not in :data:`LUT_KINDS`.
    """
    if intent_arg is None:
        return None, "colour", True
    rest = abs(int(intent_arg)) % 1000
    kind = LUT_KINDS.get(rest // 10)
    if kind is None:
        name = UNSUPPORTED_KINDS.get(rest // 10)
        raise AppearError(f"intent {intent_arg}: lookup kind {rest // 10}"
                          + (f" ({name})" if name else "") + " is not supported", where=where)
    if kind == "colour-only":
        return rest % 10, "colour", False
    return rest % 10, "colour" if kind == "colour-bpc" else kind, True

DEVICE = {"XYZ ": "dXYZ", "Lab ": "dLab"}
DEVICE_INV = {v: k for k, v in DEVICE.items()}


def _channels(space: str, profile=None) -> int:
    if space in ("dXYZ", "dLab"):
        return 3
    return space_channels(space) if space else 0


def _pcs_like(space: str) -> bool:
    return pcs.is_pcs(space)


def compatible(a: str, b: str) -> bool:
    """The reference's IsCompatSpace || IsNChannelCompat (plus device XYZ/Lab aliases).

    Parameters
    ----------
    a, b : str
        Colour space signatures: what one profile gives and the next takes.

    Returns
    -------
    bool
        Equal spaces (device aliases as their PCS), two PCS, two MCS, or an ``ncXXXX``
        space beside any space of that many channels.
    """
    a2 = DEVICE_INV.get(a, a)
    b2 = DEVICE_INV.get(b, b)
    if a2 == b2:
        return True
    if _pcs_like(a2) and _pcs_like(b2):
        return True
    if a2.startswith("mc") and b2.startswith("mc"):
        return True
    for x, y in ((a2, b2), (b2, a2)):
        if x.startswith("nc") and space_channels(x) == _channels(y):
            return True
    return False


def encoding_space(space: str) -> tuple[str, bool]:
    """The space data of ``space`` is encoded in, and whether it is device data.

    Parameters
    ----------
    space : str
        A colour space signature; the device XYZ / Lab aliases (``dXYZ``, ``dLab``) are
        encoded as XYZ / Lab.

    Returns
    -------
    tuple
        ``(space, device)``: ``("XYZ ", True)`` for ``dXYZ``, ``("Lab ", True)`` for
        ``dLab``, else ``(space, False)``.
    """
    if space in DEVICE_INV:
        return DEVICE_INV[space], True
    return space, False
