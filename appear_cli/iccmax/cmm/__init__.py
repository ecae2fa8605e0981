"""Transform chains after the ICC reference CMM, and their application to files (issue #4).

The package's modules, one job each:

* :mod:`~appear_cli.iccmax.cmm.profile`: ``load_profile``, XML profiles (``Profile``);
* :mod:`~appear_cli.iccmax.cmm.pcs`: encodings, connection conditions, PCS steps;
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
apply_profiles, apply_icc``), each imported on first use. ``appear_cli.iccmax.pcs`` and
``appear_cli.iccmax.profile`` are the former homes of ``cmm.pcs`` and ``cmm.profile``: the
same module objects under both names.
"""

import importlib

#: Public name -> the module defining it: imported on first use (PEP 562), so that importing
#: one module of the package (``cmm.pcs``, ``cmm.profile``) does not import all of them.
_EXPORTS = {
    "apply_profiles": "apply",
    "Chain": "chain",
    "Link": "chain",
    "BLOCK_PIXELS": "formats",
    "OUTPUT_ENCODINGS": "formats",
    "apply_icc": "lcms",
    "NamedXform": "named",
    "ABSOLUTE": "spaces",
    "LUT_KINDS": "spaces",
    "PERCEPTUAL": "spaces",
    "RELATIVE": "spaces",
    "Xform": "xform",
}


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + list(_EXPORTS))


__all__ = ["ABSOLUTE", "BLOCK_PIXELS", "LUT_KINDS", "OUTPUT_ENCODINGS", "PERCEPTUAL",
           "RELATIVE", "Chain", "Link", "NamedXform", "Xform", "apply_icc", "apply_profiles"]
