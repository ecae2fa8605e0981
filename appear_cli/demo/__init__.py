"""``appear demo``: the 2.5D framework end to end on data shipped with the package.

:mod:`~appear_cli.demo.run` holds the steps (:func:`run_demo`), :mod:`~appear_cli.demo.report`
the HTML report and its plots.

Steps (seed 3.1.4, Fig. 3.1 and 5.2; Appendix C for the relief):

1. Spectral estimation (Article II): fit an estimator on colour-science's 99 CIE 2017 colour
   fidelity samples with the spectral library and emit its iccMAX profile.
2. BRDFs of the primaries (Article V): the synthetic Neugebauer primaries of the BRDF library,
   fitted with the BRDF library; slope measurements (Article VIII) simulated from them.
3. A generated relief (:func:`wedge_relief`): two wedge pairs as in Appendix C (15 and 30
   degree faces sharing a ridge, 45 and 60 degree faces sharing a ridge), and a textured
   patch; a colour map of the primaries in bands across the wedges.
4. The appearance TIFF (AIB: slope-adjusted XYZ, interpolated BRDF parameters, normals).
5. A light sweep rendered through the emitted MID and MVIS profiles with our engine, a
   contact sheet, plots and an ``index.html``.
6. The printed target of Appendix C (``appear make-target``'s relief, a colour map through the
   print model of :mod:`appear_cli.target.printmodel`) under a light sweep
   (:func:`appear_cli.target.demo.target_step`).
"""

from appear_cli.demo.run import run_demo

__all__ = ["run_demo"]
