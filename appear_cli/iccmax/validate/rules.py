"""The tables ``appear validate`` checks against: the tag types each tag signature may have
(ICC.1:2010 clause 9, ICC.2:2019 clause 9) and the tags each profile class requires
(ICC.1 clause 8 for versions 2 and 4, ICC.2 clause 8 for version 5), as the reference
validator applies them.

Types are named as the reference XML names them (``lut16Type``, ``multiProcessElementType``),
which is also what the binary reader produces, so one table serves both forms.
"""

from __future__ import annotations

import re

_LUTS = ("lut8Type", "lut16Type")
_MPE = ("multiProcessElementType",)
_XYZ = ("XYZType", "XYZArrayType")
_TRC = ("curveType", "parametricCurveType")
_MLUC = ("multiLocalizedUnicodeType",)
_NUMBERS = ("uInt8NumberType", "uInt16NumberType", "float16NumberType", "float32NumberType")


def allowed_types(sig: str, version: float) -> tuple[str, ...] | None:
    """The types tag ``sig`` may have in a profile of ``version``.

    Parameters
    ----------
    sig : str
        The tag signature.
    version : float
        The profile version, major.minor (e.g. 4.3, 5.0).

    Returns
    -------
    tuple of str or None
        XML type names; None: any (a private or unlisted tag); ``()`` when the tag does not
        exist in that version.
    """
    v4, v42, v5 = version >= 4.0, version >= 4.2, version >= 5.0
    if re.fullmatch(r"A2B[0-2]", sig) or sig == "A2B3":
        if sig == "A2B3" and not v5:
            return ()
        return _LUTS + (("lutAtoBType",) if v4 else ()) + (_MPE + ("tagStructType",) if v5 else ())
    if re.fullmatch(r"B2A[0-3]|gamt|pre[0-2]", sig):
        if sig == "B2A3" and not v5:
            return ()
        return _LUTS + (("lutBtoAType",) if v4 else ()) + (_MPE if v5 else ())
    if re.fullmatch(r"[DB]2[BD][0-2]", sig) and sig[:3] in ("D2B", "B2D"):
        return _MPE if v42 else ()
    if re.fullmatch(r"D2B3|B2D3|A2M0|M2A0|M2B[0-3]|M2S[0-3]|c2sp|s2cp", sig):
        return _MPE if v5 else ()
    if sig in ("rXYZ", "gXYZ", "bXYZ", "lumi", "wtpt", "bkpt"):
        return _XYZ
    if sig in ("rTRC", "gTRC", "bTRC", "kTRC"):
        return _TRC
    if sig == "calt":
        return ("dateTimeType",)
    if sig == "targ":
        return ("textType",)
    if sig == "chad":
        return ("s15Fixed16ArrayType",)
    if sig == "chrm":
        return ("chromaticityType",)
    if sig == "clro":
        return ("colorantOrderType",)
    if sig in ("clrt", "clot"):
        return ("colorantTableType",)
    if sig == "cprt":
        return _MLUC if v4 else ("textType",)
    if sig in ("desc", "dmnd", "dmdd", "vued"):
        return _MLUC if v4 else ("textDescriptionType",)
    if sig == "meas":
        return ("measurementType",)
    if sig == "ncl2":
        return ("namedColor2Type",) + (("tagArrayType",) if v5 else ())
    if sig == "resp":
        return ("responseCurveSet16Type",)
    if sig == "pseq":
        return ("profileSequenceDescType",)
    if sig in ("tech", "rig0", "rig2"):
        return ("signatureType",)
    if sig == "view":
        return ("viewingConditionsType",)
    if sig == "mcta":
        return ("tagArrayType",)
    if sig == "mdv ":
        return _NUMBERS
    if sig == "svcn":
        return ("spectralViewingConditionsType",)
    if re.fullmatch(r"gbd[0-3]", sig):
        return ("gamutBoundaryDescType",)
    return None


_MATRIX_TRC = ("rXYZ", "gXYZ", "bXYZ", "rTRC", "gTRC", "bTRC")


def _any(tags, *sigs) -> bool:
    return any(s in tags for s in sigs)


def _all(tags, *sigs) -> bool:
    return all(s in tags for s in sigs)


def missing_required(device_class: str, colour_space: str, pcs: str, version: float,
                     tags) -> list[tuple[str, str]]:
    """What is missing from ``tags`` for the class.

    Parameters
    ----------
    device_class : str
        The header's profile class signature (``"mntr"``, ``"mid "``...).
    colour_space, pcs : str
        The header's data colour space and PCS signatures.
    version : float
        As :func:`allowed_types`.
    tags : set of str
        The signatures present.

    Returns
    -------
    list of tuple
        ``(severity, message)`` with severity ``"error"`` or ``"warning"``.
    """
    out: list[tuple[str, str]] = []
    if device_class == "cenc":
        return [] if "rfnm" in tags else [("error", "a colour encoding profile needs rfnm")]
    for sig in ("desc", "cprt"):
        if sig not in tags:
            out.append(("error", f"every profile needs a {sig} tag"))
    if device_class not in ("link", "mid ", "mlnk") and "wtpt" not in tags and \
            not (version >= 5.0 and "swpt" in tags):
        # a version 5 profile may give its media white as a spectral white point only
        out.append(("error", "the media white point tag wtpt is missing"))
    gray = colour_space == "GRAY"
    matrix_trc = _all(tags, *_MATRIX_TRC)
    if version < 5.0:
        if device_class in ("scnr", "mntr"):
            if gray:
                if "kTRC" not in tags:
                    out.append(("error", "a gray input or display profile needs kTRC"))
            else:
                luts = ("A2B0",) if device_class == "scnr" else ("A2B0", "B2A0")
                if not _all(tags, *luts) and not matrix_trc:
                    out.append(("error", f"needs {' and '.join(luts)}, or the matrix/TRC tags "
                                         f"{', '.join(_MATRIX_TRC)}"))
        elif device_class == "prtr":
            if gray:
                if "kTRC" not in tags:
                    out.append(("error", "a gray output profile needs kTRC"))
            else:
                need = ("A2B0", "B2A0", "A2B1", "B2A1", "A2B2", "B2A2")
                lacking = [s for s in need if s not in tags]
                if lacking:
                    out.append(("error", f"an output profile needs {', '.join(lacking)}"))
                if "gamt" not in tags:
                    out.append(("error", "an output profile needs a gamut tag gamt"))
        elif device_class == "link":
            if not _all(tags, "A2B0", "pseq"):
                out.append(("error", "a device link needs A2B0 and pseq"))
        elif device_class == "spac":
            if not _all(tags, "A2B0", "B2A0"):
                out.append(("error", "a colour space profile needs A2B0 and B2A0"))
        elif device_class == "abst":
            if "A2B0" not in tags:
                out.append(("error", "an abstract profile needs A2B0"))
        elif device_class == "nmcl":
            if "ncl2" not in tags:
                out.append(("error", "a named colour profile needs ncl2"))
        else:
            out.append(("error", f"profile class {device_class!r} does not exist before "
                                 "version 5"))
        return out
    a2b = _any(tags, "A2B0", "A2B1", "A2B3")
    if device_class in ("scnr", "mntr") and pcs:
        if gray and not (a2b or "kTRC" in tags):
            out.append(("error", "needs A2B0, A2B1, A2B3 or kTRC"))
        elif not gray and not a2b and not matrix_trc:
            out.append(("error", "needs A2B0, A2B1 or A2B3, or the matrix/TRC tags"))
    elif device_class == "prtr" and pcs:
        if not _any(tags, "A2B0", "B2A0", "A2B1", "B2A1", "A2B3", "B2A3") and \
                not (gray and "kTRC" in tags):
            out.append(("error", "an output profile needs at least one AToB or BToA tag"))
        if not gray and "gamt" not in tags:
            out.append(("error", "an output profile needs a gamut tag gamt"))
    elif device_class == "link":
        if "A2B0" not in tags:
            out.append(("error", "a device link needs A2B0"))
    elif device_class == "spac" and pcs:
        if not a2b or not _any(tags, "B2A0", "B2A1", "B2A3"):
            out.append(("error", "a colour space profile needs an AToB and a BToA tag"))
    elif device_class == "abst" and pcs:
        if not _any(tags, "A2B0", "A2B3"):
            out.append(("error", "an abstract profile needs A2B0 or A2B3"))
    elif device_class == "nmcl":
        if "ncl2" not in tags:
            out.append(("error", "a named colour profile needs ncl2"))
    elif device_class == "mid ":
        if not _any(tags, "A2M0", "mcta"):
            out.append(("error", "a material identification profile needs A2M0 or mcta"))
    elif device_class == "mvis":
        if not _any(tags, "M2B0", "M2S0", "mcta"):
            out.append(("error", "a material visualization profile needs M2B0, M2S0 or mcta"))
    elif device_class == "mlnk":
        if not _any(tags, "M2A0", "mcta"):
            out.append(("error", "a material link profile needs M2A0 or mcta"))
    return out


def excluded(device_class: str, tags) -> list[str]:
    """Tags present that have no meaning in the class (a warning each, as the reference).

    Parameters
    ----------
    device_class, tags
        As :func:`missing_required`.

    Returns
    -------
    list of str
        The signatures, in a fixed order.
    """
    out = []
    if device_class not in ("scnr", "mntr", "cenc"):
        out += [s for s in ("kTRC", "rTRC", "gTRC", "bTRC", "rXYZ", "gXYZ", "bXYZ") if s in tags]
    by_class = {
        "nmcl": ("A2B0", "A2B1", "A2B2", "B2A0", "B2A1", "B2A2", "pseq", "gamt"),
        "mid ": ("A2B0", "A2B1", "A2B2", "B2A0", "B2A1", "B2A2", "pseq", "gamt", "ncl2"),
        "abst": ("ncl2", "A2B1", "A2B2", "B2A1", "B2A2", "gamt"),
        "link": ("wtpt", "ncl2", "A2B1", "A2B2", "B2A1", "B2A2", "gamt"),
    }
    by_class["mlnk"] = by_class["mvis"] = by_class["mid "]
    out += [s for s in by_class.get(device_class, ()) if s in tags]
    return out


#: Transform tags -> (input space, output space) as header fields: 'colour' (data colour
#: space), 'pcs', 'spectral' (spectral PCS), 'mcs', or a number of channels.
TRANSFORM_SPACES = {
    "A2B": ("colour", "pcs"), "B2A": ("pcs", "colour"), "D2B": ("colour", "spectral"),
    "B2D": ("spectral", "colour"), "A2M": ("colour", "mcs"), "M2A": ("mcs", "colour"),
    "M2B": ("mcs", "pcs"), "M2S": ("mcs", "spectral"), "gam": ("pcs", 1),
    "pre": ("pcs", "pcs"),
}
