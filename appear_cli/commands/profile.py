"""``appear make-profile``: iccMAX XML profiles from model files (issue #8)."""

from __future__ import annotations

import click

from appear_cli.commands._options import RegistryChoice, quiet_option

#: The kinds are the emission registry's (``appear_cli.iccmax.emit.KINDS``), read when needed.
KIND_CHOICE = RegistryChoice("appear_cli.iccmax.emit", "KINDS")


@click.command("make-profile")
@click.argument("kind", type=KIND_CHOICE)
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

    from appear_cli.iccmax.emit.jobs import make_profile_file
    from appear_cli.progress import info

    report = make_profile_file(kind, model_path, output, clut_points=clut_points, form=form, normal=normal,
                               encoding=encoding, use_clut=use_clut, slopes_path=slopes_path, date=date,
                               description=description, copyright=copyright_, report_path=report_path,
                               plot_path=plot_path, quiet=quiet)
    info(f"{output}: {kind} profile; " + json.dumps(report, sort_keys=True), quiet)


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [make_profile_command]
