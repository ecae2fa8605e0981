"""Spectral estimation from XYZ (seed 2.2.2, Articles II and IX).

``fit_estimator`` / ``load_estimator`` and the registry ``ESTIMATORS`` live in
:mod:`appear_cli.spectral.estimators`; metrics in :mod:`.metrics`; the Article II protocol
in :mod:`.evaluation`; readers in :mod:`appear_cli.io.spectra`.
"""

from __future__ import annotations

from appear_cli.colorimetry import DEFAULT_GRID, Grid
from appear_cli.io.spectra import SpectralSet, read_spectra
from appear_cli.spectral.estimators import (ESTIMATORS, METHOD_ORDER, TERMS, fit_estimator, load_estimator,
                                            polynomial_terms)

__all__ = ["ESTIMATORS", "METHOD_ORDER", "TERMS", "SpectralSet", "demo_training_set", "fit_estimator",
           "load_estimator", "polynomial_terms", "read_spectra"]


def demo_training_set(grid: Grid = DEFAULT_GRID) -> SpectralSet:
    """The CIE 2017 colour fidelity index's 99 colour evaluation samples (CES), read at run time
    from the installed colour-science package (``colour.quality.cfi2017.load_TCS_CIE2017``,
    380-780 nm at 5 nm), aligned to ``grid``. Redistributable with colour-science (BSD-3)."""
    import numpy as np
    from colour import SpectralShape
    from colour.quality.cfi2017 import load_TCS_CIE2017

    from appear_cli.io.spectra import align_spectra

    msds = load_TCS_CIE2017(SpectralShape(380, 780, 5))
    wl = np.asarray(msds.wavelengths, dtype=float)
    values = np.asarray(msds.values, dtype=float).T  # (99, bands)
    R, report = align_spectra(wl, values, grid, "linear", where="colour-science CIE 2017 CES")
    names = [str(n) for n in msds.labels]
    report = {"format": "colour-science", "samples": len(names), **report}
    return SpectralSet(names=names, reflectance=R, grid=grid, columns={}, report=report,
                       source="CIE 2017 colour evaluation samples shipped with colour-science")
