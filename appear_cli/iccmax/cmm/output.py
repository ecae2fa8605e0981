"""What an applied chain's output carries besides its values: the channel labels (XYZ, Lab,
wavelengths, MCS names), the TIFF's sample type, description and layout, and the sRGB PNG
preview of XYZ or Lab results (shared by the local and the distributed apply)."""

from __future__ import annotations

import re

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.chain import Chain
from appear_cli.iccmax.cmm.formats import OUTPUT_ENCODINGS


#: The wording in which a spectral estimation profile written by appear states its wavelengths
#: (its ``desc`` tag, :func:`appear_cli.iccmax.emit.spectral.spectral_context`): such a profile
#: is ColorSpace class ('spac') with reflectance as its data colour space ('nc0024'), and the
#: header has no field for the wavelengths of a data colour space. Matched whole and strictly.
STATED_GRID = re.compile(
    r"Spectral estimation \([a-z0-9_-]+, [a-z]+ encoding\): XYZ to reflectance "
    r"(?P<grid>\d+(?:\.\d+)?:\d+(?:\.\d+)?:\d+(?:\.\d+)?) nm and back; "
    r"illuminant [^;]+, CIE (?:1931 2|1964 10) degree observer")


def stated_grid(description: str | None):
    """The wavelength grid an appear-emitted spectral estimation profile states, else None.

    Parameters
    ----------
    description : str or None
        The profile's description (``desc`` tag), matched whole by :data:`STATED_GRID`.

    Returns
    -------
    Grid or None
        The :class:`appear_cli.colorimetry.Grid` stated, None when the description is not
        that wording or its grid is invalid.
    """
    from appear_cli.colorimetry import Grid

    m = STATED_GRID.fullmatch(description or "")
    if m is None:
        return None
    try:
        return Grid.parse(m["grid"])
    except AppearError:
        return None


def output_wavelengths(chain: Chain, wavelengths=None):
    """The wavelengths (nm) of a chain's output channels, or None when they are not spectral.

    In order: ``wavelengths`` (``appear apply --wavelengths START:END:STEP``: a Grid or its
    text; its count must equal the output channels, and an XYZ, Lab or MCS output refuses it);
    the last profile's header spectral range when the output is its spectral PCS; the grid an
    appear-emitted spectral estimation profile states in its description
    (:func:`stated_grid`) when the output is that profile's data colour space and the count
    matches the output channels; else None.

    Parameters
    ----------
    chain : Chain
        The chain applied.
    wavelengths : Grid or str, optional
        The ``--wavelengths`` override.

    Returns
    -------
    ndarray or None
        The wavelengths in nm, one per output channel.

    Raises
    ------
    AppearError
        An override for an XYZ, Lab or MCS output, or one whose count differs from the
        output channels.
    """
    from appear_cli.colorimetry import Grid

    space = chain.dst_space
    last = chain.xforms[-1]
    header = getattr(last, "header", None)
    where = getattr(last.profile, "where", None)
    if wavelengths is not None:
        grid = wavelengths if isinstance(wavelengths, Grid) else Grid.parse(wavelengths)
        if pcs.is_colorimetric(space) or space in ("dXYZ", "dLab") or \
                getattr(last, "mcs", None) == "to":
            kind = "MCS" if getattr(last, "mcs", None) == "to" else space.strip()
            raise AppearError(f"--wavelengths {grid} names spectral channels; this chain's "
                              f"output is {kind}, whose channels keep their names", where=where)
        if grid.n != chain.n_out:
            raise AppearError(f"--wavelengths {grid} gives {grid.n} wavelengths; the chain's "
                              f"output has {chain.n_out} channels ({space.strip() or '?'})",
                              where=where)
        return grid.wavelengths
    if header is None:
        return None
    if pcs.is_spectral(space) and header.spectral_range is not None:
        wl = header.spectral_range.wavelengths
        return wl if wl.size == chain.n_out else None
    if getattr(last, "mcs", None) != "to" and space == header.colour_space:
        grid = stated_grid(last.profile.description)
        if grid is not None and grid.n == chain.n_out:
            return grid.wavelengths
    return None


def channel_labels(chain: Chain, wavelengths=None) -> list[str]:
    """The names of a chain's output channels (TIFF description, CSV header).

    X, Y, Z; L, a, b; wavelengths such as ``380nm`` (:func:`output_wavelengths`); the last
    profile's MCS channel names (``mcta``); else ``ch0``, ``ch1``, ...

    Parameters
    ----------
    chain, wavelengths
        As :func:`output_wavelengths`.

    Returns
    -------
    list of str
        One name per output channel.
    """
    space = chain.dst_space
    last = chain.xforms[-1]
    if space in ("XYZ ", "dXYZ") and wavelengths is None:
        return ["X", "Y", "Z"]
    if space in ("Lab ", "dLab") and wavelengths is None:
        return ["L", "a", "b"]
    wl = output_wavelengths(chain, wavelengths)
    if wl is not None:
        return [f"{w:g}nm" for w in wl]
    if last.mcs == "to":
        names = last.profile.channel_names("mcta")
        if names:
            return names
    return [f"ch{i}" for i in range(chain.n_out)]


def tiff_output_dtype(chain: Chain, input_dtype, encoding: str | None) -> str:
    """The output TIFF's sample type.

    ``encoding``'s, else float32 for a PCS result (XYZ, Lab and spectra exceed [0, 1]), for
    the data of a ColorSpace-class profile (``spac``: colour values such as the reflectances
    of a spectral estimation profile, not device drive values, and reflectance exceeds 1 near
    fluorescence or gloss), or for float input; else the input's.

    Parameters
    ----------
    chain : Chain
        The chain applied.
    input_dtype : numpy dtype or str
        The input image's sample type.
    encoding : str or None
        A key of :data:`~appear_cli.iccmax.cmm.formats.OUTPUT_ENCODINGS`, None to choose.

    Returns
    -------
    str
        The numpy dtype name.
    """
    if encoding:
        return OUTPUT_ENCODINGS[encoding][0]
    last = chain.xforms[-1]
    colour_data = getattr(getattr(last, "header", None), "device_class", None) == "spac" and \
        chain.dst_space == last.header.colour_space
    if pcs.is_pcs(chain.dst_space) or colour_data or np.dtype(input_dtype).kind == "f":
        return "float32"
    return np.dtype(input_dtype).name


def tiff_metadata(links, chain: Chain, out_dtype: str, wavelengths=None) -> dict:
    """The output TIFF's JSON description (format appear-apply).

    Parameters
    ----------
    links : list of Link
        The chain's links (their profiles' file names are listed).
    chain : Chain
        The chain applied.
    out_dtype : str
        The output sample type (:func:`tiff_output_dtype`).
    wavelengths : optional
        As :func:`output_wavelengths`; ``channels`` are :func:`channel_labels`.

    Returns
    -------
    dict
        ``format``, ``version``, ``profiles``, ``space``, ``channels``, ``encoding``.
    """
    from pathlib import Path

    return {"format": "appear-apply", "version": 1,
            "profiles": [Path(getattr(l.profile, "path", l.profile)).name for l in links],
            "space": chain.dst_space.strip(), "channels": channel_labels(chain, wavelengths),
            "encoding": out_dtype}


def tiff_layout(tile, compress: bool, planar: bool, output_path) -> dict:
    """TiffWriter layout options of ``--tile``, ``--compress``, ``--planar`` (checked).

    Parameters
    ----------
    tile : int or None
        Tile side in pixels (a positive multiple of 16); None: strips, or 256 with ``compress``.
    compress : bool
        zlib compression (tiled).
    planar : bool
        One plane per channel (uncompressed).
    output_path : str or os.PathLike
        The output, named in an error.

    Returns
    -------
    dict
        Keyword arguments of :class:`appear_cli.io.tiff.TiffWriter`.

    Raises
    ------
    AppearError
        ``planar`` with ``compress``, or a tile size that is not a positive multiple of 16.
    """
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
    """sRGB PNG of XYZ (Y = 1) or Lab values under the last profile's PCS white.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG written (atomically).
    values : ndarray, shape (height, width, 3)
        XYZ on the Y = 1 scale, or Lab in the unit encoding (L / 100, (a + 128) / 255,
        (b + 128) / 255), as the chain outputs them.
    chain : Chain
        The chain applied (its output space and last PCS white).
    inputs : tuple
        Paths the preview must not overwrite.

    Returns
    -------
    float
        The fraction of pixels clipped to the sRGB gamut (:func:`appear_cli.colorimetry.xyz_to_srgb`).
    """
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
