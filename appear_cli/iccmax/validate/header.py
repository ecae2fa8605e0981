"""Header checks of ``appear validate`` on the parsed :class:`~appear_cli.iccmax.profile.Header`
(both forms): version, class / colour space / PCS consistency, rendering intent, PCS
illuminant, spectral PCS and its range, MCS (ICC.1:2010 clause 7.2, ICC.2:2019 clause 7.2)."""

from __future__ import annotations

import math

from appear_cli.io.colourdata import space_channels

#: Classes that exist only from version 5 (ICC.2).
V5_CLASSES = ("mid ", "mlnk", "mvis", "cenc")
PCS_SPACES = ("XYZ ", "Lab ")
#: The ICC.1 D50 tolerance of the header's PCS illuminant (as s15Fixed16 values).
D50_RANGE = ((0.9640, 0.9644), (1.0, 1.0), (0.8247, 0.8251))


def check_header(header, report) -> None:
    """Add the header's findings to ``report``.

    Parameters
    ----------
    header : Header
        The loaded profile's header (version, class, spaces, intent...).
    report : Report
        Where the findings go (:class:`~appear_cli.iccmax.validate.findings.Report`).
    """
    h = header
    version = h.version
    major = int(version)
    if major not in (2, 4, 5):
        report.error("header.version", f"version {version:.2f} is not an ICC version "
                                       "(2.x, 4.x or 5.x)")
    if major < 5 and h.device_class in V5_CLASSES:
        report.error("header.class", f"class {h.device_class!r} needs version 5 (ICC.2), "
                                     f"the header says {version:.2f}")
    _check_spaces(h, report)
    if h.rendering_intent not in (0, 1, 2, 3):
        report.error("header.intent", f"rendering intent {h.rendering_intent} is not 0-3")
    x, y, z = h.illuminant
    if not h.pcs and not h.spectral_pcs:
        pass  # no PCS (MID, material link): the illuminant is not used
    elif not all(math.isfinite(v) for v in (x, y, z)) or y <= 0:
        report.error("header.illuminant", f"PCS illuminant {h.illuminant} is not a white")
    elif major < 5 and not all(lo <= v <= hi for v, (lo, hi) in zip((x, y, z), D50_RANGE)):
        report.error("header.illuminant", f"PCS illuminant ({x:.4f}, {y:.4f}, {z:.4f}) is not "
                                          "D50; ICC.1 requires D50")
    _check_spectral(h, report)


def _check_spaces(h, report) -> None:
    cls, space, pcs = h.device_class, h.colour_space, h.pcs
    if h.version < 5:
        if not space:
            report.error("header.space", "no data colour space")
        if cls == "link":
            if not pcs:
                report.error("header.pcs", "a device link needs its output space in the PCS "
                                           "field")
        elif pcs not in PCS_SPACES:
            report.error("header.pcs", f"PCS {pcs!r} is not XYZ or Lab")
        if cls == "abst" and space not in PCS_SPACES:
            report.error("header.space", f"an abstract profile's data space {space!r} must be "
                                         "a PCS (XYZ or Lab)")
        return
    if cls in ("mid ", "mvis", "mlnk"):
        if not h.mcs:
            report.error("header.mcs", f"a {cls.strip()} profile needs an MCS")
        elif not h.mcs.startswith("mc"):
            report.error("header.mcs", f"MCS {h.mcs!r} is not a multiplex space mcNNNN")
    if cls == "link":
        return
    if pcs and pcs not in PCS_SPACES:
        report.error("header.pcs", f"PCS {pcs!r} is not XYZ or Lab")
    if cls not in ("mid ", "mlnk", "cenc") and not pcs and not h.spectral_pcs:
        report.error("header.pcs", "neither a colorimetric nor a spectral PCS is set")
    if cls == "abst" and space and space not in PCS_SPACES and not space.startswith(
            ("rs", "ts", "es", "bs", "sm")):
        report.error("header.space", f"an abstract profile's data space {space!r} must be a "
                                     "PCS")


def _check_spectral(h, report) -> None:
    if not h.spectral_pcs:
        if h.spectral_range is not None and h.spectral_range.steps:
            report.warning("header.spectral", "a spectral range without a spectral PCS")
        return
    r = h.spectral_range
    if r is None:
        report.error("header.spectral", "spectral PCS without a spectral range")
        return
    if r.steps < 2 or r.end <= r.start:
        report.error("header.spectral", f"spectral range {r.start:g}-{r.end:g} nm in "
                                        f"{r.steps} steps: needs end > start and 2 steps or more")
    prefix = h.spectral_pcs[:2]
    try:
        n = space_channels(h.spectral_pcs)
    except ValueError:
        report.error("header.spectral", f"unknown spectral PCS {h.spectral_pcs!r}")
        return
    if prefix in ("rs", "ts", "es") and n != r.steps:
        report.error("header.spectral", f"spectral PCS {h.spectral_pcs!r} has {n} channels, "
                                        f"the spectral range {r.steps} steps")
    if prefix in ("bs", "sm") and h.bispectral_range is None:
        report.error("header.spectral", f"bi-spectral PCS {h.spectral_pcs!r} without a "
                                        "bi-spectral range")
