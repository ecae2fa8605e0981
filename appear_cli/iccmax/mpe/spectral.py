"""``EmissionMatrixElement`` / ``InvEmissionMatrixElement``: emission spectra to XYZ.

As the reference's ``CIccMpeEmissionMatrix``: the element holds a white spectrum, one
emission spectrum per device channel and an offset spectrum over its ``Wavelengths``
range. At set-up the profile connection conditions' observer (``spectralViewingConditions``,
``ObserverFuncs``) is resampled to that range by linear interpolation
(``CIccMatrixMath::SetRange``) and scaled so the white has Y = 1
(``getEmissiveObserver``); the spectra become a 3 x n XYZ matrix and an XYZ offset. The
inverse element subtracts the offset and applies the inverted 3 x 3 matrix. Range ends are
float16 as the format stores them.

By default the observer is taken from the element's own profile; a CMM that applies other
profile connection conditions calls :meth:`EmissionMatrixElement.set_viewing_conditions`.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.float16 import round_f16
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import node_numbers, where_of

F32 = np.float32


def _f16(v) -> float:
    return float(round_f16([v])[0])      # icFtoF16, as the binary stores the range


def range_map(src: tuple, dst: tuple) -> np.ndarray:
    """The linear-interpolation matrix between two spectral ranges (``CIccMatrixMath::SetRange``).

    Range ends are rounded to float16 first, as the binary stores them; the arithmetic is
    float32 as the reference's.

    Parameters
    ----------
    src, dst : tuple
        ``(start, end, steps)`` of the sampled and the wanted range, nm.

    Returns
    -------
    numpy.ndarray
        Shape (dst steps, src steps): values on ``dst`` are this times values on ``src``
        (the identity for equal ranges; ends held beyond the source range).
    """
    s0, s1, ns = _f16(src[0]), _f16(src[1]), int(src[2])
    d0, d1, nd = _f16(dst[0]), _f16(dst[1]), int(dst[2])
    if (s0, s1, ns) == (d0, d1, nd):
        return np.eye(nd)
    sscale = F32(F32(s1 - s0) / F32(ns - 1))
    dscale = F32(F32(d1 - d0) / F32(nd - 1)) if nd > 1 else F32(0)
    m = np.zeros((nd, ns))
    for d in range(nd):
        w = F32(F32(d0) + F32(d) * dscale)
        if w < s0:
            m[d, 0] = 1.0
        elif w >= s1:
            m[d, ns - 1] = 1.0
        else:
            p = int((w - F32(s0)) / sscale)
            p2 = float(F32((w - (F32(s0) + F32(p) * sscale)) / sscale))
            if p2 < 0.00001:
                m[d, p] = 1.0
            elif p2 > 0.99999:
                m[d, p + 1] = 1.0
            else:
                m[d, p] = 1.0 - p2
                m[d, p + 1] = p2
    return m


def observer_of(svcn, where: str):
    """Read the observer of a ``spectralViewingConditionsType`` node.

    Parameters
    ----------
    svcn : lxml.etree._Element
        The node.
    where : str
        Named in errors.

    Returns
    -------
    tuple
        ``(observer, (start, end, steps))``: the colour matching functions, shape (3, n),
        and their range, nm.

    Raises
    ------
    AppearError
        No ``ObserverFuncs``, no range, or not 3 x steps values.
    """
    obs = svcn.find("ObserverFuncs")
    if obs is None:
        raise AppearError("spectral viewing conditions without ObserverFuncs", where=where)
    try:
        rng = (float(obs.get("start")), float(obs.get("end")), int(obs.get("steps")))
    except (TypeError, ValueError):
        raise AppearError("ObserverFuncs needs start, end, steps", where=where_of(obs)) from None
    values = node_numbers(obs, where_of(obs), limit=3 * max(rng[2], 0),
                          what=f"ObserverFuncs of 3 x {rng[2]}").astype(np.float64)
    if values.size != 3 * rng[2]:
        raise AppearError(f"ObserverFuncs has {values.size} values for 3 x {rng[2]}", where=where_of(obs))
    return values.reshape(3, rng[2]), rng


class EmissionMatrixElement(Element):
    """Emission spectra to XYZ: a 3 x n matrix and an offset built from the observer.

    The matrix is built by :meth:`set_viewing_conditions` (until then the element cannot
    run).

    Parameters
    ----------
    n_in, n_out : int
        The channels (``n_out`` is 3, XYZ).
    rng : tuple
        ``(start, end, steps)`` of the element's ``Wavelengths``, nm.
    white : numpy.ndarray
        The white spectrum, shape (steps,).
    spectra : numpy.ndarray
        One emission spectrum a device channel, shape (vectors, steps).
    offset : numpy.ndarray
        The offset spectrum, shape (steps,).
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "EmissionMatrixElement"

    def __init__(self, n_in, n_out, rng, white, spectra, offset, name=None, where=""):
        super().__init__(n_in, n_out, name, where)
        self.range = rng
        self.white = white
        self.spectra = spectra          # (vectors, steps)
        self.offset = offset
        self.matrix = None
        self.xyz_offset = None

    def set_viewing_conditions(self, svcn) -> None:
        """Build the XYZ matrix from the profile connection conditions' observer.

        The observer is resampled to the element's range and scaled so that the white has
        Y = 1 (``getEmissiveObserver``).

        Parameters
        ----------
        svcn : lxml.etree._Element
            A ``spectralViewingConditionsType`` node (the PCC).

        Raises
        ------
        AppearError
            An observer that does not read (:func:`observer_of`), a white with Y = 0, or
            (inverse element) a matrix that cannot be inverted.
        """
        obs, orng = observer_of(svcn, self.where)
        o = obs @ range_map(orng, self.range).T            # (3, steps)
        k = float(F32(np.dot(o[1], self.white)))
        if k == 0:
            raise AppearError("the white of the emission matrix has Y = 0", where=self.where)
        o = (o / k).astype(F32).astype(np.float64)
        self._build(o)

    def _build(self, o):
        self.matrix = (o @ self.spectra.T).astype(F32)        # (3, n_in)
        self.xyz_offset = (o @ self.offset).astype(F32)

    def _need(self):
        if self.matrix is None:
            raise AppearError(f"{self.kind} needs spectral viewing conditions (a svcn tag)",
                              where=self.where)

    def apply_cf(self, X, env=None, tracer=None):
        self._need()
        return (self.matrix @ X + self.xyz_offset[:, None]).astype(F32)


class InvEmissionMatrixElement(EmissionMatrixElement):
    """XYZ to device values: the offset subtracted, then the inverted 3 x 3 emission matrix."""

    kind = "InvEmissionMatrixElement"

    def _build(self, o):
        fwd = (o @ self.spectra.T).astype(F32).astype(np.float64)      # (3, 3)
        try:
            self.matrix = np.linalg.inv(fwd).astype(F32)
        except np.linalg.LinAlgError:
            raise AppearError("the emission matrix cannot be inverted", where=self.where) from None
        self.xyz_offset = (o @ self.offset).astype(F32)

    def apply_cf(self, X, env=None, tracer=None):
        self._need()
        return (self.matrix @ (X - self.xyz_offset[:, None])).astype(F32)


def parse_emission(node, base_dir, limits: Limits = DEFAULT_LIMITS):
    """Parse an ``EmissionMatrixElement`` or ``InvEmissionMatrixElement``.

    The observer is taken from the element's own profile (its ``svcn``) when it has one.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`; values are taken as float32.

    Returns
    -------
    EmissionMatrixElement or InvEmissionMatrixElement
        As the node's tag.

    Raises
    ------
    AppearError
        Not 3 outputs (3 x 3 for the inverse), no or bad ``Wavelengths``, no
        ``WhiteData`` / ``MatrixData`` or too many values.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    inverse = node.tag == "InvEmissionMatrixElement"
    if n_out != 3 and not inverse or inverse and (n_in, n_out) != (3, 3):
        raise AppearError(f"{node.tag} must give 3 channels (XYZ)", where=w)
    wl = node.find("Wavelengths")
    if wl is None:
        raise AppearError(f"{node.tag} without Wavelengths", where=w)
    try:
        rng = (float(wl.get("start")), float(wl.get("end")), int(wl.get("steps")))
    except (TypeError, ValueError):
        raise AppearError("Wavelengths needs start, end, steps", where=where_of(wl)) from None
    if rng[2] < 2 or rng[2] > limits.max_samples:
        raise AppearError(f"invalid number of wavelength steps {rng[2]}", where=where_of(wl))
    nvec = n_out if inverse else n_in

    def arr(tag, size, required):
        sub = node.find(tag)
        if sub is None:
            if required:
                raise AppearError(f"{node.tag} without {tag}", where=w)
            return np.zeros(size)
        v = node_numbers(sub, where_of(sub), limit=size, what=tag).astype(np.float64)
        if v.size > size:
            raise AppearError(f"{tag} has {v.size} values, at most {size}", where=where_of(sub))
        out = np.zeros(size)
        out[:v.size] = v
        return out

    white = arr("WhiteData", rng[2], True)
    spectra = arr("MatrixData", nvec * rng[2], True).reshape(nvec, rng[2])
    offset = arr("OffsetData", rng[2], False)
    cls = InvEmissionMatrixElement if inverse else EmissionMatrixElement
    elem = cls(n_in, n_out, rng, white.astype(F32).astype(np.float64),
               spectra.astype(F32).astype(np.float64), offset.astype(F32).astype(np.float64),
               node.get("Name"), w)
    svcn = next(iter(node.getroottree().getroot().iter("spectralViewingConditionsType")), None)
    if svcn is not None:
        elem.set_viewing_conditions(svcn)
    return elem
