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
    """A SAT prepared for one source condition (:meth:`SensorAdjustment.from_source`)."""

    def adapt(self, xyz: np.ndarray, destinations: Sequence[Viewing]) -> list[np.ndarray]:
        """Destination XYZ for each of ``destinations`` from source XYZ.

        Parameters
        ----------
        xyz : ndarray, shape (..., 3)
            CIE XYZ under the source condition, Y = 100.
        destinations : sequence of Viewing
            The destination conditions.

        Returns
        -------
        list of ndarray, shape (..., 3)
            The predicted XYZ (Y = 100), one array per destination.
        """
        raise NotImplementedError


class SensorAdjustment:
    """Base of every SAT. ``kind`` is ``"CAT"``, ``"MAT"`` or ``"SE"`` (spectral estimation).

    Attributes
    ----------
    name : str
        The registry name (:data:`appear_cli.sat.registry.SATS`).
    kind : str
        ``"CAT"``, ``"MAT"`` or ``"SE"``.
    trained : bool
        True when the transform learns from a training set of reflectances.
    """

    name: str = ""
    kind: str = ""
    #: True when the transform learns from a training set of reflectances.
    trained: bool = False

    def unavailable(self, source: Viewing, destination: Viewing) -> str | None:
        """Why this SAT cannot map ``source`` to ``destination``, or ``None`` when it can.

        Parameters
        ----------
        source : Viewing
            The source condition.
        destination : Viewing
            The destination condition.

        Returns
        -------
        str or None
            The reason (e.g. no SPD, no matrix for an illuminant, different observers).
        """
        return None

    def from_source(self, source: Viewing, training: np.ndarray | None = None) -> Adapter:
        """Prepare the SAT for one source condition (a spectral-estimation SAT fits its estimator here).

        Parameters
        ----------
        source : Viewing
            The source condition.
        training : ndarray, shape (N, n), optional
            Training reflectances on ``source.grid`` (needed when ``trained``).

        Returns
        -------
        Adapter
            Maps source XYZ to any number of destinations.

        Raises
        ------
        AppearError
            A trained SAT without training set, or a SAT that is not available.
        """
        raise NotImplementedError

    def describe(self) -> str:
        """One line describing the SAT: the first line of its class docstring by default.

        Returns
        -------
        str
            The description.
        """
        return (self.__doc__ or self.name).strip().splitlines()[0]
