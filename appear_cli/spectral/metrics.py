"""Spectral and colorimetric comparison metrics (seed 2.5; Article IX eq. 1-3; GUIDE.md).

All functions compare a reference ``ref (N, n)`` with an estimate ``est (N, n)`` sample by
sample on a :class:`~appear_cli.colorimetry.Grid` and return arrays ``(N,)``. Colorimetry is
on the Y = 100 scale with ASTM E308 weights (:mod:`appear_cli.colorimetry`).

==========  ==================================================================================
rmse        sqrt(mean (ref - est)^2)
nrmsd       rmse / (max ref - min ref)  (normalised by the reference range)
gfc         |sum ref est| / (||ref|| ||est||)  (goodness-of-fit coefficient)
deab/de94/  CIELAB colour differences under an illuminant (colour-science)
de00
de_ipt      Euclidean distance in IPT, after CAT16 adaptation of the XYZ to D65 (IPT's white)
delta_m     metameric difference sqrt(dE*ab_src^2 + dE*ab_test^2) (Article IX)
cii         colour inconstancy: dE00 between CAT16(XYZ_src -> test white) and XYZ_test
delta_cii   |cii(ref) - cii(est)|
si          smoothness: median |second difference| of a spectrum; delta_si = |si(ref) - si(est)|
sci         Viggiano: sum_lambda w(lambda) |ref - est|, w = ||d(L*, a*, b*) / dR(lambda)|| at ref (eq. 1-2)
ci          10 RMSE + sum dM(D65, E, A, F12) + sum dCII(D65, E) + 100 dSI, source D50 (eq. 3)
delta_r     mean |ref - est| over the wavelengths (mean absolute spectral difference, seed 2.5)
mi          metamerism index for a change of illuminant (ISO 18314-4): colour-science's
            ``XYZ_to_metamerism_index``, reference = source illuminant, multiplicative XYZ
            correction, dE00 under the test illuminant
mi_obs      special metamerism index for a change of observer (CIE 80): the CIE 1964 10 degree
            observer as reference, the CIE 1964 standard deviate observer as test, under the
            source illuminant; multiplicative XYZ correction, dE*ab (CIE 80's CIELAB)
==========  ==================================================================================
"""

from __future__ import annotations

import functools

import numpy as np

from appear_cli.colorimetry import (DEFAULT_GRID, DEVIATE_OBSERVER, delta_e, get_illuminant, weighting_matrix,
                                    xyz_to_lab)
from appear_cli.errors import AppearError

#: Article IX eq. 3 weights (source D50): CI = sum of weight * metric.
CI_WEIGHTS = {
    "rmse": 10.0,
    "delta_m": {"D65": 1.0, "E": 1.0, "A": 1.0, "F12": 1.0},
    "delta_cii": {"D65": 1.0, "E": 1.0},
    "delta_si": 100.0,
}


def _pair(ref, est):
    r = np.asarray(ref, float)
    e = np.asarray(est, float)
    if r.shape != e.shape:
        raise AppearError(f"reference {r.shape} and estimate {e.shape} differ in shape")
    return r, e


def rmse(ref, est) -> np.ndarray:
    """Root-mean-square spectral difference ``sqrt(mean (ref - est)^2)`` per sample.

    Parameters
    ----------
    ref, est : array_like, shape (N, n)
        The reference and the estimated reflectances, one spectrum a row.

    Returns
    -------
    rmse : ndarray, shape (N,)
        RMSE in reflectance units.
    """
    r, e = _pair(ref, est)
    return np.sqrt(np.mean((r - e) ** 2, axis=-1))


def nrmsd(ref, est) -> np.ndarray:
    """RMSE normalised by the reference's range, ``rmse / (max ref - min ref)``.

    Parameters
    ----------
    ref, est
        As :func:`rmse`; the range is that of ``ref``.

    Returns
    -------
    nrmsd : ndarray, shape (N,)
        NRMSD (a flat reference divides by 1e-12).
    """
    r, e = _pair(ref, est)
    rng = r.max(axis=-1) - r.min(axis=-1)
    return rmse(r, e) / np.maximum(rng, 1e-12)


def gfc(ref, est) -> np.ndarray:
    """Goodness-of-fit coefficient ``|sum ref est| / (||ref|| ||est||)``.

    Parameters
    ----------
    ref, est
        As :func:`rmse` (GFC is symmetric in them).

    Returns
    -------
    gfc : ndarray, shape (N,)
        GFC in [0, 1].
    """
    r, e = _pair(ref, est)
    den = np.linalg.norm(r, axis=-1) * np.linalg.norm(e, axis=-1)
    return np.abs((r * e).sum(axis=-1)) / np.maximum(den, 1e-300)


def delta_r(ref, est) -> np.ndarray:
    """Mean absolute spectral difference ``mean_lambda |ref - est|`` (Delta R, seed 2.5).

    Parameters
    ----------
    ref, est
        As :func:`rmse`, compared wavelength by wavelength.

    Returns
    -------
    delta_r : ndarray, shape (N,)
        Delta R.
    """
    r, e = _pair(ref, est)
    return np.mean(np.abs(r - e), axis=-1)


#: ISO 18314-4's correction of the sample by its difference from the standard under the
#: reference condition, and the colour difference of the metamerism indices (colour-science names).
MI_CORRECTION = "Multiplicative"
MI_METHOD = "CIE 2000"
MI_OBS_METHOD = "CIE 1976"  # CIE 80 (1989) states the index in CIELAB dE*ab


def _metamerism_index(std_r, spl_r, std_t, spl_t, white_t, correction, method) -> np.ndarray:
    """colour-science's ``XYZ_to_metamerism_index`` on Y = 100 XYZ ``(N, 3)`` (it takes Y = 1 and
    the test white's chromaticity for CIELAB)."""
    import colour
    from colour.difference import XYZ_to_metamerism_index

    wt = np.asarray(white_t, float)
    s = 1.0 / wt[1]
    with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
        mi = XYZ_to_metamerism_index(spl_t * s, std_t * s, spl_r * s, std_r * s, correction=correction,
                                     method=method, illuminant=colour.XYZ_to_xy(wt))
    return np.asarray(mi, float)


def metamerism_index(ref, est, grid=DEFAULT_GRID, reference="D50", test="D65", observer="2",
                     correction: str = MI_CORRECTION, method: str = MI_METHOD) -> np.ndarray:
    """Metamerism index for a change of illuminant (ISO 18314-4:2024) of each pair.

    Parameters
    ----------
    ref, est, grid
        As :func:`colour_difference`.
    reference : str, optional
        The reference illuminant (name or SPD file).
    test : str, optional
        The test illuminant.
    observer
        As :func:`colour_difference`.
    correction : str, optional
        colour-science's correction of the sample (``"Multiplicative"``, in XYZ).
    method : str, optional
        colour-science's colour difference (``"CIE 2000"``).

    Returns
    -------
    metamerism_index : ndarray, shape (N,)
        The index.

    Notes
    -----
    The reference spectrum is the standard, the estimate the sample. Computed by colour-science
    0.4.7's ``colour.difference.XYZ_to_metamerism_index``.
    """
    r, e = _pair(ref, est)
    Wr = weighting_matrix(grid, reference, observer)
    Wt = weighting_matrix(grid, test, observer)
    return _metamerism_index(r @ Wr, e @ Wr, r @ Wt, e @ Wt, Wt.sum(axis=0), correction, method)


def observer_metamerism_index(ref, est, grid=DEFAULT_GRID, illuminant="D50", correction: str = MI_CORRECTION,
                              method: str = MI_OBS_METHOD) -> np.ndarray:
    """Special metamerism index for a change of observer (CIE 80:1989) of each pair.

    Parameters
    ----------
    ref, est, grid, illuminant
        As :func:`colour_difference`.
    correction
        As :func:`metamerism_index`.
    method : str, optional
        colour-science's colour difference (``"CIE 1976"``: CIE 80 states it in dE*ab).

    Returns
    -------
    observer_metamerism_index : ndarray, shape (N,)
        The special index.

    Notes
    -----
    The pair under ``illuminant`` seen by the CIE 1964 10 degree observer (reference) and by the
    CIE 1964 standard deviate observer (test: the 10 degree functions plus CIE 80's deviations,
    :mod:`appear_cli.spectral.deviate`). A pair that does not match for the reference observer
    is corrected as ISO 18314-4 does for illuminants (the same colour-science function).
    """
    r, e = _pair(ref, est)
    Wr = weighting_matrix(grid, illuminant, "10")
    Wt = weighting_matrix(grid, illuminant, DEVIATE_OBSERVER)
    return _metamerism_index(r @ Wr, e @ Wr, r @ Wt, e @ Wt, Wt.sum(axis=0), correction, method)


def lab_of(R, grid=DEFAULT_GRID, illuminant="D50", observer="2") -> np.ndarray:
    """CIELAB of reflectances under an illuminant, relative to its perfect diffuser.

    Parameters
    ----------
    R : array_like, shape (..., n)
        Reflectances.
    grid, illuminant, observer
        As :func:`colour_difference`.

    Returns
    -------
    ndarray, shape (..., 3)
        CIE L*a*b*.
    """
    W = weighting_matrix(grid, illuminant, observer)
    return xyz_to_lab(np.asarray(R, float) @ W, W.sum(axis=0))


def colour_difference(ref, est, grid=DEFAULT_GRID, illuminant="D50", observer="2", method="de00") -> np.ndarray:
    """Colour difference between the spectra under ``illuminant``.

    Parameters
    ----------
    ref, est : array_like, shape (N, n)
        The reference and the estimated reflectances, one spectrum a row.
    grid : Grid, optional
        Their wavelength grid (380:730:10 nm by default).
    illuminant : str, optional
        The illuminant (name or SPD file; D50 by default).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees).
    method : str, optional
        ``"deab"``, ``"de94"``, ``"de00"`` or ``"de_ipt"``.

    Returns
    -------
    colour_difference : ndarray, shape (N,)
        The colour differences.
    """
    r, e = _pair(ref, est)
    if method == "de_ipt":
        return de_ipt(r, e, grid, illuminant, observer)
    return delta_e(lab_of(r, grid, illuminant, observer), lab_of(e, grid, illuminant, observer), method)


@functools.lru_cache(maxsize=64)
def _cat16(src_white: tuple, dst_white: tuple) -> np.ndarray:
    from colour.adaptation import matrix_chromatic_adaptation_VonKries

    return np.asarray(matrix_chromatic_adaptation_VonKries(np.array(src_white), np.array(dst_white),
                                                          transform="CAT16"))


def cat16(xyz, src_white, dst_white) -> np.ndarray:
    """CAT16 with full adaptation (von Kries in the CAT16 space, eq. 2.13 with eq. 2.14).

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ under the source white.
    src_white, dst_white : array_like, shape (3,)
        XYZ of the source and destination whites, on the scale of ``xyz``.

    Returns
    -------
    ndarray, shape (..., 3)
        The corresponding XYZ under ``dst_white``.
    """
    M = _cat16(tuple(np.asarray(src_white, float).tolist()), tuple(np.asarray(dst_white, float).tolist()))
    return np.asarray(xyz, float) @ M.T


def de_ipt(ref, est, grid=DEFAULT_GRID, illuminant="D50", observer="2") -> np.ndarray:
    """Euclidean IPT difference; XYZ adapted (CAT16) from the illuminant's white to D65 first.

    Parameters
    ----------
    ref, est, grid, illuminant, observer
        As :func:`colour_difference`.

    Returns
    -------
    de_ipt : ndarray, shape (N,)
        The IPT differences.
    """
    import colour

    r, e = _pair(ref, est)
    W = weighting_matrix(grid, illuminant, observer)
    white = W.sum(axis=0)
    d65 = colour.xy_to_XYZ(colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]) * white[1]
    ipt_r = colour.XYZ_to_IPT(cat16(r @ W, white, d65) / white[1])
    ipt_e = colour.XYZ_to_IPT(cat16(e @ W, white, d65) / white[1])
    return np.linalg.norm(ipt_r - ipt_e, axis=-1)


def delta_m(ref, est, grid=DEFAULT_GRID, source="D50", test="D65", observer="2") -> np.ndarray:
    """Metameric difference ``sqrt(dE*ab_source^2 + dE*ab_test^2)`` (Article IX).

    Parameters
    ----------
    ref, est, grid
        As :func:`colour_difference`.
    source, test : str, optional
        The source and test illuminants (names or SPD files).
    observer
        As :func:`colour_difference`.

    Returns
    -------
    delta_m : ndarray, shape (N,)
        Delta M.
    """
    a = colour_difference(ref, est, grid, source, observer, "deab")
    b = colour_difference(ref, est, grid, test, observer, "deab")
    return np.sqrt(a * a + b * b)


def cii(R, grid=DEFAULT_GRID, source="D50", test="D65", observer="2") -> np.ndarray:
    """Colour inconstancy index: dE00 between the CAT16-adapted source colour and the test colour.

    Parameters
    ----------
    R : array_like, shape (N, n)
        Reflectances.
    grid, source, test, observer
        As :func:`delta_m`.

    Returns
    -------
    cii : ndarray, shape (N,)
        CII.
    """
    Ws = weighting_matrix(grid, source, observer)
    Wt = weighting_matrix(grid, test, observer)
    R = np.asarray(R, float)
    ws, wt = Ws.sum(axis=0), Wt.sum(axis=0)
    corresponding = cat16(R @ Ws, ws, wt)
    return delta_e(xyz_to_lab(corresponding, wt), xyz_to_lab(R @ Wt, wt), "de00")


def delta_cii(ref, est, grid=DEFAULT_GRID, source="D50", test="D65", observer="2") -> np.ndarray:
    """``|cii(ref) - cii(est)|``: the difference of colour inconstancy.

    Parameters
    ----------
    ref, est, grid, source, test, observer
        As :func:`delta_m`.

    Returns
    -------
    delta_cii : ndarray, shape (N,)
        Delta CII.
    """
    r, e = _pair(ref, est)
    return np.abs(cii(r, grid, source, test, observer) - cii(e, grid, source, test, observer))


def si(R) -> np.ndarray:
    """Smoothness index: the median absolute second difference of each spectrum (Green 2008).

    Parameters
    ----------
    R : array_like, shape (..., n)
        Reflectances.

    Returns
    -------
    ndarray, shape (...)
        SI.
    """
    R = np.asarray(R, float)
    return np.median(np.abs(np.diff(R, n=2, axis=-1)), axis=-1)


def delta_si(ref, est) -> np.ndarray:
    """``|si(ref) - si(est)|``: the difference of smoothness.

    Parameters
    ----------
    ref, est
        As :func:`rmse`; the smoothness of each is :func:`si`.

    Returns
    -------
    delta_si : ndarray, shape (N,)
        Delta SI.
    """
    r, e = _pair(ref, est)
    return np.abs(si(r) - si(e))


def sci_weights(ref, grid=DEFAULT_GRID, illuminant="D50", observer="2") -> np.ndarray:
    """Eq. 2 of Article IX: ``w(lambda) = ||d(L*, a*, b*) / dR(lambda)||`` at ``ref``.

    Parameters
    ----------
    ref : array_like, shape (N, n)
        Reference reflectances.
    grid, illuminant, observer
        As :func:`colour_difference`.

    Returns
    -------
    ndarray, shape (N, n)
        The weights.

    Notes
    -----
    Analytic: ``dLab/dR = J_f(XYZ) W^T``, with ``f`` the CIELAB function (cube root above
    ``(6/29)^3``, linear below) of ``X/Xn, Y/Yn, Z/Zn``.
    """
    W = weighting_matrix(grid, illuminant, observer)
    wn = W.sum(axis=0)
    t = (np.asarray(ref, float) @ W) / wn  # (N, 3)
    eps = (6.0 / 29.0) ** 3
    fp = np.where(t > eps, np.cbrt(np.maximum(t, eps)) ** -2 / 3.0, 841.0 / 108.0) / wn  # df/dX etc.
    gx, gy, gz = (fp[:, i:i + 1] * W[:, i][None, :] for i in range(3))  # (N, n) each
    dL = 116.0 * gy
    da = 500.0 * (gx - gy)
    db = 200.0 * (gy - gz)
    return np.sqrt(dL * dL + da * da + db * db)


def sci(ref, est, grid=DEFAULT_GRID, illuminant="D50", observer="2") -> np.ndarray:
    """Viggiano's spectral comparison index (Article IX eq. 1): ``sum w |ref - est|``.

    Parameters
    ----------
    ref, est, grid, illuminant, observer
        As :func:`colour_difference`; the weights are taken at ``ref``.

    Returns
    -------
    sci : ndarray, shape (N,)
        SCI.
    """
    r, e = _pair(ref, est)
    return (sci_weights(r, grid, illuminant, observer) * np.abs(r - e)).sum(axis=-1)


def ci(ref, est, grid=DEFAULT_GRID, source="D50", observer="2", weights=None, parts=False):
    """Combined index (Article IX eq. 3) with adjustable weights.

    Parameters
    ----------
    ref, est, grid
        As :func:`colour_difference`.
    source : str, optional
        The source illuminant.
    observer
        As :func:`colour_difference`.
    weights : dict, optional
        The shape of :data:`CI_WEIGHTS` (the default); missing keys take the defaults, and an
        illuminant dict replaces the default one.
    parts : bool, optional
        Also return the components.

    Returns
    -------
    ci : ndarray, shape (N,)
        CI.
    components : dict
        With ``parts=True``: component name -> ndarray of shape (N,).

    Raises
    ------
    AppearError
        An unknown component in ``weights``.
    """
    w = dict(CI_WEIGHTS)
    if weights:
        for k, v in weights.items():
            if k not in CI_WEIGHTS:
                raise AppearError(f"unknown CI component {k!r}; use {', '.join(CI_WEIGHTS)}")
            w[k] = v
    r, e = _pair(ref, est)
    comp = {"rmse": rmse(r, e), "delta_si": delta_si(r, e)}
    total = w["rmse"] * comp["rmse"] + w["delta_si"] * comp["delta_si"]
    for ill, k in dict(w["delta_m"]).items():
        comp[f"delta_m_{ill}"] = delta_m(r, e, grid, source, ill, observer)
        total = total + float(k) * comp[f"delta_m_{ill}"]
    for ill, k in dict(w["delta_cii"]).items():
        comp[f"delta_cii_{ill}"] = delta_cii(r, e, grid, source, ill, observer)
        total = total + float(k) * comp[f"delta_cii_{ill}"]
    return (total, comp) if parts else total


def all_metrics(ref, est, grid=DEFAULT_GRID, source="D50", illuminants=("D50", "D65", "A", "F11", "LED-V1"),
                observer="2", ci_weights=None) -> dict:
    """Every metric, per sample; colour differences per illuminant.

    Parameters
    ----------
    ref, est, grid, source
        As :func:`ci`.
    illuminants : sequence of str, optional
        The evaluation illuminants.
    observer
        As :func:`colour_difference`.
    ci_weights : dict, optional
        Weights of :func:`ci`.

    Returns
    -------
    dict
        ``{name: ndarray of shape (N,)}``. Keys: ``rmse, nrmsd, gfc, delta_r, si_ref, si_est,
        delta_si, sci, ci, mi_obs``, ``deab/<ILL>``, ``de94/<ILL>``, ``de00/<ILL>``,
        ``de_ipt/<ILL>``, and for each illuminant other than the source ``delta_m/<ILL>``,
        ``mi/<ILL>``, ``cii_ref/<ILL>``, ``cii_est/<ILL>``, ``delta_cii/<ILL>``.
    """
    r, e = _pair(ref, est)
    out = {"rmse": rmse(r, e), "nrmsd": nrmsd(r, e), "gfc": gfc(r, e), "delta_r": delta_r(r, e),
           "si_ref": si(r), "si_est": si(e)}
    out["delta_si"] = np.abs(out["si_ref"] - out["si_est"])
    out["sci"] = sci(r, e, grid, source, observer)
    out["ci"] = ci(r, e, grid, source, observer, ci_weights)
    out["mi_obs"] = observer_metamerism_index(r, e, grid, source)
    for ill in illuminants:
        get_illuminant(ill)
        lr, le = lab_of(r, grid, ill, observer), lab_of(e, grid, ill, observer)
        for m in ("deab", "de94", "de00"):
            out[f"{m}/{ill}"] = delta_e(lr, le, m)
        out[f"de_ipt/{ill}"] = de_ipt(r, e, grid, ill, observer)
        if ill != source:
            out[f"delta_m/{ill}"] = delta_m(r, e, grid, source, ill, observer)
            out[f"mi/{ill}"] = metamerism_index(r, e, grid, source, ill, observer)
            out[f"cii_ref/{ill}"] = cii(r, grid, source, ill, observer)
            out[f"cii_est/{ill}"] = cii(e, grid, source, ill, observer)
            out[f"delta_cii/{ill}"] = np.abs(out[f"cii_ref/{ill}"] - out[f"cii_est/{ill}"])
    return out


def summarise(values) -> dict:
    """``{"mean", "p95", "max"}`` of a metric array.

    Parameters
    ----------
    values : array_like
        Per-sample values.

    Returns
    -------
    dict
        Floats.
    """
    v = np.asarray(values, float)
    return {"mean": float(v.mean()), "p95": float(np.percentile(v, 95)), "max": float(v.max())}
