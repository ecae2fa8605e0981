"""The 2.5D soft proof (seed 3.1.4, Article VIII, Fig. 3.1; 5.3, Fig. 5.1 and 5.2).

colour map + relief -> normals and slope angles -> AIB (slope-adjusted XYZ, then the Article V
interpolation of the primaries' BRDF parameters) -> appearance TIFF -> rendering through the
emitted MID and MVIS profiles (Article VI / VII) -> XYZ TIFF and sRGB preview. The entry point
is :func:`softproof`; the modules of this package, in pipeline order:

* :mod:`~appear_cli.softproof.sources`: the input maps (:class:`ColourSource`,
  :class:`HeightSource`, :class:`NormalSource`), read by row ranges; colour rows as XYZ on the
  Y = 1 scale.
* :mod:`~appear_cli.softproof.build`: the appearance image (:func:`build_appearance`),
  streamed, normals with a one-row halo.
* :mod:`~appear_cli.softproof.aib` (:class:`AIB`, exact and memoised by value) and
  :mod:`~appear_cli.softproof.aib_table` (:class:`AIBTable`, sampled): the BRDF area's slope
  adjustment (GUIDE.md decision for Article VIII) and interpolation.
* :mod:`~appear_cli.softproof.profile_renderer` (:class:`ProfileRenderer`, MID + MVIS) and
  :mod:`~appear_cli.softproof.model` (:class:`ModelRenderer`, :func:`render_model`): the
  renderers; :mod:`~appear_cli.softproof.render`: :func:`render_appearance` of one light and
  view, with the sRGB preview.
* :mod:`~appear_cli.softproof.png` (:class:`PngWriter`, streaming PNG) and
  :mod:`~appear_cli.softproof.sheet` (:func:`contact_sheet` of a sweep).
* :mod:`~appear_cli.softproof.options`: :class:`SoftProofOptions` (every option of
  :func:`softproof` in one value), directions, sweeps, input path lists;
  :mod:`~appear_cli.softproof.pipeline`: :func:`softproof` end to end.

Conventions (``docs/softproof.md``): x right, y up, z out of the print (OpenGL); directions
as (zenith, azimuth) degrees, azimuth from +x towards +y; rendered XYZ = cos(theta_i) x pi f_r
on the Y = 1 scale (a perfect diffuser lit at normal incidence gives Y = 1).
"""

from appear_cli.softproof.aib import AIB, SLOPE_QUANTUM, XYZ_QUANTUM
from appear_cli.softproof.aib_table import AIBTable
from appear_cli.softproof.build import AppearanceSummary, build_appearance, surface_normals
from appear_cli.softproof.model import ModelRenderer, direction_vector, get_model_of, render_model
from appear_cli.softproof.options import SoftProofOptions, parse_direction, parse_sweep, path_list
from appear_cli.softproof.pipeline import (AIB_METHODS, AUTO_MAX_COLOURS, ENGINES, count_colours,
                                           softproof)
from appear_cli.softproof.png import PngWriter, write_png
from appear_cli.softproof.profile_renderer import ProfileRenderer
from appear_cli.softproof.render import RenderSummary, make_renderer, preview_rgb8, render_appearance
from appear_cli.softproof.sheet import contact_sheet
from appear_cli.softproof.sources import (D50_XYZ, DEFAULT_ROWS, MAX_PNG_PIXELS, ColourSource,
                                          HeightSource, NormalSource, check_same_size, open_surface)

__all__ = [
    "AIB", "AIBTable", "AIB_METHODS", "AUTO_MAX_COLOURS", "AppearanceSummary", "ColourSource",
    "D50_XYZ", "DEFAULT_ROWS", "ENGINES", "HeightSource", "MAX_PNG_PIXELS", "ModelRenderer",
    "NormalSource", "PngWriter", "ProfileRenderer", "RenderSummary", "SLOPE_QUANTUM", "SoftProofOptions",
    "XYZ_QUANTUM", "build_appearance", "check_same_size", "contact_sheet", "count_colours",
    "direction_vector", "get_model_of", "make_renderer", "open_surface", "parse_direction",
    "parse_sweep", "path_list", "preview_rgb8", "render_appearance", "render_model",
    "softproof", "surface_normals", "write_png",
]
