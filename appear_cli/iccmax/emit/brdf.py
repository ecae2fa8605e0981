"""Contexts of the BRDF profile kinds: ``brdf-mid``, ``brdf-mvis``, ``brdf-mvis-normal``.

Article VI: a MID profile carries the appearance channels (the model's parameters, then the
normal ``Nx, Ny, Nz`` if asked) into the multiplex connection space with named channels; an
MVIS profile's M2B0 calculator evaluates the model (:mod:`appear_cli.brdf.models`, formulas
in its docstring, seed eq. 2.18-2.22, Article V eq. 1-5) for the geometry given at run time
by environment variables, with Listing B.3's env handling and defaults (tI = 0, tR = 45).
Article VII: the normal variant takes the per-pixel normal from the channels and the light
and view directions as zenith/azimuth variables ``lZ, lA, vZ, vA``.

Output forms (GUIDE.md, iccMAX: radiance-like output = cos(theta_i) x BRDF x light):

* ``fit`` (default): ``XYZ = cos(theta_i) * rf`` with ``rf = pi f_r`` as the model evaluates it
  (the diffuse colour Rd already under the light, only the specular term times the white W).
  A perfect diffuser lit at normal incidence gives the PCS white's Y = 1.
* ``listing``: Listing B.3 exactly, ``XYZ = cos(theta_i) * W * rf'(unit light) / pi``: both
  terms times W, and the 1/pi of f_r kept.
"""

from __future__ import annotations


import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.emit.common import finite_array, header_context, tail_context
from appear_cli.iccmax.templates import TEMPLATE_DIR

#: Format name and versions of a BRDF fit file (``appear fit-brdf``). Files without a
#: ``format`` key are read as the issue #5 layout (``model``, ``parameters``, ``samples``).
FIT_FORMAT = "appear-brdf-fit"
FIT_VERSIONS = (1,)

NORMAL_CHANNELS = ("Nx", "Ny", "Nz")
FLAT_DEFAULTS = {"tI": 0.0, "tR": 45.0}
NORMAL_DEFAULTS = {"lZ": 0.0, "lA": 180.0, "vZ": 45.0, "vA": 0.0}
FORMS = ("fit", "listing")
MID_ENCODINGS = ("raw", "unit")

_TEMPLATE_DIR = TEMPLATE_DIR / "brdf"


def read_fit(model: dict, where: str = "model") -> tuple:
    """The model, white and fit of a BRDF fit file dict.

    Checks the format/version when the file states one, that the model is registered, and that
    the parameter list (when given) is the model's, in its order.

    Parameters
    ----------
    model : dict
        The parsed fit file.
    where : str, optional
        The file, for messages.

    Returns
    -------
    brdf : BRDFModel
        The registered model.
    white : ndarray, shape (3,)
        The light white, Y = 1 (D50 when absent).
    fit : dict
        ``model`` itself.

    Raises
    ------
    AppearError
        Not an object, another format or version, an unknown model, mismatched parameters or a
        bad white.
    """
    from appear_cli.brdf.models import D50_WHITE, get_model

    if not isinstance(model, dict):
        raise AppearError(f"{where}: expected a JSON object (a BRDF fit file)")
    fmt = model.get("format")
    if fmt is not None:
        if fmt != FIT_FORMAT:
            hint = " (a spectral model: use the spectral kind)" if fmt == "appear-spectral-model" else ""
            raise AppearError(f"{where}: format {fmt!r}{hint}; the BRDF kinds need a BRDF fit "
                              f"file ({FIT_FORMAT!r}, from appear fit-brdf)")
        version = model.get("version")
        if version not in FIT_VERSIONS or isinstance(version, bool):
            raise AppearError(f"{where}: {FIT_FORMAT} version {version!r} is not supported "
                              f"(supported: {', '.join(map(str, FIT_VERSIONS))})")
    if "model" not in model:
        raise AppearError(f"{where}: missing 'model' (the BRDF model name)")
    try:
        brdf = get_model(model["model"])
    except AppearError as exc:
        raise AppearError(f"{where}: {exc.message}") from None
    params = model.get("parameters")
    if params is not None and list(params) != list(brdf.parameters):
        raise AppearError(f"{where}: parameters {list(params)} do not match model {brdf.name}'s "
                          f"{list(brdf.parameters)} ({len(brdf.parameters)} channels)")
    white = finite_array(model.get("white", D50_WHITE), f"{where}: white", (3,))
    if white[1] <= 0:
        raise AppearError(f"{where}: white {list(white)} must have Y > 0")
    return brdf, white, model


def channel_ranges(brdf, normal: bool) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names and ranges of the appearance channels.

    Parameters
    ----------
    brdf : BRDFModel
        The model.
    normal : bool
        Add ``Nx, Ny, Nz`` on [-1, 1].

    Returns
    -------
    names : list of str
        The model's parameters (then the normal).
    lo, hi : ndarray
        Their fitting bounds.
    """
    names = list(brdf.parameters) + (list(NORMAL_CHANNELS) if normal else [])
    lo = np.array([b[0] for b in brdf.bounds] + ([-1.0] * 3 if normal else []), dtype=float)
    hi = np.array([b[1] for b in brdf.bounds] + ([1.0] * 3 if normal else []), dtype=float)
    return names, lo, hi


def mcs_names(names, lo, hi, encoding: str) -> list[str]:
    """Multiplex channel names: the names themselves (raw), or with their range (unit encoding).

    With the unit encoding a name carries its range (``"ks[0,1]"``), so that raw and unit
    profiles never connect by mistake.

    Parameters
    ----------
    names : sequence of str
        Channel names.
    lo, hi : sequence of float
        Their ranges.
    encoding : str
        ``"raw"`` or ``"unit"``.

    Returns
    -------
    list of str
        The MCS channel names.

    Raises
    ------
    AppearError
        Another encoding.
    """
    if encoding not in MID_ENCODINGS:
        raise AppearError(f"channel encoding {encoding!r}; use one of {', '.join(MID_ENCODINGS)}")
    if encoding == "raw":
        return list(names)
    from appear_cli.iccmax.templates import f32

    return [f"{n}[{f32(a)},{f32(b)}]" for n, a, b in zip(names, lo, hi)]


def _param_code(brdf, encoding: str, normal: bool) -> dict:
    """How the model templates read each parameter: ``in(k)`` (raw) or the decoded
    temporaries ``tget(100 + k, 1)`` (unit); ``Rd`` the three diffuse values, ``N`` the normal."""
    P = brdf.n_parameters
    if encoding == "raw":
        code = {name: f"in({i})" for i, name in enumerate(brdf.parameters)}
        code.update(Rd="in(0,3)", N=f"in({P},3)")
    else:
        code = {name: f"tget({100 + i},1)" for i, name in enumerate(brdf.parameters)}
        code.update(Rd="tget(100,3)", N=f"tget({100 + P},3)")
    return code


def _check_template(brdf) -> str:
    name = f"brdf/{brdf.name}.calc.j2"
    if not (_TEMPLATE_DIR / f"{brdf.name}.calc.j2").is_file():
        raise AppearError(f"no calculator template for BRDF model {brdf.name!r} ({name})")
    return name


def _model_label(brdf) -> str:
    return f"{brdf.name} ({brdf.description}): {brdf.formula}"


def mid_context(model: dict, options: dict) -> dict:
    """MID profile: appearance channels -> multiplex connection space (A2M0 + mcta), Article VI.

    Parameters
    ----------
    model : dict
        The BRDF fit file (``appear fit-brdf`` output).
    options : dict
        Options of :func:`appear_cli.iccmax.emit.make_profile` (``date`` and ``copyright`` set).

    Returns
    -------
    dict
        The template context, with ``report``.
    """
    from appear_cli.iccmax.templates import sig_count

    where = options.get("model_path") or "model"
    brdf, white, _ = read_fit(model, where)
    normal = bool(options.get("normal", False))
    encoding = options.get("encoding") or "raw"
    names, lo, hi = channel_ranges(brdf, normal)
    channels = mcs_names(names, lo, hi, encoding)
    n = len(channels)
    desc = options.get("description") or (
        f"MID: {n} appearance channels ({', '.join(channels)}) of BRDF model {brdf.name} into the "
        f"multiplex connection space, {encoding} encoding"
        + ("" if encoding == "raw" else " (each channel holds (value - lo) / (hi - lo))"))
    header = header_context("mid ", sig_count("nc", n), "", white, options["date"], mcs=sig_count("mc", n),
                            mcs_subset=True)
    return {
        "header": header, "description": desc, "n": n, "channels": channels, "encoding": encoding,
        "tail": tail_context(white, options["copyright"]),
        "report": {"model": brdf.name, "channels": channels, "encoding": encoding},
    }


def _mvis(model: dict, options: dict, normal: bool) -> dict:
    from appear_cli.iccmax.templates import sig_count

    where = options.get("model_path") or "model"
    brdf, white, _ = read_fit(model, where)
    form = options.get("form") or "fit"
    if form not in FORMS:
        raise AppearError(f"MVIS form {form!r}; use one of {', '.join(FORMS)}")
    encoding = options.get("encoding") or "raw"
    names, lo, hi = channel_ranges(brdf, normal)
    channels = mcs_names(names, lo, hi, encoding)
    n = len(channels)
    defaults = dict(NORMAL_DEFAULTS if normal else FLAT_DEFAULTS)
    light = white if form == "fit" else np.ones(3)
    if form == "fit":
        form_text = ("output XYZ = cos(theta_i) x pi f_r (specular term x light white W; "
                     "a perfect diffuser at normal incidence gives Y = 1)")
    else:
        form_text = "output XYZ = cos(theta_i) x f_r x W (Listing B.3: both terms times the light white W)"
    if normal:
        env_text = ("per-pixel normal Nx Ny Nz; light zenith/azimuth env lZ, lA, view env vZ, vA in degrees "
                    f"(defaults {defaults['lZ']:g}, {defaults['lA']:g}, {defaults['vZ']:g}, {defaults['vA']:g})")
    else:
        env_text = (f"flat surface, env tI, tR in degrees (defaults {defaults['tI']:g}, {defaults['tR']:g}; "
                    "mirror direction at tR = tI)")
    desc = options.get("description") or (
        f"MVIS: BRDF model {_model_label(brdf)}; {env_text}; {form_text}; "
        f"white {', '.join(f'{v:.4f}' for v in white)}")
    return {
        "header": header_context("mvis", "", "XYZ ", white, options["date"], mcs=sig_count("mc", n)),
        "description": desc, "n_in": n, "channels": channels, "form": form,
        "white": white, "light": light, "p": _param_code(brdf, encoding, normal),
        "encoding": encoding, "unit_lo": lo, "unit_span": hi - lo,
        "defaults": defaults, "rad": np.pi / 180.0, "half_rad": np.pi / 360.0,
        "defaults_mdv": _mdv(brdf, lo, hi, encoding) if normal else None,
        "geometry_template": "brdf/geometry-normal.calc.j2" if normal else "brdf/geometry-flat.calc.j2",
        "model_template": _check_template(brdf),
        "tail": tail_context(white, options["copyright"]),
        "report": {"model": brdf.name, "channels": channels, "form": form, "encoding": encoding,
                   "environment": defaults, "white": [float(v) for v in white]},
    }


def _mdv(brdf, lo, hi, encoding: str) -> list:
    """Default MCS values of the normal variant: parameters 0 (their lower bound when unit
    encoded), the normal (0, 0, 1)."""
    raw = np.r_[np.zeros(brdf.n_parameters), 0.0, 0.0, 1.0]
    if encoding == "unit":
        raw[:brdf.n_parameters] = lo[:brdf.n_parameters]
        return list((raw - lo) / (hi - lo))
    return list(raw)


def mvis_context(model: dict, options: dict) -> dict:
    """MVIS profile, flat surface, env tI / tR (Article VI, Listing B.3).

    Parameters
    ----------
    model, options
        As :func:`mid_context` (``form`` and ``encoding`` are read).

    Returns
    -------
    context : dict
        For ``brdf-mvis.xml.j2`` with the flat geometry, with ``report``.

    Raises
    ------
    AppearError
        A bad fit file, form or encoding.
    """
    return _mvis(model, options, normal=False)


def mvis_normal_context(model: dict, options: dict) -> dict:
    """MVIS profile with per-pixel normals and env lZ, lA, vZ, vA (Article VII).

    Parameters
    ----------
    model, options
        As :func:`mvis_context`.

    Returns
    -------
    context : dict
        For ``brdf-mvis.xml.j2`` with the normal geometry; ``report`` names the environment.
    """
    return _mvis(model, options, normal=True)


def reference_mvis(brdf, params, white, form: str = "fit", theta_i=None, theta_r=None,
                   L=None, V=None, N=None) -> np.ndarray:
    """What an MVIS profile computes, in numpy from the BRDF model itself (for tests and notebooks).

    Give in-plane angles (``theta_i``, ``theta_r``) or vectors ``L, V, N``.

    Parameters
    ----------
    brdf : BRDFModel
        The model.
    params : array_like, shape (..., P)
        Its parameters.
    white : array_like, shape (3,)
        The light white, Y = 1.
    form : str, optional
        ``"fit"`` (``cos(theta_i) * rf``) or ``"listing"`` (Listing B.3:
        ``cos(theta_i) * W * rf'(unit light) / pi``).
    theta_i : array_like, optional
        Incidence, degrees.
    theta_r : array_like, optional
        Reflection, degrees.
    L : array_like, shape (..., 3), optional
        Unit vectors to the light.
    V : array_like, shape (..., 3), optional
        Unit vectors to the viewer.
    N : array_like, shape (..., 3), optional
        Unit normals (+z by default).

    Returns
    -------
    ndarray, shape (..., 3)
        The profile's output XYZ, Y = 1.
    """
    white = np.asarray(white, dtype=float)
    if theta_i is not None:
        from appear_cli.brdf.geometry import inplane_vectors

        L, V = inplane_vectors(theta_i, theta_r)
        N = None
    ci = (L[..., 2] if N is None else (np.asarray(L) * np.asarray(N)).sum(-1))
    if form == "fit":
        rf = brdf.evaluate(params, L, V, N, white)
        return ci[..., None] * rf
    rf = brdf.evaluate(params, L, V, N, np.ones(3))
    return ci[..., None] * rf * white / np.pi
