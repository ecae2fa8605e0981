"""The iccMAX calculator-element language (seed, Appendix A.3), as the reference runs it.

Pipeline: :mod:`.tokenizer` (the reference's two tokenizer modes, ``%``/``;``/``/``
comments, ``(a,b)`` and ``[a,b]`` arguments, ``{name}`` references) -> :mod:`.flatten`
(imports, ``<Variables>`` / ``<Declare>``, ``<Macros>`` with ``call{...}`` and locals,
named channels and sub-elements, resolved to plain indexed operations) -> :mod:`.parser`
(operations with ``if``/``else`` and ``sel``/``case``/``dflt`` blocks laid out as the
reference lays them out) -> :mod:`.validate` (stack depth on every path, temporary memory,
channels, sub-elements) -> :mod:`.runtime` (compiled once into array code over stack slots,
run block by block; conditionals as masked selections) and :mod:`.trace` (the reference's
``-debugcalc`` trace format).

The public entry point is :func:`compile_program`, used by
:class:`appear_cli.iccmax.mpe.calculator.CalculatorElement`.
"""

from appear_cli.iccmax.calc.parser import parse_function
from appear_cli.iccmax.calc.runtime import Program, compile_program
from appear_cli.iccmax.calc.validate import validate_ops

__all__ = ["Program", "compile_program", "parse_function", "validate_ops"]
