"""``appear validate``: check ICC profiles, XML or binary (issue #11)."""

from __future__ import annotations

import click

from appear_cli.commands._options import quiet_option


@click.command("validate")
@click.argument("profiles", nargs=-1, required=True, type=click.Path(dir_okay=True))
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None,
              help="Also write the findings as JSON to this file ('-': standard output, "
                   "instead of the text).")
@click.option("--errors-only", is_flag=True, help="Print only errors (and the verdicts).")
@quiet_option
def validate_command(profiles, json_path, errors_only, quiet):
    """Check ICC profiles (v2/v4 and iccMAX v5; XML or binary, told by their first bytes).

    PROFILES: the files to check. Prints one finding a line, 'FILE: SEVERITY: [tag SIG:] message [check]', then the
    verdict of each file. Checked: the header (size field, 'acsp', version, class / colour
    space / PCS, rendering intent, illuminant, spectral range), the tag table of a binary
    (offsets and sizes inside the file, 4-byte alignment, overlaps other than shared tags),
    the tags each class requires, the types allowed for each tag, every transform (parsed,
    calculators validated, channels against the header's spaces) and the profile ID.

    Exit status: 0 all valid (warnings allowed), 1 some profile invalid, 2 some file
    unreadable (not a profile, or missing).
    """
    from appear_cli.fileio import write_json
    from appear_cli.iccmax.validate import ERROR, validate_file

    from appear_cli.progress import Progress

    reports = []
    with Progress("validating", total=len(profiles), quiet=quiet or len(profiles) < 2) as prog:
        for p in profiles:
            reports.append(validate_file(p))
            prog.advance()
    doc = {"format": "appear-validate", "version": 1,
           "profiles": [r.as_dict() for r in reports]}
    if json_path is not None and json_path != "-":
        write_json(json_path, doc, inputs=tuple(profiles))
    if json_path == "-":
        import json

        click.echo(json.dumps(doc, indent=1, sort_keys=True))
    else:
        for r in reports:
            for finding in r.findings:
                if not errors_only or finding.severity == ERROR:
                    click.echo(finding.line(r.path))
            click.echo(r.lines()[-1])
    raise SystemExit(max(r.exit_code for r in reports))


#: The commands of this module, which :mod:`appear_cli.cli` registers.
COMMANDS = [validate_command]
