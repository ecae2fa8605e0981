"""Spectral estimation from XYZ: one class per method behind the registry :data:`ESTIMATORS`.

Notation of the seed (2.2.2): ``r`` training reflectances, ``T = A^T r`` their tristimulus
values (eq. 2.3, ``A`` the ASTM E308 weighting matrix of :mod:`appear_cli.colorimetry`),
``M`` the estimation matrix, ``r_hat = M T`` (eq. 2.1, 2.2). Arrays here are row-major:
reflectances ``(N, n)``, XYZ ``(N, 3)`` on the **Y = 100 scale**.

=========  ===========================================================================
pi         pseudo-inverse, ``M = r T^T (T T^T)^-1`` (eq. 2.4)
wiener     Wiener inverse, ``M = mu A (A^T mu A)^-1``, ``mu = r r^T / N`` (eq. 2.5)
pca        Fairman-Brill mean-centred PCA, 3 components (eq. 2.6-2.8)
poly2/3    polynomial pseudo-inverse with the terms of Table 2.1 (eq. 2.4 on expanded T)
wpi        Babaei weighted pseudo-inverse, eq. 2.4 with ``T W``, ``r W`` (eq. 2.9)
wpca       Agahian weighted PCA, eq. 2.6-2.8 on ``r W`` (eq. 2.9)
waypoint   Derhak-style decomposition, non-selective + characteristic reflectances
burns      Burns' smoothest reflectance in log space (LLSS) / tanh space (LHTSS)
=========  ===========================================================================

Every method is fitted with :func:`fit_estimator` and rebuilt from its model file with
:func:`load_estimator`; ``export()`` gives what a profile needs (docs/INTERFACES.md).
"""

from __future__ import annotations

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, Grid
from appear_cli.errors import AppearError
from appear_cli.spectral.base import (MODEL_FORMAT, MODEL_VERSION, Estimator, model_array, float_list, pca_affine,
                                      pca_basis, pseudo_inverse_matrix, solve_checked)
from appear_cli.spectral.burns import Burns
from appear_cli.spectral.waypoint import Waypoint
from appear_cli.spectral.weighted import WeightedPCA, WeightedPseudoInverse


#: Polynomial terms in the order of the seed's Table 2.1 (letters multiply: "XYY" = X Y^2).
TERMS = {
    2: ["1", "X", "Y", "Z", "XY", "XZ", "YZ", "XX", "YY", "ZZ"],
    3: ["1", "X", "Y", "Z", "XY", "XZ", "YZ", "XX", "YY", "ZZ",
        "XYY", "XZZ", "XXY", "XXZ", "YYZ", "YZZ", "XYZ", "XXX", "YYY", "ZZZ"],
}



def polynomial_terms(xyz, order: int) -> np.ndarray:
    """Expand XYZ into the polynomial terms of the seed's Table 2.1, in :data:`TERMS` order.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        Tristimulus values (any scale: the terms are of that scale).
    order : int
        2 (10 terms) or 3 (20 terms).

    Returns
    -------
    ndarray, shape (..., 10) or (..., 20)
        ``1, X, Y, Z, XY, ...``.

    Raises
    ------
    AppearError
        An order other than 2 or 3.
    """
    if order not in TERMS:
        raise AppearError(f"polynomial order {order} is not 2 or 3")
    t = np.asarray(xyz, dtype=float)
    terms = TERMS[order]
    P = np.empty(t.shape[:-1] + (len(terms),))
    P[..., 0] = 1.0
    P[..., 1:4] = t
    index = {name: i for i, name in enumerate(terms)}
    col = {"X": 1, "Y": 2, "Z": 3}
    for i, name in enumerate(terms[4:], start=4):
        # each term is a lower-degree term times one letter (Table 2.1 order lists them after it)
        low = "".join(sorted(name[:-1], key="XYZ".index))
        np.multiply(P[..., index[low]], P[..., col[name[-1]]], out=P[..., i])
    return P


def _term_degree(term: str) -> int:
    return 0 if term == "1" else len(term)


# ----------------------------------------------------------------------------- linear methods


class AffineEstimator(Estimator):
    """``R = xyz @ B^T + b``: the form of pi, wiener and pca, exported as ``affine``.

    Parameters as :class:`~appear_cli.spectral.base.Estimator`.
    """

    kind = "affine"
    chunk = 65536

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.B = np.zeros((self.grid.n, 3))
        self.b = np.zeros(self.grid.n)

    def _predict(self, xyz):
        return xyz @ self.B.T + self.b

    def _data(self):
        return {"matrix": float_list(self.B), "offset": float_list(self.b)}

    def _load(self, data):
        self.B = model_array(data, "matrix", (self.grid.n, 3))
        self.b = model_array(data, "offset", (self.grid.n,))

    def export(self):
        """The affine form for a profile.

        Returns
        -------
        dict
            ``kind="affine"``, ``matrix`` ``B`` (n, 3), ``offset`` ``b`` (n,), ``xyz_scale=100``.
        """
        return {"kind": "affine", "matrix": float_list(self.B), "offset": float_list(self.b), "xyz_scale": 100}


class PseudoInverse(AffineEstimator):
    """Pseudo-inverse (eq. 2.4): ``M = r T^T (T T^T)^-1``, solved as least squares."""

    name = "pi"

    def _fit(self, R, T):
        self.B = pseudo_inverse_matrix(T, R)
        self.b = np.zeros(self.grid.n)


class Wiener(AffineEstimator):
    """Wiener inverse (eq. 2.5): ``M = mu A (A^T mu A)^-1`` with ``mu = r r^T / N``."""

    name = "wiener"

    def _fit(self, R, T):
        mu = R.T @ R / R.shape[0]
        muA = mu @ self.A
        self.B = solve_checked((self.A.T @ muA).T, muA.T).T
        self.b = np.zeros(self.grid.n)


class PCA(AffineEstimator):
    """Fairman-Brill PCA (seed eq. 2.6-2.8): ``r_hat = V0 + V (A^T V)^-1 (T - A^T V0)``.

    ``V0`` is the mean training reflectance, ``V`` the first three eigenvectors of the
    covariance of ``r - V0``. Folded into affine form: ``B = V (A^T V)^-1``,
    ``b = V0 - B A^T V0``.
    """

    name = "pca"

    def _fit(self, R, T):
        V0, V = pca_basis(R, 3)
        self.V0, self.V = V0, V
        self.B, self.b = pca_affine(V0, V, self.A)


class Polynomial(Estimator):
    """Polynomial pseudo-inverse: seed eq. 2.4 on the Table 2.1 expansion of T (order 2 or 3).

    Fitted on the Y = 1 scale for conditioning; the exported matrix acts on the terms of
    XYZ on the Y = 100 scale (each column divided by 100^degree).
    """

    kind = "polynomial"
    order = 2
    chunk = 65536

    def _fit(self, R, T):
        if R.shape[0] < len(TERMS[self.order]):
            raise AppearError(f"method {self.name}: {len(TERMS[self.order])} polynomial terms need at least as many "
                              f"training spectra, got {R.shape[0]}")
        P = polynomial_terms(T / 100.0, self.order)
        M1 = pseudo_inverse_matrix(P, R)  # (n, terms) on Y = 1 terms
        scale = np.array([100.0 ** _term_degree(t) for t in TERMS[self.order]])
        self.M = M1 / scale

    def _predict(self, xyz):
        return polynomial_terms(xyz, self.order) @ self.M.T

    def _data(self):
        return {"order": self.order, "terms": list(TERMS[self.order]), "matrix": float_list(self.M)}

    def _load(self, data):
        self.M = model_array(data, "matrix", (self.grid.n, len(TERMS[self.order])))

    def export(self):
        """The polynomial form for a profile.

        Returns
        -------
        dict
            ``kind="polynomial"``, ``order``, ``terms`` (Table 2.1 order), ``matrix`` (n, terms)
            acting on terms of XYZ with ``xyz_scale=100``.
        """
        return {"kind": "polynomial", "order": self.order, "terms": list(TERMS[self.order]),
                "matrix": float_list(self.M), "xyz_scale": 100}


class Poly2(Polynomial):
    """Polynomial pseudo-inverse with the 10 second-order terms of Table 2.1."""
    name = "poly2"
    order = 2


class Poly3(Polynomial):
    """Polynomial pseudo-inverse with the 20 third-order terms of Table 2.1."""
    name = "poly3"
    order = 3


# ----------------------------------------------------------------------------- registry


#: Method name -> estimator class, in the order of the seed (GUIDE.md).
ESTIMATORS = {
    "pi": PseudoInverse, "wiener": Wiener, "pca": PCA, "wpca": WeightedPCA,
    "wpi": WeightedPseudoInverse, "poly2": Poly2, "poly3": Poly3,
    "waypoint": Waypoint, "burns": Burns,
}

#: The method names in the seed's order: the registry's own order, not a copy.
METHOD_ORDER = tuple(ESTIMATORS)


def get_estimator_class(method: str):
    """The estimator class of a method name in :data:`ESTIMATORS`.

    Parameters
    ----------
    method : str
        ``"pi"``, ``"wiener"``, ``"pca"``, ``"wpca"``, ``"wpi"``, ``"poly2"``, ``"poly3"``,
        ``"waypoint"`` or ``"burns"``.

    Returns
    -------
    type
        A subclass of :class:`~appear_cli.spectral.base.Estimator`.

    Raises
    ------
    AppearError
        An unknown method.
    """
    if method not in ESTIMATORS:
        raise AppearError(f"unknown spectral estimation method {method!r}; use one of {', '.join(METHOD_ORDER)}")
    return ESTIMATORS[method]


def fit_estimator(method: str, reflectances, grid: Grid | None = None, illuminant="D50", observer="2",
                  source: str = "", **options) -> Estimator:
    """Fit ``method`` on training reflectances.

    Parameters
    ----------
    method : str
        A key of :data:`ESTIMATORS`.
    reflectances : SpectralSet or array_like, shape (N, n)
        The training set; a ``SpectralSet`` also gives the grid and source.
    grid : Grid, optional
        The grid of an array (default 380:730:10 nm).
    illuminant : str or Illuminant, optional
        Source illuminant of the XYZ the estimator takes (D50 by default).
    observer : str, optional
        Source observer, ``"2"`` or ``"10"``.
    source : str, optional
        Where the training set came from (recorded in the model).
    **options
        Method-specific: ``e`` for the weighted methods (eq. 2.9), ``variant`` for burns,
        ``planes`` for waypoint.

    Returns
    -------
    Estimator
        The fitted estimator.

    Raises
    ------
    AppearError
        An unknown method or option, or a degenerate training set.
    """
    cls = get_estimator_class(method)
    R = reflectances
    if hasattr(reflectances, "reflectance"):
        R = reflectances.reflectance
        grid = grid or reflectances.grid
        source = source or getattr(reflectances, "source", "")
    grid = grid or DEFAULT_GRID
    est = cls(grid, illuminant, observer, options)
    return est.fit(R, source=source)


def load_estimator(model: dict) -> Estimator:
    """Rebuild an estimator from its model file dict (:meth:`Estimator.to_model`).

    Parameters
    ----------
    model : dict
        The parsed model file.

    Returns
    -------
    Estimator
        The estimator, ready to predict.

    Raises
    ------
    AppearError
        Not an appear spectral model, another version, or malformed data.
    """
    if not isinstance(model, dict) or model.get("format") != MODEL_FORMAT:
        raise AppearError(f"not an appear spectral model (format must be {MODEL_FORMAT!r})")
    if model.get("version") != MODEL_VERSION:
        raise AppearError(f"unsupported spectral model version {model.get('version')!r}")
    cls = get_estimator_class(str(model.get("method")))
    grid = Grid.parse(model.get("grid", ""))
    ill = model.get("illuminant", "D50")
    if "illuminant_spd_360_780_1nm" in model:
        from appear_cli.colorimetry import Illuminant

        vals = np.asarray(model["illuminant_spd_360_780_1nm"], dtype=float)
        if vals.shape != (421,):
            raise AppearError("model file: illuminant_spd_360_780_1nm must have 421 values")
        ill = Illuminant(name=str(ill), values=vals)
    est = cls(grid, ill, model.get("observer", "2"), model.get("options") or {})
    tr = model.get("training") or {}
    est.training = {"digest": str(tr.get("digest", "")), "n": int(tr.get("n", 0)), "source": str(tr.get("source", ""))}
    est._load(model.get("data") or {})
    return est
