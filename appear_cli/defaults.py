"""Default viewing conditions: one rule for every command (no imports: the CLI reads it at start).

* Colorimetry of prints, spectral estimation and everything that ends up in an ICC profile uses
  the ICC profile connection conditions: illuminant **D50** and the **CIE 1931 2 degree**
  observer (ICC.1 and ICC.2 define the PCS for D50, 2 degrees; seed Articles II and IX use D50
  as the source illuminant).
* Goniometric (BRDF) data default to illuminant **D65** and the **CIE 1964 10 degree** observer,
  the conditions under which the seed's gonio measurements were reduced to XYZ (Article V).

Every command that computes XYZ takes ``--illuminant`` / ``--observer`` to override these, and
prints the conditions it used in its summary line.
"""

#: The ICC PCS illuminant (D50) as the ICC specifications fix it, on the Y = 1 scale
#: (ICC.1 7.2.16 and ICC.2: nCIEXYZ X = 0.9642, Y = 1.0, Z = 0.8249). The one definition:
#: profiles, the CMM, the BRDF light white and the soft proof all read it from here.
PCS_WHITE = (0.9642, 1.0, 0.8249)

#: (illuminant, observer) for colorimetry, spectral estimation and profiles.
PCS_CONDITIONS = ("D50", "2")

#: (illuminant, observer) for goniometric data: fit-brdf, estimate-brdf, synth-gonio, interpolate-brdf.
GONIO_CONDITIONS = ("D65", "10")


def describe(illuminant, observer) -> str:
    """Name viewing conditions as summary lines do: ``'D50/2 deg'``.

    Parameters
    ----------
    illuminant : str
        Illuminant name (``"D50"``) or SPD file path.
    observer : str
        Observer key, ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    str
        ``"<illuminant>/<observer> deg"``.

    Examples
    --------
    >>> describe("D65", "10")
    'D65/10 deg'
    """
    return f"{illuminant}/{observer} deg"
