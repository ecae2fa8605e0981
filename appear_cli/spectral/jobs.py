"""One library function per spectral command (a notebook calls these; the CLI only parses).

* :func:`fit_spectral` -> ``appear fit-spectral``
* :func:`estimate_spectral` -> ``appear estimate-spectral``
* :func:`evaluate_spectral` -> ``appear evaluate-spectral``
* :func:`compare_spectra` -> ``appear metrics``
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID, EVALUATION_ILLUMINANTS, Grid
from appear_cli.errors import AppearError
from appear_cli.fileio import write_json
from appear_cli.io.cgats import cgats_writer, format_rows, spectral_wavelength
from appear_cli.io.spectra import read_spectra, read_xyz
from appear_cli.progress import Progress, info
from appear_cli.spectral.estimators import fit_estimator, load_estimator

TIFF_SUFFIXES = (".tif", ".tiff")
#: Rows of an XYZ table estimated between two progress reports.
TABLE_BLOCK = 65536


def load_training(path, grid: Grid = DEFAULT_GRID, extrapolation: str = "linear"):
    """A training set: a spectral file, or ``"cie2017"`` / ``"demo"`` for the CIE 2017 99 CES.

    Parameters
    ----------
    path : str or path_like
        A CGATS / CSV spectral file, or ``"cie2017"`` (``"demo"``).
    grid : Grid, optional
        The wavelengths the spectra are read onto (380:730:10 nm by default).
    extrapolation : str, optional
        How bands outside the file's range are filled (:func:`appear_cli.io.spectra.read_spectra`).

    Returns
    -------
    SpectralSet
        Reflectance factors ``(N, grid.n)`` in [0, 1], names and a reading report.
    """
    if str(path).lower() in ("cie2017", "demo"):
        from appear_cli.spectral import demo_training_set

        return demo_training_set(grid)
    return read_spectra(path, grid, extrapolation)


def reading_note(sset) -> str:
    """One line saying what reading did to a spectral set (scale, interpolation, extrapolation).

    Parameters
    ----------
    sset : SpectralSet
        A set from :func:`load_training`.

    Returns
    -------
    str
        The note (the source, its range and step, the grid, the scale found).
    """
    r = sset.report
    lo, hi = r.get("source_range_nm", ["?", "?"])
    text = (f"{sset.source}: {len(sset)} spectra, {lo}-{hi} nm step {r.get('source_step_nm', '?')} -> "
            f"{r.get('grid', sset.grid)}; {r.get('scale', '')}")
    if r.get("interpolated"):
        text += "; interpolated (linear)"
    if r.get("extrapolated_nm"):
        text += f"; extrapolated ({r['extrapolation']}) at {len(r['extrapolated_nm'])} wavelengths"
        if r.get("extrapolated_values_clipped_at_0"):
            text += f", {r['extrapolated_values_clipped_at_0']} values clipped at 0"
    return text


def fit_spectral(train, method: str, output=None, *, grid: Grid = DEFAULT_GRID, illuminant="D50",
                 observer="2", extrapolation: str = "linear", options: dict | None = None) -> dict:
    """Fit ``method`` on the spectra in ``train``; write the model JSON (``appear fit-spectral``).

    Article II, eq. 2.2-2.9.

    Parameters
    ----------
    train : str or path_like
        The training spectra (:func:`load_training`).
    method : str
        An estimator of :data:`appear_cli.spectral.estimators.ESTIMATORS` (``pi``, ``wpi``,
        ``wpca``, ``poly3`` ...).
    output : str or path_like, optional
        The model JSON to write.
    grid : Grid, optional
        As :func:`load_training`.
    illuminant, observer : str, optional
        The conditions of the XYZ the model estimates from (D50, 2 degree by default).
    extrapolation : str, optional
        As :func:`load_training`.
    options : dict, optional
        The estimator's own options (:func:`parse_options`).

    Returns
    -------
    dict
        The model (what the JSON holds), with the training set's reading report.
    """
    sset = load_training(train, grid, extrapolation)
    est = fit_estimator(method, sset, grid, illuminant, observer, **(options or {}))
    model = est.to_model()
    model["training"]["reading"] = sset.report
    if output is not None:
        write_json(output, model, inputs=(train,))
    return model


def read_model(path):
    """The estimator of a model file written by :func:`fit_spectral`.

    Parameters
    ----------
    path : str or path_like
        The model JSON.

    Returns
    -------
    Estimator
        Ready to predict.

    Raises
    ------
    AppearError
        A missing or unreadable file, bad JSON or a model that does not load (naming the file).
    """
    from appear_cli.fileio import read_json

    p = Path(path)
    model = read_json(p, "model file")       # file checks, size cap, UTF-8, nesting, NaN
    try:
        return load_estimator(model)
    except AppearError as exc:
        raise AppearError(str(exc), where=str(p)) from None


def estimate_spectral(model_path, input_path, output_path, *, xyz_scale: str = "auto",
                      quiet: bool = False) -> dict:
    """Estimate reflectances for the XYZ in ``input_path`` (``appear estimate-spectral``).

    The model is the one in ``model_path``.

    Tables (CGATS / CSV with ``XYZ_X, XYZ_Y, XYZ_Z``) give a CGATS table (``.csv`` output: a
    CSV, one row per sample) with the input's other columns kept and ``SPECTRAL_NM_xxx``
    fields. A spectral table without XYZ fields (or ``cie2017``) is taken as the measured
    reference: its XYZ under the model's illuminant and observer are estimated (a round trip). A 3-channel TIFF (XYZ; float samples on the Y = 1 scale unless ``xyz_scale`` is
    ``100``, 8/16-bit divided by 255/65535) gives a float32 TIFF with one sample per band,
    streamed block by block. Tables stream too (65,536 rows at a time).

    Parameters
    ----------
    model_path : str or path_like
        A model of :func:`fit_spectral`.
    input_path : str or path_like
        The XYZ (table or TIFF), or a spectral table / ``cie2017`` for a round trip.
    output_path : str or path_like
        CGATS / ``.csv`` for a table, float32 ``.tif`` for a TIFF.
    xyz_scale : {"auto", "1", "100"}, optional
        The input's XYZ scale (tables: ``auto`` detects Y = 1 or 100; TIFF: ``auto`` is Y = 1).
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        The report (rows or pixels, grid, the XYZ scale found, the estimator's notes).
    """
    est = read_model(model_path)
    inp, out = Path(input_path), Path(output_path)
    inputs = (model_path,) + (() if str(input_path).lower() in ("cie2017", "demo") else (inp,))
    from appear_cli.io.tiff import refuse_other_image

    refuse_other_image(inp)
    if inp.suffix.lower() in TIFF_SUFFIXES:
        if out.suffix.lower() not in TIFF_SUFFIXES:
            raise AppearError("a TIFF input needs a TIFF output (.tif)", where=str(out))
        return _estimate_tiff(est, inp, out, xyz_scale, quiet)
    if out.suffix.lower() in TIFF_SUFFIXES:
        raise AppearError("a table input gives a table output (CGATS or .csv), not a TIFF", where=str(out))
    from appear_cli.fileio import check_output

    check_output(out, inputs)                 # before the input is read
    source = _xyz_input(est, input_path, xyz_scale)
    wl = est.grid.wavelengths
    spec_fields = [f"SPECTRAL_NM_{_wl(w)}" for w in wl]
    # the input's own spectral or XYZ columns are replaced by ours
    keep = [k for k in source.other
            if spectral_wavelength(k) is None and k.upper() not in ("XYZ_X", "XYZ_Y", "XYZ_Z")]
    csv_out = out.suffix.lower() == ".csv"
    if not csv_out:
        fields = keep + ["XYZ_X", "XYZ_Y", "XYZ_Z"] + spec_fields
        keywords = [("DESCRIPTOR", f"spectra estimated by appear ({est.name})"),
                    ("ORIGINATOR", "appear estimate-spectral"),
                    ("KEYWORD", "APPEAR_METHOD"), ("APPEAR_METHOD", est.name),
                    ("KEYWORD", "APPEAR_TRAINING_DIGEST"), ("APPEAR_TRAINING_DIGEST", est.training["digest"]),
                    ("ILLUMINATION_NAME", est.illuminant.name), ("OBSERVER_ANGLE", est.observer)]
    prog = Progress("estimate-spectral", total=source.n, quiet=quiet)
    n_bad = n_negative = 0
    with contextlib.ExitStack() as stack:
        if csv_out:
            from appear_cli.fileio import atomic_output

            tmp = stack.enter_context(atomic_output(out, inputs=inputs))
            fh = stack.enter_context(open(tmp, "w", encoding="utf-8", newline="\n"))
            head = (keep or ["SAMPLE_NAME"]) + ["XYZ_X", "XYZ_Y", "XYZ_Z"] + [str(_wl(w)) for w in wl]
            fh.write(",".join(_csv(h) for h in head) + "\n")
        else:
            writer = stack.enter_context(cgats_writer(out, fields, source.n, keywords, inputs=inputs))
        # the table in blocks of TABLE_BLOCK rows: read, estimated and written, then dropped
        for xs in source.chunks(TABLE_BLOCK):
            R = est.predict(xs.xyz)
            bad = ~np.isfinite(R).all(axis=1)
            if bad.any():
                R[bad] = 0.0
                n_bad += int(bad.sum())
            n_negative += int((R < 0).any(axis=1).sum())
            xyz_text = format_rows(xs.xyz, 4, "\t" if not csv_out else ",")
            r_text = format_rows(R, 8, "\t" if not csv_out else ",")
            if csv_out:
                text_cells = ([[xs.columns[k][i] for k in keep] for i in range(len(xs.names))] if keep
                              else [[nm] for nm in xs.names])
                fh.write("".join(",".join(_csv(c) for c in cells) + "," + a + "," + b + "\n"
                                 for cells, a, b in zip(text_cells, xyz_text, r_text)))
            else:
                text_cells = [[xs.columns[k][i] for k in keep] for i in range(len(xs.names))]
                writer.write_lines([("\t".join(_quote_cgats(c) for c in cells) + "\t" if cells else "")
                                    + a + "\t" + b for cells, a, b in zip(text_cells, xyz_text, r_text)])
            prog.advance(len(xs.names))
    prog.close()
    if n_bad:
        est.last_report["no_estimate_written_as_0"] = n_bad
    return {"samples": source.n, "method": est.name, "grid": str(est.grid), "illuminant": est.illuminant.name, "observer": est.observer, "input": source.report,
            "negative_values": n_negative, "notes": dict(est.last_report)}


class _SpectraAsXyz:
    """A spectral table read as the XYZ to estimate (under the model's illuminant and
    observer), block by block: ``n``, ``other``, :meth:`chunks`, ``report`` (complete once
    :meth:`chunks` has run)."""

    def __init__(self, est, stream):
        self.est, self.stream = est, stream.scan()
        self.n = stream.n
        src = stream.source
        self.other = ([src.fields[i] for i in stream.other] if stream.whole is None
                      else list(stream.whole.columns))
        self.report = None

    def chunks(self, size: int):
        from appear_cli.io.spectra import XyzSet

        est, stream = self.est, self.stream
        for sset in stream.chunks(size):
            yield XyzSet(names=sset.names, xyz=sset.reflectance @ est.A, columns=sset.columns,
                         source=sset.source)
        self.report = {"format": stream.report.get("format"), "samples": self.n,
                       "xyz_from_spectra": f"{est.illuminant.name}, {est.observer} deg (model's source colorimetry)",
                       "xyz_scale_in_file": "Y = 100 (computed)", "reading": stream.report}


class _Whole:
    """A spectral set held in memory (``cie2017``) read as :class:`_SpectraAsXyz` reads a stream."""

    def __init__(self, sset):
        self.whole, self.n, self.report, self.source = sset, len(sset), sset.report, None

    def scan(self):
        return self

    def chunks(self, size: int):
        for i in range(0, len(self.whole), size):
            yield self.whole.subset(np.arange(i, min(i + size, len(self.whole))))


def _xyz_input(est, path, xyz_scale: str):
    """XYZ to estimate, streamed: an XYZ table (:class:`~appear_cli.io.spectra.XyzStream`),
    or the XYZ (model illuminant/observer) of a spectral table
    (:class:`~appear_cli.io.spectra.SpectraStream`). Only the header decides which: a
    table with no spectral fields is reported as missing its XYZ fields."""
    from appear_cli.io.spectra import SpectraStream, XyzStream, has_xyz_fields

    if str(path).lower() in ("cie2017", "demo"):
        return _SpectraAsXyz(est, _Whole(load_training(path, est.grid)))
    if not has_xyz_fields(path):
        try:
            stream = SpectraStream(path, est.grid)
        except AppearError:
            return XyzStream(path, xyz_scale)  # neither: report the missing XYZ fields
        return _SpectraAsXyz(est, stream)
    return XyzStream(path, xyz_scale)


def _wl(w) -> str:
    w = float(w)
    return str(int(w)) if w.is_integer() else f"{w:g}"


def _quote_cgats(s: str) -> str:
    """A text cell of a CGATS row as :func:`~appear_cli.io.cgats.cgats_row` writes it."""
    from appear_cli.io.cgats import is_plain_number, quote_value

    return s if is_plain_number(s) else quote_value(s)


def _csv(s: str) -> str:
    s = str(s)
    return '"' + s.replace('"', '""') + '"' if any(c in s for c in ',"\n') else s


def _estimate_tiff(est, inp: Path, out: Path, xyz_scale: str, quiet: bool) -> dict:
    from appear_cli.io.tiff import TiffWriter, open_tiff, require_finite, to_unit_float

    if xyz_scale not in ("auto", "1", "100"):
        raise AppearError(f"unknown XYZ scale {xyz_scale!r}; use auto, 1 or 100")
    factor = 1.0 if xyz_scale == "100" else 100.0
    with open_tiff(inp) as r:
        if r.channels != 3:
            raise AppearError(f"expected a 3-channel XYZ image, found {r.channels} channels", where=str(inp))
        meta = {"format": "appear-spectral-image", "version": 1, "method": est.name, "grid": str(est.grid),
                "channels": [f"SPECTRAL_NM_{_wl(w)}" for w in est.grid.wavelengths],
                "illuminant": est.illuminant.name, "observer": est.observer,
                "training_digest": est.training["digest"]}
        prog = Progress("estimate-spectral", total=r.height, quiet=quiet)
        with TiffWriter(out, r.width, r.height, est.grid.n, "float32", metadata=meta, inputs=(inp,)) as w:
            for y0, block in r.blocks():
                require_finite(block, y0, inp)
                xyz = to_unit_float(block).astype(float) * factor
                R = est.predict(xyz)
                bad = ~np.isfinite(R)
                if bad.any():
                    R[bad] = 0.0
                    est.last_report["no_estimate_written_as_0"] = est.last_report.get(
                        "no_estimate_written_as_0", 0) + int(bad.any(axis=-1).sum())
                w.write(R.astype(np.float32))
                prog.advance(block.shape[0])
        prog.close()
        return {"pixels": r.width * r.height, "width": r.width, "height": r.height, "method": est.name, "illuminant": est.illuminant.name, "observer": est.observer,
                "grid": str(est.grid), "xyz_scale_in_file": "Y = 100" if factor == 1.0 else "Y = 1",
                "notes": dict(est.last_report)}


def evaluate_spectral(train, test=None, *, kfold: int = 5, methods=None, illuminants=EVALUATION_ILLUMINANTS,
                      seed: int = 0, json_path=None, plots=None, grid: Grid = DEFAULT_GRID, source="D50",
                      observer="2", extrapolation="linear", quiet: bool = False, timing: bool = True,
                      options: dict | None = None):
    """Article II Test 1 or Test 2 of the estimators (``appear evaluate-spectral``).

    Test 1 (``test`` None): k-fold within ``train``; Test 2: trained on ``train``, tested on
    ``test``.

    Parameters
    ----------
    train, test : str or path_like
        The spectral sets (:func:`load_training`); ``test`` None for the k-fold test.
    kfold : int, optional
        Folds of Test 1.
    methods : list of str, optional
        The estimators compared (all by default).
    illuminants : list of str, optional
        The illuminants of the colour differences.
    seed : int, optional
        The fold shuffle's seed.
    json_path, plots : str or path_like, optional
        The results JSON, a folder of PNG plots.
    grid : Grid, optional
        As :func:`load_training`.
    source, observer : str, optional
        The conditions of the XYZ estimated from.
    extrapolation : str, optional
        As :func:`load_training`.
    quiet : bool, optional
        No progress on stderr.
    timing : bool, optional
        False writes 0 for the fit / predict seconds (byte-identical JSON).
    options : dict, optional
        Method -> estimator options (:func:`method_options`).

    Returns
    -------
    Evaluation
        Its ``summary`` is what the JSON holds.
    """
    from appear_cli.spectral.evaluation import evaluate
    from appear_cli.spectral.plots import write_plots

    tr = load_training(train, grid, extrapolation)
    te = load_training(test, grid, extrapolation) if test is not None else None
    methods = list(methods) if methods else None
    from appear_cli.spectral.estimators import METHOD_ORDER

    n_fits = len(methods or METHOD_ORDER) * (1 if te is not None else kfold)
    prog = Progress("evaluate-spectral", total=n_fits, quiet=quiet)
    info(reading_note(tr), quiet)
    if te is not None:
        info(reading_note(te), quiet)
    ev = evaluate(tr, te, kfold, methods, illuminants, source, observer, seed, options=options, progress=prog,
                  timing=timing)
    prog.close()
    ev.summary["reading"] = {"train": tr.report, "test": te.report if te is not None else tr.report}
    inputs = tuple(p for p in (train, test) if p is not None and str(p).lower() not in ("cie2017", "demo"))
    if json_path is not None:
        write_json(json_path, ev.summary, inputs=inputs)
    if plots is not None:
        write_plots(ev, plots)
    return ev


def compare_spectra(reference, estimate, json_path=None, *, grid: Grid = DEFAULT_GRID, source="D50",
                    illuminants=EVALUATION_ILLUMINANTS, observer="2", extrapolation="linear",
                    ci_weights: dict | None = None, plots=None, quiet: bool = True) -> dict:
    """Every metric between two spectral files, sample by sample (``appear metrics``).

    Samples are matched by order (Article II and IX metrics).

    Parameters
    ----------
    reference, estimate : str or path_like
        The spectral sets (:func:`load_training`), of equal length.
    json_path : str or path_like, optional
        All metrics as JSON.
    grid : Grid, optional
        As :func:`load_training`.
    source : str, optional
        The illuminant of the estimation.
    illuminants : list of str, optional
        The illuminants of the colour differences.
    observer : str, optional
        The CIE observer.
    extrapolation : str, optional
        As :func:`load_training`.
    ci_weights : dict, optional
        Weights of the combined index (:data:`appear_cli.spectral.metrics.CI_WEIGHTS`).
    plots : str or path_like, optional
        A folder for PNG plots.
    quiet : bool, optional
        No progress (by step: reading, metrics, JSON, plots) on stderr.

    Returns
    -------
    dict
        Summaries and per-sample values of every metric.
    """
    from appear_cli.progress import Progress
    from appear_cli.spectral import metrics as M

    prog = Progress("metrics", total=3 + (json_path is not None) + (plots is not None), quiet=quiet)
    ref = load_training(reference, grid, extrapolation)
    prog.advance()
    est = load_training(estimate, grid, extrapolation)
    prog.advance()
    if len(ref) != len(est):
        raise AppearError(f"the reference has {len(ref)} samples, the estimate {len(est)}: they are compared "
                          "sample by sample", where=str(estimate))
    ills = list(illuminants)
    if source not in ills:
        ills = [source] + ills
    per = M.all_metrics(ref.reflectance, est.reflectance, grid, source, ills, observer, ci_weights)
    prog.advance()
    keys = list(per)
    result = {
        "reference": ref.source, "estimate": est.source, "n": len(ref), "grid": str(grid),
        "source_illuminant": source, "observer": str(observer), "illuminants": ills,
        "ci_weights": ci_weights or M.CI_WEIGHTS,
        "reading": {"reference": ref.report, "estimate": est.report},
        "summary": {k: {s: float(np.round(v, 10)) for s, v in M.summarise(per[k]).items()} for k in keys},
        "samples": [{"name": ref.names[i], **{k: float(np.round(per[k][i], 10)) for k in keys}}
                    for i in range(len(ref))],
    }
    if json_path is not None:
        write_json(json_path, result, inputs=tuple(p for p in (reference, estimate)
                                                   if str(p).lower() not in ("cie2017", "demo")))
        prog.advance()
    if plots is not None:
        from appear_cli.spectral.plots import metrics_plots

        metrics_plots(ref.reflectance, est.reflectance, per, grid.wavelengths, plots, ref.names, ills)
        prog.advance()
    prog.close()
    return result


def format_metrics(result: dict) -> str:
    """A text table of the metric summaries of :func:`compare_spectra`.

    Parameters
    ----------
    result : dict
        What :func:`compare_spectra` returns.

    Returns
    -------
    str
        One line a metric: mean, 95th percentile and maximum.
    """
    lines = [f"{result['n']} samples: {result['reference']} vs {result['estimate']} "
             f"(source {result['source_illuminant']}, {result['observer']} deg)",
             f"{'metric':22s} {'mean':>10s} {'p95':>10s} {'max':>10s}"]
    for k, s in result["summary"].items():
        lines.append(f"{k:22s} {s['mean']:10.4f} {s['p95']:10.4f} {s['max']:10.4f}")
    return "\n".join(lines)


def parse_options(pairs) -> dict:
    """``["e=0.02", "variant=llss"]`` -> ``{"e": 0.02, "variant": "llss"}`` (numbers parsed).

    Parameters
    ----------
    pairs : iterable of str
        ``NAME=VALUE`` texts (``--option``).

    Returns
    -------
    dict
        Integers and floats parsed, other values kept as text.
    """
    out = {}
    for p in pairs or ():
        if "=" not in p:
            raise AppearError(f"option {p!r}: expected NAME=VALUE")
        k, v = p.split("=", 1)
        try:
            val = int(v)
        except ValueError:
            try:
                val = float(v)
            except ValueError:
                val = v
        out[k.strip()] = val
    return out


def method_options(pairs, methods) -> dict:
    """``--option`` values of evaluate-spectral: ``[METHOD:]NAME=VALUE`` -> ``{method: {name: value}}``.

    Without ``METHOD:`` the option goes to every method in ``methods`` that accepts ``NAME``
    (``e`` to wpi and wpca); an option that no selected method accepts is a user mistake.

    Parameters
    ----------
    pairs : iterable of str
        The ``--option`` texts.
    methods : list of str
        The evaluated methods.

    Returns
    -------
    dict
        Method -> its options.
    """
    from appear_cli.spectral.estimators import get_estimator_class

    out: dict = {}
    for p in pairs or ():
        target, _, rest = p.partition(":") if ":" in p.split("=", 1)[0] else ("", "", p)
        (name, value), = parse_options([rest]).items()
        targets = [target.strip().lower()] if target else list(methods)
        if target and targets[0] not in methods:
            raise AppearError(f"option {p!r}: method {targets[0]!r} is not among the evaluated methods")
        takers = [m for m in targets if name in get_estimator_class(m).option_names]
        if not takers:
            raise AppearError(f"option {p!r}: no evaluated method accepts {name!r}")
        for m in takers:
            out.setdefault(m, {})[name] = value
    return out


def parse_illuminants(text: str | None):
    """``"D50,D65,A"`` -> the illuminant names, each checked (:func:`appear_cli.colorimetry.get_illuminant`).

    Parameters
    ----------
    text : str or None
        Comma-separated names; None or empty for the evaluation's default set.

    Returns
    -------
    list of str
        The names.
    """
    from appear_cli.colorimetry import get_illuminant

    if not text:
        return list(EVALUATION_ILLUMINANTS)
    ills = [p.strip() for p in text.split(",") if p.strip()]
    for ill in ills:
        get_illuminant(ill)
    return ills

