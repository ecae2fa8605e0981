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
    """The model dict of ``--model``: a JSON file, or for the MID/MVIS kinds the name of a
    registered BRDF model (``ward``, ``ct5``, ...) when no such file exists."""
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
    """Write the profile of ``kind`` for the model at ``model_path`` to ``output`` (``.xml``:
    the reference XML; ``.icc``/``.icm``: binary ICC.2; any other extension refused) and
    the optional ``report_path`` (JSON) and ``plot_path`` (check sheet PNG); returns the
    report (what was encoded). Progress by step on stderr unless ``quiet``."""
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
