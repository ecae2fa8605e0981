"""Spectral tag types: ``spectralViewingConditionsType`` and ``spectralDataInfoType``.

The signatures 'svcn' and 'sdin' (ICC.2 10.26, 10.25).

XML as the reference reads it (``CIccTagXmlSpectralViewingConditions::ParseXml``): standard
observer and illuminant by name (unknown names are 0, "custom"), ``ObserverFuncs`` and
``IlluminantSPD`` ranges as float16, their values all listed (count must match). The
reference reads ObserverFuncs' ``end`` with ``atoi`` (a fraction is dropped); so does this.
"""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.binary.numbers import (atof, atoi, f16_to_float, f32, float_to_f16,
                                               fmt_float, fmt_floats, parse_numbers)
from appear_cli.iccmax.binary.registry import Codec, KeepRaw, register_tag_type
from appear_cli.iccmax.binary.xmlutil import new, sig_text, sig_value, sub

#: Standard observer names as the reference writes them -> the encoded value.
OBSERVERS = {"Unknown observer": 0, "CIE 1931 (two degree) standard observer": 1,
             "CIE 1964 (ten degree) standard observer": 2}
#: The encoded observer value -> its name (the XML the decoder writes).
OBSERVER_NAMES = {v: k for k, v in OBSERVERS.items()}
_ILLUMINANT_CODES = [("Illuminant Unknown", 0), ("Illuminant D50", 1), ("Illuminant D65", 2),
                     ("Illuminant D93", 3), ("Illuminant F2", 4), ("Illuminant D55", 5),
                     ("Illuminant A", 6), ("Illuminant EquiPowerE", 7), ("Illuminant F8", 8),
                     ("Illuminant Black Body", 9), ("Illuminant Daylight", 10),
                     ("Illuminant B", 11), ("Illuminant C", 12), ("Illuminant F1", 13),
                     ("Illuminant F3", 14), ("Illuminant F4", 15), ("Illuminant F5", 16),
                     ("Illuminant F6", 17), ("Illuminant F7", 18), ("Illuminant F9", 19),
                     ("Illuminant F10", 20), ("Illuminant F11", 21), ("Illuminant F12", 22)]
#: Standard illuminant names -> the encoded value; the reference's names (``"Illuminant D50"``)
#: and, read only, the short ones (``"D50"``, ``"E"`` for the equi-power ``EquiPowerE``).
ILLUMINANTS = {name: code for name, code in _ILLUMINANT_CODES}
ILLUMINANTS.update({name[len("Illuminant "):]: code for name, code in _ILLUMINANT_CODES
                    if code})
ILLUMINANTS["Illuminant E"] = 7
ILLUMINANTS["E"] = 7
#: The encoded illuminant value -> the reference's name of it.
ILLUMINANT_NAMES = {code: name for name, code in _ILLUMINANT_CODES}


def _f16(text: str | None, use_atoi: bool = False) -> int:
    """The float16 bits of a wavelength attribute, rounded through float32 as the reference does.

    Parameters
    ----------
    text : str or None
        The attribute's text (nm).
    use_atoi : bool, optional
        Read it with ``atoi``, dropping a fraction, as the reference reads ObserverFuncs'
        ``end``.

    Returns
    -------
    int
        The 16 bits.
    """
    v = float(atoi(text)) if use_atoi else atof(text)
    return int(float_to_f16([f32(v)])[0])


def _xyz(node) -> list[float]:
    """An element's ``X``, ``Y``, ``Z`` attributes, 0 for each that is missing.

    Parameters
    ----------
    node : lxml.etree._Element or None
        The element (``<IlluminantXYZ>``, ``<SurroundXYZ>``); None gives zeros.

    Returns
    -------
    list of float
        ``[X, Y, Z]``.
    """
    out = [0.0, 0.0, 0.0]
    if node is not None:
        for i, k in enumerate("XYZ"):
            if node.get(k) is not None:
                out[i] = atof(node.get(k))
    return out


def _write_svcn(w, node, ctx, start):
    """Encode a ``spectralViewingConditionsType`` (ICC.2 10.26) as the reference parses its XML.

    The body: standard observer, the observer functions' range (float16 start and end, steps)
    and values (3 x steps float32), standard illuminant, colour temperature, the
    illuminant's range and SPD, then the illuminant and surround XYZ (float32).

    Parameters
    ----------
    w : ByteWriter
        The tag's writer, positioned after its type signature and reserved field.
    node : lxml.etree._Element
        The element; unknown observer and illuminant names encode as 0 ("custom").
    ctx : Context
        The conversion context.
    start : int
        The tag's first byte in the file (unused: the type has no offsets).

    Raises
    ------
    AppearError
        ObserverFuncs or IlluminantSPD whose values do not match their steps, or an
        IlluminantSPD without values.
    """
    obs = node.find("StdObserver")
    std_obs = OBSERVERS.get(obs.text or "", 0) if obs is not None and obs.text else 0
    ill_xyz = _xyz(node.find("IlluminantXYZ"))
    obs_rng, res2, observer = (0, 0, 0), 0, np.zeros(0, dtype=np.float32)
    of = node.find("ObserverFuncs")
    if of is not None:
        obs_rng = (_f16(of.get("start")) if of.get("start") is not None else 0,
                   _f16(of.get("end"), True) if of.get("end") is not None else 0,
                   atoi(of.get("steps")) & 0xFFFF)
        res2 = atoi(of.get("reserved")) & 0xFFFF
        if of.text:
            observer = parse_numbers(of.text).astype(np.float32)
            if observer.size != 3 * obs_rng[2]:
                ctx.fail(f"ObserverFuncs holds {observer.size} values, {3 * obs_rng[2]} "
                         "expected")
    si = node.find("StdIlluminant")
    std_ill = ILLUMINANTS.get(si.text or "", 0) if si is not None and si.text else 0
    ct = node.find("ColorTemperature")
    cct = f32(atof(ct.text)) if ct is not None and ct.text else 0.0
    ill_rng, res3, illum = (0, 0, 0), 0, np.zeros(0, dtype=np.float32)
    spd = node.find("IlluminantSPD")
    if spd is not None:
        ill_rng = (_f16(spd.get("start")) if spd.get("start") is not None else 0,
                   _f16(spd.get("end")) if spd.get("end") is not None else 0,
                   atoi(spd.get("steps")) & 0xFFFF)
        res3 = atoi(spd.get("reserved")) & 0xFFFF
        if spd.text and ill_rng[2]:
            illum = parse_numbers(spd.text).astype(np.float32)
            if illum.size != ill_rng[2]:
                ctx.fail(f"IlluminantSPD holds {illum.size} values, {ill_rng[2]} expected")
        else:
            ctx.fail("IlluminantSPD without values (a computed standard illuminant is not "
                     "supported)")
    sur_xyz = _xyz(node.find("SurroundXYZ"))
    w.u32(std_obs)
    for v in (*obs_rng, res2):
        w.u16(v)
    if obs_rng[2]:
        if observer.size != 3 * obs_rng[2]:
            ctx.fail("ObserverFuncs without values")
        w.array("f32", observer)
    w.u32(std_ill)
    w.f32(cct)
    for v in (*ill_rng, res3):
        w.u16(v)
    if ill_rng[2]:
        w.array("f32", illum)
    w.array("f32", np.array(ill_xyz + sur_xyz, dtype=np.float32))


def _range_attrs(rng) -> dict:
    """The XML attributes of a spectral range read from the binary.

    Parameters
    ----------
    rng : tuple of int
        ``(start, end, steps)``: start and end as float16 bits (nm), steps a count.

    Returns
    -------
    dict
        ``{"start": text, "end": text, "steps": steps}``.
    """
    start, end = f16_to_float([rng[0], rng[1]])
    return {"start": fmt_float(start), "end": fmt_float(end), "steps": rng[2]}


def _read_svcn(r, ctx):
    """Decode a ``spectralViewingConditionsType`` body, the layout :func:`_write_svcn` writes.

    Parameters
    ----------
    r : ByteReader
        At the standard observer; the observer functions and the illuminant's SPD are as many
        float32 as their ranges' steps say (3 x steps for the observer).
    ctx : Context
        Unused: unnamed enumerations keep the tag raw.

    Returns
    -------
    lxml.etree._Element
        ``<spectralViewingConditionsType>``; the ranges' reserved fields are kept as
        ``reserved=`` attributes when not 0.

    Raises
    ------
    KeepRaw
        A standard observer or illuminant value that has no XML name.
    """
    node = new("spectralViewingConditionsType")
    std_obs = r.u32("standard observer")
    obs_rng = (r.u16(), r.u16(), r.u16())
    res2 = r.u16()
    observer = r.array("f32", 3 * obs_rng[2], "observer functions")
    std_ill = r.u32("standard illuminant")
    cct = r.f32("colour temperature")
    ill_rng = (r.u16(), r.u16(), r.u16())
    res3 = r.u16()
    illum = r.array("f32", ill_rng[2], "illuminant")
    xyz = r.array("f32", 6, "illuminant and surround XYZ")
    if std_obs not in OBSERVER_NAMES or std_ill not in ILLUMINANT_NAMES:
        raise KeepRaw(f"standard observer {std_obs} / illuminant {std_ill} has no XML name")
    sub(node, "StdObserver", OBSERVER_NAMES[std_obs])
    sub(node, "IlluminantXYZ", X=fmt_float(xyz[0]), Y=fmt_float(xyz[1]), Z=fmt_float(xyz[2]))
    if any(obs_rng) or res2:
        a = _range_attrs(obs_rng)
        if res2:
            a["reserved"] = res2
        n = obs_rng[2]
        text = "\n" + "\n".join(fmt_floats(observer[i * n:(i + 1) * n]) for i in range(3)) + "\n"
        sub(node, "ObserverFuncs", text if n else None, **a)
    sub(node, "StdIlluminant", ILLUMINANT_NAMES[std_ill])
    sub(node, "ColorTemperature", fmt_float(cct))
    if any(ill_rng) or res3:
        a = _range_attrs(ill_rng)
        if res3:
            a["reserved"] = res3
        sub(node, "IlluminantSPD", fmt_floats(illum), **a)
    sub(node, "SurroundXYZ", X=fmt_float(xyz[3]), Y=fmt_float(xyz[4]), Z=fmt_float(xyz[5]))
    return node


register_tag_type(Codec("svcn", "spectralViewingConditionsType", _read_svcn, _write_svcn))


def _sdin_range(node) -> tuple[int, int, int]:
    """The binary spectral range of a ``<Wavelengths start= end= steps=>`` element.

    Parameters
    ----------
    node : lxml.etree._Element
        The element.

    Returns
    -------
    tuple of int
        ``(start, end, steps)``; start and end as float16 bits of the wavelength cast to an
        unsigned 16-bit integer first, as the reference casts it (NaN gives 0).
    """
    # the reference casts the wavelength to an unsigned 16-bit integer before float16
    def half(t):
        v = atof(t)
        return int(float_to_f16([float(int(v) & 0xFFFF) if v == v else 0.0])[0])

    return half(node.get("start")), half(node.get("end")), atoi(node.get("steps")) & 0xFFFF


def _write_sdin(w, node, ctx, start):
    """Encode a ``spectralDataInfoType`` (ICC.2 10.25): spectral space, range, bispectral range.

    Parameters
    ----------
    w : ByteWriter
        As :func:`_write_svcn`.
    node : lxml.etree._Element
        The element (``<SpectralSpace>``, ``<SpectralRange><Wavelengths>``, optional
        ``<BiSpectralRange>``, zeros without it).
    ctx : Context
        Names the tag when a part is missing.
    start : int
        Unused, as for :func:`_write_svcn`.

    Raises
    ------
    AppearError
        No SpectralSpace or no SpectralRange.
    """
    space = node.find("SpectralSpace")
    rng = node.find("SpectralRange/Wavelengths")
    if space is None or rng is None:
        ctx.fail("spectralDataInfoType needs SpectralSpace and SpectralRange")
    w.u32(sig_value(space.text))
    for v in _sdin_range(rng):
        w.u16(v)
    bi = node.find("BiSpectralRange/Wavelengths")
    for v in (_sdin_range(bi) if bi is not None else (0, 0, 0)):
        w.u16(v)


def _read_sdin(r, ctx):
    """Decode a ``spectralDataInfoType`` body; the bispectral range only when not all zero.

    Parameters
    ----------
    r : ByteReader
        At the spectral space signature and the two ranges (three uInt16 each).
    ctx : Context
        Not needed: the type is of fixed size.

    Returns
    -------
    lxml.etree._Element
        ``<spectralDataInfoType>`` with ``<SpectralSpace>``, ``<SpectralRange>`` and maybe
        ``<BiSpectralRange>``.
    """
    node = new("spectralDataInfoType")
    sub(node, "SpectralSpace", sig_text(r.u32("spectral space")))
    rng = (r.u16(), r.u16(), r.u16())
    bi = (r.u16(), r.u16(), r.u16())
    sub(sub(node, "SpectralRange"), "Wavelengths", **_range_attrs(rng))
    if any(bi):
        sub(sub(node, "BiSpectralRange"), "Wavelengths", **_range_attrs(bi))
    return node


register_tag_type(Codec("sdin", "spectralDataInfoType", _read_sdin, _write_sdin))
