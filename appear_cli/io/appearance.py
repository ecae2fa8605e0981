"""The appearance image: the seed's 2.5D file format (section 3.1.4, Article VIII; Fig. 3.1, 5.2).

A float32 TIFF whose samples are, per pixel, the BRDF parameters of one model (in the
model's parameter order) followed by the unit surface normal ``N_x, N_y, N_z`` (OpenGL
convention: x right, y up, z out of the print). The ImageDescription holds JSON::

    {"format": "appear-appearance", "version": 1, "model": "ward",
     "channels": ["Rd_X", ..., "N_x", "N_y", "N_z"], "white": [X, Y, Z], "illuminant": "D50"}

(``white`` on the Y = 1 scale; further keys may be added by the writer). The file is
read and written in row blocks through :mod:`appear_cli.io.tiff`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from appear_cli.errors import AppearError

FORMAT = "appear-appearance"
VERSION = 1
NORMAL_CHANNELS = ("N_x", "N_y", "N_z")


def appearance_metadata(model: str, parameters, white, illuminant: str, **extra) -> dict:
    """The JSON description of an appearance image (see the module docstring).

    Parameters
    ----------
    model : str
        The BRDF model's name (a key of the BRDF registry).
    parameters : iterable of str
        The model's parameter channel names, in the model's parameter order.
    white : array_like, shape (3,)
        The white's XYZ on the Y = 1 scale.
    illuminant : str
        The illuminant's name, e.g. ``"D50"``.
    **extra
        Further keys of the description.

    Returns
    -------
    dict
        The description, channels ending with ``N_x, N_y, N_z``.

    Raises
    ------
    ValueError
        A key of ``extra`` is one of the reserved keys.
    """
    meta = {"format": FORMAT, "version": VERSION, "model": str(model),
            "channels": [str(p) for p in parameters] + list(NORMAL_CHANNELS),
            "white": [float(w) for w in np.asarray(white, dtype=float).reshape(3)],
            "illuminant": str(illuminant)}
    for k, v in extra.items():
        if k in meta:
            raise ValueError(f"metadata key {k!r} is reserved")
        meta[k] = v
    return meta


@dataclass(frozen=True)
class AppearanceInfo:
    """What an appearance image's description says.

    Parameters
    ----------
    model : str
        The BRDF model's name.
    parameters : tuple of str
        The parameter channel names (the normal's channels left out).
    white : tuple of float
        The white's XYZ on the Y = 1 scale.
    illuminant : str
        The illuminant's name (empty when the description has none).
    metadata : dict
        The whole description.
    """

    model: str
    parameters: tuple
    white: tuple
    illuminant: str
    metadata: dict

    @property
    def channels(self) -> tuple:
        """All the channel names: the parameters, then ``N_x, N_y, N_z``."""
        return self.parameters + NORMAL_CHANNELS


def parse_metadata(meta: dict, where: str | None = None) -> AppearanceInfo:
    """Validate an appearance description.

    Parameters
    ----------
    meta : dict
        The decoded JSON of the ImageDescription.
    where : str, optional
        The file named in an error.

    Returns
    -------
    AppearanceInfo
        What the description says.

    Raises
    ------
    AppearError
        Not an appearance description, an unsupported version, channels not ending with the
        normal's, a white that is not three numbers, or no model name.
    """
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise AppearError(f"not an appearance image (no {FORMAT!r} description)", where=where)
    if meta.get("version") != VERSION:
        raise AppearError(f"appearance image version {meta.get('version')!r} is not supported "
                          f"(this program reads version {VERSION})", where=where)
    channels = meta.get("channels")
    if (not isinstance(channels, list) or len(channels) < 4
            or tuple(channels[-3:]) != NORMAL_CHANNELS):
        raise AppearError("appearance description: channels must end with N_x, N_y, N_z", where=where)
    white = meta.get("white")
    try:
        white = tuple(float(w) for w in white)
        if len(white) != 3:
            raise ValueError
    except (TypeError, ValueError):
        raise AppearError("appearance description: white must be three numbers", where=where)
    if not isinstance(meta.get("model"), str):
        raise AppearError("appearance description: model name missing", where=where)
    return AppearanceInfo(meta["model"], tuple(str(c) for c in channels[:-3]), white,
                          str(meta.get("illuminant", "")), dict(meta))


class AppearanceWriter:
    """Write an appearance image in row blocks, top to bottom (atomic, like every output).

    Parameters
    ----------
    path : str or os.PathLike
        The output TIFF.
    width, height : int
        The image size in pixels.
    metadata : dict
        The description, as :func:`appearance_metadata` makes it.
    inputs : tuple, optional
        Input paths the output must not overwrite.

    Raises
    ------
    AppearError
        An invalid description (see :func:`parse_metadata`), or ``path`` is one of ``inputs``.

    Examples
    --------
    >>> with AppearanceWriter(path, w, h, meta) as out:        # doctest: +SKIP
    ...     out.write(params_block, normals_block)              # (rows, w, P), (rows, w, 3)
    """

    def __init__(self, path: str | os.PathLike, width: int, height: int, metadata: dict,
                 inputs: tuple = ()):
        from appear_cli.io.tiff import TiffWriter

        self.info = parse_metadata(metadata, str(path))
        self.n_params = len(self.info.parameters)
        self._writer = TiffWriter(path, width, height, self.n_params + 3, np.float32,
                                  metadata=metadata, inputs=inputs)
        self.width = width

    def __enter__(self):
        self._writer.__enter__()
        return self

    def __exit__(self, *exc):
        return self._writer.__exit__(*exc)

    def write(self, params: np.ndarray, normals: np.ndarray) -> None:
        """Write the next row block.

        Parameters
        ----------
        params : array_like, shape (rows, width, P)
            The BRDF parameters, P of the description's parameters.
        normals : array_like, shape (rows, width, 3)
            The unit surface normals.

        Raises
        ------
        ValueError
            Blocks whose shapes do not fit each other or the description.
        """
        p = np.asarray(params, dtype=np.float32)
        n = np.asarray(normals, dtype=np.float32)
        if p.shape[-1] != self.n_params or n.shape[-1] != 3 or p.shape[:2] != n.shape[:2]:
            raise ValueError(f"blocks of shape {p.shape} and {n.shape} do not fit "
                             f"{self.n_params} parameters and a normal")
        self._writer.write(np.concatenate([p, n], axis=-1))


def write_appearance(path, params: np.ndarray, normals: np.ndarray, metadata: dict, inputs=()) -> None:
    """Write a whole (small) appearance image at once.

    Parameters
    ----------
    path : str or os.PathLike
        The output TIFF.
    params : array_like, shape (height, width, P)
        The BRDF parameters.
    normals : array_like, shape (height, width, 3)
        The unit surface normals.
    metadata : dict
        As :class:`AppearanceWriter`.
    inputs : tuple, optional
        As :class:`AppearanceWriter`.
    """
    params = np.asarray(params)
    with AppearanceWriter(path, params.shape[1], params.shape[0], metadata, inputs) as w:
        w.write(params, normals)


class AppearanceReader:
    """Read an appearance image: ``.info``, ``.height``, ``.width``, ``blocks(rows)``.

    Parameters
    ----------
    path : str or os.PathLike
        The appearance TIFF.

    Raises
    ------
    AppearError
        Not an appearance image, a channel count that differs from the description, or
        samples that are not float32.
    """

    def __init__(self, path: str | os.PathLike):
        from appear_cli.io.tiff import open_tiff

        self.path = str(path)
        self._cm = open_tiff(path)
        self._r = self._cm.__enter__()
        try:
            self.info = parse_metadata(self._r.metadata, self.path)
            if self._r.channels != len(self.info.channels):
                raise AppearError(f"image has {self._r.channels} samples per pixel, its description "
                                  f"names {len(self.info.channels)} channels", where=self.path)
            if np.dtype(self._r.dtype) != np.float32:
                raise AppearError(f"appearance images are float32, this one is {self._r.dtype}",
                                  where=self.path)
        except BaseException:
            self.close()
            raise
        self.height, self.width = self._r.height, self._r.width

    def blocks(self, rows: int = 256):
        """Yield ``(y0, params (h, w, P), normals (h, w, 3))`` as float32.

        Parameters
        ----------
        rows : int, optional
            Rows per block (the last block may be shorter).

        Yields
        ------
        tuple
            The first row's index, the parameters and the normals of the block.
        """
        P = len(self.info.parameters)
        for y0, block in self._r.blocks(rows=rows):
            yield y0, block[..., :P], block[..., P:P + 3]

    def read(self):
        """The whole image as ``(params, normals)`` (refused above the TIFF reader's cap)."""
        a = self._r.read()
        P = len(self.info.parameters)
        return a[..., :P], a[..., P:P + 3]

    def close(self):
        """Close the file."""
        self._cm.__exit__(None, None, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def open_appearance(path) -> AppearanceReader:
    """Open an appearance image for reading (a context manager).

    Parameters
    ----------
    path : str or os.PathLike
        The appearance TIFF.

    Returns
    -------
    AppearanceReader
        The open reader.
    """
    return AppearanceReader(path)
