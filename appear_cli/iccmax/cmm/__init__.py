"""Transform chains after the ICC reference CMM, and their application to files (issue #4).

The package's modules, one job each:

* :mod:`~appear_cli.iccmax.cmm.spaces`: intent / lookup-kind numbers, device XYZ / Lab
  aliases, space compatibility;
* :mod:`~appear_cli.iccmax.cmm.xform`: :class:`Xform`, one profile's transform;
* :mod:`~appear_cli.iccmax.cmm.named`: :class:`NamedXform`, a named colour profile's;
* :mod:`~appear_cli.iccmax.cmm.tags`: which tag a profile contributes;
* :mod:`~appear_cli.iccmax.cmm.connect`: ``connect(xforms) -> stages``, PCS and MCS
  connections between transforms, the whole chain as one stage list;
* :mod:`~appear_cli.iccmax.cmm.pipeline`: :class:`~appear_cli.iccmax.cmm.pipeline.Stage`,
  :class:`~appear_cli.iccmax.cmm.pipeline.Pipeline`, ``optimise``: one pipeline per chain
  on channel-first blocks, optimised once;
* :mod:`~appear_cli.iccmax.cmm.chain`: :class:`Link` and :class:`Chain` (build, run,
  run_named, trace, all through ``chain.pipeline``);
* :mod:`~appear_cli.iccmax.cmm.stream`: ``run_tiff``, a chain over a TIFF by chunks on
  threads, written in order;
* :mod:`~appear_cli.iccmax.cmm.trace`: :class:`~appear_cli.iccmax.cmm.trace.ChainTracer`,
  the calculator trace of one pixel;
* :mod:`~appear_cli.iccmax.cmm.formats`: output encodings, block size, TIFF names;
* :mod:`~appear_cli.iccmax.cmm.output`: output channel labels and the PNG preview;
* :mod:`~appear_cli.iccmax.cmm.apply`: :func:`apply_profiles` over a TIFF or data file;
* :mod:`~appear_cli.iccmax.cmm.lcms`: :func:`apply_icc`, ICC v2/v4 through littleCMS.

The public names are re-exported here (``from appear_cli.iccmax.cmm import Chain, Link,
apply_profiles, apply_icc``).
"""

from appear_cli.iccmax.cmm.apply import apply_profiles
from appear_cli.iccmax.cmm.chain import Chain, Link
from appear_cli.iccmax.cmm.formats import BLOCK_PIXELS, OUTPUT_ENCODINGS
from appear_cli.iccmax.cmm.lcms import apply_icc
from appear_cli.iccmax.cmm.named import NamedXform
from appear_cli.iccmax.cmm.spaces import ABSOLUTE, LUT_KINDS, PERCEPTUAL, RELATIVE
from appear_cli.iccmax.cmm.xform import Xform

__all__ = ["ABSOLUTE", "BLOCK_PIXELS", "LUT_KINDS", "OUTPUT_ENCODINGS", "PERCEPTUAL",
           "RELATIVE", "Chain", "Link", "NamedXform", "Xform", "apply_icc", "apply_profiles"]
