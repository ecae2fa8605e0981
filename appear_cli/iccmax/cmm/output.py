"""What an applied chain's output carries besides its values: the channel labels (XYZ, Lab,
wavelengths, MCS names), the TIFF's sample type, description and layout, and the sRGB PNG
preview of XYZ or Lab results (shared by the local and the distributed apply)."""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.chain import Chain
from appear_cli.iccmax.cmm.formats import OUTPUT_ENCODINGS


def channel_labels(chain: Chain) -> list[str]:
    space = chain.dst_space
    last = chain.xforms[-1]
    if space in ("XYZ ", "dXYZ"):
        return ["X", "Y", "Z"]
    if space in ("Lab ", "dLab"):
        return ["L", "a", "b"]
    if pcs.is_spectral(space) and last.header.spectral_range is not None:
        return [f"{w:g}nm" for w in last.header.spectral_range.wavelengths]
    if last.mcs == "to":
        names = last.profile.channel_names("mcta")
        if names:
            return names
    return [f"ch{i}" for i in range(chain.n_out)]


def tiff_output_dtype(chain: Chain, input_dtype, encoding: str | None) -> str:
    """The output TIFF's sample type: ``encoding``'s, else float32 for a PCS result (XYZ, Lab
    and spectra exceed [0, 1]), for the data of a ColorSpace-class profile (``spac``: colour
    values such as the reflectances of a spectral estimation profile, not device drive values,
    and reflectance exceeds 1 near fluorescence or gloss), or for float input; else the input's."""
    if encoding:
        return OUTPUT_ENCODINGS[encoding][0]
    last = chain.xforms[-1]
    colour_data = getattr(getattr(last, "header", None), "device_class", None) == "spac" and \
        chain.dst_space == last.header.colour_space
    if pcs.is_pcs(chain.dst_space) or colour_data or np.dtype(input_dtype).kind == "f":
        return "float32"
    return np.dtype(input_dtype).name


def tiff_metadata(links, chain: Chain, out_dtype: str) -> dict:
    """The output TIFF's JSON description (format appear-apply)."""
    from pathlib import Path

    return {"format": "appear-apply", "version": 1,
            "profiles": [Path(getattr(l.profile, "path", l.profile)).name for l in links],
            "space": chain.dst_space.strip(), "channels": channel_labels(chain),
            "encoding": out_dtype}


def tiff_layout(tile, compress: bool, planar: bool, output_path) -> dict:
    """TiffWriter layout options of ``--tile``, ``--compress``, ``--planar`` (checked)."""
    layout = {"planar": planar}
    if planar and compress:
        raise AppearError("--planar output is uncompressed: a compressed planar "
                          "TIFF cannot be streamed; drop --compress or --planar",
                          where=str(output_path))
    if tile or compress:
        side = int(tile or 256)
        if side <= 0 or side % 16:
            raise AppearError(f"tile size {side} is not a positive multiple of 16")
        layout.update(tile=(side, side), compression="zlib" if compress else None)
    return layout


def write_preview(path, values: np.ndarray, chain: Chain, inputs: tuple) -> float:
    """sRGB PNG of XYZ (Y = 1) or Lab values under the last profile's PCS white."""
    from PIL import Image

    from appear_cli.colorimetry import lab_to_xyz, xyz_to_srgb
    from appear_cli.fileio import atomic_output

    white = chain.xforms[-1].cc.norm_illuminant_xyz()
    if chain.dst_space == "Lab ":
        values = lab_to_xyz(values * [100.0, 255.0, 255.0] - [0.0, 128.0, 128.0], white * 100) / 100
    rgb, clipped = xyz_to_srgb(np.nan_to_num(values), white)
    img = Image.fromarray(np.round(rgb * 255).astype(np.uint8), "RGB")
    with atomic_output(path, inputs=inputs) as tmp:
        img.save(tmp, format="PNG", optimize=False)
    return clipped


_write_preview = write_preview  # the former name, still imported by the distributed apply
