"""Option parsing of the soft proof: directions, light sweeps, input path lists.

Directions are (zenith, azimuth) in degrees, azimuth from +x towards +y (``docs/softproof.md``;
seed 5.3, Fig. 5.2: the light and view of the MVIS environment).
"""

from __future__ import annotations

import os

import numpy as np

from appear_cli.errors import AppearError


def parse_direction(text, what: str = "direction") -> tuple:
    """``"45,0"`` -> (zenith, azimuth) in degrees; zenith in [0, 90), azimuth any."""
    if isinstance(text, (tuple, list)):
        parts = list(text)
    else:
        parts = [p for p in str(text).replace(" ", "").split(",") if p != ""]
    try:
        vals = [float(p) for p in parts]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != 2 or not all(np.isfinite(vals)):
        raise AppearError(f"{what} {text!r}: expected ZENITH,AZIMUTH in degrees, e.g. 45,0")
    if not 0.0 <= vals[0] < 90.0:
        raise AppearError(f"{what} {text!r}: zenith must be in [0, 90) degrees")
    return float(vals[0]), float(vals[1])


def parse_sweep(text) -> list:
    """``"0:60:15"`` -> light zeniths [0, 15, 30, 45, 60] (degrees, end included)."""
    try:
        start, stop, step = (float(p) for p in str(text).split(":"))
    except ValueError:
        raise AppearError(f"sweep {text!r}: expected START:STOP:STEP in degrees, e.g. 0:60:15")
    if step <= 0 or stop < start:
        raise AppearError(f"sweep {text!r}: need STEP > 0 and STOP >= START")
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    if n > 100:
        raise AppearError(f"sweep {text!r}: {n} images; at most 100")
    values = [start + k * step for k in range(n)]
    for v in values:
        parse_direction((v, 0.0), "sweep light")
    return [float(np.round(v, 9)) for v in values]


def path_list(*paths) -> tuple:
    """Input paths that exist (for atomic_output's refusal to overwrite an input)."""
    return tuple(os.fspath(p) for p in paths if p is not None)
