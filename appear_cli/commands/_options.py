"""Options shared by several commands (this module defines no commands: ``COMMANDS`` is absent)."""

from __future__ import annotations

import click

from appear_cli.defaults import GONIO_CONDITIONS, PCS_CONDITIONS

#: ``-q/--quiet``: every command takes it.
QUIET_HELP = "No progress or notes on stderr."


def quiet_option(f):
    """``-q/--quiet`` (a flag named ``quiet``)."""
    return click.option("-q", "--quiet", is_flag=True, help=QUIET_HELP)(f)


def _conditions(kind: str, illuminant_param: str, illuminant_help: str):
    ill, obs = PCS_CONDITIONS if kind == "pcs" else GONIO_CONDITIONS
    why = ("the ICC PCS conditions" if kind == "pcs" else "the seed's gonio conditions (Article V)")

    def deco(f):
        f = click.option("--observer", default=obs, show_default=True, type=click.Choice(["2", "10"]),
                         help=f"CIE 1931 2 or CIE 1964 10 degree observer (default: {why})")(f)
        f = click.option(f"--{illuminant_param}", default=ill, show_default=True,
                         help=f"{illuminant_help} (name or SPD file; default: {why})")(f)
        return f
    return deco


def pcs_conditions(illuminant_param: str = "illuminant", illuminant_help: str = "illuminant"):
    """``--illuminant``/``--observer`` defaulting to D50, 2 degrees (``appear_cli.defaults``)."""
    return _conditions("pcs", illuminant_param, illuminant_help)


def gonio_conditions(illuminant_help: str = "illuminant for XYZ from spectra"):
    """``--illuminant``/``--observer`` defaulting to D65, 10 degrees (``appear_cli.defaults``)."""
    return _conditions("gonio", "illuminant", illuminant_help)


class RegistryChoice(click.Choice):
    """A ``click.Choice`` whose names are a library registry's keys, read when first needed.

    ``RegistryChoice("appear_cli.brdf.models", "MODELS")``: the CLI lists and checks exactly
    the registry's names without copying them, and without importing the (heavy) library
    module until a value is checked or ``--help`` shows the choices, so ``appear --help``
    stays quick. ``names`` may instead name a function returning the names.
    """

    def __init__(self, module: str, names: str, case_sensitive: bool = True):
        self._source = (module, names)
        self._loaded = None
        self.case_sensitive = case_sensitive

    @property
    def choices(self):
        if self._loaded is None:
            import importlib

            module, names = self._source
            obj = getattr(importlib.import_module(module), names)
            self._loaded = tuple(obj() if callable(obj) else obj)
        return self._loaded

    @choices.setter
    def choices(self, value):  # click's __init__ assigns it; the registry is the source
        pass
