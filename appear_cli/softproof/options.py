"""The soft proof's options (:class:`SoftProofOptions`) and their parsing: directions, light
sweeps, input path lists.

Directions are (zenith, azimuth) in degrees, azimuth from +x towards +y (``docs/softproof.md``;
seed 5.3, Fig. 5.2: the light and view of the MVIS environment).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields, replace

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.softproof.sources import DEFAULT_ROWS


@dataclass(frozen=True)
class SoftProofOptions:
    """Everything of :func:`appear_cli.softproof.softproof` besides its three main files.

    The three are the colour map, the primaries' fit and the PNG preview; the rest is one value
    a notebook can keep, vary with :meth:`with_` and pass again.

    Parameters
    ----------
    height, normal_map : path, optional
        The relief: a height map (needs ``pitch`` and ``height_unit``), or a normal map.
    normal_convention : {"opengl", "directx"}
        The normal map's y axis (``docs/softproof.md``).
    pitch, height_unit : str or float, optional
        Pixel pitch (``"0.1mm"``, ``"600dpi"``) and the height of one stored unit (``"1um"``).
    slopes : path, optional
        The slopes file of the slope adjustment (Article VIII; without it: the IB path).
    colour_profile : path, optional
        ICC profile of an RGB/CMYK colour map (else an embedded one is used).
    xyz_scale : float, optional
        1 or 100: the XYZ scale of a float colour map (else from its description).
    light, view : str or (float, float)
        Directions ``"ZENITH,AZIMUTH"`` in degrees (seed 5.3, Fig. 5.2).
    sweep : str, optional
        ``"START:STOP:STEP"`` light zeniths (degrees), one image each and a contact sheet.
    appearance_out, xyz_out, normals_out, json_out : path, optional
        Further outputs: the appearance TIFF, the rendered XYZ (float32, Y = 1), the normals as
        a normal map, the summary as JSON.
    engine : {"profiles", "model"}
        Rendering through the emitted MID + MVIS profiles, or by direct model evaluation.
    profile_dir : path, optional
        Where the emitted profiles are kept (else a temporary folder).
    rows : int
        Rows per streamed block.
    aib_method : {"auto", "exact", "table"}
        The AIB evaluation: per distinct value, sampled on a table of ``aib_points`` a side,
        or chosen by the colour count.
    aib_points : int
        Nodes a side of the AIB table.
    scheduler : str, optional
        Render on a Dask cluster (``tcp://host:port``, ``local``, ``local:N``).
    quiet : bool
        No progress on stderr.
    """

    height: object = None
    normal_map: object = None
    normal_convention: str = "opengl"
    pitch: object = None
    height_unit: object = None
    slopes: object = None
    colour_profile: object = None
    xyz_scale: float | None = None
    light: object = "45,0"
    view: object = "0,0"
    sweep: str | None = None
    appearance_out: object = None
    xyz_out: object = None
    normals_out: object = None
    json_out: object = None
    engine: str = "profiles"
    profile_dir: object = None
    rows: int = DEFAULT_ROWS
    aib_method: str = "auto"
    aib_points: int = 33
    scheduler: str | None = None
    quiet: bool = True

    #: The American spellings earlier versions took, accepted by :meth:`from_keywords`.
    ALIASES = {"color_profile": "colour_profile"}

    @classmethod
    def from_keywords(cls, base: "SoftProofOptions | None" = None, **keywords) -> "SoftProofOptions":
        """``base`` (default: the defaults) with ``keywords`` replaced; unknown names refused.

        Parameters
        ----------
        base : SoftProofOptions or None, optional
            The options to start from; None for the defaults.
        **keywords
            Field names (or their :data:`ALIASES`) and values.

        Returns
        -------
        SoftProofOptions

        Raises
        ------
        TypeError
            A name that is not a field.
        """
        names = {f.name for f in fields(cls)}
        values = {}
        for key, value in keywords.items():
            key = cls.ALIASES.get(key, key)
            if key not in names:
                raise TypeError(f"softproof() got an unexpected option {key!r}")
            values[key] = value
        return replace(base or cls(), **values)

    def with_(self, **keywords) -> "SoftProofOptions":
        """A copy with ``keywords`` replaced (same names as the fields).

        Parameters
        ----------
        **keywords
            As :meth:`from_keywords`.

        Returns
        -------
        SoftProofOptions
        """
        return self.from_keywords(self, **keywords)


def parse_direction(text, what: str = "direction") -> tuple:
    """``"45,0"`` -> (zenith, azimuth) in degrees; zenith in [0, 90), azimuth any.

    Parameters
    ----------
    text : str or sequence of float
        ``"ZENITH,AZIMUTH"`` or a pair.
    what : str, optional
        What the direction is, for the message.

    Returns
    -------
    tuple of float
        ``(zenith, azimuth)``, degrees.

    Raises
    ------
    AppearError
        Not two finite numbers, or a zenith outside [0, 90).
    """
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
    """``"0:60:15"`` -> light zeniths [0, 15, 30, 45, 60] (degrees, end included).

    Parameters
    ----------
    text : str
        ``"START:STOP:STEP"``, degrees.

    Returns
    -------
    list of float

    Raises
    ------
    AppearError
        A malformed sweep, more than 100 images, or a zenith outside [0, 90).
    """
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
    """Input paths that exist (for atomic_output's refusal to overwrite an input).

    Parameters
    ----------
    *paths : path or None
        Paths; None entries are left out.

    Returns
    -------
    tuple of str
    """
    return tuple(os.fspath(p) for p in paths if p is not None)
