"""Spectral estimation commands: fit-spectral, estimate-spectral, evaluate-spectral, metrics.

Thin click layer over :mod:`appear_cli.spectral.jobs`; heavy imports happen inside the commands.
"""

from __future__ import annotations

import click

from appear_cli.commands._options import RegistryChoice, pcs_conditions, quiet_option
from appear_cli.defaults import describe

#: The estimation methods: the library's registry, read when a value is checked or listed.
METHOD_CHOICE = RegistryChoice("appear_cli.spectral.estimators", "ESTIMATORS", case_sensitive=False)


def _grid(text):
    """The working wavelength grid of ``--grid``.

    Parameters
    ----------
    text : str
        ``START:STOP:STEP`` in nm, e.g. ``380:730:10``.

    Returns
    -------
    appear_cli.colorimetry.Grid
        The grid (:meth:`~appear_cli.colorimetry.Grid.parse`).
    """
    from appear_cli.colorimetry import Grid

    return Grid.parse(text)


@click.command("fit-spectral")
@click.argument("train")
@click.option("--method", "-m", required=True, type=METHOD_CHOICE, help="estimation method")
@pcs_conditions("illuminant", "source illuminant")
@click.option("--grid", "grid_text", default="380:730:10", show_default=True, help="working grid START:STOP:STEP nm")
@click.option("--extrapolation", default="linear", show_default=True, type=click.Choice(["linear", "constant"]),
              help="how spectra narrower than --grid are extended (the summary says which was needed)")
@click.option("--option", "opts", multiple=True, metavar="NAME=VALUE",
              help="method option, e.g. e=0.01 (wpi, wpca), weights=mean1 (wpca), variant=llss (burns), "
                   "planes=36 (waypoint)")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="model JSON to write")
@quiet_option
def fit_spectral_cmd(train, method, illuminant, observer, grid_text, extrapolation, opts, output, quiet):
    """Train a spectral estimator on TRAIN (CGATS/CSV spectra, or cie2017 for the CIE 2017 colour fidelity
    index's 99 colour evaluation samples)."""
    from appear_cli.spectral.jobs import fit_spectral, parse_options

    model = fit_spectral(train, method.lower(), output, grid=_grid(grid_text), illuminant=illuminant,
                         observer=observer, extrapolation=extrapolation, options=parse_options(opts))
    rd = model["training"].get("reading", {})
    click.echo(f"{model['method']}: trained on {model['training']['n']} spectra ({model['training']['source']}), "
               f"grid {model['grid']}, {describe(model['illuminant'], model['observer'])}; "
               f"scale {rd.get('scale', '-')}, extrapolation {rd.get('extrapolation', '-')} -> {output}")


@click.command("estimate-spectral")
@click.argument("model", type=click.Path(dir_okay=False))
@click.argument("input_path", metavar="INPUT")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="CGATS (or .csv) for table input, float32 .tif for TIFF input")
@click.option("--xyz-scale", default="auto", show_default=True, type=click.Choice(["auto", "1", "100"]),
              help="scale of the input XYZ (tables: auto detects Y = 1 vs 100; TIFF: auto means Y = 1)")
@quiet_option
def estimate_spectral_cmd(model, input_path, output, xyz_scale, quiet):
    """Estimate reflectances from XYZ with MODEL, the JSON of fit-spectral.

    INPUT: CGATS/CSV with XYZ_X, XYZ_Y, XYZ_Z, or a 3-channel TIFF.
    """
    from appear_cli.spectral.jobs import estimate_spectral

    rep = estimate_spectral(model, input_path, output, xyz_scale=xyz_scale, quiet=quiet)
    n = rep.get("samples", rep.get("pixels"))
    extra = "".join(f", {k} {v}" for k, v in sorted(rep.get("notes", {}).items()) if v)
    scale = rep.get("input", {}).get("xyz_scale_in_file") or rep.get("xyz_scale_in_file")
    if scale:
        extra += f", input XYZ on the {scale} scale"
    click.echo(f"{rep['method']}: {n} estimates on {rep['grid']} "
               f"({describe(rep['illuminant'], rep['observer'])}, the model's){extra} -> {output}")


@click.command("evaluate-spectral")
@click.option("--train", required=True, help="training spectra (CGATS/CSV, or cie2017)")
@click.option("--test", default=None, help="test spectra (Test 2); without it, k-fold within --train (Test 1)")
@click.option("--kfold", default=5, show_default=True, type=int, help="k of Test 1")
@click.option("--methods", default="all", show_default=True, help="all, or a comma list of fit-spectral's --method names")
@click.option("--illuminants", default="D50,D65,A,F11,LED-V1", show_default=True, help="evaluation illuminants")
@pcs_conditions("source", "source (estimation) illuminant")
@click.option("--grid", "grid_text", default="380:730:10", show_default=True,
              help="working grid START:STOP:STEP nm")
@click.option("--seed", default=0, show_default=True, type=int, help="shuffle seed of the k-fold split")
@click.option("--option", "opts", multiple=True, metavar="[METHOD:]NAME=VALUE",
              help="method option, e.g. wpca:weights=mean1 (without METHOD: every method accepting NAME)")
@click.option("--json", "json_path", default=None, type=click.Path(dir_okay=False), help="write the results as JSON")
@click.option("--plots", default=None, type=click.Path(file_okay=False), help="folder for PNG plots")
@click.option("--markdown", is_flag=True, help="print the table as Markdown")
@click.option("--compact", is_flag=True, help="one mean / max dE00 cell per illuminant, no timings")
@click.option("--no-timing", is_flag=True, help="write 0 for fit/predict seconds (byte-identical JSON)")
@quiet_option
def evaluate_spectral_cmd(train, test, kfold, methods, illuminants, source, observer, grid_text, seed, opts,
                          json_path, plots, markdown, compact, no_timing, quiet):
    """Article II Test 1 (k-fold within --train) or Test 2 (--train -> --test): table, JSON, plots."""
    from appear_cli.spectral.evaluation import format_table, parse_methods
    from appear_cli.spectral.jobs import evaluate_spectral, method_options, parse_illuminants

    chosen = parse_methods(methods)
    ev = evaluate_spectral(train, test, kfold=kfold, methods=chosen, illuminants=parse_illuminants(illuminants),
                           seed=seed, json_path=json_path, plots=plots, grid=_grid(grid_text), source=source,
                           observer=observer, quiet=quiet, timing=not no_timing,
                           options=method_options(opts, chosen))
    click.echo(format_table(ev.summary, markdown=markdown, compact=compact))


@click.command("metrics")
@click.argument("reference")
@click.argument("estimate")
@click.option("--json", "json_path", default=None, type=click.Path(dir_okay=False), help="write all metrics as JSON")
@pcs_conditions("source", "source illuminant")
@click.option("--illuminants", default="D50,D65,A,F11,LED-V1", show_default=True,
              help="illuminants of the colour differences")
@click.option("--grid", "grid_text", default="380:730:10", show_default=True,
              help="working grid START:STOP:STEP nm")
@click.option("--ci-weights", default=None, help='JSON of CI weights, e.g. \'{"rmse": 10, "delta_si": 50}\'')
@click.option("--plots", default=None, type=click.Path(file_okay=False), help="folder for PNG plots")
@quiet_option
def metrics_cmd(reference, estimate, json_path, source, illuminants, observer, grid_text, ci_weights, plots,
                quiet):
    """Compare two spectral sets sample by sample with every metric (RMSE ... CI).

    REFERENCE and ESTIMATE are spectral files (CGATS/CSV) of equal length, their samples
    matched by order.
    """
    import json

    from appear_cli.errors import AppearError
    from appear_cli.spectral.jobs import compare_spectra, format_metrics, parse_illuminants

    weights = None
    if ci_weights:
        try:
            weights = json.loads(ci_weights)
        except json.JSONDecodeError as exc:
            raise AppearError(f"--ci-weights is not JSON: {exc}") from None
        if not isinstance(weights, dict):
            raise AppearError("--ci-weights must be a JSON object")
    res = compare_spectra(reference, estimate, json_path, grid=_grid(grid_text), source=source,
                          illuminants=parse_illuminants(illuminants), observer=observer, ci_weights=weights,
                          plots=plots, quiet=quiet)
    click.echo(format_metrics(res))


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [fit_spectral_cmd, estimate_spectral_cmd, evaluate_spectral_cmd, metrics_cmd]
