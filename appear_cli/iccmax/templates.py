"""Deterministic rendering of the iccMAX XML templates in ``profiles_templates/``.

The templates are Jinja2 with ``StrictUndefined`` (a value the context does not give is an
error, never an empty string), ``trim_blocks`` and ``lstrip_blocks`` so that the XML they
produce is laid out like the ICC's own test profiles, and ``keep_trailing_newline``.

Numbers go through :func:`f32`: the shortest positional decimal that parses back to the
same float32 (the reference CMM reads every number as a double and rounds it to float32), so
the text is short, exact for the engine, byte-stable, and free of exponents (which some
calculator-script tokenizers do not accept). Text goes through :func:`xml_text`.

Nothing here reads the clock or depends on dict or set order: the same context gives the
same bytes.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: The folder of the templates: ``appear_cli/profiles_templates``, a symbolic link to the
#: top-level ``profiles_templates/`` in a checkout, and the shipped copy in an installed wheel.
TEMPLATE_DIR = Path(__file__).resolve().parent.parent / "profiles_templates"


def f32(value, where: str = "value") -> str:
    """Shortest positional decimal text that round-trips ``value`` rounded to float32.

    NaN and infinities (and values beyond float32) raise :class:`AppearError` naming ``where``.

    Parameters
    ----------
    value : float
        The number.
    where : str, optional
        What the number is, for the message.

    Returns
    -------
    str
        No exponent; ``"0"`` for zero.

    Raises
    ------
    AppearError
        A value that is not finite or does not fit a float32.

    Examples
    --------
    >>> f32(0.1), f32(1.0), f32(-2.5e-6), f32(100)
    ('0.1', '1', '-0.0000025', '100')
    """
    x = float(value)
    if not math.isfinite(x):
        raise AppearError(f"{where}: {x!r} is not a finite number")
    if abs(x) > float(np.finfo(np.float32).max):
        raise AppearError(f"{where}: {x!r} does not fit a float32")
    y = np.float32(x)
    if not np.isfinite(y):
        raise AppearError(f"{where}: {x!r} does not fit a float32")
    if y == 0:
        return "0"
    text = np.format_float_positional(y, unique=True, trim="-")
    return text


def f32_list(values, where: str = "values", sep: str = " ") -> str:
    """Numbers of a 1-D sequence as :func:`f32` text, joined by ``sep``.

    Parameters
    ----------
    values : array_like
        The numbers (flattened).
    where : str, optional
        Their name; each message names the index (``values[3]``).
    sep : str, optional
        The separator.

    Returns
    -------
    str
        The numbers' texts joined.

    Raises
    ------
    AppearError
        As :func:`f32`.
    """
    arr = np.asarray(values, dtype=float).ravel()
    return sep.join(f32(v, f"{where}[{i}]") for i, v in enumerate(arr))


def f32_rows(matrix, indent: str = "", where: str = "matrix") -> str:
    """A 2-D array as lines of :func:`f32` numbers (one row per line), each line indented.

    Parameters
    ----------
    matrix : array_like, shape (m, n) or (n,)
        The numbers (a 1-D array is one row).
    indent : str, optional
        Put before each line.
    where : str, optional
        As :func:`f32_list`.

    Returns
    -------
    str
    """
    arr = np.asarray(matrix, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    return "\n".join(indent + f32_list(row, f"{where}[{i}]") for i, row in enumerate(arr))


def g3(values) -> str:
    """Numbers for people (comments, descriptions): ``%.3g`` each, comma separated.

    Parameters
    ----------
    values : array_like
        A number or numbers (flattened).

    Returns
    -------
    str
    """
    arr = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    return ", ".join(f"{v:.3g}" for v in arr)


def xml_text(value) -> str:
    """Escape text for an XML element or attribute (``& < > "``).

    Parameters
    ----------
    value : object
        Escaped as its ``str``.

    Returns
    -------
    str
    """
    s = str(value)
    return (s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def cdata(value) -> str:
    """Text for a ``<![CDATA[...]]>`` section (``]]>`` split so it cannot end the section).

    Parameters
    ----------
    value : object
        The section's text (its ``str``), e.g. a calculator script.

    Returns
    -------
    str
    """
    return str(value).replace("]]>", "]]]]><![CDATA[>")


def sig_count(prefix: str, n: int) -> str:
    """An iccMAX n-channel signature: ``sig_count('nc', 36) == 'nc0024'`` (hexadecimal count).

    Parameters
    ----------
    prefix : str
        The two-letter family (``"nc"`` device channels, ``"mc"`` MCS channels, ``"rs"``
        spectral PCS).
    n : int
        Channels, 1..65535.

    Returns
    -------
    str

    Raises
    ------
    AppearError
        A count outside 1..65535.
    """
    if not 1 <= int(n) <= 0xFFFF:
        raise AppearError(f"{prefix} colour space: {n} channels is outside 1..65535")
    return f"{prefix}{int(n):04X}"


@functools.lru_cache(maxsize=4)
def _environment(template_dir: str):
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(template_dir),
        undefined=jinja2.StrictUndefined,
        autoescape=False,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["f32"] = f32
    env.filters["f32_list"] = f32_list
    env.filters["f32_rows"] = f32_rows
    env.filters["g3"] = g3
    env.filters["xml"] = xml_text
    env.filters["cdata"] = cdata
    env.globals["sig_count"] = sig_count
    return env


def render(name: str, context: dict, template_dir: str | Path | None = None) -> str:
    """Render template ``name`` (relative to ``profiles_templates/``) with ``context``.

    A name the context lacks is an error (StrictUndefined), reported as :class:`AppearError`.

    Parameters
    ----------
    name : str
        The template's file name.
    context : dict
        The template's values.
    template_dir : str, Path or None, optional
        Another template folder; None for :data:`TEMPLATE_DIR`.

    Returns
    -------
    str
        The text, ending in exactly one newline.

    Raises
    ------
    AppearError
        A value the context lacks, or a template not found.
    """
    import jinja2

    folder = str(Path(template_dir) if template_dir is not None else TEMPLATE_DIR)
    env = _environment(folder)
    try:
        text = env.get_template(name).render(**context)
    except jinja2.UndefinedError as exc:
        raise AppearError(f"template {name}: {exc.message}") from None
    except jinja2.TemplateNotFound as exc:
        raise AppearError(f"template {exc.name} not found in {folder}") from None
    # one newline at the end, none doubled by blocks
    return text.rstrip("\n") + "\n"
