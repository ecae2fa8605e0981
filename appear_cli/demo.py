"""``appear demo``: the 2.5D framework end to end on data shipped with the package.

Steps (seed 3.1.4, Fig. 3.1 and 5.2; Appendix C for the relief):

1. Spectral estimation (Article II): fit an estimator on colour-science's 99 CIE 2017 colour
   fidelity samples with the spectral library and emit its iccMAX profile.
2. BRDFs of the primaries (Article V): the synthetic Neugebauer primaries of the BRDF library,
   fitted with the BRDF library; slope measurements (Article VIII) simulated from them.
3. A generated relief (:func:`wedge_relief`): two wedge pairs as in Appendix C (15 and 30
   degree faces sharing a ridge, 45 and 60 degree faces sharing a ridge), and a textured
   patch; a colour map of the primaries in bands across the wedges.
4. The appearance TIFF (AIB: slope-adjusted XYZ, interpolated BRDF parameters, normals).
5. A light sweep rendered through the emitted MID and MVIS profiles with our engine, a
   contact sheet, plots and an ``index.html``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Region labels of :func:`wedge_relief`.
FLAT, FACE15, FACE30, FACE45, FACE60, TEXTURE, EDGE = 0, 1, 2, 3, 4, 5, 9
FACE_ANGLES = {FACE15: 15.0, FACE30: 30.0, FACE45: 45.0, FACE60: 60.0}


@dataclass(frozen=True)
class Relief:
    """A generated height map (mm) with the label of every pixel and its pixel pitch (mm)."""

    height_mm: np.ndarray   # (H, W) float64
    labels: np.ndarray      # (H, W) uint8, see the module constants
    pitch_mm: float
    faces: dict             # label -> (first column, last column) of that face
    texture_box: tuple      # (row0, row1, col0, col1) of the textured patch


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
    2 mm ridge), then a patch of smooth bumps. Pixels whose finite differences straddle a
    kink (foot or ridge) are labelled ``EDGE``; every other pixel of a face has exactly the
    face's slope.
    """
    m = lambda v: int(round(v * scale))  # noqa: E731
    rows = m(160)
    margin = m(12)
    x_mm = (np.arange(m(352)) + 0.5) * pitch_mm
    height = np.zeros(x_mm.shape)
    faces = {}
    labels_x = np.full(x_mm.shape, FLAT, np.uint8)
    x0 = margin * pitch_mm
    for rise, fall, peak, lr, lf in ((15.0, 30.0, 1.0 * scale, FACE15, FACE30),
                                     (45.0, 60.0, 2.0 * scale, FACE45, FACE60)):
        h, x_peak, x_end = _prism(x_mm, x0, rise, fall, peak)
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
        bumps += 0.03 * scale * np.sin(xx / (2.0 * scale)) * np.sin(yy / (3.0 * scale))
        # a smooth window takes the patch down to the substrate at its border (no cliff)
        wy = np.sin(np.pi * (yy - r0 + 0.5) / (r1 - r0)) ** 2
        wx = np.sin(np.pi * (xx - c0 + 0.5) / (c1 - c0)) ** 2
        bumps *= wx * wy
        H[r0:r1, c0:c1] = bumps
        labels[r0:r1, c0:c1] = TEXTURE
    return Relief(H, labels, pitch_mm, faces, (r0, r1, c0, c1))


#: Colour bands of the demo colour map, top to bottom: Neugebauer primaries by name.
BANDS = ("W", "C", "M", "Y", "R", "G", "B", "K")


def demo_colour_map(relief: Relief, primaries_xyz: dict) -> np.ndarray:
    """XYZ colour map (Y = 1 scale) for ``relief``: bands of the primaries across the wedges.

    ``primaries_xyz`` maps a primary name to its flat 0:45 XYZ (Y = 1). Each of the eight
    bands spans ``1/8`` of the rows; the textured patch is a smooth mix of C, M, Y and the
    substrate (a bilinear blend, like a vignette).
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
