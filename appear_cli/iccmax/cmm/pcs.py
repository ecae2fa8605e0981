"""Profile connection space: encodings, connection conditions and PCS conversion steps.

This module holds what happens *between* the profiles of a chain, following the ICC
reference CMM (DemoIccMAX IccCmm.cpp, IccPcc.cpp) so that chains compute what the
reference computes:

* value encodings of colour data (:func:`to_internal`, :func:`from_internal`, both reading
  the one table :data:`ENCODINGS`, forwards and backwards): the CMM works on an internal
  encoding where Lab is L/100, (a+128)/255, (b+128)/255 and XYZ is scaled by 32768/65535
  (the "XYZ PCS encoding step"); device values are unit floats and are clipped to [0, 1]
  on the way in;
* profile connection conditions (:class:`ConnectionConditions`): the illuminant and
  observer of a profile's ``svcn`` tag (the seed's Article VI spectralViewingConditions),
  its custom PCC conversions ``c2sp`` / ``s2cp`` (to and from the standard D50 / 2 degree
  PCS), the normalised illuminant white used for Lab, and the media white;
* PCS steps (:class:`Steps`): scale, offset, matrix, Lab <-> XYZ, spectral resampling,
  reflectance to XYZ, MCS channel routing, custom-PCC element chains; simplified the way
  the reference does (a Lab -> XYZ -> Lab round trip with the same white disappears).

The Lab <-> XYZ formulas are the reference's own (``icLabtoXYZ`` clips f(Y) below 16/116 to
zero, which colour-science does not), so they are written out here rather than taken from
:mod:`appear_cli.colorimetry`; elsewhere use that module.

All arrays are ``(N, channels)`` float64.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError
from appear_cli.iccmax.float16 import round_f16
from appear_cli.iccmax.float32 import cbrtf, cubeth, icubeth  # noqa: F401 (cbrtf: public here too)
from appear_cli.io.colourdata import space_channels

#: The reference's D50 white (icD50XYZ, float32 values).
D50 = np.array(PCS_WHITE, dtype=np.float32).astype(np.float64)

XYZ_TO_INTERNAL = 32768.0 / 65535.0
XYZ_FROM_INTERNAL = 65535.0 / 32768.0

_SPECTRAL_PREFIXES = ("rs", "ts", "es", "bs", "sm")


# --------------------------------------------------------------------------- spaces


def is_pcs(space: str) -> bool:
    """'XYZ ' or 'Lab ' (colorimetric PCS) or a spectral PCS signature.

    Parameters
    ----------
    space : str
        A colour space signature.

    Returns
    -------
    bool
        Whether ``space`` is a PCS.
    """
    return space in ("XYZ ", "Lab ") or is_spectral(space)


def is_colorimetric(space: str) -> bool:
    """Whether ``space`` is a colorimetric PCS, 'XYZ ' or 'Lab '.

    Parameters
    ----------
    space : str
        The signature ('XYZ ', 'Lab ', 'RGB ', ...).

    Returns
    -------
    bool
        True for 'XYZ ' and 'Lab ' only.
    """
    return space in ("XYZ ", "Lab ")


def is_spectral(space: str) -> bool:
    """Whether ``space`` is a spectral PCS signature (reflectance, transmittance, radiance, ...).

    Parameters
    ----------
    space : str
        The signature (``rs0024``, ``ts0021``, ``es0024``, ...).

    Returns
    -------
    bool
        True for a six-character spectral PCS signature.
    """
    return len(space) == 6 and space[:2] in _SPECTRAL_PREFIXES


def f32(x):
    """Round to float32 and back (the reference computes in float32).

    Parameters
    ----------
    x : array_like
        Numbers of any shape and dtype.

    Returns
    -------
    numpy.ndarray
        float64 holding float32 values, nearest-even rounded.
    """
    return np.asarray(x, dtype=np.float32).astype(np.float64)


# --------------------------------------------------------------------------- encodings

def lab_to_internal(lab):
    """icLabToPcs: L/100, (a+128)/255, (b+128)/255 (float32 results, as the reference).

    Parameters
    ----------
    lab : array_like
        (..., 3) CIELAB in real units.

    Returns
    -------
    numpy.ndarray
        (..., 3) internal Lab.
    """
    lab = f32(lab)
    return f32(np.stack([lab[..., 0] / 100.0, (lab[..., 1] + 128.0) / 255.0,
                         (lab[..., 2] + 128.0) / 255.0], axis=-1))


def lab_from_internal(v):
    """icLabFromPcs: internal Lab to real units (float32 results).

    Parameters
    ----------
    v : array_like
        (..., 3) internal Lab.

    Returns
    -------
    numpy.ndarray
        (..., 3) CIELAB in real units.
    """
    v = f32(v)
    return f32(np.stack([v[..., 0] * 100.0, v[..., 1] * 255.0 - 128.0,
                         v[..., 2] * 255.0 - 128.0], axis=-1))


def xyz_to_internal(x):
    """icXyzToPcs: x 32768/65535 in double, rounded to float32.

    Parameters
    ----------
    x : array_like
        XYZ, Y = 1.

    Returns
    -------
    numpy.ndarray
        Internal XYZ.
    """
    return f32(f32(x) * 32768.0 / 65535.0)


def xyz_from_internal(x):
    """icXyzFromPcs: x 65535/32768 in double, rounded to float32.

    Parameters
    ----------
    x : array_like
        Internal XYZ.

    Returns
    -------
    numpy.ndarray
        XYZ, Y = 1.
    """
    return f32(f32(x) * 65535.0 / 32768.0)


def _round_offset(x):
    """floor(x + 0.5): the reference's rounding to an integer (icFtoU8, icFtoU16, icDtoUSF)."""
    return np.floor(x + 0.5)


class _Op:
    """One operation of an encoding, between the data side and the internal side.

    ``forward(x, space, clip)`` goes towards the internal encoding, ``inverse(x, space, clip)``
    back: ``x`` the (..., channels) values, ``space`` the data's colour space signature and
    ``clip`` whether the caller asked for clipping; both return the new values. An encoding
    (:data:`ENCODINGS`) is a tuple of operations written from the data side to the internal
    side; :func:`to_internal` runs them in order with ``forward`` and :func:`from_internal` in
    reverse order with ``inverse``, so that one table serves both directions.
    """


@dataclass(frozen=True)
class _Pcs(_Op):
    """The PCS encoding step (icLabToPcs / icXyzToPcs and back), in float32 as the reference.

    ``both=False``: only on the way out; the way in takes the data's values as internal ones
    (the reference's 16-bit XYZ: icUSFtoD without icXyzToPcs, but icXyzFromPcs before icDtoUSF).

    Parameters
    ----------
    to_pcs, from_pcs
        :func:`lab_to_internal` and :func:`lab_from_internal`, or the XYZ pair.
    both : bool
        Whether the way in encodes too.
    """

    to_pcs: object
    from_pcs: object
    both: bool = True

    def forward(self, x, space, clip):
        return self.to_pcs(x) if self.both else x

    def inverse(self, x, space, clip):
        return self.from_pcs(x)


@dataclass(frozen=True)
class _Scale(_Op):
    """Data = internal x ``scale`` in the data's own float type (percent, unit float, float).

    Parameters
    ----------
    scale : float
        100 for percent, 1 for the float encodings (no arithmetic then).
    clip_in, clip_out : bool
        Whether ``clip=True`` clips to [0, 1] on the way in (after dividing) and on the way
        out (before multiplying): icEncodeFloat clips only on the way in.
    """

    scale: float = 1.0
    clip_in: bool = True
    clip_out: bool = True

    def forward(self, x, space, clip):
        if self.scale != 1.0:
            x = x / self.scale
        return np.clip(x, 0.0, 1.0) if clip and self.clip_in else x

    def inverse(self, x, space, clip):
        if clip and self.clip_out:
            x = np.clip(x, 0, 1)
        return x * self.scale if self.scale != 1.0 else x


@dataclass(frozen=True)
class _Integers(_Op):
    """Data = round(internal x ``levels``), the 8- and 16-bit encodings (icFtoU8, icFtoU16).

    The way out always clips to [0, ``top``] and rounds half up (``floor(v + 0.5)``); the way
    in divides by ``levels``, after flooring and clipping to [0, ``levels``] when ``whole``
    (the reference's cast to an unsigned integer type).

    Parameters
    ----------
    levels : float
        255, 65535 or 32768 (u1Fixed15 XYZ).
    whole : bool
        Floor and clip on the way in (device data); PCS data are divided as given.
    top : float
        The largest internal value written.
    """

    levels: float
    whole: bool = True
    top: float = 1.0

    def forward(self, x, space, clip):
        if self.whole:
            x = np.clip(np.floor(x), 0, self.levels)
        return x / self.levels

    def inverse(self, x, space, clip):
        return _round_offset(np.clip(x, 0, self.top) * self.levels)


class _LabBytes(_Op):
    """8-bit CIELAB: L x 255 / 100 and a, b + 128 (icU8toF, icU8toAB; icABtoU8 clips a, b).

    The way in takes the values as given (not floored); the way out rounds half up.
    """

    def forward(self, x, space, clip):
        return np.stack([x[..., 0] / 255.0 * 100.0, x[..., 1] - 128.0, x[..., 2] - 128.0],
                        axis=-1)

    def inverse(self, x, space, clip):
        return np.stack([_round_offset(x[..., 0] / 100.0 * 255.0),
                         _round_offset(np.clip(x[..., 1] + 128.0, 0, 255)),
                         _round_offset(np.clip(x[..., 2] + 128.0, 0, 255))], axis=-1)


class _DeviceValue(_Op):
    """icEncodeValue of device data: three channels read as CIELAB; written back as CIELAB
    from a CLR, 'nc' or device-Lab space of three channels, as XYZ (x 65535/32768, in the
    data's float type) from a device-XYZ space, else as they are."""

    def forward(self, x, space, clip):
        return lab_to_internal(x) if x.shape[-1] == 3 else x

    def inverse(self, x, space, clip):
        if space == "XYZ ":
            return x * XYZ_FROM_INTERNAL
        labish = space.endswith("CLR") or space.startswith("nc") or space == "Lab "
        return lab_from_internal(x) if x.shape[-1] == 3 and labish else x


_LAB = _Pcs(lab_to_internal, lab_from_internal)
_XYZ = _Pcs(xyz_to_internal, xyz_from_internal)
_XYZ_OUT = _Pcs(xyz_to_internal, xyz_from_internal, both=False)
_BYTES, _WORDS = _Integers(255.0), _Integers(65535.0)

#: The encodings of CIccCmm::ToInternalEncoding / FromInternalEncoding, as operations from
#: the data side to the internal side (:class:`_Op`), for PCS Lab, PCS XYZ and device data
#: (every other space, and 'Lab ' / 'XYZ ' as a profile's data space). The PCS steps compute
#: in float32 (the reference's icFloatNumber); scaling and rounding keep the data's own
#: float type (float64 unless float32 was given).
ENCODINGS = {
    "Lab": {
        "icEncodeValue": (_LAB,),
        "icEncodeFloat": (),
        "icEncodeUnitFloat": (),
        "icEncode8Bit": (_LabBytes(), _LAB),
        "icEncode16Bit": (_Integers(65535.0, whole=False),),
    },
    "XYZ": {
        "icEncodeValue": (_XYZ,),
        "icEncodeFloat": (_XYZ,),
        "icEncodeUnitFloat": (_XYZ,),
        "icEncodePercent": (_Scale(100.0, clip_in=False, clip_out=False), _XYZ),
        "icEncode16Bit": (_Integers(32768.0, whole=False, top=XYZ_FROM_INTERNAL),
                          _XYZ_OUT),
    },
    "device": {
        "icEncodeValue": (_DeviceValue(),),
        "icEncodePercent": (_Scale(100.0),),
        "icEncodeFloat": (_Scale(clip_out=False),),
        "icEncodeUnitFloat": (_Scale(),),
        "icEncode8Bit": (_BYTES,),
        "icEncode16Bit": (_WORDS,),
        "icEncode16BitV2": (_WORDS,),
    },
}
ENCODINGS["XYZ"]["icEncode16BitV2"] = ENCODINGS["XYZ"]["icEncode16Bit"]

#: Encodings the reference writes but does not read: (family, encoding).
_WRITE_ONLY = {("Lab", "icEncodeUnitFloat"), ("XYZ", "icEncodeUnitFloat")}


def _encoding(space: str, encoding: str, device: bool, reading: bool):
    """The operations of ``encoding`` for ``space`` (:data:`ENCODINGS`), or AppearError."""
    family = space.strip() if space in ("Lab ", "XYZ ") and not device else "device"
    ops = ENCODINGS[family].get(encoding)
    if ops is None or (reading and (family, encoding) in _WRITE_ONLY):
        if family == "device":
            raise AppearError(f"unknown encoding {encoding}")
        raise AppearError(f"encoding {encoding} is not available for {family} data")
    return ops


def to_internal(space: str, encoding: str, values, clip: bool = True,
                device: bool = False) -> np.ndarray:
    """Colour data as written -> the CMM's internal encoding (reference ToInternalEncoding).

    The operations of :data:`ENCODINGS` in order, each one's ``forward``.

    Parameters
    ----------
    space : str
        The data's colour space signature.
    encoding : str
        The reference's encoding (``icEncodeValue``, ``icEncodeFloat``, ``icEncodePercent``,
        ``icEncode8Bit``, ``icEncode16Bit``, ...).
    values : array_like
        (..., channels) values.
    clip : bool
        Clip device values to the unit range.
    device : bool
        Treat 'XYZ ' / 'Lab ' data as device values (the data space of a profile whose
        colour space is a PCS), which are not PCS-encoded.

    Returns
    -------
    numpy.ndarray
        The values in the internal encoding.

    Raises
    ------
    AppearError
        A channel count that is not the space's, an encoding the space does not have.
    """
    x = np.asarray(values)
    if x.dtype not in (np.float32, np.float64):
        x = x.astype(np.float64)
    n = space_channels(space)
    if x.shape[-1] != n:
        raise AppearError(f"{x.shape[-1]} channels given, {space!r} has {n}")
    for op in _encoding(space, encoding, device, reading=True):
        x = op.forward(x, space, clip)
    return x


def from_internal(space: str, encoding: str, values, clip: bool = False,
                  device: bool = False) -> np.ndarray:
    """Internal encoding -> colour data (reference FromInternalEncoding).

    The operations of :data:`ENCODINGS` in reverse order, each one's ``inverse``.

    Parameters
    ----------
    space : str
        The output's colour space signature.
    encoding : str
        The output's encoding, as :func:`to_internal` names them.
    values : array_like
        (..., channels) values in the internal encoding.
    clip : bool
        Clip to the encoding's range.
    device : bool
        As :func:`to_internal`: 'XYZ ' / 'Lab ' device values are not PCS-decoded.

    Returns
    -------
    numpy.ndarray
        The values in ``encoding``.

    Raises
    ------
    AppearError
        An encoding the space does not have.
    """
    x = np.asarray(values)
    for op in reversed(_encoding(space, encoding, device, reading=False)):
        x = op.inverse(x, space, clip)
    return x


# --------------------------------------------------------------------------- Lab / XYZ


def _cubeth(v):
    """icCubeth: cube root above 0.008856, the linear segment below."""
    return np.where(v > 0.008856, np.cbrt(v), 7.787037037037037 * v + 16.0 / 116.0)


def lab_to_xyz(lab, white):
    """CIELAB (real units) -> XYZ relative to ``white`` (reference icLabtoXYZ).

    f_y = (L + 16) / 116, X = X_w f^-1(f_y + a / 500), Y = Y_w f^-1(f_y),
    Z = Z_w f^-1(f_y - b / 200), with the reference's f^-1 (zero below 16/116).

    Parameters
    ----------
    lab : array_like
        (..., 3) CIELAB.
    white : sequence of float
        The white's XYZ.

    Returns
    -------
    numpy.ndarray
        (..., 3) float64 XYZ on the white's scale (:func:`~appear_cli.iccmax.float32.icubeth`).
    """
    lab = np.asarray(lab, dtype=np.float64)
    fy = (lab[..., 0] + 16.0) / 116.0
    return np.stack([icubeth(lab[..., 1] / 500.0 + fy) * white[0], icubeth(fy) * white[1],
                     icubeth(fy - lab[..., 2] / 200.0) * white[2]], axis=-1)


def xyz_to_lab(xyz, white):
    """XYZ -> CIELAB relative to ``white`` (reference icXYZtoLab).

    L = 116 f(Y / Y_w) - 16, a = 500 (f(X / X_w) - f(Y / Y_w)), b = 200 (f(Y / Y_w) - f(Z / Z_w)),
    f the cube root above 0.008856 and its linear segment below (icCubeth, in float64).

    Parameters
    ----------
    xyz : array_like
        (..., 3) XYZ.
    white : sequence of float
        The white's XYZ on the same scale.

    Returns
    -------
    numpy.ndarray
        (..., 3) float64 CIELAB.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    fx, fy, fz = (_cubeth(xyz[..., i] / white[i]) for i in range(3))
    return np.stack([116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)], axis=-1)


# --------------------------------------------------------------------------- steps


class Step:
    """One PCS step: ``apply(x)`` on (N, n_in) -> (N, n_out)."""

    def apply(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Run the step.

        Parameters
        ----------
        x : numpy.ndarray
            (N, n_in) values.

        Returns
        -------
        numpy.ndarray
            (N, n_out) values.
        """
        raise NotImplementedError

    def concat(self, nxt: "Step") -> "Step | None":
        """A single step equal to self then ``nxt``, or None.

        Parameters
        ----------
        nxt : Step
            The next step.

        Returns
        -------
        Step or None
        """
        return None

    def is_identity(self) -> bool:
        """Whether the step leaves every value as it is."""
        return False


def _f32_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b in float32, summing over the inner index in order (CIccMatrixMath::Mult)."""
    a = np.asarray(a, dtype=np.float32)
    b = np.asarray(b, dtype=np.float32)
    out = np.zeros((a.shape[0], b.shape[1]), dtype=np.float32)
    for k in range(a.shape[1]):
        out += np.outer(a[:, k], b[k, :]).astype(np.float32)
    return out


@dataclass
class Matrix(Step):
    """y = m x + offset (m: rows x cols, float32), a CIccPcsStepMatrix; a scale is diagonal.

    Applied like CIccMatrixMath::VectorMult: a float32 sum over the columns in order, zero
    entries skipped; concatenated like CIccPcsStepMatrix::Mult, in float32.

    Parameters
    ----------
    m : numpy.ndarray
        (rows, cols) matrix.
    offset : numpy.ndarray or None
        (rows,) offset.
    """

    m: np.ndarray
    offset: np.ndarray | None = None

    def __post_init__(self):
        self.m = np.asarray(self.m, dtype=np.float32)
        if self.offset is not None:
            self.offset = np.asarray(self.offset, dtype=np.float32)

    def apply(self, x):
        x = np.asarray(x, dtype=np.float32)
        y = np.zeros((x.shape[0], self.m.shape[0]), dtype=np.float32)
        for i in range(self.m.shape[1]):
            col = self.m[:, i]
            nz = col != 0
            if nz.all():
                y += x[:, i:i + 1] * col
            elif nz.any():
                y[:, nz] += x[:, i:i + 1] * col[nz]
        if self.offset is not None:
            y += self.offset
        return y.astype(np.float64)

    def concat(self, nxt):
        if isinstance(nxt, Matrix) and nxt.m.shape[1] == self.m.shape[0]:
            if self.offset is not None or nxt.offset is not None:
                return None  # offsets stay separate steps, as in the reference
            return Matrix(_f32_matmul(nxt.m, self.m))
        return None

    def is_identity(self):
        """A square matrix within 1e-6 of the identity, without offset."""
        n = self.m.shape[0]
        return (self.m.shape == (n, n)
                and bool(np.all(np.abs(self.m - np.eye(n, dtype=np.float32)) <= 1e-6))
                and (self.offset is None or not np.any(self.offset)))

    def reduce(self) -> "Matrix":
        """Sparse storage drops entries of magnitude 1e-8 or less (CIccPcsStepMatrix::reduce)."""
        nonzero = np.abs(self.m) > 1e-8
        if nonzero.sum() < self.m.size * 3 // 4:
            return Matrix(np.where(nonzero, self.m, 0).astype(np.float32), self.offset)
        return self


def scale(values) -> Matrix:
    """A diagonal :class:`Matrix` scaling each channel.

    Parameters
    ----------
    values : array_like
        (n,) factors, one a channel.

    Returns
    -------
    Matrix
        ``diag(values)``, n x n, without offset.
    """
    return Matrix(np.diag(np.asarray(values, dtype=np.float64)))


def offset(values) -> Matrix:
    """An identity :class:`Matrix` with an offset.

    Parameters
    ----------
    values : array_like
        (n,) amounts added, one a channel.

    Returns
    -------
    Matrix
        The n x n identity with ``values`` as its offset.
    """
    v = np.asarray(values, dtype=np.float64)
    return Matrix(np.eye(v.size), v)


@dataclass
class _LabStep(Step):
    """A step between internal Lab and actual XYZ under ``white`` (:class:`LabToXYZ`,
    :class:`XYZToLab`): one followed by the other under the same white joins into
    :class:`Identity` (CIccPcsLabStep and its isSameWhite).

    Parameters
    ----------
    white : tuple
        The white's XYZ.
    """

    white: tuple

    def concat(self, nxt):
        if (isinstance(nxt, _LabStep) and type(nxt) is not type(self)
                and tuple(nxt.white) == tuple(self.white)):
            return Identity()
        return None


class LabToXYZ(_LabStep):
    """Internal Lab -> actual XYZ under ``white`` (CIccPcsStepLabToXYZ).

    Joins with a following :class:`XYZToLab` as :class:`_LabStep` says.

    Parameters
    ----------
    white : tuple
        The XYZ of the white the Lab values are relative to.
    """

    def apply(self, x):
        return f32(lab_to_xyz(lab_from_internal(x), self.white))


class XYZToLab(_LabStep):
    """Actual XYZ -> internal Lab under ``white`` (CIccPcsStepXYZToLab).

    Computed in float32 throughout: icXYZtoLab, then the step's own Lab encoding.

    Parameters
    ----------
    white : tuple
        The XYZ of the white the Lab values are made relative to.
    """

    def apply(self, x):
        x = np.asarray(x, dtype=np.float32)
        w = np.asarray(self.white, dtype=np.float32)
        f = cubeth((x / w).astype(np.float32))
        fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
        L = (116.0 * fy.astype(np.float64) - 16.0).astype(np.float32)
        a = (500.0 * (fx - fy).astype(np.float64)).astype(np.float32)
        b = (200.0 * (fy - fz).astype(np.float64)).astype(np.float32)
        f100, f128, f255 = np.float32(100), np.float32(128), np.float32(255)
        return np.stack([L / f100, (a + f128) / f255, (b + f128) / f255],
                        axis=-1).astype(np.float64)


class Identity(Step):
    """The step that changes nothing (what two inverse steps join into)."""

    def apply(self, x):
        return x

    def concat(self, nxt):
        return nxt

    def is_identity(self):
        """True."""
        return True


@dataclass
class ElementStep(Step):
    """An element chain (c2sp / s2cp) inside the PCS connection; real XYZ in and out.

    Parameters
    ----------
    chain
        The c2sp or s2cp element chain.
    env : dict
        The environment variables of the profile holding the tag.
    """

    chain: object
    env: dict = field(default_factory=dict)

    def apply(self, x):
        return np.asarray(self.chain.apply(x, env=self.env), dtype=np.float64)


@dataclass
class RouteMcs(Step):
    """Multiplex connection (CIccPcsStepRouteMcs): MCS channels matched by name.

    Destination channel i takes the source channel of the same name, else the
    destination profile's default.

    Parameters
    ----------
    index : numpy.ndarray
        Per destination channel: the source channel, or -1 for the default.
    defaults : numpy.ndarray
        Per destination channel: the default value.
    """

    index: np.ndarray
    defaults: np.ndarray

    def apply(self, x):
        out = np.empty((x.shape[0], self.index.size), dtype=np.float64)
        for i, j in enumerate(self.index):
            out[:, i] = x[:, j] if j >= 0 else self.defaults[i]
        return out

    def is_identity(self):
        """Every channel taken from the source channel of the same position."""
        return bool(np.array_equal(self.index, np.arange(self.index.size)))


class Steps:
    """A list of PCS steps, simplified like the reference's CIccPcsXform::Optimize."""

    def __init__(self):
        self.steps: list[Step] = []

    def push(self, step: Step | None) -> None:
        """Append a step (None is ignored).

        Parameters
        ----------
        step : Step or None
            The step.
        """
        if step is not None:
            self.steps.append(step)

    def optimise(self) -> "Steps":
        """The steps concatenated and identities dropped (CIccPcsXform::Optimize).

        Returns
        -------
        Steps
            A new list.
        """
        steps = list(self.steps)
        changed = True
        while changed and steps:
            changed = False
            out: list[Step] = []
            cur = steps[0]
            for nxt in steps[1:]:
                merged = cur.concat(nxt)
                if merged is not None:
                    cur = merged
                    changed = True
                else:
                    if not cur.is_identity():
                        out.append(cur)
                    cur = nxt
            if not cur.is_identity():
                out.append(cur)
            steps = out
        self.steps = [s.reduce() if isinstance(s, Matrix) else s for s in steps]
        return self

    def __bool__(self) -> bool:
        return bool(self.steps)

    def apply(self, x: np.ndarray) -> np.ndarray:
        """Run every step in order, each on the previous one's output.

        Parameters
        ----------
        x : numpy.ndarray
            (N, channels) input of the first step.

        Returns
        -------
        numpy.ndarray
            (N, channels) output of the last step (``x`` itself without steps).
        """
        for s in self.steps:
            x = s.apply(x)
        return x


# --------------------------------------------------------------------------- spectra


def range_map(src, dst) -> np.ndarray | None:
    """(dst.steps, src.steps) linear resampling matrix, None if the ranges are equal.

    CIccMatrixMath::SetRange, in its float32 arithmetic: constant beyond the source ends,
    a weight within 1e-5 of 0 or 1 snaps to the sample.

    Parameters
    ----------
    src, dst
        Spectral ranges (``start``, ``end``, ``steps``).

    Returns
    -------
    numpy.ndarray or None
        The float32 matrix.
    """
    if src.steps == dst.steps and src.start == dst.start and src.end == dst.end:
        return None
    F = np.float32
    s0, s1, d0, d1 = round_f16([src.start, src.end, dst.start, dst.end])   # icFtoF16
    sscale = F(F(s1 - s0) / F(src.steps - 1))
    dscale = F(F(d1 - d0) / F(dst.steps - 1))
    m = np.zeros((dst.steps, src.steps), dtype=np.float32)
    for d in range(dst.steps):
        w = F(d0 + F(F(d) * dscale))
        if w < s0:
            m[d, 0] = 1.0
        elif w >= s1:
            m[d, -1] = 1.0
        else:
            p = int(F(w - s0) / sscale)
            p2 = F(F(w - F(s0 + F(F(p) * sscale))) / sscale)
            if p2 < 0.00001:
                m[d, p] = 1.0
            elif p2 > 0.99999:
                m[d, p + 1] = 1.0
            else:
                m[d, p] = F(1.0) - p2
                m[d, p + 1] = p2
    return m


def push_range(steps: Steps, src, dst) -> None:
    """Push the resampling from spectral range ``src`` to ``dst`` (nothing when equal).

    Parameters
    ----------
    steps : Steps
        The connection being built.
    src, dst
        Spectral ranges (:func:`range_map`).
    """
    m = range_map(src, dst)
    if m is not None:
        steps.push(Matrix(m))


# --------------------------------------------------------------------------- PCC

_ILLUMINANTS = {
    "Illuminant Unknown": "unknown", "Illuminant D50": "D50", "D50": "D50",
    "Illuminant D65": "D65", "D65": "D65", "Illuminant D93": "D93", "D93": "D93",
    "Illuminant F2": "F2", "F2": "F2", "Illuminant D55": "D55", "D55": "D55",
    "Illuminant A": "A", "A": "A", "Illuminant EquiPowerE": "E", "Illuminant E": "E", "E": "E",
    "Illuminant F8": "F8", "F8": "F8", "Illuminant Black Body": "blackbody",
    "Black Body": "blackbody", "Illuminant Daylight": "daylight", "Daylight": "daylight",
    "Illuminant B": "B", "B": "B", "Illuminant C": "C", "C": "C",
    **{f"Illuminant F{i}": f"F{i}" for i in (1, 3, 4, 5, 6, 7, 9, 10, 11, 12)},
    **{f"F{i}": f"F{i}" for i in (1, 3, 4, 5, 6, 7, 9, 10, 11, 12)},
}
_OBSERVERS = {"Unknown observer": "unknown", "CIE 1931 (two degree) standard observer": "2",
              "CIE 1964 (ten degree) standard observer": "10"}


def _reading(table: dict, name: str | None) -> str:
    """``table[name]``, 'custom' for a text not in ``table``, 'unknown' for None."""
    return "unknown" if name is None else table.get(name, "custom")


def std_illuminant(name: str | None) -> str:
    """The reference's reading of a StdIlluminant text ('custom' when not one it knows).

    Parameters
    ----------
    name : str or None
        The svcn tag's StdIlluminant text.

    Returns
    -------
    str
        'D50', 'D65', 'daylight', 'blackbody', ..., 'custom' or 'unknown' (None).
    """
    return _reading(_ILLUMINANTS, name)


def std_observer(name: str | None) -> str:
    """The reference's reading of a StdObserver text.

    It only knows the exact names 'CIE 1931 (two degree) standard observer' and
    '... 1964 (ten degree) ...'; anything else (including 'CIE 1931 standard
    colorimetric observer') reads as a custom observer.

    Parameters
    ----------
    name : str or None
        The observer's name in the svcn tag.

    Returns
    -------
    str
        '2', '10', 'custom' or 'unknown' (None).
    """
    return _reading(_OBSERVERS, name)


class ConnectionConditions:
    """Profile connection conditions of a profile (its own, or a 'pcc' profile's).

    Mirrors the reference's CIccProfile as IIccProfileConnectionConditions.

    Parameters
    ----------
    profile : Profile
        The profile whose header and svcn tag give the conditions.
    """

    def __init__(self, profile):
        self.profile = profile
        self.view = profile.viewing_conditions
        self.v5 = profile.header.version >= 5.0

    # identification
    def _of_view(self, standard, unknown, of_view):
        """``standard`` (D50 / CIE 1931 value) for a v2/v4 profile or a v5 one without
        viewing conditions whose PCS illuminant is D50, ``unknown`` for another illuminant,
        else ``of_view(viewing conditions)``."""
        if not self.v5:
            return standard
        if self.view is None:
            return standard if _is_d50(self.profile.header.illuminant) else unknown
        return of_view(self.view)

    @property
    def illuminant(self) -> str:
        return self._of_view("D50", "unknown", lambda v: std_illuminant(v.std_illuminant))

    @property
    def observer(self) -> str:
        return self._of_view("2", "unknown", lambda v: std_observer(v.std_observer))

    @property
    def cct(self) -> float:
        return self._of_view(5000.0, 0.0, lambda v: float(v.colour_temperature or 0.0))

    def is_standard(self) -> bool:
        """D50 and the CIE 1931 observer (IIccProfileConnectionConditions::isStandardPcc)."""
        return self.illuminant == "D50" and self.observer == "2"

    def has_illuminant_spd(self) -> bool:
        """Whether the viewing conditions give the illuminant's spectrum."""
        return self.view is not None and self.view.illuminant is not None

    def is_equivalent(self, other: "ConnectionConditions") -> bool:
        """Whether no conversion is needed between these conditions and ``other``.

        The same illuminant and observer (and CCT for daylight / blackbody); an unknown
        illuminant never; custom observers only by equal normalised whites without spectra.

        Parameters
        ----------
        other : ConnectionConditions
            The next profile's conditions.

        Returns
        -------
        bool
        """
        ill, obs = self.illuminant, self.observer
        if ill != other.illuminant or obs != other.observer:
            return False
        if ill in ("daylight", "blackbody") and self.cct != other.cct:
            return False
        if ill == "unknown":
            return False
        if obs == "custom":
            if not self.has_illuminant_spd() and not other.has_illuminant_spd():
                return tuple(self.norm_illuminant_xyz()) == tuple(other.norm_illuminant_xyz())
            return False
        return True

    # values
    def norm_illuminant_xyz(self) -> np.ndarray:
        """White of the PCS Lab (CIccProfile::getNormIlluminantXYZ), Y = 1."""
        v = self.view
        if v is None:
            if not self.v5:
                return D50.copy()
            return f32(self.profile.header.illuminant)
        obs = std_observer(v.std_observer)
        ill = std_illuminant(v.std_illuminant)
        if obs == "2" or ill == "D50":  # the svcn tag's own (looser) isStandardPcc
            return D50.copy()
        xyz = v.illuminant_xyz or (0.0, 0.0, 0.0)
        return f32([np.float32(xyz[0]) / np.float32(xyz[1]), 1.0,
                    np.float32(xyz[2]) / np.float32(xyz[1])])

    def lum_illuminant_xyz(self) -> np.ndarray:
        """The illuminant's XYZ in cd/m2 (the header's illuminant x 160 without svcn)."""
        if self.view is None:
            return f32(self.profile.header.illuminant) * 160.0
        return f32(self.view.illuminant_xyz)

    def media_white_xyz(self) -> tuple[np.ndarray, bool]:
        """``(white, given)``: the media white tag's XYZ, else the header illuminant (False)."""
        w = self.profile.media_white
        if w is not None:
            return f32(w), True
        return f32(self.profile.header.illuminant), False

    def custom_to_standard(self):
        """The profile's c2sp element chain (custom to standard PCC), or None."""
        return self.profile.transform("c2sp") if self.profile.is_transform("c2sp") else None

    def standard_to_custom(self):
        """The profile's s2cp element chain (standard to custom PCC), or None."""
        return self.profile.transform("s2cp") if self.profile.is_transform("s2cp") else None

    def illuminant_spd(self):
        """(spd, range) of the viewing conditions; None when absent."""
        if self.view is None or self.view.illuminant is None:
            return None
        return self.view.illuminant, self.view.illuminant_range

    def observer_cmf(self):
        """``(cmf, range)`` of the viewing conditions' observer; None when absent."""
        if self.view is None or self.view.observer is None:
            return None
        return self.view.observer, self.view.observer_range


def _is_d50(xyz) -> bool:
    """icIsIllumD50: the header illuminant equals D50 to the s15Fixed16 precision."""
    a = np.round(np.asarray(xyz, dtype=np.float64) * 65536.0)
    b = np.round(np.array(PCS_WHITE) * 65536.0)
    return bool(np.all(np.abs(a - b) <= 1))


def push_ref_to_xyz(steps: Steps, spectral_range, cc: ConnectionConditions) -> None:
    """Push reflectance (or transmittance) -> XYZ under the PCC's illuminant and observer.

    Normalised to the PCC's illuminant white (CIccPcsXform::pushRef2Xyz +
    pushXYZNormalize).

    Parameters
    ----------
    steps : Steps
        The connection being built.
    spectral_range
        The spectral PCS's range.
    cc : ConnectionConditions
        The conditions giving illuminant and observer.
    """
    spd = cc.illuminant_spd()
    cmf = cc.observer_cmf()
    if spd is None or cmf is None:
        raise AppearError("the profile connection conditions have no illuminant and observer "
                          "to turn reflectance into XYZ", where=cc.profile.where)
    illum, ill_range = spd
    obs, obs_range = cmf
    local = Steps()
    push_range(local, spectral_range, ill_range)
    local.push(scale(illum))
    push_range(local, ill_range, obs_range)
    local.push(Matrix(np.asarray(obs, dtype=np.float64)))
    for s in local.steps:
        steps.push(s)
    # pushXYZNormalize(pcc, illuminantRange, illuminantRange)
    norm = Steps()
    push_range(norm, ill_range, obs_range)
    norm.push(Matrix(np.asarray(obs, dtype=np.float64)))
    xyz = norm.apply(np.asarray(illum, dtype=np.float64)[None, :])[0].astype(np.float32)
    normxyz = (xyz / xyz[1]).astype(np.float32)  # float32 arithmetic, as the reference
    pcc = cc.norm_illuminant_xyz().astype(np.float32)
    steps.push(scale((pcc / (normxyz * xyz[1]).astype(np.float32)).astype(np.float32)))
