"""The appearance image from colour + relief (AIB path, seed 3.1.4, Fig. 3.1).

Streamed by row blocks: normals (a height map with a one-row halo, or a normal map), their
slope angles ``acos(N_z)``, the AIB step per pixel, written to an appearance TIFF
(:mod:`appear_cli.io.appearance`), and optionally the normals as a normal map.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.softproof.png import PngWriter
from appear_cli.softproof.sources import DEFAULT_ROWS, ColourSource, HeightSource, check_same_size


@dataclass(frozen=True)
class AppearanceSummary:
    """What :func:`build_appearance` did: sizes, slope statistics, the output path.

    Parameters
    ----------
    path : str or None
        The appearance TIFF written (None for a stream without a file).
    width, height : int
        Image size, pixels.
    model : str
        Name of the BRDF model.
    parameters : tuple of str
        The model's parameter names.
    slope_min, slope_max, slope_mean : float
        Slope angles over the image, degrees.
    aib_evaluations : int
        Distinct values the AIB evaluated.
    """

    path: str | None
    width: int
    height: int
    model: str
    parameters: tuple
    slope_min: float
    slope_max: float
    slope_mean: float
    aib_evaluations: int

    def to_dict(self) -> dict:
        """The fields as a JSON-ready dict (tuples as lists)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def surface_normals(surface, scale: float | None, rows: int = DEFAULT_ROWS):
    """Yield ``(y0, normals (h, w, 3) float32)`` from a height or normal source, streamed.

    A height map needs ``scale = height_unit / pixel_pitch``; its normals are computed with a
    one-row halo (:func:`appear_cli.softproof.normals.normals_from_blocks`).

    Parameters
    ----------
    surface : HeightSource or NormalSource
        The relief.
    scale : float or None
        ``height_unit / pixel_pitch`` for a height map (:func:`~appear_cli.softproof.normals.height_scale`).
    rows : int, optional
        Rows per block.

    Yields
    ------
    tuple
        ``(y0, normals)``: the block's first row and its unit normals.

    Raises
    ------
    AppearError
        A height map without ``scale``.
    """
    from appear_cli.softproof.normals import normals_from_blocks

    if isinstance(surface, HeightSource):
        if scale is None:
            raise AppearError("a height map needs the pixel pitch and the height unit "
                              "(--pitch, --height-unit)", where=surface.path)
        blocks = ((y0, surface.rows(y0, min(y0 + rows, surface.height)))
                  for y0 in range(0, surface.height, rows))
        yield from normals_from_blocks(blocks, scale, where=surface.path)
    else:
        for y0 in range(0, surface.height, rows):
            yield y0, surface.rows(y0, min(y0 + rows, surface.height))


class StreamedAppearance:
    """The appearance image as a stream of blocks, computed as they are read (seed 3.1.4, Fig. 3.1).

    Without a file: what :class:`appear_cli.io.appearance.AppearanceReader` gives
    for the TIFF that :func:`build_appearance` would write (``info``, ``width``, ``height``,
    ``blocks()`` of float32 ``(y0, params (h, w, P), normals (h, w, 3))``, the same values to
    the bit), so that rendering can start on the first block while the next is built.

    Per pixel: the normal (from the height map, or the normal map), its slope angle
    ``acos(N_z)``, then ``aib(xyz_Y1 (n, 3), slope_deg (n,)) -> params (n, P)``: the AIB
    step (slope-adjusted XYZ, then interpolated BRDF parameters), see :class:`AIB`.
    ``normals_out`` also writes the normals as a normal map (16-bit TIFF streamed, or 8-bit
    PNG) in ``normals_convention``. :meth:`blocks` runs once; :meth:`summary` then reports.

    Parameters
    ----------
    colour : ColourSource
        The flat colour map (XYZ, Y = 1 scale).
    surface : HeightSource or NormalSource
        The relief, the colour map's size.
    aib : AIB or AIBTable
        The AIB step (:class:`appear_cli.softproof.aib.AIB`).
    scale : float or None, optional
        As :func:`surface_normals`.
    rows : int, optional
        Rows per block.
    inputs : tuple of str, optional
        Input paths, which no output may overwrite.
    extra_metadata : dict or None, optional
        Further appearance metadata (:func:`appear_cli.io.appearance.appearance_metadata`).
    normals_out : path or None, optional
        Where the normals are written as a normal map (``.tif`` or ``.png``).
    normals_convention : {"opengl", "directx"}, optional
        The written normal map's y axis.
    path : path or None, optional
        The file this stream stands for, for messages and the summary.

    Raises
    ------
    AppearError
        Colour and relief of different sizes, or a normal-map output of another type.
    """

    def __init__(self, colour: ColourSource, surface, aib, scale: float | None = None,
                 rows: int = DEFAULT_ROWS, inputs: tuple = (), extra_metadata: dict | None = None,
                 normals_out=None, normals_convention: str = "opengl", path=None):
        from appear_cli.io.appearance import appearance_metadata, parse_metadata

        check_same_size(colour, surface)
        self.colour, self.surface, self.aib, self.scale = colour, surface, aib, scale
        self.rows, self.inputs, self.path = rows, inputs, path
        self.width, self.height = colour.width, colour.height
        self.metadata = appearance_metadata(aib.model.name, aib.model.parameters, aib.white,
                                            aib.illuminant, **(extra_metadata or {}))
        self.info = parse_metadata(self.metadata, str(path))
        self._normals = _NormalMapOut(normals_out, colour.width, colour.height,
                                      normals_convention, inputs)
        self._stats = None

    def blocks(self, rows: int | None = None):
        """Yield ``(y0, params, normals)`` float32 blocks of ``self.rows`` rows, top to bottom.

        Parameters
        ----------
        rows : int or None, optional
            Accepted for the reader's interface; the build's block size is kept.

        Yields
        ------
        tuple
            ``(y0, params (h, w, P), normals (h, w, 3))``, float32.

        Raises
        ------
        RuntimeError
            A second reading.
        """
        from appear_cli.iccmax.cmm.stream import prefetched
        from appear_cli.softproof.normals import slope_angle

        if self._stats is not None:
            raise RuntimeError("a streamed appearance image is read once")
        s_min, s_max, s_sum, n = np.inf, -np.inf, 0.0, 0
        self._stats = (s_min, s_max, s_sum, n)

        def per_block():  # what does not depend on the blocks before: computed ahead
            for y0, normals in surface_normals(self.surface, self.scale, self.rows):
                xyz = self.colour.rows(y0, y0 + normals.shape[0])
                slope = slope_angle(normals)
                yield (y0, normals, xyz, slope,
                       (float(slope.min()), float(slope.max()), float(slope.sum()), slope.size))

        with self._normals:
            # the AIB runs here, in order (its memo of distinct colours); reading, normals and
            # slopes of the next blocks meanwhile on their own thread
            for y0, normals, xyz, slope, (lo, hi, total, size) in prefetched(per_block(), depth=1):
                h = normals.shape[0]
                params = self.aib(xyz.reshape(-1, 3), slope.reshape(-1)).reshape(h, self.width, -1)
                self._normals.write(y0, normals)
                s_min, s_max = min(s_min, lo), max(s_max, hi)
                s_sum += total
                n += size
                self._stats = (s_min, s_max, s_sum, n)
                yield y0, params.astype(np.float32), np.asarray(normals, dtype=np.float32)

    def summary(self) -> AppearanceSummary:
        """Sizes and slope statistics of the blocks read (all of them, once read to the end)."""
        s_min, s_max, s_sum, n = self._stats or (np.inf, -np.inf, 0.0, 0)
        return AppearanceSummary(None if self.path is None else str(self.path), self.width,
                                 self.height, self.aib.model.name, tuple(self.aib.model.parameters),
                                 s_min, s_max, s_sum / max(n, 1), self.aib.distinct_evaluated)


def build_appearance(colour: ColourSource, surface, out_path, aib, scale: float | None = None,
                     rows: int = DEFAULT_ROWS, inputs: tuple = (), quiet: bool = True,
                     extra_metadata: dict | None = None, normals_out=None,
                     normals_convention: str = "opengl") -> AppearanceSummary:
    """Stream colour and relief maps into an appearance TIFF (seed 3.1.4, Fig. 3.1).

    The blocks of :class:`StreamedAppearance` written by
    :class:`appear_cli.io.appearance.AppearanceWriter`.

    Parameters
    ----------
    colour, surface
        As :class:`StreamedAppearance`.
    out_path : path
        The appearance TIFF.
    aib, scale, rows, inputs
        As :class:`StreamedAppearance`.
    quiet : bool, optional
        No progress on stderr.
    extra_metadata, normals_out, normals_convention
        As :class:`StreamedAppearance`.

    Returns
    -------
    AppearanceSummary
    """
    from appear_cli.io.appearance import AppearanceWriter
    from appear_cli.progress import Progress

    src = StreamedAppearance(colour, surface, aib, scale, rows, inputs, extra_metadata,
                             normals_out, normals_convention, path=out_path)
    with Progress("appearance image (rows)", total=colour.height, quiet=quiet) as prog, \
            AppearanceWriter(out_path, colour.width, colour.height, src.metadata, inputs=inputs) as out:
        with contextlib.closing(src.blocks()) as blocks:
            for _, params, normals in blocks:
                out.write(params, normals)
            prog.advance(params.shape[0])
    return src.summary()


class _NormalMapOut:
    """Optional normal-map output: 16-bit TIFF written block by block, or an 8-bit PNG."""

    def __init__(self, path, width, height, convention, inputs):
        from appear_cli.softproof.normals import convention_sign

        convention_sign(convention)
        self.path, self.convention, self.inputs = path, convention, inputs
        self._tiff = self._png = None
        if path is None:
            return
        suffix = Path(path).suffix.lower()
        if suffix in (".tif", ".tiff"):
            from appear_cli.io.tiff import TiffWriter

            self._tiff = TiffWriter(path, width, height, 3, np.uint16, inputs=inputs,
                                    metadata={"format": "appear-normal-map", "convention": convention})
        elif suffix == ".png":
            self._png = PngWriter(path, width, height, inputs)
        else:
            raise AppearError("a normal map is written as .tif (16-bit) or .png (8-bit)", where=str(path))

    def __enter__(self):
        for w in (self._tiff, self._png):
            if w is not None:
                w.__enter__()
        return self

    def write(self, y0, normals):
        from appear_cli.softproof.normals import encode_normal_map

        if self._tiff is not None:
            self._tiff.write(encode_normal_map(normals, np.uint16, self.convention))
        elif self._png is not None:
            self._png.write(encode_normal_map(normals, np.uint8, self.convention))

    def __exit__(self, *exc):
        for w in (self._tiff, self._png):
            if w is not None:
                return w.__exit__(*exc)
        return False
