"""ICC v2/v4 (binary ``.icc``) profiles applied through littleCMS (Pillow's ImageCms):
:func:`apply_icc`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm.formats import is_tiff


def apply_icc(profiles, input_path, output_path, intent: int | None = None,
              encoding: str | None = None, quiet: bool = True, planar: bool = False) -> dict:
    """Apply ICC v2/v4 profiles (binary .icc) to a TIFF through littleCMS (Pillow's ImageCms).

    Two or more profiles (input ... output) over an 8-bit RGB, CMYK or grey TIFF; the
    transform is built once and applied block by block.

    Parameters
    ----------
    profiles : list of str or os.PathLike
        The binary profiles in order: input, (proofing,) output; three or more make a
        proof transform of the first, second and last.
    input_path : str or os.PathLike
        The 8-bit TIFF image (RGB, CMYK or grey, as the first profile's data space).
    output_path : str or os.PathLike
        The 8-bit TIFF written (atomically, never over an input).
    intent : int or None, optional
        The rendering intent, 0-3 (None: perceptual).
    encoding : str or None, optional
        The output encoding: None or ``"8"`` (littleCMS writes 8-bit output only).
    quiet : bool, optional
        Unused here (no progress is shown); kept for the call of
        :func:`~appear_cli.iccmax.cmm.apply.apply_profiles`.
    planar : bool, optional
        Write the output TIFF planar (one plane a channel).

    Returns
    -------
    dict
        ``chain`` (the profiles), ``src`` / ``dst`` (the end spaces' signatures) and
        ``pixels``.

    Raises
    ------
    AppearError
        Fewer than two profiles, input that is not an 8-bit TIFF of the first profile's
        channels, another encoding, an unreadable profile, spaces littleCMS does not take
        here, or a transform it cannot build.
    """
    from PIL import Image, ImageCms

    from appear_cli.io.tiff import TiffWriter, open_tiff

    if len(profiles) < 2:
        raise AppearError("ICC profiles need an input and an output profile")
    if not is_tiff(input_path):
        raise AppearError("ICC v2/v4 profiles are applied to TIFF images only",
                          where=str(input_path))
    if encoding not in (None, "8"):
        raise AppearError("ICC v2/v4 profiles through littleCMS write 8-bit output only")
    icc = []
    for p in profiles:
        try:
            icc.append(ImageCms.getOpenProfile(str(p)))
        except (OSError, ImageCms.PyCMSError) as exc:
            raise AppearError(f"not a readable ICC profile ({exc})", where=str(p)) from None
    modes = {"RGB ": "RGB", "CMYK": "CMYK", "GRAY": "L"}
    spaces = [prof.profile.xcolor_space for prof in icc]
    if spaces[0] not in modes or spaces[-1] not in modes:
        raise AppearError("littleCMS transforms here take RGB, CMYK or gray images",
                          where=str(profiles[0]))
    in_mode, out_mode = modes[spaces[0]], modes[spaces[-1]]
    try:
        if len(icc) == 2:
            tr = ImageCms.buildTransform(icc[0], icc[1], in_mode, out_mode,
                                         renderingIntent=intent or 0)
        else:
            tr = ImageCms.buildProofTransform(icc[0], icc[-1], icc[1], in_mode, out_mode,
                                              renderingIntent=intent or 0)
    except ImageCms.PyCMSError as exc:
        raise AppearError(f"littleCMS cannot build the transform ({exc})",
                          where=str(profiles[0])) from None
    with open_tiff(input_path) as reader:
        n_in = {"RGB": 3, "CMYK": 4, "L": 1}[in_mode]
        n_out = {"RGB": 3, "CMYK": 4, "L": 1}[out_mode]
        if reader.channels != n_in or reader.dtype.name != "uint8":
            raise AppearError(f"littleCMS needs an 8-bit {in_mode} image ({n_in} channels); "
                              f"this one has {reader.channels} channels of {reader.dtype.name}",
                              where=str(input_path))
        meta = {"format": "appear-apply", "version": 1,
                "profiles": [Path(p).name for p in profiles], "space": spaces[-1].strip(),
                "encoding": "uint8"}
        with TiffWriter(output_path, reader.width, reader.height, n_out, "uint8",
                        metadata=meta, inputs=tuple(map(str, profiles)) + (str(input_path),),
                        planar=planar) as w:
            for _, block in reader.blocks():
                img = Image.frombytes(in_mode, (reader.width, block.shape[0]),
                                      np.ascontiguousarray(block).tobytes())
                out = ImageCms.applyTransform(img, tr)
                w.write(np.asarray(out).reshape(block.shape[0], reader.width, n_out))
    return {"chain": [str(p) for p in profiles], "src": spaces[0], "dst": spaces[-1],
            "pixels": reader.width * reader.height}
