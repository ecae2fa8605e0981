"""Findings of ``appear validate`` and the report that collects them.

A finding has a severity (:data:`ERROR` makes the profile invalid, :data:`WARNING` and
:data:`INFO` do not), the check that made it (``header.version``, ``tags.required``...),
the tag it is about (signature, or None for the whole profile) and a message.
"""

from __future__ import annotations

from dataclasses import dataclass, field

ERROR = "error"
WARNING = "warning"
INFO = "info"
SEVERITIES = (ERROR, WARNING, INFO)

#: Exit codes of ``appear validate``: valid (warnings allowed), invalid, unreadable.
EXIT_VALID, EXIT_INVALID, EXIT_UNREADABLE = 0, 1, 2


@dataclass(frozen=True)
class Finding:
    """One problem (or remark) that validating a profile found.

    Parameters
    ----------
    severity : {"error", "warning", "info"}
        :data:`ERROR` makes the profile invalid; :data:`WARNING` and :data:`INFO` do not.
    check : str
        The check that made it (``header.version``, ``tags.required``...).
    message : str
        What is wrong.
    tag : str or None, optional
        The tag signature it is about; None for the whole profile.
    """

    severity: str
    check: str
    message: str
    tag: str | None = None

    def line(self, path: str) -> str:
        """One line of text: ``path: severity: [tag] message (check)``.

        Parameters
        ----------
        path : str
            The profile's name.

        Returns
        -------
        str
        """
        where = f"{path}: {self.severity}: "
        tag = f"tag {self.tag.strip() or repr(self.tag)}: " if self.tag is not None else ""
        return f"{where}{tag}{self.message} [{self.check}]"

    def as_dict(self) -> dict:
        """The finding as a JSON-ready dict (severity, check, tag, message)."""
        return {"severity": self.severity, "check": self.check, "tag": self.tag,
                "message": self.message}


@dataclass
class Report:
    """What validating one file found.

    Parameters
    ----------
    path : str
        The profile's name.
    form : {"xml", "icc"} or None, optional
        The profile's form; None while unread or when unreadable.
    version : str or None, optional
        The profile version read, e.g. ``"5.00"``.
    findings : list of Finding, optional
        The findings, in the order made.
    unreadable : str or None, optional
        Why the file is not a profile at all.
    profile : Profile or None, optional
        The loaded profile (not part of the findings).
    """

    path: str
    form: str | None = None
    version: str | None = None
    findings: list[Finding] = field(default_factory=list)
    unreadable: str | None = None
    #: the loaded Profile (not part of the findings; None when it could not be loaded)
    profile: object = field(default=None, repr=False, compare=False)

    def add(self, severity: str, check: str, message: str, tag: str | None = None) -> None:
        """Add a finding.

        Parameters
        ----------
        severity, check, message, tag
            As :class:`Finding`.
        """
        self.findings.append(Finding(severity, check, message, tag))

    def error(self, check: str, message: str, tag: str | None = None) -> None:
        """Add an error: the profile is invalid.

        Parameters
        ----------
        check, message, tag
            As :class:`Finding`.
        """
        self.add(ERROR, check, message, tag)

    def warning(self, check: str, message: str, tag: str | None = None) -> None:
        """Add a warning (the profile stays valid).

        Parameters
        ----------
        check, message, tag
            As :meth:`error`.
        """
        self.add(WARNING, check, message, tag)

    def info(self, check: str, message: str, tag: str | None = None) -> None:
        """Add a remark for information only.

        Parameters
        ----------
        check, message, tag
            Likewise (:meth:`error`).
        """
        self.add(INFO, check, message, tag)

    def count(self, severity: str) -> int:
        """How many findings have ``severity``.

        Parameters
        ----------
        severity : {"error", "warning", "info"}
            The severity counted.

        Returns
        -------
        int
        """
        return sum(f.severity == severity for f in self.findings)

    @property
    def verdict(self) -> str:
        """'unreadable', 'invalid', 'warnings' or 'valid'."""
        if self.unreadable is not None:
            return "unreadable"
        if self.count(ERROR):
            return "invalid"
        return "warnings" if self.count(WARNING) else "valid"

    @property
    def exit_code(self) -> int:
        return {"unreadable": EXIT_UNREADABLE, "invalid": EXIT_INVALID}.get(self.verdict,
                                                                           EXIT_VALID)

    def lines(self) -> list[str]:
        """The report as text: one finding a line, then the verdict."""
        if self.unreadable is not None:
            return [f"{self.path}: unreadable: {self.unreadable}"]
        out = [f.line(self.path) for f in self.findings]
        n_err, n_warn = self.count(ERROR), self.count(WARNING)
        out.append(f"{self.path}: {self.verdict} ({self.form}, version {self.version}; "
                   f"{n_err} error{'s' * (n_err != 1)}, {n_warn} warning{'s' * (n_warn != 1)})")
        return out

    def as_dict(self) -> dict:
        """The report as a JSON-ready dict (path, form, version, verdict, findings)."""
        return {"path": self.path, "form": self.form, "version": self.version,
                "verdict": self.verdict, "unreadable": self.unreadable,
                "findings": [f.as_dict() for f in self.findings]}
