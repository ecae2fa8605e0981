"""Synthetic gonio data of a glossy CMY print with known BRDF parameters.

What is generated (documented in ``docs/brdf.md``):

* **Geometry**: the seed's grid (section 2.4.2, Articles IV and V): incidence 0 to 60 degrees by 15,
  reflection -30 to 65 by 5 (GUIDE.md convention; the seed's tables write the reflection angle with
  the opposite sign), without the *shadowed* geometries where the detector is within 10 degrees
  of the light (``|theta_r + theta_i| < 10``; this removes 0:-5, 0:0, 0:5, 15:-20, 15:-15, 15:-10,
  30:-30, 30:-25), which leaves 92 geometries.
* **Inks**: smooth, made-up absorption spectra for cyan, magenta and yellow (Gaussian or logistic
  bands), a slightly warm white substrate; the diffuse reflectance of a Neugebauer primary is the
  substrate times the double-pass transmittance of its inks, ``R = R_sub * prod T_ink^2``.
* **Mixtures** (area coverages ``c, m, y`` in [0, 1]): spectral Neugebauer with the seed's weights
  (Article V: ``w = [(1-c)(1-m)(1-y), c(1-m)(1-y), (1-c)m(1-y), (1-c)(1-m)y, cm(1-y), c(1-m)y,
  (1-c)my, cmy]`` for W, C, M, Y, B=CM, G=CY, R=MY, K=CMY); the specular parameters are mixed
  with the same weights.
* **Gonio values**: the chosen model evaluated band by band with ``Rd = R(lambda)`` and a
  spectrally flat specular term (``W = 1``), so that the XYZ of the table equals the same model
  evaluated with ``Rd = XYZ(R)/100`` and ``W`` = the illuminant's white (the models are linear in
  ``Rd`` and ``W``). The true parameters are those XYZ-scale parameters.
* **Noise model**: each spectral value becomes ``r (1 + s_rel e1) + s_abs e2`` with ``e1, e2``
  independent standard normal draws from ``numpy.random.default_rng(seed)``, clipped at 0;
  noiseless by default. The seed is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from appear_cli import colorimetry
from appear_cli.brdf.models import get_model
from appear_cli.errors import AppearError

SEED_INCIDENCE = (0.0, 15.0, 30.0, 45.0, 60.0)
SEED_REFLECTION = tuple(float(a) for a in range(-30, 70, 5))
SHADOW_DEG = 10.0

#: Neugebauer primaries: name -> (c, m, y) coverage; order of the seed's weights (Article V).
PRIMARIES = {"W": (0, 0, 0), "C": (1, 0, 0), "M": (0, 1, 0), "Y": (0, 0, 1),
             "B": (1, 1, 0), "G": (1, 0, 1), "R": (0, 1, 1), "K": (1, 1, 1)}

#: Default test mixtures (c, m, y), like the nine test samples of Article V.
TEST_MIXTURES = {
    "T1": (0.5, 0.0, 0.0), "T2": (0.0, 0.5, 0.0), "T3": (0.0, 0.0, 0.5),
    "T4": (0.5, 0.5, 0.0), "T5": (0.4, 0.0, 0.6), "T6": (0.0, 0.3, 0.7),
    "T7": (0.4, 0.4, 0.4), "T8": (0.7, 0.2, 0.1), "T9": (0.2, 0.8, 0.3),
}

#: Per primary: (gloss factor on ks/ks2, roughness factor on m/m2 and 1/exponent).
_INK_GLOSS = {"W": (1.00, 1.00), "C": (0.90, 1.05), "M": (0.92, 1.08), "Y": (0.95, 1.03),
              "B": (0.85, 1.12), "G": (0.87, 1.10), "R": (0.88, 1.11), "K": (0.80, 1.18)}


def seed_geometries(shadow_deg: float = SHADOW_DEG):
    """``(theta_i, theta_r)`` of the seed grid (GUIDE.md convention) without shadowed geometries.

    Parameters
    ----------
    shadow_deg : float, optional
        Geometries with ``|theta_r + theta_i| < shadow_deg`` (detector near the light) are left out.

    Returns
    -------
    theta_i, theta_r : ndarray, shape (G,)
        The angles, degrees (92 geometries by default).
    """
    ti, tr = np.meshgrid(SEED_INCIDENCE, SEED_REFLECTION, indexing="ij")
    ti, tr = ti.ravel(), tr.ravel()
    keep = np.abs(tr + ti) >= shadow_deg
    return ti[keep], tr[keep]


def neugebauer_weights(cmy) -> np.ndarray:
    """The seed's Neugebauer weights (Article V) for coverages.

    Parameters
    ----------
    cmy : array_like, shape (..., 3)
        Area coverages ``c, m, y`` in [0, 1].

    Returns
    -------
    ndarray, shape (..., 8)
        Weights of W, C, M, Y, B=CM, G=CY, R=MY, K=CMY (they sum to 1).
    """
    c, m, y = np.moveaxis(np.asarray(cmy, dtype=float), -1, 0)
    return np.stack([(1 - c) * (1 - m) * (1 - y), c * (1 - m) * (1 - y), (1 - c) * m * (1 - y),
                     (1 - c) * (1 - m) * y, c * m * (1 - y), c * (1 - m) * y, (1 - c) * m * y,
                     c * m * y], axis=-1)


def ink_spectra(grid=colorimetry.DEFAULT_GRID):
    """Substrate reflectance and C, M, Y transmittances on ``grid`` (made-up, smooth).

    Parameters
    ----------
    grid : Grid, optional
        The wavelength grid (380:730:10 nm by default).

    Returns
    -------
    substrate, t_cyan, t_magenta, t_yellow : ndarray, shape (grid.n,)
        The substrate's reflectance and the inks' single-pass transmittances.
    """
    wl = grid.wavelengths
    substrate = 0.84 + 0.05 * np.clip((wl - 380.0) / 120.0, 0, 1)
    a_c = 2.0 * np.exp(-((wl - 630.0) / 70.0) ** 2) + 0.06
    a_m = 1.8 * np.exp(-((wl - 540.0) / 45.0) ** 2) + 0.05
    a_y = 2.2 / (1.0 + np.exp((wl - 495.0) / 12.0)) + 0.03
    return substrate, np.exp(-a_c), np.exp(-a_m), np.exp(-a_y)


def primary_reflectances(grid=colorimetry.DEFAULT_GRID) -> np.ndarray:
    """Diffuse reflectance of the Neugebauer primaries in :data:`PRIMARIES` order.

    Parameters
    ----------
    grid
        As :func:`ink_spectra`.

    Returns
    -------
    reflectances : ndarray, shape (8, grid.n)
        ``R = R_sub * prod T_ink^2``.
    """
    sub, tc, tm, ty = ink_spectra(grid)
    out = []
    for c, m, y in PRIMARIES.values():
        t = (tc if c else 1.0) * (tm if m else 1.0) * (ty if y else 1.0)
        out.append(sub * t * t)
    return np.array(out)


def primary_specular(model: str) -> np.ndarray:
    """Specular parameters of the primaries for ``model``.

    Parameters
    ----------
    model : str
        A BRDF model name.

    Returns
    -------
    ndarray, shape (8, P - 3)
        The model's ``example_specular`` scaled per ink (gloss on ``ks``, roughness on ``m`` and
        the exponents).
    """
    mdl = get_model(model)
    base = np.array(mdl.example_specular, dtype=float)  # the substrate's, on the model
    names = mdl.parameters[3:]
    out = []
    for p in PRIMARIES:
        g, r = _INK_GLOSS[p]
        v = base.copy()
        for k, nm in enumerate(names):
            if nm in ("ks", "ks2"):
                v[k] *= g
            elif nm in ("m", "m2"):
                v[k] *= r
            elif nm in ("alpha", "n"):
                v[k] /= r * r
        out.append(v)
    return np.array(out)


@dataclass
class SyntheticSet:
    """Synthetic gonio data: rows of (sample, theta_i, theta_r) with spectra and XYZ.

    Parameters
    ----------
    model : str
        The BRDF model that generated them.
    names : list of str
        Sample names.
    coverage : ndarray, shape (S, 3)
        ``c, m, y`` in [0, 1] per sample.
    params : ndarray, shape (S, P)
        True parameters, XYZ scale (Rd on Y = 1).
    sample_index : ndarray of int, shape (n,)
        The sample of each row.
    theta_i : ndarray, shape (n,)
        Incidence of each row, degrees.
    theta_r : ndarray, shape (n,)
        Reflection of each row, degrees.
    spectra : ndarray, shape (n, bands)
        Reflectance factors (noisy if noise was asked).
    xyz : ndarray, shape (n, 3)
        XYZ from the spectra, Y = 100.
    grid : Grid
        The wavelength grid.
    illuminant : str
        The illuminant of ``xyz``.
    observer : str
        The observer of ``xyz``.
    noise : dict
        The noise model, its sigmas and seed.
    """

    model: str
    names: list
    coverage: np.ndarray        # (S, 3) c, m, y in [0, 1]
    params: np.ndarray          # (S, P) true parameters, XYZ scale (Rd on Y = 1)
    sample_index: np.ndarray    # (n,)
    theta_i: np.ndarray
    theta_r: np.ndarray
    spectra: np.ndarray         # (n, bands) reflectance factors (noisy if noise was asked)
    xyz: np.ndarray             # (n, 3) Y = 100, from the spectra
    grid: object
    illuminant: str
    observer: str
    noise: dict

    def truth(self) -> dict:
        """The true parameters as JSON-able data.

        Returns
        -------
        dict
            ``format="appear-synthetic-truth"``, model, parameter names, conditions, noise and per
            sample its values and coverage.
        """
        mdl = get_model(self.model)
        return {"format": "appear-synthetic-truth", "version": 1, "model": self.model,
                "parameters": list(mdl.parameters), "illuminant": self.illuminant,
                "observer": self.observer, "noise": self.noise,
                "samples": {n: {"values": [float(v) for v in self.params[k]],
                                "coverage": [float(c) for c in self.coverage[k]]}
                            for k, n in enumerate(self.names)}}


def generate(model: str = "ct5", mixtures: dict | None = None, include_primaries: bool = True,
             noise_rel: float = 0.0, noise_abs: float = 0.0, seed: int = 0,
             grid=colorimetry.DEFAULT_GRID, illuminant="D65", observer="10",
             geometries=None) -> SyntheticSet:
    """Synthetic gonio measurements of the primaries and ``mixtures``.

    Deterministic for given arguments; see the module docstring for the model of the data.

    Parameters
    ----------
    model : str, optional
        The BRDF model (``ct5`` by default).
    mixtures : dict, optional
        Name -> ``(c, m, y)`` coverages in [0, 1] (e.g. :data:`TEST_MIXTURES`).
    include_primaries : bool, optional
        Also the 8 Neugebauer primaries.
    noise_rel : float, optional
        Relative noise sigma ``s_rel`` (>= 0).
    noise_abs : float, optional
        Absolute noise sigma ``s_abs`` (>= 0).
    seed : int, optional
        Seed of ``numpy.random.default_rng``.
    grid : Grid, optional
        The wavelength grid (380:730:10 nm by default).
    illuminant : str, optional
        Illuminant of the XYZ (D65 by default, as gonio data).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    geometries : tuple of array_like, optional
        ``(theta_i, theta_r)`` in degrees (default :func:`seed_geometries`).

    Returns
    -------
    SyntheticSet
        The data and its true parameters.

    Raises
    ------
    AppearError
        A negative or non-finite noise sigma.
    ValueError
        Nothing to generate.
    """
    mdl = get_model(model)
    names, cov = [], []
    if include_primaries:
        names += list(PRIMARIES)
        cov += [PRIMARIES[p] for p in PRIMARIES]
    for n, c in (mixtures or {}).items():
        names.append(str(n))
        cov.append(tuple(float(x) for x in c))
    cov = np.array(cov, dtype=float)
    if cov.size == 0:
        raise ValueError("nothing to generate")
    for option, sigma in (("--noise-rel", noise_rel), ("--noise-abs", noise_abs)):
        if not (np.isfinite(sigma) and sigma >= 0):
            raise AppearError(f"{option}: the noise sigma must be a finite number >= 0, got {sigma}")
    w = neugebauer_weights(cov)                       # (S, 8)
    R = w @ primary_reflectances(grid)                # (S, bands) spectral Neugebauer
    spec = w @ primary_specular(mdl.name)             # (S, P-3)
    ti, tr = seed_geometries() if geometries is None else (np.asarray(geometries[0], float),
                                                           np.asarray(geometries[1], float))
    S, G, nb = len(names), len(ti), grid.n
    # spectral gonio values: bands as channels, three at a time, with a flat specular (W = 1)
    nb3 = -(-nb // 3) * 3
    Rpad = np.concatenate([R, np.repeat(R[:, -1:], nb3 - nb, axis=1)], axis=1)
    rows = np.empty((S, G, nb3))
    for k in range(0, nb3, 3):
        p = np.concatenate([Rpad[:, k:k + 3], spec], axis=1)[:, None, :]   # (S, 1, P)
        rows[:, :, k:k + 3] = mdl.evaluate_inplane(p, ti[None, :], tr[None, :], (1.0, 1.0, 1.0))
    spectra = rows[:, :, :nb].reshape(S * G, nb)
    if noise_rel or noise_abs:
        rng = np.random.default_rng(seed)
        e1 = rng.standard_normal(spectra.shape)
        e2 = rng.standard_normal(spectra.shape)
        spectra = np.clip(spectra * (1 + noise_rel * e1) + noise_abs * e2, 0.0, None)
    Wm = colorimetry.weighting_matrix(grid, illuminant, observer)
    xyz = spectra @ Wm
    rd_xyz = (R @ Wm) / 100.0
    params = np.concatenate([rd_xyz, spec], axis=1)
    return SyntheticSet(
        model=mdl.name, names=names, coverage=cov, params=params,
        sample_index=np.repeat(np.arange(S), G), theta_i=np.tile(ti, S), theta_r=np.tile(tr, S),
        spectra=spectra, xyz=xyz, grid=grid, illuminant=str(illuminant),
        observer=colorimetry.observer_name(observer),
        noise={"model": "r*(1+s_rel*e1)+s_abs*e2, e ~ N(0,1), clipped at 0",
               "s_rel": float(noise_rel), "s_abs": float(noise_abs), "seed": int(seed)})


def to_csv(ss: SyntheticSet, xyz_only: bool = False, convention: str = "guide") -> str:
    """The CSV text of a synthetic set (spectral columns ``nm380 ...`` or ``X, Y, Z``).

    Parameters
    ----------
    ss : SyntheticSet
        The data.
    xyz_only : bool, optional
        Write XYZ (Y = 100) instead of the spectra.
    convention : str, optional
        Angle sign convention of the file, ``"guide"`` or ``"seed"``.

    Returns
    -------
    str
        The gonio CSV (:func:`appear_cli.io.gonio.format_gonio_csv`).
    """
    from appear_cli.io.gonio import format_gonio_csv

    if xyz_only:
        cols, vals = ["X", "Y", "Z"], ss.xyz
    else:
        cols = [f"nm{int(w) if float(w).is_integer() else w}" for w in ss.grid.wavelengths]
        vals = ss.spectra
    cov = ss.coverage[ss.sample_index] * 100.0
    device = {"CMY_C": cov[:, 0], "CMY_M": cov[:, 1], "CMY_Y": cov[:, 2]}
    comments = [f"synthetic gonio data (appear synth-gonio), model {ss.model}, "
                f"noise s_rel={ss.noise['s_rel']:g} s_abs={ss.noise['s_abs']:g} seed={ss.noise['seed']}",
                "quantity = reflectance-factor"]
    if xyz_only:
        comments.append(f"XYZ under {ss.illuminant}, observer {ss.observer}, Y = 100 scale")
    samples = [ss.names[i] for i in ss.sample_index]
    return format_gonio_csv(samples, ss.theta_i, ss.theta_r, vals, cols, device, convention, comments)
