"""What :func:`~appear_cli.iccmax.cmm.apply.apply_profiles` reads and writes: the output
encodings, the block size, TIFF file names."""

from __future__ import annotations

#: Output encodings of :func:`apply_profiles`: name -> (TIFF dtype, data-file encoding).
OUTPUT_ENCODINGS = {"float32": ("float32", "icEncodeFloat"), "16": ("uint16", "icEncode16Bit"),
                    "8": ("uint8", "icEncode8Bit")}

_TIFF_SUFFIXES = (".tif", ".tiff")

#: Pixels per chunk a distributed task runs through its chain (the local
#: :func:`apply_profiles` chunks by :data:`appear_cli.iccmax.cmm.stream.CHUNK_PIXELS`).
BLOCK_PIXELS = 1 << 16


def is_tiff(path) -> bool:
    """Whether a file name is a TIFF's (``.tif`` / ``.tiff``, any case).

    Parameters
    ----------
    path : str or os.PathLike
        The file name.

    Returns
    -------
    bool
        True for a TIFF suffix.
    """
    return str(path).lower().endswith(_TIFF_SUFFIXES)
