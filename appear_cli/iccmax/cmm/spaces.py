"""Colour-space signatures in a chain: intent and lookup-kind numbers, device XYZ / Lab
aliases (``dXYZ``, ``dLab``), channel counts and the reference's space compatibility test
(``IsCompatSpace`` / ``IsNChannelCompat``)."""

from __future__ import annotations

from appear_cli.iccmax.cmm import pcs
from appear_cli.io.colordata import space_channels

#: Lookup-table kinds, numbered as the reference's intent argument (intent + 10 * kind).
LUT_KINDS = {0: "color", 1: "color-only", 2: "colorimetric", 3: "spectral", 8: "mcs"}

ABSOLUTE = 3
RELATIVE = 1
PERCEPTUAL = 0

DEVICE = {"XYZ ": "dXYZ", "Lab ": "dLab"}


def _channels(space: str, profile=None) -> int:
    if space in ("dXYZ", "dLab"):
        return 3
    return space_channels(space) if space else 0


def _pcs_like(space: str) -> bool:
    return pcs.is_pcs(space)


def compatible(a: str, b: str) -> bool:
    """The reference's IsCompatSpace || IsNChannelCompat (plus device XYZ/Lab aliases)."""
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


DEVICE_INV = {v: k for k, v in DEVICE.items()}
