"""ICC v2/v4 (binary ``.icc``) profiles applied through littleCMS (Pillow's ImageCms):
:func:`apply_icc`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm.formats import is_tiff


def apply_icc(profiles, input_path, output_path, intent: int | None = None,
              encoding: str | None = None, quiet: bool = True, planar: bool = False) -> dict:
    """ICC v2/v4 profiles (binary .icc) through littleCMS (Pillow's ImageCms).

    Two or more profiles (input ... output) over an 8-bit RGB, CMYK or gray TIFF; the
    transform is built once and applied block by block.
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
