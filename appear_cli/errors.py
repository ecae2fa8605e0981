"""User-facing errors.

Every mistake a user can make (a bad file, an unknown option value, inconsistent inputs)
raises :class:`AppearError`, the library's own exception (as tifffile has ``TiffFileError``):
the library does not depend on click. The CLI (:mod:`appear_cli.cli`) turns it into
``Error: <message>`` on stderr and exit code 2, without a traceback. Library callers catch it
like any exception.
"""

from __future__ import annotations


class AppearError(Exception):
    """A user mistake: printed by the CLI without traceback, exit code 2.

    ``where`` names the file (and line or channel) the problem is in; it is prefixed to
    the message so that every error says where to look. ``message`` is the whole text.
    """

    exit_code = 2

    def __init__(self, message: str, where: str | None = None):
        self.where = where
        self.message = f"{where}: {message}" if where else str(message)
        super().__init__(self.message)

    def format_message(self) -> str:
        return self.message

    def __str__(self) -> str:
        return self.message


def located(path, line: int | None = None, column: str | None = None) -> str:
    """Format a location ``file[:line][ (column)]`` for :class:`AppearError`."""
    text = str(path)
    if line is not None:
        text += f":{line}"
    if column is not None:
        text += f" (column {column})"
    return text
