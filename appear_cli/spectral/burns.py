"""Burns' training-free smoothest reflectance: LHTSS (default) and LLSS.

S. A. Burns, "Numerical methods for smoothest reflectance reconstruction", Color Res. Appl.
45 (2020) 8-21 (LHTSS, LLSS), after van Trigt: the reflectance whose transformed values
``z`` have the least squared slope, subject to reproducing the tristimulus value exactly.

* LLSS: ``r = exp(z)`` (strictly positive);
* LHTSS: ``r = (tanh(z) + 1) / 2`` (strictly between 0 and 1).

Minimise ``sum (z_{i+1} - z_i)^2`` subject to ``A^T r(z) = t``: the Lagrange conditions
``F(z, lambda) = [D z + diag(r'(z)) A lambda ; A^T r(z) - t] = 0`` with
``D = 2 D1^T D1`` (``D1`` the first differences) are solved by Newton's method with the
Jacobian ``[[D + diag(r''(z) * A lambda), diag(r'(z)) A], [A^T diag(r'(z)), 0]]``,
batched over samples (one ``(n+3) x (n+3)`` solve per sample per iteration, all at once).
LHTSS cannot reach colours outside the object-colour solid (for example the perfect
white, or Y > 100 with fluorescent paper): those samples fall back to LLSS, and the
number of fallbacks and of non-converged samples is in ``last_report``; samples that do not
converge either way (XYZ no positive reflectance reaches, e.g. outside the spectral locus)
are returned as NaN.
The seed treats this method as a training-free reference (section 2.3.1, Article III).
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.spectral.base import Estimator, single_thread_blas

VARIANTS = ("lhtss", "llss")


def difference_matrix(n: int) -> np.ndarray:
    """``D = 2 D1^T D1``: the Hessian of ``sum (z_{i+1} - z_i)^2``.

    Parameters
    ----------
    n : int
        Number of wavelengths.

    Returns
    -------
    ndarray, shape (n, n)
        The matrix, ``D1`` being the first differences.
    """
    D1 = np.diff(np.eye(n), axis=0)
    return 2.0 * D1.T @ D1


def smoothest_reflectance(xyz, A, variant: str = "lhtss", ftol: float = 1e-11, maxit: int = 100):
    """Newton solution of Burns' smoothest reflectance for a batch of XYZ.

    Parameters
    ----------
    xyz : array_like, shape (B, 3)
        Tristimulus values, on the scale of ``A``.
    A : ndarray, shape (n, 3)
        Weighting matrix: ``A^T r`` is the XYZ of reflectance ``r``.
    variant : str, optional
        ``"lhtss"`` (``r = (tanh z + 1) / 2``) or ``"llss"`` (``r = exp z``).
    ftol : float, optional
        Largest absolute residual of the Lagrange conditions counted as converged.
    maxit : int, optional
        Most Newton iterations.

    Returns
    -------
    R : ndarray, shape (B, n)
        The reflectances at the last iterate.
    converged : ndarray of bool, shape (B,)
        Which samples met ``ftol``.
    """
    xyz = np.asarray(xyz, float)
    B, n = xyz.shape[0], A.shape[0]
    D = difference_matrix(n)
    z = np.zeros((B, n))
    lam = np.zeros((B, 3))
    done = np.zeros(B, dtype=bool)
    active = np.arange(B)
    J = np.zeros((B, n + 3, n + 3))
    for _ in range(maxit):
        if active.size == 0:
            break
        za, la = z[active], lam[active]
        r, d1, d2 = _transform(za, variant)
        Al = la @ A.T  # (b, n)
        F = np.concatenate([za @ D.T + d1 * Al, r @ A - xyz[active]], axis=1)
        ok = np.all(np.abs(F) < ftol, axis=1) & np.isfinite(F).all(axis=1)
        done[active[ok]] = True
        bad = ~np.isfinite(F).all(axis=1)
        keep = ~ok & ~bad
        active, za, la, d1, d2, Al, F = (active[keep], za[keep], la[keep], d1[keep], d2[keep], Al[keep], F[keep])
        if active.size == 0:
            break
        Jb = J[: active.size]
        Jb[:] = 0.0
        Jb[:, :n, :n] = D
        idx = np.arange(n)
        Jb[:, idx, idx] += d2 * Al
        Jb[:, :n, n:] = d1[:, :, None] * A[None, :, :]
        Jb[:, n:, :n] = np.transpose(Jb[:, :n, n:], (0, 2, 1))
        with single_thread_blas():
            try:
                step = np.linalg.solve(Jb, -F[:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:
                step = np.stack([_safe_solve(Jb[i], -F[i]) for i in range(active.size)])
        z[active] = za + step[:, :n]
        lam[active] = la + step[:, n:]
    r, _, _ = _transform(z, variant)
    return r, done


def _safe_solve(J, f):
    try:
        return np.linalg.solve(J, f)
    except np.linalg.LinAlgError:
        return np.full(f.shape, np.nan)


def _transform(z, variant):
    if variant == "llss":
        with np.errstate(over="ignore", invalid="ignore"):
            r = np.exp(z)
        return r, r, r
    th = np.tanh(z)
    s2 = 1.0 - th * th
    return (th + 1.0) / 2.0, s2 / 2.0, -s2 * th


class Burns(Estimator):
    """Burns' smoothest reflectance (LHTSS with LLSS fallback, or LLSS): training-free.

    Options: ``variant`` (``lhtss`` | ``llss``). The training set is only recorded. Parameters
    as :class:`~appear_cli.spectral.base.Estimator`.
    """

    name = "burns"
    option_names = ("variant",)

    def _fit(self, R, T):
        self.variant = str(self.options.get("variant", "lhtss")).lower()
        if self.variant not in VARIANTS:
            raise AppearError(f"burns variant {self.variant!r}: use lhtss or llss")

    def _predict(self, xyz):
        A = self.A / 100.0
        t = xyz / 100.0
        R, ok = smoothest_reflectance(t, A, self.variant)
        fallback = 0
        if self.variant == "lhtss" and not ok.all():
            miss = ~ok
            R2, ok2 = smoothest_reflectance(t[miss], A, "llss")
            R[miss] = R2
            ok[miss] = ok2
            fallback = int(miss.sum())
        R[~ok] = np.nan  # no reflectance of this form reproduces the XYZ (outside the gamut)
        rep = self.last_report
        rep["llss_fallback"] = rep.get("llss_fallback", 0) + fallback
        rep["not_converged"] = rep.get("not_converged", 0) + int((~ok).sum())
        return R

    def _data(self):
        return {"variant": self.variant}

    def _load(self, data):
        self.variant = str(data.get("variant", "lhtss"))
        if self.variant not in VARIANTS:
            raise AppearError(f"model file: burns variant {self.variant!r}: use lhtss or llss")
