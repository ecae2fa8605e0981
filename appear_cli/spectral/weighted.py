"""Colorimetrically weighted estimators: ``wpi`` (Babaei) and ``wpca`` (Agahian), seed eq. 2.9.

For each test XYZ the training samples are weighted by ``w_j = 1 / (dE*ab_j + e)``
(eq. 2.9, ``e = 0.01``), ``dE*ab_j`` the CIELAB difference between the test value and
training value ``j`` under the estimation illuminant. Both methods are batched over test
samples: a block of ``B`` test values is solved with a handful of matrix products and one
batched 3 x 3 solve (wpi) or one batched ``n x n`` eigen-decomposition (wpca).

wpi:  eq. 2.4 with ``T' = T W`` and ``r' = r W``:
      ``M = r W^2 T^T (T W^2 T^T)^-1``, so ``r_hat = sum_j c_j r_j`` with
      ``c_j = w_j^2 T_j . u``, ``u = (T W^2 T^T)^-1 t``. Scale-free in ``w``.
wpca: eq. 2.6-2.8 on the weighted reflectances ``r' = r W`` (seed 2.2.2: "computing the
      principal components V and the mean reflectance V_0 from r'"): ``V0' = mean(w_j r_j)``,
      ``V'`` the first three eigenvectors of the covariance of ``w_j r_j``, then eq. 2.8 with
      ``V0'`` and ``V'``. This is the default (option ``weights=seed``). The scale of ``W``
      enters the estimate through ``V0'``; option ``weights=mean1`` rescales each test
      sample's weights to mean 1 first (equal weights then give exactly ``pca``), the form
      this module used before issue #16. ``weights=seed`` with all weights 1 also gives ``pca``.
"""

from __future__ import annotations

import numpy as np

from appear_cli.colorimetry import xyz_to_lab
from appear_cli.errors import AppearError
from appear_cli.spectral.base import Estimator, model_array, float_list, single_thread_blas

DEFAULT_E = 0.01
#: wpca's weight forms (option ``weights``): the seed's ``r' = r W`` first (the default).
WPCA_WEIGHTS = ("seed", "mean1")


def colorimetric_weights(lab_test, lab_train, e: float = DEFAULT_E, squared: bool = False) -> np.ndarray:
    """Seed eq. 2.9 weights ``1 / (dE*ab + e)`` between each test and training CIELAB value.

    Parameters
    ----------
    lab_test : array_like, shape (B, 3)
        CIELAB of the test values.
    lab_train : array_like, shape (N, 3)
        CIELAB of the training values.
    e : float, optional
        The constant of eq. 2.9 (0.01).
    squared : bool, optional
        Return the squared weights (what wpi and wpca use).

    Returns
    -------
    ndarray, shape (B, N)
        The weights ``w`` (or ``w^2``).

    Notes
    -----
    The squared distances come from one matrix product of augmented vectors
    ``[L, a, b, 1, |lab|^2] . [-2 L', -2 a', -2 b', |lab'|^2, 1]``; the rest is done in place.
    """
    lt = np.asarray(lab_test, float)
    lr = np.asarray(lab_train, float)
    ta = np.concatenate([lt, np.ones((lt.shape[0], 1)), (lt * lt).sum(1, keepdims=True)], axis=1)
    ra = np.concatenate([-2.0 * lr, (lr * lr).sum(1, keepdims=True), np.ones((lr.shape[0], 1))], axis=1)
    d = ta @ ra.T
    np.maximum(d, 0.0, out=d)
    np.sqrt(d, out=d)
    d += e
    np.reciprocal(d, out=d)
    if squared:
        np.square(d, out=d)
    return d


def wpi_stack(T, R) -> np.ndarray:
    """The outer products ``T_j T_j^T`` and ``T_jk r_j`` that wpi weights, one row a sample.

    Parameters
    ----------
    T : ndarray, shape (N, 3)
        Training XYZ.
    R : ndarray, shape (N, n)
        Training reflectances.

    Returns
    -------
    ndarray, shape (N, 9 + 3 n)
        The products, flattened.
    """
    N = T.shape[0]
    TT = (T[:, :, None] * T[:, None, :]).reshape(N, 9)
    TR = (T[:, :, None] * R[:, None, :]).reshape(N, 3 * R.shape[1])
    return np.concatenate([TT, TR], axis=1)


def wpi_solve(xyz, T, R, w=None, w2=None, stack=None) -> np.ndarray:
    """Weighted pseudo-inverse estimates (seed eq. 2.4 with eq. 2.9 weights on T and r).

    Parameters
    ----------
    xyz : ndarray, shape (B, 3)
        Test XYZ.
    T : ndarray, shape (N, 3)
        Training XYZ, same scale.
    R : ndarray, shape (N, n)
        Training reflectances.
    w : array_like, shape (B, N), optional
        Weights per test sample (give this or ``w2``).
    w2 : ndarray, shape (B, N), optional
        Their squares.
    stack : ndarray, shape (N, 9 + 3 n), optional
        :func:`wpi_stack` of ``T, R`` (computed when not given).

    Returns
    -------
    ndarray, shape (B, n)
        Estimated reflectances.

    Notes
    -----
    One product ``w2 @ stack`` gives both ``G = T W^2 T^T`` (3 x 3) and ``H_k = r W^2 T_k`` per
    test sample; then ``u = G^-1 t`` and ``r_hat = sum_k u_k H_k``. Equal weights give ``pi``.
    """
    if w2 is None:
        w2 = np.asarray(w, float) ** 2
    if stack is None:
        stack = wpi_stack(T, R)
    n = R.shape[1]
    GH = w2 @ stack
    G = GH[:, :9].reshape(-1, 3, 3)
    H = GH[:, 9:].reshape(-1, 3, n)
    with single_thread_blas():
        u = np.linalg.solve(G, xyz[:, :, None])[:, :, 0]
    return np.einsum("bk,bkn->bn", u, H)


def lower_products(R) -> np.ndarray:
    """The products ``r_i r_j`` (i >= j) of each spectrum, in ``tril`` order.

    Parameters
    ----------
    R : ndarray, shape (N, n)
        Reflectances.

    Returns
    -------
    ndarray, shape (N, n (n + 1) / 2)
        The products.
    """
    i, j = np.tril_indices(R.shape[1])
    return R[:, i] * R[:, j]


def wpca_solve(xyz, A, R, w, k: int = 3, RR=None, weights: str = "seed") -> np.ndarray:
    """Weighted PCA estimates (seed eq. 2.6-2.8 on eq. 2.9-weighted reflectances).

    Parameters
    ----------
    xyz : ndarray, shape (B, 3)
        Test XYZ.
    A : ndarray, shape (n, 3)
        Weighting matrix.
    R : ndarray, shape (N, n)
        Training reflectances.
    w : array_like, shape (B, N)
        Weights per test sample.
    k : int, optional
        Principal components.
    RR : ndarray, shape (N, n (n + 1) / 2), optional
        :func:`lower_products` of ``R``: only the lower triangle of each weighted covariance is
        formed (``eigh`` reads no more), which halves the main product.
    weights : str, optional
        ``"seed"``: ``r' = r W`` with ``W = diag(w)`` as given; ``"mean1"``: each row of ``w``
        rescaled to mean 1 first.

    Returns
    -------
    ndarray, shape (B, n)
        Estimated reflectances. Weights all 1 (any equal weights with ``mean1``) give ``pca``.

    Raises
    ------
    AppearError
        An unknown ``weights`` form.
    """
    N, n = R.shape
    w = np.asarray(w, float)
    if weights == "mean1":
        w = w / w.mean(axis=1, keepdims=True)
    elif weights != "seed":
        raise AppearError(f"method wpca: option weights must be one of {', '.join(WPCA_WEIGHTS)}, got {weights!r}")
    if RR is None:
        RR = lower_products(R)
    V0 = (w @ R) / N
    ii, jj = np.tril_indices(n)
    S = np.zeros((w.shape[0], n, n))
    S[:, ii, jj] = ((w * w) @ RR) / N - V0[:, ii] * V0[:, jj]
    with single_thread_blas():
        _, vecs = np.linalg.eigh(S, UPLO="L")
        V = vecs[:, :, ::-1][:, :, :k]  # (B, n, k); the sign does not change the estimate
        AV = np.einsum("nc,bnk->bck", A, V)
        rhs = xyz - V0 @ A
        C = np.linalg.solve(AV, rhs[:, :, None])[:, :, 0]
    return V0 + np.einsum("bnk,bk->bn", V, C)


class _Weighted(Estimator):
    """Shared parts: the training set is kept (it is needed at run time), Lab precomputed."""
    option_names = ("e",)

    def _fit(self, R, T):
        self.R = R
        self._prepare()

    def _prepare(self):
        self.T = self.R @ self.A
        self.lab = xyz_to_lab(self.T, self.white)
        self.e = self.number_option("e", DEFAULT_E)
        if not self.e > 0:
            raise AppearError(f"method {self.name}: e must be positive (eq. 2.9), got {self.e}")

    def weights(self, xyz) -> np.ndarray:
        return colorimetric_weights(xyz_to_lab(xyz, self.white), self.lab, self.e)

    def _data(self):
        return {"training_reflectance": float_list(self.R)}

    def _load(self, data):
        n = len(data.get("training_reflectance") or [])
        self.R = model_array(data, "training_reflectance", (n, self.grid.n))
        self._prepare()


class WeightedPseudoInverse(_Weighted):
    """Babaei's weighted pseudo-inverse (seed eq. 2.4 with eq. 2.9 weights on T and r).

    Options: ``e``. Parameters as :class:`~appear_cli.spectral.base.Estimator`.
    """

    name = "wpi"
    block = 1024  # keeps the (B, N) weight array in cache-friendly sizes

    def _prepare(self):
        super()._prepare()
        self.stack = wpi_stack(self.T, self.R)

    def _predict(self, xyz):
        out = np.empty((xyz.shape[0], self.grid.n))
        for i in range(0, xyz.shape[0], self.block):
            x = xyz[i:i + self.block]
            w2 = colorimetric_weights(xyz_to_lab(x, self.white), self.lab, self.e, squared=True)
            out[i:i + self.block] = wpi_solve(x, self.T, self.R, w2=w2, stack=self.stack)
        return out


class WeightedPCA(_Weighted):
    """Agahian's weighted PCA (seed eq. 2.6-2.8 on eq. 2.9-weighted reflectances).

    Options: ``e``, ``weights`` (``seed`` | ``mean1``). Parameters as
    :class:`~appear_cli.spectral.base.Estimator`.
    """

    name = "wpca"
    block = 256  # the (B, n, n) covariances bound the block size
    option_names = ("e", "weights")

    def _prepare(self):
        super()._prepare()
        self.form = str(self.options.get("weights", WPCA_WEIGHTS[0])).strip().lower()
        if self.form not in WPCA_WEIGHTS:
            raise AppearError(f"method wpca: option weights must be one of {', '.join(WPCA_WEIGHTS)} "
                              f"(seed: r' = r W as eq. 2.9 gives W; mean1: W rescaled to mean 1), "
                              f"got {self.options.get('weights')!r}")
        self.RR = lower_products(self.R)

    def _predict(self, xyz):
        out = np.empty((xyz.shape[0], self.grid.n))
        for i in range(0, xyz.shape[0], self.block):
            x = xyz[i:i + self.block]
            out[i:i + self.block] = wpca_solve(x, self.A, self.R, self.weights(x), RR=self.RR,
                                                   weights=self.form)
        return out

    def _data(self):
        return {**super()._data(), "weights": self.form}

    def _load(self, data):
        # A model file written before issue #16 has no data.weights: it was fitted with the
        # weights rescaled to mean 1, and keeps predicting what it predicted then.
        if "weights" not in self.options:
            self.options["weights"] = str(data.get("weights", "mean1"))
        super()._load(data)
