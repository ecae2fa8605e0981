"""Sensor adjustment transforms (SATs): CATs, MATs and spectral estimation (seed 2.3, 3.1.2).

Registry :data:`SATS` (plus ``se-<estimator>`` for any estimator of
:data:`appear_cli.spectral.ESTIMATORS`) and one entry point :func:`sensor_adjust`:

==============  =====  =====================================================================
bradford        CAT    linear Bradford, eq. 2.10-2.11 (colour-science)
cat02           CAT    eq. 2.12-2.13 (colour-science)
cat16           CAT    eq. 2.14 (colour-science)
cat16-2step     CAT    CAT16 through illuminant E, eq. 2.15 (colour-science, Zhai and Luo 2018)
waypoint        MAT    Derhak's Waypoint MATs (eq. 2.16-2.17) from the ICC's c2sp/s2cp tags
oleari          MAT    listed as unavailable: its matrices are not available here
burns           SE     Burns' training-free smoothest reflectance, rendered under the destination
burns-cat       CAT    Burns' CAT: SPDs and reflectance reconstructed, then luminance scaling
se-<estimator>  SE     any spectral estimator trained on a named set (``se-wpi``, ``se-poly3``)
==============  =====  =====================================================================

:func:`compare_sat` runs the Article III protocol on measured reflectances (Table 5.1) and
:func:`compare_corresponding` the corresponding-colour comparison (Table 5.2, Breneman 1987).
XYZ are on the Y = 100 scale throughout.
"""

from __future__ import annotations

from appear_cli.sat.base import Adapter, SensorAdjustment
from appear_cli.sat.breneman import compare_corresponding, read_corresponding
from appear_cli.sat.burns import burns_cat
from appear_cli.sat.cats import cat16_two_step, cat_matrix
from appear_cli.sat.compare import compare_sat, kfold_indices, parse_pairs
from appear_cli.sat.registry import (DEFAULT_METHODS, SATS, make_sat, parse_methods, resolve_waypoint,
                                     sensor_adjust)
from appear_cli.sat.viewing import Viewing, illuminant_key, standard_viewing, white_viewing
from appear_cli.sat.waypoint import WaypointTable, default_waypoint_path, load_waypoint_table

__all__ = ["Adapter", "DEFAULT_METHODS", "SATS", "SensorAdjustment", "Viewing", "WaypointTable", "burns_cat",
           "cat16_two_step", "cat_matrix", "compare_corresponding", "compare_sat", "default_waypoint_path",
           "illuminant_key", "kfold_indices", "load_waypoint_table", "make_sat", "parse_methods", "parse_pairs",
           "read_corresponding", "resolve_waypoint", "sensor_adjust", "standard_viewing", "white_viewing"]
