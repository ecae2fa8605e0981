"""BRDF commands: synth-gonio, fit-brdf, estimate-brdf, interpolate-brdf.

Thin click layer over :mod:`appear_cli.brdf.jobs`; heavy imports happen inside the commands.
"""

from __future__ import annotations

import click

from appear_cli.commands._options import RegistryChoice, gonio_conditions, quiet_option
from appear_cli.defaults import describe

_MODELS = RegistryChoice("appear_cli.brdf.models", "MODELS")
_READ_OPTIONS = [
    click.option("--convention", type=click.Choice(["guide", "seed"]), default=None,
                 help="sign convention of in-plane angles: guide (mirror at theta_r = theta_i, default) "
                      "or seed (the seed's tables, mirror at theta_r = -theta_i)"),
    click.option("--quantity", type=click.Choice(["reflectance-factor", "brdf"]), default=None,
                 help="values are reflectance factors (default for CSV/CGATS) or BRDF in 1/sr "
                      "(multiplied by pi; default for BiRD JSON)"),
    gonio_conditions(),
]


def _read_options(f):
    """Add the options of reading a gonio table: ``--convention``, ``--quantity``, the conditions.

    Parameters
    ----------
    f : callable or click.Command
        As for :func:`~appear_cli.commands._options.quiet_option`.

    Returns
    -------
    callable or click.Command
        ``f`` with the options of ``_READ_OPTIONS``, in the order ``--help`` lists them.
    """
    for opt in reversed(_READ_OPTIONS):
        f = opt(f)
    return f


@click.command("synth-gonio")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="CSV gonio table to write")
@click.option("--model", "-m", default="ct5", show_default=True, type=_MODELS,
              help="BRDF model the data are generated with (its known parameters per sample)")
@click.option("--primaries-only", is_flag=True, help="only the 8 Neugebauer primaries, no test mixtures")
@click.option("--noise-rel", default=0.0, show_default=True, type=float, help="relative noise (sigma)")
@click.option("--noise-abs", default=0.0, show_default=True, type=float, help="absolute noise (sigma)")
@click.option("--seed", default=0, show_default=True, type=int, help="random seed of the noise")
@click.option("--xyz", "xyz_only", is_flag=True, help="write X, Y, Z (Y = 100) instead of spectra")
@click.option("--convention", type=click.Choice(["guide", "seed"]), default="guide", show_default=True,
              help="sign convention of the in-plane angles written: guide (mirror at theta_r = theta_i) "
                   "or seed (the seed's tables, mirror at theta_r = -theta_i)")
@gonio_conditions("illuminant of the XYZ written")
@click.option("--truth", default=None, type=click.Path(dir_okay=False), help="also write the true parameters (JSON)")
@quiet_option
def synth_gonio_cmd(output, model, primaries_only, noise_rel, noise_abs, seed, xyz_only, convention,
                    illuminant, observer, truth, quiet):
    """Write synthetic gonio data of a glossy CMY print (known parameters; see docs/brdf.md)."""
    from appear_cli.brdf.jobs import synth_gonio

    r = synth_gonio(output, model=model, mixtures=not primaries_only, noise_rel=noise_rel, noise_abs=noise_abs,
                    seed=seed, xyz_only=xyz_only, convention=convention, illuminant=illuminant,
                    observer=observer, truth=truth)
    click.echo(f"{r['samples']} samples x {r['geometries']} geometries ({model}, "
               f"{describe(illuminant, observer)}) -> {output}")


@click.command("fit-brdf")
@click.argument("data", type=click.Path(dir_okay=False))
@click.option("--model", "-m", default="ct5", show_default=True, type=_MODELS, help="BRDF model to fit")
@click.option("--objective", default="de00", show_default=True, type=click.Choice(["de00", "rmse", "log"]),
              help="what the fit minimises over a sample's geometries: mean Delta E00 (Article V), "
                   "RMS XYZ error, or RMS error of log(1 + XYZ)")
@click.option("--starts", default=3, show_default=True, type=int, help="Nelder-Mead restarts (deterministic)")
@click.option("--radiance", is_flag=True, help="the seed's radiance form: model times cos(theta_i)")
@click.option("--exclude-invalid", is_flag=True,
              help="drop rows with invalid values or angles (listed in the output) instead of failing")
@click.option("--sample", "samples", multiple=True, help="fit only this sample (repeatable)")
@click.option("--plots", default=None, type=click.Path(file_okay=False), help="folder for PNG plots")
@_read_options
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="fit JSON to write")
@quiet_option
def fit_brdf_cmd(data, model, objective, starts, radiance, exclude_invalid, samples, plots, convention,
                 quantity, illuminant, observer, output, quiet):
    """Fit a BRDF model to every sample of DATA, a gonio table (CSV, CGATS or BiRD JSON)."""
    from appear_cli.brdf.jobs import fit_brdf

    r = fit_brdf(data, output, model=model, objective=objective, starts=starts, plots=plots,
                 convention=convention, quantity=quantity, illuminant=illuminant, observer=observer,
                 radiance=radiance, on_invalid="exclude" if exclude_invalid else "error", samples=samples,
                 quiet=quiet)
    worst = max(s["de00"]["all"]["mean"] for s in r["samples"].values())
    n_exc = len(r["source"]["excluded"])
    click.echo(f"{model}: {len(r['samples'])} samples fitted ({objective}, {describe(r['illuminant'], r['observer'])}), "
               f"worst mean dE00 {worst:.3f}"
               + (f", {n_exc} rows excluded" if n_exc else "") + f" -> {output}")


@click.command("estimate-brdf")
@click.argument("train", type=click.Path(dir_okay=False))
@click.option("--test", default=None, type=click.Path(dir_okay=False),
              help="gonio table of the test samples (default: the non-training samples of TRAIN)")
@click.option("--training", default="W,C,M,Y", show_default=True, help="substrate, C, M, Y sample names")
@click.option("--sample", "samples", multiple=True, help="estimate only this test sample (repeatable)")
@click.option("--bases-diffuse", default=None, metavar="TI:TR,TI:TR",
              help="base geometries for diffuse and near-specular targets (default 45:0,60:65)")
@click.option("--bases-specular", default=None, metavar="TI:TR,TI:TR",
              help="base geometries for specular targets (default 45:45,60:60)")
@click.option("--predictions", default=None, type=click.Path(dir_okay=False), help="write the estimated table (CSV)")
@click.option("--plots", default=None, type=click.Path(file_okay=False), help="folder for PNG plots")
@_read_options
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="report JSON to write")
@quiet_option
def estimate_brdf_cmd(train, test, training, samples, bases_diffuse, bases_specular, predictions, plots,
                      convention, quantity, illuminant, observer, output, quiet):
    """Article IV: per-geometry poly3 in two base reflectances, trained on substrate, C, M, Y.

    TRAIN is the gonio table (CSV, CGATS or BiRD JSON) holding the training samples (see
    --training) and, without --test, the samples to estimate.
    """
    from appear_cli.brdf.jobs import estimate_brdf

    names = tuple(s.strip() for s in training.split(",") if s.strip())
    r = estimate_brdf(train, output, test=test, training=names, predictions=predictions, plots=plots,
                      convention=convention, quantity=quantity, illuminant=illuminant, observer=observer,
                      samples=samples or None, bases_diffuse=bases_diffuse, bases_specular=bases_specular)
    s = r["summary"]
    parts = [f"{reg} dE00 mean {s['de00'][reg]['mean']:.3f}" for reg in ("diffuse", "near_specular", "specular")
             if s.get("de00", {}).get(reg)]
    click.echo(f"{len(r['samples'])} samples estimated at {r['n_target_geometries']} geometries "
               f"({describe(illuminant, observer)}): "
               + ", ".join(parts) + f" -> {output}")


@click.command("interpolate-brdf")
@click.argument("primaries", type=click.Path(dir_okay=False))
@click.argument("input_path", metavar="INPUT", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="CSV for a table input, float32 TIFF for a TIFF input")
@click.option("--xyz-scale", default=None, type=click.Choice(["1", "100"]),
              help="Y of the perfect diffuser in INPUT (default: 100 for tables, 1 for TIFF)")
@click.option("--primaries-xyz", "xyz_source", default="model", show_default=True,
              type=click.Choice(["model", "measured"]),
              help="primaries' 45:0 XYZ: the fitted model's (xyz_045) or the measured one")
@click.option("--slopes", default=None, type=click.Path(dir_okay=False),
              help="slopes file (Article VIII): adjust the flat XYZ to --slope first (the AIB path)")
@click.option("--slope", "slope_deg", default=None, type=float, help="slope angle in degrees (with --slopes)")
@click.option("--gonio", is_flag=True,
              help="INPUT is a gonio table: interpolate each sample's 45:0 XYZ and report dE00 per region "
                   "against its measurements (Article V's evaluation; JSON output)")
@_read_options
@quiet_option
def interpolate_brdf_cmd(primaries, input_path, output, xyz_scale, xyz_source, slopes, slope_deg, gonio,
                         convention, quantity, illuminant, observer, quiet):
    """Article V: BRDF parameters for 45:0 XYZ from the fitted primaries (PRIMARIES.json of fit-brdf).

    INPUT holds the 45:0 XYZ: a table (CSV), a 3-channel TIFF, or with
    --gonio a gonio table.

    \b
    A table input gives a CSV with the columns
      sample, the model's parameters,
      I_X I_Y I_Z   the XYZ interpolated (Y = 100): the input, slope-adjusted with --slopes,
      T_X T_Y T_Z   the weighted mean of the chosen primaries' XYZ (Article V step 4),
                    before the diffuse scaling of step 5,
      n_primaries   how many primaries were mixed,
      dE00_T        Delta E00 between T and I.
    The scaling makes the parameters reproduce I, so a large dE00_T says the input is far
    from any mixture of the primaries, not that the result failed.
    A TIFF input gives a float32 TIFF of the parameters.
    """
    from appear_cli.brdf.jobs import interpolate_brdf

    r = interpolate_brdf(primaries, input_path, output, xyz_scale=float(xyz_scale) if xyz_scale else None,
                         xyz_source=xyz_source, slopes=slopes, slope_deg=slope_deg, quiet=quiet, gonio=gonio,
                         illuminant=illuminant, observer=observer, convention=convention, quantity=quantity)
    n = r.get("rows", r.get("pixels"))
    if gonio:
        s = r["report"]["summary"]["de00"]
        parts = [f"{k} {s[k]['mean']:.3f}" for k in ("all", "diffuse", "near_specular", "specular") if s.get(k)]
        click.echo(f"{r['model']}: {n} samples interpolated, mean dE00 " + ", ".join(parts) + f" -> {output}")
    else:
        click.echo(f"{r['model']}: parameters for {n} inputs -> {output}")


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [synth_gonio_cmd, fit_brdf_cmd, estimate_brdf_cmd, interpolate_brdf_cmd]
