"""Context of the ``spectral`` profile kind (the seed's Listings B.1 and B.2, Article II).

The data colour space is the reflectance on the model's grid (``ncNNNN``), the PCS is XYZ:

* ``A2B3`` reflectance -> XYZ (Y = 1): the ASTM E308 weighting matrix of the estimation
  illuminant and observer (``appear_cli.colorimetry.weighting_matrix``) divided by 100;
* ``B2A3`` XYZ (Y = 1) -> reflectance: the estimator's ``export()``:
  ``affine`` ``R = B (s XYZ) + b`` (eq. 2.4-2.8: pi, wiener, pca) as one MatrixElement with
  ``s B`` and offset ``b``; ``polynomial`` ``R = M terms(s XYZ)`` (Table 2.1, eq. 2.1-2.3:
  poly2, poly3) as a calculator whose macro pushes the terms of the Y = 1 values, with the
  scale folded into the matrix (term of degree k times ``s**k``), so that no number in the
  program is larger than it needs to be in float32; ``function`` (wpi, wpca, burns, waypoint,
  eq. 2.9 and the training-free methods) as a CLUT over ``XYZ / white`` sampled from
  ``predict``, with its largest error against ``predict`` measured and written into the profile.
"""

from __future__ import annotations

import re

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.emit import clut as clutmod
from appear_cli.iccmax.emit.common import check_format, finite_array, header_context, tail_context

MODEL_FORMAT = "appear-spectral-model"
MODEL_VERSIONS = (1,)

#: CLUT points per input for function-kind estimators (17^3 nodes).
DEFAULT_CLUT_POINTS = 17

#: How many realisable colours check the CLUT against the estimator (fixed seed, reported).
CHECK_POINTS = 2000
CHECK_SEED = 20240801

_TERM = re.compile(r"([XYZ])(?:\^?(\d+))?")
_AXIS = {"X": 0, "Y": 1, "Z": 2}

_CIE_NAMES = {"D50": ("Illuminant D50", 5000.0), "D65": ("Illuminant D65", 6500.0),
              "A": ("Illuminant A", 2856.0), "FL11": ("Illuminant F11", 4000.0),
              "F11": ("Illuminant F11", 4000.0), "E": ("Illuminant E", 5455.0)}
_OBSERVER_NAMES = {"2": "CIE 1931 standard colorimetric observer",
                   "10": "CIE 1964 standard colorimetric observer"}


def parse_term(term: str) -> tuple[int, int, int]:
    """Exponents of X, Y, Z in a polynomial term.

    ``"1"``, ``"X"``, ``"XY"``, ``"X2Y"``, ``"X^2Y"``, ``"XXY"`` and ``"X*X*Y"`` are all understood.

    Parameters
    ----------
    term : str
        The term.

    Returns
    -------
    tuple of int
        ``(exponent of X, of Y, of Z)``.

    Raises
    ------
    AppearError
        Not a product of X, Y, Z powers.

    Examples
    --------
    >>> parse_term("X2Y"), parse_term("XXY"), parse_term("1")
    ((2, 1, 0), (2, 1, 0), (0, 0, 0))
    """
    text = str(term).replace("*", "").replace(" ", "").upper()
    if text in ("1", ""):
        return (0, 0, 0)
    exps = [0, 0, 0]
    pos = 0
    for match in _TERM.finditer(text):
        if match.start() != pos:
            break
        exps[_AXIS[match.group(1)]] += int(match.group(2) or 1)
        pos = match.end()
    if pos != len(text):
        raise AppearError(f"polynomial term {term!r}: expected a product of X, Y, Z powers, e.g. X2Y")
    return tuple(exps)


def term_code(exps: tuple[int, int, int]) -> str:
    """Calculator code pushing one term from temporaries t0..t2 (products, no pow).

    Parameters
    ----------
    exps : tuple of int
        Exponents of X, Y, Z (:func:`parse_term`).

    Returns
    -------
    str
        The code, e.g. ``"tget(0,1) tget(0,1) tget(1,1) prod(3)"``.
    """
    factors = [f"tget({axis},1)" for axis in range(3) for _ in range(exps[axis])]
    if not factors:
        return "1"
    if len(factors) == 1:
        return factors[0]
    return " ".join(factors) + f" prod({len(factors)})"


def polynomial_terms(xyz, terms) -> np.ndarray:
    """The polynomial expansion of XYZ in the order of ``terms`` (Table 2.1).

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        Tristimulus values (the terms are of the same scale).
    terms : sequence of str
        Term names (:func:`parse_term`).

    Returns
    -------
    ndarray, shape (..., n_terms)
        The terms.
    """
    xyz = np.asarray(xyz, dtype=float)
    cols = []
    for t in terms:
        e = parse_term(t)
        cols.append(xyz[..., 0] ** e[0] * xyz[..., 1] ** e[1] * xyz[..., 2] ** e[2])
    return np.stack(cols, axis=-1)


def b2a_context(export: dict, n_bands: int, white, predict=None,
                clut_points: int = DEFAULT_CLUT_POINTS, where: str = "model",
                grid=None, weights=None) -> dict:
    """The B2A3 encoding of an estimator's ``export()`` (see the module docstring).

    Parameters
    ----------
    export : dict
        :meth:`~appear_cli.spectral.base.Estimator.export`: ``affine``, ``polynomial`` or
        ``function``.
    n_bands : int
        Number of wavelengths.
    white : array_like, shape (3,)
        The estimation white, Y = 1.
    predict : callable
        ``predict(xyz (N, 3), Y = 100) -> reflectance (N, n_bands)``.
        Needed by the ``function`` kind.
    clut_points : int, optional
        CLUT grid points per input (``function`` kind).
    where : str, optional
        The model file, for messages.
    grid : Grid, optional
        The wavelength grid (to measure the CLUT error).
    weights : ndarray, shape (n_bands, 3), optional
        The weighting matrix, Y = 100 (to measure the CLUT error).

    Returns
    -------
    dict
        ``kind`` and its values: ``matrix`` and ``offset`` (affine, seed eq. 2.4-2.8), ``matrix``,
        ``terms``, ``macro_name`` and ``term_code`` (polynomial, Table 2.1), or
        :func:`clut_context` (function).

    Raises
    ------
    AppearError
        Another kind, or malformed matrices or terms.
    """
    kind = export.get("kind") if isinstance(export, dict) else None
    scale = float(export.get("xyz_scale", 100)) if isinstance(export, dict) else 100.0
    if kind == "affine":
        B = finite_array(export.get("matrix"), f"{where}: affine matrix", (n_bands, 3))
        b = finite_array(export.get("offset", np.zeros(n_bands)), f"{where}: affine offset", (n_bands,))
        return {"kind": "affine", "matrix": B * scale, "offset": b}
    if kind == "polynomial":
        terms = export.get("terms")
        if not isinstance(terms, list) or not terms:
            raise AppearError(f"{where}: polynomial export without its list of terms")
        M = finite_array(export.get("matrix"), f"{where}: polynomial matrix", (n_bands, len(terms)))
        exps = [parse_term(t) for t in terms]
        degree = np.array([sum(e) for e in exps], dtype=float)
        order = int(export.get("order", int(degree.max())))
        return {"kind": "polynomial", "matrix": M * scale ** degree[None, :], "terms": list(terms),
                "macro_name": f"Poly{order}Expansion",
                "term_code": [(term_code(e), t) for e, t in zip(exps, terms)]}
    if kind == "function":
        if predict is None:
            raise AppearError(f"{where}: a function-kind estimator needs its predict() to be sampled")
        return clut_context(predict, n_bands, white, clut_points, grid, weights)
    raise AppearError(f"{where}: estimator export of kind {kind!r}; expected affine, polynomial or function")


def check_colours(grid, n: int = CHECK_POINTS, seed: int = CHECK_SEED) -> np.ndarray:
    """Smooth, realisable test reflectances, from a fixed seed: the colours the CLUT error is measured on.

    Random low-order cosine series through a logistic.

    Parameters
    ----------
    grid : Grid
        The wavelength grid.
    n : int, optional
        Number of reflectances.
    seed : int, optional
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, grid.n)
        Reflectances in (0, 1).
    """
    rng = np.random.default_rng(seed)
    t = (grid.wavelengths - grid.start) / max(grid.stop - grid.start, 1e-9)
    basis = np.stack([np.cos(np.pi * k * t) for k in range(5)], axis=0)
    coef = rng.normal(0.0, 1.5, size=(n, 5))
    return 1.0 / (1.0 + np.exp(-(coef @ basis)))


def _predict_filled(predict, xyz100, white100, steps: int = 12):
    """``predict`` at XYZ (Y = 100) rows, with rows where it is not finite (colours no
    reflectance reaches, such as X = Y = 0 < Z, where log-space methods fail) replaced by the
    estimate at the nearest finite point on the line to the neutral of the same Y (bisection on
    the mixing fraction, ``steps`` halvings), or, where even the neutral is not finite, by the
    flat spectrum of that luminance. Returns ``(R, number of rows filled)``."""
    R = np.asarray(predict(xyz100), dtype=float)
    bad = ~np.all(np.isfinite(R), axis=1)
    if not bad.any():
        return R, 0
    x = xyz100[bad]
    neutral = np.maximum(x[:, 1:2], 1e-3 * white100[1]) / white100[1] * white100
    lo = np.zeros(len(x))           # not finite at lo (t = 0 is the colour itself)
    hi = np.ones(len(x))            # the neutral, assumed finite
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        r = np.asarray(predict((1 - mid)[:, None] * x + mid[:, None] * neutral), dtype=float)
        ok = np.all(np.isfinite(r), axis=1)
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    r = np.asarray(predict((1 - hi)[:, None] * x + hi[:, None] * neutral), dtype=float)
    still = ~np.all(np.isfinite(r), axis=1)
    if still.any():   # the neutral itself unreachable: the flat spectrum of that luminance
        r[still] = (neutral[still, 1:2] / white100[1]) * np.ones((1, R.shape[1]))
    R[bad] = r
    return R, int(bad.sum())


def clut_context(predict, n_bands: int, white, points: int, grid=None, weights=None) -> dict:
    """CLUT over ``XYZ / white`` in [0, 1]^3 sampled from ``predict(XYZ on Y = 100)``.

    Nodes the estimator cannot reach (not finite) take the estimate at the nearest finite
    point towards the neutral of the same luminance; their count is reported.

    Parameters
    ----------
    predict : callable
        ``predict(xyz (N, 3), Y = 100) -> reflectance (N, n_bands)``.
    n_bands : int
        Number of wavelengths.
    white : array_like, shape (3,)
        The estimation white, Y = 1.
    points : int
        Grid points per input.
    grid : Grid, optional
        With ``weights``: measure the CLUT's error against ``predict`` on :func:`check_colours`.
    weights : ndarray, shape (n_bands, 3), optional
        The weighting matrix, Y = 100.

    Returns
    -------
    dict
        ``kind="clut"``, ``grid``, ``table``, ``prescale``, the error statistics (NaN when not
        measured), ``n_check`` and ``filled``.
    """
    white = np.asarray(white, dtype=float)
    clutmod.check_grid(points, 3, n_bands)
    filled = [0]

    def fn(unit):
        R, k = _predict_filled(predict, 100.0 * unit * white, 100.0 * white)
        filled[0] += k
        return R.reshape(len(unit), n_bands)

    table = clutmod.sample(fn, points, 3, n_bands)
    ctx = {"kind": "clut", "grid": [int(points)] * 3, "table": table,
           "prescale": np.diag(1.0 / white), "max_error": float("nan"), "max_rmse": float("nan"),
           "median_error": float("nan"), "p95_error": float("nan"), "n_check": 0,
           "filled": filled[0]}
    if grid is not None and weights is not None:
        R = check_colours(grid)
        xyz = R @ weights  # Y = 100
        unit = xyz / (100.0 * white)
        direct = np.asarray(predict(xyz), dtype=float)
        keep = np.all(np.isfinite(direct), axis=1)
        via = clutmod.interpolate(table, points, unit[keep])
        err = np.abs(via - direct[keep])
        per = err.max(axis=1)
        ctx.update(max_error=float(err.max()), max_rmse=float(np.sqrt((err ** 2).mean(axis=1)).max()),
                   median_error=float(np.median(per)), p95_error=float(np.percentile(per, 95)),
                   n_check=int(keep.sum()))
    return ctx


def svc_context(grid, illuminant, observer: str) -> dict:
    """spectralViewingConditions values: CMFs and SPD on ``grid``, names, CCT, white (Y = 1).

    Parameters
    ----------
    grid : Grid
        The wavelength grid.
    illuminant : str or Illuminant
        The estimation illuminant.
    observer : str
        ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    dict
        ``observer_name``, ``white``, ``start``, ``end``, ``steps``, ``cmfs`` (3, n), ``spd`` (n,),
        ``illuminant_name`` and ``cct`` (K; McCamy for a custom illuminant).
    """
    import colour

    from appear_cli.colorimetry import OBSERVERS, get_illuminant, observer_name, white_xyz

    obs = observer_name(observer)
    ill = get_illuminant(illuminant)
    wl = grid.wavelengths
    cmfs = colour.MSDS_CMFS[OBSERVERS[obs]]
    cmf_rows = np.stack([np.interp(wl, cmfs.wavelengths, cmfs.values[:, i]) for i in range(3)])
    spd = np.interp(wl, np.arange(360, 781, dtype=float), ill.values)
    white = white_xyz(ill, obs, grid) / 100.0
    key = str(ill.name).strip().upper().replace(" ", "")
    if key in _CIE_NAMES:
        name, cct = _CIE_NAMES[key]
    else:
        name = f"Custom illuminant {ill.name}"
        cct = float(colour.temperature.xy_to_CCT(colour.XYZ_to_xy(white), method="McCamy 1992"))
    return {"observer_name": _OBSERVER_NAMES[obs], "white": white, "start": grid.start,
            "end": grid.stop, "steps": grid.n, "cmfs": cmf_rows, "spd": spd,
            "illuminant_name": name, "cct": cct}


def model_estimator(model: dict, options: dict, estimator=None):
    """The estimator of a spectral model file (``appear fit-spectral``), checked.

    Checks its format and keys, and the estimator it loads (or the one given); errors name the
    file.

    Parameters
    ----------
    model : dict
        The model file.
    options : dict
        Emission options (``model_path`` is named in errors).
    estimator : Estimator, optional
        The estimator, when already loaded.

    Returns
    -------
    where : str
        The file's name for messages.
    estimator : Estimator
        The estimator.

    Raises
    ------
    AppearError
        Another format or version, a missing key, or bad data.
    """
    where = options.get("model_path") or "model"
    check_format(model, (MODEL_FORMAT,), MODEL_VERSIONS, where)
    for key in ("grid", "illuminant", "observer", "method", "data"):
        if key not in model:
            raise AppearError(f"{where}: missing '{key}'")
    if estimator is None:
        from appear_cli.spectral import load_estimator

        try:
            estimator = load_estimator(model)
        except AppearError as exc:
            raise AppearError(f"{where}: {exc.message}") from None
    return where, estimator


def spectral_context(model: dict, options: dict, estimator=None) -> dict:
    """The template context of a spectral profile for a model file (``appear fit-spectral``).

    Parameters
    ----------
    model : dict
        The spectral model file.
    options : dict
        Options of :func:`appear_cli.iccmax.emit.make_profile`.
    estimator : Estimator, optional
        The estimator, when already loaded from ``model``.

    Returns
    -------
    dict
        The template context (Listings B.1, B.2), with ``report``.
    """
    from appear_cli.iccmax.templates import sig_count

    where, estimator = model_estimator(model, options, estimator)
    grid = estimator.grid
    W = np.asarray(estimator.A, dtype=float)  # (n, 3) weighting matrix, Y = 100
    white = W.sum(axis=0) / 100.0
    export = estimator.export()
    points = int(options.get("clut_points") or DEFAULT_CLUT_POINTS)
    b2a = b2a_context(export, grid.n, white, estimator.predict, points, where, grid, W)
    method = str(model["method"])
    ill_label = str(model["illuminant"])
    desc = options.get("description") or (
        f"Spectral estimation ({method}, {b2a['kind']} encoding): XYZ to reflectance {grid} nm "
        f"and back; illuminant {ill_label}, CIE {'1931 2' if estimator.observer == '2' else '1964 10'} "
        "degree observer")
    return {
        "header": header_context("spac", sig_count("nc", grid.n), "XYZ ", white,
                                 options["date"], intent="Absolute Colorimetric"),
        "description": desc,
        "n_bands": grid.n,
        "method": method,
        "illuminant_label": ill_label,
        "observer_label": f"{estimator.observer} degree observer",
        "a2b": {"matrix": W.T / 100.0},
        "b2a": b2a,
        "svc": svc_context(grid, estimator.illuminant, estimator.observer),
        "tail": tail_context(white, options["copyright"]),
        "report": b2a_report(b2a, method),
    }


def b2a_report(b2a: dict, method: str) -> dict:
    """The report's summary of a spectral B2A encoding (and its CLUT errors when a CLUT).

    Parameters
    ----------
    b2a : dict
        The encoding (``kind``; for a CLUT its ``grid`` and error statistics).
    method : str
        The estimation method encoded.

    Returns
    -------
    dict
    """
    rep = {"method": method, "encoding": b2a["kind"]}
    if b2a["kind"] == "clut":
        rep.update(clut_points=b2a["grid"][0], clut_max_error=b2a["max_error"],
                   clut_median_error=b2a["median_error"], clut_p95_error=b2a["p95_error"],
                   clut_filled_nodes=b2a["filled"],
                   clut_max_rmse=b2a["max_rmse"], clut_check_points=b2a["n_check"])
    return rep
