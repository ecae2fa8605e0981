"""The 2.5D printed target of the seed's Appendix C (``appear make-target``).

:mod:`.fogra` holds the FOGRA Media Wedge CMYK V3.0 (Annexure 2, Table 1), :mod:`.layout`
the geometry (wedges, flat and gloss charts, in mm), :mod:`.write` the files, and
:mod:`.printmodel` the documented CMYK -> XYZ model used for the preview and the demo.
"""

from __future__ import annotations

from appear_cli.target.fogra import MEDIA_WEDGE_V3
from appear_cli.target.layout import LAYOUTS, SLOPES, Layout, Patch, build_layout, pixel_size, render_rows
from appear_cli.target.write import make_target

__all__ = ["LAYOUTS", "MEDIA_WEDGE_V3", "SLOPES", "Layout", "Patch", "build_layout", "make_target", "pixel_size",
           "render_rows"]
