"""Progress on stderr for long work; silent when ``quiet``.

Lines are only written when stderr is a terminal or at coarse steps otherwise, so logs
of CI runs stay short. While work is under way a line ends with an estimate of the time
left (the mean rate so far); the final line gives the elapsed time only.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Report ``done / total`` for a named task on stderr.

    Parameters
    ----------
    label : str
        The task's name, the start of every line.
    total : int, optional
        The number of steps; without it the lines give the count done only (no percentage, no
        estimate of the time left).
    quiet : bool, optional
        Write nothing.
    stream : file_like, optional
        Where to write; default :data:`sys.stderr`.
    min_interval : float, optional
        Seconds between two lines while work is under way (the final line is always written).

    Examples
    --------
    >>> p = Progress("fitting", total=10, quiet=True)
    >>> p.advance(3); p.close()
    """

    def __init__(self, label: str, total: int | None = None, quiet: bool = False,
                 stream=None, min_interval: float = 0.5):
        self.label = label
        self.total = total
        self.quiet = quiet
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.min_interval = min_interval
        self._start = time.perf_counter()
        self._last = 0.0
        self._written = None  # the ``done`` count of the last line written
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def advance(self, n: int = 1) -> None:
        """Count ``n`` more steps done; write a line if ``min_interval`` has passed.

        Parameters
        ----------
        n : int, optional
            Steps done since the last call.
        """
        self.done += n
        now = time.perf_counter()
        if self.quiet or now - self._last < self.min_interval:
            return
        self._last = now
        self._write(final=False)

    def _write(self, final: bool) -> None:
        if final and not self._tty and self._written == self.done:
            return  # that line is already in the log
        self._written = self.done
        elapsed = time.perf_counter() - self._start
        if self.total:
            text = f"{self.label}: {self.done}/{self.total} ({100.0 * self.done / self.total:.0f}%) {elapsed:.1f}s"
            eta = self.eta(elapsed)
            if eta is not None and not final:
                text += f", about {format_duration(eta)} left"
        else:
            text = f"{self.label}: {self.done} {elapsed:.1f}s"
        end = "\n" if (final or not self._tty) else "\r"
        self.stream.write(text + end)
        self.stream.flush()

    def eta(self, elapsed: float) -> float | None:
        """Seconds left at the mean rate so far (None before the first step or once done).

        Parameters
        ----------
        elapsed : float
            Seconds since the start.

        Returns
        -------
        float or None
            ``elapsed * (total - done) / done``.

        Examples
        --------
        >>> p = Progress("x", total=4, quiet=True); p.done = 1
        >>> p.eta(2.0)
        6.0
        """
        if not self.total or self.done <= 0 or self.done >= self.total:
            return None
        return elapsed * (self.total - self.done) / self.done

    def close(self) -> None:
        """Write the final line (elapsed time, no estimate) unless quiet."""
        if not self.quiet:
            self._write(final=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:
            self.close()
        return False


def format_duration(seconds: float) -> str:
    """A short human duration: ``'42s'``, ``'3m05s'``, ``'1h02m'``.

    Parameters
    ----------
    seconds : float
        The duration in seconds (negative values count as 0).

    Returns
    -------
    str
        Whole seconds under a minute, minutes and seconds under an hour, else hours and minutes.

    Examples
    --------
    >>> format_duration(42.4), format_duration(185), format_duration(3725)
    ('42s', '3m05s', '1h02m')
    """
    s = int(round(max(seconds, 0.0)))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


def info(message: str, quiet: bool = False) -> None:
    """Write a one-line note on stderr (unless quiet).

    Parameters
    ----------
    message : str
        The note, without a line end.
    quiet : bool, optional
        Write nothing.
    """
    if not quiet:
        sys.stderr.write(message + "\n")
        sys.stderr.flush()
