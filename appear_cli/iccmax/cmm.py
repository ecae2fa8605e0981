"""Transform chains: device -> PCS -> device, PCS connections, MID -> MVIS through the MCS.

A :class:`Chain` is built from a list of :class:`Link` (a profile, its rendering intent,
its own CMM environment variables, optionally a 'pcc' profile whose connection conditions
replace the profile's), following the ICC reference CMM (DemoIccMAX ``CIccNamedColorCmm``,
``CIccXform::Create``, ``CIccPcsXform``) so that it computes what the reference computes:

* which tag a profile contributes (A2Bx / B2Ax, D2Bx / B2Dx for a spectral PCS, A2M0 for a
  MID profile, M2Bx / M2Sx for an MVIS profile) from its class, the intent and the
  direction, with the reference's fall-backs;
* between two profiles a PCS connection (:mod:`appear_cli.iccmax.pcs`): Lab <-> XYZ,
  spectral resampling, reflectance -> XYZ under the connection conditions' illuminant and
  observer, the custom-to-standard (c2sp) and standard-to-custom (s2cp) PCC conversions,
  absolute-intent media white scaling; for MID -> MVIS the multiplex connection, whose
  channels are matched by name (the ``mcta`` tags), missing ones taking the MVIS profile's
  defaults (``mdv ``);
* environment variables given to each profile alone (the seed's Article VI; the reference's
  ``-ENV:`` arguments).

The rendering of MVIS profiles (seed Listing B.3) and the MCS channel names are the
seed's Article VI. :func:`apply_profiles` runs a chain over a TIFF image or a colour data
file, streaming block by block.

Values inside a chain are in the reference's internal encoding (see
:func:`appear_cli.iccmax.pcs.to_internal`); :meth:`Chain.run` takes data as written in a
data file (``input_encoding``) and returns it in ``output_encoding``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax import pcs
from appear_cli.iccmax.pcs import ConnectionConditions, Steps, f32
from appear_cli.io.colordata import space_channels

#: Lookup-table kinds, numbered as the reference's intent argument (intent + 10 * kind).
LUT_KINDS = {0: "color", 1: "color-only", 2: "colorimetric", 3: "spectral", 8: "mcs"}

ABSOLUTE = 3
RELATIVE = 1
PERCEPTUAL = 0

_DEVICE = {"XYZ ": "dXYZ", "Lab ": "dLab"}


def _channels(space: str, profile=None) -> int:
    if space in ("dXYZ", "dLab"):
        return 3
    return space_channels(space) if space else 0


def _pcs_like(space: str) -> bool:
    return pcs.is_pcs(space)


def _compatible(a: str, b: str) -> bool:
    """The reference's IsCompatSpace || IsNChannelCompat (plus device XYZ/Lab aliases)."""
    a2 = {"dXYZ": "XYZ ", "dLab": "Lab "}.get(a, a)
    b2 = {"dXYZ": "XYZ ", "dLab": "Lab "}.get(b, b)
    if a2 == b2:
        return True
    if _pcs_like(a2) and _pcs_like(b2):
        return True
    if a2.startswith("mc") and b2.startswith("mc"):
        return True
    for x, y in ((a2, b2), (b2, a2)):
        if x.startswith("nc") and space_channels(x) == _channels(y):
            return True
    return False


@dataclass
class Link:
    """One profile of a chain: ``profile`` (path or Profile), ``intent`` as the reference
    takes it (0-3, plus 10 x kind: 13 = intent 3 without D2B/B2D tags, 80 = MCS), ``env``
    (name -> value, for this profile alone), ``pcc`` (path or Profile) replacing the
    connection conditions."""

    profile: object
    intent: int | None = None
    env: dict = field(default_factory=dict)
    pcc: object = None


def _load(p):
    from appear_cli.iccmax.profile import Profile, load_profile

    return p if isinstance(p, Profile) else load_profile(p)


def _fixed(v) -> np.ndarray:
    """s15Fixed16 representation (the reference compares white points as fixed numbers)."""
    return np.floor(np.asarray(v, dtype=np.float64) * 65536.0 + 0.5)


class Xform:
    """One profile's transform in a chain (the reference's CIccXformMpe)."""

    def __init__(self, profile, is_input: bool, intent: int, tag_intent: int, tag: str,
                 use_spectral: bool, abs_to_rel: bool, mcs: str | None,
                 cc: ConnectionConditions, env: dict):
        self.profile = profile
        self.is_input = is_input
        self.intent = intent
        self.tag_intent = tag_intent
        self.tag = tag
        self.use_spectral = use_spectral
        self.abs_to_rel = abs_to_rel
        self.mcs = mcs
        self.cc = cc
        self.env = dict(env)
        self.chain = profile.transform(tag)
        self.src_pcs_conversion = True
        self.dst_pcs_conversion = True
        self.adjust = False
        self.pcs_scale = np.ones(3)
        self.pcs_offset = np.zeros(3)

    def __repr__(self) -> str:
        return (f"Xform({self.profile.path.name} {self.tag}, input={self.is_input}, "
                f"intent={self.intent}, {self.src_space()!r}->{self.dst_space()!r})")

    @property
    def header(self):
        return self.profile.header

    @property
    def is_abstract(self) -> bool:
        return self.header.device_class == "abst"

    # spaces ---------------------------------------------------------------------------
    def _device(self, space: str) -> str:
        if self.header.device_class != "abst":
            return _DEVICE.get(space, space)
        return space

    def src_space(self) -> str:
        h = self.header
        if self.is_input:
            if self.mcs == "from":
                return h.mcs
            return self._device(h.colour_space)
        if not self.use_spectral or not h.spectral_pcs:
            return h.pcs
        return h.spectral_pcs

    def dst_space(self) -> str:
        h = self.header
        if self.mcs == "to":
            return h.mcs
        if self.is_input:
            return h.spectral_pcs if (self.use_spectral and h.spectral_pcs) else h.pcs
        return self._device(h.colour_space)

    def n_src(self) -> int:
        h = self.header
        if self.mcs == "from":
            return h.mcs_channels
        if self.is_input:
            return h.colour_channels
        if not self.use_spectral or not h.spectral_pcs:
            return h.pcs_channels
        return h.spectral_channels

    def n_dst(self) -> int:
        h = self.header
        if self.mcs == "to":
            return h.mcs_channels
        if not self.is_input:
            return h.colour_channels
        if not self.use_spectral or not h.spectral_pcs:
            return h.pcs_channels
        return h.spectral_channels

    # begin ----------------------------------------------------------------------------
    def begin(self) -> None:
        """Absolute-intent media white scaling (CIccXform::Begin)."""
        if self.intent != ABSOLUTE:
            return
        media, _ = self.cc.media_white_xyz()
        illum = self.cc.norm_illuminant_xyz()
        if np.array_equal(_fixed(media), _fixed(illum)):
            return
        if not pcs.is_pcs(self.header.pcs):
            return
        self.adjust = True
        self.pcs_scale = f32(illum / media) if not self.is_input else f32(media / illum)
        self.pcs_offset = np.zeros(3)

    def _adjust_pcs(self, x: np.ndarray) -> np.ndarray:
        """CIccXform::AdjustPCS on internal PCS values."""
        lab = self.header.pcs == "Lab "
        if lab:
            xyz = pcs.lab_to_xyz(pcs.lab_from_internal(x), pcs.D50) * pcs.XYZ_TO_INTERNAL
        else:
            xyz = x
        y = xyz * self.pcs_scale + self.pcs_offset
        if lab:
            return pcs.lab_to_internal(pcs.xyz_to_lab(y * pcs.XYZ_FROM_INTERNAL, pcs.D50))
        return np.maximum(y, 0.0)

    # apply ----------------------------------------------------------------------------
    @property
    def label(self) -> str:
        """``profile-file tag``, naming this transform in traces."""
        return f"{self.profile.path.name} {self.tag}"

    def apply(self, x: np.ndarray, tracer=None) -> np.ndarray:
        """Internal-encoded (N, n_src) -> (N, n_dst) (CIccXformMpe::Apply).

        ``tracer`` (a :class:`~appear_cli.iccmax.chaintrace.ChainTracer`, one pixel):
        the element chain runs element by element, its calculators traced.
        """
        skip_abs = self.intent == ABSOLUTE and self.intent == self.tag_intent
        if getattr(self.chain, "internal_pcs", False):  # lutAtoB / lutBtoA (CIccXform3DLut)
            if not self.is_input and self.src_pcs_conversion and self.adjust:
                x = self._adjust_pcs(x)
            y = np.asarray(self.chain.apply(x), dtype=np.float64)
            if self.is_input and self.dst_pcs_conversion and self.adjust:
                y = self._adjust_pcs(y)
            return y
        if not self.is_input:
            if not skip_abs and self.src_pcs_conversion and self.adjust:
                x = self._adjust_pcs(x)
            space = self.src_space()
            if space == "XYZ ":
                x = pcs.xyz_from_internal(x)
            elif space == "Lab ":
                x = pcs.lab_from_internal(x)
        x = np.asarray(x, dtype=np.float32)
        if tracer is None:
            y = self.chain.apply(x, env=self.env)
        else:
            y = tracer.run_elements(self.chain, x, self.env, self.label)
        if self.is_input:
            space = self.dst_space()
            if space == "XYZ ":
                y = pcs.xyz_to_internal(y)
            elif space == "Lab ":
                y = pcs.lab_to_internal(y)
            if not skip_abs and self.dst_pcs_conversion and self.adjust:
                y = self._adjust_pcs(y)
        return y


_REF_BLACK = np.array([0.00336, 0.0034731, 0.00287])
_REF_WHITE = np.array([0.9642, 1.0, 0.8249])


class NamedXform(Xform):
    """A named colour profile's ``ncl2`` array as the first transform: colour names and
    tints -> spectral PCS (when the profile has one and D2B tags are allowed) or PCS
    (CIccXformNamedColor with CIccArrayNamedColor / CIccStructNamedColor::GetTint)."""

    def __init__(self, profile, intent: int, use_spectral: bool, cc: ConnectionConditions,
                 env: dict):
        self.profile = profile
        self.is_input = True
        self.intent = intent
        self.tag_intent = intent
        self.tag = "ncl2"
        self.use_spectral = use_spectral
        self.abs_to_rel = False
        self.mcs = None
        self.cc = cc
        self.env = dict(env)
        self.chain = None
        self.src_pcs_conversion = True
        self.dst_pcs_conversion = True
        self.adjust = False
        self.pcs_scale = np.ones(3)
        self.pcs_offset = np.zeros(3)
        colours = profile.named_colours
        if not colours:
            raise AppearError("named colour profile has no ncl2 colours", where=profile.where)
        self.colours = colours

    def src_space(self) -> str:
        return "nmcl"

    def n_src(self) -> int:
        return 1

    def begin(self) -> None:
        super().begin()
        if self.intent == PERCEPTUAL and pcs.is_colorimetric(self.header.pcs) and \
                not self.use_spectral:  # no perceptual handling: v2 black point to v4
            self.adjust = True
            self.pcs_scale = f32(1.0 - _REF_BLACK / _REF_WHITE)
            self.pcs_offset = f32(_REF_BLACK * 32768.0 / 65535.0)

    def _tint(self, colour, tint: float, member: str, n: int) -> np.ndarray:
        """CIccStructNamedColor::GetTint: interpolate between tint steps (and tint zero)."""
        where = self.profile.where
        data = colour.spectral if member == "spec" else colour.pcs
        if data is None or data.size < n or data.size % n:
            raise AppearError(f"named colour {colour.name!r} has no {member.strip()} values "
                              f"of {n} channels", where=where)
        entries = data.size // n
        F = np.float32
        tint = F(min(max(float(np.float32(tint)), 0.0), 1.0))
        if colour.tint is not None:  # ValuePos, in float32 as the reference
            t = colour.tint.astype(np.float32)
            if t.size != entries:
                raise AppearError(f"named colour {colour.name!r}: {t.size} tints for {entries} "
                                  "steps", where=where)
            no_zero = t[0] != 0.0
            if tint < t[0]:
                pos = F(tint / t[0]) - F(1.0)
            else:
                pos = None
                for i in range(1, t.size):
                    if tint <= t[i]:
                        pos = F(F(tint - t[i - 1]) / F(t[i] - t[i - 1])) + F(i) - F(1.0)
                        break
                if pos is None:
                    if t.size == 1 and tint <= t[0]:
                        pos = F(0.0)
                    else:
                        raise AppearError(f"tint {tint} beyond the tints of "
                                          f"{colour.name!r}", where=where)
            pos = F(F(pos + F(1.0)) / F(entries)) if no_zero else F(pos / F(entries - 1))
        else:
            no_zero, pos = True, tint
        zero = None
        if no_zero:
            zc = self.colours.get("")
            zdata = None if zc is None else (zc.spectral if member == "spec" else zc.pcs)
            if zdata is None or zdata.size != n:
                raise AppearError("named colours need the tint-zero entry (tnt0) with "
                                  f"{n} {member.strip()} values", where=where)
            zero = zdata
        vectors = data.reshape(entries, n)
        if zero is not None:
            vectors = np.vstack([zero[None, :], vectors])
        k = vectors.shape[0]
        if k < 2:
            return f32(vectors[0])
        pos = F(min(max(pos, 0.0), 1.0))
        fpos = F(F(k - 1) * pos)
        ipos = int(fpos)
        x = np.float32(fpos - ipos)
        if ipos == k - 1:
            ipos, x = ipos - 1, np.float32(1.0)
        lo = vectors[ipos].astype(np.float32)
        hi = vectors[ipos + 1].astype(np.float32)
        return (lo * (np.float32(1.0) - x) + hi * x).astype(np.float64)  # float32 arithmetic

    def apply_named(self, names: list[str], tints) -> np.ndarray:
        """(N,) names and tints -> (N, n_dst) values in the internal encoding."""
        space = self.dst_space()
        n = self.n_dst()
        out = np.empty((len(names), n))
        for i, (name, tint) in enumerate(zip(names, np.ravel(tints))):
            colour = self.colours.get(name) if name else None
            if colour is None:
                raise AppearError(f"colour {name!r} is not in the profile",
                                  where=self.profile.where)
            if self.use_spectral:
                out[i] = self._tint(colour, tint, "spec", n)
            else:
                out[i] = self._tint(colour, tint, "pcs ", n)
        if not self.use_spectral:
            out = pcs.lab_to_internal(out) if space == "Lab " else pcs.xyz_to_internal(out)
            if self.adjust:
                out = self._adjust_pcs(out)
        return out

    def apply(self, x):
        raise AppearError("a named colour profile takes colour names; give a named colour "
                          "data file ('nmcl')", where=self.profile.where)


# ----------------------------------------------------------------------------- tag choice


def _find(profile, *sigs):
    for s in sigs:
        if profile.is_transform(s):
            return s
    return None


def _select_colour_tag(profile, is_input: bool, intent: int, kind: str, use_d2b: bool):
    """The reference's CIccXform::Create for colour lookups: (tag, tag_intent, spectral, abs_to_rel)."""
    h = profile.header
    tag_intent = intent
    use_spectral = False
    abs_to_rel = False
    use_colorimetric = True
    if kind == "spectral":
        use_d2b, use_colorimetric = True, False
    tag = None
    if is_input:
        if use_d2b:
            if h.spectral_pcs and kind != "colorimetric":
                tag = _find(profile, f"D2B{tag_intent}")
                if tag is None and tag_intent == ABSOLUTE:
                    tag = _find(profile, "D2B1")
                    if tag:
                        tag_intent = RELATIVE
                elif tag is None and tag_intent == RELATIVE:
                    tag = _find(profile, "D2B3")
                    if tag:
                        tag_intent, abs_to_rel = ABSOLUTE, True
                if tag:
                    use_spectral = True
                if tag is None:
                    tag = _find(profile, "D2B0", "D2B1")
                if tag is None:
                    tag = _find(profile, "D2B3")
                    if tag:
                        tag_intent, abs_to_rel = ABSOLUTE, True
        if use_colorimetric:
            if tag is None:
                tag = _find(profile, f"A2B{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, "A2B1")
                if tag:
                    tag_intent = RELATIVE
            elif tag is None and tag_intent == RELATIVE:
                tag = _find(profile, "A2B3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is None:
                tag = _find(profile, "A2B0", "A2B1")
            if tag is None:
                tag = _find(profile, "A2B3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
    else:
        if kind == "colorimetric":
            use_d2b = False
        if use_d2b:
            tag = _find(profile, f"B2D{tag_intent}")
            if tag is None:
                tag = _find(profile, "B2D0")
            if tag is None:
                tag = _find(profile, "B2D1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2D3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag:
                use_spectral = True
        if use_colorimetric:
            if tag is None:
                tag = _find(profile, f"B2A{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, "B2A1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2A0")
            if tag is None:
                tag = _find(profile, "B2A1")
                if tag:
                    tag_intent = RELATIVE
            if tag is None:
                tag = _find(profile, "B2A3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
    return tag, tag_intent, use_spectral, abs_to_rel


def _select_mcs_tag(profile, intent: int):
    """MCS lookups: (tag, is_input, mcs, tag_intent, spectral, abs_to_rel)."""
    h = profile.header
    cls = h.device_class
    tag_intent, use_spectral, abs_to_rel = intent, False, False
    if cls in ("mid ", "scnr"):
        return _find(profile, "A2M0"), True, "to", tag_intent, False, False
    if cls == "mvis":
        tag = None
        for prefix, spectral in (("M2S", True), ("M2B", False)):
            if tag is not None:
                break
            if spectral and not h.spectral_pcs:
                continue
            if not spectral and not h.pcs:
                continue
            tag = _find(profile, f"{prefix}{tag_intent}")
            if tag is None and tag_intent == ABSOLUTE:
                tag = _find(profile, f"{prefix}1")
                if tag:
                    tag_intent = RELATIVE
            elif tag is None and tag_intent != ABSOLUTE:
                tag = _find(profile, f"{prefix}3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is None:
                tag = _find(profile, f"{prefix}0", f"{prefix}1")
            if tag is None:
                tag = _find(profile, f"{prefix}3")
                if tag:
                    tag_intent, abs_to_rel = ABSOLUTE, True
            if tag is not None:
                use_spectral = spectral
        return tag, True, "from", tag_intent, use_spectral, abs_to_rel
    if cls == "mlnk":
        return _find(profile, "M2A0"), False, "from", tag_intent, False, False
    return None, True, None, tag_intent, False, False


# ----------------------------------------------------------------------------- chain


def _pcc_step(chain, env, label: str = "PCS connection"):
    """A c2sp / s2cp chain as a PCS step: a lone matrix without offset becomes a matrix
    step that concatenates with its neighbours (as the reference's pushXYZConvert does).
    ``label`` names the chain in traces."""
    elements = list(chain) if hasattr(chain, "__iter__") else []
    if len(elements) == 1 and getattr(elements[0], "kind", "") == "MatrixElement":
        matrix = getattr(elements[0], "matrix", None)
        offset = getattr(elements[0], "offset", None)
        if matrix is not None and (offset is None or not np.any(offset)):
            return pcs.Matrix(matrix)
    step = pcs.ElementStep(chain, env)
    step.label = label
    return step


def _apply_stage(stage, x: np.ndarray, tracer=None) -> np.ndarray:
    """One stage of a chain (an Xform or PCS Steps); with ``tracer`` the element chains
    inside it (the profile's tag, c2sp / s2cp steps) are traced."""
    if tracer is None:
        return stage.apply(x)
    if isinstance(stage, Xform):
        return stage.apply(x, tracer)
    for step in stage.steps:
        if isinstance(step, pcs.ElementStep):
            y = tracer.run_elements(step.chain, x, step.env,
                                    getattr(step, "label", "PCS connection"))
            x = np.asarray(y, dtype=np.float64)
        else:
            x = step.apply(x)
    return x



class Chain:
    """A transform chain built like the reference's CIccNamedColorCmm (see module docstring).

    ``src_space`` is the data's colour space signature ('' when unknown, e.g. TIFF input,
    then the first profile's direction is ``first_input``). After construction the chain
    is ready: ``dst_space``, ``n_in``, ``n_out`` tell its ends.
    """

    def __init__(self, links: list[Link], src_space: str = "", first_input: bool | None = None):
        if not links:
            raise AppearError("a chain needs at least one profile")
        self.links = [l if isinstance(l, Link) else Link(l) for l in links]
        profiles = [_load(l.profile) for l in self.links]
        if first_input is None:
            first_input = not pcs.is_pcs(src_space) if src_space else True
            if not first_input and profiles[0].header.device_class != "abst" and \
                    pcs.is_pcs(profiles[0].header.colour_space):
                first_input = True
        self.first_input = first_input
        self.data_space = src_space
        self.xforms: list[Xform] = []
        last_input = not first_input
        last_space = ""
        src = src_space
        last_intent = None
        for link, prof in zip(self.links, profiles):
            is_input = not last_input
            intent_arg = link.intent
            use_d2b = True
            kind = "color"
            if intent_arg is not None:
                rest = abs(int(intent_arg)) % 1000
                ktype = rest // 10
                intent = rest % 10
                if ktype == 1:
                    use_d2b = False
                elif ktype == 8:
                    kind = "mcs"
                elif ktype == 2:
                    kind = "colorimetric"
                elif ktype == 3:
                    kind = "spectral"
                elif ktype not in (0, 4):
                    raise AppearError(f"intent {intent_arg}: lookup kind {ktype} is not supported",
                                      where=prof.where)
            else:
                intent = None
            h = prof.header
            if h.device_class in ("mid ", "mlnk", "mvis"):
                kind = "mcs"
                if h.device_class != "mvis":
                    intent = PERCEPTUAL
            where = prof.where
            cc = ConnectionConditions(_load(link.pcc)) if link.pcc is not None else \
                ConnectionConditions(prof)
            if kind == "mcs":
                if h.device_class not in ("mid ", "scnr", "mvis", "mlnk"):
                    raise AppearError(f"a {h.device_class!r} profile cannot connect through an "
                                      "MCS", where=where)
                if h.device_class == "mid ":
                    nsrc = h.colour_space
                elif h.device_class == "mvis":
                    nsrc = h.mcs
                    is_input = True
                else:
                    nsrc = h.mcs
            else:
                if is_input:
                    nsrc = h.colour_space
                    if (use_d2b or not h.pcs) and h.spectral_pcs and kind != "colorimetric":
                        use_d2b = True
                else:
                    if h.device_class == "link":
                        raise AppearError("a device link profile can only start a chain",
                                          where=where)
                    if h.device_class == "abst":
                        is_input, intent = True, PERCEPTUAL
                    if (use_d2b or not h.pcs) and h.spectral_pcs and kind != "colorimetric":
                        nsrc = h.spectral_pcs
                        use_d2b = True
                    else:
                        nsrc = h.pcs
            if h.device_class == "nmcl":
                if self.xforms:
                    raise AppearError("a named colour profile can only start a chain",
                                      where=where)
                if src and src != "nmcl":
                    raise AppearError(f"a named colour profile takes named colour data, not "
                                      f"{src!r}", where=where)
                spectral = bool(use_d2b and h.spectral_pcs and kind != "colorimetric")
                x = NamedXform(prof, h.rendering_intent if intent is None else intent,
                               spectral, cc, link.env)
                last_space, last_intent, last_input = x.dst_space(), x.intent, True
                self.xforms.append(x)
                continue
            if not self.xforms:
                if src and not _compatible(src, nsrc):
                    raise AppearError(f"the data's colour space {src!r} does not connect to "
                                      f"the profile's input space {nsrc!r}", where=where)
            elif not _compatible(last_space, nsrc):
                raise AppearError(f"the chain does not connect: the previous profile gives "
                                  f"{last_space!r}, this one takes {nsrc!r}", where=where)
            if intent is None:
                intent = h.rendering_intent if is_input else (last_intent or PERCEPTUAL)
            x = self._create(prof, is_input, intent, kind, use_d2b, cc, link.env)
            last_space = x.dst_space()
            last_intent = intent
            if h.device_class == "link":
                is_input = False
            last_input = is_input if h.device_class != "mvis" else True
            self.xforms.append(x)
        first = self.xforms[0]
        if src_space and pcs.is_colorimetric(src_space) and not first.is_input and \
                pcs.is_spectral(first.src_space()):
            raise AppearError(f"{src_space.strip()} data cannot feed the spectral PCS "
                              f"transform {first.tag} ({first.src_space()!r}); give spectral "
                              "data or use the colorimetric B2Ax tags (intent + 10)",
                              where=first.profile.where)
        for x in self.xforms:
            x.begin()
        self.stages = self._connect()

    # creation -------------------------------------------------------------------------
    @staticmethod
    def _create(prof, is_input, intent, kind, use_d2b, cc, env) -> Xform:
        h = prof.header
        if h.device_class == "link":
            intent_used = PERCEPTUAL
        else:
            intent_used = intent
        tag_intent = PERCEPTUAL if intent is None else intent
        if kind == "mcs":
            tag, is_input, mcs, tag_intent, spectral, abs_to_rel = _select_mcs_tag(prof, tag_intent)
            if tag is None or not h.mcs:
                raise AppearError("profile has no MCS transform tag (A2M0 / M2Bx / M2Sx)",
                                  where=prof.where)
            return Xform(prof, is_input, intent_used, tag_intent, tag, spectral, abs_to_rel, mcs,
                         cc, env)
        tag, tag_intent, spectral, abs_to_rel = _select_colour_tag(
            prof, is_input, tag_intent, kind, use_d2b)
        if tag is None:
            want = "A2Bx / D2Bx" if is_input else "B2Ax / B2Dx"
            raise AppearError(f"profile has no multiProcessElement {want} tag for intent "
                              f"{intent}", where=prof.where)
        return Xform(prof, is_input, intent_used, tag_intent, tag, spectral, abs_to_rel, None,
                     cc, env)

    # connections ----------------------------------------------------------------------
    def _connect(self) -> list:
        """CIccCmm::CheckPCSConnections: PCS steps between (and around) the transforms."""
        xs = self.xforms
        stages: list = []
        first = xs[0]
        if not first.is_input and pcs.is_colorimetric(first.src_space()) and \
                self.data_space and self.data_space != first.src_space():
            steps = self._connect_first(first, self.data_space)
            if steps:
                stages.append(steps)
        stages.append(first)
        for last, nxt in zip(xs, xs[1:]):
            if (last.is_input and last.mcs and nxt.mcs) or \
                    pcs.is_pcs(last.dst_space()) or pcs.is_pcs(nxt.src_space()):
                last.dst_pcs_conversion = False
                nxt.src_pcs_conversion = False
                steps = self._connect_pair(last, nxt).optimise()
                if steps:
                    stages.append(steps)
            stages.append(nxt)
        last = xs[-1]
        if last.is_input and pcs.is_colorimetric(last.dst_space()) and last.adjust and \
                not last.dst_pcs_conversion:
            steps = Steps()
            space = last.dst_space()
            if space == "Lab ":
                steps.push(pcs.LabToXYZ(tuple(last.cc.norm_illuminant_xyz())))
            steps.push(pcs.scale(last.pcs_scale))
            steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
            stages.append(steps.optimise())
        return stages

    @staticmethod
    def _connect_first(x: Xform, src: str) -> Steps:
        steps = Steps()
        white = tuple(x.cc.norm_illuminant_xyz())
        if src == "XYZ " and x.src_space() == "Lab ":
            steps.push(pcs.scale([pcs.XYZ_FROM_INTERNAL] * 3))
            steps.push(pcs.XYZToLab(white))
        elif src == "Lab " and x.src_space() == "XYZ ":
            steps.push(pcs.LabToXYZ(white))
            steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
        return steps.optimise()

    def _connect_pair(self, a: Xform, b: Xform) -> Steps:
        """CIccPcsXform::Connect."""
        steps = Steps()
        if a.mcs and b.mcs:
            src_names = a.profile.channel_names("mcta")
            dst_names = b.profile.channel_names("mcta")
            if src_names is None or dst_names is None:
                raise AppearError("an MCS connection needs the channel names of both "
                                  "profiles (mcta tags)",
                                  where=(b if dst_names is None else a).profile.where)
            if len(src_names) != a.n_dst() or len(dst_names) != b.n_src():
                raise AppearError("the mcta channel names do not match the MCS channel count",
                                  where=b.profile.where)
            for names, other, prof, flag in ((src_names, dst_names, a.profile,
                                              a.header.mcs_needs_subset),
                                             (dst_names, src_names, b.profile,
                                              b.header.mcs_needs_subset)):
                if flag:
                    missing = [n for n in names if n not in other]
                    if missing:
                        raise AppearError(f"MCS channel {missing[0]!r} has no match in the "
                                          "other profile", where=prof.where)
            defaults = b.profile.numbers("mdv ")
            d = np.zeros(len(dst_names))
            if defaults is not None:
                d[:min(d.size, defaults.size)] = defaults[:d.size]
            index = np.array([src_names.index(n) if n in src_names else -1 for n in dst_names])
            if defaults is None and (index < 0).any():
                missing = dst_names[int(np.flatnonzero(index < 0)[0])]
                raise AppearError(f"MCS channel {missing!r} is not provided by "
                                  f"{a.profile.path.name} and the profile has no default "
                                  "values (mdv tag)", where=b.profile.where)
            steps.push(pcs.RouteMcs(index, d))
            return steps
        if not a.is_input or (b.is_input and not b.is_abstract):
            raise AppearError(f"the chain does not connect: {a.profile.path.name} ends in "
                              f"device space, {b.profile.path.name} starts from device space",
                              where=b.profile.where)
        src = a.dst_space()
        dst = b.src_space()
        src_t = src[:2] if pcs.is_spectral(src) else src
        dst_t = dst[:2] if pcs.is_spectral(dst) else dst
        a_white = tuple(a.cc.norm_illuminant_xyz())
        b_white = tuple(b.cc.norm_illuminant_xyz())

        def to_dst():
            if b.adjust and not b.src_pcs_conversion:
                steps.push(pcs.scale(b.pcs_scale))
            if dst_t == "Lab ":
                steps.push(pcs.XYZToLab(b_white))
            elif dst_t == "XYZ ":
                steps.push(pcs.scale([pcs.XYZ_TO_INTERNAL] * 3))
            else:
                raise AppearError(f"no PCS connection from {src!r} to {dst!r}",
                                  where=b.profile.where)

        if src_t in ("Lab ", "XYZ "):
            if src_t == "Lab ":
                steps.push(pcs.LabToXYZ(a_white))
            else:
                steps.push(pcs.scale([pcs.XYZ_FROM_INTERNAL] * 3))
            if a.adjust and not a.dst_pcs_conversion:
                steps.push(pcs.scale(a.pcs_scale))
            self._push_xyz_convert(steps, a, b)
            to_dst()
        elif src_t in ("rs", "ts"):
            if dst_t in ("Lab ", "XYZ "):
                pcs.push_ref_to_xyz(steps, a.header.spectral_range, a.cc)
                self._push_xyz_convert(steps, a, b)
                to_dst()
            elif dst_t in ("rs", "ts"):
                pcs.push_range(steps, a.header.spectral_range, b.header.spectral_range)
            else:
                raise AppearError(f"no PCS connection from {src!r} to {dst!r} is implemented",
                                  where=b.profile.where)
        elif src_t == "es" and dst_t == "es":
            pcs.push_range(steps, a.header.spectral_range, b.header.spectral_range)
        else:
            raise AppearError(f"no PCS connection from {src!r} to {dst!r} is implemented",
                              where=b.profile.where)
        return steps

    @staticmethod
    def _push_xyz_convert(steps: Steps, a: Xform, b: Xform) -> None:
        """CIccPcsXform::pushXYZConvert: custom PCC to standard and back."""
        src, dst = a.cc, b.cc
        if src.is_equivalent(dst):
            return
        if not src.is_standard():
            chain = src.custom_to_standard()
            if chain is None:
                raise AppearError("non-standard connection conditions without a c2sp tag",
                                  where=src.profile.where)
            steps.push(_pcc_step(chain, a.env, f"{src.profile.path.name} c2sp"))
        if not dst.is_standard():
            chain = dst.standard_to_custom()
            if chain is None:
                raise AppearError("non-standard connection conditions without an s2cp tag",
                                  where=dst.profile.where)
            steps.push(_pcc_step(chain, b.env, f"{dst.profile.path.name} s2cp"))

    # running --------------------------------------------------------------------------
    @property
    def src_space(self) -> str:
        return self.xforms[0].src_space()

    @property
    def dst_space(self) -> str:
        return self.xforms[-1].dst_space()

    @property
    def n_in(self) -> int:
        return self.xforms[0].n_src()

    @property
    def n_out(self) -> int:
        return self.xforms[-1].n_dst()

    def apply_internal(self, x: np.ndarray) -> np.ndarray:
        """(N, n_in) internal encoding -> (N, n_out) internal encoding (float32 values)."""
        x = np.asarray(x)
        for stage in self.stages:
            x = stage.apply(x)
        return x

    def input_space_for_encoding(self) -> tuple[str, bool]:
        """(space, device) the first transform reads: device=True for XYZ/Lab device data."""
        s = self.src_space
        if s in ("dXYZ", "dLab"):
            return _DEVICE_INV[s], True
        return s, False

    def output_space_for_encoding(self) -> tuple[str, bool]:
        s = self.dst_space
        if s in ("dXYZ", "dLab"):
            return _DEVICE_INV[s], True
        return s, False

    def run_named(self, names: list[str], tints, output_encoding: str = "icEncodeFloat"):
        """Named colours (names and tints) through the chain -> output values."""
        first = self.xforms[0]
        if not isinstance(first, NamedXform):
            raise AppearError("the chain does not start with a named colour profile",
                              where=first.profile.where)
        y = first.apply_named(list(names), tints)
        for stage in self.stages[1:]:
            y = stage.apply(y)
        out_space, out_device = self.output_space_for_encoding()
        return pcs.from_internal(out_space, output_encoding, y, device=out_device)

    def _encode_input(self, values, input_encoding: str, input_space: str | None):
        space, device = self.input_space_for_encoding()
        if input_space and pcs.is_pcs(input_space) and not self.first_input:
            space, device = input_space, False
        clip = not (device and input_encoding == "icEncodeFloat")
        return pcs.to_internal(space if space else (input_space or space), input_encoding,
                               values, clip=clip, device=device) \
            if space else np.asarray(values, dtype=np.float64)

    def _decode_output(self, y, output_encoding: str):
        out_space, out_device = self.output_space_for_encoding()
        return pcs.from_internal(out_space, output_encoding, y, device=out_device)

    def run(self, values, input_encoding: str = "icEncodeFloat",
            output_encoding: str = "icEncodeFloat", input_space: str | None = None) -> np.ndarray:
        """Data values as written (N, n_in) -> output values in ``output_encoding``.

        Device inputs are clipped to [0, 1] (unit float encodings); XYZ / Lab device data of
        a profile whose data space is a PCS are passed through unchanged, as the reference
        does with float data.
        """
        x = self._encode_input(values, input_encoding, input_space)
        return self._decode_output(self.apply_internal(x), output_encoding)

    def trace(self, values, labels=None, input_encoding: str = "icEncodeFloat",
              output_encoding: str = "icEncodeFloat", input_space: str | None = None,
              stream=None, names=None) -> list[str]:
        """Run ``values`` (k, n_in) as :meth:`run` does, one pixel at a time, and return
        (or write to ``stream``) the reference's ``-debugcalc`` trace of every calculator
        element each pixel passes through (:mod:`appear_cli.iccmax.chaintrace`).

        Each pixel starts with ``; <label>: in ...`` (``labels``: one per row, default
        ``pixel i``) and ends with ``; <label>: out ...`` in ``output_encoding``; each
        calculator block is preceded by ``; <profile> <tag> element <k> (...)``. For a
        named colour chain, ``names`` holds the colour names and ``values`` the tints.
        """
        from appear_cli.iccmax.calc.trace import fmt_value
        from appear_cli.iccmax.chaintrace import ChainTracer

        tracer = ChainTracer(stream)
        values = np.asarray(values, dtype=np.float64)
        values = values.reshape(values.shape[0] if values.ndim else 1, -1)
        if labels is None:
            labels = [f"pixel {i}" for i in range(values.shape[0])]
        for i, (label, row) in enumerate(zip(labels, values)):
            if names is not None:
                tracer.comment(f"{label}: in {names[i]} {fmt_value(row[0])}")
                x = self.xforms[0].apply_named([names[i]], row[:1])
                stages = self.stages[1:]
            else:
                tracer.values(f"{label}: in", row)
                x = self._encode_input(row[None, :], input_encoding, input_space)
                stages = self.stages
            for stage in stages:
                x = _apply_stage(stage, x, tracer)
            tracer.values(f"{label}: out", self._decode_output(x, output_encoding))
        return tracer.lines


_DEVICE_INV = {"dXYZ": "XYZ ", "dLab": "Lab "}


# ----------------------------------------------------------------------------- apply

#: Output encodings of :func:`apply_profiles`: name -> (TIFF dtype, data-file encoding).
OUTPUT_ENCODINGS = {"float32": ("float32", "icEncodeFloat"), "16": ("uint16", "icEncode16Bit"),
                    "8": ("uint8", "icEncode8Bit")}

_TIFF_SUFFIXES = (".tif", ".tiff")

#: Pixels per block of :func:`apply_profiles` (rounded to whole strips or tiles).
BLOCK_PIXELS = 1 << 16


def _is_tiff(path) -> bool:
    return str(path).lower().endswith(_TIFF_SUFFIXES)


def _links(profiles, intent) -> list[Link]:
    links = []
    for item in profiles:
        if isinstance(item, Link):
            links.append(item if item.intent is not None or intent is None
                         else Link(item.profile, intent, item.env, item.pcc))
        elif isinstance(item, (tuple, list)):
            path, env = item[0], (item[1] if len(item) > 1 else {}) or {}
            links.append(Link(path, intent, dict(env)))
        else:
            links.append(Link(item, intent, {}))
    return links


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


def apply_profiles(profiles, input_path, output_path, intent: int | None = None,
                   direction: str | None = None, encoding: str | None = None,
                   quiet: bool = True, block_rows: int | None = None,
                   preview=None, tile: int | None = None, compress: bool = False,
                   planar: bool = False, trace=None, trace_out=None) -> dict:
    """Run a chain of iccMAX profiles over a TIFF image or a colour data file.

    ``profiles``: ``[(path, env), ...]`` (env: name -> value for that profile alone) or
    :class:`Link` objects. ``intent``: the reference's intent number for every profile
    (None: each profile's header intent). ``direction``: 'forward' (device -> PCS first) or
    'reverse' (PCS -> device first) for TIFF and CSV input; a reference-format data file
    declares its colour space and decides the direction itself (a PCS space goes through
    B2Ax). ``encoding``: output 'float32' (default for float input), '16' or '8' (TIFF:
    unit values x 65535 or x 255, rounded and clipped; data files: the reference's 16- and
    8-bit encodings); default for TIFF: float32 when the output is a PCS (XYZ, Lab,
    spectral) or the input is float, else the input's bit depth; for data files icEncodeFloat.

    TIFF pixels are read as unit values (8-bit / 255, 16-bit / 65535, float as is), run in
    blocks of rows and written block by block to a temporary file renamed on success, so
    memory does not grow with the image. ``preview``: also write a PNG of an XYZ or Lab
    result (sRGB, Bradford-adapted from the PCS white to D65, at most 1024 pixels a side,
    every k-th pixel) for a look at the output. ``tile``: write square tiles of that size
    (a multiple of 16) instead of strips; ``compress``: zlib-compress the tiles (tiled output,
    256 when no size is given); ``planar``: one plane per channel (uncompressed).

    ``trace``: pixel indices in reading order (TIFF: ``y * width + x``; data files: the
    colour's line, from 0) whose calculator trace (:meth:`Chain.trace`, the reference's
    ``-debugcalc`` format) is written to ``trace_out`` (a path, written atomically, or a
    text stream; default stderr) while the image is processed. Returns a summary dict
    (chain, spaces, pixels, preview clipped fraction, pixels traced).
    """
    from appear_cli.progress import Progress

    if direction not in (None, "forward", "reverse"):
        raise ValueError(f"direction {direction!r}")
    if encoding is not None and encoding not in OUTPUT_ENCODINGS:
        raise AppearError(f"unknown output encoding {encoding!r}; one of "
                          + ", ".join(OUTPUT_ENCODINGS))
    links = _links(profiles, intent)
    inputs = tuple(str(l.profile) for l in links if not hasattr(l.profile, "header"))
    inputs = inputs + (str(input_path),)
    for l in links:
        p = str(getattr(l.profile, "path", l.profile))
        if p.lower().endswith((".icc", ".icm")):
            if trace:
                raise AppearError("--trace follows iccMAX calculator elements; ICC v2/v4 "
                                  "profiles (littleCMS) have none", where=p)
            return apply_icc([str(getattr(x.profile, "path", x.profile)) for x in links],
                             input_path, output_path, intent=intent, encoding=encoding,
                             quiet=quiet, planar=planar)
    first_input = None if direction is None else direction == "forward"
    pixels = None if trace is None else np.unique(np.asarray(list(trace), dtype=np.int64))
    if trace_out is not None and not hasattr(trace_out, "write") and \
            Path(trace_out).resolve() == Path(output_path).resolve():
        raise AppearError("the trace and the output would be the same file",
                          where=str(trace_out))
    if _is_tiff(input_path):
        from appear_cli.io.tiff import TiffWriter, from_unit_float, open_tiff, to_unit_float

        chain = Chain(links, first_input=True if first_input is None else first_input)
        with open_tiff(input_path) as reader:
            if reader.channels != chain.n_in:
                raise AppearError(f"the image has {reader.channels} channels, the chain "
                                  f"takes {chain.n_in} ({chain.src_space.strip() or 'MCS'})",
                                  where=str(input_path))
            if encoding:
                out_dtype = OUTPUT_ENCODINGS[encoding][0]
            elif pcs.is_pcs(chain.dst_space) or reader.dtype.kind == "f":
                out_dtype = "float32"  # XYZ / Lab / spectra exceed [0, 1]: keep them
            else:
                out_dtype = reader.dtype.name
            meta = {"format": "appear-apply", "version": 1,
                    "profiles": [Path(getattr(l.profile, "path", l.profile)).name for l in links],
                    "space": chain.dst_space.strip(), "channels": _channel_labels(chain),
                    "encoding": out_dtype}
            progress = Progress("apply", total=reader.height, quiet=quiet)
            if block_rows is None:  # about BLOCK_PIXELS per block keeps arrays in cache
                block_rows = max(1, BLOCK_PIXELS // reader.width)
            step = max(1, -(-max(reader.width, reader.height) // 1024))
            thumb = []
            if preview is not None and chain.dst_space not in ("XYZ ", "Lab "):
                raise AppearError("a preview needs XYZ or Lab output, the chain gives "
                                  f"{chain.dst_space!r}", where=str(preview))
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
            width = reader.width
            _check_trace_pixels(pixels, width * reader.height, "pixels", input_path)
            with _trace_stream(trace_out, inputs) as stream, \
                    TiffWriter(output_path, width, reader.height, chain.n_out, out_dtype,
                               metadata=meta, inputs=inputs, **layout) as writer:
                chunk = max(1, min(block_rows, BLOCK_PIXELS // width or 1))
                for y0, block in reader.blocks(rows=block_rows):
                    # a block holds whole tiles; the chain runs on chunks of ~BLOCK_PIXELS
                    for c0 in range(0, block.shape[0], chunk):
                        part = block[c0:c0 + chunk]
                        h = part.shape[0]
                        x = to_unit_float(part).reshape(-1, reader.channels)
                        if pixels is not None:
                            p0 = (y0 + c0) * width
                            sel = pixels[(pixels >= p0) & (pixels < p0 + h * width)]
                            if sel.size:
                                chain.trace(x[sel - p0], [f"pixel {i} (x {i % width}, y "
                                                          f"{i // width})" for i in sel],
                                            stream=stream)
                        y = chain.run(x, "icEncodeFloat", "icEncodeFloat").reshape(
                            h, width, chain.n_out)
                        writer.write(from_unit_float(y, out_dtype))
                        if preview is not None:
                            rows = np.arange(y0 + c0, y0 + c0 + h)
                            thumb.append(y[(rows % step) == 0][:, ::step])
                        progress.advance(h)
            progress.close()
        summary = {"chain": [repr(x) for x in chain.xforms], "src": chain.src_space,
                   "dst": chain.dst_space, "pixels": reader.width * reader.height,
                   "traced": 0 if pixels is None else int(pixels.size)}
        if preview is not None:
            summary["preview_clipped"] = _write_preview(
                preview, np.concatenate(thumb), chain, inputs + (str(output_path),))
        return summary
    from appear_cli.io.colordata import ColorData, read_color_data, write_color_data

    data = read_color_data(input_path)
    if data.space is not None:
        chain = Chain(links, src_space=data.space)
        in_encoding = data.encoding
    else:
        chain = Chain(links, first_input=True if first_input is None else first_input)
        in_encoding = "icEncodeFloat"
    n_colours = int(data.values.shape[0])
    _check_trace_pixels(pixels, n_colours, "colours", input_path)
    labels = None if pixels is None else [f"pixel {i} (line {i + 1} of the data)"
                                          for i in pixels]
    if data.space == "nmcl":
        out_encoding = OUTPUT_ENCODINGS[encoding][1] if encoding else "icEncodeFloat"
        if pixels is not None:
            with _trace_stream(trace_out, inputs) as stream:
                chain.trace(data.values[pixels, :1], labels, output_encoding=out_encoding,
                            stream=stream, names=[data.names[i] for i in pixels])
        values = chain.run_named(data.names, data.values[:, 0], out_encoding)
        space, _ = chain.output_space_for_encoding()
        write_color_data(output_path, ColorData(values, space=space, encoding=out_encoding,
                                                channels=_channel_labels(chain)), inputs=inputs)
        return {"chain": [repr(x) for x in chain.xforms], "src": "nmcl",
                "dst": chain.dst_space, "colours": int(values.shape[0]),
                "traced": 0 if pixels is None else int(pixels.size)}
    if data.values.shape[1] != chain.n_in:
        raise AppearError(f"the data has {data.values.shape[1]} channels, the chain takes "
                          f"{chain.n_in}", where=str(input_path))
    out_encoding = OUTPUT_ENCODINGS[encoding][1] if encoding else "icEncodeFloat"
    if pixels is not None:
        with _trace_stream(trace_out, inputs) as stream:
            chain.trace(data.values[pixels], labels, in_encoding, out_encoding,
                        input_space=data.space, stream=stream)
    values = chain.run(data.values, in_encoding, out_encoding, input_space=data.space)
    space, _ = chain.output_space_for_encoding()
    out = ColorData(values, space=space, encoding=out_encoding,
                    channels=_channel_labels(chain))
    write_color_data(output_path, out, inputs=inputs)
    return {"chain": [repr(x) for x in chain.xforms], "src": chain.src_space,
            "dst": chain.dst_space, "colours": int(values.shape[0]),
            "traced": 0 if pixels is None else int(pixels.size)}


def _check_trace_pixels(pixels, total: int, what: str, input_path) -> None:
    if pixels is not None and pixels.size and (pixels[0] < 0 or pixels[-1] >= total):
        bad = int(pixels[-1] if pixels[-1] >= total else pixels[0])
        raise AppearError(f"--trace: pixel {bad} is outside the input's {total} {what} "
                          f"(indices 0 to {total - 1})", where=str(input_path))


@contextlib.contextmanager
def _trace_stream(trace_out, inputs: tuple):
    """The text stream a trace goes to: ``trace_out`` (a stream, or a path written
    atomically: it appears only when the run succeeds), else stderr."""
    import sys

    from appear_cli.fileio import atomic_output

    if trace_out is None:
        yield sys.stderr
    elif hasattr(trace_out, "write"):
        yield trace_out
    else:
        with atomic_output(trace_out, inputs=inputs) as tmp, \
                open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            yield fh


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


def apply_icc(profiles, input_path, output_path, intent: int | None = None,
              encoding: str | None = None, quiet: bool = True, planar: bool = False) -> dict:
    """ICC v2/v4 profiles (binary .icc) through littleCMS (Pillow's ImageCms).

    Two or more profiles (input ... output) over an 8-bit RGB, CMYK or gray TIFF; the
    transform is built once and applied block by block.
    """
    from PIL import Image, ImageCms

    from appear_cli.io.tiff import TiffWriter, open_tiff

    if len(profiles) < 2:
        raise AppearError("ICC profiles need an input and an output profile")
    if not _is_tiff(input_path):
        raise AppearError("ICC v2/v4 profiles are applied to TIFF images only",
                          where=str(input_path))
    if encoding not in (None, "8"):
        raise AppearError("ICC v2/v4 profiles through littleCMS write 8-bit output only")
    icc = []
    for p in profiles:
        try:
            icc.append(ImageCms.getOpenProfile(str(p)))
        except (OSError, ImageCms.PyCMSError) as exc:
            raise AppearError(f"not a readable ICC profile ({exc})", where=str(p)) from None
    modes = {"RGB ": "RGB", "CMYK": "CMYK", "GRAY": "L"}
    spaces = [prof.profile.xcolor_space for prof in icc]
    if spaces[0] not in modes or spaces[-1] not in modes:
        raise AppearError("littleCMS transforms here take RGB, CMYK or gray images",
                          where=str(profiles[0]))
    in_mode, out_mode = modes[spaces[0]], modes[spaces[-1]]
    try:
        if len(icc) == 2:
            tr = ImageCms.buildTransform(icc[0], icc[1], in_mode, out_mode,
                                         renderingIntent=intent or 0)
        else:
            tr = ImageCms.buildProofTransform(icc[0], icc[-1], icc[1], in_mode, out_mode,
                                              renderingIntent=intent or 0)
    except ImageCms.PyCMSError as exc:
        raise AppearError(f"littleCMS cannot build the transform ({exc})",
                          where=str(profiles[0])) from None
    with open_tiff(input_path) as reader:
        n_in = {"RGB": 3, "CMYK": 4, "L": 1}[in_mode]
        n_out = {"RGB": 3, "CMYK": 4, "L": 1}[out_mode]
        if reader.channels != n_in or reader.dtype.name != "uint8":
            raise AppearError(f"littleCMS needs an 8-bit {in_mode} image ({n_in} channels); "
                              f"this one has {reader.channels} channels of {reader.dtype.name}",
                              where=str(input_path))
        meta = {"format": "appear-apply", "version": 1,
                "profiles": [Path(p).name for p in profiles], "space": spaces[-1].strip(),
                "encoding": "uint8"}
        with TiffWriter(output_path, reader.width, reader.height, n_out, "uint8",
                        metadata=meta, inputs=tuple(map(str, profiles)) + (str(input_path),),
                        planar=planar) as w:
            for _, block in reader.blocks():
                img = Image.frombytes(in_mode, (reader.width, block.shape[0]),
                                      np.ascontiguousarray(block).tobytes())
                out = ImageCms.applyTransform(img, tr)
                w.write(np.asarray(out).reshape(block.shape[0], reader.width, n_out))
    return {"chain": [str(p) for p in profiles], "src": spaces[0], "dst": spaces[-1],
            "pixels": reader.width * reader.height}
