"""A Waypoint-style estimator (Derhak; seed 2.2.2): non-selective + characteristic reflectance.

The seed only sketches the method; this is our construction (docs/spectral.md), kept apart
from the exact least-squares methods:

1. *Characteristic reflectances.* Each training reflectance ``r_j`` is normalised to
   ``rho_j = (r_j - min r_j) / (max r_j - min r_j)`` (Chau's primary reflectance);
   near-flat ones (range < 0.01) are skipped.
2. *Hue planes.* Hue is measured in a linear opponent plane of white-normalised XYZ,
   ``q = (X/Xw - Y/Yw, Y/Yw - Z/Zw)`` (the linear part of a*, b*, which has the Waypoint
   property that a non-selective reflectance maps to the origin), ``h = atan2(q2, q1)``.
   The hue circle is cut into ``planes`` sectors (default 36); in each non-empty sector the
   characteristic reflectance of the training sample with the largest opponent chroma
   ``|q(r_j)|`` represents the hue plane.
3. *Estimation.* For a test XYZ ``t`` with hue ``h`` the two representatives ``rho_a``,
   ``rho_b`` whose hues bracket ``h`` are combined with the non-selective reflectance ``1``:
   ``r_hat = g 1 + u rho_a + v rho_b``, with ``(g, u, v)`` the solution of the 3 x 3 system
   ``A^T r_hat = t``. ``g`` scales the non-selective (whiteness) part and
   ``s = u + v`` the characteristic (saturation) part, interpolated in hue by ``v / s``.
   Because ``h`` lies between the hues of ``rho_a`` and ``rho_b``, ``u, v >= 0``; the estimate
   reproduces ``t`` exactly, but may go negative for colours more saturated than the
   training set (counted in ``last_report["negative"]``).
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.spectral.base import Estimator, model_array, float_list, single_thread_blas

MIN_RANGE = 0.01


def opponent(xyz, white) -> np.ndarray:
    """The linear opponent coordinates ``q = (X/Xw - Y/Yw, Y/Yw - Z/Zw)`` of XYZ relative to ``white``.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ.
    white : array_like, shape (3,)
        The white, same scale.

    Returns
    -------
    ndarray, shape (..., 2)
        ``q``; a non-selective reflectance maps to the origin.
    """
    n = np.asarray(xyz, float) / np.asarray(white, float)
    return np.stack([n[..., 0] - n[..., 1], n[..., 1] - n[..., 2]], axis=-1)


def hue_planes(R, A, planes: int = 36):
    """Representative characteristic reflectances of the hue planes and their hues (step 1-2 above).

    Parameters
    ----------
    R : ndarray, shape (N, n)
        Training reflectances.
    A : ndarray, shape (n, 3)
        Weighting matrix (``R @ A`` is XYZ).
    planes : int, optional
        Number of hue sectors.

    Returns
    -------
    rho : ndarray, shape (K, n)
        The characteristic reflectances (scaled to [0, 1]), one per non-empty sector.
    hue : ndarray, shape (K,)
        Their hues in degrees, increasing.

    Raises
    ------
    AppearError
        Fewer than two wavelength-selective reflectances or hue planes.
    """
    white = A.sum(axis=0)
    lo, hi = R.min(axis=1, keepdims=True), R.max(axis=1, keepdims=True)
    keep = (hi - lo)[:, 0] >= MIN_RANGE
    if keep.sum() < 2:
        raise AppearError("waypoint: the training set needs at least two wavelength-selective reflectances")
    rho = (R[keep] - lo[keep]) / (hi[keep] - lo[keep])
    q_rho = opponent(rho @ A, white)
    hue = np.degrees(np.arctan2(q_rho[:, 1], q_rho[:, 0])) % 360.0
    chroma = np.hypot(*opponent(R[keep] @ A, white).T)
    sector = np.minimum((hue / (360.0 / planes)).astype(int), planes - 1)
    reps = []
    for k in range(planes):
        members = np.flatnonzero(sector == k)
        if members.size:
            reps.append(members[np.argmax(chroma[members])])
    reps = np.array(reps)
    order = np.argsort(hue[reps], kind="stable")
    reps = reps[order]
    if reps.size < 2:
        raise AppearError("waypoint: the training set covers fewer than two hue planes")
    return rho[reps], hue[reps]


class Waypoint(Estimator):
    """Non-selective plus two hue-bracketing characteristic reflectances (module docstring).

    Options: ``planes`` (2-360, default 36). Parameters as
    :class:`~appear_cli.spectral.base.Estimator`.
    """

    name = "waypoint"
    option_names = ("planes",)

    def _fit(self, R, T):
        planes = self.number_option("planes", 36, int)
        if not 2 <= planes <= 360:
            raise AppearError("waypoint: planes must be between 2 and 360")
        self.rho, self.hue = hue_planes(R, self.A, planes)
        self._prepare()

    def _prepare(self):
        self.T_rho = self.rho @ self.A  # (K, 3)
        self.last_report.setdefault("negative", 0)

    def _predict(self, xyz):
        q = opponent(xyz, self.white)
        h = np.degrees(np.arctan2(q[:, 1], q[:, 0])) % 360.0
        K = self.hue.size
        b = np.searchsorted(self.hue, h, side="right") % K
        a = (b - 1) % K
        Msys = np.empty((xyz.shape[0], 3, 3))
        Msys[:, :, 0] = self.white
        Msys[:, :, 1] = self.T_rho[a]
        Msys[:, :, 2] = self.T_rho[b]
        with single_thread_blas():
            coef = np.linalg.solve(Msys, xyz[:, :, None])[:, :, 0]
        R = coef[:, :1] + coef[:, 1:2] * self.rho[a] + coef[:, 2:3] * self.rho[b]
        self.last_report["negative"] = self.last_report.get("negative", 0) + int((R < 0).any(axis=1).sum())
        return R

    def _data(self):
        return {"characteristic_reflectance": float_list(self.rho), "hue_deg": float_list(self.hue)}

    def _load(self, data):
        k = len(data.get("hue_deg") or [])
        self.rho = model_array(data, "characteristic_reflectance", (k, self.grid.n))
        self.hue = model_array(data, "hue_deg", (k,))
        if k < 2 or np.any(np.diff(self.hue) < 0):
            raise AppearError("model file: waypoint hue_deg must hold at least two increasing hues")
        self._prepare()
