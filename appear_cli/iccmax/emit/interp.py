"""Context of the ``brdf-interp`` kind: XYZ at 0:45 -> BRDF parameters (Articles V and VIII).

A MID profile (Article VII: "a profile can be created that maps the device colours to the
appropriate BRDF parameters using the interpolation-based ... algorithm ... described in
Article V"): the data are XYZ (Y = 1 scale) measured at 0:45, optionally followed by a slope
channel (degrees); A2M0 produces the model's parameters as named multiplex channels, ready
for the brdf-mvis profiles.

* Without slopes: a MatrixElement scales XYZ by 1 / white into [0, 1]^3, then a CLutElement
  sampled from the Article V interpolation of the 8 primaries (the BRDF area's
  implementation, run on every node) gives the parameters.
* With slopes (the AIB path of Article VIII, decision in GUIDE.md): a CalculatorElement first
  adjusts the flat XYZ to the slope, channel-wise through the black and white points,
  ``X_s = K_s + (X_f - K_f)(W_s - K_s)/(W_f - K_f)``, with ``K_s, W_s`` interpolated linearly in
  the slope angle between the measured slopes (clamped to their range), exactly, in the
  calculator; then the same CLUT.

The CLUT's largest error against the direct interpolation is measured on colours inside the
primaries' gamut (random mixtures of their XYZ, fixed seed) and written into the profile.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.emit import clut as clutmod
from appear_cli.iccmax.emit.brdf import read_fit
from appear_cli.iccmax.emit.common import check_format, finite_array, header_context, tail_context

DEFAULT_CLUT_POINTS = 17
SLOPES_FORMAT = "appear-slopes"
SLOPES_VERSIONS = (1,)
CHECK_POINTS = 2000
CHECK_SEED = 20240805


def primaries(fit: dict, where: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    """``(names, xyz_045 (k, 3) on Y = 100, parameters (k, P))`` of the primaries file."""
    samples = fit.get("samples")
    if not isinstance(samples, dict) or len(samples) < 2:
        raise AppearError(f"{where}: brdf-interp needs the fitted primaries in 'samples' "
                          "(8 Neugebauer primaries W, C, M, Y, R, G, B, K)")
    names = sorted(samples)
    xyz, par = [], []
    for n in names:
        s = samples[n]
        if not isinstance(s, dict) or "values" not in s or "xyz_045" not in s:
            raise AppearError(f"{where}: sample {n!r} lacks 'values' or 'xyz_045'")
        xyz.append(finite_array(s["xyz_045"], f"{where}: sample {n!r} xyz_045", (3,)))
        par.append(finite_array(s["values"], f"{where}: sample {n!r} values", (None,)))
    lengths = {len(p) for p in par}
    if len(lengths) != 1:
        raise AppearError(f"{where}: samples have different numbers of parameters {sorted(lengths)}")
    return names, np.array(xyz), np.array(par)


def default_interpolator(fit: dict):
    """``f(xyz (k, 3), Y = 100) -> parameters (k, P)``: the BRDF area's Article V algorithm."""
    try:
        from appear_cli.brdf import interpolate as interp_mod
    except ImportError:
        raise AppearError("brdf-interp needs appear_cli.brdf.interpolate (the Article V algorithm), "
                          "which is not available") from None
    for name in ("interpolator", "make_interpolator"):
        if hasattr(interp_mod, name):
            return getattr(interp_mod, name)(fit)
    if hasattr(interp_mod, "interpolate_parameters"):
        return lambda xyz: interp_mod.interpolate_parameters(fit, xyz)
    raise AppearError("appear_cli.brdf.interpolate offers no interpolator for a primaries file")


def slope_context(slopes: dict, where: str) -> dict:
    """Knots, black/white points (Y = 1) and per-knot calculator code of a slopes file."""
    check_format(slopes, (SLOPES_FORMAT,), SLOPES_VERSIONS, where)
    s = finite_array(slopes.get("slopes_deg"), f"{where}: slopes_deg", (None,))
    J = len(s)
    if J < 2 or J > 32 or np.any(np.diff(s) <= 0):
        raise AppearError(f"{where}: slopes_deg must hold 2 to 32 increasing angles")
    K = finite_array(slopes.get("black"), f"{where}: black", (J, 3)) / 100.0
    W = finite_array(slopes.get("white"), f"{where}: white", (J, 3)) / 100.0
    flat = np.flatnonzero(np.abs(s) < 1e-9)
    if len(flat) != 1:
        raise AppearError(f"{where}: slopes_deg must include 0 (the flat measurement)")
    f = int(flat[0])
    span = W[f] - K[f]
    if np.any(np.abs(span) < 1e-9):
        raise AppearError(f"{where}: flat white and black have equal X, Y or Z")
    hats = []
    for j in range(J):
        if j == 0:
            hats.append(f"{_n(s[1])} tget(3,1) sub {_n(s[1] - s[0])} div 0 max 1 min")
        elif j == J - 1:
            hats.append(f"tget(3,1) {_n(s[j - 1])} sub {_n(s[j] - s[j - 1])} div 0 max 1 min")
        else:
            hats.append(f"tget(3,1) {_n(s[j - 1])} sub {_n(s[j] - s[j - 1])} div "
                        f"{_n(s[j + 1])} tget(3,1) sub {_n(s[j + 1] - s[j])} div min 0 max")
    return {"slopes": s, "black": K, "white": W, "flat": f, "inv_span": 1.0 / span,
            "hats": hats, "n": J}


def _n(x) -> str:
    from appear_cli.iccmax.templates import f32

    return f32(x)


def adjust_to_slope(xyz, slope_deg, sl: dict) -> np.ndarray:
    """The slope adjustment the profile computes, in numpy (GUIDE.md, Article VIII)."""
    xyz = np.asarray(xyz, dtype=float)
    s = np.clip(np.asarray(slope_deg, dtype=float), sl["slopes"][0], sl["slopes"][-1])
    Ks = np.stack([np.interp(s, sl["slopes"], sl["black"][:, c]) for c in range(3)], axis=-1)
    Ws = np.stack([np.interp(s, sl["slopes"], sl["white"][:, c]) for c in range(3)], axis=-1)
    f = sl["flat"]
    return Ks + (xyz - sl["black"][f]) * (Ws - Ks) * sl["inv_span"]


def mixtures(xyz_primaries: np.ndarray, n: int = CHECK_POINTS, seed: int = CHECK_SEED) -> np.ndarray:
    """Random convex mixtures (Dirichlet, fixed seed) of the primaries' XYZ: in-gamut colours."""
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.full(len(xyz_primaries), 0.5), size=n)
    return w @ xyz_primaries


def interp_context(model: dict, options: dict, interpolator=None) -> dict:
    """The template context of a brdf-interp MID profile for a primaries (fit) file."""
    from appear_cli.iccmax.templates import sig_count

    where = options.get("model_path") or "model"
    brdf, white, fit = read_fit(model, where)
    names, xyz_p, par_p = primaries(fit, where)
    if par_p.shape[1] != brdf.n_parameters:
        raise AppearError(f"{where}: samples have {par_p.shape[1]} values, model {brdf.name} has "
                          f"{brdf.n_parameters} parameters")
    fn = interpolator if interpolator is not None else default_interpolator(fit)
    P = brdf.n_parameters
    points = int(options.get("clut_points") or DEFAULT_CLUT_POINTS)
    clutmod.check_grid(points, 3, P)

    def unit_fn(unit):
        out = np.asarray(fn(100.0 * unit * white), dtype=float)
        return out.reshape(len(unit), P)

    table = clutmod.sample(unit_fn, points, 3, P)
    check = mixtures(xyz_p)  # Y = 100
    direct = np.asarray(fn(check), dtype=float).reshape(len(check), P)
    via = clutmod.interpolate(table, points, check / (100.0 * white))
    err = np.abs(via - direct)
    scale = np.maximum(np.abs(direct).max(axis=0), 1e-12)
    slopes = options.get("slopes")
    sl = slope_context(slopes, options.get("slopes_path") or "slopes") if slopes is not None else None
    channels_in = ["X", "Y", "Z"] + (["slope"] if sl else [])
    desc = options.get("description") or (
        f"MID: XYZ at 0:45 (Y = 1){' and slope (degrees)' if sl else ''} to the {P} parameters of "
        f"BRDF model {brdf.name} by the Article V interpolation of {len(names)} primaries "
        f"({', '.join(names)}){'; slope-adjusted first (Article VIII, AIB)' if sl else ''}; "
        f"CLUT {points}^3, max |error| per parameter {', '.join(f'{e:.3g}' for e in err.max(axis=0))}")
    report = {"model": brdf.name, "primaries": names, "clut_points": points,
              "clut_max_error": [float(e) for e in err.max(axis=0)],
              "clut_max_relative_error": [float(e) for e in (err.max(axis=0) / scale)],
              "clut_check_points": int(len(check)), "slope_channel": bool(sl),
              "channels": list(brdf.parameters)}
    return {
        "header": header_context("mid ", "XYZ " if not sl else sig_count("nc", 4), "", white,
                                 options["date"], mcs=sig_count("mc", P)),
        "description": desc, "n_in": len(channels_in), "n_out": P, "channels": list(brdf.parameters),
        "inputs": channels_in, "prescale": np.diag(1.0 / white), "inv_white": 1.0 / white,
        "grid": [points] * 3, "table": table, "max_error": err.max(axis=0), "n_check": len(check),
        "slope": sl, "tail": tail_context(white, options["copyright"]), "report": report,
    }
