"""Context of the ``brdf-interp`` kind: XYZ at 45:0 -> BRDF parameters (Articles V and VIII).

A MID profile (Article VII: "a profile can be created that maps the device colours to the
appropriate BRDF parameters using the interpolation-based ... algorithm ... described in
Article V"): the data are XYZ (Y = 1 scale) measured at 45:0, optionally followed by a slope
channel (the slope angle / 90 degrees); A2M0 produces the model's parameters as named
multiplex channels, ready for the brdf-mvis profiles.

* ``calc`` (default): one CalculatorElement runs the Article V algorithm itself
  (``profiles_templates/brdf/article5.calc.j2``: chromaticity sort as stable ranks, growing
  inverse-distance groups, CIEDE2000 per group, the least one, the diffuse scaling), with the
  primaries' constants of the BRDF area's :class:`~appear_cli.brdf.interpolate.Interpolator`.
* ``clut``: a MatrixElement scales XYZ by 1 / white into [0, 1]^3, then a CLutElement sampled
  from the BRDF area's implementation; its largest error against the direct interpolation is
  measured on colours inside the primaries' gamut (random mixtures of their XYZ, fixed seed)
  and written into the profile and the report.
* With slopes (the AIB path of Article VIII, decision in GUIDE.md), before either: calculator
  code adjusting the flat XYZ to the slope, channel-wise through the black and white points,
  ``X_s = K_s + (X_f - K_f)(W_s - K_s)/(W_f - K_f)``, with ``K_s, W_s`` linear in the slope
  angle between the measured slopes (clamped to their range), exactly.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.emit import clut as clutmod
from appear_cli.iccmax.emit.brdf import channel_ranges, mcs_names, read_fit
from appear_cli.iccmax.emit.common import check_format, finite_array, header_context, tail_context

DEFAULT_CLUT_POINTS = 17
SLOPES_FORMAT = "appear-slopes"
SLOPES_VERSIONS = (1,)
CHECK_POINTS = 2000
CHECK_SEED = 20240805
INTERP_ENCODINGS = ("calc", "clut")
#: Measured slopes a profile can hold (calculator temporaries t8.. for their weights).
MAX_KNOTS = 32


def primaries(fit: dict, where: str):
    """The BRDF area's Article V interpolator of a primaries (fit) file.

    Parameters
    ----------
    fit : dict
        The fit file with the primaries in ``samples``.
    where : str
        The file, for messages.

    Returns
    -------
    Interpolator
        :class:`~appear_cli.brdf.interpolate.Interpolator`: ``.names``, ``.xyz`` (Y = 100),
        ``.params``, ``.interpolate``.

    Raises
    ------
    AppearError
        Fewer than two samples or malformed ones.
    """
    from appear_cli.brdf.interpolate import Interpolator

    if not isinstance(fit.get("samples"), dict) or len(fit["samples"]) < 2:
        raise AppearError(f"{where}: brdf-interp needs the fitted primaries in 'samples' "
                          "(8 Neugebauer primaries W, C, M, Y, B, G, R, K, each with 'values' and 'xyz_045')")
    try:
        return Interpolator.from_fit(fit, where=where)
    except AppearError as exc:
        if exc.where:
            raise
        raise AppearError(f"{where}: {exc.message}") from None


def slope_context(slopes: dict, where: str) -> dict:
    """Knots, black/white points (Y = 1) and per-knot calculator code of a slopes file.

    Validated by the BRDF area's :class:`appear_cli.brdf.slope.SlopeAdjustment` (Article VIII).

    Parameters
    ----------
    slopes : dict
        The parsed slopes file.
    where : str
        The file, for messages.

    Returns
    -------
    dict
        ``slopes`` (degrees), ``black`` and ``white`` ((J, 3), Y = 1), ``flat``, ``inv_span``,
        ``hats`` (the calculator code of each knot's weight), ``n`` and ``adjust``.

    Raises
    ------
    AppearError
        A bad slopes file or more than :data:`MAX_KNOTS` slopes.
    """
    from appear_cli.brdf.slope import SlopeAdjustment

    check_format(slopes, (SLOPES_FORMAT,), SLOPES_VERSIONS, where)
    adj = SlopeAdjustment.from_dict(slopes, where=where)
    s = adj.slopes
    J = len(s)
    if J > MAX_KNOTS:
        raise AppearError(f"{where}: {J} slopes; a profile holds at most {MAX_KNOTS}")
    K = finite_array(adj.black, f"{where}: black", (J, 3)) / 100.0
    W = finite_array(adj.white, f"{where}: white", (J, 3)) / 100.0
    f = adj.flat
    hats = []
    for j in range(J):
        if j == 0:
            hats.append(f"{_n(s[1])} tget(3,1) sub {_n(s[1] - s[0])} div 0 max 1 min")
        elif j == J - 1:
            hats.append(f"tget(3,1) {_n(s[j - 1])} sub {_n(s[j] - s[j - 1])} div 0 max 1 min")
        else:
            hats.append(f"tget(3,1) {_n(s[j - 1])} sub {_n(s[j] - s[j - 1])} div "
                        f"{_n(s[j + 1])} tget(3,1) sub {_n(s[j + 1] - s[j])} div min 0 max")
    return {"slopes": s, "black": K, "white": W, "flat": f, "inv_span": 1.0 / (W[f] - K[f]),
            "hats": hats, "n": J, "adjust": adj.adjust}


def _n(x) -> str:
    from appear_cli.iccmax.templates import f32

    return f32(x)


def mixtures(xyz_primaries: np.ndarray, n: int = CHECK_POINTS, seed: int = CHECK_SEED) -> np.ndarray:
    """Random convex mixtures (Dirichlet, fixed seed) of the primaries' XYZ: in-gamut colours.

    Parameters
    ----------
    xyz_primaries : ndarray, shape (K, 3)
        The primaries' XYZ.
    n : int, optional
        Number of mixtures.
    seed : int, optional
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, 3)
        The mixtures, on the scale of ``xyz_primaries``.
    """
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.full(len(xyz_primaries), 0.5), size=n)
    return w @ xyz_primaries


def interp_context(model: dict, options: dict, interpolator=None) -> dict:
    """The template context of a brdf-interp MID profile for a primaries (fit) file.

    Parameters
    ----------
    model : dict
        The BRDF fit file of the primaries.
    options : dict
        Options of :func:`appear_cli.iccmax.emit.make_profile` (``interp_encoding``,
        ``clut_points``, ``slopes``, ``slopes_path``, ``encoding``, ``description``, ``date``,
        ``copyright``).
    interpolator : callable, optional
        ``f(xyz (N, 3), Y = 100) -> params (N, P)`` to sample instead of the Article V
        interpolation (implies the CLUT encoding).

    Returns
    -------
    dict
        The template context, with ``report`` (CLUT errors when sampled).

    Raises
    ------
    AppearError
        A bad fit or slopes file, encoding or grid.
    """
    from appear_cli.iccmax.templates import sig_count

    where = options.get("model_path") or "model"
    brdf, white, fit = read_fit(model, where)
    interp = primaries(fit, where)
    names, xyz_p = interp.names, interp.xyz
    fn = interpolator if interpolator is not None else interp.interpolate
    P = brdf.n_parameters
    encoding = options.get("interp_encoding") or ("clut" if interpolator is not None else "calc")
    if encoding not in INTERP_ENCODINGS:
        raise AppearError(f"brdf-interp encoding {encoding!r}; use one of {', '.join(INTERP_ENCODINGS)}")
    slopes = options.get("slopes")
    sl = slope_context(slopes, options.get("slopes_path") or "slopes") if slopes is not None else None
    channels_in = ["X", "Y", "Z"] + (["slope"] if sl else [])
    mcs_encoding = options.get("encoding") or "raw"
    pnames, lo, hi = channel_ranges(brdf, False)
    channels = mcs_names(pnames, lo, hi, mcs_encoding)
    report = {"model": brdf.name, "primaries": list(names), "encoding": encoding,
              "mcs_encoding": mcs_encoding, "slope_channel": bool(sl), "channels": channels}
    ctx = {"encoding": encoding, "slope": sl, "inv_white": 1.0 / white,
           "prescale": np.diag(1.0 / white), "a5": _a5_context(interp),
           "mcs_encoding": mcs_encoding, "unit_lo": lo, "unit_inv_span": 1.0 / (hi - lo)}
    if encoding == "clut":
        points = int(options.get("clut_points") or DEFAULT_CLUT_POINTS)
        clutmod.check_grid(points, 3, P)

        def unit_fn(unit):
            out = np.asarray(fn(100.0 * unit * white), dtype=float)
            return out.reshape(len(unit), P)

        table = clutmod.sample(unit_fn, points, 3, P)
        check = mixtures(xyz_p)  # Y = 100, in the primaries' gamut
        if sl is not None:        # the AIB inputs: mixtures moved onto random measured-range slopes
            rng = np.random.default_rng(CHECK_SEED + 1)
            check = sl["adjust"](check, rng.uniform(sl["slopes"][0], sl["slopes"][-1], len(check)))
        direct = np.asarray(fn(check), dtype=float).reshape(len(check), P)
        via = clutmod.interpolate(table, points, check / (100.0 * white))
        err = np.abs(via - direct)
        scale = np.maximum(np.abs(direct).max(axis=0), 1e-12)
        if mcs_encoding == "unit":
            table = (table - lo) / (hi - lo)
        ctx.update(grid=[points] * 3, table=table, max_error=err.max(axis=0), n_check=len(check))
        report.update(clut_points=points, clut_max_error=[float(e) for e in err.max(axis=0)],
                      clut_max_relative_error=[float(e) for e in (err.max(axis=0) / scale)],
                      clut_check_points=int(len(check)))
        how = (f"CLUT {points}^3 sampled from it, max |error| per parameter "
               f"{', '.join(f'{e:.3g}' for e in err.max(axis=0))}")
    else:
        how = "the algorithm itself in a calculator element (exact up to float32)"
    desc = options.get("description") or (
        f"MID: XYZ at 0:45 (Y = 1){' and slope (degrees)' if sl else ''} to the {P} parameters of "
        f"BRDF model {brdf.name} by the Article V interpolation of {len(names)} primaries "
        f"({', '.join(names)}){'; slope-adjusted first (Article VIII, AIB)' if sl else ''}; {how}")
    return {
        "header": header_context("mid ", "XYZ " if not sl else sig_count("nc", 4), "", white,
                                 options["date"], mcs=sig_count("mc", P)),
        "description": desc, "n_in": len(channels_in), "n_out": P, "channels": channels,
        "inputs": channels_in, "tail": tail_context(white, options["copyright"]), "report": report,
        **ctx,
    }


def _a5_context(interp) -> dict:
    """Constants of the Article V program: the primaries in the interpolator's order."""
    white = np.asarray(interp.white, dtype=float)  # Y = 100, the Lab reference
    return {"names": list(interp.names), "xyz": interp.xyz, "params": interp.params,
            "chroma": interp._chroma, "white_chroma": white / white.sum(), "inv_white": 1.0 / white,
            "p": float(interp.p), "mu": float(interp.mu), "P": int(interp.params.shape[1]),
            "diffuse": list(interp.model.diffuse)}
