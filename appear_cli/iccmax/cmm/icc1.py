"""ICC.1 (v2 / v4) transforms run natively, in float, by the iccMAX CMM: matrix/TRC and
grey TRC profiles, ``lut8Type`` / ``lut16Type``, and ``lutAtoBType`` / ``lutBtoAType`` with
CLUTs (ICC.1:2010 clauses 10.10-10.13, F.3; the reference's ``CIccXformMatrixTRC`` and
``CIccXform3DLut``).

Each transform is *internal-PCS* (``internal_pcs = True``, as the pipeline runs
:class:`~appear_cli.iccmax.profile.LutTransform`): device values in [0, 1] on one side and
the reference's internal PCS encoding on the other (Lab: L/100, (a+128)/255, (b+128)/255,
which is the v4 and lut8 encoding; XYZ: X 32768/65535, which is u1Fixed15 as 16-bit
data). ``lut16Type`` holds Lab in the legacy 16-bit encoding (L 0-100 on 0-65280), converted
on its PCS side by the factor 65535/65280 (ICC.1 Table 41).

Arithmetic is float64 (inputs clipped to [0, 1] before each table, as the reference's
``UnitClip``); CLUTs interpolate n-linearly through the engine's
:class:`~appear_cli.iccmax.mpe.clut.CLutElement` (float32, the reference's ``CIccCLUT``).
"""

from __future__ import annotations

import re

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax import pcs

#: Legacy 16-bit Lab (lut16Type, v2 Lab) to the v4 / internal encoding (ICC.1 Table 41).
LAB_V2_TO_V4 = 65535.0 / 65280.0
#: parametricCurveType parameters per function type (ICC.1 Table 68).
PARA_PARAMS = {0: 1, 1: 3, 2: 4, 3: 5, 4: 7}
_MAX_TABLE = 1 << 20
_LUT_TYPES = ("lut8Type", "lut16Type", "lutAtoBType", "lutBtoAType")


#: A text of unsigned integers only (the tables of lut8 / lut16 / curveType as decoded).
_INTEGERS = re.compile(r"[0-9 \t\r\n]*")


def _numbers(text, where: str, cap: int = _MAX_TABLE) -> np.ndarray:
    """The numbers of a table's text as ``xmlsafe.text_numbers`` reads them (float64).

    A text of plain unsigned integers, what the binary decoder writes for every lut8 /
    lut16 table (a 17^4 x 3 CLUT is 250,000 of them), is converted by numpy in one C pass:
    the same values (each integer exact, or correctly rounded beyond 2^53, as ``float``
    rounds it), several times faster than the per-token parser; anything else, and any
    text over ``cap`` numbers, takes the general path and its errors.
    """
    from appear_cli.iccmax.xmlsafe import text_numbers

    if text and _INTEGERS.fullmatch(text):
        tokens = text.split()
        if len(tokens) <= cap:
            try:
                return np.array(tokens, dtype=np.int64).astype(np.float64)
            except (ValueError, OverflowError):
                pass
    return text_numbers(text, where, np.float64, cap, "this table")


# --------------------------------------------------------------------------- curves


class TableCurve:
    """curveType: the identity, a gamma, or a table interpolated linearly on [0, 1].

    0 entries the identity, 1 entry a gamma (u8Fixed8 stored as the 16-bit value,
    ``v * 65535 / 256``), else a table. Calling it maps values in [0, 1] (clipped first).

    Parameters
    ----------
    table : ndarray, shape (n,), optional
        The entries on [0, 1] (None: the identity or a gamma).
    gamma : float, optional
        The exponent of a one-entry curve.
    """

    def __init__(self, table: np.ndarray | None = None, gamma: float | None = None):
        self.table, self.gamma = table, gamma

    def __call__(self, x):
        x = np.clip(x, 0.0, 1.0)
        if self.gamma is not None:
            return x ** self.gamma
        if self.table is None:
            return x
        return np.interp(x, np.linspace(0.0, 1.0, self.table.size), self.table)

    def inverse(self, y):
        """The curve's inverse (a table made monotone first, then interpolated backwards).

        Parameters
        ----------
        y : array_like
            Output values, clipped to [0, 1].

        Returns
        -------
        ndarray
            The input values in [0, 1].
        """
        y = np.clip(y, 0.0, 1.0)
        if self.gamma is not None:
            return y ** (1.0 / self.gamma) if self.gamma else np.ones_like(y)
        if self.table is None:
            return y
        t = self.table
        grid = np.linspace(0.0, 1.0, t.size)
        if t[-1] < t[0]:
            t, grid = t[::-1], grid[::-1]
        t = np.maximum.accumulate(t)                   # monotone for np.interp
        return np.interp(y, t, grid)


class ParametricCurve:
    """parametricCurveType, function types 0-4 (ICC.1 Table 68), and its inverse.

    Parameters
    ----------
    ftype : int
        The function type, 0 to 4.
    params : sequence of float
        g, a, b, c, d, e, f as far as the type uses them (:data:`PARA_PARAMS`; further ones
        ignored).
    where : str
        Named in an error.

    Raises
    ------
    AppearError
        An unknown type, too few parameters, or ``a = 0`` for types 1 and 2.
    """

    def __init__(self, ftype: int, params, where: str):
        if ftype not in PARA_PARAMS:
            raise AppearError(f"parametric curve type {ftype} (0 to 4)", where=where)
        if len(params) < PARA_PARAMS[ftype]:
            raise AppearError(f"parametric curve type {ftype} needs {PARA_PARAMS[ftype]} "
                              f"parameters, has {len(params)}", where=where)
        p = [float(v) for v in params[:PARA_PARAMS[ftype]]] + [0.0] * 7
        self.ftype = ftype
        self.g, self.a, self.b, self.c, self.d, self.e, self.f = p[:7]
        if ftype in (1, 2) and self.a == 0:
            raise AppearError(f"parametric curve type {ftype} with a = 0", where=where)

    def __call__(self, x):
        x = np.clip(x, 0.0, 1.0)
        g, a, b, c, d, e, f = self.g, self.a, self.b, self.c, self.d, self.e, self.f
        with np.errstate(invalid="ignore", divide="ignore"):
            lin = np.maximum(a * x + b, 0.0) ** g
            if self.ftype == 0:
                y = x ** g
            elif self.ftype == 1:
                y = np.where(x >= -b / a, lin, 0.0)
            elif self.ftype == 2:
                y = np.where(x >= -b / a, lin + c, c)
            elif self.ftype == 3:
                y = np.where(x >= d, lin, c * x)
            else:
                y = np.where(x >= d, lin + e, c * x + f)
        return np.clip(y, 0.0, 1.0)

    def inverse(self, y):
        """The function's inverse, piecewise as ICC.1 Table 68 defines the function.

        Parameters
        ----------
        y
            As :meth:`TableCurve.inverse`.

        Returns
        -------
        ndarray
            The input values, clipped to [0, 1] (NaN as 0).
        """
        y = np.clip(y, 0.0, 1.0)
        g, a, b, c, d, e, f = self.g, self.a, self.b, self.c, self.d, self.e, self.f
        with np.errstate(invalid="ignore", divide="ignore"):
            if self.ftype == 0:
                x = y ** (1.0 / g) if g else np.ones_like(y)
            elif self.ftype == 1:
                x = (y ** (1.0 / g) - b) / a
            elif self.ftype == 2:
                x = (np.maximum(y - c, 0.0) ** (1.0 / g) - b) / a
            elif self.ftype == 3:
                knee = max(a * d + b, 0.0) ** g
                x = np.where(y >= knee, (y ** (1.0 / g) - b) / a if a else d,
                             y / c if c else 0.0)
            else:
                knee = max(a * d + b, 0.0) ** g + e
                x = np.where(y >= knee, (np.maximum(y - e, 0.0) ** (1.0 / g) - b) / a
                             if a else d, (y - f) / c if c else 0.0)
        return np.clip(np.nan_to_num(x), 0.0, 1.0)


def parse_curve(node, where: str, top: float = 65535.0):
    """A ``<Curve>`` (integers over ``top``; ``IdentitySize``) or ``<ParametricCurve>``.

    Parameters
    ----------
    node : lxml element
        The ``<Curve>`` or ``<ParametricCurve>`` element.
    where : str
        Named in an error.
    top : float, optional
        The value of 1.0 in a Curve's table (65535 for 16-bit, 255 for lut8).

    Returns
    -------
    TableCurve or ParametricCurve
        The curve.

    Raises
    ------
    AppearError
        Another element, no integer FunctionType, or entries that are not finite numbers.
    """
    if node.tag == "ParametricCurve":
        try:
            ftype = int(node.get("FunctionType"))
        except (TypeError, ValueError):
            raise AppearError("ParametricCurve needs an integer FunctionType",
                              where=where) from None
        return ParametricCurve(ftype, _numbers(node.text, where, 16), where)
    if node.tag != "Curve":
        raise AppearError(f"<{node.tag}> where a Curve was expected", where=where)
    vals = _numbers(node.text, where)
    if vals.size == 0:
        return TableCurve()                     # the identity (also IdentitySize=)
    if not np.all(np.isfinite(vals)):
        raise AppearError("Curve entries must be finite numbers", where=where)
    if vals.size == 1:
        return TableCurve(gamma=float(vals[0]) / 256.0)
    return TableCurve(table=vals / top)


def tag_curve(profile, sig: str):
    """The curveType / parametricCurveType of tag ``sig`` (rTRC, kTRC ...).

    Parameters
    ----------
    profile : Profile
        The loaded profile.
    sig : str
        The tag signature.

    Returns
    -------
    TableCurve or ParametricCurve
        As :func:`parse_curve`.

    Raises
    ------
    AppearError
        No such tag, or a tag of another type.
    """
    tag = profile.tags.get(sig)
    where = f"{profile.where} (tag {sig})"
    if tag is None:
        raise AppearError(f"profile has no {sig} tag", where=profile.where)
    node = next((c for c in tag.node if isinstance(c.tag, str) and
                 c.tag in ("Curve", "ParametricCurve")), None)
    if tag.type not in ("curveType", "parametricCurveType") or node is None:
        raise AppearError(f"tag {sig} is a {tag.type}, a curveType or parametricCurveType "
                          "was expected", where=where)
    return parse_curve(node, where)


def _curve_set(node, name: str, count: int, where: str, top: float):
    el = node.find(name)
    if el is None:
        return None
    curves = [parse_curve(c, where, top) for c in el if isinstance(c.tag, str)]
    if len(curves) != count:
        raise AppearError(f"<{name}> has {len(curves)} curves, {count} expected", where=where)
    return curves


def _apply_curves(curves, x):
    return np.stack([c(x[:, i]) for i, c in enumerate(curves)], axis=1)


# --------------------------------------------------------------------------- transforms


class Icc1Transform:
    """A chain of stages on (N, channels) float64, internal PCS encoding on its PCS side.

    Parameters
    ----------
    kind : str
        What it runs (``"matrix/TRC"``, ``"grayTRC"``, the lut tag type), for its repr.
    n_in, n_out : int
        Input and output channels.
    stages : list of callable
        Functions of an ``(N, channels)`` array, applied in order.
    """

    internal_pcs = True

    def __init__(self, kind: str, n_in: int, n_out: int, stages: list):
        self.kind, self.n_in, self.n_out, self.stages = kind, n_in, n_out, stages

    def __repr__(self) -> str:
        return f"Icc1Transform({self.kind}, {self.n_in}->{self.n_out})"

    def apply(self, x, env=None):
        """Run the stages.

        Parameters
        ----------
        x : array_like, shape (N, n_in)
            Device values in [0, 1], or the internal PCS encoding on the PCS side.
        env : dict, optional
            Unused (the pipeline's calling convention: ICC.1 tags have no environment).

        Returns
        -------
        ndarray, shape (N, n_out)
            float64.
        """
        x = np.array(x, dtype=np.float64).reshape(-1, self.n_in)
        for stage in self.stages:
            x = stage(x)
        return x


def _xyz_column(profile, sig: str) -> np.ndarray:
    v = profile.xyz(sig)
    if v is None:
        raise AppearError(f"matrix/TRC profile without an XYZType {sig} tag",
                          where=profile.where)
    return np.asarray(v, dtype=np.float64)


def _to_pcs(profile):
    """XYZ (PCS-relative, D50) -> the internal encoding of the profile's PCS."""
    if profile.header.pcs == "Lab ":
        return lambda xyz: pcs.lab_to_internal(pcs.xyz_to_lab(xyz, pcs.D50))
    return lambda xyz: xyz * pcs.XYZ_TO_INTERNAL


def _from_pcs(profile):
    if profile.header.pcs == "Lab ":
        return lambda v: pcs.lab_to_xyz(pcs.lab_from_internal(v), pcs.D50)
    return lambda v: v * pcs.XYZ_FROM_INTERNAL


def matrix_trc(profile, is_input: bool) -> Icc1Transform:
    """RGB matrix/TRC or grey TRC, and their inverses.

    RGB: ICC.1 F.3, XYZ = [rXYZ gXYZ bXYZ] (rTRC(R), gTRC(G), bTRC(B)); grey: XYZ =
    kTRC(grey) times the PCS white.

    Parameters
    ----------
    profile : Profile
        An RGB or grey profile without lut tags.
    is_input : bool
        Device -> PCS (else PCS -> device, through the inverse matrix and curves).

    Returns
    -------
    Icc1Transform
        The transform.

    Raises
    ------
    AppearError
        Another colour space, a missing tag, or a singular colorant matrix for the output
        direction.
    """
    space = profile.header.colour_space
    if space == "GRAY":
        k = tag_curve(profile, "kTRC")
        if is_input:
            to = _to_pcs(profile)
            return Icc1Transform("grayTRC", 1, 3, [lambda x: to(k(x[:, :1]) * pcs.D50)])
        frm = _from_pcs(profile)
        return Icc1Transform("grayTRC", 3, 1, [lambda v: k.inverse(frm(v)[:, 1:2])])
    if space != "RGB ":
        raise AppearError(f"a {space.strip()!r} profile without lut tags: matrix/TRC "
                          "profiles are RGB or gray", where=profile.where)
    m = np.stack([_xyz_column(profile, s) for s in ("rXYZ", "gXYZ", "bXYZ")], axis=1)
    curves = [tag_curve(profile, s) for s in ("rTRC", "gTRC", "bTRC")]
    if is_input:
        to = _to_pcs(profile)
        return Icc1Transform("matrix/TRC", 3, 3,
                             [lambda x: _apply_curves(curves, x), lambda x: to(x @ m.T)])
    if abs(np.linalg.det(m)) < 1e-12:
        raise AppearError("the colorant matrix (rXYZ gXYZ bXYZ) is singular; it has no "
                          "inverse for the output direction", where=profile.where)
    inv = np.linalg.inv(m)
    frm = _from_pcs(profile)
    inverse = [c.inverse for c in curves]
    return Icc1Transform("matrix/TRC", 3, 3,
                         [lambda v: frm(v) @ inv.T, lambda x: _apply_curves(inverse, x)])


def has_matrix_trc(profile) -> bool:
    """True when the profile can run as matrix/TRC.

    RGB with rXYZ gXYZ bXYZ rTRC gTRC bTRC, or grey with kTRC.

    Parameters
    ----------
    profile : Profile
        The loaded profile.

    Returns
    -------
    bool
        Whether :func:`matrix_trc` has its tags.
    """
    tags = profile.tags
    if profile.header.colour_space == "GRAY":
        return "kTRC" in tags
    return profile.header.colour_space == "RGB " and all(
        s in tags for s in ("rXYZ", "gXYZ", "bXYZ", "rTRC", "gTRC", "bTRC"))


def _clut(node, n_in: int, n_out: int, where: str, top_default: float):
    """A ``<CLUT>`` (GridPoints or GridGranularity; integer TableData over 255 / 65535) as
    the engine's CLutElement."""
    from appear_cli.iccmax.mpe.clut import CLutElement
    from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS

    gp = node.find("GridPoints")
    try:
        if gp is not None:
            grid = [int(v) for v in _numbers(gp.text, where, 16)]
        else:
            grid = [int(node.get("GridGranularity"))] * n_in
    except (TypeError, ValueError):
        raise AppearError("CLUT needs GridPoints or an integer GridGranularity",
                          where=where) from None
    if len(grid) != n_in or any(not 2 <= g <= 255 for g in grid):
        raise AppearError(f"CLUT grid {grid} for {n_in} inputs (2 to 255 points each)",
                          where=where)
    points = int(np.prod(grid, dtype=np.float64))
    if points * n_out > DEFAULT_LIMITS.max_clut_values:
        raise AppearError(f"CLUT of {points} points x {n_out} outputs exceeds the cap of "
                          f"{DEFAULT_LIMITS.max_clut_values} values", where=where)
    data = node.find("TableData")
    if data is None:
        raise AppearError("CLUT without TableData", where=where)
    top = 255.0 if data.get("Precision") == "1" else top_default
    table = _numbers(data.text, where, points * n_out + 1)
    if table.size != points * n_out:
        raise AppearError(f"CLUT TableData has {table.size} values, the grid needs "
                          f"{points * n_out}", where=where)
    element = CLutElement(tuple(grid), (table / top).astype(np.float32), n_out, where=where)
    return lambda x: element.apply_cf(np.asarray(x.T, dtype=np.float32)).T.astype(np.float64)


def _matrix(node, where: str, offsets: bool):
    vals = []
    for i in range(12 if offsets else 9):
        v = node.get(f"e{i + 1}")
        try:
            vals.append(float(v) if v is not None else 0.0)
        except ValueError:
            raise AppearError(f"Matrix e{i + 1}={v!r} is not a number", where=where) from None
    m = np.array(vals[:9]).reshape(3, 3)
    off = np.array(vals[9:12]) if offsets else np.zeros(3)
    return lambda x: x @ m.T + off


def _check_channels(n: int, want: int, what: str, where: str) -> None:
    if n != want:
        raise AppearError(f"{what} needs 3 channels, the lut has {n}", where=where)


def lut_transform(node, where: str, input_space: str, output_space: str) -> Icc1Transform:
    """lut8Type / lut16Type / lutAtoBType / lutBtoAType (with or without CLUT).

    Parameters
    ----------
    node : lxml element
        The tag's type element.
    where : str
        Named in an error.
    input_space, output_space : str
        The header signatures on each side ('Lab ', 'XYZ ', 'CMYK' ...), from :func:`tag_spaces`.

    Returns
    -------
    Icc1Transform
        The transform (ICC.1 10.12 / 10.13 stage order for lutAtoB / lutBtoA).

    Raises
    ------
    AppearError
        Bad channel counts, a missing or malformed element (curves, CLUT, matrix), or
        another type.
    """
    kind = node.tag
    ch = node.find("Channels")
    try:
        n_in, n_out = int(ch.get("InputChannels")), int(ch.get("OutputChannels"))
    except (AttributeError, TypeError, ValueError):
        raise AppearError(f"{kind} needs <Channels InputChannels= OutputChannels=>",
                          where=where) from None
    if not (1 <= n_in <= 15 and 1 <= n_out <= 15):
        raise AppearError(f"{kind} with {n_in} inputs and {n_out} outputs (1 to 15 each)",
                          where=where)
    stages = []
    if kind in ("lut8Type", "lut16Type"):
        top = 255.0 if kind == "lut8Type" else 65535.0
        legacy = kind == "lut16Type"
        if legacy and input_space == "Lab ":
            stages.append(lambda x: x / LAB_V2_TO_V4)
        m = node.find("Matrix")
        if m is not None and input_space == "XYZ ":
            _check_channels(n_in, 3, "the lut's XYZ matrix", where)
            stages.append(_matrix(m, where, False))
        for name, count in (("BCurves", n_in), ("CLUT", None), ("ACurves", n_out)):
            if name == "CLUT":
                c = node.find("CLUT")
                if c is None:
                    raise AppearError(f"{kind} without a CLUT", where=where)
                stages.append(_clut(c, n_in, n_out, where, top))
                continue
            curves = _curve_set(node, name, count, where, top)
            if curves is None:
                raise AppearError(f"{kind} without <{name}>", where=where)
            stages.append(lambda x, cs=curves: _apply_curves(cs, x))
        if legacy and output_space == "Lab ":
            stages.append(lambda x: np.clip(x, 0.0, 1.0) * LAB_V2_TO_V4)
        return Icc1Transform(kind, n_in, n_out, stages)
    if kind not in ("lutAtoBType", "lutBtoAType"):
        raise AppearError(f"{kind} is not an ICC.1 lut type", where=where)
    a2b = kind == "lutAtoBType"
    # ICC.1 10.12 / 10.13: A2B applies A, CLUT, M, matrix, B; B2A the reverse
    order = ["ACurves", "CLUT", "MCurves", "Matrix", "BCurves"]
    counts = {"ACurves": n_in if a2b else n_out, "MCurves": n_out if a2b else n_in,
              "BCurves": n_out if a2b else n_in}
    for name in (order if a2b else order[::-1]):
        sub = node.find(name)
        if sub is None:
            continue
        if name == "CLUT":
            stages.append(_clut(sub, n_in, n_out, where, 65535.0))
        elif name == "Matrix":
            _check_channels(n_out if a2b else n_in, 3, "a lutAtoB / lutBtoA matrix", where)
            stages.append(_matrix(sub, where, True))
        else:
            curves = _curve_set(sub.getparent(), name, counts[name], where, 65535.0)
            stages.append(lambda x, cs=curves: _apply_curves(cs, x))
    if node.find("CLUT") is None and n_in != n_out:
        raise AppearError(f"{kind} without a CLUT must map {n_in} channels to as many, "
                          f"not {n_out}", where=where)
    return Icc1Transform(kind, n_in, n_out, stages)


def tag_spaces(profile, sig: str) -> tuple[str, str]:
    """(input space, output space) of a lut tag from the header.

    A2Bx device -> PCS, B2Ax and gamt / preview tags PCS -> device (gamt: PCS -> one channel).

    Parameters
    ----------
    profile, sig
        As :func:`tag_curve` (``sig`` a lut tag: A2Bx, B2Ax, gamt, pre0-2).

    Returns
    -------
    tuple of (str, str)
        The colour-space signatures of each side.
    """
    h = profile.header
    if h.device_class == "abst":
        return h.pcs, h.pcs
    if h.device_class == "link":
        return h.colour_space, h.pcs
    if sig.startswith("A2B"):
        return h.colour_space, h.pcs
    if sig.startswith("B2A"):
        return h.pcs, h.colour_space
    return h.pcs, h.pcs if sig.startswith("pre") else "    "


def profile_lut(profile, sig: str) -> Icc1Transform:
    """The transform of lut tag ``sig`` of ``profile``.

    Parameters
    ----------
    profile, sig
        As :func:`tag_spaces`.

    Returns
    -------
    Icc1Transform
        As :func:`lut_transform`.
    """
    tag = profile.tags[sig]
    src, dst = tag_spaces(profile, sig)
    return lut_transform(tag.node, f"{profile.where} (tag {sig})", src, dst)


def is_icc1_lut(tag) -> bool:
    """Whether a tag is run by :func:`profile_lut`.

    lut8 / lut16 always, lutAtoB / lutBtoA with a CLUT or a parametric curve (the others keep
    :class:`~appear_cli.iccmax.profile.LutTransform`, matched to the reference on the kit's
    profiles).

    Parameters
    ----------
    tag : Tag
        A profile's tag (``type`` and ``node``).

    Returns
    -------
    bool
        True for the tags run here.
    """
    if tag.type in ("lut8Type", "lut16Type"):
        return True
    return tag.type in _LUT_TYPES and (tag.node.find("CLUT") is not None or
                                       tag.node.find(".//ParametricCurve") is not None)
