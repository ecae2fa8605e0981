"""Options shared by several commands (this module defines no commands: ``COMMANDS`` is absent)."""

from __future__ import annotations

import click

from appear_cli.defaults import GONIO_CONDITIONS, PCS_CONDITIONS

#: ``-q/--quiet``: every command takes it.
QUIET_HELP = "No progress or notes on stderr."


def quiet_option(f):
    """Add ``-q/--quiet`` (a flag named ``quiet``, help :data:`QUIET_HELP`) to a command.

    Parameters
    ----------
    f : callable or click.Command
        The command function being decorated.

    Returns
    -------
    callable or click.Command
        ``f`` with the option.
    """
    return click.option("-q", "--quiet", is_flag=True, help=QUIET_HELP)(f)


def _conditions(kind: str, illuminant_param: str, illuminant_help: str):
    """A decorator adding an illuminant option and ``--observer`` with one set of defaults.

    Parameters
    ----------
    kind : {"pcs", "gonio"}
        ``"pcs"``: :data:`appear_cli.defaults.PCS_CONDITIONS` (D50, CIE 1931 2 degrees, the ICC
        PCS); otherwise :data:`appear_cli.defaults.GONIO_CONDITIONS` (D65, CIE 1964 10
        degrees, the seed's gonio measurements, Article V).
    illuminant_param : str
        The illuminant option's name without dashes (``illuminant`` or ``source``).
    illuminant_help : str
        What the illuminant is for, the start of its help text.

    Returns
    -------
    callable
        The decorator.
    """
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
    """``--illuminant``/``--observer`` defaulting to D50, 2 degrees (``appear_cli.defaults``).

    Parameters
    ----------
    illuminant_param : str, optional
        The illuminant option's name without dashes (``--source`` for a source illuminant).
    illuminant_help : str, optional
        What the illuminant is for, the start of its help text.

    Returns
    -------
    callable
        A decorator adding both options to a command.
    """
    return _conditions("pcs", illuminant_param, illuminant_help)


def gonio_conditions(illuminant_help: str = "illuminant for XYZ from spectra"):
    """``--illuminant``/``--observer`` defaulting to D65, 10 degrees (``appear_cli.defaults``).

    Parameters
    ----------
    illuminant_help : str, optional
        As for :func:`pcs_conditions`; the option is always ``--illuminant``.

    Returns
    -------
    callable
        A decorator adding both options to a command.
    """
    return _conditions("gonio", "illuminant", illuminant_help)


class RegistryChoice(click.Choice):
    """A ``click.Choice`` whose names are a library registry's keys, read when first needed.

    ``RegistryChoice("appear_cli.brdf.models", "MODELS")``: the CLI lists and checks exactly
    the registry's names without copying them, and without importing the (heavy) library
    module until a value is checked or ``--help`` shows the choices, so ``appear --help``
    stays quick.

    Parameters
    ----------
    module : str
        The dotted name of the library module holding the registry.
    names : str
        The registry's attribute in it (a dict or sequence of names), or a function there
        returning the names.
    case_sensitive : bool, optional
        As for :class:`click.Choice`.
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
