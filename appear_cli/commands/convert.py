"""``appear convert``: XML <-> binary ICC profiles (issue #11)."""

from __future__ import annotations

import click

from appear_cli.commands._options import quiet_option


@click.command("convert")
@click.argument("input_path", metavar="IN", type=click.Path(dir_okay=False))
@click.argument("output_path", metavar="OUT", type=click.Path(dir_okay=False))
@click.option("--to", "to", type=click.Choice(["xml", "icc"]), default=None,
              help="Output encoding (default: from OUT's extension: .xml, or .icc / .icm).")
@click.option("--date", "date", default=None, metavar="YYYY-MM-DDTHH:MM:SS",
              help="Date written where the XML says CreationDateTime 'now' ('now': the "
                   "current UTC time; default: SOURCE_DATE_EPOCH, else 2000-01-01T00:00:00).")
@quiet_option
def convert_command(input_path, output_path, to, date, quiet):
    """Convert an ICC profile between the reference XML form and the binary form.

    IN is read as binary when it starts like one ('acsp' at byte 36), else as XML,
    whatever its name. OUT's encoding comes from --to, else from its extension: .xml for
    XML, .icc or .icm for binary; any other extension is refused. Binary output is byte
    for byte what the ICC reference's iccFromXml writes from the same XML (tag order,
    padding, profile ID); XML output converts back to the same bytes. Files named by the
    XML (curve, CLUT and calculator imports) are read from IN's folder. The output is
    written atomically; IN is never modified.
    """
    from appear_cli.iccmax.binary.convert import convert_file, parse_date

    info = convert_file(input_path, output_path, to, parse_date(date))
    if not quiet:
        click.echo(f"{input_path} ({info['input']}) -> {output_path} ({info['output']}, "
                   f"{info['bytes']} bytes)", err=True)


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [convert_command]
