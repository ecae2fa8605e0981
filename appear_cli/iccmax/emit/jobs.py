"""``appear make-profile`` as a library function: read the model, emit, write the extras.

:func:`make_profile_file` is what the command runs (``appear_cli/commands/profile.py`` only
parses options): the model file or, for the MID/MVIS kinds, a registered BRDF model name;
XML or binary by the output's extension; the optional report JSON and check sheet, all
checked before anything is written.
"""

from __future__ import annotations

from pathlib import Path

from appear_cli.errors import AppearError

#: Kinds whose ``--model`` may be a registered BRDF model name instead of a file.
MODEL_NAME_KINDS = ("brdf-mid", "brdf-mvis", "brdf-mvis-normal")


def read_model_arg(path: str, kind: str) -> tuple[dict, str]:
    """The model dict of ``--model``: a JSON file, or for the MID/MVIS kinds a BRDF model name.

    A registered BRDF model name (``ward``, ``ct5``, ...) is taken when no such file exists.

    Parameters
    ----------
    path : str
        The file, or a model name.
    kind : str
        The profile kind (:data:`MODEL_NAME_KINDS` accept names).

    Returns
    -------
    model : dict
        The model file's contents (``{"model": name}`` for a name).
    where : str
        What to name in errors.

    Raises
    ------
    AppearError
        No such file (and not a model name the kind accepts), or a bad JSON file.
    """
    p = Path(path)
    if not p.is_file():
        if kind in MODEL_NAME_KINDS:
            from appear_cli.brdf.models import MODELS

            if path.strip().lower() in MODELS:
                return {"model": path.strip().lower()}, path
        raise AppearError("model file not found", where=path)
    from appear_cli.fileio import read_json

    return read_json(p, "model file"), str(p)


def make_profile_file(kind: str, model_path, output, *, clut_points=None, form="fit", normal=False,
                      encoding="raw", use_clut=False, slopes_path=None, date=None, description=None,
                      copyright=None, report_path=None, plot_path=None, quiet=True) -> dict:
    """Write the profile of ``kind`` for the model at ``model_path`` to ``output``.

    Parameters
    ----------
    kind : str
        A key of :data:`appear_cli.iccmax.emit.KINDS`.
    model_path : str or path_like
        The model file (or, for the MID/MVIS kinds, a BRDF model name).
    output : str or path_like
        ``.xml``: the reference XML; ``.icc``/``.icm``: binary ICC.2; any other extension refused.
    clut_points : int, optional
        CLUT grid points per input (spectral function estimators, brdf-interp CLUT).
    form : str, optional
        MVIS output form, ``"fit"`` or ``"listing"``.
    normal : bool, optional
        brdf-mid: add the channels Nx, Ny, Nz.
    encoding : str, optional
        Channel encoding, ``"raw"`` or ``"unit"``.
    use_clut : bool, optional
        brdf-interp: a sampled CLUT instead of the Article V calculator.
    slopes_path : str or path_like, optional
        brdf-interp: a slopes file (Article VIII adjustment first).
    date : str, optional
        Header date (fixed by default, ``"now"`` for the clock).
    description : str, optional
        The profile description.
    copyright : str, optional
        The copyright text.
    report_path : str or path_like, optional
        JSON report of what was encoded.
    plot_path : str or path_like, optional
        Check sheet PNG (:func:`appear_cli.iccmax.emit.plots.plot_profile`).
    quiet : bool, optional
        No progress on stderr.

    Returns
    -------
    dict
        The report (what was encoded).

    Raises
    ------
    AppearError
        A bad model, kind, option or output; every output is checked before anything is written.
    """
    from appear_cli.fileio import check_output, write_json
    from appear_cli.iccmax.binary.convert import output_format
    from appear_cli.iccmax.emit import make_profile_report, write_profile
    from appear_cli.progress import Progress

    binary_out = output_format(output, hint="") == "icc"   # .xml, or .icc / .icm; others refused
    model, where = read_model_arg(str(model_path), kind)
    options = {"model_path": where, "form": form, "normal": normal, "encoding": encoding,
               "date": date, "description": description, "interp_encoding": "clut" if use_clut else "calc"}
    if copyright is not None:
        options["copyright"] = copyright
    if clut_points is not None:
        options["clut_points"] = clut_points
    inputs = [str(model_path)]
    if slopes_path is not None:
        slopes, _ = read_model_arg(str(slopes_path), "slopes")
        options["slopes"] = slopes
        options["slopes_path"] = str(slopes_path)
        inputs.append(str(slopes_path))
    if plot_path is not None and kind == "brdf-mid":
        raise AppearError("--plot: no check sheet for brdf-mid (it passes its channels unchanged)")
    for extra in (plot_path, report_path):  # checked before the profile is written: all or nothing
        if extra is not None:
            check_output(extra, tuple(inputs) + (str(output),))
    prog = Progress(f"make-profile {kind}", total=1 + (plot_path is not None) + (report_path is not None),
                    quiet=quiet)
    if binary_out:
        from appear_cli.iccmax.binary.convert import write_binary_from_xml

        text, report = make_profile_report(kind, model, options)
        write_binary_from_xml(text, output, inputs=tuple(inputs))
    else:
        report = write_profile(kind, model, output, options, inputs=tuple(inputs))
    prog.advance()
    if plot_path is not None:
        from appear_cli.iccmax.emit.plots import plot_profile

        report.update(plot_profile(kind, output, model, options, plot_path,
                                   inputs=tuple(inputs) + (str(output),)))
        prog.advance()
    if report_path is not None:
        write_json(report_path, report, inputs=tuple(inputs) + (str(output),))
        prog.advance()
    prog.close()
    return report
