"""``appear compare-sat`` and ``appear compare-sat-corresponding`` (issue #7, seed Article III)."""

from __future__ import annotations

from pathlib import Path

import click

from appear_cli.commands._options import quiet_option


def _plots_dir(path: str) -> Path:
    """The folder of ``--plots``, made when it does not exist yet (its parent must).

    Parameters
    ----------
    path : str
        The folder as given.

    Returns
    -------
    Path
        The folder, existing.

    Raises
    ------
    AppearError
        ``path`` is a file, or its parent folder does not exist.
    """
    from appear_cli.errors import AppearError

    d = Path(path)
    if d.exists() and not d.is_dir():
        raise AppearError("--plots must name a folder", where=str(d))
    if not d.exists():
        if not d.parent.is_dir() and str(d.parent) not in ("", "."):
            raise AppearError("parent folder of --plots does not exist", where=str(d))
        d.mkdir()
    return d


@click.command("compare-sat")
@click.option("--test", "test_path", required=True, type=click.Path(dir_okay=False),
              help="Measured reflectances to test on (CGATS or CSV).")
@click.option("--train", "train_path", type=click.Path(dir_okay=False),
              help="Training reflectances of the se-* methods; default: k-fold on --test.")
@click.option("--illuminants", default="D50,D65,A,F11,LED-V1", show_default=True,
              help="Comma list of illuminants (CIE names or SPD files).")
@click.option("--pairs", default="all", show_default=True,
              help="'all' ordered pairs of --illuminants, or SOURCE:DEST,... e.g. A:D65,F11:D65.")
@click.option("--methods", default="all", show_default=True,
              help="'all' or a comma list: bradford, cat02, cat16, cat16-2step, waypoint, oleari, burns, "
                   "burns-cat, se-<estimator> (se-wpi, se-poly3, ...).")
@click.option("--observer", default="2", show_default=True, help="2 (CIE 1931) or 10 (CIE 1964).")
@click.option("--grid", "grid_text", default="380:730:10", show_default=True, help="Working wavelength grid.")
@click.option("--folds", default=5, show_default=True, type=int, help="k of the k-fold cross-validation.")
@click.option("--seed", default=0, show_default=True, type=int, help="Seed of the k-fold shuffle.")
@click.option("--waypoint", "waypoint_path", type=click.Path(dir_okay=False),
              help="wpt_mat_summary.json (default: ../shared/data/sat/ when present).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), help="Write the result as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), help="Write heatmap PNGs here.")
@quiet_option
def compare_sat_command(test_path, train_path, illuminants, pairs, methods, observer, grid_text, folds, seed,
                        waypoint_path, json_path, plots_dir, quiet):
    """Compare SATs (CATs, MATs, spectral estimation) in predicting XYZ under other illuminants.

    For each ordered pair of illuminants, every method predicts the destination XYZ of the
    test samples from their source XYZ; the reference is the measured reflectance's XYZ under
    the destination. Prints mean/p95 Delta E00 per pair and method and the grand means.

    \b
    Declared gaps (listed as missing, never given numbers):
      oleari   Oleari's MAT: its matrices are published only in its article, not
               available to this project (docs/sat.md).
      Test 3   Article II's Test 3 (display radiance spectra from XYZ): the seed itself
               drops it ("no practical spectral reproduction use cases"); no data.
    """
    from appear_cli.colorimetry import Grid
    from appear_cli.fileio import write_json
    from appear_cli.io.spectra import read_spectra
    from appear_cli.sat.compare import compare_sat
    from appear_cli.sat.report import format_table, plot_heatmaps

    grid = Grid.parse(grid_text)
    test = read_spectra(test_path, grid)
    train = read_spectra(train_path, grid) if train_path else None
    inputs = tuple(p for p in (test_path, train_path, waypoint_path) if p)
    result = compare_sat(test, train, illuminants=illuminants, pairs=pairs, methods=methods, observer=observer,
                         folds=folds, seed=seed, waypoint=waypoint_path, quiet=quiet)
    if json_path:
        write_json(json_path, result, inputs=inputs)
    if plots_dir:
        plot_heatmaps(result, _plots_dir(plots_dir), inputs=inputs)
    click.echo(format_table(result), nl=False)


@click.command("compare-sat-corresponding")
@click.option("--data", "data_path", required=True, type=click.Path(dir_okay=False),
              help="Corresponding colours, Breneman (1987) CSV layout (u'v' of test and match).")
@click.option("--train", "train_path", type=click.Path(dir_okay=False),
              help="Training reflectances of the se-* methods (without it they are listed as missing).")
@click.option("--methods", default="all", show_default=True, help="As for compare-sat.")
@click.option("--observer", default="2", show_default=True, help="2 (CIE 1931) or 10 (CIE 1964).")
@click.option("--grid", "grid_text", default="380:730:10", show_default=True, help="Working wavelength grid.")
@click.option("--waypoint", "waypoint_path", type=click.Path(dir_okay=False),
              help="wpt_mat_summary.json (default: ../shared/data/sat/ when present).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), help="Write the result as JSON.")
@click.option("--plots", "plots_dir", type=click.Path(file_okay=False), help="Write a heatmap PNG here.")
@quiet_option
def compare_sat_corresponding_command(data_path, train_path, methods, observer, grid_text, waypoint_path,
                                      json_path, plots_dir, quiet):
    """SATs against corresponding-colour data in Delta E94 (the seed's Table 5.2)."""
    from appear_cli.colorimetry import Grid
    from appear_cli.fileio import write_json
    from appear_cli.io.spectra import read_spectra
    from appear_cli.sat.breneman import compare_corresponding
    from appear_cli.sat.report import format_corresponding_table, plot_corresponding

    grid = Grid.parse(grid_text)
    train = read_spectra(train_path, grid) if train_path else None
    inputs = tuple(p for p in (data_path, train_path, waypoint_path) if p)
    result = compare_corresponding(data_path, train, methods=methods, observer=observer, waypoint=waypoint_path,
                                   quiet=quiet, grid=grid)
    if json_path:
        write_json(json_path, result, inputs=inputs)
    if plots_dir:
        plot_corresponding(result, _plots_dir(plots_dir), inputs=inputs)
    click.echo(format_corresponding_table(result), nl=False)


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [compare_sat_command, compare_sat_corresponding_command]
