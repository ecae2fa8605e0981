"""``appear validate``: ICC.1 (v2/v4) and ICC.2 (v5, iccMAX) profiles, XML or binary, checked
against the specifications and the reference validator's rules (issue #11).

:func:`validate_file` gives a :class:`Report` of :class:`Finding` s, one per problem, each
with a severity: ``error`` (the profile is invalid), ``warning`` or ``info``. The modules:

* :mod:`~.structure`: the binary form's bytes (size field, 'acsp', tag table, profile ID);
* :mod:`~.header`: header fields (version, class / space / PCS, intent, illuminant, spectral);
* :mod:`~.rules`: tag types per signature, required and excluded tags per class;
* :mod:`~.checks`: the loaded profile (types, required tags, transforms and their channels,
  calculator validation through the engine, the plain tags a CMM reads).
"""

from __future__ import annotations

from pathlib import Path

from appear_cli.errors import AppearError
from appear_cli.iccmax.validate.checks import check_tags, check_transforms, check_values
from appear_cli.iccmax.validate.findings import (ERROR, EXIT_INVALID, EXIT_UNREADABLE,
                                                 EXIT_VALID, INFO, SEVERITIES, WARNING, Finding,
                                                 Report)
from appear_cli.iccmax.validate.header import check_header
from appear_cli.iccmax.validate.structure import (check_structure, is_binary_profile,
                                                  profile_id, version_of)

#: Largest file ``validate`` reads (the binary reader's cap; XML profiles of the kit are far
#: smaller).
MAX_FILE_BYTES = 512 * 1024 * 1024


def _read(path: Path) -> bytes:
    from appear_cli.fileio import require_file

    require_file(path, "profile")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise AppearError(f"{size} bytes exceed the cap of {MAX_FILE_BYTES} for a profile",
                          where=str(path))
    return path.read_bytes()


def _looks_like_xml(data: bytes) -> bool:
    head = data[:256].lstrip(b"\xef\xbb\xbf \t\r\n")
    return head.startswith(b"<")


def validate_file(path) -> Report:
    """Validate one profile file (XML or binary, recognised by its first bytes).

    Parameters
    ----------
    path : str or Path
        The profile file.

    Returns
    -------
    Report
        An unreadable file is ``report.unreadable``, never an exception.
    """
    path = Path(path)
    try:
        data = _read(path)
    except (AppearError, OSError) as exc:
        report = Report(str(path))
        text = getattr(exc, "message", None) or str(exc)
        report.unreadable = text[len(str(path)) + 2:] if text.startswith(f"{path}: ") else text
        return report
    return validate_bytes(data, path)


def validate_bytes(data: bytes, path) -> Report:
    """Validate the profile ``data`` (XML or binary).

    Never raises for a bad profile: every problem is a finding (``report.unreadable`` when it
    is not a profile at all). The loaded profile is ``report.profile`` (None when it could not
    be loaded).

    Parameters
    ----------
    data : bytes
        The profile's bytes.
    path : str or Path
        Names the profile in the findings; an XML profile's imports resolve in its folder.

    Returns
    -------
    Report
    """
    path = Path(path)
    report = Report(str(path))
    if is_binary_profile(data):
        if len(data) < 128:
            report.unreadable = f"{len(data)} bytes cannot hold the 128-byte header"
            return report
        from appear_cli.iccmax import binary

        report.form = "icc"
        report.version = f"{version_of(data):.2f}"
        check_structure(data, report)
        _check_loaded(path, report, lambda: binary.decode(data, str(path)))
        return report
    if not _looks_like_xml(data):
        report.unreadable = "neither an ICC profile (no 'acsp' at byte 36) nor XML"
        return report
    from appear_cli.iccmax.xmlsafe import parse_xml_bytes

    report.form = "xml"
    try:
        root = parse_xml_bytes(data, str(path))
    except AppearError as exc:
        report.unreadable = exc.message
        return report
    if root.tag != "IccProfile":
        report.unreadable = f"root element is <{root.tag}>, <IccProfile> expected"
        return report
    _check_loaded(path, report, lambda: root)
    return report


def _check_loaded(path: Path, report: Report, tree) -> None:
    """Load the profile from ``tree()`` (its <IccProfile> tree) and check it."""
    from appear_cli.iccmax.profile import profile_from_tree
    from appear_cli.iccmax.validate.checks import finding_message

    try:
        profile = profile_from_tree(tree(), path)
    except AppearError as exc:
        report.error("read", finding_message(exc, report.path))
        return
    report.profile = profile
    if report.version is None:
        report.version = f"{profile.header.version:.2f}"
    check_header(profile.header, report)
    check_tags(profile, report)
    check_transforms(profile, report)
    check_values(profile, report)


__all__ = ["ERROR", "EXIT_INVALID", "EXIT_UNREADABLE", "EXIT_VALID", "INFO", "SEVERITIES",
           "WARNING", "Finding", "Report", "check_structure", "is_binary_profile", "profile_id",
           "validate_bytes", "validate_file"]
