"""The element interface shared by every multi-processing element.

An element maps ``n_in`` channels to ``n_out`` channels. Internally elements work on
channel-first float32 blocks ``(n_in, pixels)`` (:meth:`Element.apply_cf`, which calculator
programs call on their stack slots); :meth:`Element.apply` is the public array API on
``(..., n_in)`` arrays, run block by block.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.calc.ops import env_signature

F32 = np.float32
#: Pixels per block of :meth:`Element.apply`.
APPLY_BLOCK = 65536


@dataclass(frozen=True)
class Limits:
    """Caps checked against sizes stated in a file before anything is allocated.

    Parameters
    ----------
    max_channels : int, optional
        Channels of an element (16-bit in the format).
    max_clut_inputs : int, optional
        CLUT input channels (the format allows 16).
    max_clut_values : int, optional
        Grid points x outputs of one CLUT.
    max_samples : int, optional
        Samples of one curve or tint array.
    max_nesting : int, optional
        Calculators inside calculators.
    """

    max_channels: int = 65535          # channels of an element (16-bit in the format)
    max_clut_inputs: int = 16          # CLUT input channels (the format allows 16)
    max_clut_values: int = 64 * 1024 * 1024   # grid points x outputs of one CLUT
    max_samples: int = 16 * 1024 * 1024       # samples of one curve or tint array
    max_nesting: int = 16              # calculators inside calculators


DEFAULT_LIMITS = Limits()


#: Names an environment variable can have: 1-4 printable ASCII characters (padded with
#: spaces to a signature, ``tI``) or 8 hex digits (the signature itself). Others (``é``,
#: five letters, nine hex digits) can match no variable.
_ENV_NAME = re.compile(r"[!-~]{1,4}|[0-9A-Fa-f]{8}")
#: A plain ASCII decimal number (Python's float() also takes ``1_0`` and Arabic-Indic digits).
_ENV_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def env_assignment(text: str) -> tuple[str, float]:
    """Read ``NAME=VALUE`` of a ``-e`` option.

    Parameters
    ----------
    text : str
        The option's value.

    Returns
    -------
    tuple
        ``(name, value)``: the variable's name as written (stripped) and the number.

    Raises
    ------
    AppearError
        No ``=``, a name that can match no variable, a value that is not a plain ASCII
        decimal number (``١``, ``1_0``), not finite, or that overflows float32 (``1e39``,
        the calculator's type).
    """
    name, sep, val = text.partition("=")
    name, val = name.strip(), val.strip()
    if not sep or not name:
        raise AppearError(f"-e takes NAME=VALUE, got {text!r}")
    if not _ENV_NAME.fullmatch(name):
        raise AppearError(f"-e {text}: the name {name!r} can match no environment variable "
                          f"(1 to 4 ASCII characters such as tI or bkgX, or 8 hex digits)")
    if val.lower().lstrip("+-") in ("nan", "inf", "infinity"):
        raise AppearError(f"-e {text}: {val!r} is not a finite number")
    if not _ENV_NUMBER.fullmatch(val):
        raise AppearError(f"-e {text}: {val!r} is not a number (plain ASCII digits, as 30 or -1.5e2)")
    number = float(val)
    if not np.isfinite(number) or abs(number) > float(np.finfo(F32).max):
        raise AppearError(f"-e {text}: {val!r} overflows float32 (the calculator's numbers "
                          f"reach {float(np.finfo(F32).max):.4g})")
    return name, number


def env_table(env) -> dict:
    """Environment mapping ``{"tI": 30.0, ...}`` to the reference's signature -> float32.

    Parameters
    ----------
    env : dict or None
        Name -> value of the CMM environment variables. Names of 1 to 4 characters are
        padded with spaces (``tI`` is ``'tI  '``), 8 hex digits give the signature itself;
        integer keys are taken as signatures.

    Returns
    -------
    dict
        int signature -> numpy.float32 value (empty for no ``env``).
    """
    if not env:
        return {}
    table = {}
    for key, value in env.items():
        sig = key if isinstance(key, (int, np.integer)) else env_signature(str(key))
        table[int(sig)] = F32(value)
    return table


class Element:
    """Base class of the elements: channel counts, name and the apply methods.

    Parameters
    ----------
    n_in, n_out : int
        The channels the element takes and gives.
    name : str or None, optional
        The element's name, if the profile gives one.
    where : str, optional
        The profile (and tag) named in errors.
    """

    kind = "Element"

    def __init__(self, n_in: int, n_out: int, name: str | None = None, where: str = ""):
        self.n_in = int(n_in)
        self.n_out = int(n_out)
        self.name = name
        self.where = where

    def __repr__(self) -> str:
        label = f" {self.name!r}" if self.name else ""
        return f"<{self.kind}{label} {self.n_in}->{self.n_out}>"

    def set_interpolation(self, mode: str) -> None:
        """Set the CLUT interpolation for this element and everything inside it.

        As the reference's ``Begin(nInterp)`` passes it down; elements without a CLUT
        ignore it.

        Parameters
        ----------
        mode : str
            ``"linear"``, or ``"tetrahedral"`` for 3-input CLUTs.
        """

    def apply_cf(self, X: np.ndarray, env=None, tracer=None) -> np.ndarray:
        """Apply the element to a channel-first block.

        Parameters
        ----------
        X : numpy.ndarray
            float32, shape (n_in, n): one row a channel (calculator programs pass their
            stack slots).
        env : dict or None, optional
            Signature -> float32 value of the environment variables (:func:`env_table`).
        tracer : object or None, optional
            A calculator tracer, which elements holding calculators report to
            (:mod:`appear_cli.iccmax.calc.trace`); others ignore it.

        Returns
        -------
        numpy.ndarray
            A new float32 array, shape (n_out, n).
        """
        raise NotImplementedError

    def apply(self, x, env=None) -> np.ndarray:
        """Apply the element to values, pixel-major, block by block.

        Parameters
        ----------
        x : array_like, shape (..., n_in)
            Values, float32 or float64.
        env : dict or None, optional
            CMM environment variable names -> values (``{"tI": 30.0}``; :func:`env_table`).

        Returns
        -------
        numpy.ndarray
            float32, shape (..., n_out).

        Raises
        ------
        AppearError
            ``x`` does not have ``n_in`` channels.
        """
        x = np.asarray(x)
        if x.ndim == 0 or x.shape[-1] != self.n_in:
            raise AppearError(f"{self.kind} expects {self.n_in} channels, got array of shape "
                              f"{x.shape}", where=self.where or None)
        lead = x.shape[:-1]
        flat = x.reshape(-1, self.n_in)
        table = env_table(env)
        out = np.empty((flat.shape[0], self.n_out), dtype=F32)
        for a in range(0, flat.shape[0], APPLY_BLOCK):
            b = min(flat.shape[0], a + APPLY_BLOCK)
            X = np.ascontiguousarray(flat[a:b].T, dtype=F32)
            self._apply_block(X, table, out[a:b])
        return out.reshape(lead + (self.n_out,))

    def _apply_block(self, X, env, out) -> None:
        """Write the result of block ``X`` (n_in, m) into ``out`` (m, n_out)."""
        out[...] = self.apply_cf(X, env).T


def channels(node, where: str, limits: Limits) -> tuple[int, int]:
    """Read an element's ``InputChannels`` / ``OutputChannels``, checked against the caps.

    Parameters
    ----------
    node : lxml.etree._Element
        The element's XML.
    where : str
        Named in errors.
    limits : Limits
        The caps.

    Returns
    -------
    tuple of int
        ``(n_in, n_out)``.

    Raises
    ------
    AppearError
        Counts that are not positive integers or exceed ``limits.max_channels``.
    """
    try:
        n_in = int(node.get("InputChannels", "0"))
        n_out = int(node.get("OutputChannels", "0"))
    except ValueError:
        raise AppearError(f"{node.tag}: InputChannels / OutputChannels must be integers",
                          where=where) from None
    if n_in <= 0 or n_out <= 0:
        raise AppearError(f"{node.tag}: InputChannels and OutputChannels must be positive "
                          f"(got {n_in}, {n_out})", where=where)
    if n_in > limits.max_channels or n_out > limits.max_channels:
        raise AppearError(f"{node.tag}: more than {limits.max_channels} channels", where=where)
    return n_in, n_out
