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
                 dtype=F32).astype(np.float64)
_MINV = np.array([[1.910197, -1.1121240, 0.201908], [0.370950, 0.6290540, 0.000008],
                  [0, 0, 1.0]], dtype=F32).astype(np.float64)
_ALFA = float(F32(0.2307))
_EXP = float(F32(0.3169))


class CamConverter:
    """Viewing-condition coefficients (``CalcCoefficients``) and the two directions."""

    def __init__(self, white, La, Yb, c, Nc, F):
        self.white = np.array(white, dtype=F32).astype(np.float64)
        self.La, self.Yb, self.c, self.Nc, self.F = (float(F32(v)) for v in (La, Yb, c, Nc, F))
        epow = 2.7182818 ** (-(self.La + 42.0) / 92.0)
        self.D = self.F * (1.0 - epow / 3.6)
        k = 1.0 / (5.0 * self.La + 1.0)
        k = k ** 4
        La5 = 5.0 * self.La
        self.Fl = 0.2 * k * La5 + 0.1 * (1 - k) * (1 - k) * La5 ** 0.333333
        self.n = self.Yb / self.white[1]
        self.factor = (1.64 - 0.29 ** self.n) ** 0.73
        self.Nbb = 0.725 / self.n ** 0.2
        self.z = 1.48 + np.sqrt(self.n)
        self.rgbw = _MFOR @ self.white
        self.gain = self.D * self.white[1] / self.rgbw + 1.0 - self.D
        self.x0 = self.Fl * 4.0 / 255.0
        self.cc = ((1 + _ALFA) * self._h(self.x0) / self._h(self.Fl) - _ALFA) * self._f(self.Fl) / self.x0
        rgbP = self._hyper(self.Fl * (self.gain * self.rgbw) / 100.0) + 0.1
        self.Aw = (2.0 * rgbP[0] + rgbP[1] + rgbP[2] / 20.0 - 0.305) * self.Nbb

    @staticmethod
    def _f(x):
        p = np.power(x, 0.42)
        return 400.0 * p / (27.13 + p)

    @staticmethod
    def _h(x):
        p = np.power(x, _EXP)
        return 400.0 * p / (27.13 + p)

    def _hyper(self, x):
        x = np.asarray(x, dtype=np.float64)
        ax = np.abs(x)
        big = ((1 + _ALFA) * self._h(np.maximum(ax, self.x0)) / self._h(self.Fl) - _ALFA) * self._f(self.Fl)
        return np.where(ax <= self.x0, self.cc * x, np.sign(x) * big)

    def _hyper_inv(self, y):
        ay = np.abs(y)
        hy = (ay / self._f(self.Fl) + _ALFA) / (1 + _ALFA) * self._h(self.Fl)
        with np.errstate(all="ignore"):
            inv = np.power(27.13 * hy / (400.0 - hy), 1.0 / _EXP)
        return np.where(ay <= self.cc * self.x0, y / self.cc, np.where(y < 0, -inv, inv))

    def xyz_to_jab(self, X):
        with np.errstate(all="ignore"):
            rgb = np.maximum(_MFOR @ X, 0.0)
            rgbC = self.gain[:, None] * rgb
            rgbP = self._hyper(self.Fl * rgbC / 100.0) + 0.1
            la = rgbP[0] - 12.0 * rgbP[1] / 11.0 + rgbP[2] / 11.0
            lb = (rgbP[0] + rgbP[1] - 2.0 * rgbP[2]) / 9.0
            chroma = np.sqrt(la * la + lb * lb)
            h = np.degrees(np.arctan2(lb, la))
            h = np.where(h < 0, h + 360.0, h)
            hr = h * np.pi / 180.0
            A = (2.0 * rgbP[0] + rgbP[1] + rgbP[2] / 20.0 - 0.305) * self.Nbb
            J = 100.0 * np.power(A / self.Aw, self.c * self.z)
            et = (np.cos(hr + 2.0) + 3.8) / 4.0
            t = (50.0 * chroma * 100 * et * 10.0 / 13.0 * self.Nc * self.Nbb
                 / (rgbP[0] + rgbP[1] + 21.0 / 20.0 * rgbP[2]))
            C = np.power(t, 0.9) * np.sqrt(J / 100.0) * self.factor
            return np.stack([J, C * np.cos(hr), C * np.sin(hr)])

    def jab_to_xyz(self, jab):
        J, a, b = jab[0], jab[1], jab[2]
        with np.errstate(all="ignore"):
            C = np.sqrt(a * a + b * b)
            t = np.power(C / (np.sqrt(J / 100.0) * self.factor), 1.0 / 0.9)
            A = self.Aw * np.power(J / 100.0, 1.0 / (self.c * self.z))
            p2 = (A / self.Nbb + 0.305) * 460.0 / 1403.0
            h = np.degrees(np.arctan2(b, a))
            h = np.where(h < 0, h + 360.0, h)
            hr = h * np.pi / 180.0
            et = (np.cos(hr + 2.0) + 3.8) / 4.0
            p1 = (50000.0 / 13.0) * self.Nc * self.Nbb * et / t
            p3 = 21.0 / 20.0
            num = p2 * (2.0 + p3)
            tanv = np.tan(hr)
            use_a = (h <= 45) | (h >= 315) | ((h > 135) & (h < 225))
            sa = np.where((h > 90) & (h < 270), -1.0, 1.0) * np.sqrt(1 + tanv * tanv)
            a1 = num / (p1 * sa + (2.0 + p3) * (220.0 / 1403.0) - (27.0 / 1403.0 - p3 * (6300.0 / 1403.0)) * tanv)
            b1 = a1 * tanv
            cot = np.where((np.abs(h - 90) < 1e-5) | (np.abs(h - 270) < 1e-5), 0.0, 1.0 / tanv)
            sb = np.where(h > 180, -1.0, 1.0) * np.sqrt(1 + cot * cot)
            b2 = num / (p1 * sb + (2.0 + p3) * (220.0 / 1403.0) * cot - 27.0 / 1403.0 + p3 * (6300.0 / 1403.0))
            a2 = b2 * cot
            aa = np.where(use_a, a1, a2)
            bb = np.where(use_a, b1, b2)
            rgbP = np.stack([p2 + (451.0 * aa + 288.0 * bb) / 1403.0,
                             p2 + (-891.0 * aa - 261.0 * bb) / 1403.0,
                             p2 + (-220.0 * aa - 6300.0 * bb) / 1403.0])
            flat = t < 1.0e-5
            rgbP = np.where(flat, p2, rgbP)
            rgbP = np.where(J < 1.0e-5, 0.1, rgbP)
            rgbP = np.maximum(rgbP, 0.0)
            rgbC = 100.0 * self._hyper_inv(rgbP - 0.1) / self.Fl
            rgb = rgbC / self.gain[:, None]
            return _MINV @ rgb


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
    kind = "XYZToJabElement"

    def __init__(self, cam, name=None, where=""):
        super().__init__(3, 3, name, where)
        self.cam = cam

    def apply_cf(self, X, env=None, tracer=None):
        return self.cam.xyz_to_jab(X.astype(np.float64)).astype(F32)


class JabToXYZElement(XYZToJabElement):
    kind = "JabToXYZElement"

    def apply_cf(self, X, env=None, tracer=None):
        return self.cam.jab_to_xyz(X.astype(np.float64)).astype(F32)


def parse_cam(node, base_dir, limits: Limits = DEFAULT_LIMITS):
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if (n_in, n_out) != (3, 3):
        raise AppearError(f"{node.tag} must have 3 input and 3 output channels", where=w)
    cls = JabToXYZElement if node.tag == "JabToXYZElement" else XYZToJabElement
    return cls(_params(node, w), node.get("Name"), w)
