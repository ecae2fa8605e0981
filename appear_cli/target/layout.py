"""Geometry of the 2.5D printed target of the seed's Appendix C (C.1, "2.5D Printer Target Samples").

All lengths in mm, in the image plane: x to the right, y down, from the image's top-left
corner; heights in mm above the substrate. Appendix C, and the decisions of docs/target.md:

* every slope carries the 72 patches of the FOGRA Media Wedge CMYK V3.0 (:mod:`.fogra`) on 6
  wedges of 12 patches; a wedge is 324 mm long (12 patches of 27 mm along x), its sloped face
  spans the wedge's depth (along y) and rises to a height of 10 mm;
* two slopes share the height axis: the 15 and 30 degree faces form one prism (15 rising,
  30 falling), as do the 45 and 60 degree faces, carrying the same patches (Appendix C's "two
  wedges will share the height axis ... the same surface colour"). The 60 degree wedge is
  10 mm high and 10 / tan 60 = 5.77 mm deep (the appendix's "height 0.577 cm, depth 1 cm" is a
  30 degree slope; issue #16); a slope without its partner is a single wedge with a vertical back;
* the flat (0 degree) chart: 6 rows of 12 patches of 27 x 27 mm;
* the gloss chart: 6 rows of 12 flat patches of 25 mm (x) by 15 mm (y), printed once per gloss level.

Depths are ``height / tan(slope)`` exactly (the appendix rounds them: 37.3, 17.3, 10 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.target.fogra import MEDIA_WEDGE_V3, N_PATCHES

WEDGE_LENGTH_MM = 324.0
PATCHES_PER_WEDGE = 12
PATCH_LENGTH_MM = WEDGE_LENGTH_MM / PATCHES_PER_WEDGE  # 27 mm
WEDGES_PER_SLOPE = N_PATCHES // PATCHES_PER_WEDGE      # 6
WEDGE_HEIGHT_MM = 10.0
FLAT_PATCH_MM = (27.0, 27.0)     # (x, y) of a patch of the flat chart
GLOSS_PATCH_MM = (25.0, 15.0)    # (x, y) of a patch of the gloss chart (Appendix C: 1.5 x 2.5 cm)
MARGIN_MM = 10.0                 # bare substrate around the target
GAP_MM = 5.0                     # bare substrate between wedges and charts
#: The slopes of Appendix C and the pairs that share a ridge (rising face first).
SLOPES = (0.0, 15.0, 30.0, 45.0, 60.0)
PAIRS = ((15.0, 30.0), (45.0, 60.0))
LAYOUTS = ("wedges", "gloss", "both")


@dataclass(frozen=True)
class Patch:
    """One printed patch: its Table 1 number, CMYK (percent), slope and projected rectangle (mm).

    Parameters
    ----------
    sample_id : int
        1-based position in the target's sample order.
    patch : int
        Patch number of Table 1 (1-72).
    cmyk : tuple of float
        ``(C, M, Y, K)`` in percent.
    slope_deg : float
        Slope of the face it is printed on, degrees (0: flat).
    element : str
        ``"flat"``, ``"gloss"`` or ``"wedge <slope>"``.
    x0, x1 : float
        Its extent along x, mm.
    y0, y1 : float
        Its projected extent along y, mm.
    """

    sample_id: int
    patch: int
    cmyk: tuple
    slope_deg: float
    element: str
    x0: float
    x1: float
    y0: float
    y1: float

    @property
    def centre(self) -> tuple:
        """``(x, y)`` of the projected rectangle's centre, mm."""
        return (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))


@dataclass(frozen=True)
class Prism:
    """A wedge (or wedge pair) along x from ``x0`` to ``x1``.

    The height rises from ``y0`` to the ridge (``WEDGE_HEIGHT_MM``) at ``y_ridge``, then falls
    to ``y1``; ``y_ridge == y1`` is a vertical back, ``y_ridge == y0`` a vertical front.

    Parameters
    ----------
    x0, x1 : float
        Extent along x, mm.
    y0 : float
        Foot of the rising face, mm.
    y_ridge : float
        The ridge, mm.
    y1 : float
        Foot of the falling face, mm.
    """

    x0: float
    x1: float
    y0: float
    y_ridge: float
    y1: float

    def heights(self, y) -> np.ndarray:
        """Heights at ``y`` inside the prism's x-range.

        Parameters
        ----------
        y : array_like
            Positions along y, mm (any shape).

        Returns
        -------
        ndarray
            Heights in mm above the substrate, shape of ``y`` (0 outside ``[y0, y1)``).
        """
        y = np.asarray(y, float)
        h = np.zeros(y.shape)
        rise = (y >= self.y0) & (y < self.y_ridge)
        fall = (y >= self.y_ridge) & (y < self.y1)
        if self.y_ridge > self.y0:
            h[rise] = WEDGE_HEIGHT_MM * (y[rise] - self.y0) / (self.y_ridge - self.y0)
        if self.y1 > self.y_ridge:
            h[fall] = WEDGE_HEIGHT_MM * (self.y1 - y[fall]) / (self.y1 - self.y_ridge)
        return h


@dataclass
class Layout:
    """The whole target: its size (mm), every printed patch, and the prisms of its relief.

    Parameters
    ----------
    width_mm : float
        Width of the image, mm.
    height_mm : float
        Height of the image, mm.
    patches : list of Patch, optional
        The printed patches, in sample order.
    prisms : list of Prism, optional
        The wedges of the relief.
    layout : str, optional
        ``"wedges"``, ``"gloss"`` or ``"both"``.
    slopes : tuple of float, optional
        The slopes built, degrees.
    """

    width_mm: float
    height_mm: float
    patches: list = field(default_factory=list)
    prisms: list = field(default_factory=list)
    layout: str = "wedges"
    slopes: tuple = SLOPES


def depth_mm(slope_deg: float) -> float:
    """Horizontal depth of a face of ``slope_deg`` rising to the wedge height (0 for 90).

    Parameters
    ----------
    slope_deg : float
        The face's slope, degrees.

    Returns
    -------
    float
        ``WEDGE_HEIGHT_MM / tan(slope)``, mm.
    """
    return 0.0 if slope_deg >= 90 else WEDGE_HEIGHT_MM / math.tan(math.radians(slope_deg))


def parse_slopes(text) -> tuple:
    """``"0,15,30,45,60"`` (or a sequence) -> sorted unique slopes among Appendix C's five.

    Parameters
    ----------
    text : str or sequence of float
        Comma list or sequence of slopes in degrees.

    Returns
    -------
    tuple of float
        The slopes, sorted.

    Raises
    ------
    AppearError
        Not a number, not one of :data:`SLOPES`, or none.
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    out = set()
    for item in items:
        s = str(item).strip()
        if not s:
            continue
        try:
            v = float(s)
        except ValueError:
            raise AppearError(f"--slopes: {s!r} is not a number (Appendix C slopes: "
                              f"{', '.join(f'{a:g}' for a in SLOPES)})") from None
        if v not in SLOPES:
            raise AppearError(f"--slopes: {s} degrees is not one of Appendix C's slopes "
                              f"({', '.join(f'{a:g}' for a in SLOPES)})")
        out.add(v)
    if not out:
        raise AppearError("--slopes: no slope given")
    return tuple(sorted(out))


def build_layout(layout: str = "both", slopes=SLOPES, wedges: int = WEDGES_PER_SLOPE) -> Layout:
    """The target's patches and relief for ``layout`` (wedges, gloss or both) and ``slopes``.

    Top to bottom: the flat chart (slope 0), the 15/30 prisms, the 45/60 prisms (or single
    wedges), then the gloss chart. Sample ids run in that order, patch by patch along x.

    Parameters
    ----------
    layout : str, optional
        ``"wedges"``, ``"gloss"`` or ``"both"``.
    slopes : str or sequence of float, optional
        The slopes (:func:`parse_slopes`).
    wedges : int, optional
        1-6: keep the first ``12 wedges`` patches of the chart only (the demo's smaller target:
        the same geometry, fewer rows); the printed target has all 6.

    Returns
    -------
    Layout
        The target.

    Raises
    ------
    AppearError
        An unknown layout, a bad slope or a wedge count outside 1-6.
    """
    if layout not in LAYOUTS:
        raise AppearError(f"unknown layout {layout!r}; use {', '.join(LAYOUTS)}")
    if not 1 <= int(wedges) <= WEDGES_PER_SLOPE:
        raise AppearError(f"wedges per slope must be 1-{WEDGES_PER_SLOPE}, got {wedges}")
    wedges = int(wedges)
    slopes = parse_slopes(slopes)
    out = Layout(0.0, 0.0, layout=layout, slopes=slopes)
    y = MARGIN_MM
    width = WEDGE_LENGTH_MM
    blocks = []
    if layout in ("wedges", "both"):
        if 0.0 in slopes:
            blocks.append(("flat", None))
        for rise, fall in PAIRS:
            have = [a for a in (rise, fall) if a in slopes]
            if have:
                blocks.append(("wedge", tuple(have)))
    if layout in ("gloss", "both"):
        blocks.append(("gloss", None))
        width = max(width, PATCHES_PER_WEDGE * GLOSS_PATCH_MM[0])
    x0 = MARGIN_MM
    sid = 0

    def add(patch_index, slope, element, px0, px1, py0, py1):
        nonlocal sid
        sid += 1
        out.patches.append(Patch(sid, patch_index + 1, tuple(MEDIA_WEDGE_V3[patch_index]), float(slope), element,
                                 px0, px1, py0, py1))

    for k, (kind, faces) in enumerate(blocks):
        if k:
            y += GAP_MM
        if kind in ("flat", "gloss"):
            pw, ph = FLAT_PATCH_MM if kind == "flat" else GLOSS_PATCH_MM
            for row in range(wedges):
                for col in range(PATCHES_PER_WEDGE):
                    i = row * PATCHES_PER_WEDGE + col
                    add(i, 0.0, kind, x0 + col * pw, x0 + (col + 1) * pw, y + row * ph, y + (row + 1) * ph)
            y += wedges * ph
            continue
        # wedges: faces[0] rises from the front, faces[-1] falls to the back (a single face
        # rises, with a vertical back)
        rise = faces[0]
        fall = faces[1] if len(faces) == 2 else 90.0
        d_rise, d_fall = depth_mm(rise), depth_mm(fall)
        for w in range(wedges):
            if w:
                y += GAP_MM
            prism = Prism(x0, x0 + WEDGE_LENGTH_MM, y, y + d_rise, y + d_rise + d_fall)
            out.prisms.append(prism)
            for col in range(PATCHES_PER_WEDGE):
                i = w * PATCHES_PER_WEDGE + col
                px0, px1 = x0 + col * PATCH_LENGTH_MM, x0 + (col + 1) * PATCH_LENGTH_MM
                add(i, rise, f"wedge {rise:g}", px0, px1, prism.y0, prism.y_ridge)
                if len(faces) == 2:
                    add(i, fall, f"wedge {fall:g}", px0, px1, prism.y_ridge, prism.y1)
            y = prism.y1
    out.width_mm = x0 + width + MARGIN_MM
    out.height_mm = y + MARGIN_MM
    # the sample order: element by element as built, along x within a wedge's face
    out.patches.sort(key=lambda p: (p.y0, p.slope_deg, p.x0))
    out.patches = [Patch(i + 1, p.patch, p.cmyk, p.slope_deg, p.element, p.x0, p.x1, p.y0, p.y1)
                   for i, p in enumerate(out.patches)]
    return out


def pixel_size(layout: Layout, dpi: float) -> tuple:
    """``(width, height)`` in pixels at ``dpi``: every pixel whose centre lies on the target.

    Parameters
    ----------
    layout : Layout
        The target.
    dpi : float
        Pixels per inch.

    Returns
    -------
    tuple of int
        ``(W, H)``.
    """
    pitch = 25.4 / dpi
    return int(math.ceil(layout.width_mm / pitch - 0.5)), int(math.ceil(layout.height_mm / pitch - 0.5))


def _span(a_mm: float, b_mm: float, pitch: float) -> tuple:
    """Pixel indices ``[i0, i1)`` whose centres ``(i + 0.5) pitch`` lie in ``[a, b)``."""
    return int(math.ceil(a_mm / pitch - 0.5)), int(math.ceil(b_mm / pitch - 0.5))


def render_rows(layout: Layout, dpi: float, r0: int, r1: int) -> tuple:
    """Rows ``r0:r1`` of the target at ``dpi``: its CMYK and heights.

    A pixel takes the patch whose projected rectangle holds its centre; pixels on no patch are
    bare substrate (0).

    Parameters
    ----------
    layout, dpi
        As :func:`pixel_size`.
    r0 : int
        First row.
    r1 : int
        Row after the last.

    Returns
    -------
    cmyk : ndarray of uint8, shape (r1 - r0, W, 4)
        CMYK percent scaled to 0-255 and rounded (100 % -> 255).
    height : ndarray of float32, shape (r1 - r0, W)
        The prisms' heights at the pixel centres, mm.
    """
    pitch = 25.4 / dpi
    W, _ = pixel_size(layout, dpi)
    h = r1 - r0
    cmyk = np.zeros((h, W, 4), np.uint8)
    height = np.zeros((h, W), np.float32)
    for p in layout.patches:
        i0, i1 = _span(p.y0, p.y1, pitch)
        i0, i1 = max(i0, r0), min(i1, r1)
        if i0 >= i1:
            continue
        j0, j1 = _span(p.x0, p.x1, pitch)
        cmyk[i0 - r0:i1 - r0, j0:j1] = cmyk_to_8bit(p.cmyk)
    yc = (np.arange(r0, r1) + 0.5) * pitch
    for pr in layout.prisms:
        rows = (yc >= pr.y0) & (yc < pr.y1)
        if not rows.any():
            continue
        j0, j1 = _span(pr.x0, pr.x1, pitch)
        height[rows, j0:j1] = pr.heights(yc[rows])[:, None].astype(np.float32)
    return cmyk, height


def cmyk_to_8bit(cmyk_percent) -> np.ndarray:
    """CMYK percent -> 8-bit values (``round(255 p / 100)``), the TIFF's CMYK encoding.

    Parameters
    ----------
    cmyk_percent : array_like, shape (..., 4)
        Coverages in percent.

    Returns
    -------
    ndarray of uint8, shape (..., 4)
        The 8-bit values.
    """
    return np.round(np.asarray(cmyk_percent, float) * 2.55).astype(np.uint8)
