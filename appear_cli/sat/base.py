"""The common shape of a sensor adjustment transform (SAT), the term of Derhak the seed follows (2.3).

Every SAT in :data:`appear_cli.sat.SATS` is a :class:`SensorAdjustment`: it says whether it
applies to a pair of viewing conditions (:meth:`~SensorAdjustment.unavailable`), and
:meth:`~SensorAdjustment.from_source` prepares it for one source condition (a spectral-estimation
SAT fits its estimator here, once) and returns an :class:`Adapter` that maps source XYZ to any
number of destinations. XYZ are on the Y = 100 scale throughout.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from appear_cli.sat.viewing import Viewing


class Adapter:
    """A SAT prepared for one source condition."""

    def adapt(self, xyz: np.ndarray, destinations: Sequence[Viewing]) -> list[np.ndarray]:
        """Destination XYZ ``(..., 3)`` for each of ``destinations`` from source XYZ ``(..., 3)``."""
        raise NotImplementedError


class SensorAdjustment:
    """Base of every SAT. ``kind`` is ``"CAT"``, ``"MAT"`` or ``"SE"`` (spectral estimation)."""

    name: str = ""
    kind: str = ""
    #: True when the transform learns from a training set of reflectances.
    trained: bool = False

    def unavailable(self, source: Viewing, destination: Viewing) -> str | None:
        """Why this SAT cannot map ``source`` to ``destination``, or ``None`` when it can."""
        return None

    def from_source(self, source: Viewing, training: np.ndarray | None = None) -> Adapter:
        raise NotImplementedError

    def describe(self) -> str:
        return (self.__doc__ or self.name).strip().splitlines()[0]
