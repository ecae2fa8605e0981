"""Fitting BRDF models to gonio measurements (seed 2.4.3; Article V, "Method"; Article VI).

Per sample: bounded Nelder-Mead (scipy) over the model's parameters, restarted from several
deterministic starts, minimising one of

* ``de00`` (default, Article V): mean CIEDE2000 between measured and model XYZ over all measured
  geometries, CIELAB relative to the diffuse white (the perfect diffuser under the table's
  illuminant and observer; L* may exceed 100 near the specular peak);
* ``rmse``: root mean square XYZ difference (Y = 100 scale);
* ``log``: root mean square difference of ``log(1 + XYZ)``.

Model XYZ (Y = 100) is ``100 * rf`` with the light white ``W = white / 100``; with
``radiance=True`` it is ``100 * cos(theta_i) * rf``, the seed's form (Article V eq. 1 and 5 carry
``I_i cos theta_i``), offered to reproduce the seed's numbers.

Search: parameters are mapped to [0, 1] within their bounds (log scale for ``m``, ``m2``,
``alpha`` and ``n``); candidate starts are a Halton set over the specular parameters with the
diffuse colour ``Rd`` solved by least squares on the diffuse geometries (the models are affine in
``Rd``); the best ``starts`` candidates (by the objective) start a bounded Nelder-Mead each, and
the best result is polished by one more Nelder-Mead from its end point. All deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from appear_cli.brdf.models import BRDFModel, geometry, get_model
from appear_cli.errors import AppearError

OBJECTIVES = ("de00", "rmse", "log")
_LOG_PARAMS = ("alpha", "n", "m", "m2")
_POLISH = 4  # at most this many polishing restarts


@dataclass
class FitResult:
    """One sample's fit."""

    values: np.ndarray
    objective: float
    iterations: int
    evaluations: int
    converged: bool
    de00: np.ndarray          # per geometry
    xyz_fit: np.ndarray       # (n, 3) model XYZ at the measured geometries (Y = 100)


class _Space:
    """Bounds <-> unit cube mapping (log scale for exponents)."""

    def __init__(self, model: BRDFModel):
        lo = np.array([b[0] for b in model.bounds], float)
        hi = np.array([b[1] for b in model.bounds], float)
        self.log = np.array([n in _LOG_PARAMS and lo_ > 0 for n, lo_ in zip(model.parameters, lo)])
        self.lo = np.where(self.log, np.log(np.where(self.log, lo, 1.0)), lo)
        self.hi = np.where(self.log, np.log(np.where(self.log, hi, 1.0)), hi)

    def to_params(self, u):
        v = self.lo + np.clip(u, 0.0, 1.0) * (self.hi - self.lo)
        return np.where(self.log, np.exp(v), v)

    def to_unit(self, p):
        v = np.where(self.log, np.log(np.maximum(p, 1e-300)), p)
        return np.clip((v - self.lo) / (self.hi - self.lo), 0.0, 1.0)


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


class SampleObjective:
    """The objective of one sample: model, geometry and measured XYZ fixed, vectorised over params."""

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
        self.scale = 100.0 * (self.L[:, 2] if radiance else np.ones(len(self.L)))
        self._geometry = geometry(self.L, self.V)
        self._wxy = colour.XYZ_to_xy(self.white)
        self._lab_ref = self._lab(self.xyz)
        self._log_ref = np.log1p(np.maximum(self.xyz, 0.0))
        self._rd_weight = 1.0 / (1.0 + np.maximum(self.xyz, 0.0)) ** 2

    def _lab(self, xyz):
        import colour

        return colour.XYZ_to_Lab(xyz / self.white[1], self._wxy)

    def predict(self, params) -> np.ndarray:
        """Model XYZ (Y = 100) at the sample's geometries, ``(..., n, 3)`` for params ``(..., P)``."""
        p = np.asarray(params, float)[..., None, :]
        return self.model.evaluate_geometry(p, self._geometry, self.W) * self.scale[:, None]

    def per_geometry_de00(self, params) -> np.ndarray:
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

    def solve_rd(self, params) -> np.ndarray:
        """Weighted least-squares ``Rd`` for given other parameters (the models are affine in ``Rd``).

        Weights ``1 / (1 + XYZ_measured)^2`` per value: relative errors, so the specular peak
        does not dominate.
        """
        p = np.array(params, float)
        p0 = p.copy()
        p0[..., :3] = 0.0
        b = self.predict(p0)                                     # specular part
        p1 = p0.copy()
        p1[..., :3] = 1.0
        a = self.predict(p1) - b                                 # diffuse weight per geometry
        w = self._rd_weight
        num = (w * a * (self.xyz - b)).sum(-2)
        den = (w * a * a).sum(-2)
        rd = num / np.where(den > 0, den, 1.0)
        lo = np.array([bd[0] for bd in self.model.bounds[:3]])
        hi = np.array([bd[1] for bd in self.model.bounds[:3]])
        return np.clip(rd, lo, hi)


def fit_sample(model, L, V, xyz, white, objective="de00", starts: int = 3, radiance=False,
               maxiter: int | None = None, tol: float = 1e-7) -> FitResult:
    """Fit ``model`` to one sample's measurements (``xyz (n, 3)``, Y = 100; ``white`` Y = 100).

    Stage 1 (variable projection): Nelder-Mead over the specular parameters only, ``Rd`` solved
    for each by weighted least squares, from the best ``starts`` of a Halton candidate set.
    Stage 2: bounded Nelder-Mead over all parameters from the stage-1 optimum, restarted while it
    improves. The objective minimised in stage 2, and reported, is the one asked for.
    """
    from scipy.optimize import minimize

    mdl = get_model(model) if isinstance(model, str) else model
    P = mdl.n_parameters
    if len(L) < P + 1:
        raise AppearError(f"{len(L)} geometries are too few to fit {P} parameters of {mdl.name}")
    f = SampleObjective(mdl, L, V, xyz, white, objective, radiance)
    space = _Space(mdl)
    maxiter = maxiter or 600 * P
    nfev = nit = 0

    def with_rd(u_spec):
        u_spec = np.atleast_2d(u_spec)
        p = space.to_params(np.hstack([np.full((len(u_spec), 3), 0.5), u_spec]))
        p[:, :3] = f.solve_rd(p)
        return p

    def nm(fun, u0, step_scale):
        n = len(u0)
        near = np.minimum(u0, 1.0 - u0)
        step = np.where(near < 2 * step_scale, np.maximum(0.5 * near, 1e-5), step_scale)
        step = step * np.where(u0 > 0.5, -1.0, 1.0)
        simplex = np.vstack([u0] + [u0 + step[k] * np.eye(n)[k] for k in range(n)])
        return minimize(fun, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                        options={"initial_simplex": simplex, "xatol": tol, "fatol": tol,
                                 "maxiter": maxiter, "maxfev": 2 * maxiter})

    # stage 1: candidates over the specular parameters, Rd projected out
    n_cand = max(16, 8 * starts)
    u_spec = np.vstack([space.to_unit(np.array(mdl.start))[3:], _halton(n_cand - 1, P - 3)])
    scores = f(with_rd(u_spec))
    nfev += n_cand
    best1 = None
    for k in np.argsort(scores, kind="stable")[:max(1, starts)]:
        r = nm(lambda u: float(f(with_rd(u))[0]), u_spec[k], 0.05)
        nfev += r.nfev
        nit += r.nit
        if best1 is None or r.fun < best1.fun:
            best1 = r
    u = space.to_unit(with_rd(best1.x)[0])
    # stage 2: all parameters, restarted while that improves (Nelder-Mead stalls in valleys);
    # for models with more than two specular parameters (ct7, ct9) a restart alternates with a
    # projected run from the current specular parameters, which follows the Rd-ks valley
    full = lambda v: float(f(space.to_params(v)))  # noqa: E731
    best = None
    for k in range(_POLISH):
        start = u if best is None else best.x
        if k > 0 and P > 5:
            r1 = nm(lambda v: float(f(with_rd(v))[0]), best.x[3:], 0.005)
            nfev += r1.nfev
            nit += r1.nit
            if r1.fun < best.fun:
                start = space.to_unit(with_rd(r1.x)[0])
        r = nm(full, start, 0.02 if k == 0 else 0.005)
        nfev += r.nfev
        nit += r.nit
        improved = best is None or r.fun < best.fun - max(tol, 1e-6 * abs(best.fun))
        if best is None or r.fun <= best.fun:
            best = r
        if not improved:
            break
    values = _canonical(mdl, space.to_params(best.x))
    return FitResult(values=values, objective=float(best.fun), iterations=int(nit),
                     evaluations=int(nfev), converged=bool(best.success),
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
    """``{"all"|"diffuse"|"near_specular"|"specular": {"mean", "median", "max"} or None}``."""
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
    """Fit every sample of a :class:`appear_cli.io.gonio.GonioTable`: ``(fit-output dict, {name: FitResult})``.

    The output follows issue #5 and ``docs/INTERFACES.md``: ``model``, ``parameters``,
    ``convention``, ``objective``, ``illuminant``, ``observer``, ``white`` (Y = 1), and per sample
    ``values``, ``objective``, ``iterations``, ``converged``, ``de00`` per region and ``xyz_045``.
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
