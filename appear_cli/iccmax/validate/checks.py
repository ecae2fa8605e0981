"""Checks of ``appear validate`` on a loaded :class:`~appear_cli.iccmax.profile.Profile` (both
forms): tag types per signature, required and excluded tags per class, channel counts of each
transform against the header's spaces, the transforms themselves (the engine parses and
validates every element; calculators through the stack checks of
:mod:`appear_cli.iccmax.calc.validate`), and the plain tags a CMM reads."""

from __future__ import annotations

from appear_cli.errors import AppearError
from appear_cli.iccmax.binary.profile import UNKNOWN_TYPE_XML as UNDECODED
from appear_cli.iccmax.validate.rules import (TRANSFORM_SPACES, allowed_types, excluded,
                                              missing_required)


def finding_message(exc: AppearError, path: str) -> str:
    """The error text without the file name.

    The report names the file once; a line number stays: ``line 26 (CalculatorElement): ...``.

    Parameters
    ----------
    exc : AppearError
        The error.
    path : str
        The file it names first.

    Returns
    -------
    str
    """
    text = exc.message
    if text.startswith(path):
        text = text[len(path):]
        text = f"line {text[1:]}" if text[:1] == ":" and text[1:2].isdigit() else \
            text.lstrip(": ")
    return text


def _type_names(name: str) -> set[str]:
    """``name`` and the other XML names of the same binary type (the binary registry's
    aliases: a decoded 'sf32' is ``s15Fixed16NumberType``, iccToXml writes
    ``s15Fixed16ArrayType``)."""
    from appear_cli.iccmax.binary import TAG_TYPES

    for codec in TAG_TYPES.values():
        names = {codec.xml_name, *codec.xml_aliases}
        if name in names:
            return names
    return {name}


def check_tags(profile, report) -> None:
    """Tag types, required and excluded tags.

    Parameters
    ----------
    profile : Profile
        The loaded profile (:mod:`appear_cli.iccmax.cmm.profile`).
    report : Report
        Where the findings go (:class:`~appear_cli.iccmax.validate.findings.Report`).
    """
    h = profile.header
    for sig in sorted(profile.tags):
        tag = profile.tags[sig]
        allowed = allowed_types(sig, h.version)
        if allowed is None:
            continue
        if tag.type == UNDECODED:
            # a binary tag whose type the reader keeps as raw bytes: its contents are not
            # checked (the reference's CIccTagUnknown)
            report.info("tags.undecoded", f"type '{tag.node.get('type', '?')}' is kept as "
                                          "raw bytes; its contents are not checked", tag=sig)
            continue
        if not allowed:
            report.error("tags.type", f"tag {sig.strip()} does not exist in version "
                                      f"{h.version:.2f}", tag=sig)
        elif not _type_names(tag.type) & set(allowed):
            report.error("tags.type", f"{tag.type} is not allowed here (allowed: "
                                      f"{', '.join(allowed)})", tag=sig)
    for severity, message in missing_required(h.device_class, h.colour_space, h.pcs,
                                              h.version, set(profile.tags)):
        report.add(severity, "tags.required", message)
    for sig in excluded(h.device_class, set(profile.tags)):
        report.warning("tags.excluded", f"has no meaning in a {h.device_class.strip()!r} "
                                        "profile", tag=sig)


def _channels(h, what) -> int | None:
    """Channels of a header space ('colour', 'pcs', ...); None when unset."""
    if isinstance(what, int):
        return what
    n = {"colour": h.colour_channels, "pcs": h.pcs_channels, "spectral": h.spectral_channels,
         "mcs": h.mcs_channels}[what]
    return n or None


def expected_channels(profile, sig: str) -> tuple[int | None, int | None]:
    """(inputs, outputs) the header implies for transform tag ``sig`` (None: not implied).

    Parameters
    ----------
    profile : Profile
        The loaded profile (its header's spaces).
    sig : str
        A transform tag signature, e.g. ``"A2B0"``.

    Returns
    -------
    tuple of (int or None)
    """
    spaces = TRANSFORM_SPACES.get(sig[:3])
    if spaces is None or sig in ("c2sp", "s2cp"):
        return None, None
    return _channels(profile.header, spaces[0]), _channels(profile.header, spaces[1])


def check_transforms(profile, report) -> None:
    """Parse every transform tag; report parse errors and channel counts.

    Parameters
    ----------
    profile, report
        As :func:`check_tags`.
    """
    for sig in sorted(profile.tags):
        tag = profile.tags[sig]
        if not profile.is_transform(sig):
            continue
        try:
            chain = profile.transform(sig)
        except AppearError as exc:
            report.error("transform", finding_message(exc, report.path), tag=sig)
            continue
        except ArithmeticError as exc:
            # well-formed but numerically degenerate parameters (a CAM with luminance 0):
            # valid to the reference, which checks structure, but it cannot be run
            report.warning("transform.numeric", f"cannot be evaluated: {exc}", tag=sig)
            continue
        if tag.type == "multiProcessElementType" and not getattr(chain, "elements", None):
            report.warning("transform.empty", "no processing elements", tag=sig)
        n_in, n_out = expected_channels(profile, sig)
        if n_in is not None and chain.n_in != n_in:
            report.error("transform.channels", f"takes {chain.n_in} channels, the header's "
                                               f"space has {n_in}", tag=sig)
        if n_out is not None and chain.n_out != n_out:
            report.error("transform.channels", f"gives {chain.n_out} channels, the header's "
                                               f"space has {n_out}", tag=sig)


def check_values(profile, report) -> None:
    """The plain tags a chain reads: svcn, ncl2, mcta, wtpt.

    Parameters
    ----------
    profile, report
        As :func:`check_tags`.
    """
    h = profile.header
    for check, read in (("tags.svcn", lambda: profile.viewing_conditions),
                        ("tags.ncl2", lambda: profile.named_colours),
                        ("tags.mcta", lambda: profile.channel_names()),
                        ("tags.wtpt", lambda: profile.media_white)):
        try:
            value = read()
        except AppearError as exc:
            report.error(check, finding_message(exc, report.path), tag=check.split(".")[1].ljust(4))
            continue
        if check == "tags.svcn" and value is not None and value.illuminant_xyz is not None:
            if value.illuminant_xyz[1] <= 1.0:
                report.warning("tags.svcn", "illuminant XYZ looks normalised (Y = "
                                            f"{value.illuminant_xyz[1]:g}); it should be the "
                                            "absolute luminance in cd/m2", tag="svcn")
        if check == "tags.mcta" and value is not None and h.mcs_channels and \
                len(value) != h.mcs_channels:
            report.error("tags.mcta", f"names {len(value)} channels, the MCS {h.mcs!r} has "
                                      f"{h.mcs_channels}", tag="mcta")
        if check == "tags.wtpt" and value is not None and not value[1] > 0:
            report.error("tags.wtpt", f"media white {value} has no positive Y", tag="wtpt")
