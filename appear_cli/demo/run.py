"""The steps of ``appear demo`` (:func:`run_demo`), in the order the package docstring of
:mod:`appear_cli.demo` lists them: spectral estimation, the primaries' BRDFs and slopes, the
generated relief (:func:`wedge_relief`), the appearance image, the light sweep and report,
and the printed target of Appendix C (:func:`appear_cli.target.demo.target_step`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from appear_cli.demo.report import relative_paths

#: Region labels of :func:`wedge_relief`.
FLAT, FACE15, FACE30, FACE45, FACE60, TEXTURE, EDGE = 0, 1, 2, 3, 4, 5, 9
FACE_ANGLES = {FACE15: 15.0, FACE30: 30.0, FACE45: 45.0, FACE60: 60.0}


@dataclass(frozen=True)
class Relief:
    """A generated height map (mm) with the label of every pixel and its pixel pitch (mm).

    Parameters
    ----------
    height_mm : ndarray, shape (H, W)
        Heights in mm, float64.
    labels : ndarray of uint8, shape (H, W)
        The region of every pixel (the module's constants ``FLAT`` ... ``EDGE``).
    pitch_mm : float
        The pixel pitch, mm.
    faces : dict
        Label -> (first column, last column) of that face.
    texture_box : tuple of int
        ``(row0, row1, col0, col1)`` of the textured patch.
    ridges_mm : tuple of float, optional
        The nominal ridge height (mm) of each wedge pair, in order.
    """

    height_mm: np.ndarray   # (H, W) float64
    labels: np.ndarray      # (H, W) uint8, see the module constants
    pitch_mm: float
    faces: dict             # label -> (first column, last column) of that face
    texture_box: tuple      # (row0, row1, col0, col1) of the textured patch
    ridges_mm: tuple = ()   # nominal ridge height (mm) of each wedge pair, in order


def _prism(x, x0, rise_deg, fall_deg, peak_mm):
    """Heights (mm) of a triangular prism along ``x`` (mm): rises at ``rise_deg`` from ``x0``."""
    t1, t2 = np.tan(np.radians(rise_deg)), np.tan(np.radians(fall_deg))
    x_peak = x0 + peak_mm / t1
    x_end = x_peak + peak_mm / t2
    h = np.where(x < x_peak, t1 * (x - x0), t2 * (x_end - x))
    return np.clip(h, 0.0, None), x_peak, x_end


def wedge_relief(scale: float = 1.0, pitch_mm: float = 0.05) -> Relief:
    """The demo relief: the Appendix C wedge pairs (scaled down) and a textured patch.

    At ``scale = 1`` the image is 160 x 352 pixels at 0.05 mm: wedge pair A (15 degree face
    rising to a 1 mm ridge, 30 degree face falling), wedge pair B (45 and 60 degree faces,
    2 mm ridge), then a patch of smooth bumps; every length, the ridges included, grows with
    ``scale`` (``ridges_mm`` holds the nominal ridge heights). Pixels whose finite differences straddle a
    kink (foot or ridge) are labelled ``EDGE``; every other pixel of a face has exactly the
    face's slope.

    Parameters
    ----------
    scale : float, optional
        The factor on every length (pixels and ridge heights).
    pitch_mm : float, optional
        The pixel pitch, mm.

    Returns
    -------
    Relief
        The height map and its labels (the patch's bumps from a fixed seed: deterministic).
    """
    m = lambda v: int(round(v * scale))  # noqa: E731
    rows = m(160)
    margin = m(12)
    x_mm = (np.arange(m(352)) + 0.5) * pitch_mm
    height = np.zeros(x_mm.shape)
    faces = {}
    ridges = []
    labels_x = np.full(x_mm.shape, FLAT, np.uint8)
    x0 = margin * pitch_mm
    for rise, fall, peak, lr, lf in ((15.0, 30.0, 1.0 * scale, FACE15, FACE30),
                                     (45.0, 60.0, 2.0 * scale, FACE45, FACE60)):
        h, x_peak, x_end = _prism(x_mm, x0, rise, fall, peak)
        ridges.append(float(peak))
        inside = (x_mm > x0) & (x_mm < x_end)
        height = np.where(inside, h, height)
        labels_x[(x_mm > x0) & (x_mm < x_peak)] = lr
        labels_x[(x_mm > x_peak) & (x_mm < x_end)] = lf
        for kink in (x0, x_peak, x_end):  # central differences reach one pixel either side
            near = np.abs(x_mm - kink) < 1.5 * pitch_mm
            labels_x[near] = EDGE
        for lab in (lr, lf):
            cols = np.flatnonzero(labels_x == lab)
            faces[lab] = (int(cols[0]), int(cols[-1]))
        x0 = x_end + margin * pitch_mm
    H = np.tile(height, (rows, 1))
    labels = np.tile(labels_x, (rows, 1))
    # textured patch: smooth bumps (a fixed sum of Gaussians) right of the wedges
    c0 = int(np.ceil(x0 / pitch_mm))
    c1 = len(x_mm) - margin
    r0, r1 = margin, rows - margin
    if c1 - c0 >= 8:
        yy, xx = np.mgrid[r0:r1, c0:c1].astype(float)
        rng = np.random.default_rng(20231)  # fixed seed: the demo is deterministic
        bumps = np.zeros_like(xx)
        for _ in range(14):
            cy, cx = rng.uniform(r0, r1), rng.uniform(c0, c1)
            sig = rng.uniform(6, 14) * scale
            bumps += rng.uniform(0.06, 0.24) * scale * np.exp(-((yy - cy) ** 2 + (xx - cx) ** 2) / (2 * sig * sig))
        bumps += 0.03 * scale * np.sin(xx / (5.0 * scale)) * np.sin(yy / (6.0 * scale))
        # a smooth window takes the patch down to the substrate at its border (no cliff)
        wy = np.sin(np.pi * (yy - r0 + 0.5) / (r1 - r0)) ** 2
        wx = np.sin(np.pi * (xx - c0 + 0.5) / (c1 - c0)) ** 2
        bumps *= wx * wy
        H[r0:r1, c0:c1] = bumps
        labels[r0:r1, c0:c1] = TEXTURE
    return Relief(H, labels, pitch_mm, faces, (r0, r1, c0, c1), tuple(ridges))


#: Colour bands of the demo colour map, top to bottom: Neugebauer primaries by name.
BANDS = ("W", "C", "M", "Y", "R", "G", "B", "K")


def demo_colour_map(relief: Relief, primaries_xyz: dict) -> np.ndarray:
    """XYZ colour map (Y = 1 scale) for ``relief``: bands of the primaries across the wedges.

    ``primaries_xyz`` maps a primary name to its flat 45:0 XYZ (Y = 1). Each of the eight
    bands spans ``1/8`` of the rows; the textured patch is a smooth mix of C, M, Y and the
    substrate (a bilinear blend, like a vignette).

    Parameters
    ----------
    relief : Relief
        The relief (its shape and textured patch).
    primaries_xyz : dict
        Primary name (:data:`BANDS`) -> flat 45:0 XYZ, Y = 1 scale.

    Returns
    -------
    ndarray, shape (H, W, 3)
        The XYZ colour map, Y = 1 scale.
    """
    H, W = relief.labels.shape
    band = np.minimum((np.arange(H) * len(BANDS)) // H, len(BANDS) - 1)
    table = np.array([primaries_xyz[b] for b in BANDS], dtype=float)
    xyz = np.repeat(table[band][:, None, :], W, axis=1)
    r0, r1, c0, c1 = relief.texture_box
    if c1 > c0:
        u = np.linspace(0.0, 1.0, c1 - c0)[None, :, None]
        v = np.linspace(0.0, 1.0, r1 - r0)[:, None, None]
        corners = [np.asarray(primaries_xyz[k], float) for k in ("W", "C", "M", "Y")]
        xyz[r0:r1, c0:c1] = ((1 - u) * (1 - v) * corners[0] + u * (1 - v) * corners[1]
                             + (1 - u) * v * corners[2] + u * v * corners[3])
    return xyz


# --- simulated slope measurements (Article VIII inputs) -----------------------------------

#: Known parameters of the demo's simulated slope measurements: on a slope of s degrees the
#: printed white loses ``WHITE_LOSS * s/60`` of its XYZ (thinner varnish, more scattering
#: out of the measured cone) and the black gains ``BLACK_GAIN * (s/60)^1.2`` of the
#: white-black range (less ink lands on a steep slope). Illustrative, stated, not measured.
WHITE_LOSS = 0.05
BLACK_GAIN = 0.08
SLOPES_DEG = (0.0, 15.0, 30.0, 45.0, 60.0)


def simulated_slopes(white_flat_y100, black_flat_y100) -> dict:
    """An ``appear-slopes`` file (INTERFACES.md) for the demo, Y = 100 scale.

    Made from the known parameters :data:`WHITE_LOSS` and :data:`BLACK_GAIN` at
    :data:`SLOPES_DEG`.

    Parameters
    ----------
    white_flat_y100 : array_like, shape (3,)
        The flat white's XYZ, Y = 100 scale.
    black_flat_y100 : array_like, shape (3,)
        The flat black's XYZ, Y = 100 scale.

    Returns
    -------
    dict
        The slopes file's JSON content.
    """
    W = np.asarray(white_flat_y100, dtype=float)
    K = np.asarray(black_flat_y100, dtype=float)
    whites, blacks = [], []
    for s in SLOPES_DEG:
        t = s / 60.0
        whites.append([float(v) for v in W * (1.0 - WHITE_LOSS * t)])
        blacks.append([float(v) for v in K + (W - K) * BLACK_GAIN * t ** 1.2])
    return {"format": "appear-slopes", "version": 1, "geometry": "45:0",
            "slopes_deg": list(SLOPES_DEG), "white": whites, "black": blacks,
            "note": "simulated for the demo: white loss %.2f, black gain %.2f at 60 degrees"
                    % (WHITE_LOSS, BLACK_GAIN)}


# --- the demo run -----------------------------------------------------------------------------

#: Demo sizes: relief scale, BRDF fit restarts, light sweep.
SIZES = {"small": {"scale": 0.5, "starts": 1, "sweep": "0:60:30"},
         "normal": {"scale": 1.5, "starts": 3, "sweep": "0:60:15"}}
MODEL = "ward"          # the default BRDF model of the demo (Article VI); any registered one works
SPECTRAL_METHOD = "poly3"
LIGHT_AZIMUTH = 180.0      # light from the -x side: it faces the rising (15 and 45 degree) faces
VIEW = (0.0, 0.0)
PITCH_MM = 0.05


def _step_spectral(out, quiet, lines, report):
    """Article II: fit poly3 on the CIE 2017 99 samples, emit its profile, report Delta E00."""
    from appear_cli import colorimetry as cm
    from appear_cli.fileio import write_json
    from appear_cli.iccmax.emit import write_profile
    from appear_cli.demo.report import Section, plot_profiles
    from appear_cli.spectral import demo_training_set, fit_estimator

    train = demo_training_set()
    est = fit_estimator(SPECTRAL_METHOD, train, illuminant="D50", observer="2")
    model = est.to_model()
    write_json(out / "spectral-model.json", model)
    prof_report = write_profile("spectral", model, out / "spectral-poly3.xml", {})
    grid = train.grid
    xyz_d50 = cm.reflectance_to_xyz(train.reflectance, grid, "D50")
    R_est = est.predict(xyz_d50)
    rows = []
    for ill in ("D50", "D65", "A", "F11"):
        white = cm.white_xyz(ill, "2", grid)
        de = cm.delta_e_xyz(cm.reflectance_to_xyz(train.reflectance, grid, ill),
                            cm.reflectance_to_xyz(R_est, grid, ill), white, "de00")
        rows.append([ill, float(de.mean()), float(np.percentile(de, 95)), float(de.max())])
    rmse = np.sqrt(((R_est - train.reflectance) ** 2).mean(axis=1))
    # the emitted profile (B2A3: XYZ -> reflectance) run by the project's CMM and engine
    from appear_cli.iccmax.cmm import Chain, Link

    chain = Chain([Link(str(out / "spectral-poly3.xml"))], src_space="XYZ ")
    R_prof = np.asarray(chain.run(xyz_d50 / 100.0), dtype=float)
    prof_err = float(np.abs(R_prof - R_est).max())
    wl = grid.wavelengths
    pick = [0, 24, 49, 74]
    curves = []
    for k in pick:
        curves.append((f"{train.names[k]} measured", train.reflectance[k]))
        curves.append((f"{train.names[k]} estimated", R_est[k]))
    plot_profiles(out / "spectral-estimates.png", wl, curves,
                  f"{SPECTRAL_METHOD} estimates from D50 XYZ (CIE 2017 samples)", "wavelength (nm)",
                  "reflectance", pairs=True)
    sec = Section("1. Spectral estimation (Article II)")
    sec.add_text(f"Estimator {SPECTRAL_METHOD} fitted on {len(train.names)} reflectances, the {train.source}; "
                 f"source illuminant D50, 2 degree observer, grid {grid}; emitted as an iccMAX profile "
                 f"(spectral-poly3.xml, encoding {prof_report.get('encoding', '?')}). Training-set "
                 f"RMSE mean {rmse.mean():.4f}, max {rmse.max():.4f}. The profile run by the project's CMM "
                 f"and engine (XYZ -> reflectance, {chain.n_out} bands) on the same 99 XYZ: largest difference "
                 f"from the estimator {prof_err:.2e} in reflectance.")
    sec.add_table(["illuminant", "mean dE00", "95th pct dE00", "max dE00"], rows,
                  "Delta E00 between the measured and estimated reflectances under each illuminant "
                  "(D50 is the source: 0 by construction).")
    sec.add_figure("spectral-estimates.png", "Four of the 99 samples: measured (solid) and estimated "
                   "(dashed, same colour).")
    report.append(sec)
    lines.append(f"spectral: {SPECTRAL_METHOD} on {len(train.names)} samples, mean dE00 under D65 "
                 f"{rows[1][1]:.3f}, A {rows[2][1]:.3f} -> spectral-poly3.xml")
    return {"rows": rows, "rmse_mean": float(rmse.mean()), "profile_vs_estimator_max": prof_err}


def _step_brdf(out, starts, quiet, lines, report, model=MODEL):
    """Article V: synthetic gonio data of the 8 primaries, Ward fits; Article VIII slope data."""
    from appear_cli.brdf.fit import fit_table
    from appear_cli.brdf.synthetic import generate, to_csv
    from appear_cli.fileio import write_json, write_text
    from appear_cli.io.gonio import read_gonio
    from appear_cli.progress import Progress
    from appear_cli.demo.report import Section

    ss = generate(model, include_primaries=True, illuminant="D50", observer="2")
    write_text(out / "gonio-primaries.csv", to_csv(ss, xyz_only=False))
    table = read_gonio(out / "gonio-primaries.csv", illuminant="D50", observer="2")
    with Progress("fitting BRDFs (primaries)", total=len(ss.names), quiet=quiet) as prog:
        fit, fits = fit_table(table, model=model, starts=starts, progress=prog)
    write_json(out / "primaries.json", fit)
    _brdf_figure(out / "brdf-primaries.png", table, fit, fits)
    slopes = simulated_slopes(fit["samples"]["W"]["xyz_045"], fit["samples"]["K"]["xyz_045"])
    write_json(out / "slopes.json", slopes)
    truth = {n: ss.params[k] for k, n in enumerate(ss.names)}
    rows = []
    for name, s in fit["samples"].items():
        err = np.abs(np.asarray(s["values"]) - truth[name]).max()
        rows.append([name] + [float(v) for v in s["values"]] + [s["de00"]["all"]["mean"], float(err)])
    sec = Section("2. BRDFs of the primaries (Article V) and slope data (Article VIII)")
    n_geo = len(ss.theta_i) // len(ss.names)
    sec.add_text(f"Synthetic gonio data of the 8 Neugebauer primaries of a glossy print "
                 f"({n_geo} geometries each, noiseless, D50 / 2 degree), fitted with the {model} model "
                 f"({starts} start{'s' if starts != 1 else ''}, mean Delta E00 objective). Slope measurements "
                 f"(45:0 white and black on slopes {', '.join(f'{s:g}' for s in SLOPES_DEG)} degrees) "
                 f"are simulated for the demo, not measured: on a 60 degree slope the white loses "
                 f"{100 * WHITE_LOSS:g} % of its XYZ and the black gains {100 * BLACK_GAIN:g} % of the "
                 f"white-black range (proportionally less on gentler slopes).")
    sec.add_table(["primary"] + list(fit["parameters"]) + ["mean dE00 of fit", "max |param - truth|"], rows,
                  f"The fitted {model} parameters (Rd_X, Rd_Y, Rd_Z: the diffuse colour on the Y = 1 scale; "
                  f"the others: docs/brdf.md), the fit's mean Delta E00 over the {n_geo} geometries, and "
                  "the largest difference from the parameters the synthetic data were generated with.")
    sec.add_figure("brdf-primaries.png", f"Y against the reflection angle for each primary, one colour per "
                   f"incidence angle: the gonio data (markers) and the fitted {model} model (lines). The "
                   "peaks are the gloss at the mirror direction; the axis is linear up to the diffuse "
                   "white (100) and logarithmic above it.")
    report.append(sec)
    lines.append(f"brdf: {model} fitted on {len(ss.names)} primaries, worst mean dE00 "
                 f"{max(r[-2] for r in rows):.4f} -> primaries.json, slopes.json")
    return fit, slopes


def _brdf_figure(path, table, fit, fits):
    """Measured against fitted Y per primary (the fit-brdf luminance plot, one panel each)."""
    from appear_cli.brdf.models import get_model
    from appear_cli.brdf.plots import model_curves, plot_luminance_grid

    mdl = get_model(fit["model"])
    panels = []
    for name, r in fits.items():
        rows = table.rows_of(name)
        rows = rows[table.inplane[rows]]
        ti, tr = table.theta_i[rows], table.theta_r[rows]
        panels.append((name, ti, tr, table.xyz[rows, 1],
                       model_curves(mdl, r.values, ti, fit["white"], False, tr)))
    plot_luminance_grid(path, f"primaries: gonio data and {mdl.name} fits", panels,
                        labels=("measured", "fitted"))


def run_demo(out_dir="appear-demo", size: str = "normal", quiet: bool = True, model: str = MODEL) -> dict:
    """Run the whole demo into ``out_dir``; returns ``{"index": path, "lines": [...], ...}``.

    ``model``: the BRDF model fitted to the primaries and encoded in the MVIS profile
    (``ward`` by default; the seed's Article VIII used a 7-parameter Cook-Torrance, ``ct7``).

    Parameters
    ----------
    out_dir : str or os.PathLike, optional
        The output folder (made when missing).
    size : str, optional
        A key of :data:`SIZES` (``"small"`` or ``"normal"``).
    quiet : bool, optional
        No progress on stderr.
    model : str, optional
        A registered BRDF model's name.

    Returns
    -------
    dict
        ``index`` (the report's path), ``lines`` (the summary printed) and ``summary`` (the steps' figures).

    Raises
    ------
    AppearError
        An unknown size or model (before anything is written), or an output that exists and
        is not a folder.
    """
    from pathlib import Path

    from appear_cli.errors import AppearError
    from appear_cli.fileio import write_json
    from appear_cli.io.tiff import write_tiff
    from appear_cli.demo.report import Section, plot_map, write_report
    from appear_cli import softproof as sp
    from appear_cli.softproof.normals import height_to_normals, slope_angle

    if size not in SIZES:
        raise AppearError(f"unknown demo size {size!r}; use {' or '.join(SIZES)}")
    cfg = SIZES[size]
    from appear_cli.brdf.models import get_model

    model = get_model(model).name  # before anything is written: a bad name leaves no partial demo
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise AppearError("demo output exists and is not a folder", where=str(out))
    out.mkdir(parents=True, exist_ok=True)
    lines, sections = [], []
    spectral = _step_spectral(out, quiet, lines, sections)
    fit, slopes = _step_brdf(out, cfg["starts"], quiet, lines, sections, model)

    # 3. relief and colour map
    relief = wedge_relief(cfg["scale"], PITCH_MM)
    prim_xyz = {n: np.asarray(s["xyz_045"]) / 100.0 for n, s in fit["samples"].items()}
    colour = demo_colour_map(relief, prim_xyz)
    write_tiff(out / "height.tif", relief.height_mm.astype(np.float32),
               metadata={"format": "appear-height", "unit": "mm", "pitch_mm": PITCH_MM})
    write_tiff(out / "colour-xyz.tif", colour.astype(np.float32),
               metadata={"format": "appear-xyz", "xyz_scale": 1.0, "white": fit["white"],
                         "illuminant": fit["illuminant"]})
    normals = height_to_normals(relief.height_mm, 1.0 / PITCH_MM)
    slope = slope_angle(normals)
    plot_map(out / "height.png", relief.height_mm, "generated relief (Appendix C wedges + texture)",
             "height (mm)", "viridis", PITCH_MM)
    plot_map(out / "slope.png", slope, "slope angle from the height map", "slope (degrees)", "magma",
             PITCH_MM)
    rgb, _ = sp.preview_rgb8(colour, np.asarray(fit["white"]))
    sp.write_png(out / "colour.png", rgb)
    sec = Section("3. Relief and colour map")
    face_rows = [[f"{FACE_ANGLES[lab]:g} degree face", float(slope[relief.labels == lab].mean()),
                  float(slope[relief.labels == lab].min()), float(slope[relief.labels == lab].max()),
                  int((relief.labels == lab).sum())] for lab in FACE_ANGLES]
    peak_a = float(relief.height_mm[:, relief.faces[FACE15][0]:relief.faces[FACE30][1] + 1].max())
    peak_b = float(relief.height_mm[:, relief.faces[FACE45][0]:relief.faces[FACE60][1] + 1].max())
    ridge_a, ridge_b = relief.ridges_mm
    sec.add_text(f"{relief.labels.shape[1]} x {relief.labels.shape[0]} pixels at {PITCH_MM} mm pitch. "
                 f"Wedge pair A rises at 15 degrees to a ridge {ridge_a:g} mm high and falls at 30 degrees; "
                 f"pair B rises at 45 degrees to a ridge {ridge_b:g} mm high and falls at 60 degrees "
                 f"(Appendix C, scaled down; the highest pixel centres hold {peak_a:.2f} and {peak_b:.2f} mm, "
                 "the ridge lines fall between pixel centres); a patch of smooth bumps on the right. "
                 "Normals: n = normalise(-s dh/dx, -s dh/dy, 1), s = height unit / pitch.")
    sec.add_table(["region", "mean slope", "min", "max", "pixels"], face_rows,
                  "Slope angles measured from the normals (edge pixels next to a kink excluded).")
    sec.add_figures([("height.png", "height map"), ("slope.png", "slope angle")])
    sec.add_figure("colour.png", "colour map (flat 45:0 colours, sRGB), one pixel per pixel", kind="map")
    sections.append(sec)

    # 4.-5. the soft proof itself: appearance TIFF and light sweep through the profiles
    from appear_cli.softproof.viewer import softproof_with_viewer

    summary = softproof_with_viewer(out / "viewer.html",  # also the interactive page (issue #14)
                           out / "colour-xyz.tif", out / "primaries.json", out / "proof.png",
                           height=out / "height.tif", pitch=f"{PITCH_MM}mm", height_unit="1mm",
                           slopes=out / "slopes.json", light=f"45,{LIGHT_AZIMUTH:g}",
                           view=f"{VIEW[0]:g},{VIEW[1]:g}", sweep=cfg["sweep"],
                           appearance_out=out / "appearance.tif", xyz_out=out / "proof-xyz.tif",
                           engine="profiles", profile_dir=out, aib_method="exact", quiet=quiet)
    write_json(out / "softproof-summary.json", relative_paths(summary, out))
    lines.append(f"softproof: appearance.tif ({summary['appearance']['width']} x "
                 f"{summary['appearance']['height']}), {len(summary['renders'])} renders -> "
                 f"{Path(summary['contact_sheet']).name}")
    sections.append(_proof_section(out, relief, summary, fit, slopes, sp))
    # the page opens on a pixel of the 15 degree face (mid-height), whose Y-against-zenith curve
    # has its gloss peak in view (the map's centre is on the 60 degree face, in shadow at 45)
    stride = int(summary["viewer"]["stride"])
    probe = (sum(relief.faces[FACE15]) // 2 // stride, relief.labels.shape[0] // 2 // stride)
    sections[-1].add_link(f"viewer.html#probe={probe[0]},{probe[1]}",
                          "Interactive soft proof (viewer.html)",
                          "relight the proof in the browser: drag the light, move the view, IB/AIB, "
                          "XYZ/Lab and Y against light zenith under the cursor (one self-contained "
                          "file, WebGL2). It opens on a pixel of the 15 degree face, whose gloss "
                          "peaks at a light zenith of 30 degrees, its mirror direction for the "
                          "overhead view.")
    from appear_cli.target.demo import target_step  # 5. the Appendix C target (issue #16)

    target = target_step(out, fit, size, cfg["sweep"], quiet, lines, sections)
    write_json(out / "demo-summary.json", {"spectral": spectral, "size": size, "target": target,
                                           "softproof": relative_paths(summary, out)})
    index = out / "index.html"
    write_report(index, "appear demo: 2.5D appearance reproduction",
                 "Everything on this page was computed by the command appear demo from data shipped with the "
                 "package (colour-science's CIE 2017 samples, synthetic gonio data of known parameters, "
                 "a generated relief). Seed: sections 3.1.3, 3.1.4 (Fig. 3.1), 5.2, 5.3, Appendix C.",
                 sections)
    return {"index": str(index), "lines": lines, "summary": summary}


def _proof_section(out, relief, summary, fit, slopes, sp):
    """Section 4: the soft proof: contact sheet, per-face numbers, engine check, IB vs AIB."""
    from pathlib import Path

    from appear_cli import colorimetry as cm
    from appear_cli.io.appearance import open_appearance
    from appear_cli.io.tiff import open_tiff
    from appear_cli.demo.report import Section, plot_profiles

    white = np.asarray(fit["white"])
    sec = Section("4. Soft proof: appearance image and light sweep (Fig. 3.1)")
    app = summary["appearance"]
    sec.add_text(f"AIB: each pixel's flat XYZ is slope-adjusted for its slope angle, then its {fit['model']} "
                 f"parameters are interpolated from the primaries (Article V); {app['aib_evaluations']} "
                 f"distinct (colour, slope) values were evaluated. appearance.tif holds "
                 f"{', '.join(app['parameters'])}, N_x, N_y, N_z as float32. Rendering: the emitted "
                 f"MID and MVIS profiles ({', '.join(Path(p).name for p in (summary['profiles'] or {}).values())}) "
                 f"run by the project's engine, light azimuth {LIGHT_AZIMUTH:g} (from the left), view "
                 f"{VIEW[0]:g},{VIEW[1]:g}.")
    sheet = Path(summary["contact_sheet"]).name
    sec.add_figure(sheet, "Contact sheet: one rendering per light zenith (sRGB, D65-adapted). "
                   "'clipped' is the share of pixels whose colour lies outside the sRGB display range and "
                   "is shown clipped: mostly the gloss highlights, brighter than the diffuse white, where "
                   "the light's mirror direction meets the view.")
    with open_appearance(out / "appearance.tif") as r:
        params, normals = r.read()
    rows, curves = [], []
    band_row = int(relief.labels.shape[0] * 1.5 / 8)    # the middle of the C band
    x_mm = (np.arange(relief.labels.shape[1]) + 0.5) * relief.pitch_mm
    for rnd in summary["renders"]:
        with open_tiff(rnd["xyz_path"]) as t:
            xyz = t.read().astype(np.float64)
        ref = sp.render_model(sp.get_model_of(fit), params, normals, rnd["light"], rnd["view"], white)
        err = float(np.abs(xyz - ref).max())
        row = [f"{rnd['light'][0]:g}", 100 * rnd["clipped_fraction"], err]
        for lab in FACE_ANGLES:
            m = relief.labels == lab
            row.append(float(xyz[..., 1][m].mean()))
        rows.append(row)
        curves.append((f"light {rnd['light'][0]:g} deg", xyz[band_row, :, 1]))
    sec.add_table(["light zenith", "clipped %", "max |profiles - model|"]
                  + [f"mean Y, {a:g} deg face" for a in FACE_ANGLES.values()], rows,
                  "Per light angle: the share of pixels outside the sRGB range (clipped in the previews: "
                  "highlights brighter than the diffuse white, or colours beyond the sRGB gamut), the "
                  "largest per-pixel difference between the rendering through the profiles and the "
                  "direct model evaluation (Y = 1 scale), and the mean rendered Y per face.")
    shade = [((c0 + 0.5) * relief.pitch_mm, (c1 + 0.5) * relief.pitch_mm, f"{FACE_ANGLES[lab]:g}°")
             for lab, (c0, c1) in relief.faces.items()]
    plot_profiles(out / "profile-Y.png", x_mm, curves,
                  "rendered Y along one row (cyan band) for each light zenith", "x (mm)",
                  "Y (1 = diffuser at normal incidence)", shade)
    sec.add_figure("profile-Y.png", "Y across the wedges: the faces turned towards the light (15 and "
                   "45 degrees) are brightest when the light reaches their mirror or normal direction; "
                   "the faces turned away (30 and 60 degrees) darken and go black once the light is "
                   "90 degrees or more from their normal.")
    # IB (no slope adjustment) against AIB, one light angle
    aib = sp.AIB.from_dicts(fit, slopes)
    ib = sp.AIB.from_dicts(fit, None)
    from appear_cli.softproof.normals import height_to_normals, slope_angle

    flat = _read_xyz(out / "colour-xyz.tif")
    slope = slope_angle(height_to_normals(relief.height_mm, 1.0 / relief.pitch_mm)).reshape(-1)
    p_aib = aib(flat.reshape(-1, 3), slope)
    p_ib = ib(flat.reshape(-1, 3), slope)
    # colours as a 45:0 instrument would measure each patch on its own slope (N = +z in the
    # patch's frame): what the slope adjustment is for
    up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (len(p_aib), 3))
    y_aib = sp.render_model(aib.model, p_aib, up, (45.0, 180.0), (0.0, 0.0), white)
    y_ib = sp.render_model(aib.model, p_ib, up, (45.0, 180.0), (0.0, 0.0), white)
    de = cm.delta_e_xyz(y_aib * 100, y_ib * 100, white * 100, "de00").reshape(relief.labels.shape)
    ib_rows = [[f"{a:g} degree face", float(de[relief.labels == lab].mean()),
                float(de[relief.labels == lab].max())] for lab, a in FACE_ANGLES.items()]
    ib_rows.append(["flat", float(de[relief.labels == FLAT].mean()), float(de[relief.labels == FLAT].max())])
    sec.add_table(["region", "mean dE00 IB vs AIB", "max"], ib_rows,
                  "What the slope adjustment changes: the 45:0 colour of each pixel in its own frame "
                  "with AIB parameters against IB (no slope adjustment) parameters. Flat regions are "
                  "unchanged; the difference grows with the slope, as the simulated slope data say.")
    _appearance_figure(out / "appearance-channels.png", params, normals, aib.model, white)
    sec.add_figure("appearance-channels.png", "The appearance TIFF's channels: diffuse colour Rd "
                   "(sRGB), the specular parameters, and the normals as an OpenGL normal map.")
    return sec


def _appearance_figure(path, params, normals, model, white):
    """One panel per appearance channel group: Rd as sRGB, each specular parameter, normals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from appear_cli import colorimetry as cm
    from appear_cli.fileio import atomic_output
    from appear_cli.softproof.normals import encode_normal_map

    names = list(model.parameters)
    spec = [k for k in range(len(names)) if k not in model.diffuse]
    n = 2 + len(spec)
    h, w = params.shape[:2]
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2 * h / w + 0.9), squeeze=False)
    rd, _ = cm.xyz_to_srgb(params[..., list(model.diffuse)].astype(float), white)
    panels = [("Rd (sRGB)", rd, None)] + [(names[k], params[..., k], "viridis") for k in spec] + \
        [("normal map (OpenGL)", encode_normal_map(normals, np.uint8), None)]
    for ax, (title, img, cmap) in zip(axes[0], panels):
        im = ax.imshow(img, cmap=cmap, interpolation="nearest")
        ax.set_title(title, fontsize=9)
        ax.set_axis_off()
        if cmap:
            fig.colorbar(im, ax=ax, shrink=0.6)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)





def _read_xyz(path):
    from appear_cli.io.tiff import open_tiff

    with open_tiff(path) as t:
        return t.read().astype(np.float64)
