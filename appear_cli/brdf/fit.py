"""Fitting BRDF models to gonio measurements (seed 2.4.3; Article V, "Method"; Article VI).

Per sample: bounded Nelder-Mead (scipy) over the model's parameters, from deterministic starts,
minimising one of

* ``de00`` (default, Article V): mean CIEDE2000 between measured and model XYZ over all measured
  geometries, CIELAB relative to the diffuse white (the perfect diffuser under the table's
  illuminant and observer; L* may exceed 100 near the specular peak);
* ``rmse``: root mean square XYZ difference (Y = 100 scale);
* ``log``: root mean square difference of ``log(1 + XYZ)``.

Model XYZ (Y = 100) is ``100 * rf`` with the light white ``W = white / 100``; with
``radiance=True`` it is ``100 * cos(theta_i) * rf``, the seed's form (Article V eq. 1 and 5 carry
``I_i cos theta_i``), offered to reproduce the seed's numbers.

Every model is affine in its diffuse colour and linear in its lobe amplitudes: with the *shape*
parameters (``m``, ``F0``, ``p``, ``m2``, ``alpha``, ``Cxy``, ``Cz``, ``n``) fixed,
``rf_c = d_c + sum_j a_j W_c S_j`` with the diffuse colour ``d_c = A(a) Rd_c`` (``A = 1`` for
Ward, Blinn-Phong and Lafortune, ``1 - ks`` for ct5 and ct7, ``(1 - ks)(1 - ks2)`` for ct9) and
the amplitudes ``a = (ks[, ks2])``. The search uses that:

1. **Projected stage** (variable projection): Nelder-Mead over the shape parameters only, on the
   asked objective; for each, ``d`` and ``a`` are solved by weighted linear least squares
   (weights ``1 / (1 + XYZ_measured)^2``, relative errors; amplitudes kept in their bounds by an
   active set). Starts: the model's start, a Halton set, and for the richer models the simpler
   model's projected fit (*staged*: ct5 -> ct7 with ``F0 = 1, p = 5``, which is ct5 exactly, and
   ``F0 = 0.04``; ct7 -> ct9 with a second, wider lobe ``m2 = 2 m`` and ``4 m``, its amplitude
   solved). Every candidate is also scored with its amplitudes scaled (``_AMP_FACTORS``): where
   the model does not fit, the least-squares amplitudes are not the dE00-best ones.
2. **Full stage**: bounded Nelder-Mead over all parameters on the asked objective, from the
   projected optimum (and from the best scaled candidate if that is better), restarted while it
   improves. It runs in a scaled space: ``d`` instead of ``Rd`` (so that changing ``ks`` does
   not move the diffuse colour: no ``Rd``-``ks`` valley), ``sqrt`` of the amplitudes within
   their bounds (relative resolution near 0), log scale for ``m``, ``m2``, ``alpha`` and ``n``,
   linear for the rest, all mapped to [0, 1].

All deterministic.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from appear_cli.brdf.models import BRDFModel, geometry, get_model
from appear_cli.errors import AppearError

OBJECTIVES = ("de00", "rmse", "log")
_LOG_PARAMS = ("alpha", "n", "m", "m2")
#: Lobe amplitudes: the models are linear in these once Rd = 0.
_AMPLITUDES = ("ks", "ks2")
_POLISH = 4  # at most this many full-stage runs
#: Factors on the least-squares amplitudes tried for each projected-stage candidate.
_AMP_FACTORS = (1.0, 0.5, 0.25, 2.0)
#: Staged starts: model -> (simpler model, values of its extra shape parameters; m2 as factors of m).
_STAGES = {"ct7": ("ct5", {"F0": (1.0, 0.04), "p": (5.0,)}),
           "ct9": ("ct7", {"m2": (2.0, 4.0)})}


@dataclass
class FitResult:
    """One sample's fit.

    Parameters
    ----------
    values : ndarray, shape (P,)
        The fitted parameters.
    objective : float
        The objective's final value.
    iterations : int
        Nelder-Mead iterations over all runs.
    evaluations : int
        Objective evaluations over all runs.
    converged : bool
        Whether the last full-stage run met its tolerance.
    de00 : ndarray, shape (n,)
        CIEDE2000 per geometry.
    xyz_fit : ndarray, shape (n, 3)
        Model XYZ at the measured geometries, Y = 100.
    """

    values: np.ndarray
    objective: float
    iterations: int
    evaluations: int
    converged: bool
    de00: np.ndarray          # per geometry
    xyz_fit: np.ndarray       # (n, 3) model XYZ at the measured geometries (Y = 100)


class _Layout:
    """Indices of a model's diffuse colour, lobe amplitudes and shape parameters, and ``A(a)``."""

    def __init__(self, model: BRDFModel):
        self.model = model
        names = model.parameters
        self.diffuse = np.array(model.diffuse)
        self.amp = np.array([k for k, n in enumerate(names) if n in _AMPLITUDES], int)
        self.shape = np.array([k for k in range(len(names))
                               if k not in set(model.diffuse) and names[k] not in _AMPLITUDES], int)
        self.lo = np.array([b[0] for b in model.bounds], float)
        self.hi = np.array([b[1] for b in model.bounds], float)
        # one lit geometry away from the mirror direction (0:60) to read the diffuse factor
        from appear_cli.brdf.geometry import inplane_vectors

        self._g_ref = geometry(*inplane_vectors(0.0, 60.0))

    def diffuse_factor(self, params) -> np.ndarray:
        """``A`` in ``d = A Rd`` (the model's weight of ``Rd``) for params ``(..., P)``, from the model."""
        p = np.array([params, params], float)
        p[0][..., self.diffuse] = 1.0
        p[1][..., self.diffuse] = 0.0
        e = self.model.evaluate_geometry(p, self._g_ref, np.ones(3))[..., 1]
        return e[0] - e[1]

    def rd_from_d(self, params, d):
        """``(params with Rd = d / A within the Rd bounds, A)`` from the diffuse colour ``d``."""
        p = np.array(params, float)
        A = self.diffuse_factor(p)
        Ac = A[..., None]
        rd = np.where(Ac > 0, d / np.where(Ac > 0, Ac, 1.0), self.hi[self.diffuse])
        p[..., self.diffuse] = np.clip(rd, self.lo[self.diffuse], self.hi[self.diffuse])
        return p, A


class _Space:
    """Full-stage search space <-> parameters: ``d``, sqrt amplitudes, log exponents, in [0, 1]."""

    def __init__(self, layout: _Layout):
        self.layout = layout
        model = layout.model
        lo, hi = layout.lo, layout.hi
        self.log = np.array([n in _LOG_PARAMS and lo_ > 0 for n, lo_ in zip(model.parameters, lo)])
        self.sqrt = np.zeros(len(lo), bool)
        self.sqrt[layout.amp] = True
        self.lo = np.where(self.log, np.log(np.where(self.log, lo, 1.0)), lo)
        self.hi = np.where(self.log, np.log(np.where(self.log, hi, 1.0)), hi)

    def values(self, u):
        """Parameters from unit coordinates, the diffuse coordinates read as ``d`` (not converted)."""
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        t = np.where(self.sqrt, u * u, u)
        v = self.lo + t * (self.hi - self.lo)
        return np.where(self.log, np.exp(v), v)

    def to_params(self, u):
        p = self.values(u)
        return self.layout.rd_from_d(p, p[..., self.layout.diffuse])[0]

    def to_unit(self, p):
        p = np.array(p, float)
        p[..., self.layout.diffuse] = p[..., self.layout.diffuse] * self.layout.diffuse_factor(p)[..., None]
        v = np.where(self.log, np.log(np.maximum(p, 1e-300)), p)
        t = np.clip((v - self.lo) / (self.hi - self.lo), 0.0, 1.0)
        return np.where(self.sqrt, np.sqrt(t), t)


def _halton(n: int, d: int) -> np.ndarray:
    """First ``n`` points of the Halton sequence in ``d`` dimensions (deterministic)."""
    primes = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29][:d]
    out = np.empty((n, d))
    for j, b in enumerate(primes):
        for i in range(n):
            f, r, k = 1.0, 0.0, i + 1
            while k > 0:
                f /= b
                r += f * (k % b)
                k //= b
            out[i, j] = r
    return out


def _bounded_lstsq(M, r, lo, hi) -> np.ndarray:
    """Minimise ``x M x / 2 - r x`` (normal equations ``M x = r``) with ``lo <= x <= hi``.

    A small active set: solve for the free unknowns, fix those outside their bounds at the
    bound, repeat (at most ``len(r)`` times). Exact when no bound is active, which is the case at
    a noiseless optimum inside the bounds.
    """
    n = len(r)
    fixed = np.zeros(n, bool)
    x = np.zeros(n)
    for _ in range(n):
        free = ~fixed
        rhs = r[free] - M[np.ix_(free, fixed)] @ x[fixed]
        x[free] = np.linalg.solve(M[np.ix_(free, free)], rhs)
        bad = free & ((x < lo) | (x > hi))
        if not bad.any():
            break
        x[bad] = np.clip(x[bad], lo[bad], hi[bad])
        fixed |= bad
    return np.clip(x, lo, hi)


class SampleObjective:
    """The objective of one sample: model, geometry and measured XYZ fixed, vectorised over params.

    Calling it with params ``(..., P)`` gives the objective ``(...)``.

    Parameters
    ----------
    model : BRDFModel
        The model.
    L : array_like, shape (n, 3)
        Unit vectors to the light of the sample's geometries.
    V : array_like, shape (n, 3)
        Unit vectors to the viewer.
    xyz : array_like, shape (n, 3)
        Measured XYZ, Y = 100.
    white : array_like, shape (3,)
        The diffuse white (perfect diffuser under the table's illuminant and observer), Y = 100;
        the light white is ``white / 100``.
    objective : str, optional
        ``"de00"`` (Article V), ``"rmse"`` or ``"log"`` (:data:`OBJECTIVES`).
    radiance : bool, optional
        Model XYZ times ``cos(theta_i)``, the seed's form (Article V eq. 1 and 5).

    Raises
    ------
    AppearError
        An unknown objective.
    """

    def __init__(self, model: BRDFModel, L, V, xyz, white, objective="de00", radiance=False):
        import colour

        if objective not in OBJECTIVES:
            raise AppearError(f"unknown objective {objective!r}; use one of {', '.join(OBJECTIVES)}")
        self.model = model
        self.L, self.V = np.asarray(L, float), np.asarray(V, float)
        self.xyz = np.asarray(xyz, float)
        self.white = np.asarray(white, float)          # diffuse white, Y = 100
        self.W = self.white / 100.0                     # light white, Y = 1
        self.kind = objective
        self.radiance = bool(radiance)
        self.scale = 100.0 * (self.L[:, 2] if radiance else np.ones(len(self.L)))
        self._geometry = geometry(self.L, self.V)
        self._wxy = colour.XYZ_to_xy(self.white)
        self._lab_ref = self._lab(self.xyz)
        self._log_ref = np.log1p(np.maximum(self.xyz, 0.0))
        self._rd_weight = 1.0 / (1.0 + np.maximum(self.xyz, 0.0)) ** 2
        self.layout = _Layout(model)
        q = np.array(model.start, float)
        q[self.layout.amp] = 0.0
        q[self.layout.diffuse] = 1.0
        self._diffuse_basis = self.predict(q)                  # (n, 3): the model with Rd = 1, a = 0

    def _lab(self, xyz):
        import colour

        return colour.XYZ_to_Lab(xyz / self.white[1], self._wxy)

    def predict(self, params) -> np.ndarray:
        """Model XYZ (Y = 100) at the sample's geometries.

        Parameters
        ----------
        params : array_like, shape (..., P)
            Model parameters.

        Returns
        -------
        ndarray, shape (..., n, 3)
            XYZ, Y = 100.
        """
        p = np.asarray(params, float)[..., None, :]
        return self.model.evaluate_geometry(p, self._geometry, self.W) * self.scale[:, None]

    def per_geometry_de00(self, params) -> np.ndarray:
        """CIEDE2000 between model and measured XYZ per geometry (CIELAB relative to the diffuse white).

        Parameters
        ----------
        params
            As :meth:`predict`.

        Returns
        -------
        de00 : ndarray, shape (..., n)
            Delta E00 per geometry.
        """
        from colour.difference import delta_E_CIE2000

        return np.asarray(delta_E_CIE2000(self._lab(self.predict(params)), self._lab_ref))

    def __call__(self, params) -> np.ndarray:
        pred = self.predict(params)
        if self.kind == "de00":
            from colour.difference import delta_E_CIE2000

            return np.asarray(delta_E_CIE2000(self._lab(pred), self._lab_ref)).mean(-1)
        if self.kind == "rmse":
            return np.sqrt(((pred - self.xyz) ** 2).mean((-1, -2)))
        return np.sqrt(((np.log1p(np.maximum(pred, 0.0)) - self._log_ref) ** 2).mean((-1, -2)))

    def project(self, params):
        """Variable projection: params whose shape parameters are set, completed.

        The diffuse colour ``d = A Rd`` and the amplitudes ``a`` minimise the weighted squared XYZ
        error (weights ``1 / (1 + XYZ_measured)^2``: relative errors, so that the specular peak does
        not dominate) with ``d`` and ``a`` in their bounds.

        Parameters
        ----------
        params : array_like, shape (K, P)
            Parameters; their diffuse and amplitude entries are replaced.

        Returns
        -------
        ndarray, shape (K, P)
            The completed parameters.

        Notes
        -----
        The model with ``Rd = 0`` and one amplitude 1 gives each lobe's basis; the model is
        ``D d + sum_j a_j B_j`` with ``D`` the model at ``Rd = 1, a = 0``.
        """
        lay = self.layout
        p = np.array(params, float, ndmin=2)
        K, J = len(p), len(lay.amp)
        base = p.copy()
        base[:, lay.diffuse] = 0.0
        base[:, lay.amp] = 0.0
        q = np.repeat(base[:, None, :], J, axis=1)               # (K, J, P)
        q[:, range(J), lay.amp] = 1.0
        B = self.predict(q)                                      # (K, J, n, 3)
        D, w, y = self._diffuse_basis, self._rd_weight, self.xyz
        n = 3 + J
        M = np.zeros((K, n, n))
        r = np.zeros((K, n))
        M[:, range(3), range(3)] = (w * D * D).sum(0)
        M[:, :3, 3:] = np.einsum("gc,kjgc->kcj", w * D, B)
        M[:, 3:, :3] = np.swapaxes(M[:, :3, 3:], 1, 2)
        M[:, 3:, 3:] = np.einsum("gc,kigc,kjgc->kij", w, B, B)
        r[:, :3] = (w * D * y).sum(0)
        r[:, 3:] = np.einsum("gc,kjgc->kj", w * y, B)
        lo = np.concatenate([lay.lo[lay.diffuse], lay.lo[lay.amp]])
        hi = np.concatenate([lay.hi[lay.diffuse], lay.hi[lay.amp]])
        x = np.empty((K, n))
        for k in range(K):
            # Jacobi scaling: the lobe bases can be 1e6 times the diffuse one (small m)
            s = 1.0 / np.sqrt(np.maximum(np.diag(M[k]), 1e-300))
            Ms = M[k] * s[:, None] * s[None, :] + 1e-12 * np.eye(n)
            x[k] = s * _bounded_lstsq(Ms, r[k] * s, lo / s, hi / s)
        p[:, lay.amp] = x[:, 3:]
        return lay.rd_from_d(p, x[:, :3])[0]

    def project_diffuse(self, params) -> np.ndarray:
        """Params with ``Rd`` solved by weighted least squares for their other parameters.

        The diffuse colour ``d = A Rd`` is kept in its bounds, per channel, in closed form.

        Parameters
        ----------
        params : array_like, shape (K, P)
            Parameters; their diffuse entries are replaced.

        Returns
        -------
        ndarray, shape (K, P)
            The completed parameters.
        """
        lay = self.layout
        p = np.array(params, float, ndmin=2)
        p0 = p.copy()
        p0[:, lay.diffuse] = 0.0
        b = self.predict(p0)                                        # the lobes, (K, n, 3)
        D, w = self._diffuse_basis, self._rd_weight
        d = (w * D * (self.xyz - b)).sum(-2) / np.maximum((w * D * D).sum(0), 1e-300)
        d = np.clip(d, lay.lo[lay.diffuse], lay.hi[lay.diffuse])
        return lay.rd_from_d(p, d)[0]


class _Count:
    """Iterations and evaluations summed over all Nelder-Mead runs of a fit."""

    def __init__(self):
        self.nit = self.nfev = 0

    def add(self, r):
        self.nit += int(r.nit)
        self.nfev += int(r.nfev)
        return r


def _nm(fun, u0, step_scale, maxiter, tol):
    """Bounded Nelder-Mead in the unit cube from ``u0`` (initial simplex steps ``step_scale``,
    halved towards a near bound, pointing inwards)."""
    from scipy.optimize import minimize

    n = len(u0)
    near = np.minimum(u0, 1.0 - u0)
    step = np.where(near < 2 * step_scale, np.maximum(0.5 * near, 1e-5), step_scale)
    step = step * np.where(u0 > 0.5, -1.0, 1.0)
    simplex = np.vstack([u0] + [u0 + step[k] * np.eye(n)[k] for k in range(n)])
    return minimize(fun, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                    options={"initial_simplex": simplex, "xatol": tol, "fatol": tol,
                             "maxiter": maxiter, "maxfev": 2 * maxiter})


def _projected_stage(f: SampleObjective, starts: int, maxiter: int, tol: float, count: _Count,
                     extra=()):
    """Stage 1 for ``f.model``: ``([(objective, params)] of the Nelder-Mead runs, best first,
    (objective, params) of the best candidate with scaled amplitudes)``.

    Nelder-Mead over the shape parameters, ``Rd`` and the amplitudes projected out
    (:meth:`SampleObjective.project`), on the asked objective. Candidates: the model's start,
    ``extra`` (staged starts, full parameter vectors) and a Halton set over the shape parameters,
    ``max(16, 8 starts)`` in all. Runs start from every staged start and from the best ``starts``
    other candidates. The least-squares amplitudes are not the best ones for dE00 where the model
    does not fit the data, so each candidate is also scored with its amplitudes times each of
    ``_AMP_FACTORS`` (``Rd`` re-solved); the best of those is returned as a further start.
    """
    mdl, lay = f.model, f.layout
    space = _Space(lay)
    start = np.array(mdl.start, float)
    first = [start] + [np.asarray(e, float) for e in extra]
    n_halton = max(16, 8 * starts) - len(first)
    shapes = np.tile(start, (len(first) + max(n_halton, 0), 1))
    shapes[:len(first)] = first
    if n_halton > 0:
        u = np.tile(space.to_unit(start), (n_halton, 1))
        u[:, lay.shape] = _halton(n_halton, len(lay.shape))
        shapes[len(first):] = space.values(u)
    ls = f.project(shapes)
    res = f(ls)
    scaled = np.repeat(ls[:, None, :], len(_AMP_FACTORS), axis=1)          # (K, F, P)
    scaled[..., lay.amp] = np.clip(scaled[..., lay.amp] * np.array(_AMP_FACTORS)[None, :, None],
                                   lay.lo[lay.amp], lay.hi[lay.amp])
    scaled = f.project_diffuse(scaled.reshape(-1, len(start)))
    s_scores = f(scaled)
    count.nfev += len(ls) + len(scaled)
    best_scaled = (float(s_scores.min()), scaled[int(np.argmin(s_scores))])

    def params(v):
        p = shapes[:1].copy()
        p[0, lay.shape] = _shape_values(space, lay, v)
        return f.project(p)

    def projected(v):
        return float(f(params(v))[0])

    u_shape = space.to_unit(shapes)[:, lay.shape]
    staged = list(range(1, len(first)))
    others = [k for k in np.argsort(res, kind="stable") if k not in staged][:max(1, starts)]
    ends = []
    for k in staged + others:
        r = count.add(_nm(projected, u_shape[k], 0.05, maxiter, tol))
        ends.append((float(r.fun), params(r.x)[0]))
    ends.sort(key=lambda e: e[0])
    return ends, best_scaled


def _shape_values(space: _Space, lay: _Layout, v) -> np.ndarray:
    """Shape parameters from their unit coordinates ``v``."""
    u = np.zeros(len(lay.lo))
    u[lay.shape] = v
    return space.values(u)[lay.shape]


def _staged_starts(mdl: BRDFModel, f: SampleObjective, maxiter: int, tol: float, count: _Count) -> list:
    """Starts of ``mdl`` from the projected fit of the simpler model of ``_STAGES`` (recursively:
    ct9 from ct7 from ct5); the simpler model's extra parameters from ``_STAGES`` (``m2`` as a
    factor of ``m``). Empty for models without a stage."""
    if mdl.name not in _STAGES:
        return []
    simple_name, extra = _STAGES[mdl.name]
    simple = get_model(simple_name)
    fs = SampleObjective(simple, f.L, f.V, f.xyz, f.white, f.kind, f.radiance)
    prev = _staged_starts(simple, fs, maxiter, tol, count)
    known = dict(zip(simple.parameters, _projected_stage(fs, 1, maxiter, tol, count, prev)[0][0][1]))
    out = []
    for combo in itertools.product(*extra.values()):
        v = dict(zip(mdl.parameters, mdl.start))
        v.update({k: x for k, x in known.items() if k in v})
        for name, x in zip(extra, combo):
            v[name] = x * known["m"] if name == "m2" else x
        p = np.array([v[n] for n in mdl.parameters])
        out.append(np.clip(p, f.layout.lo, f.layout.hi))
    return out


def fit_sample(model, L, V, xyz, white, objective="de00", starts: int = 3, radiance=False,
               maxiter: int | None = None, tol: float = 1e-7) -> FitResult:
    """Fit ``model`` to one sample's measurements (seed 2.4.3, Article V).

    Parameters
    ----------
    model, L, V, xyz, white, objective
        As :class:`SampleObjective` (``model`` may be a registered name).
    starts : int, optional
        How many of the best other candidates (the model's start, a Halton set) stage 1 runs from.
    radiance
        As :class:`SampleObjective`.
    maxiter : int, optional
        Nelder-Mead iterations per run (default ``600 P``).
    tol : float, optional
        Nelder-Mead tolerance.

    Returns
    -------
    result : FitResult
        The fit.

    Raises
    ------
    AppearError
        Fewer than ``P + 1`` geometries.

    Notes
    -----
    Stage 1 (variable projection, see the module docstring): Nelder-Mead over the shape
    parameters, diffuse colour and amplitudes solved by weighted least squares, from the staged
    starts (ct7, ct9) and the best ``starts`` other candidates (the model's start, a Halton set).
    Stage 2: bounded Nelder-Mead over all parameters in the scaled space from the stage-1 optimum
    (and the best candidate with scaled amplitudes, if better), restarted while it improves.
    Both stages minimise the objective asked for, which is the one reported.
    """
    mdl = get_model(model) if isinstance(model, str) else model
    P = mdl.n_parameters
    if len(L) < P + 1:
        raise AppearError(f"{len(L)} geometries are too few to fit {P} parameters of {mdl.name}")
    f = SampleObjective(mdl, L, V, xyz, white, objective, radiance)
    space = _Space(f.layout)
    maxiter = maxiter or 600 * P
    count = _Count()
    staged = _staged_starts(mdl, f, maxiter, tol, count)
    ends, (scaled_score, scaled) = _projected_stage(f, starts, maxiter, tol, count, staged)
    starts_full = [ends[0][1]] + ([scaled] if scaled_score < ends[0][0] else [])
    full = lambda v: float(f(space.to_params(v)))  # noqa: E731
    best = None
    for p0 in starts_full:
        run = None
        for k in range(_POLISH):
            r = count.add(_nm(full, space.to_unit(p0) if run is None else run.x,
                              0.01 if k == 0 else 0.003, maxiter, tol))
            improved = run is None or r.fun < run.fun - max(tol, 1e-6 * abs(run.fun))
            if run is None or r.fun <= run.fun:
                run = r
            if not improved:
                break
        if best is None or run.fun < best.fun:
            best = run
    values = _canonical(mdl, space.to_params(best.x))
    return FitResult(values=values, objective=float(best.fun), iterations=count.nit,
                     evaluations=count.nfev, converged=bool(best.success),
                     de00=f.per_geometry_de00(values), xyz_fit=f.predict(values))


def _canonical(model: BRDFModel, values: np.ndarray) -> np.ndarray:
    """Order two-lobe parameters so that the first lobe is the sharper one (``m <= m2``, ct9)."""
    names = model.parameters
    if "m2" in names:
        i = {n: k for k, n in enumerate(names)}
        if values[i["m"]] > values[i["m2"]]:
            v = values.copy()
            v[[i["ks"], i["m"]]], v[[i["ks2"], i["m2"]]] = values[[i["ks2"], i["m2"]]], values[[i["ks"], i["m"]]]
            return v
    return values


def region_stats(de, regions) -> dict:
    """Mean, median and max of per-geometry values in each region.

    Parameters
    ----------
    de : array_like, shape (n,)
        Values per geometry (e.g. Delta E00).
    regions : array_like, shape (n,)
        Region names (:func:`appear_cli.brdf.geometry.region_of`).

    Returns
    -------
    dict
        ``{"all"|"diffuse"|"near_specular"|"specular": {"mean", "median", "max"} or None}``.
    """
    out = {}
    de = np.asarray(de, float)
    regions = np.asarray(regions)
    for name, mask in (("all", np.ones(len(de), bool)), ("diffuse", regions == "diffuse"),
                       ("near_specular", regions == "near_specular"), ("specular", regions == "specular")):
        v = de[mask]
        out[name] = None if v.size == 0 else {"mean": float(v.mean()), "median": float(np.median(v)),
                                              "max": float(v.max())}
    return out


def fit_table(table, model="ct5", objective="de00", starts: int = 3, radiance=False,
              samples=None, progress=None) -> dict:
    """Fit every sample of a :class:`appear_cli.io.gonio.GonioTable`.

    Parameters
    ----------
    table : GonioTable
        The gonio measurements.
    model : str, optional
        The BRDF model (``ct5`` by default).
    objective : str, optional
        ``"de00"`` (Article V), ``"rmse"`` or ``"log"`` (:data:`OBJECTIVES`).
    starts : int, optional
        As :func:`fit_sample`.
    radiance : bool, optional
        Model XYZ times ``cos(theta_i)``, the seed's form (Article V eq. 1 and 5).
    samples : sequence of str, optional
        Samples to fit (default: all).
    progress : Progress, optional
        Advanced once per sample.

    Returns
    -------
    result : dict
        The fit output (issue #5 and ``docs/INTERFACES.md``): ``model``, ``parameters``,
        ``convention``, ``objective``, ``illuminant``, ``observer``, ``white`` (Y = 1), and per
        sample ``values``, ``objective``, ``iterations``, ``converged``, ``de00`` per region and
        ``xyz_045`` (Y = 100).
    fits : dict
        Sample name -> :class:`FitResult`.

    Raises
    ------
    AppearError
        A sample with too few geometries.
    """
    from appear_cli.brdf.geometry import inplane_vectors

    mdl = get_model(model)
    names = list(table.samples) if samples is None else list(samples)
    regions = table.regions()
    out_samples = {}
    fits = {}
    white = np.asarray(table.white, float)
    for name in names:
        rows = table.rows_of(name)
        if len(rows) < mdl.n_parameters + 1:
            raise AppearError(f"sample {name!r} has {len(rows)} geometries, too few for the "
                              f"{mdl.n_parameters} parameters of {mdl.name}", where=table.source)
        r = fit_sample(mdl, table.L[rows], table.V[rows], table.xyz[rows], white, objective, starts,
                       radiance)
        L45, V45 = inplane_vectors(45.0, 0.0)
        # the model's prediction of the 45:0 measurement (with --radiance: times cos 45)
        xyz045 = 100.0 * mdl.evaluate(r.values, L45, V45, None, white / 100.0) * \
            (np.cos(np.radians(45.0)) if radiance else 1.0)
        entry = {"values": [float(v) for v in r.values], "objective": r.objective,
                 "iterations": r.iterations, "evaluations": r.evaluations, "converged": r.converged,
                 "n_geometries": int(len(rows)), "de00": region_stats(r.de00, regions[rows]),
                 "xyz_045": [float(v) for v in xyz045]}
        m45 = rows[(np.abs(table.theta_i[rows] - 45.0) < 1e-6) & (np.abs(table.theta_r[rows]) < 1e-6)
                   & table.inplane[rows]]
        if len(m45):
            entry["xyz_045_measured"] = [float(v) for v in table.xyz[m45[0]]]
        for key in table.device:
            entry.setdefault("device", {})[key] = float(table.device[key][rows[0]])
        out_samples[name] = entry
        fits[name] = r
        if progress is not None:
            progress.advance()
    result = {
        "format": "appear-brdf-fit", "version": 1, "model": mdl.name,
        "parameters": list(mdl.parameters), "formula": mdl.formula,
        "convention": "guide", "objective": objective, "radiance_form": bool(radiance),
        "illuminant": table.illuminant, "observer": table.observer,
        "white": [float(v) for v in white / 100.0], "starts": int(starts),
        "source": {"file": _basename(table.source), "quantity": table.quantity,
                   "convention": table.convention, "excluded": table.excluded, "notes": table.notes},
        "samples": out_samples,
    }
    return result, fits


def _basename(path) -> str:
    from pathlib import Path

    return Path(str(path)).name
