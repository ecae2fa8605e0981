"""``XYZToJabElement`` / ``JabToXYZElement``: the reference's CIECAM02-style converter.

A port of ``CIccCamConverter`` (IccCAM.cpp) -- its own constants (HPE matrix used as
CAT, corrected hyperbolic response with alpha 0.2307 and exponent 0.3169, ``pow(x, 0.333333)``
in F_L) -- vectorised and computed in double, results rounded to float32. It is not
colour-science's CIECAM02 (the reference's differs in those details), so profiles that use
it compute what the reference computes.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import where_of

F32 = np.float32
_MFOR = np.array([[0.38970, 0.68898, -0.07868], [-0.22981, 1.18340, 0.04641], [0, 0, 1.0]],
                 dtype=F32)
_MINV = np.array([[1.910197, -1.1121240, 0.201908], [0.370950, 0.6290540, 0.000008],
                  [0, 0, 1.0]], dtype=F32)


def _f32(x):
    return np.asarray(x, dtype=np.float64).astype(F32)


def _d(x):
    return np.asarray(x).astype(np.float64)


def _mat(m, v):
    """Multiply_vect_by_mx in float32, left to right."""
    m = m.astype(F32)
    return np.stack([(m[i, 0] * v[0] + m[i, 1] * v[1]) + m[i, 2] * v[2] for i in range(3)]).astype(F32)


class CamConverter:
    """Viewing-condition coefficients (``CalcCoefficients``) and the two directions.

    Variables the reference stores as ``icFloatNumber`` are rounded to float32 where it
    rounds them; expressions it evaluates in double are evaluated in double.

    Parameters
    ----------
    white : array_like, shape (3,)
        XYZ of the adopted white, on the scale of the XYZ the element converts.
    La : float
        The adapting luminance, cd/m2 (``Luminance``).
    Yb : float
        The background's relative luminance, on the white's Y scale
        (``BackgroundLuminance``).
    c : float
        The impact of the surround (``ImpactSurround``).
    Nc : float
        The chromatic induction factor (``ChromaticInductionFactor``).
    F : float
        The factor of the degree of adaptation (``AdaptationFactor``).
    """

    def __init__(self, white, La, Yb, c, Nc, F):
        with np.errstate(all="ignore"):
            self._coefficients(white, La, Yb, c, Nc, F)

    def _coefficients(self, white, La, Yb, c, Nc, F):
        """``CalcCoefficients`` with the reference's IEEE arithmetic: the double-precision
        steps are numpy float64 scalars, not Python floats, so that degenerate viewing
        conditions (a luminance ``La`` or background ``Yb`` of 0 or below, a white of Y 0)
        give the infinities and NaNs C gives (division by zero, ``pow`` of a negative base)
        instead of raising: the reference accepts such an element and every output of it is
        NaN (checked with its ``iccApplyNamedCmm``), and so is ours."""
        D64 = np.float64
        self.white = _f32(white)
        self.La, self.Yb, self.c, self.Nc, self.F = (F32(v) for v in (La, Yb, c, Nc, F))
        self.alfa, self.exp = F32(0.2307), F32(0.3169)
        epow = np.power(D64(2.7182818), -(D64(self.La) + 42.0) / 92.0)
        self.D = F32(D64(self.F) * (1.0 - epow / 3.6))
        k = F32(1.0) / (F32(5.0) * self.La + F32(1.0))
        k = F32(np.power(D64(k), 4.0))
        La5 = F32(5.0) * self.La
        self.Fl = F32(0.2 * D64(k) * D64(La5)
                      + 0.1 * D64(F32(1) - k) * D64(F32(1) - k) * np.power(D64(La5), 0.333333))
        self.n = F32(self.Yb / self.white[1])
        self.factor = F32(np.power(1.64 - np.power(0.29, D64(self.n)), 0.73))
        self.Nbb = F32(0.725 / np.power(D64(self.n), 0.2))
        self.z = F32(1.48 + np.sqrt(D64(self.n)))
        self.rgbw = _mat(_MFOR, self.white)
        self.x0 = F32(D64(self.Fl) * 4.00 / 255.0)
        self.cc = F32(((F32(1) + self.alfa) * self._h(self.x0) / self._h(self.Fl) - self.alfa)
                      * self._f(self.Fl) / self.x0)
        rgbC = self._ref(self.rgbw)
        rgbP = (self._hyper(self.Fl * rgbC / F32(100)) + F32(0.1)).astype(F32)
        self.Aw = F32((2.0 * D64(rgbP[0]) + D64(rgbP[1]) + D64(rgbP[2]) / 20.0 - 0.305)
                      * D64(self.Nbb))

    def _gain(self):
        return (_d(self.D * self.white[1] / self.rgbw) + 1.0 - _d(self.D))

    def _ref(self, rgb):
        g = self._gain()
        g = g.reshape((3,) + (1,) * (np.ndim(rgb) - 1))
        return _f32(g * _d(rgb))

    def _ref_inv(self, rgbC):
        g = self._gain().reshape((3,) + (1,) * (np.ndim(rgbC) - 1))
        return _f32(_d(rgbC) / g)

    def _f(self, x):
        p = np.power(_d(x), 0.42)
        return _f32(400.0 * p / (27.13 + p))

    def _h(self, x):
        p = np.power(_d(x), float(self.exp))
        return _f32(400.0 * p / (27.13 + p))

    def _hinv(self, y):
        y = _d(y)
        return _f32(np.power(27.13 * y / (400.0 - y), 1.0 / float(self.exp)))

    def _hyper(self, x):
        x = np.asarray(x, dtype=F32)
        with np.errstate(all="ignore"):
            ax = np.abs(x)
            big = ((F32(1) + self.alfa) * self._h(ax) / self._h(self.Fl) - self.alfa) * self._f(self.Fl)
            lin = self.cc * x
            return np.where(ax <= self.x0, lin, np.where(x < 0, -big, big)).astype(F32)

    def _hyper_inv(self, y):
        y = np.asarray(y, dtype=F32)
        with np.errstate(all="ignore"):
            ay = np.abs(y)
            hy = ((ay / self._f(self.Fl) + self.alfa) / (F32(1) + self.alfa) * self._h(self.Fl)).astype(F32)
            inv = self._hinv(hy)
            lin = (y / self.cc).astype(F32)
            return np.where(ay <= self.cc * self.x0, lin, np.where(y < 0, -inv, inv)).astype(F32)

    @staticmethod
    def _ch(a, b):
        h = _f32(_d(np.arctan2(a * 0 + b, a)) * 180.0 / np.pi)
        h = np.where(h < 0, _f32(_d(h) + 360.0), h).astype(F32)
        return h

    def xyz_to_jab(self, X):
        """XYZ -> J, a, b (``CIccCamConverter::XYZToJab``).

        Parameters
        ----------
        X : array_like, shape (3, ...)
            XYZ, channel-first, on the white's scale.

        Returns
        -------
        numpy.ndarray
            float32, shape (3, ...): lightness J (0-100 up to the white) and the chroma
            coordinates a = C cos h, b = C sin h.
        """
        X = np.asarray(X, dtype=F32)
        with np.errstate(all="ignore"):
            rgb = np.maximum(_mat(_MFOR, X), F32(0.0))
            rgbC = self._ref(rgb)
            rgbP = (self._hyper(self.Fl * rgbC / F32(100)) + F32(0.1)).astype(F32)
            r0, r1, r2 = _d(rgbP[0]), _d(rgbP[1]), _d(rgbP[2])
            la = _f32(r0 - 12.0 * r1 / 11.0 + r2 / 11.0)
            lb = _f32((_d(rgbP[0] + rgbP[1]) - 2.0 * r2) / 9.0)
            chroma = np.sqrt(la * la + lb * lb).astype(F32)
            h = self._ch(la, lb)
            hr = (h * F32(np.pi) / F32(180.0)).astype(F32)
            A = _f32((2.0 * r0 + r1 + r2 / 20.0 - 0.305) * float(self.Nbb))
            J = _f32(100.0 * _d(np.power(_d(A / self.Aw), float(self.c * self.z)).astype(F32)))
            et = _f32((np.cos(_d(hr) + 2.0) + 3.8) / 4.0)
            den = _d(rgbP[0] + rgbP[1]) + 21.0 / 20.0 * r2
            t = _f32(50.0 * _d(chroma) * 100 * _d(et) * 10.0 / 13.0 * float(self.Nc)
                     * float(self.Nbb) / den)
            C = _f32(np.power(_d(t), 0.9) * np.sqrt(_d(J) / 100.0) * float(self.factor))
            ac = _f32(C * _f32(np.cos(_d(hr))))
            bc = _f32(C * _f32(np.sin(_d(hr))))
            return np.stack([J, ac, bc]).astype(F32)

    def jab_to_xyz(self, jab):
        """J, a, b -> XYZ: the inverse of :meth:`xyz_to_jab` (``CIccCamConverter::JabToXYZ``).

        Parameters
        ----------
        jab : array_like, shape (3, ...)
            J, a, b, channel-first.

        Returns
        -------
        numpy.ndarray
            float32 XYZ, shape (3, ...), on the white's scale.
        """
        jab = np.asarray(jab, dtype=F32)
        J, ja, jb = jab[0], jab[1], jab[2]
        with np.errstate(all="ignore"):
            C = _d(np.sqrt(ja * ja + jb * jb).astype(F32))
            ratio = C / (np.sqrt(_d(J) / 100.0) * float(self.factor))
            t = np.power(ratio, 1.0 / 0.9)
            A = float(self.Aw) * np.power(_d(J) / 100.0, 1.0 / float(self.c * self.z))
            p2 = _f32((A / float(self.Nbb) + float(F32(0.305))) * 460.0 / 1403.0)
            h = self._ch(ja, jb)
            hr = (h * F32(np.pi) / F32(180.0)).astype(F32)
            et = _f32((np.cos(_d(hr) + 2.0) + 3.8) / 4.0)
            p1 = _f32(_d(F32(50000.0) / F32(13.0) * self.Nc * self.Nbb * et) / t)
            p3 = F32(21.0) / F32(20.0)
            num = (p2 * (F32(2.0) + p3)).astype(F32)
            k1 = (F32(2.0) + p3) * (F32(220.0) / F32(1403.0))
            k2 = F32(27.0) / F32(1403.0)
            k3 = p3 * (F32(6300.0) / F32(1403.0))
            use_a = (h <= 45) | (h >= 315) | ((h > 135) & (h < 225))
            tanv = _f32(np.tan(_d(hr)))
            sa = np.where((h > 90) & (h < 270), F32(-1), F32(1)) * _f32(np.sqrt(1 + _d(tanv) ** 2))
            p5 = (p1 * sa).astype(F32)
            a1 = (num / (p5 + k1 - (k2 - k3) * tanv)).astype(F32)
            b1 = (a1 * tanv).astype(F32)
            cot = np.where((np.abs(_d(h) - 90) < 1e-5) | (np.abs(_d(h) - 270) < 1e-5), F32(0.0),
                           _f32(1 / np.tan(_d(hr)))).astype(F32)
            sb = np.where(h > 180, F32(-1), F32(1)) * _f32(np.sqrt(1 + _d(cot) ** 2))
            p4 = (p1 * sb).astype(F32)
            b2 = (num / (p4 + k1 * cot - k2 + k3)).astype(F32)
            a2 = (b2 * cot).astype(F32)
            aa, bb = _d(np.where(use_a, a1, a2)), _d(np.where(use_a, b1, b2))
            rgbP = np.stack([_f32(_d(p2) + (451.0 * aa + 288.0 * bb) / 1403.0),
                             _f32(_d(p2) + (-891.0 * aa - 261.0 * bb) / 1403.0),
                             _f32(_d(p2) + (-220.0 * aa - 6300.0 * bb) / 1403.0)])
            rgbP = np.where(t < 1.0e-5, p2, rgbP)
            rgbP = np.where(J < 1.0e-5, F32(0.1), rgbP).astype(F32)
            rgbP = np.maximum(rgbP, F32(0.0))
            rgbC = (F32(100) * self._hyper_inv(rgbP - F32(0.1)) / self.Fl).astype(F32)
            rgb = self._ref_inv(rgbC)
            return _mat(_MINV, rgb)


def _params(node, where: str) -> CamConverter:
    p = node.find("ColorAppearanceParams")
    if p is None:
        raise AppearError("missing ColorAppearanceParams", where=where)
    xyz = p.find("WhitePoint/XYZNumber")
    if xyz is None:
        raise AppearError("missing CAM WhitePoint XYZNumber", where=where)
    try:
        white = [float(xyz.get(k)) for k in ("X", "Y", "Z")]
        vals = [float(p.findtext(k)) for k in ("Luminance", "BackgroundLuminance", "ImpactSurround",
                                               "ChromaticInductionFactor", "AdaptationFactor")]
    except (TypeError, ValueError):
        raise AppearError("incomplete or non-numeric ColorAppearanceParams", where=where) from None
    return CamConverter(white, *vals)


class XYZToJabElement(Element):
    """XYZ -> Jab through a :class:`CamConverter` (3 channels in and out).

    Parameters
    ----------
    cam : CamConverter
        The viewing conditions' converter.
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "XYZToJabElement"

    def __init__(self, cam, name=None, where=""):
        super().__init__(3, 3, name, where)
        self.cam = cam

    def apply_cf(self, X, env=None, tracer=None):
        return self.cam.xyz_to_jab(X)


class JabToXYZElement(XYZToJabElement):
    """Jab -> XYZ through a :class:`CamConverter`, the inverse of :class:`XYZToJabElement`."""

    kind = "JabToXYZElement"

    def apply_cf(self, X, env=None, tracer=None):
        return self.cam.jab_to_xyz(X)


def parse_cam(node, base_dir, limits: Limits = DEFAULT_LIMITS):
    """Parse an ``XYZToJabElement`` or ``JabToXYZElement`` and its ``ColorAppearanceParams``.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element` (the element reads no files).

    Returns
    -------
    XYZToJabElement or JabToXYZElement
        As the node's tag.

    Raises
    ------
    AppearError
        Not 3 channels in and out, missing or non-numeric viewing conditions or white.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if (n_in, n_out) != (3, 3):
        raise AppearError(f"{node.tag} must have 3 input and 3 output channels", where=w)
    cls = JabToXYZElement if node.tag == "JabToXYZElement" else XYZToJabElement
    return cls(_params(node, w), node.get("Name"), w)
