"""``ToneMapElement``: n colour channels plus a luminance channel -> n channels.

As the reference's ``CIccMpeToneMap``: the luminance curve (any curve of a curve set) maps
the last input to ``lum``; each output is ``p0 * lum * (x_i + p1) + p2`` (tone-map
function type 0, float32), ``DuplicateFunction`` reusing an earlier function.
"""

from __future__ import annotations

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.mpe.base import DEFAULT_LIMITS, Element, Limits, channels
from appear_cli.iccmax.mpe.curves import CURVES, parse_curve
from appear_cli.iccmax.xmlsafe import node_numbers, where_of

F32 = np.float32


class ToneMapElement(Element):
    """A tone map: n colour channels and a luminance channel (the last) -> n channels.

    Parameters
    ----------
    curve : object
        The luminance curve (a curve of :data:`~appear_cli.iccmax.mpe.curves.CURVES`).
    params : list of numpy.ndarray
        One ``(p0, p1, p2)`` a colour channel: output ``p0 * lum * (x_i + p1) + p2``.
    name : str or None, optional
        The element's name.
    where : str, optional
        Named in errors.
    """

    kind = "ToneMapElement"

    def __init__(self, curve, params: list, name=None, where=""):
        super().__init__(len(params) + 1, len(params), name, where)
        self.curve = curve
        self.params = [p.astype(F32) for p in params]

    def apply_cf(self, X, env=None, tracer=None):
        lum = self.curve.apply(X[self.n_out])
        out = np.empty((self.n_out, X.shape[1]), dtype=F32)
        with np.errstate(all="ignore"):
            for i, p in enumerate(self.params):
                out[i] = p[0] * lum * (X[i] + p[1]) + p[2]
        return out


def parse_tonemap(node, base_dir, limits: Limits = DEFAULT_LIMITS) -> ToneMapElement:
    """Parse a ``ToneMapElement``: its ``LuminanceCurve`` and ``ToneMapFunctions``.

    Parameters
    ----------
    node, base_dir, limits
        As :func:`~appear_cli.iccmax.mpe.parse_element`; the luminance curve is read with
        the same folder and caps.

    Returns
    -------
    ToneMapElement
        ``DuplicateFunction`` entries reuse the earlier function they name.

    Raises
    ------
    AppearError
        Inputs not outputs + 1, no luminance curve, a function type other than 0, too few
        parameters, a bad ``DuplicateFunction`` index, not one function an output.
    """
    w = where_of(node)
    n_in, n_out = channels(node, w, limits)
    if n_in != n_out + 1:
        raise AppearError("ToneMapElement needs InputChannels == OutputChannels + 1", where=w)
    lum = node.find("LuminanceCurve")
    cnode = None if lum is None else next((c for c in lum if isinstance(c.tag, str)), None)
    if cnode is None or cnode.tag not in CURVES:
        raise AppearError("ToneMapElement without a LuminanceCurve", where=w)
    curve = parse_curve(cnode, base_dir, limits)
    funcs = node.find("ToneMapFunctions")
    params = []
    for f in (funcs if funcs is not None else []):
        if not isinstance(f.tag, str):
            continue
        fw = where_of(f)
        if len(params) >= n_out:
            raise AppearError("too many tone map functions", where=fw)
        if f.tag == "DuplicateFunction":
            try:
                k = int(f.get("Index", ""))
            except ValueError:
                raise AppearError("DuplicateFunction needs an Index", where=fw) from None
            if not 0 <= k < len(params):
                raise AppearError(f"DuplicateFunction Index {k} does not name an earlier function",
                                  where=fw)
            params.append(params[k])
        elif f.tag == "ToneMapFunction":
            if f.get("FunctionType", "") != "0":
                raise AppearError("unsupported tone map FunctionType (0 is defined)", where=fw)
            p = node_numbers(f, fw, limit=3, what="a tone map function")
            if p.size < 3:
                raise AppearError("tone map function needs 3 parameters", where=fw)
            params.append(p[:3])
        else:
            raise AppearError(f"unknown tone map function <{f.tag}>", where=fw)
    if len(params) != n_out:
        raise AppearError(f"ToneMapElement has {len(params)} functions for {n_out} channels", where=w)
    return ToneMapElement(curve, params, node.get("Name"), w)
