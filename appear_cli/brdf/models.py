"""BRDF models behind one registry, vectorised over pixels and geometries.

Every model returns the **reflectance factor** ``rf_c = pi * f_r,c`` per channel ``c`` (X, Y, Z)
on the Y = 1 scale (a perfect diffuser gives 1; XYZ on the Y = 100 scale is ``100 * rf``).
``Rd = (Rd_X, Rd_Y, Rd_Z)`` is the diffuse colour on the Y = 1 scale; the specular term
carries the light's white ``W`` (Y = 1 scale, for example D50 2 degree ``(0.9642, 1, 0.8249)``).
See ``../shared/docs/GUIDE.md`` (BRDF) and ``docs/brdf.md``.

Geometry, from unit vectors ``L`` (to the light), ``V`` (to the viewer) and the normal ``N``::

    ci = N.L   cr = N.V   H = normalise(L + V)   ch = N.H   vh = V.H   tan2 = (1 - ch^2) / ch^2

``ch = cos(delta)``, the half angle of the seed (Article V, ``delta = (theta_r - theta_i)/2`` in
the GUIDE.md sign convention). **Shadowed and grazing geometries**: wherever ``ci <= EPS`` or
``cr <= EPS`` (``EPS = 1e-6``, so that 90 degrees, whose cosine is 6e-17 in floating point,
counts as grazing) the whole reflectance factor (diffuse and specular) is 0.

Formulas (exactly what :meth:`BRDFModel.evaluate` computes, also in ``BRDFModel.formula``):

* ``ward`` (seed eq. 2.19; Article VI eq. 1; Article V eq. 1 without ``I_i cos theta_i``)::

      rf_c = Rd_c + ks W_c exp(-tan2 / m^2) / (4 m^2 sqrt(ci cr))

* ``ct5`` (seed eq. 2.20, 2.22; Article V eq. 2-5, F = 1, no ambient term)::

      rf_c = (1 - ks) Rd_c + ks W_c F D G / (ci cr)
      D = exp(-tan2 / m^2) / (m^2 ch^4)     G = min(1, 2 ch cr / vh, 2 ch ci / vh)     F = 1

  (``pi Rs`` with ``Rs = F D G / (pi ci cr)`` of Article V eq. 2.)
* ``ct7``: ``ct5`` with a Schlick Fresnel term (seed eq. 2.21, taken at the microfacet angle
  ``vh`` as in Article V's description of F) with a free exponent ``p``::

      F = F0 + (1 - F0) (1 - vh)^p           (p = 5 is Schlick's approximation)

* ``ct9``: ``ct7`` plus a second Beckmann lobe (haze) ``ks2, m2`` sharing F and G::

      rf_c = (1 - ks)(1 - ks2) Rd_c + W_c F G (ks D(m) + ks2 D(m2)) / (ci cr)

* ``blinn-phong`` (seed eq. 2.18, ``f_r = kd/pi + ks cos^alpha theta_h``, unnormalised)::

      rf_c = Rd_c + pi ks W_c ch^alpha

* ``lafortune``: Lambert plus one isotropic Lafortune lobe, normalised as in BRDFLab
  (``(n + 2) / (2 pi)``, lobe divided by ``max(|Cxy|, |Cz|)^n``)::

      s = Cxy (Lx Vx + Ly Vy) + Cz Lz Vz      (components in the frame of N)
      rf_c = Rd_c + ks W_c (n + 2)/2 * (max(s, 0) / max(|Cxy|, |Cz|))^n

All six are reciprocal (symmetric in L and V).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError

#: D50, CIE 1931 2 degree white on the Y = 1 scale (the default light white W).
D50_WHITE = PCS_WHITE

#: Cosines at or below this count as shadowed / grazing (reflectance factor 0).
EPS = 1e-6

#: Pixels per block in :meth:`BRDFModel.evaluate` (keeps the temporaries in cache).
_BLOCK = 16384


@dataclass(frozen=True)
class Geometry:
    """Per-geometry cosines (arrays of any common shape, or scalars; no channel axis).

    Parameters
    ----------
    ci : ndarray
        ``N.L``.
    cr : ndarray
        ``N.V``.
    ch : ndarray
        ``N.H = cos(delta)``, the half angle of the seed.
    vh : ndarray
        ``V.H``.
    tan2 : ndarray
        ``tan^2(delta) = (1 - ch^2) / ch^2``.
    lx_vx_ly_vy : ndarray or None
        Tangential part of ``L.V`` in the frame of ``N`` (Lafortune); None when not computed.
    lit : ndarray of bool
        ``ci > EPS`` and ``cr > EPS``.
    """

    ci: np.ndarray
    cr: np.ndarray
    ch: np.ndarray
    vh: np.ndarray
    tan2: np.ndarray
    lx_vx_ly_vy: np.ndarray | None  # tangential part of L.V in the frame of N (Lafortune)
    lit: np.ndarray           # ci > EPS and cr > EPS


def _dot(a, b):
    """``a . b`` over the last axis, bit for bit ``(a * b).sum(-1)``: ``(a0 b0 + a1 b1) + a2 b2``.

    Component by component: no ``(..., 3)`` product and no reduction over a length-3 axis (the
    slow part of ``sum(-1)``). Two single vectors keep the reduction (a scalar, computed once).
    """
    if a.ndim <= 1 and b.ndim <= 1:
        return (a * b).sum(-1)
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def geometry(L, V, N=None, *, tangential: bool = True) -> Geometry:
    """Cosines of the model geometry from unit vectors ``L, V`` and normal ``N`` (default +z).

    Parameters
    ----------
    L : array_like, shape (..., 3)
        Unit vector to the light.
    V : array_like, shape (..., 3)
        Unit vector to the viewer.
    N : array_like, shape (..., 3), optional
        Unit normal; None is +z (the cosines are then the z components).
    tangential : bool, optional
        Compute ``lx_vx_ly_vy`` (only Lafortune uses it).

    Returns
    -------
    Geometry
        The cosines; shadowed geometries are flagged in ``lit``.

    Notes
    -----
    ``L``, ``V``, ``N`` broadcast against each other and are used as given (callers pass unit
    vectors). Single vectors (shape ``(3,)``) give scalars, so a light/view pair over many
    normals costs one dot product per pixel and per vector.
    """
    L = np.asarray(L, dtype=float)
    V = np.asarray(V, dtype=float)
    if N is None:
        ci = L[..., 2]
        cr = V[..., 2]
    else:
        N = np.asarray(N, dtype=float)
        ci = np.einsum("...k,...k->...", L, N) if L.shape == N.shape else _dot(L, N)
        cr = _dot(V, N)
    S = L + V
    norm = np.sqrt(_dot(S, S))
    lit = (ci > EPS) & (cr > EPS) & (norm > 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ch = (ci + cr) / norm  # N.H = (N.L + N.V) / |L + V|
        vh = 0.5 * norm        # V.H = |L + V| / 2 for unit L, V
        ch2 = ch * ch
        tan2 = np.maximum(1.0 - ch2, 0.0) / ch2
    tang = _dot(L, V) - ci * cr if tangential else None  # L.V minus the normal components
    return Geometry(ci=ci, cr=cr, ch=ch, vh=vh, tan2=tan2, lx_vx_ly_vy=tang, lit=lit)


# --- model terms ---------------------------------------------------------------------------
# Each function takes (p, g): p is a tuple of parameter arrays (shape (...,) each, broadcasting
# with the geometry), g a Geometry. It returns (kd, spec): the weight of Rd (None for 1) and the
# specular factor, so that rf_c = kd Rd_c + spec W_c for lit geometries; the callers combine
# them channel by channel and zero the shadowed geometries.

def _power(x, y):
    """``x ** y``; a base with fewer dimensions than the exponent (a single light/view pair
    under per-pixel exponents) is spread to the full shape first: numpy's vectorised power
    then runs (about twice as fast as with a broadcast scalar base, the same values)."""
    if np.ndim(x) < np.ndim(y):
        x = np.full(np.broadcast_shapes(np.shape(x), np.shape(y)), x)
    return x ** y


def _beckmann(tan2, ch4, m):
    """Beckmann ``D(m)`` from ``tan2`` and ``ch4 = ch ** 4`` (shared by ct9's two lobes)."""
    m2 = m * m
    return np.exp(-tan2 / m2) / (m2 * ch4)


def _shadowing(ci, cr, ch, vh):
    two_ch = 2.0 * ch
    return np.minimum(1.0, np.minimum(two_ch * cr / vh, two_ch * ci / vh))


def _schlick(vh, F0, p):
    return F0 + (1.0 - F0) * _power(np.maximum(1.0 - vh, 0.0), p)


def _ward(p, g):
    ks, m = p[3], p[4]
    m2 = m * m
    return None, ks * np.exp(-g.tan2 / m2) / (4.0 * m2 * np.sqrt(g.ci * g.cr))


def _ct5(p, g):
    ks, m = p[3], p[4]
    spec = ks * _beckmann(g.tan2, g.ch ** 4, m) * _shadowing(g.ci, g.cr, g.ch, g.vh) / (g.ci * g.cr)
    return 1.0 - ks, spec


def _ct7(p, g):
    ks, m, F0, pw = p[3], p[4], p[5], p[6]
    F = _schlick(g.vh, F0, pw)
    spec = ks * F * _beckmann(g.tan2, g.ch ** 4, m) * _shadowing(g.ci, g.cr, g.ch, g.vh) / (g.ci * g.cr)
    return 1.0 - ks, spec


def _ct9(p, g):
    ks, m, F0, pw, ks2, m2 = p[3], p[4], p[5], p[6], p[7], p[8]
    F = _schlick(g.vh, F0, pw)
    ch4 = g.ch ** 4
    lobes = ks * _beckmann(g.tan2, ch4, m) + ks2 * _beckmann(g.tan2, ch4, m2)
    spec = F * _shadowing(g.ci, g.cr, g.ch, g.vh) * lobes / (g.ci * g.cr)
    return (1.0 - ks) * (1.0 - ks2), spec


def _blinn_phong(p, g):
    ks, alpha = p[3], p[4]
    return None, np.pi * ks * _power(g.ch, alpha)


def _lafortune(p, g):
    ks, cxy, cz, n = p[3], p[4], p[5], p[6]
    s = cxy * g.lx_vx_ly_vy + cz * g.ci * g.cr
    cmax = np.maximum(np.abs(cxy), np.abs(cz))
    ratio = np.where(cmax > 0, np.maximum(s, 0.0) / np.where(cmax > 0, cmax, 1.0), 0.0)
    return None, ks * 0.5 * (n + 2.0) * _power(ratio, n)


def _flat(a, shape, n):
    """``a (..., k)`` as one row ``(k,)`` (a single vector) or as an ``(n, k)`` view (``a``
    spans the whole broadcast ``shape`` and flattens without a copy), else None (the caller
    blocks along the first axis and broadcasts ``a`` as it is)."""
    if a is None or a.ndim == 1:
        return a
    if a.shape[:-1] == shape:
        try:
            return np.reshape(a, (n, a.shape[-1]), copy=False)
        except ValueError:  # not contiguous: flattening would copy the whole input
            return None
    return None


_IGNORE = dict(over="ignore", under="ignore", invalid="ignore", divide="ignore")


@dataclass(frozen=True)
class BRDFModel:
    """One BRDF model: parameter names (in order), bounds, start values and the formula.

    ``evaluate`` and ``evaluate_inplane`` give the reflectance factor ``pi f_r`` per channel on
    the Y = 1 scale.

    Parameters
    ----------
    name : str
        The registry name.
    parameters : tuple of str
        Parameter names in order, ``Rd_X, Rd_Y, Rd_Z`` first.
    bounds : tuple of (float, float)
        Lower and upper bound of each parameter.
    start : tuple of float
        Start values of a fit.
    formula : str
        The formula as text (what :meth:`evaluate` computes; in model files).
    description : str
        One line with the seed's equation numbers.
    _term : callable
        ``(params, geometry) -> (kd, spec)``: the weight of Rd (None for 1) and the specular
        factor, so that ``rf_c = kd Rd_c + spec W_c`` where lit.
    diffuse : tuple of int, optional
        The indices of ``Rd_X, Rd_Y, Rd_Z`` (Article V scales them).
    reciprocal : bool, optional
        Symmetric in L and V.
    tangential : bool, optional
        The formula uses ``Lx Vx + Ly Vy`` (Lafortune), which :func:`geometry` then computes.
    example_specular : tuple of float, optional
        The specular parameters (those after Rd_X, Rd_Y, Rd_Z) of a typical glossy print's
        substrate: the synthetic gonio data (``brdf.synthetic``) and the demo start from them.
    """

    name: str
    parameters: tuple
    bounds: tuple
    start: tuple
    formula: str
    description: str
    _term: Callable = field(repr=False, compare=False)
    diffuse: tuple = (0, 1, 2)
    reciprocal: bool = True
    tangential: bool = False
    #: The specular parameters (those after Rd_X, Rd_Y, Rd_Z) of a typical glossy print's
    #: substrate: the synthetic gonio data (``brdf.synthetic``) and the demo start from them.
    example_specular: tuple = ()

    @property
    def n_parameters(self) -> int:
        """The number of parameters."""
        return len(self.parameters)

    def check_params(self, params) -> np.ndarray:
        """``params`` as a float array whose last axis is the model's parameters.

        Parameters
        ----------
        params : array_like, shape (..., P)
            Parameter values.

        Returns
        -------
        ndarray, shape (..., P)
            The parameters.

        Raises
        ------
        AppearError
            A last axis other than :attr:`n_parameters`.
        """
        p = np.asarray(params, dtype=float)
        if p.shape[-1:] != (self.n_parameters,):
            raise AppearError(
                f"model {self.name} takes {self.n_parameters} parameters "
                f"({', '.join(self.parameters)}), got shape {p.shape}")
        return p

    def evaluate(self, params, L, V, N=None, white=D50_WHITE) -> np.ndarray:
        """Reflectance factor ``pi f_r`` per channel, ``(..., 3)``, Y = 1 scale.

        Parameters
        ----------
        params : array_like, shape (..., P)
            Model parameters in the order of :attr:`parameters` (Rd on the Y = 1 scale).
        L : array_like, shape (..., 3)
            Unit vectors to the light.
        V : array_like, shape (..., 3)
            Unit vectors to the viewer.
        N : array_like, shape (..., 3), optional
            Unit normals (+z by default).
        white : array_like, shape (3,) or (..., 3), optional
            The light's white ``W``, Y = 1 (D50 2 degree by default).

        Returns
        -------
        ndarray, shape (..., 3)
            Reflectance factor ``pi f_r`` per channel X, Y, Z, Y = 1 scale (0 where shadowed).

        Raises
        ------
        AppearError
            A wrong number of parameters.

        Notes
        -----
        The inputs broadcast against each other. Shadowed geometries (``N.L <= EPS`` or
        ``N.V <= EPS``) give 0. Large inputs are evaluated in blocks of ``_BLOCK`` pixels written
        straight into the output, so that the temporaries stay in cache. When every input is either
        one vector (``(3,)`` / ``(P,)``) or spans the whole broadcast shape (per-pixel parameters,
        normals, images) the blocks run over the flattened pixels and single ``L``, ``V`` reduce to
        scalars (:func:`geometry`); other broadcasts are blocked along their first axis.
        """
        p = self.check_params(params)
        L = np.asarray(L, dtype=float)
        V = np.asarray(V, dtype=float)
        Nv = None if N is None else np.asarray(N, dtype=float)
        W = np.asarray(white, dtype=float)
        arrays = [p[..., 0], L[..., 0], V[..., 0], W[..., 0]] + ([] if Nv is None else [Nv[..., 0]])
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
        n_total = int(np.prod(shape)) if shape else 1
        flat = [_flat(a, shape, n_total) for a in (p, L, V, Nv, W)]
        if all(f is not None or a is None for f, a in zip(flat, (p, L, V, Nv, W))):
            return self._evaluate_flat(*flat, n_total).reshape(shape + (3,))
        if n_total <= _BLOCK or shape[0] == 1:
            return self._evaluate_block(p, L, V, Nv, W)
        out = np.empty(shape + (3,), dtype=float)
        rows = max(1, _BLOCK // max(1, n_total // shape[0]))
        lead = len(shape)

        def part(a, s):
            # slice the leading axis when the array spans it, else broadcast as is
            if a is None:
                return None
            if a.ndim - 1 == lead and a.shape[0] == shape[0]:
                return a[s]
            return a

        for r0 in range(0, shape[0], rows):
            s = slice(r0, min(r0 + rows, shape[0]))
            out[s] = self._evaluate_block(part(p, s), part(L, s), part(V, s), part(Nv, s), part(W, s))
        return out

    def _evaluate_flat(self, p, L, V, N, W, n):
        """:meth:`evaluate` over ``n`` pixels; each input is ``(k,)`` or ``(n, k)``."""
        out = np.empty((n, 3), dtype=float)
        with np.errstate(**_IGNORE):
            for i0 in range(0, n, _BLOCK):
                s = slice(i0, min(i0 + _BLOCK, n))
                pb, Lb, Vb, Nb, Wb = (a if a is None or a.ndim == 1 else a[s] for a in (p, L, V, N, W))
                self._fill(pb, geometry(Lb, Vb, Nb, tangential=self.tangential), Wb, out[s])
        return out

    def _fill(self, p, g: Geometry, W, out):
        """``out[..., c] = kd Rd_c + spec W_c`` where lit, 0 where shadowed (``out`` has the
        broadcast shape of ``p``, ``g`` and ``W``; call under ``np.errstate(**_IGNORE)``)."""
        params = tuple(p[..., k] for k in range(self.n_parameters))
        kd, spec = self._term(params, g)
        for c in range(3):
            sw = spec * W[..., c]
            np.add(params[c] if kd is None else kd * params[c], sw, out=out[..., c])
        lit = np.asarray(g.lit)
        if not lit.all():
            np.copyto(out, 0.0, where=~lit[..., None])
        return out

    def _evaluate_block(self, p, L, V, N, W):
        return self.evaluate_geometry(p, geometry(L, V, N, tangential=self.tangential), W)

    def evaluate_geometry(self, p, g: Geometry, W) -> np.ndarray:
        """:meth:`evaluate` on a precomputed :func:`geometry` (fitting reuses it).

        Parameters
        ----------
        p : array_like, shape (..., P)
            Model parameters.
        g : Geometry
            The cosines (their shapes broadcast with ``p`` and ``W``).
        W : array_like, shape (..., 3)
            The light's white, Y = 1.

        Returns
        -------
        ndarray, shape (..., 3)
            Reflectance factor ``pi f_r`` per channel X, Y, Z, Y = 1 scale (0 where shadowed).
        """
        p = np.asarray(p, dtype=float)
        W = np.asarray(W, dtype=float)
        # every field of g broadcasts to the shape of g.lit
        shape = np.broadcast_shapes(p.shape[:-1], np.shape(g.lit), W.shape[:-1])
        with np.errstate(**_IGNORE):
            return self._fill(p, g, W, np.empty(shape + (3,), dtype=float))

    def evaluate_inplane(self, params, theta_i, theta_r, white=D50_WHITE) -> np.ndarray:
        """:meth:`evaluate` for in-plane angles in degrees (GUIDE.md sign convention).

        Parameters
        ----------
        params
            As :meth:`evaluate`.
        theta_i : array_like
            Incidence angles, degrees (broadcast against the leading shape of ``params``).
        theta_r : array_like
            Reflection angles, degrees.
        white
            As :meth:`evaluate`.

        Returns
        -------
        rf : ndarray, shape (..., 3)
            Reflectance factor per channel, Y = 1 scale (0 where shadowed).
        """
        from appear_cli.brdf.geometry import inplane_vectors

        L, V = inplane_vectors(theta_i, theta_r)
        return self.evaluate(params, L, V, None, white)

    def to_dict(self) -> dict:
        """The model as model files describe it.

        Returns
        -------
        dict
            ``name``, ``parameters``, ``bounds``, ``formula``.
        """
        return {"name": self.name, "parameters": list(self.parameters),
                "bounds": [list(b) for b in self.bounds], "formula": self.formula}


_RD = ("Rd_X", "Rd_Y", "Rd_Z")
_RD_BOUNDS = ((0.0, 2.0),) * 3
#: The Beckmann / Ward lobe ``ks, m`` the Ward and Cook-Torrance models share: names, bounds
#: and the start of a fit (after Rd).
_LOBE = ("ks", "m")
_LOBE_BOUNDS = ((0.0, 1.0), (0.001, 1.0))
_LOBE_START = (0.5, 0.5, 0.5, 0.05, 0.15)

MODELS: dict[str, BRDFModel] = {
    "ward": BRDFModel(
        name="ward",
        parameters=_RD + _LOBE,
        bounds=_RD_BOUNDS + _LOBE_BOUNDS,
        start=_LOBE_START,
        formula="rf_c = Rd_c + ks*W_c*exp(-tan(delta)^2/m^2) / (4*m^2*sqrt(cos(ti)*cos(tr)))",
        description="isotropic Ward (seed eq. 2.19, Article VI eq. 1)",
        _term=_ward, example_specular=(0.05, 0.12)),
    "ct5": BRDFModel(
        name="ct5",
        parameters=_RD + _LOBE,
        bounds=_RD_BOUNDS + _LOBE_BOUNDS,
        start=_LOBE_START,
        formula=("rf_c = (1-ks)*Rd_c + ks*W_c*F*D*G/(cos(ti)*cos(tr)); F = 1; "
                 "D = exp(-tan(delta)^2/m^2)/(m^2*cos(delta)^4); "
                 "G = min(1, 2*(n.h)*(n.v)/(v.h), 2*(n.h)*(n.l)/(v.h))"),
        description="Cook-Torrance, 5 parameters (seed eq. 2.20, 2.22; Article V eq. 2-5, F = 1)",
        _term=_ct5, example_specular=(0.04, 0.15)),
    "ct7": BRDFModel(
        name="ct7",
        parameters=_RD + _LOBE + ("F0", "p"),
        bounds=_RD_BOUNDS + _LOBE_BOUNDS + ((0.0, 1.0), (0.5, 10.0)),
        start=(0.5, 0.5, 0.5, 0.05, 0.15, 0.5, 5.0),
        formula=("rf_c = (1-ks)*Rd_c + ks*W_c*F*D*G/(cos(ti)*cos(tr)); "
                 "F = F0 + (1-F0)*(1-(v.h))^p; D, G as ct5"),
        description="Cook-Torrance, 7 parameters: ct5 with Schlick Fresnel (seed eq. 2.21) of free exponent p",
        _term=_ct7, example_specular=(0.40, 0.15, 0.10, 5.0)),
    "ct9": BRDFModel(
        name="ct9",
        parameters=_RD + _LOBE + ("F0", "p", "ks2", "m2"),
        bounds=_RD_BOUNDS + _LOBE_BOUNDS + ((0.0, 1.0), (0.5, 10.0)) + _LOBE_BOUNDS,
        start=(0.5, 0.5, 0.5, 0.05, 0.1, 0.5, 5.0, 0.02, 0.4),
        formula=("rf_c = (1-ks)*(1-ks2)*Rd_c + W_c*F*G*(ks*D(m) + ks2*D(m2))/(cos(ti)*cos(tr)); "
                 "F, G as ct7; D(m) = exp(-tan(delta)^2/m^2)/(m^2*cos(delta)^4)"),
        description="Cook-Torrance, 9 parameters: ct7 plus a second Beckmann lobe (haze) ks2, m2",
        _term=_ct9, example_specular=(0.40, 0.12, 0.10, 5.0, 0.05, 0.35)),
    "blinn-phong": BRDFModel(
        name="blinn-phong",
        parameters=_RD + ("ks", "alpha"),
        bounds=_RD_BOUNDS + ((0.0, 100.0), (1.0, 1.0e5)),
        start=(0.5, 0.5, 0.5, 1.0, 100.0),
        formula="rf_c = Rd_c + pi*ks*W_c*cos(delta)^alpha",
        description="Blinn-Phong (seed eq. 2.18: f_r = kd/pi + ks cos^alpha theta_h), unnormalised",
        _term=_blinn_phong, example_specular=(1.5, 300.0)),
    "lafortune": BRDFModel(
        name="lafortune",
        parameters=_RD + ("ks", "Cxy", "Cz", "n"),
        bounds=_RD_BOUNDS + ((0.0, 1.0), (-1.0, 1.0), (0.0, 1.0), (1.0, 1.0e5)),
        start=(0.5, 0.5, 0.5, 0.05, -1.0, 1.0, 50.0),
        formula=("rf_c = Rd_c + ks*W_c*(n+2)/2*(max(s,0)/max(|Cxy|,|Cz|))^n; "
                 "s = Cxy*(Lx*Vx + Ly*Vy) + Cz*Lz*Vz"),
        description="Lambert + one isotropic Lafortune lobe, normalised (n+2)/(2 pi) as BRDFLab",
        _term=_lafortune, tangential=True, example_specular=(0.05, -1.0, 1.0, 300.0)),
}


def get_model(name: str) -> BRDFModel:
    """The model registered as ``name`` (``ward``, ``ct5``, ``ct7``, ``ct9``, ``blinn-phong``, ``lafortune``).

    Parameters
    ----------
    name : str
        A key of :data:`MODELS` (case ignored; ``phong``, ``blinnphong`` and ``blinn_phong``
        name ``blinn-phong``).

    Returns
    -------
    BRDFModel
        The model.

    Raises
    ------
    AppearError
        An unknown name.
    """
    key = str(name).strip().lower()
    if key in ("blinnphong", "blinn_phong", "phong"):
        key = "blinn-phong"
    if key not in MODELS:
        raise AppearError(f"unknown BRDF model {name!r}; use one of {', '.join(MODELS)}")
    return MODELS[key]


def evaluate(params, L, V, N=None, white=D50_WHITE, method: str = "ward") -> np.ndarray:
    """Reflectance factor of model ``method`` (colour-science style entry point).

    Parameters
    ----------
    params, L, V, N, white
        As :meth:`BRDFModel.evaluate`.
    method : str, optional
        A key of :data:`MODELS`.

    Returns
    -------
    rf : ndarray, shape (..., 3)
        ``get_model(method).evaluate(params, L, V, N, white)``.
    """
    return get_model(method).evaluate(params, L, V, N, white)
