"""Developer tools run from the checkout, not shipped with the package (``pyproject.toml``
packages only ``appear_cli``): the conformance harnesses that ``make conformance`` runs
against ``../shared/iccmax-conformance``.

* :mod:`tools.conformance`: the kit's cases through :class:`~appear_cli.iccmax.cmm.Chain`,
  matched / total per folder (``python -m tools.conformance [KIT]``);
* :mod:`tools.binary_conformance`: the binary part of the kit, encode / identity / run
  (``python -m tools.binary_conformance [KIT]``);
* :mod:`tools.replay`: the reference's ``-debugcalc`` traces replayed op by op and the
  invalid calculator profiles (``python -m tools.replay [KIT]``).
"""
