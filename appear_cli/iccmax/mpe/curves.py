"""Curve sets: ``CurveSetElement`` with ``SegmentedCurve`` (formula and sampled segments)
and ``SingleSampledCurve`` curves, one per channel (``DuplicateCurve`` reuses one).

Semantics of the reference (``IccMpeBasic.cpp``): a segmented curve applies the first
segment whose ``End`` is >= the input (``-inf`` / ``+inf`` ends are the float32 extremes,
so NaN and +inf pass through unchanged); a sampled segment clips its input to its range and
interpolates linearly, its first sample being the value of the previous segment at the
segment's start (the first listed value is replaced, as the reference does); a single
sampled curve clips or extends linearly outside its range. As in a binary profile (which
stores only the break points between segments), the first segment starts at -inf and a
final formula segment ends at +inf whatever the XML's Start / End say. Sample storage types (uint8,
uint16, float16) are quantised as the binary profile stores them.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.float16 import round_f16
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.xmlsafe import node_numbers, read_data_file, resolve_inside, where_of

F32 = np.float32
F32_MAX = np.finfo(np.float32).max
_NPARAMS = {0: 4, 1: 5, 2: 5, 3: 5, 4: 5, 5: 6, 6: 7, 7: 6}
_ENCODING = {0: "float32", 1: "float16", 2: "uint16", 3: "uint8"}
#: Most parameters read for a FormulaSegment (types 0-7 use at most 7; the rest are ignored
#: as by the reference, but a segment holding millions is refused while it is counted).
MAX_FORMULA_PARAMS = 16


def quantise(values: np.ndarray, storage: int, where: str) -> np.ndarray:
    """Round samples to a storage type as a binary profile would hold them.

    Parameters
    ----------
    values : numpy.ndarray
        The samples (unit range for the integer types).
    storage : int
        ``StorageType``: 0 float32, 1 float16 (icFtoF16: ties away from zero), 2 uint16,
        3 uint8 (rounded half up, clipped, read back as fractions of 65535 / 255).
    where : str
        Named in errors.

    Returns
    -------
    numpy.ndarray
        The values as read back, float32 (float16 values for storage 1).

    Raises
    ------
    AppearError
        Another storage type.
    """
    if storage == 0:
        return values.astype(F32)
    if storage == 1:     # icFtoF16: ties away from zero, not numpy's ties to even
        return round_f16(values)
    if storage == 2:
        return (np.clip(np.floor(values.astype(np.float64) * 65535.0 + 0.5), 0, 65535)
                / 65535.0).astype(F32)
    if storage == 3:
        return (np.clip(np.floor(values.astype(np.float64) * 255.0 + 0.5), 0, 255)
                / 255.0).astype(F32)
    raise AppearError(f"unknown StorageType {storage}", where=where)


def _seg_pos(text: str | None, where: str) -> np.float32:
    if text is None:
        raise AppearError("curve segment without Start/End", where=where)
    t = text.strip().lower()
    if t.startswith("-inf"):
        return F32(-F32_MAX)
    if t.startswith("+inf") or t.startswith("inf"):
        return F32(F32_MAX)
    try:
        return F32(float(text))
    except ValueError:
        raise AppearError(f"bad segment position {text!r}", where=where) from None


def _powf(x, g):
    with np.errstate(all="ignore"):
        return np.power(np.asarray(x, dtype=np.float64), np.float64(g)).astype(F32)


def _near(a, b) -> bool:
    return abs(float(a) - float(b)) < 1.0e-8


class FormulaSegment:
    """``FormulaSegment`` of function type 0..7 (iccMAX parametric segment formulas).

    Parameters
    ----------
    start, end : numpy.float32
        The segment's break points (the first segment's start and a last formula
        segment's end are set to the float32 extremes by :class:`SegmentedCurve`).
    ftype : int
        ``FunctionType``, 0-7.
    params : numpy.ndarray
        The parameters (the first as many as the type uses are kept, as float32).
    where : str
        Named in errors.

    Raises
    ------
    AppearError
        An unsupported type or too few parameters.
    """

    def __init__(self, start, end, ftype: int, params: np.ndarray, where: str):
        if ftype not in _NPARAMS:
            raise AppearError(f"unsupported FunctionType {ftype} in FormulaSegment", where=where)
        need = _NPARAMS[ftype]
        if params.size < need:
            raise AppearError(f"FormulaSegment type {ftype} needs {need} parameters, "
                              f"got {params.size}", where=where)
        self.start, self.end = start, end
        self.type = ftype
        self.p = params[:need].astype(F32)

    def apply(self, v: np.ndarray) -> np.ndarray:
        """Evaluate the segment's formula.

        Parameters
        ----------
        v : numpy.ndarray
            float32 inputs, any shape (the curves' methods below take the same).

        Returns
        -------
        numpy.ndarray
            float32 outputs, the shape of ``v``.
        """
        p = self.p
        with np.errstate(all="ignore"):
            if self.type == 0:
                g, a, b, c = p
                if _near(g, 1.0):
                    if _near(b, 0.0) and _near(c, 0.0):
                        return a * v
                    if _near(b, 0.0):
                        return a * v + c
                    if _near(c, 0.0):
                        return a * v + b
                    return a * v + b + c
                return _powf(a * v + b, g) + c
            if self.type == 1:
                g, a, b, c, d = p
                inner = b * _powf(v, g) + c
                return (a * np.log10(inner.astype(np.float64)).astype(F32) + d).astype(F32)
            if self.type == 2:
                a, b, c, d, e = p
                return (a * _powf_base(b, c * v + d) + e).astype(F32)
            if self.type == 3:
                g, a, b, c, d = p
                t = (b * v + c).astype(np.float64)
                cp = np.where(t <= 0, 0.0, np.power(np.where(t <= 0, 1.0, t), float(g))).astype(F32)
                return (a * cp + d).astype(F32)
            if self.type == 4:
                g, a, b, c, d = p
                x = v if _near(g, 1.0) else _powf(v, g)
                return (a * np.log((d * x - b).astype(np.float64)).astype(F32) + c).astype(F32)
            if self.type == 5:
                g, a, b, c, d, e = p
                x = v if _near(g, 1.0) else _powf(v, g)
                return (e * np.exp(((d * x - c) / a).astype(np.float64)).astype(F32) + b).astype(F32)
            if self.type == 6:
                w, g, a, b, c, d, e = p
                x = v if _near(g, 1.0) else _powf(v, g)
                num = np.maximum(e * x - a, F32(0.0))
                return (d * _powf(num / (b - c * x), w)).astype(F32)
            w, g, a, b, c, d = p
            x = v if _near(g, 1.0) else _powf(v, g)
            ratio = ((a + b * x).astype(np.float64) / (1.0 + (c * x).astype(np.float64)))
            return (d * _powf(ratio, w)).astype(F32)


def _powf_base(b, e):
    with np.errstate(all="ignore"):
        return np.power(np.float64(b), np.asarray(e, dtype=np.float64)).astype(F32)


def _interp(samples: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """The reference's linear interpolation of ``samples`` at float32 positions."""
    last = samples.size - 1
    with np.errstate(invalid="ignore"):
        idx = np.where(np.isfinite(pos), np.floor(pos), 0.0).astype(np.int64)
    idx = np.clip(idx, 0, last)
    rem = (pos - idx.astype(F32)).astype(F32)
    lo_i = np.minimum(idx, last - 1)
    rem_adj = np.where(idx > lo_i, rem + F32(1.0), rem)
    lo = samples[lo_i].astype(np.float64)
    hi = samples[lo_i + 1].astype(np.float64)
    r = rem_adj.astype(np.float64)
    val = ((1.0 - r) * lo + r * hi).astype(F32)
    return np.where(rem == 0, samples[idx], val).astype(F32)


class SampledSegment:
    """``SampledSegment``: samples over [start, end], first sample from the previous segment.

    Parameters
    ----------
    start, end : numpy.float32
        The segment's range (not empty).
    samples : numpy.ndarray
        At least 2 samples, equally spaced over the range (the first is replaced by
        :meth:`begin`).
    where : str
        Named in errors.
    """

    def __init__(self, start, end, samples: np.ndarray, where: str):
        if samples.size < 2:
            raise AppearError("SampledSegment needs at least 2 samples", where=where)
        if float(end) - float(start) == 0.0:
            raise AppearError("SampledSegment with an empty range", where=where)
        self.start, self.end = start, end
        self.samples = samples.astype(F32).copy()
        self.range = F32(end - start)
        self.last = F32(samples.size - 1)

    def begin(self, prev) -> None:
        """Set the first sample to the previous segment's value at this segment's start.

        Parameters
        ----------
        prev : FormulaSegment or SampledSegment
            The segment before this one.
        """
        self.samples[0] = prev.apply(np.array([self.start], dtype=F32))[0]

    def apply(self, v: np.ndarray) -> np.ndarray:
        """Clip to the range and interpolate the samples linearly.

        Parameters
        ----------
        v : numpy.ndarray
            As :meth:`FormulaSegment.apply`.
        """
        with np.errstate(invalid="ignore"):
            v = np.where(v < self.start, self.start, np.where(v > self.end, self.end, v)).astype(F32)
            pos = ((v - self.start) / self.range * self.last).astype(F32)
        return _interp(self.samples, pos)


class SegmentedCurve:
    """A curve made of segments; the first whose end is >= the input applies.

    Parameters
    ----------
    segments : list
        :class:`FormulaSegment` and :class:`SampledSegment` in order, the first a formula
        segment.
    where : str
        Named in errors.

    Raises
    ------
    AppearError
        No segments, or a sampled first segment.
    """

    def __init__(self, segments: list, where: str):
        if not segments:
            raise AppearError("SegmentedCurve without segments", where=where)
        if isinstance(segments[0], SampledSegment):
            raise AppearError("a SegmentedCurve cannot start with a SampledSegment", where=where)
        # A binary profile stores only the break points between segments: the first segment
        # starts at -inf and the last ends at +inf whatever the XML says (the reference's
        # results are those of the binary profile). A sampled last segment keeps its range.
        segments[0].start = F32(-F32_MAX)
        if isinstance(segments[-1], FormulaSegment):
            segments[-1].end = F32(F32_MAX)
        for prev, seg in zip(segments, segments[1:]):
            if isinstance(seg, SampledSegment):
                seg.begin(prev)
        self.segments = segments

    def apply(self, v: np.ndarray) -> np.ndarray:
        """Apply each input's segment (NaN and +inf pass through unchanged).

        Parameters
        ----------
        v : numpy.ndarray
            As :meth:`FormulaSegment.apply`.
        """
        out = v.astype(F32).copy()
        done = np.zeros(v.shape, dtype=bool)
        for seg in self.segments:
            with np.errstate(invalid="ignore"):
                m = ~done & (v <= seg.end)
            if m.any():
                out[m] = seg.apply(v[m])
                done |= m
            if done.all():
                break
        return out


class SingleSampledCurve:
    """``SingleSampledCurve``: samples over [FirstEntry, LastEntry], clipped or extended.

    Parameters
    ----------
    first, last : float
        ``FirstEntry`` and ``LastEntry`` (not equal).
    samples : numpy.ndarray
        At least 2 samples, equally spaced over the range.
    extension : int
        ``ExtensionType``: 0 holds the end samples outside the range, 1 extends the end
        slopes linearly.
    where : str
        Named in errors.
    """

    def __init__(self, first, last, samples: np.ndarray, extension: int, where: str):
        if samples.size < 2:
            raise AppearError("SingleSampledCurve needs at least 2 samples", where=where)
        self.first, self.lastv = F32(first), F32(last)
        self.range = F32(self.lastv - self.first)
        if self.range == 0:
            raise AppearError("SingleSampledCurve with FirstEntry == LastEntry", where=where)
        self.samples = samples.astype(F32)
        self.nlast = F32(samples.size - 1)
        step = self.range / self.nlast
        s = self.samples
        if extension == 0:
            self.lo = (F32(0.0), s[0])
            self.hi = (F32(0.0), s[-1])
        elif extension == 1:
            ls = (s[1] - s[0]) / step
            hs = (s[-1] - s[-2]) / step
            self.lo = (F32(ls), F32(s[0] - ls * self.first))
            self.hi = (F32(hs), F32(s[-1] - hs * self.lastv))
        else:
            raise AppearError(f"unknown ExtensionType {extension}", where=where)

    def apply(self, v: np.ndarray) -> np.ndarray:
        """Interpolate inside the range, extend outside it (NaN stays NaN).

        Parameters
        ----------
        v : numpy.ndarray
            As :meth:`FormulaSegment.apply`.
        """
        with np.errstate(all="ignore"):
            inside = np.clip(v, self.first, self.lastv)
            pos = ((inside - self.first) / self.range * self.nlast).astype(F32)
            out = _interp(self.samples, pos)
            out = np.where(v < self.first, self.lo[0] * v + self.lo[1], out)
            out = np.where(v > self.lastv, self.hi[0] * v + self.hi[1], out)
            out = np.where(np.isnan(v), np.nan, out)
        return out.astype(F32)


def _samples(node, base_dir, where: str, limits: Limits, storage: int) -> np.ndarray:
    fname = node.get("Filename") or node.get("File")
    if fname and fname.lower() not in ("true", "false"):
        path = resolve_inside(base_dir, fname, where)
        fmt = node.get("Format", "text")
        enc = _ENCODING.get(storage, "float32")
        values = read_data_file(path, fmt, enc if fmt == "binary" or storage in (2, 3) else "float32",
                                where, node.get("Endian", "big"), limit=limits.max_samples,
                                what="the cap on curve samples")
    else:
        values = node_numbers(node, where, limit=limits.max_samples, what="the cap on curve samples")
    if values.size > limits.max_samples:
        raise AppearError(f"more than {limits.max_samples} curve samples", where=where)
    return values


def _segmented(node, base_dir, limits: Limits) -> SegmentedCurve:
    segs = []
    for child in node:
        if not isinstance(child.tag, str):
            continue
        w = where_of(child)
        start = _seg_pos(child.get("Start"), w)
        end = _seg_pos(child.get("End"), w)
        if child.tag == "FormulaSegment":
            try:
                ftype = int(child.get("FunctionType", ""))
            except ValueError:
                raise AppearError("FormulaSegment needs an integer FunctionType", where=w) from None
            segs.append(FormulaSegment(start, end, ftype,
                                       node_numbers(child, w, limit=MAX_FORMULA_PARAMS,
                                                    what="a FormulaSegment"), w))
        elif child.tag == "SampledSegment":
            segs.append(SampledSegment(start, end, _samples(child, base_dir, w, limits, 0), w))
        else:
            raise AppearError(f"unknown curve segment <{child.tag}>", where=w)
    return SegmentedCurve(segs, where_of(node))


def _single(node, base_dir, limits: Limits) -> SingleSampledCurve:
    w = where_of(node)
    try:
        first = float(node.get("FirstEntry"))
        last = float(node.get("LastEntry"))
        storage = int(node.get("StorageType", "0"))
        ext = int(node.get("ExtensionType", "0"))
    except (TypeError, ValueError):
        raise AppearError("SingleSampledCurve needs numeric FirstEntry, LastEntry, "
                          "StorageType, ExtensionType", where=w) from None
    values = _samples(node, base_dir, w, limits, storage)
    values = quantise(values, storage, w)
    return SingleSampledCurve(first, last, values, ext, w)


#: The reference's ICC_MAXCALCCURVESIZE.
MAX_CALC_CURVE = 16384


def _sampled_calculator(node, base_dir, limits: Limits) -> SingleSampledCurve:
    """``SampledCalculatorCurve``: a 1-in/1-out calculator sampled at DesiredSize points
    over [FirstEntry, LastEntry] (float32 positions i / (n-1) * range + first), then used
    as a clipped single sampled curve, as the reference's ``Begin`` does."""
    from appear_cli.iccmax.mpe.calculator import parse_calculator

    w = where_of(node)
    try:
        first = F32(float(node.get("FirstEntry")))
        last = F32(float(node.get("LastEntry")))
        size = int(node.get("DesiredSize"))
    except (TypeError, ValueError):
        raise AppearError("SampledCalculatorCurve needs FirstEntry, LastEntry, DesiredSize",
                          where=w) from None
    if size < 2:
        raise AppearError("SampledCalculatorCurve DesiredSize must be at least 2", where=w)
    size = min(size, MAX_CALC_CURVE)
    calc_node = node.find("CalculatorElement")
    if calc_node is None:
        raise AppearError("SampledCalculatorCurve without a CalculatorElement", where=w)
    calc = parse_calculator(calc_node, base_dir, limits)
    if (calc.n_in, calc.n_out) != (1, 1):
        raise AppearError("the calculator of a SampledCalculatorCurve must be 1 in, 1 out", where=w)
    nl = F32(size - 1)
    rng = F32(last - first)
    src = (np.arange(size, dtype=F32) / nl * rng + first).astype(F32)
    samples = calc.apply_cf(src[None, :])[0]
    return SingleSampledCurve(first, last, samples, 0, w)


#: Curve kinds of a curve set (or a tone map's luminance curve).
CURVES = ("SegmentedCurve", "SingleSampledCurve", "SampledCalculatorCurve")


def parse_curve(node, base_dir, limits: Limits = DEFAULT_LIMITS):
    """Parse one curve node: SegmentedCurve, SingleSampledCurve or SampledCalculatorCurve.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`, for a curve of :data:`CURVES`.

    Returns
    -------
    SegmentedCurve or SingleSampledCurve
        A sampled calculator curve is sampled once into a single sampled curve.

    Raises
    ------
    AppearError
        An unknown curve, or one that is not well formed.
    """
    if node.tag == "SegmentedCurve":
        return _segmented(node, base_dir, limits)
    if node.tag == "SingleSampledCurve":
        return _single(node, base_dir, limits)
    if node.tag == "SampledCalculatorCurve":
        return _sampled_calculator(node, base_dir, limits)
    raise AppearError(f"unknown curve <{node.tag}>", where=where_of(node))


class CurveSetElement(Element):
    """One curve per channel (n_in == n_out).

    Parameters
    ----------
    curves : list
        The curves, one a channel (:func:`parse_curve`; a duplicated curve appears twice).
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "CurveSetElement"

    def __init__(self, curves: list, name=None, where=""):
        super().__init__(len(curves), len(curves), name, where)
        self.curves = curves

    def apply_cf(self, X, env=None, tracer=None):
        out = np.empty(X.shape, dtype=F32)
        for i, c in enumerate(self.curves):
            out[i] = c.apply(X[i])
        return out


def parse_curve_set(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> CurveSetElement:
    """Parse a ``CurveSetElement``: a curve (or ``DuplicateCurve``) a channel.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`; each curve is read by
        :func:`parse_curve` with them.

    Returns
    -------
    CurveSetElement
        ``DuplicateCurve`` reuses the earlier curve its ``Index`` names.

    Raises
    ------
    AppearError
        Inputs not equal to outputs, not one curve a channel, a bad ``DuplicateCurve``
        index, or a curve that does not parse.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in != n_out:
        raise AppearError("CurveSetElement needs InputChannels == OutputChannels", where=w)
    curves = []
    for child in node:
        if not isinstance(child.tag, str):
            continue
        if len(curves) >= n_in:
            raise AppearError(f"CurveSetElement has more than {n_in} curves", where=where_of(child))
        if child.tag in CURVES:
            curves.append(parse_curve(child, base_dir, limits))
        elif child.tag == "DuplicateCurve":
            try:
                k = int(child.get("Index", ""))
            except ValueError:
                raise AppearError("DuplicateCurve needs an Index", where=where_of(child)) from None
            if not 0 <= k < len(curves):
                raise AppearError(f"DuplicateCurve Index {k} does not name an earlier curve",
                                  where=where_of(child))
            curves.append(curves[k])
        else:
            raise AppearError(f"unknown curve <{child.tag}> in CurveSetElement", where=where_of(child))
    if len(curves) != n_in:
        raise AppearError(f"CurveSetElement has {len(curves)} curves for {n_in} channels", where=w)
    return CurveSetElement(curves, node.get("Name"), w)
