"""``appear softproof`` and ``appear demo`` (issue #6): thin click commands."""

from __future__ import annotations

import functools

import click

from appear_cli.commands._options import RegistryChoice


def _echo_summary(summary: dict) -> None:
    """Print what ``appear softproof`` made: the AIB table, the appearance map, each render.

    Parameters
    ----------
    summary : dict
        The summary :func:`appear_cli.softproof.pipeline.softproof` returns (its ``"aib"``,
        ``"appearance"``, ``"renders"``, ``"mid_clipped_samples"`` and ``"contact_sheet"``
        entries, each optional); clipping warnings go to stderr.
    """
    aib = summary.get("aib") or {}
    if aib:
        text = f"AIB: {aib['method']}" + ("" if aib.get("slope_adjusted") else " (no slopes: IB)")
        if aib.get("colours_counted") is not None:
            text += f", colour map has {'more than 4096' if aib['colours_counted'] > 4096 else aib['colours_counted']} colours"
        if "check" in aib:
            c = aib["check"]
            text += (f"; table {c['points']}^3 x {len(c['slopes'])} slopes against exact on {c['n']} pixels: "
                     f"dE00 mean {c['de00_mean']:.3f}, max {c['de00_max']:.3f}")
        click.echo(text)
    app = summary.get("appearance") or {}
    if app:
        click.echo(f"appearance: {app['width']} x {app['height']} pixels, model {app['model']}, "
                   f"slope {app['slope_min']:.2f}..{app['slope_max']:.2f} deg "
                   f"(mean {app['slope_mean']:.2f})" + (f" -> {app['path']}" if app.get("path") else ""))
    for r in summary.get("renders", ()):
        click.echo(f"light {r['light'][0]:g},{r['light'][1]:g} view {r['view'][0]:g},{r['view'][1]:g} "
                   f"[{r['engine']}]: Y {r['y_min']:.4f}..{r['y_max']:.4f} (mean {r['y_mean']:.4f}), "
                   f"clipped {100 * r['clipped_fraction']:.2f}% -> {r['png_path']}"
                   + (f", {r['xyz_path']}" if r.get("xyz_path") else ""))
    if summary.get("mid_clipped_samples"):
        click.echo(f"warning: {summary['mid_clipped_samples']} appearance samples were outside the MID "
                   f"profile's channel ranges and were clipped (as a reference CMM does)", err=True)
    if summary.get("contact_sheet"):
        click.echo(f"contact sheet -> {summary['contact_sheet']}")


@click.command("softproof")
@click.option("--colour", "--color", "colour", required=True, type=click.Path(dir_okay=False),
              help="Colour map: float XYZ TIFF (45:0 XYZ), or an 8/16-bit RGB/CMYK TIFF or PNG with --colour-profile.")
@click.option("--colour-profile", "--color-profile", "colour_profile", type=click.Path(dir_okay=False), default=None,
              help="ICC profile (v2/v4/v5) of an RGB or CMYK colour map (else one embedded in it).")
@click.option("--xyz-scale", type=click.Choice(["1", "100"]), default=None,
              help="Scale of a float XYZ colour map (Y of the perfect diffuser); default 1, or the file's own note.")
@click.option("--height", type=click.Path(dir_okay=False), default=None,
              help="Height map (TIFF or PNG, 8/16/32-bit, one channel), values in height units.")
@click.option("--normal-map", type=click.Path(dir_okay=False), default=None,
              help="Normal map instead of a height map (TIFF or PNG, three channels).")
@click.option("--normal-convention", type=click.Choice(["opengl", "directx"]), default="opengl",
              show_default=True, help="Y (green) direction of the normal map.")
@click.option("--pitch", default=None, help="Pixel pitch, e.g. 0.1mm, 50um or 600dpi.")
@click.option("--height-unit", default=None, help="Height of one stored unit, e.g. 1um or 0.01mm.")
@click.option("--primaries", required=True, type=click.Path(dir_okay=False),
              help="BRDF fit of the 8 primaries (appear fit-brdf output).")
@click.option("--slopes", type=click.Path(dir_okay=False), default=None,
              help="Slope measurements (appear-slopes JSON); without it no slope adjustment (IB instead of AIB).")
@click.option("--light", default="45,0", show_default=True,
              help="Light direction ZENITH,AZIMUTH in degrees (azimuth from +x towards +y). With --sweep "
                   "only its azimuth is used.")
@click.option("--view", default="0,0", show_default=True, help="View direction ZENITH,AZIMUTH in degrees.")
@click.option("--sweep", default=None,
              help="Light zeniths START:STOP:STEP (degrees) at the azimuth of --light (its zenith is not "
                   "used): one preview per zenith, OUTPUT's name with _L<zenith> (proof.png -> "
                   "proof_L0.png, proof_L15.png, ...), and the contact sheet OUTPUT_sheet.png, instead of "
                   "OUTPUT itself.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="sRGB PNG preview (with --sweep: the stem of the previews' names).")
@click.option("--xyz-out", type=click.Path(dir_okay=False), default=None, help="Rendered XYZ as float32 TIFF (Y = 1).")
@click.option("--appearance-out", type=click.Path(dir_okay=False), default=None,
              help="Keep the appearance TIFF (BRDF parameters + normals).")
@click.option("--normals-out", type=click.Path(dir_okay=False), default=None,
              help="Write the normals as a normal map (.tif 16-bit or .png 8-bit, in --normal-convention).")
@click.option("--engine", type=RegistryChoice("appear_cli.softproof.pipeline", "ENGINES"), default="profiles", show_default=True,
              help="Render through the emitted MID/MVIS profiles with our engine, or evaluate the model directly.")
@click.option("--profile-dir", type=click.Path(file_okay=False), default=None,
              help="Keep the emitted MID and MVIS profiles in this folder.")
@click.option("--aib", "aib_method", type=RegistryChoice("appear_cli.softproof.pipeline", "AIB_METHODS"), default="auto", show_default=True,
              help="AIB per distinct colour and slope (exact), sampled on a table (for continuous-tone images), "
                   "or auto: exact up to 4096 colours in the colour map.")
@click.option("--aib-points", type=click.IntRange(2, 65), default=33, show_default=True,
              help="Nodes per XYZ axis of the AIB table.")
@click.option("--rows", type=click.IntRange(1, 65536), default=128, show_default=True, help="Rows per streamed block.")
@click.option("--json", "json_out", type=click.Path(dir_okay=False), default=None, help="Write the summary as JSON.")
@click.option("--viewer", type=click.Path(dir_okay=False), default=None,
              help="Also write the interactive viewer: one self-contained HTML file (WebGL2) to relight the proof.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Render on a Dask cluster: tcp://host:port, or local / local:N worker processes "
                   "here (the workers read the inputs and the output folder under the same paths).")
@click.option("-q", "--quiet", is_flag=True, help="No progress on stderr.")
def softproof_command(colour, colour_profile, xyz_scale, height, normal_map, normal_convention, pitch,
                      height_unit, primaries, slopes, light, view, sweep, output, xyz_out, appearance_out,
                      normals_out, engine, profile_dir, aib_method, aib_points, rows, json_out, viewer, scheduler,
                      quiet):
    """2.5D soft proof: colour map + relief -> appearance TIFF -> rendered preview (seed Fig. 3.1)."""
    from appear_cli.softproof import softproof

    if scheduler is not None:  # a bad address is refused before any work
        from appear_cli.iccmax.cmm.distributed import parse_scheduler

        parse_scheduler(scheduler)
    if viewer is not None:
        from appear_cli.softproof.viewer import softproof_with_viewer

        softproof = functools.partial(softproof_with_viewer, viewer)
    summary = softproof(colour, primaries, output, height=height, normal_map=normal_map,
                        normal_convention=normal_convention, pitch=pitch, height_unit=height_unit,
                        slopes=slopes, colour_profile=colour_profile,
                        xyz_scale=None if xyz_scale is None else float(xyz_scale), light=light, view=view,
                        sweep=sweep, appearance_out=appearance_out, xyz_out=xyz_out, engine=engine,
                        profile_dir=profile_dir, rows=rows, aib_method=aib_method, aib_points=aib_points,
                        normals_out=normals_out, json_out=json_out,
                        quiet=quiet, **({} if scheduler is None else {"scheduler": scheduler}))
    _echo_summary(summary)
    if summary.get("viewer"):
        _echo_viewer(summary["viewer"])


@click.command("view")
@click.argument("appearance", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="The viewer page (.html).")
@click.option("--ib", "ib", type=click.Path(dir_okay=False), default=None,
              help="Appearance TIFF of the same relief without slope adjustment (IB), for the page's IB/AIB toggle.")
@click.option("--light", default="45,180", show_default=True, help="Starting light direction ZENITH,AZIMUTH (degrees).")
@click.option("--view", default="0,0", show_default=True, help="Starting view direction ZENITH,AZIMUTH (degrees).")
@click.option("--max-pixels", type=click.IntRange(1, 16_000_000), default=None,
              help="Size limit of the page in pixels (default 2,250,000 and 48 MB of data); larger maps are subsampled.")
@click.option("-q", "--quiet", is_flag=True, help="No progress on stderr.")
def view_command(appearance, output, ib, light, view, max_pixels, quiet):
    """Interactive soft proof of an appearance TIFF: one self-contained HTML file (WebGL2).

    APPEARANCE is the appearance TIFF of softproof --appearance-out (the BRDF parameters and
    normals of each pixel).
    """
    from appear_cli.fileio import require_file
    from appear_cli.softproof.viewer import write_viewer

    require_file(appearance, "appearance TIFF")
    if ib is not None:
        require_file(ib, "IB appearance TIFF")
    r = write_viewer(appearance, output, ib=ib, light=light, view=view, quiet=quiet,
                     max_pixels=max_pixels)
    _echo_viewer(r)


def _echo_viewer(r: dict) -> None:
    """Print the one line saying what viewer page was written.

    Parameters
    ----------
    r : dict
        What :func:`appear_cli.softproof.viewer.write_viewer` returns: its pixel size and
        stride, the full size, the parameter sets, the page's bytes and path.
    """
    from appear_cli.softproof.viewer import ordinal

    click.echo(f"viewer: {r['width']} x {r['height']} pixels"
               + (f" (every {ordinal(r['stride'])} of {r['full_size'][0]} x {r['full_size'][1]})" if r["stride"] > 1 else "")
               + f", {' and '.join(r['sets'])} parameters, {r['bytes'] / 1e6:.2f} MB -> {r['path']}")


@click.command("demo")
@click.option("-o", "--output", "out_dir", default="appear-demo", show_default=True,
              type=click.Path(file_okay=False), help="Output folder (created; files in it are replaced).")
@click.option("--size", type=click.Choice(["small", "normal"]), default="normal", show_default=True,
              help="small: a quick run (tests); normal: the full demo (about 10-30 s).")
@click.option("--model", default="ward", show_default=True,
              help="BRDF model of the primaries and the MVIS profile (ward, ct5, ct7, ct9, blinn-phong, lafortune).")
@click.option("-q", "--quiet", is_flag=True, help="No progress on stderr.")
def demo_command(out_dir, size, model, quiet):
    """The whole framework end to end on data shipped with the package; writes DIR/index.html."""
    from appear_cli.demo import run_demo

    result = run_demo(out_dir, size=size, quiet=quiet, model=model)
    for line in result["lines"]:
        click.echo(line)
    click.echo(f"open {result['index']}")


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [softproof_command, view_command, demo_command]
