"""What an applied chain's output carries besides its values: the channel labels (XYZ, Lab,
wavelengths, MCS names) and the sRGB PNG preview of XYZ or Lab results."""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax import pcs
from appear_cli.iccmax.cmm.chain import Chain


def _channel_labels(chain: Chain) -> list[str]:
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


def _write_preview(path, values: np.ndarray, chain: Chain, inputs: tuple) -> float:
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
