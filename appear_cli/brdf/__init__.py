"""BRDF: models, fitting, measurement estimation, interpolation and slope adjustment.

Conventions (``../shared/docs/GUIDE.md``, section BRDF; ``docs/brdf.md``):

* In-plane angles in degrees; incidence ``theta_i >= 0``, reflection ``theta_r`` signed and
  positive on the side opposite the light, so the mirror direction is ``theta_r = +theta_i``.
* Models return the reflectance factor ``pi * f_r`` per channel on the Y = 1 scale.

Submodules: :mod:`.models` (registry ``MODELS``), :mod:`.geometry`, :mod:`.fit`,
:mod:`.synthetic`, :mod:`.estimate` (Article IV), :mod:`.interpolate` (Article V),
:mod:`.slope` (Article VIII).
"""

from appear_cli.brdf.models import MODELS, BRDFModel, evaluate, get_model

__all__ = ["MODELS", "BRDFModel", "evaluate", "get_model"]
