"""``appear make-target``: the 2.5D printed target of the seed's Appendix C (thin click layer)."""

from __future__ import annotations

import click


@click.command("make-target")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="folder for target-cmyk.tif, target-height.tif, target.cgats, target-preview.png")
@click.option("--layout", default="both", show_default=True, type=click.Choice(["wedges", "gloss", "both"]),
              help="the wedges (and flat chart), the flat gloss chart, or both")
@click.option("--dpi", default=300.0, show_default=True, type=float, help="resolution of both images")
@click.option("--slopes", default="0,15,30,45,60", show_default=True,
              help="slopes to print (degrees, among Appendix C's 0, 15, 30, 45, 60; 0 is the flat chart)")
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
def make_target_cmd(out_dir, layout, dpi, slopes, quiet):
    """Write the FOGRA Media Wedge CMYK V3.0 on the wedges of Appendix C (15, 30, 45, 60 degrees, flat)
    and the gloss chart: an 8-bit CMYK TIFF, a float32 height map in mm (for appear softproof
    --height), a CGATS measurement template with every patch's centre, and a preview PNG."""
    from appear_cli.target import make_target

    s = make_target(out_dir, layout, dpi, slopes, quiet)
    click.echo(f"make-target: {s['patches']} patches ({s['layout']}, slopes "
               f"{', '.join(f'{a:g}' for a in s['slopes_deg'])}), {s['width']} x {s['height']} pixels at "
               f"{s['dpi']:g} dpi ({s['size_mm'][0]:.1f} x {s['size_mm'][1]:.1f} mm) -> {out_dir}")
    click.echo(f"soft proof: appear softproof COLOR.tif --height {s['files']['height']} "
               f"--pitch {s['pitch_mm']:.10g}mm --height-unit 1mm ...")


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [make_target_cmd]
