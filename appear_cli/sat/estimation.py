"""Spectral estimation used as a sensor adjustment transform (seed 3.1.2, Article III).

A spectral-estimation SAT estimates the reflectance of each source XYZ with an estimator of the
spectral area's registry (:func:`appear_cli.spectral.fit_estimator`, trained under the source
illuminant on a named training set; eq. 2.1-2.9) and renders the estimate under the destination
illuminant with the ASTM weighting matrix (:mod:`appear_cli.colorimetry`). ``se-wpi`` and
``se-poly3`` are the two estimators the seed compares (Table 5.1); any estimator of the registry
works as ``se-<name>``.

``burns`` is Burns' training-free estimate (the spectral area's ``burns`` estimator: the
smoothest reflectance in log space reproducing the source XYZ) rendered the same way.
Both need the spectral power distribution of the two illuminants.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.sat.base import Adapter, SensorAdjustment
from appear_cli.sat.viewing import Viewing


def _need_spd(source: Viewing, destination: Viewing) -> str | None:
    lacking = [v.name for v in (source, destination) if v.illuminant is None]
    if lacking:
        return f"no spectral power distribution for {', '.join(dict.fromkeys(lacking))} (only its white point)"
    if source.observer != destination.observer:
        return "source and destination observers differ"
    if source.grid != destination.grid:
        return "source and destination wavelength grids differ"
    return None


class _EstimateAdapter(Adapter):
    """Reflectance estimated once per source XYZ, rendered under each destination."""

    def __init__(self, estimator):
        self.estimator = estimator

    def reflectance(self, xyz) -> np.ndarray:
        return np.asarray(self.estimator.predict(np.asarray(xyz, float)), float)

    def adapt(self, xyz, destinations: Sequence[Viewing]):
        R = self.reflectance(xyz)
        return [R @ d.weights for d in destinations]


class EstimationSAT(SensorAdjustment):
    """Spectral estimation as a SAT: estimate under the source, render under the destination.

    Parameters
    ----------
    estimator : str
        A name of :data:`appear_cli.spectral.ESTIMATORS` (the SAT is ``se-<estimator>``).
    """

    kind = "SE"
    trained = True

    def __init__(self, estimator: str):
        self.estimator = estimator
        self.name = f"se-{estimator}"

    def describe(self) -> str:
        return f"Spectral estimation ({self.estimator}) as a SAT, trained under the source illuminant."

    def unavailable(self, source, destination):
        return _need_spd(source, destination)

    def from_source(self, source: Viewing, training=None) -> _EstimateAdapter:
        from appear_cli.spectral import fit_estimator

        if training is None:
            raise AppearError(f"{self.name} needs a training set of reflectances")
        est = fit_estimator(self.estimator, np.asarray(training, float), source.grid,
                            illuminant=source.illuminant, observer=source.observer)
        return _EstimateAdapter(est)


class BurnsEstimationSAT(EstimationSAT):
    """Burns' spectral estimation (log-space smoothest reflectance), no training, no scaling."""

    trained = False

    def __init__(self):
        super().__init__("burns")
        self.name = "burns"

    def describe(self) -> str:
        return "Burns spectral estimation rendered under the destination illuminant (training-free)."

    def from_source(self, source: Viewing, training=None) -> _EstimateAdapter:
        from appear_cli.spectral import fit_estimator

        no_training = np.empty((0, source.grid.n))  # burns learns nothing; the set is only recorded
        est = fit_estimator("burns", no_training, source.grid, illuminant=source.illuminant,
                            observer=source.observer)
        return _EstimateAdapter(est)
