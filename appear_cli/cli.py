"""The ``appear`` command line: a thin click layer over the library.

Each module in :mod:`appear_cli.commands` defines its click commands and lists them in a
module-level ``COMMANDS``; they are registered here in sorted module order. A command
parses options, calls one library function, and prints.
"""

from __future__ import annotations

import importlib
import pkgutil

import click

from appear_cli import __version__, commands


class _UserError(click.ClickException):
    """How the CLI shows an :class:`~appear_cli.errors.AppearError`: ``Error: ...``, exit 2."""

    exit_code = 2


class AppearGroup(click.Group):
    """The command group: maps the library's :class:`AppearError` to a click error (exit 2)."""

    def invoke(self, ctx):
        """Run the command ``ctx`` names; an :class:`AppearError` becomes ``Error: ...``, exit 2.

        Parameters
        ----------
        ctx : click.Context
            The group's context, holding the command and its arguments.

        Returns
        -------
        object
            What the command returns.
        """
        from appear_cli.errors import AppearError

        try:
            return super().invoke(ctx)
        except AppearError as exc:
            raise _UserError(exc.message) from None


@click.group(cls=AppearGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="appear")
def main() -> None:
    """Spectral and material-appearance reproduction through iccMAX colour management."""


def _register() -> None:
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        for command in getattr(module, "COMMANDS", ()):
            main.add_command(command)


_register()
