"""appear: spectral and material-appearance reproduction through iccMAX colour management.

The library does the work; :mod:`appear_cli.cli` is a thin click layer over it.
"""

__version__ = "0.1.0"
