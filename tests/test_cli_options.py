"""Options every command shares: -q/--quiet everywhere, one rule for default viewing conditions."""

import click
import pytest
from click.testing import CliRunner

from appear_cli.cli import main
from appear_cli.defaults import GONIO_CONDITIONS, PCS_CONDITIONS

COMMANDS = sorted(main.commands)

#: Commands that parse their own arguments (``appear apply``: profiles, inputs and options mixed).
SELF_PARSING = {"apply"}


def _option_strings(cmd):
    return {o for p in cmd.params if isinstance(p, click.Option) for o in p.opts}


@pytest.mark.parametrize("name", COMMANDS)
def test_every_command_takes_q_and_quiet(name):
    cmd = main.commands[name]
    if name in SELF_PARSING:
        text = CliRunner().invoke(main, [name, "--help"]).output
        assert "-q" in text and "--quiet" in text, text
        return
    assert {"-q", "--quiet"} <= _option_strings(cmd), f"{name} lacks -q/--quiet"


def test_apply_accepts_q_and_quiet(tmp_path):
    """``apply`` parses its own options: -q and --quiet are both taken (not 'unknown option')."""
    for flag in ("-q", "--quiet"):
        r = CliRunner().invoke(main, ["apply", flag, str(tmp_path / "none.xml"), "in.tif", "out.tif"])
        assert r.exit_code == 2
        assert "unknown" not in r.output.lower() and "no such option" not in r.output.lower(), r.output


def _default(cmd, name):
    for p in cmd.params:
        if p.name == name:
            return p.default
    return None


@pytest.mark.parametrize("name", COMMANDS)
def test_default_viewing_conditions_follow_one_rule(name):
    """D50 / 2 degrees (the ICC PCS) for colorimetry and spectra; D65 / 10 degrees for gonio data."""
    cmd = main.commands[name]
    if name in SELF_PARSING:
        return
    gonio = name in {"synth-gonio", "fit-brdf", "estimate-brdf", "interpolate-brdf"}
    ill, obs = GONIO_CONDITIONS if gonio else PCS_CONDITIONS
    for param in ("illuminant", "source"):
        d = _default(cmd, param)
        if d is not None and param in {p.name for p in cmd.params}:
            if param == "illuminant" and not gonio and name not in {"fit-spectral"}:
                continue  # other commands' --illuminant means something else (e.g. a profile's)
            assert d == ill, f"{name} --{param} defaults to {d}, the rule says {ill}"
    d = _default(cmd, "observer")
    if d is not None:
        assert str(d) == obs, f"{name} --observer defaults to {d}, the rule says {obs}"


def test_summary_lines_name_the_conditions(tmp_path):
    g = tmp_path / "g.csv"
    r = CliRunner().invoke(main, ["synth-gonio", "-o", str(g), "--primaries-only", "--xyz", "-q"])
    assert r.exit_code == 0, r.output
    assert "D65/10 deg" in r.output
    m = tmp_path / "m.json"
    r = CliRunner().invoke(main, ["fit-spectral", "cie2017", "-m", "pi", "-o", str(m), "-q"])
    assert r.exit_code == 0, r.output
    assert "D50/2 deg" in r.output


def test_library_error_does_not_depend_on_click_and_the_cli_maps_it(tmp_path):
    """AppearError is the library's own exception; the CLI prints 'Error: file: ...' and exits 2."""
    import subprocess
    import sys

    from appear_cli.errors import AppearError

    assert not issubclass(AppearError, click.ClickException)
    e = AppearError("bad value", where="f.csv:3")
    assert str(e) == e.message == "f.csv:3: bad value" and e.exit_code == 2
    code = ("import sys; sys.modules['click'] = None\n"
            "from appear_cli.errors import AppearError\nprint(AppearError('x').message)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "x", res.stderr
    r = CliRunner().invoke(main, ["metrics", str(tmp_path / "none.csv"), str(tmp_path / "none2.csv")])
    assert r.exit_code == 2
    assert r.output.startswith("Error: ") and "none.csv" in r.output and "Traceback" not in r.output


def test_metrics_shows_progress_unless_quiet(tmp_path):
    """appear metrics takes seconds on a large set: progress by step on stderr, -q silences it."""
    from appear_cli.spectral.jobs import compare_spectra

    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        compare_spectra("cie2017", "cie2017", quiet=False)
    assert "metrics: 3/3 (100%)" in buf.getvalue()
    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        compare_spectra("cie2017", "cie2017", quiet=True)
    assert buf.getvalue() == ""


def test_make_profile_kinds_are_the_emission_registry():
    from appear_cli.iccmax.emit import KINDS

    opt = next(p for p in main.commands["make-profile"].params if p.name == "kind")
    assert tuple(opt.type.choices) == tuple(KINDS)


@pytest.mark.parametrize("command, param, module, name", [
    ("fit-spectral", "method", "appear_cli.spectral.estimators", "ESTIMATORS"),
    ("softproof", "engine", "appear_cli.softproof.pipeline", "ENGINES"),
    ("softproof", "aib_method", "appear_cli.softproof.pipeline", "AIB_METHODS"),
])
def test_cli_choices_are_the_library_registries(command, param, module, name):
    """The CLI lists exactly the library's names (read from it, so adding one is one entry)."""
    import importlib

    opt = next(p for p in main.commands[command].params if p.name == param)
    assert tuple(opt.type.choices) == tuple(getattr(importlib.import_module(module), name))


def test_method_order_is_the_registry_order():
    from appear_cli.spectral.estimators import ESTIMATORS, METHOD_ORDER

    assert METHOD_ORDER == tuple(ESTIMATORS) == ("pi", "wiener", "pca", "wpca", "wpi", "poly2", "poly3",
                                                  "waypoint", "burns")


def test_help_does_not_import_the_library():
    """``appear --help`` stays quick: no numpy, colour-science, scipy or matplotlib on that path."""
    import subprocess
    import sys

    code = ("import sys; from appear_cli.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "heavy = [m for m in ('numpy', 'colour', 'scipy', 'matplotlib', 'dask', 'jinja2') if m in sys.modules]\n"
            "print('HEAVY', heavy)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert "HEAVY []" in res.stdout, res.stdout[-500:] + res.stderr[-500:]
