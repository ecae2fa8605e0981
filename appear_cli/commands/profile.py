"""``appear make-profile``: iccMAX XML profiles from model files (issue #8)."""

from __future__ import annotations

import click

from appear_cli.commands._options import quiet_option

KIND_NAMES = ("spectral", "spectral-pcs", "spectral-pcs-lab", "brdf-mid", "brdf-mvis", "brdf-mvis-normal", "brdf-interp")


def read_model_arg(path: str, kind: str) -> tuple[dict, str]:
    """The model dict of ``--model``: a JSON file, or for the MID/MVIS kinds the name of a
    registered BRDF model (``ward``, ``ct5``, ...) when no such file exists."""
    import json
    from pathlib import Path

    from appear_cli.errors import AppearError

    p = Path(path)
    if not p.is_file():
        if kind in ("brdf-mid", "brdf-mvis", "brdf-mvis-normal"):
            from appear_cli.brdf.models import MODELS

            if path.strip().lower() in MODELS:
                return {"model": path.strip().lower()}, path
        raise AppearError("model file not found", where=path)
    try:
        return json.loads(p.read_text(encoding="utf-8")), str(p)
    except UnicodeDecodeError:
        raise AppearError("model file is not UTF-8 text", where=path) from None
    except json.JSONDecodeError as exc:
        raise AppearError(f"not valid JSON: {exc.msg}", where=f"{path}:{exc.lineno}") from None


@click.command("make-profile")
@click.argument("kind", type=click.Choice(KIND_NAMES))
@click.option("--model", "model_path", required=True, metavar="MODEL.json",
              help="Model file: appear fit-spectral (spectral) or appear fit-brdf (BRDF kinds; "
                   "MID/MVIS also take a model name such as ward); brdf-interp: the PRIMARIES file.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Profile to write: X.xml (reference XML) or X.icc / X.icm (binary ICC.2).")
@click.option("--clut-points", type=int, default=None,
              help="CLUT grid points per input (spectral function estimators: 17; brdf-interp --clut: 17).")
@click.option("--form", type=click.Choice(["fit", "listing"]), default="fit", show_default=True,
              help="MVIS output: cos(ti) x pi f_r with W on the specular term (fit), or Listing B.3 "
                   "(cos(ti) x f_r x W on both terms).")
@click.option("--normal", is_flag=True, help="brdf-mid: add the normal channels Nx, Ny, Nz.")
@click.option("--encoding", type=click.Choice(["raw", "unit"]), default="raw", show_default=True,
              help="BRDF kinds: multiplex channels as they are (raw), or unit-encoded "
                   "(value - lo)/(hi - lo) in [0,1] with the range in the channel names, for CMMs "
                   "that clip device and MCS values to [0,1] such as the ICC reference; MID, "
                   "MVIS and interp profiles must agree.")
@click.option("--clut", "use_clut", is_flag=True,
              help="brdf-interp: a CLUT sampled from the Article V algorithm (its error reported) "
                   "instead of the algorithm itself in a calculator element.")
@click.option("--slopes", "slopes_path", type=click.Path(dir_okay=False), default=None,
              help="brdf-interp: slopes file (Article VIII) -> a 4th input channel, the slope angle / 90 degrees.")
@click.option("--date", default=None, help="Header date YYYY-MM-DDTHH:MM:SS, or 'now' (default: fixed).")
@click.option("--description", default=None, help="Profile description (default: what it encodes).")
@click.option("--copyright", "copyright_", default=None, help="Copyright text.")
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Also write what was encoded (JSON: encoding, CLUT errors, channels).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Also draw a check sheet (PNG): the profile through the engine beside the "
                   "Python math (spectral, brdf-mvis, brdf-mvis-normal, brdf-interp).")
@quiet_option
def make_profile_command(kind, model_path, output, clut_points, form, normal, encoding, use_clut, slopes_path,
                         date, description, copyright_, report_path, plot_path, quiet):
    """Write an iccMAX profile of KIND for a model file: -o X.xml writes the reference XML
    format, -o X.icc or X.icm the binary form (what iccFromXml makes of that XML).

    KIND: spectral (Listings B.1/B.2: reflectance <-> XYZ), spectral-pcs (XYZ data -> a reflectance
    spectral PCS in D2B0, back in B2D0; the fit-spectral model), spectral-pcs-lab (the same for
    CIELAB data), brdf-mid, brdf-mvis (Listing B.3,
    env tI/tR), brdf-mvis-normal (normals, env lZ/lA/vZ/vA), brdf-interp (Article V, optional
    Article VIII slope channel).
    """
    import json

    from appear_cli.fileio import check_output, write_json
    from appear_cli.iccmax.emit import write_profile
    from appear_cli.progress import info

    from appear_cli.iccmax.binary.convert import output_format

    binary_out = output_format(output, hint="") == "icc"   # .xml, or .icc / .icm; others refused
    model, where = read_model_arg(model_path, kind)
    options = {"model_path": where, "form": form, "normal": normal, "encoding": encoding,
               "date": date, "description": description, "interp_encoding": "clut" if use_clut else "calc"}
    if copyright_ is not None:
        options["copyright"] = copyright_
    if clut_points is not None:
        options["clut_points"] = clut_points
    inputs = [model_path]
    if slopes_path is not None:
        slopes, _ = read_model_arg(slopes_path, "slopes")
        options["slopes"] = slopes
        options["slopes_path"] = slopes_path
        inputs.append(slopes_path)
    if plot_path is not None and kind == "brdf-mid":
        from appear_cli.errors import AppearError

        raise AppearError("--plot: no check sheet for brdf-mid (it passes its channels unchanged)")
    for extra in (plot_path, report_path):  # checked before the profile is written: all or nothing
        if extra is not None:
            check_output(extra, tuple(inputs) + (output,))
    if binary_out:
        from appear_cli.iccmax.binary.convert import write_binary_from_xml
        from appear_cli.iccmax.emit import make_profile_report

        text, report = make_profile_report(kind, model, options)
        write_binary_from_xml(text, output, inputs=tuple(inputs))
    else:
        report = write_profile(kind, model, output, options, inputs=tuple(inputs))
    if plot_path is not None:
        from appear_cli.iccmax.emit.plots import plot_profile

        report.update(plot_profile(kind, output, model, options, plot_path, inputs=tuple(inputs) + (output,)))
    if report_path is not None:
        write_json(report_path, report, inputs=tuple(inputs) + (output,))
    info(f"{output}: {kind} profile; " + json.dumps(report, sort_keys=True), quiet)


COMMANDS = [make_profile_command]
