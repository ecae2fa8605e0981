"""The demo's target step: the Appendix C target's relief and colours soft-proofed under a light sweep.

Called by :func:`appear_cli.demo.run_demo` after its own soft proof. The target (wedges
layout, every slope, the first ``wedges`` rows of the chart) is rendered at a low dpi; its
colour map is the CMYK through the shipped print model (:mod:`.printmodel`: Yule-Nielsen
Neugebauer, n = 2) with the demo's fitted primaries (their flat 45:0 XYZ); then the soft proof
(AIB with the demo's slope data, MID/MVIS profiles, our engine) under the demo's light sweep.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.target.layout import SLOPES, build_layout, pixel_size, render_rows
from appear_cli.target.printmodel import DEFAULT_N, cmyk_to_xyz

#: Demo sizes: dpi of the target images and wedges (chart rows) kept.
SIZES = {"small": {"dpi": 20.0, "wedges": 1}, "normal": {"dpi": 30.0, "wedges": 2}}
#: Light azimuth of the target's sweep: 90 degrees, from the top of the image, the side the
#: rising (15 and 45 degree) faces turn to; the wedges run along x, their faces along y.
LIGHT_AZIMUTH = 90.0


def target_step(out, fit: dict, size: str, sweep: str, quiet: bool, lines: list, sections: list,
                light_azimuth: float = LIGHT_AZIMUTH) -> dict:
    """Write ``out/target/`` (height, XYZ colour map, soft proof) and append a report section.

    Parameters
    ----------
    out : str or path_like
        The demo's output folder (``primaries.json`` and ``slopes.json`` are read from it).
    fit : dict
        The demo's BRDF fit (``samples[name]["xyz_045"]`` on the Y = 100 scale, ``white``,
        ``illuminant``).
    size : str
        ``"small"`` or ``"normal"`` (:data:`SIZES`: dpi and chart rows kept).
    sweep : str
        The light zenith sweep of the soft proof, e.g. ``"0:60:30"`` (degrees).
    quiet : bool
        No progress on stderr.
    lines : list of str
        The demo's summary lines; one is appended.
    sections : list of Section
        The report's sections; one is appended.
    light_azimuth : float, optional
        Light azimuth in degrees (90: from the top of the image).

    Returns
    -------
    dict
        ``patches``, ``dpi``, ``size`` ([W, H] pixels) and ``mean_y`` (per light zenith, the mean
        rendered Y, Y = 1, at the patch centres of each slope).
    """
    from appear_cli import softproof as sp
    from appear_cli.demo.report import relative_paths
    from appear_cli.fileio import write_json
    from appear_cli.io.tiff import open_tiff, write_tiff
    from appear_cli.demo.report import Section
    from appear_cli.target.write import height_metadata, write_preview

    cfg = SIZES[size]
    tdir = Path(out) / "target"
    tdir.mkdir(parents=True, exist_ok=True)
    lay = build_layout("wedges", SLOPES, wedges=cfg["wedges"])
    dpi = cfg["dpi"]
    W, H = pixel_size(lay, dpi)
    cmyk, height = render_rows(lay, dpi, 0, H)
    prim = {n: np.asarray(s["xyz_045"], float) / 100.0 for n, s in fit["samples"].items()}
    xyz = cmyk_to_xyz(cmyk.astype(float) / 2.55, prim)
    meta = height_metadata(dpi, lay)
    write_tiff(tdir / "target-height.tif", height, metadata=meta)
    write_tiff(tdir / "target-xyz.tif", xyz.astype(np.float32),
               metadata={"format": "appear-xyz", "xyz_scale": 1.0, "white": fit["white"],
                         "illuminant": fit["illuminant"],
                         "print_model": f"Yule-Nielsen Neugebauer n={DEFAULT_N:g}, the demo's primaries"})
    write_preview(tdir / "target-preview.png", lay, dpi)
    summary = sp.softproof(tdir / "target-xyz.tif", Path(out) / "primaries.json", tdir / "target-proof.png",
                           height=tdir / "target-height.tif", pitch=meta["pitch"], height_unit=meta["height_unit"],
                           slopes=Path(out) / "slopes.json", light=f"45,{light_azimuth:g}", view="0,0",
                           sweep=sweep, xyz_out=tdir / "target-proof-xyz.tif", engine="profiles",
                           profile_dir=tdir, aib_method="exact", quiet=quiet)
    write_json(tdir / "softproof-summary.json", relative_paths(summary, Path(out)))
    pitch = 25.4 / dpi
    centres = {}
    for p in lay.patches:
        x, y = p.centre
        centres.setdefault(p.slope_deg, []).append((int(y / pitch), int(x / pitch)))
    rows = []
    for rnd in summary["renders"]:
        with open_tiff(rnd["xyz_path"]) as t:
            Y = t.read()[..., 1].astype(float)
        rows.append([f"{rnd['light'][0]:g}"] + [float(np.mean([Y[i, j] for i, j in centres[s]])) for s in SLOPES])
    flat_y = float(np.mean([xyz[i, j, 1] for i, j in centres[0.0]]))
    sec = Section("5. The printed target (Appendix C) soft-proofed")
    sec.add_text(f"The target of appear make-target (FOGRA Media Wedge CMYK V3.0, patches 1-{12 * cfg['wedges']}: "
                 f"{cfg['wedges']} of the 6 rows of the flat chart and of the 15/30 and 45/60 wedge pairs, "
                 f"10 mm ridges) at "
                 f"{dpi:g} dpi, {W} x {H} pixels. Colour map: the CMYK through the shipped print model "
                 f"(Yule-Nielsen Neugebauer, n = {DEFAULT_N:g}, black blended towards the K solid) with the "
                 f"primaries fitted in step 2 (their flat 45:0 XYZ): a documented stand-in, not a measured "
                 f"print. Soft proof as in step 4 (slope-adjusted AIB, MID and MVIS profiles, our engine), "
                 f"light azimuth {light_azimuth:g} (from the top of the image: the 15 and 45 degree faces turn "
                 f"towards it, the 30 and 60 degree faces away), view 0,0. Files in target/.")
    sec.add_figure("target/" + Path(summary["contact_sheet"]).name,
                   "The target under the light sweep (one rendering per light zenith).")
    sec.add_table(["light zenith"] + [f"mean Y, {s:g} deg patches" for s in SLOPES], rows,
                  f"Mean rendered Y (Y = 1 scale) at the patch centres of each slope; the flat colour map "
                  f"(45:0) has mean Y {flat_y:.3f} on the flat chart.")
    sec.add_figure("target/target-preview.png", "make-target's preview of the same target (print model, "
                   "D50, shaded by the relief).", kind="map")
    sections.append(sec)
    lines.append(f"target: {len(lay.patches)} patches at {dpi:g} dpi ({W} x {H}), {len(summary['renders'])} "
                 f"renders -> target/{Path(summary['contact_sheet']).name}")
    return {"patches": len(lay.patches), "dpi": dpi, "size": [W, H], "mean_y": rows}

