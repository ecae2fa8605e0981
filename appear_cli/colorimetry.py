"""Colorimetry on arrays, thin over colour-science.

Conventions (``../shared/docs/GUIDE.md``):

* Reflectance is in [0, 1], shape ``(..., n_bands)`` on a :class:`Grid`.
* Tristimulus values come from ASTM E2022 weighting factors built from the 1 nm observer and
  illuminant, trimmed to the grid with ASTM E308, applied as one matrix product
  ``R @ W``. They are on the **Y = 100** scale (a perfect diffuser has Y = 100); divide by
  100 for the Y = 1 scale used inside profiles.
* CIELAB is relative to the perfect diffuser under the same illuminant and observer.

Everything here is a pure function of its arguments; the weighting matrices are memoised
by value (grid, illuminant values, observer), which is not observable state.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError

#: Observer keys accepted everywhere, mapped to colour-science's names.
OBSERVERS = {
    "2": "CIE 1931 2 Degree Standard Observer",
    "10": "CIE 1964 10 Degree Standard Observer",
}

#: The CIE 1964 standard deviate observer (CIE 80:1989): the 10 degree functions plus the
#: deviation functions of ``appear_cli/spectral/cie80_deviate_observer.csv``. Accepted by
#: ``weighting_matrix`` (the special metamerism index for a change of observer), not offered
#: as an ``--observer`` choice.
DEVIATE_OBSERVER = "10-deviate"

#: The evaluation illuminants of the seed (Article II) and GUIDE.md.
EVALUATION_ILLUMINANTS = ("D50", "D65", "A", "F11", "LED-V1")

#: Range on which ASTM E2022 weights are built (the 1 nm tables of colour-science).
_ASTM_START, _ASTM_END = 360, 780


@dataclass(frozen=True)
class Grid:
    """A wavelength grid ``start:stop:step`` in nm, both ends included.

    Parameters
    ----------
    start : float
        First wavelength, nm.
    stop : float
        Last wavelength, nm (``stop >= start``).
    step : float
        Interval, nm (> 0, dividing ``stop - start``).

    Raises
    ------
    AppearError
        A step that is not positive or does not divide the range.
    """

    start: float
    stop: float
    step: float

    def __post_init__(self):
        if not (self.step > 0 and self.stop >= self.start):
            raise AppearError(f"invalid wavelength grid {self.start}:{self.stop}:{self.step}")
        n = (self.stop - self.start) / self.step
        if abs(n - round(n)) > 1e-6:
            raise AppearError(
                f"wavelength grid {self.start}:{self.stop}:{self.step}: the step does not divide the range")

    @classmethod
    def parse(cls, text: str) -> "Grid":
        """Parse ``"380:730:10"`` (nm).

        Parameters
        ----------
        text : str
            ``START:STOP:STEP`` in nm.

        Returns
        -------
        Grid
            The grid.

        Raises
        ------
        AppearError
            Not three numbers, or an invalid grid.
        """
        try:
            start, stop, step = (float(p) for p in str(text).split(":"))
        except ValueError:
            raise AppearError(f"wavelength grid {text!r}: expected START:STOP:STEP in nm, e.g. 380:730:10")
        return cls(_tidy(start), _tidy(stop), _tidy(step))

    @classmethod
    def from_wavelengths(cls, wavelengths) -> "Grid":
        """The grid of evenly spaced ``wavelengths``.

        Parameters
        ----------
        wavelengths : array_like, shape (n,)
            Increasing, evenly spaced wavelengths in nm (at least two).

        Returns
        -------
        Grid
            The grid they lie on.

        Raises
        ------
        AppearError
            Fewer than two wavelengths, or not evenly spaced and increasing.
        """
        wl = np.asarray(wavelengths, dtype=float)
        if wl.ndim != 1 or wl.size < 2:
            raise AppearError("need at least two wavelengths to define a grid")
        steps = np.diff(wl)
        if not np.allclose(steps, steps[0], atol=1e-6) or steps[0] <= 0:
            raise AppearError("wavelengths are not evenly spaced and increasing")
        return cls(_tidy(wl[0]), _tidy(wl[-1]), _tidy(steps[0]))

    @property
    def n(self) -> int:
        """The number of wavelengths."""
        return int(round((self.stop - self.start) / self.step)) + 1

    @property
    def wavelengths(self) -> np.ndarray:
        """The wavelengths in nm, ``ndarray`` of shape ``(n,)``."""
        return self.start + self.step * np.arange(self.n, dtype=float)

    def __str__(self) -> str:
        return f"{_fmt(self.start)}:{_fmt(self.stop)}:{_fmt(self.step)}"


DEFAULT_GRID = Grid(380, 730, 10)


def _tidy(x: float):
    x = float(x)
    return int(x) if x.is_integer() else x


def _fmt(x) -> str:
    return str(_tidy(x))


@dataclass(frozen=True, eq=False)
class Illuminant:
    """A relative spectral power distribution at 1 nm on 360-780 nm.

    Parameters
    ----------
    name : str
        What the user gave: a CIE name or a file path.
    values : ndarray, shape (421,)
        Relative spectral power at 360, 361, ..., 780 nm.
    """

    name: str
    values: np.ndarray  # shape (421,), 360..780 nm at 1 nm

    @property
    def key(self) -> str:
        """A digest identifying the SPD by value (for memoisation and model files)."""
        return hashlib.sha256(np.ascontiguousarray(self.values, dtype="<f8").tobytes()).hexdigest()[:16]


def _canonical_illuminant_name(name: str) -> str:
    n = name.strip().upper().replace(" ", "")
    if n.startswith("F") and not n.startswith("FL") and n[1:].isdigit():
        n = "FL" + n[1:]
    if n.startswith("LED") and not n.startswith("LED-"):
        n = "LED-" + n[3:]
    return n


def get_illuminant(name_or_path: str | Illuminant) -> Illuminant:
    """An :class:`Illuminant` by CIE name (``D50``, ``F11`` = ``FL11``, ``LED-V1``, ...) or SPD file.

    Parameters
    ----------
    name_or_path : str or Illuminant
        A name of colour-science's ``SDS_ILLUMINANTS`` (case and spaces ignored), a path to an
        SPD file, or an :class:`Illuminant` (returned as it is).

    Returns
    -------
    Illuminant
        The SPD at 1 nm on 360-780 nm.

    Raises
    ------
    AppearError
        An unknown name, or an SPD file that is unreadable, has negative or non-finite powers
        or covers less than 380-730 nm.

    Notes
    -----
    An SPD file is CSV or whitespace text with two columns, wavelength (nm) and relative
    power; it is interpolated (linear) to 1 nm and must cover 380-730 nm at least; it is
    extended to 360-780 nm with its end values.
    """
    if isinstance(name_or_path, Illuminant):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in (".csv", ".txt", ".spd") or path.is_file() or path.is_dir():
        return _illuminant_from_file(path)
    return _illuminant_by_name(_canonical_illuminant_name(text), text)


@functools.lru_cache(maxsize=64)
def _illuminant_by_name(canonical: str, given: str) -> Illuminant:
    import colour

    table = {k.upper(): k for k in colour.SDS_ILLUMINANTS}
    if canonical not in table:
        raise AppearError(
            f"unknown illuminant {given!r}; known: D50, D65, A, C, E, F1-F12, LED-B1..LED-V2, "
            "or give an SPD file (wavelength, value)")
    sd = colour.SDS_ILLUMINANTS[table[canonical]]
    values = _to_1nm(np.asarray(sd.wavelengths, float), np.asarray(sd.values, float))
    return Illuminant(name=given if given.upper() != canonical else table[canonical], values=values)


def _illuminant_from_file(path: Path) -> Illuminant:
    from appear_cli.fileio import require_file

    require_file(path, "illuminant SPD file")
    rows = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        parts = [p for p in line.replace(",", " ").replace(";", " ").split()]
        if not parts or parts[0].startswith("#"):
            continue
        try:
            wl, v = float(parts[0]), float(parts[1])
        except (ValueError, IndexError):
            if not rows:  # header line
                continue
            raise AppearError("expected two numbers: wavelength and value", where=f"{path}:{lineno}")
        if not np.isfinite(v) or v < 0:
            raise AppearError(f"invalid spectral power {parts[1]!r}", where=f"{path}:{lineno}")
        rows.append((wl, v))
    if len(rows) < 2:
        raise AppearError("no spectral data found", where=str(path))
    arr = np.array(rows)
    order = np.argsort(arr[:, 0])
    wl, v = arr[order, 0], arr[order, 1]
    if wl[0] > 380 or wl[-1] < 730:
        raise AppearError(f"SPD covers {wl[0]:g}-{wl[-1]:g} nm; need at least 380-730 nm", where=str(path))
    return Illuminant(name=str(path), values=_to_1nm(wl, v))


def _to_1nm(wl: np.ndarray, v: np.ndarray) -> np.ndarray:
    grid = np.arange(_ASTM_START, _ASTM_END + 1, dtype=float)
    return np.interp(grid, wl, v)  # constant beyond the ends


def observer_name(observer: str | int) -> str:
    """The observer key of ``observer``: ``"2"``, ``"10"`` or ``"10-deviate"``.

    Parameters
    ----------
    observer : str or int
        ``2``, ``"10"``, ``"10 deg"``, ``"2°"`` or :data:`DEVIATE_OBSERVER`.

    Returns
    -------
    str
        A key of :data:`OBSERVERS`, or :data:`DEVIATE_OBSERVER`.

    Raises
    ------
    AppearError
        Another observer.
    """
    key = str(observer).strip().lower().replace("deg", "").replace("°", "").strip()
    if key == DEVIATE_OBSERVER:
        return key
    if key not in OBSERVERS:
        raise AppearError(f"unknown observer {observer!r}; use 2 (CIE 1931) or 10 (CIE 1964)")
    return key


@functools.lru_cache(maxsize=32)
def _cmfs_1nm(observer: str) -> np.ndarray:
    import colour

    grid = np.arange(_ASTM_START, _ASTM_END + 1, dtype=float)
    if observer == DEVIATE_OBSERVER:
        from appear_cli.spectral.deviate import deviation_functions

        wl, dev = deviation_functions()
        return _cmfs_1nm("10") + np.stack([np.interp(grid, wl, dev[:, i], 0.0, 0.0) for i in range(3)], axis=1)
    cmfs = colour.MSDS_CMFS[OBSERVERS[observer]]
    return np.stack([np.interp(grid, cmfs.wavelengths, cmfs.values[:, i]) for i in range(3)], axis=1)


def weighting_matrix(grid: Grid = DEFAULT_GRID, illuminant: str | Illuminant = "D50",
                     observer: str | int = "2") -> np.ndarray:
    """ASTM E2022 / E308 tristimulus weighting factors ``W`` of shape ``(grid.n, 3)``.

    Parameters
    ----------
    grid : Grid, optional
        The reflectances' wavelengths; within 360-780 nm, a whole number of nm apart.
    illuminant : str or Illuminant, optional
        The illuminant (:func:`get_illuminant`), D50 by default.
    observer : str or int, optional
        ``"2"`` (CIE 1931), ``"10"`` (CIE 1964) or ``"10-deviate"`` (CIE 80:1989).

    Returns
    -------
    ndarray, shape (grid.n, 3)
        ``reflectance @ W`` is XYZ on the **Y = 100** scale; ``W.sum(0)`` is the white point.

    Raises
    ------
    AppearError
        A grid outside 360-780 nm or with a step that is not a whole number of nm, an unknown
        illuminant or observer.

    Notes
    -----
    For 1, 5, 10 and 20 nm the matrix equals colour-science's
    ``sd_to_XYZ(method="ASTM E308")`` to rounding; other whole-nm steps use the E2022 weights
    for that interval trimmed with E308's end adjustment.
    """
    ill = get_illuminant(illuminant)
    obs = observer_name(observer)
    W = _weighting_matrix_cached(grid, ill.key, obs, ill.values.tobytes())
    return W.copy()


@functools.lru_cache(maxsize=128)
def _weighting_matrix_cached(grid: Grid, ill_key: str, observer: str, ill_bytes: bytes) -> np.ndarray:
    """The weights of ASTM E308 as colour-science computes them, as a matrix.

    For the intervals ASTM E308 covers (1, 5, 10, 20 nm) the matrix is the response of
    colour-science's ``sd_to_XYZ(method="ASTM E308")`` to each unit spectrum (the practice
    is linear in the reflectance: 1 and 5 nm integrate, 10 nm uses the E2022 weights, 20 nm
    interpolates to 10 nm first), so ``R @ W`` equals that function to rounding. Other whole-nm
    intervals use the E2022 weights for that interval trimmed with E308's end adjustment.
    """
    import colour
    from colour.colorimetry import (adjust_tristimulus_weighting_factors_ASTME308,
                                    tristimulus_weighting_factors_ASTME2022)

    step = grid.step
    if float(step) != int(step) or step < 1:
        raise AppearError(f"grid {grid}: the ASTM weighting needs a whole-nm step")
    if grid.start < _ASTM_START or grid.stop > _ASTM_END:
        raise AppearError(f"grid {grid}: must lie within {_ASTM_START}-{_ASTM_END} nm")
    step = int(step)
    wl1 = np.arange(_ASTM_START, _ASTM_END + 1, dtype=float)
    cmfs = colour.MultiSpectralDistributions(_cmfs_1nm(observer), wl1)
    ill = colour.SpectralDistribution(np.frombuffer(ill_bytes, dtype=float), wl1)
    if step in (1, 5, 10, 20):
        eye = np.eye(grid.n)
        wl = grid.wavelengths
        # colour-science reports its (expected) trimming of the unit spectra to the CMFs' range
        with colour.utilities.suppress_warnings(colour_runtime_warnings=True):
            W = np.array([colour.sd_to_XYZ(colour.SpectralDistribution(e, wl), cmfs, ill, method="ASTM E308")
                          for e in eye])
    else:
        lo = grid.start - step * int((grid.start - _ASTM_START) // step)
        hi = grid.stop + step * int((_ASTM_END - grid.stop) // step)
        shape_r = colour.SpectralShape(lo, hi, step)
        W = tristimulus_weighting_factors_ASTME2022(cmfs, ill, shape_r)
        W = adjust_tristimulus_weighting_factors_ASTME308(
            W, shape_r, colour.SpectralShape(grid.start, grid.stop, step))
    W = np.asarray(W, dtype=float)
    if W.shape != (grid.n, 3):
        # colour-science's E2022 table for some interval and range pairs (e.g. 400:700:100,
        # 400:700:50) has one row more than the range's wavelengths: no weights to trust
        raise AppearError(f"grid {grid}: no ASTM E2022/E308 weighting factors for a {step} nm interval "
                          f"over this range ({W.shape[0]} rows for {grid.n} wavelengths); use a step "
                          "of 1, 5, 10 or 20 nm")
    W.setflags(write=False)
    return W


def reflectance_to_xyz(reflectance, grid: Grid = DEFAULT_GRID, illuminant="D50", observer="2") -> np.ndarray:
    """XYZ (Y = 100 scale) of reflectances: one matrix product ``R @ W``.

    Parameters
    ----------
    reflectance : array_like, shape (..., grid.n)
        Reflectance factors in [0, 1].
    grid : Grid, optional
        Their wavelengths.
    illuminant : str or Illuminant, optional
        The illuminant, D50 by default.
    observer : str or int, optional
        ``"2"`` or ``"10"`` (degrees).

    Returns
    -------
    ndarray, shape (..., 3)
        CIE XYZ, Y = 100 for the perfect diffuser.

    Raises
    ------
    AppearError
        The last axis does not match the grid.
    """
    R = np.asarray(reflectance, dtype=float)
    if R.shape[-1] != grid.n:
        raise AppearError(f"reflectance has {R.shape[-1]} bands, grid {grid} has {grid.n}")
    return R @ weighting_matrix(grid, illuminant, observer)


def white_xyz(illuminant="D50", observer="2", grid: Grid = DEFAULT_GRID) -> np.ndarray:
    """XYZ of the perfect diffuser (Y = 100) under ``illuminant`` on ``grid``.

    Parameters
    ----------
    illuminant : str or Illuminant, optional
        The illuminant, D50 by default.
    observer : str or int, optional
        ``"2"`` or ``"10"`` (degrees).
    grid : Grid, optional
        The wavelength grid the weights are built on.

    Returns
    -------
    ndarray, shape (3,)
        The white point, Y = 100.
    """
    return weighting_matrix(grid, illuminant, observer).sum(axis=0)


def xyz_to_lab(xyz, white) -> np.ndarray:
    """CIELAB of ``xyz`` relative to ``white``.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ, on the scale of ``white`` (Y = 1 or Y = 100).
    white : array_like, shape (..., 3)
        The reference white on the same scale (broadcast against ``xyz``).

    Returns
    -------
    ndarray, shape (..., 3)
        CIE L*a*b*, L* = 100 for the white.
    """
    import colour

    xyz = np.asarray(xyz, dtype=float)
    white = np.asarray(white, dtype=float)
    return colour.XYZ_to_Lab(xyz / white[..., 1:2], colour.XYZ_to_xy(white))


def lab_to_xyz(lab, white) -> np.ndarray:
    """Inverse of :func:`xyz_to_lab`: XYZ on the scale of ``white``.

    Parameters
    ----------
    lab : array_like, shape (..., 3)
        CIE L*a*b*.
    white : array_like, shape (..., 3)
        The reference white (Y = 1 or Y = 100).

    Returns
    -------
    ndarray, shape (..., 3)
        CIE XYZ on the scale of ``white``.
    """
    import colour

    white = np.asarray(white, dtype=float)
    return colour.Lab_to_XYZ(np.asarray(lab, float), colour.XYZ_to_xy(white)) * white[..., 1:2]


_DELTA_E = {"de76": "CIE 1976", "deab": "CIE 1976", "de94": "CIE 1994", "de00": "CIE 2000"}


def delta_e(lab1, lab2, method: str = "de00") -> np.ndarray:
    """Colour difference of CIELAB arrays.

    Parameters
    ----------
    lab1, lab2 : array_like, shape (..., 3)
        CIE L*a*b* values to compare.
    method : str, optional
        ``"de76"`` / ``"deab"`` (CIE 1976), ``"de94"`` (CIE 1994, graphic arts) or ``"de00"``
        (CIEDE2000, the default).

    Returns
    -------
    ndarray, shape (...)
        The differences.

    Raises
    ------
    AppearError
        An unknown method.
    """
    import colour

    if method not in _DELTA_E:
        raise AppearError(f"unknown colour difference {method!r}; use one of {sorted(_DELTA_E)}")
    return np.asarray(colour.delta_E(np.asarray(lab1, float), np.asarray(lab2, float), method=_DELTA_E[method]))


def delta_e_xyz(xyz1, xyz2, white, method: str = "de00") -> np.ndarray:
    """Colour difference of two XYZ arrays relative to ``white``.

    Parameters
    ----------
    xyz1, xyz2 : array_like, shape (..., 3)
        CIE XYZ on the scale of ``white``.
    white : array_like, shape (3,)
        The reference white (Y = 1 or Y = 100).
    method : str, optional
        As :func:`delta_e`.

    Returns
    -------
    ndarray, shape (...)
        The differences.
    """
    return delta_e(xyz_to_lab(xyz1, white), xyz_to_lab(xyz2, white), method)


def bradford_matrix(src_white, dst_white) -> np.ndarray:
    """The linear Bradford chromatic adaptation matrix from ``src_white`` to ``dst_white``.

    Parameters
    ----------
    src_white : array_like, shape (3,)
        XYZ of the source white.
    dst_white : array_like, shape (3,)
        XYZ of the destination white, on the same scale.

    Returns
    -------
    ndarray, shape (3, 3)
        ``M`` with ``M @ src_white == dst_white``; apply as ``xyz @ M.T``.

    Notes
    -----
    Von Kries scaling in the Bradford cone space (ICC.1 Annex E):
    ``M = B^-1 diag(B w_dst / B w_src) B``. colour-science's
    ``matrix_chromatic_adaptation_VonKries(..., transform="Bradford")``; the one Bradford
    adaptation of the project (profiles' c2sp/s2cp, the soft proof's colour maps).
    """
    from colour.adaptation import matrix_chromatic_adaptation_VonKries

    return np.asarray(matrix_chromatic_adaptation_VonKries(np.asarray(src_white, float), np.asarray(dst_white, float),
                                                           transform="Bradford"), dtype=float)


def adapt_bradford(xyz, src_white, dst_white) -> np.ndarray:
    """``xyz`` Bradford-adapted from ``src_white`` to ``dst_white`` (:func:`bradford_matrix`).

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ under the source white.
    src_white, dst_white
        As :func:`bradford_matrix`.

    Returns
    -------
    corresponding : ndarray, shape (..., 3)
        XYZ under the destination white.
    """
    return np.asarray(xyz, float) @ bradford_matrix(src_white, dst_white).T


@functools.lru_cache(maxsize=32)
def _srgb_linear_matrix(white: tuple) -> np.ndarray:
    """``M`` with ``xyz @ M`` = linear sRGB of XYZ on the scale of ``white``, Bradford-adapted
    from ``white`` to D65: colour-science's ``XYZ_to_sRGB`` (without the encoding) of the basis
    vectors, scaled by ``1 / white_Y`` (the map is linear, so this is the same conversion as one
    call per pixel, with one BLAS product instead of two einsum passes)."""
    import colour

    w = np.asarray(white, dtype=float)
    m = colour.XYZ_to_sRGB(np.eye(3), illuminant=colour.XYZ_to_xy(w),
                           chromatic_adaptation_transform="Bradford", apply_cctf_encoding=False)
    m = np.ascontiguousarray(np.asarray(m, dtype=float) / w[1])
    m.flags.writeable = False
    return m


def srgb_linear_matrix(white) -> np.ndarray:
    """The matrix from XYZ on the scale of ``white`` to linear sRGB, Bradford-adapted to D65.

    Parameters
    ----------
    white : array_like, shape (3,)
        The white of the XYZ values (Y = 1 or Y = 100 scale), shown as the sRGB white.

    Returns
    -------
    ndarray, shape (3, 3)
        ``M`` with ``xyz @ M`` the linear (not yet encoded) sRGB of ``xyz``: colour-science's
        ``XYZ_to_sRGB`` of the basis vectors without the encoding, over ``white_Y``; cached and
        read-only. The previews (:func:`xyz_to_srgb`) and the viewer page use it.
    """
    return _srgb_linear_matrix(tuple(float(v) for v in np.asarray(white, dtype=float).ravel()))


def xyz_to_srgb(xyz, white, clip: bool = True):
    """Encoded sRGB in [0, 1] of ``xyz``, Bradford-adapted from ``white`` to D65.

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ on the scale of ``white``.
    white : array_like, shape (3,)
        The white of ``xyz`` (Y = 1 or Y = 100), shown as sRGB white.
    clip : bool, optional
        Clip the result to [0, 1].

    Returns
    -------
    rgb : ndarray, shape (..., 3)
        Encoded sRGB (IEC 61966-2-1).
    clipped_fraction : float
        The fraction of pixels with any channel outside [0, 1] before clipping.
    """
    from colour.models import eotf_inverse_sRGB

    xyz = np.asarray(xyz, dtype=float)
    white = np.asarray(white, dtype=float)
    rgb = eotf_inverse_sRGB(xyz @ srgb_linear_matrix(white))
    out = (rgb < 0) | (rgb > 1)
    frac = float(out.any(axis=-1).mean()) if rgb.size else 0.0
    if clip:
        rgb = np.clip(rgb, 0.0, 1.0)
    return rgb, frac


#: Cells of the 8-bit sRGB encoder's table over [0, 1]: a power of two (the cell of ``v`` is
#: ``floor(v * SRGB8_CELLS)``, exact), fine enough that no cell holds two code thresholds (the
#: steepest part of the curve, 12.92 x 255 codes per unit below 0.0031308, puts them 3.0e-4 apart;
#: a cell is 1.2e-4 wide).
SRGB8_CELLS = 8192


@dataclass(frozen=True, eq=False)
class Srgb8Table:
    """The 8-bit sRGB encoding as a step function: thresholds of colour-science's curve.

    ``code(v) = rint(clip(eotf_inverse_sRGB(v), 0, 1) * 255)`` (IEC 61966-2-1) changes value at
    255 linear values ``thresholds[c - 1]`` (the smallest float64 with ``code >= c``, found by
    bisection over float64 bit patterns on colour-science's own function, then checked over
    64 neighbouring floats each). Per cell of :data:`SRGB8_CELLS` over [0, 1]: the code at its
    start (``base``) and the one threshold inside it, if any (``inner``, else +inf): a value's
    code is ``base[k] + (v >= inner[k])``, the same byte as the formula.

    Parameters
    ----------
    thresholds : ndarray, shape (255,)
        float64, increasing.
    top : float
        The largest value whose encoding is at most 1 (above it a pixel counts as clipped).
    base : ndarray, shape (SRGB8_CELLS + 1,)
        uint8: the code at each cell's start.
    inner : ndarray, shape (SRGB8_CELLS + 1,)
        float64: the threshold inside each cell, +inf where none.
    """

    thresholds: np.ndarray
    top: float
    base: np.ndarray
    inner: np.ndarray


def _srgb8_codes(v: np.ndarray) -> np.ndarray:
    """The reference formula: colour-science's sRGB encoding, clipped, to 8-bit codes."""
    from colour.models import eotf_inverse_sRGB

    return np.rint(np.clip(eotf_inverse_sRGB(v), 0.0, 1.0) * 255.0)


def _bisect_floats(pred, lo: float, hi: float, n: int) -> np.ndarray:
    """For ``n`` monotone predicates (``pred(v) -> (n,) bool``, False at ``lo``, True at ``hi``,
    both >= 0): the smallest float64 where each turns True (non-negative floats are ordered as
    their bit patterns)."""
    a = np.full(n, np.float64(lo)).view(np.int64)
    b = np.full(n, np.float64(hi)).view(np.int64)
    while np.any(b - a > 1):
        mid = a + (b - a) // 2
        ok = pred(mid.view(np.float64))
        b = np.where(ok, mid, b)
        a = np.where(ok, a, mid)
    return b.view(np.float64)


@functools.lru_cache(maxsize=1)
def srgb8_table() -> Srgb8Table:
    """The :class:`Srgb8Table` (built once, about 2 ms).

    Returns
    -------
    Srgb8Table

    Raises
    ------
    RuntimeError
        If colour-science's curve were not monotone near a threshold (the table would not give
        the formula's bytes there); :func:`encode_srgb8` then uses the formula.
    """
    from colour.models import eotf_inverse_sRGB

    c = np.arange(1, 256, dtype=np.float64)
    t = _bisect_floats(lambda v: _srgb8_codes(v) >= c, 0.0, 1.0, 255)
    top = float(_bisect_floats(lambda v: eotf_inverse_sRGB(v) > 1.0, 0.0, 2.0, 1)[0])
    top = float(np.nextafter(top, -np.inf))
    steps = np.arange(-64, 65)
    near = (t.view(np.int64)[:, None] + steps[None, :]).view(np.float64)
    want = np.where(steps[None, :] < 0, c[:, None] - 1, c[:, None])
    got = _srgb8_codes(near)
    if not (np.all(got[:, steps < 0] <= want[:, steps < 0]) and np.all(got[:, steps >= 0] >= want[:, steps >= 0])):
        raise RuntimeError("colour-science's sRGB curve is not monotone near an 8-bit threshold")
    edges = np.arange(SRGB8_CELLS + 1, dtype=np.float64) / SRGB8_CELLS
    at_start = np.searchsorted(t, edges, side="right")          # thresholds <= each cell's start
    before_end = np.searchsorted(t, edges + 1.0 / SRGB8_CELLS, side="left")
    if np.any(before_end[:-1] - at_start[:-1] > 1):
        raise RuntimeError("an sRGB 8-bit table cell holds two thresholds")
    inner = np.where(before_end > at_start, t[np.minimum(at_start, 254)], np.inf)
    inner[-1] = np.inf
    base = at_start.astype(np.uint8)
    for a in (t, base, inner):
        a.flags.writeable = False
    return Srgb8Table(t, top, base, inner)


def encode_srgb8(linear: np.ndarray) -> tuple:
    """8-bit sRGB codes of linear sRGB and the pixels clipped, by :func:`srgb8_table`.

    Byte for byte ``rint(clip(eotf_inverse_sRGB(linear), 0, 1) * 255)`` (colour-science's
    curve; NaN gives 0 as the formula's cast does) without a power per value: a table lookup
    (the soft proof's preview 140 -> 28 ms per 512k pixels, the matrix product included).

    Parameters
    ----------
    linear : ndarray, shape (..., 3)
        Linear sRGB, float64; overwritten (clipped to [0, 1] in place).

    Returns
    -------
    rgb8 : ndarray, shape (..., 3)
        uint8.
    clipped_fraction : float
        The fraction of pixels with any channel whose encoded value is outside [0, 1].
    """
    try:
        tab = srgb8_table()
    except RuntimeError:  # pragma: no cover - a curve that is not monotone: the formula
        tab = None
    flags = (linear < 0) | (linear > (1.0 if tab is None else tab.top))
    pixels = flags[..., 0] | flags[..., 1] | flags[..., 2]  # 13x faster than any(axis=-1)
    frac = np.count_nonzero(pixels) / pixels.size if pixels.size else 0.0
    if tab is None:  # pragma: no cover
        with np.errstate(invalid="ignore"):
            return _srgb8_codes(linear).astype(np.uint8), frac
    np.clip(linear, 0.0, 1.0, out=linear)
    cell = np.multiply(linear, SRGB8_CELLS)
    with np.errstate(invalid="ignore"):  # NaN: any index, clipped into the table; its code is 0
        k = cell.astype(np.intp)
    codes = np.take(tab.base, k, mode="clip")
    codes += np.greater_equal(linear, np.take(tab.inner, k, mode="clip"))
    return codes, frac


def xyz_to_srgb8(xyz, white) -> tuple:
    """8-bit sRGB of ``xyz`` (adapted from ``white`` to D65) and the fraction of pixels clipped.

    The bytes of ``rint(xyz_to_srgb(xyz, white)[0] * 255)`` (:func:`xyz_to_srgb`,
    :func:`encode_srgb8`).

    Parameters
    ----------
    xyz : array_like, shape (..., 3)
        CIE XYZ on the scale of ``white``.
    white : array_like, shape (3,)
        The white of ``xyz``.

    Returns
    -------
    tuple
        ``(rgb8 (..., 3) uint8, clipped fraction)``.
    """
    xyz = np.asarray(xyz, dtype=float)
    return encode_srgb8(xyz @ srgb_linear_matrix(np.asarray(white, dtype=float)))
