"""One library function per BRDF command (the CLI in ``commands/brdf.py`` only parses options).

Each function can be called from a notebook with the same arguments as the command: the
inputs and outputs positionally, every option by keyword.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.defaults import GONIO_CONDITIONS
from appear_cli.errors import AppearError


def fit_brdf(data, output, *, model="ct5", objective="de00", starts: int = 3, plots=None,
             convention=None, quantity=None, illuminant=GONIO_CONDITIONS[0], observer=GONIO_CONDITIONS[1],
             radiance=False, on_invalid="error", samples=None, quiet=True) -> dict:
    """``appear fit-brdf``: read a gonio table, fit every sample, write the fit JSON (and plots).

    Parameters
    ----------
    data : str or path_like
        The gonio table (CSV, CGATS or BiRD JSON).
    output : str or path_like
        The fit JSON written.
    model : str, optional
        The BRDF model (:data:`~appear_cli.brdf.models.MODELS`).
    objective : str, optional
        ``"de00"``, ``"rmse"`` or ``"log"``.
    starts : int, optional
        Start candidates per sample (at least 1).
    plots : str or path_like, optional
        Folder for the luminance and patch plots.
    convention : str, optional
        Angle sign convention of the input, ``"guide"`` or ``"seed"`` (default: the file's, else guide).
    quantity : str, optional
        ``"reflectance-factor"`` or ``"brdf"`` (values times pi); default from the file's kind.
    illuminant : str, optional
        Illuminant of the table's XYZ (D65 by default, :data:`~appear_cli.defaults.GONIO_CONDITIONS`).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees; 10 by default).
    radiance : bool, optional
        Fit the seed's radiance form (model times ``cos(theta_i)``).
    on_invalid : str, optional
        ``"error"`` or ``"exclude"`` for invalid rows.
    samples : sequence of str, optional
        Samples to fit (default: all).
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        The fit output (:func:`appear_cli.brdf.fit.fit_table`), with ``plots`` when written.

    Raises
    ------
    AppearError
        ``starts < 1``, a bad table, or a sample too few geometries.
    """
    from appear_cli.brdf.fit import fit_table
    from appear_cli.fileio import write_json
    from appear_cli.io.gonio import read_gonio
    from appear_cli.progress import Progress

    if starts < 1:
        raise AppearError("--starts must be at least 1")
    table = read_gonio(data, convention=convention, quantity=quantity, illuminant=illuminant,
                       observer=observer, on_invalid=on_invalid)
    names = table.samples if not samples else list(samples)
    with Progress(f"fitting {model}", total=len(names), quiet=quiet) as prog:
        result, fits = fit_table(table, model, objective, starts, radiance, names, prog)
    if plots:
        from appear_cli.brdf.plots import fit_plots

        result["plots"] = fit_plots(plots, table, result, fits)
    write_json(output, result, inputs=(data,))
    return result


def synth_gonio(output, *, model="ct5", mixtures=True, noise_rel=0.0, noise_abs=0.0, seed=0,
                xyz_only=False, convention="guide", illuminant=GONIO_CONDITIONS[0],
                observer=GONIO_CONDITIONS[1], truth=None) -> dict:
    """``appear synth-gonio``: write synthetic gonio data (CSV) and optionally the true parameters.

    Parameters
    ----------
    output : str or path_like
        The CSV written.
    model : str, optional
        The BRDF model generating the data.
    mixtures : bool, optional
        Add the nine test mixtures (:data:`~appear_cli.brdf.synthetic.TEST_MIXTURES`) to the
        primaries.
    noise_rel : float, optional
        Relative noise sigma.
    noise_abs : float, optional
        Absolute noise sigma.
    seed : int, optional
        Seed of the noise.
    xyz_only : bool, optional
        XYZ columns (Y = 100) instead of spectra.
    convention : str, optional
        Angle sign convention written, ``"guide"`` or ``"seed"``.
    illuminant : str, optional
        Illuminant of the table's XYZ (D65 by default, :data:`~appear_cli.defaults.GONIO_CONDITIONS`).
    observer : str, optional
        ``"2"`` or ``"10"`` (degrees; 10 by default).
    truth : str or path_like, optional
        JSON file for the true parameters (both files or neither are written).

    Returns
    -------
    dict
        ``samples``, ``geometries``, ``rows`` and ``truth``.

    Raises
    ------
    AppearError
        ``truth`` naming the output, or a bad noise sigma.
    """
    import contextlib

    from appear_cli.brdf import synthetic
    from appear_cli.fileio import atomic_output, dumps_json

    if truth and Path(truth).resolve() == Path(output).resolve():
        raise AppearError("--truth names the same file as --output", where=str(truth))
    ss = synthetic.generate(model, synthetic.TEST_MIXTURES if mixtures else None, True, noise_rel,
                            noise_abs, seed, illuminant=illuminant, observer=observer)
    t = ss.truth()
    # Both files or neither: the output's folder and the truth's are checked before either is written.
    with atomic_output(output) as tmp_out, \
            (atomic_output(truth) if truth else contextlib.nullcontext()) as tmp_truth:
        tmp_out.write_text(synthetic.to_csv(ss, xyz_only=xyz_only, convention=convention),
                           encoding="utf-8", newline="\n")
        if truth:
            tmp_truth.write_text(dumps_json(t), encoding="utf-8", newline="\n")
    return {"samples": len(ss.names), "geometries": int(len(ss.theta_i) // len(ss.names)),
            "rows": int(len(ss.theta_i)), "truth": t}


def estimate_brdf(train, output, *, test=None, training=("W", "C", "M", "Y"), predictions=None,
                  plots=None, convention=None, quantity=None, illuminant=GONIO_CONDITIONS[0],
                  observer=GONIO_CONDITIONS[1], samples=None, bases_diffuse=None, bases_specular=None) -> dict:
    """``appear estimate-brdf``: Article IV on a training table, predict the test samples.

    Parameters
    ----------
    train : str or path_like
        Gonio table with the training samples.
    output : str or path_like
        The JSON report written.
    test : str or path_like, optional
        Gonio table of the samples to predict (default ``train``).
    training : sequence of str, optional
        The training samples.
    predictions : str or path_like, optional
        Gonio CSV of the predicted tables.
    plots : str or path_like, optional
        Folder for luminance and patch plots of the estimates.
    convention, quantity, illuminant, observer
        As :func:`fit_brdf`.
    samples : sequence of str, optional
        Test samples (default: all that are not training samples).
    bases_diffuse : str, optional
        ``"45:0,60:65"``-style base geometries of diffuse targets (degrees).
    bases_specular : str, optional
        The same for specular targets.

    Returns
    -------
    report : dict
        :func:`appear_cli.brdf.estimate.estimate_table`'s report, with ``plots`` when written.
    """
    from appear_cli.brdf.estimate import BASES_DIFFUSE, BASES_SPECULAR, estimate_table, parse_bases
    from appear_cli.fileio import write_json, write_text
    from appear_cli.io.gonio import format_gonio_csv, read_gonio

    tr = read_gonio(train, convention=convention, quantity=quantity, illuminant=illuminant, observer=observer)
    te = tr if test is None else read_gonio(test, convention=convention, quantity=quantity,
                                           illuminant=illuminant, observer=observer)
    bd = parse_bases(bases_diffuse) if bases_diffuse else BASES_DIFFUSE
    bs = parse_bases(bases_specular) if bases_specular else BASES_SPECULAR
    report, preds = estimate_table(tr, te, tuple(training), samples, bd, bs)
    inputs = (train,) if test is None else (train, test)
    if predictions:
        names, ti, trr, vals = [], [], [], []
        for s, (geo, est, _) in preds.items():
            names += [s] * len(geo)
            ti.append(geo[:, 0])
            trr.append(geo[:, 1])
            vals.append(est)
        if report["channels"] == "spectral":
            cols = [f"nm{int(w) if float(w).is_integer() else w}" for w in te.grid.wavelengths]
            v = np.concatenate(vals)
        else:
            cols = ["X", "Y", "Z"]
            v = np.concatenate(vals) * 100.0
        write_text(predictions, format_gonio_csv(names, np.concatenate(ti), np.concatenate(trr), v, cols,
                                                 comments=["Article IV estimates (appear estimate-brdf)",
                                                           "quantity = reflectance-factor"]),
                   inputs=inputs)
    if plots:
        report["plots"] = _estimate_plots(plots, te, preds, report["channels"])
    write_json(output, report, inputs=inputs)
    return report


def _estimate_plots(out_dir, table, preds, channels) -> list:
    from appear_cli import colorimetry
    from appear_cli.brdf.plots import plot_luminance, plot_patches

    out = Path(out_dir)
    if not out.is_dir():
        out.mkdir(parents=True)
    Wm = None if channels == "xyz" else colorimetry.weighting_matrix(table.grid, table.illuminant, table.observer)
    written = []
    for s, (geo, est, meas) in preds.items():
        ok = np.isfinite(meas).all(1)
        e = est[ok] @ Wm if Wm is not None else est[ok] * 100
        m = meas[ok] @ Wm if Wm is not None else meas[ok] * 100
        ti, tr = geo[ok, 0], geo[ok, 1]
        curves = {}
        for t in sorted(set(ti.tolist())):
            k = np.flatnonzero(ti == t)
            k = k[np.argsort(tr[k])]
            curves[t] = (tr[k], e[k, 1])
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(s))
        plot_luminance(out / f"{safe}_luminance.png", f"{s} (Article IV estimate)", ti, tr, m[:, 1], curves,
                       labels=("measured", "estimated"))
        plot_patches(out / f"{safe}_patches.png", f"{s}", ti, tr, m, np.maximum(e, 0), table.white,
                     labels=("measured", "estimated"))
        written += [f"{safe}_luminance.png", f"{safe}_patches.png"]
    return written


def interpolate_brdf(primaries, input_path, output, *, xyz_scale=None, xyz_source="model", slopes=None,
                     slope_deg=None, quiet=True, gonio=False, illuminant=GONIO_CONDITIONS[0],
                     observer=GONIO_CONDITIONS[1], convention=None, quantity=None) -> dict:
    """``appear interpolate-brdf``: Article V (optionally after the Article VIII slope adjustment).

    Parameters
    ----------
    primaries : str or path_like
        The ``fit-brdf`` output of the primaries.
    input_path : str or path_like
        XYZ table (CSV) or 3-channel TIFF; with ``gonio=True`` a gonio table.
    output : str or path_like
        Parameter table (CSV) or TIFF; with ``gonio=True`` a JSON report.
    xyz_scale : float, optional
        The Y of the perfect diffuser in the input (default 100 for CSV, 1 for TIFF).
    xyz_source : str, optional
        ``"model"`` or ``"measured"`` 45:0 XYZ of the primaries.
    slopes : str or path_like, optional
        A slopes file: adjust the XYZ to ``slope_deg`` first (tables only).
    slope_deg : float, optional
        The slope angle, 0-90 degrees (with ``slopes``).
    quiet : bool, optional
        No progress on stderr.
    gonio : bool, optional
        Evaluate on a gonio table (:func:`appear_cli.brdf.interpolate.evaluate_on_gonio`).
    illuminant, observer, convention, quantity
        As :func:`fit_brdf` (for ``gonio=True``).

    Returns
    -------
    summary : dict
        Counts and the model name (and the report with ``gonio=True``).

    Raises
    ------
    AppearError
        ``slopes`` without a valid ``slope_deg`` or with a TIFF, or bad inputs.
    """
    from appear_cli.brdf.interpolate import evaluate_on_gonio, interpolate_file, load_fit

    fit = load_fit(primaries)
    if gonio:
        from appear_cli.fileio import write_json
        from appear_cli.io.gonio import read_gonio

        table = read_gonio(input_path, convention=convention, quantity=quantity, illuminant=illuminant,
                           observer=observer)
        rep = evaluate_on_gonio(fit, table, xyz_source=xyz_source, where=str(primaries))
        write_json(output, rep, inputs=(input_path, primaries))
        return {"rows": len(rep["samples"]), "model": rep["model"], "report": rep}
    if slopes is not None:
        if slope_deg is None:
            raise AppearError("--slopes needs --slope (the slope angle in degrees)")
        if not 0.0 <= float(slope_deg) <= 90.0:  # also refuses NaN
            raise AppearError(f"--slope {slope_deg}: a slope angle is between 0 and 90 degrees")
        from appear_cli.brdf.slope import SlopeAdjustment
        from appear_cli.brdf.interpolate import Interpolator, read_xyz_table, write_parameter_table

        if Path(input_path).suffix.lower() in (".tif", ".tiff"):
            raise AppearError("--slopes works on XYZ tables; for images use appear softproof")
        adj = SlopeAdjustment.from_file(slopes)
        itp = Interpolator.from_fit(fit, where=str(primaries), xyz_source=xyz_source)
        ids, xyz = read_xyz_table(input_path)
        xyz = xyz * (100.0 / (xyz_scale or 100.0))
        xs = adj.adjust(xyz, np.full(len(xyz), float(slope_deg)))
        write_parameter_table(output, itp, ids, xs, inputs=(input_path, primaries, slopes))
        return {"rows": len(ids), "model": itp.model.name, "slope_deg": float(slope_deg)}
    return interpolate_file(primaries, input_path, output, xyz_scale, xyz_source, quiet=quiet)
