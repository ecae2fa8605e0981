"""User-facing errors.

Every mistake a user can make (a bad file, an unknown option value, inconsistent inputs)
raises :class:`AppearError`, the library's own exception (as tifffile has ``TiffFileError``):
the library does not depend on click. The CLI (:mod:`appear_cli.cli`) turns it into
``Error: <message>`` on stderr and exit code 2, without a traceback. Library callers catch it
like any exception.
"""

from __future__ import annotations


class AppearError(Exception):
    """A user mistake: printed by the CLI without a traceback, exit code 2.

    ``where`` names the file (and line or channel) the problem is in; it is prefixed to
    the message so that every error says where to look.

    Parameters
    ----------
    message : str
        What is wrong, in words a user acts on.
    where : str, optional
        The place, as :func:`located` formats it (``file[:line][ (column ...)]``).

    Attributes
    ----------
    message : str
        The whole text, ``"where: message"`` when ``where`` is given.
    where : str or None
        The place given.
    exit_code : int
        2, the exit code of the CLI for a user mistake.
    """

    exit_code = 2

    def __init__(self, message: str, where: str | None = None):
        self.where = where
        self.message = f"{where}: {message}" if where else str(message)
        super().__init__(self.message)

    def format_message(self) -> str:
        """The whole message (the name click's exceptions use for it).

        Returns
        -------
        str
            ``"where: message"``, or ``message`` without a place.
        """
        return self.message

    def __str__(self) -> str:
        return self.message


def located(path, line: int | None = None, column: str | None = None) -> str:
    """Format a location ``file[:line][ (column)]`` for :class:`AppearError`.

    Parameters
    ----------
    path : str or path_like
        The file.
    line : int, optional
        The line number (1-based).
    column : str, optional
        The column's name or number in a table.

    Returns
    -------
    str
        The location, e.g. ``"data.csv:12 (column X)"``.

    Examples
    --------
    >>> located("data.csv", 12, "X")
    'data.csv:12 (column X)'
    """
    text = str(path)
    if line is not None:
        text += f":{line}"
    if column is not None:
        text += f" (column {column})"
    return text
