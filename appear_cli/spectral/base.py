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

    Returns
    -------
    contextlib.AbstractContextManager
        ``threadpoolctl.threadpool_limits(1, "blas")``, or a null context without threadpoolctl.

    Notes
    -----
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

    Parameters
    ----------
    grid : Grid, optional
        The wavelength grid of the reflectances (380:730:10 nm by default).
    illuminant : str or Illuminant, optional
        The source illuminant of the XYZ the estimator takes (D50 by default).
    observer : str, optional
        The source observer, ``"2"`` or ``"10"`` (degrees).
    options : dict, optional
        Method-specific options; names outside ``option_names`` are refused.

    Attributes
    ----------
    A : ndarray, shape (n, 3)
        The ASTM E308 weighting matrix (Y = 100 scale): ``T = A^T r`` (seed eq. 2.3).
    white : ndarray, shape (3,)
        XYZ of the perfect diffuser, Y = 100.
    training : dict
        Digest, count and source of the training set.
    last_report : dict
        Counts reported by the last prediction (e.g. burns' fallbacks).

    Raises
    ------
    AppearError
        An unknown option, illuminant or observer.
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
        """Option ``name`` as a ``kind`` number (``default`` when absent).

        Parameters
        ----------
        name : str
            The option's name.
        default : float or int
            Its value when not given.
        kind : type, optional
            ``float`` or ``int``.

        Returns
        -------
        float or int
            The value.

        Raises
        ------
        AppearError
            A value that is not a number, naming the method and the option.
        """
        value = self.options.get(name, default)
        try:
            return kind(value)
        except (TypeError, ValueError):
            raise AppearError(f"method {self.name}: option {name} must be "
                              f"{'an integer' if kind is int else 'a number'}, got {value!r}") from None

    # -- fitting --------------------------------------------------------------------
    def fit(self, reflectances, source: str = "") -> "Estimator":
        """Fit the method on training reflectances.

        Parameters
        ----------
        reflectances : array_like, shape (N, grid.n)
            Training reflectance factors ``r`` in [0, 1]; their XYZ ``T = A^T r`` (eq. 2.3) are
            computed here, Y = 100.
        source : str, optional
            Where they came from (recorded in the model file).

        Returns
        -------
        Estimator
            ``self``, fitted.

        Raises
        ------
        AppearError
            A wrong shape, non-finite values, or a training set degenerate for the method.
        """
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
        """Reflectance for XYZ on the Y = 100 scale (seed eq. 2.2, ``r_hat = M T``).

        Parameters
        ----------
        xyz : array_like, shape (..., 3)
            CIE XYZ under the estimator's source conditions, Y = 100.

        Returns
        -------
        ndarray, shape (..., grid.n)
            Estimated reflectance factors (NaN where a method reaches none, e.g. burns outside the
            object-colour solid).

        Raises
        ------
        AppearError
            Not 3 values per sample, or a singular system.
        """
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
        """The JSON-able model file of ``appear fit-spectral`` (docs/INTERFACES.md).

        Returns
        -------
        dict
            Format, version, method, grid, conditions, training, options and the method's data;
            the SPD of an illuminant read from a file is included.
        """
        model = {
            "format": MODEL_FORMAT, "version": MODEL_VERSION, "method": self.name,
            "grid": str(self.grid), "illuminant": self.illuminant.name, "observer": self.observer,
            "training": dict(self.training), "options": dict(self.options), "data": self._data(),
        }
        if _is_file_illuminant(self.illuminant.name):
            model["illuminant_spd_360_780_1nm"] = float_list(self.illuminant.values)
        return model

    def _data(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def _load(self, data: dict) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def export(self) -> dict:
        """What a profile needs: ``affine``, ``polynomial`` or ``function`` (see docs/INTERFACES.md).

        Returns
        -------
        dict
            ``{"kind": "function", "method": name}`` here; linear methods give their matrices.
        """
        return {"kind": "function", "method": self.name}


def _is_file_illuminant(name: str) -> bool:
    return any(c in name for c in "/\\.")


def float_list(a) -> list:
    """Numbers as a (nested) list of Python floats, for a model file's JSON.

    Parameters
    ----------
    a : array_like
        Numbers of any shape.

    Returns
    -------
    list
    """
    return np.asarray(a, dtype=float).tolist()


def model_array(data: dict, key: str, shape) -> np.ndarray:
    """One array of a model file's ``data``, checked: present, numeric, of ``shape``, finite.

    Parameters
    ----------
    data : dict
        The model file's ``data`` object.
    key : str
        The array's name in it.
    shape : tuple of int
        The shape it must have.

    Returns
    -------
    ndarray of float64

    Raises
    ------
    AppearError
        A missing, non-numeric, misshapen or non-finite array.
    """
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
    """The pseudo-inverse estimation matrix ``M = r T^T (T T^T)^-1`` (seed eq. 2.4).

    Parameters
    ----------
    T : ndarray, shape (N, k)
        Training tristimulus values (or their polynomial terms), one row a sample.
    R : ndarray, shape (N, n)
        Training reflectances.

    Returns
    -------
    ndarray, shape (n, k)
        ``M``, with ``r_hat = M t``.

    Raises
    ------
    numpy.linalg.LinAlgError
        A rank-deficient ``T`` (a degenerate training set).

    Notes
    -----
    Solved as least squares by SVD: the same solution, without squaring the condition number.
    """
    with single_thread_blas():
        M, _, rank, _ = np.linalg.lstsq(T, R, rcond=None)
    if rank < T.shape[1]:
        raise np.linalg.LinAlgError(f"rank {rank} < {T.shape[1]}")
    return M.T


def solve_checked(G, B, limit: float = 1e12) -> np.ndarray:
    """``G^-1 B`` for a small square ``G``; ill-conditioned counts as singular.

    Parameters
    ----------
    G : ndarray, shape (k, k)
        The system matrix.
    B : ndarray, shape (k, ...)
        Right-hand sides.
    limit : float, optional
        The largest condition number accepted.

    Returns
    -------
    ndarray
        The solution, shape of ``B``.

    Raises
    ------
    numpy.linalg.LinAlgError
        Non-finite ``G`` or ``cond(G) > limit``.
    """
    if not np.isfinite(G).all() or np.linalg.cond(G) > limit:
        raise np.linalg.LinAlgError("ill-conditioned system")
    return np.linalg.solve(G, B)


def pca_basis(R, k: int = 3):
    """Mean ``V0`` and the first ``k`` principal directions ``V`` of reflectances (seed eq. 2.6).

    Parameters
    ----------
    R : ndarray, shape (N, n)
        Training reflectances.
    k : int, optional
        How many directions (3 for the seed's PCA).

    Returns
    -------
    V0 : ndarray, shape (n,)
        The mean reflectance.
    V : ndarray, shape (n, k)
        Eigenvectors of the covariance of ``R - V0``, largest eigenvalue first; the sign of each
        is fixed (largest component positive) so that fits are deterministic.
    """
    V0 = R.mean(axis=0)
    S = (R - V0).T @ (R - V0) / R.shape[0]
    vals, vecs = np.linalg.eigh(S)
    V = vecs[:, ::-1][:, :k]
    sign = np.sign(V[np.argmax(np.abs(V), axis=0), np.arange(k)])
    return V0, V * sign


def pca_affine(V0, V, A):
    """Seed eq. 2.7-2.8 in affine form: ``B = V (A^T V)^-1``, ``b = V0 - B A^T V0``.

    Parameters
    ----------
    V0 : ndarray, shape (n,)
        Mean reflectance.
    V : ndarray, shape (n, k)
        Principal directions (:func:`pca_basis`).
    A : ndarray, shape (n, k)
        Weighting matrix (or weighted weights), ``T = A^T r``.

    Returns
    -------
    B : ndarray, shape (n, k)
        The matrix of ``r_hat = B t + b``.
    b : ndarray, shape (n,)
        The offset.
    """
    AV = A.T @ V
    B = solve_checked(AV.T, V.T).T
    b = V0 - B @ (A.T @ V0)
    return B, b
