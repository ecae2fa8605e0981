"""The base of every spectral estimator and the least-squares pieces the methods share.

See :mod:`appear_cli.spectral.estimators` for the registry and the seed's notation.
"""

from __future__ import annotations

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, Grid, get_illuminant, observer_name, weighting_matrix
from appear_cli.errors import AppearError

MODEL_FORMAT = "appear-spectral-model"
MODEL_VERSION = 1

#: Samples per block in predict (bounds the memory of batched methods).
CHUNK = 4096


def single_thread_blas():
    """A context that runs BLAS/LAPACK on one thread.

    Batched decompositions of many tiny matrices (3 x 3 solves, 36 x 36 eigen-decompositions)
    are slowed down 5-15 times by OpenBLAS thread start-up on a loaded 2-core machine; the
    large matrix products stay outside this context.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


class Estimator:
    """Base of all methods: colorimetric context, model file, blocked prediction.

    Subclasses set ``name`` and ``kind`` and implement ``_fit(R, T)``, ``_predict(xyz)``
    (a block ``(B, 3)`` -> ``(B, n)``), ``_data()`` and ``_load(data)``.
    """

    name = ""
    kind = "function"
    #: Samples per block in :meth:`predict`.
    chunk = CHUNK
    #: Names of the options the method accepts (``fit_estimator(..., **options)``).
    option_names: tuple = ()

    def __init__(self, grid: Grid = DEFAULT_GRID, illuminant="D50", observer="2", options=None):
        self.grid = grid
        self.illuminant = get_illuminant(illuminant)
        self.observer = observer_name(observer)
        self.options = dict(options or {})
        unknown = sorted(set(self.options) - set(self.option_names))
        if unknown:
            allowed = ", ".join(self.option_names) or "none"
            raise AppearError(f"method {self.name}: unknown option {', '.join(unknown)} (accepted: {allowed})")
        self.training = {"digest": "", "n": 0, "source": ""}
        self.A = weighting_matrix(grid, self.illuminant, self.observer)  # (n, 3), Y = 100
        self.white = self.A.sum(axis=0)
        self.last_report: dict = {}

    def number_option(self, name: str, default, kind=float):
        """Option ``name`` as a ``kind`` number (``default`` when absent); a value that is not a
        number is a user mistake naming the method and the option."""
        value = self.options.get(name, default)
        try:
            return kind(value)
        except (TypeError, ValueError):
            raise AppearError(f"method {self.name}: option {name} must be "
                              f"{'an integer' if kind is int else 'a number'}, got {value!r}") from None

    # -- fitting --------------------------------------------------------------------
    def fit(self, reflectances, source: str = "") -> "Estimator":
        from appear_cli.io.spectra import spectra_digest

        R = np.asarray(reflectances, dtype=float)
        if R.ndim != 2 or R.shape[1] != self.grid.n:
            raise AppearError(f"training reflectances must be (N, {self.grid.n}) on grid {self.grid}, got {R.shape}")
        if not np.isfinite(R).all():
            raise AppearError("training reflectances contain non-finite values")
        self.training = {"digest": spectra_digest(R, self.grid), "n": int(R.shape[0]), "source": str(source)}
        try:
            with single_thread_blas():  # fits are small dense problems: thread start-up dominates
                self._fit(R, R @ self.A)
        except np.linalg.LinAlgError as exc:
            raise AppearError(f"method {self.name}: the training set ({R.shape[0]} spectra) is degenerate "
                              f"for this method ({exc}); use more, or more varied, spectra") from None
        return self

    def _fit(self, R, T):  # pragma: no cover - abstract
        raise NotImplementedError

    # -- prediction -----------------------------------------------------------------
    def predict(self, xyz) -> np.ndarray:
        """Reflectance ``(..., n)`` for XYZ ``(..., 3)`` on the Y = 100 scale (eq. 2.2)."""
        x = np.asarray(xyz, dtype=float)
        if x.shape[-1] != 3:
            raise AppearError(f"XYZ must have 3 values per sample, got shape {x.shape}")
        flat = x.reshape(-1, 3)
        out = np.empty((flat.shape[0], self.grid.n))
        step = self.chunk
        try:
            for i in range(0, flat.shape[0], step):
                out[i:i + step] = self._predict(flat[i:i + step])
        except np.linalg.LinAlgError as exc:
            raise AppearError(f"method {self.name}: a singular system while estimating ({exc})") from None
        return out.reshape(x.shape[:-1] + (self.grid.n,))

    def _predict(self, xyz):  # pragma: no cover - abstract
        raise NotImplementedError

    # -- model file -----------------------------------------------------------------
    def to_model(self) -> dict:
        """The JSON-able model file of ``appear fit-spectral`` (docs/INTERFACES.md)."""
        model = {
            "format": MODEL_FORMAT, "version": MODEL_VERSION, "method": self.name,
            "grid": str(self.grid), "illuminant": self.illuminant.name, "observer": self.observer,
            "training": dict(self.training), "options": dict(self.options), "data": self._data(),
        }
        if _is_file_illuminant(self.illuminant.name):
            model["illuminant_spd_360_780_1nm"] = _floats(self.illuminant.values)
        return model

    def _data(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def _load(self, data: dict) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def export(self) -> dict:
        """What a profile needs: ``affine``, ``polynomial`` or ``function`` (see docs/INTERFACES.md)."""
        return {"kind": "function", "method": self.name}


def _is_file_illuminant(name: str) -> bool:
    return any(c in name for c in "/\\.")


def _floats(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _array(data: dict, key: str, shape) -> np.ndarray:
    try:
        a = np.asarray(data[key], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise AppearError(f"model file: data.{key} is missing or not numeric") from None
    if a.shape != tuple(shape):
        raise AppearError(f"model file: data.{key} has shape {a.shape}, expected {tuple(shape)}")
    if not np.isfinite(a).all():
        raise AppearError(f"model file: data.{key} has non-finite values")
    return a



def pseudo_inverse_matrix(T, R) -> np.ndarray:
    """``M (n, k) = r T^T (T T^T)^-1`` of eq. 2.4 for rows ``T (N, k)``, ``R (N, n)``.

    Solved as least squares by SVD (the same solution, without squaring the condition
    number); a rank-deficient ``T`` is a degenerate training set.
    """
    with single_thread_blas():
        M, _, rank, _ = np.linalg.lstsq(T, R, rcond=None)
    if rank < T.shape[1]:
        raise np.linalg.LinAlgError(f"rank {rank} < {T.shape[1]}")
    return M.T


def solve_checked(G, B, limit: float = 1e12) -> np.ndarray:
    """``G^-1 B`` for a small square ``G``; ill-conditioned (``cond > limit``) counts as singular."""
    if not np.isfinite(G).all() or np.linalg.cond(G) > limit:
        raise np.linalg.LinAlgError("ill-conditioned system")
    return np.linalg.solve(G, B)


def pca_basis(R, k: int = 3):
    """Mean ``V0 (n,)`` and the first ``k`` principal directions ``V (n, k)`` of ``R (N, n)``.

    The sign of each direction is fixed (largest component positive) so fits are deterministic.
    """
    V0 = R.mean(axis=0)
    S = (R - V0).T @ (R - V0) / R.shape[0]
    vals, vecs = np.linalg.eigh(S)
    V = vecs[:, ::-1][:, :k]
    sign = np.sign(V[np.argmax(np.abs(V), axis=0), np.arange(k)])
    return V0, V * sign


def pca_affine(V0, V, A):
    """Eq. 2.8 in affine form: ``B = V (A^T V)^-1``, ``b = V0 - B A^T V0``."""
    AV = A.T @ V
    B = solve_checked(AV.T, V.T).T
    b = V0 - B @ (A.T @ V0)
    return B, b
