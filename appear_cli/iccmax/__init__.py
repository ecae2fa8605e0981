"""iccMAX support: safe XML reading, the multi-processing elements, the calculator engine.

- :mod:`appear_cli.iccmax.xmlsafe`: lxml parsing without network, entities or DTDs; numbers
  from element text and from data files resolved inside the profile's folder.
- :mod:`appear_cli.iccmax.calc`: the calculator-element language (seed, Appendix A.3):
  tokenizer, parser, validator, compiler to block-wise array code, trace mode.
- :mod:`appear_cli.iccmax.mpe`: the elements (curve sets, matrices, CLUTs, tint arrays,
  CAM elements, calculators) and element chains, ``parse_element`` / ``parse_mpe``.
"""
