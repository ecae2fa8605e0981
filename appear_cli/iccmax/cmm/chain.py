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
seed's Article VI. :func:`appear_cli.iccmax.cmm.apply.apply_profiles` runs a chain over a
TIFF image or a colour data file, streaming block by block.

Values inside a chain are in the reference's internal encoding (see
:func:`appear_cli.iccmax.pcs.to_internal`); :meth:`Chain.run` takes data as written in a
data file (``input_encoding``) and returns it in ``output_encoding``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.connect import connect
from appear_cli.iccmax.cmm.named import NamedXform
from appear_cli.iccmax.cmm.pipeline import Pipeline, optimise
from appear_cli.iccmax.cmm.spaces import PERCEPTUAL, compatible, decode_intent, encoding_space
from appear_cli.iccmax.cmm.tags import select_colour_tag, select_mcs_tag
from appear_cli.iccmax.cmm.xform import Xform
from appear_cli.iccmax.cmm.pcs import ConnectionConditions


@dataclass
class Link:
    """One profile of a chain, with its intent, environment and connection conditions.

    Parameters
    ----------
    profile
        A path or a loaded :class:`~appear_cli.iccmax.cmm.profile.Profile`.
    intent : int or None
        As the reference takes it: 0-3 plus 10 x kind (13 = intent 3 without D2Bx / B2Dx
        tags, 80 = MCS; :func:`~appear_cli.iccmax.cmm.spaces.decode_intent`); None: the
        header's intent.
    env : dict
        Name -> value of the CMM environment variables, for this profile alone (the
        seed's Article VI; the reference's ``-ENV:``).
    pcc
        A path or Profile whose connection conditions replace the profile's, or None.
    """

    profile: object
    intent: int | None = None
    env: dict = field(default_factory=dict)
    pcc: object = None


def _load(p):
    from appear_cli.iccmax.cmm.profile import Profile, load_profile

    return p if isinstance(p, Profile) else load_profile(p)


def _entry(h, kind: str, is_input: bool, intent, use_d2b: bool, where):
    """Where a profile enters the chain, as the reference's ``CIccXform::Create`` decides:
    ``(space it takes, is_input, intent, use_d2b, spectral)`` for header ``h`` and the
    lookup kind / intent of :func:`~appear_cli.iccmax.cmm.spaces.decode_intent`.

    An MCS link takes the MID profile's data space or the MCS (an MVIS profile always
    runs as input); otherwise an input profile takes its data space and an output one
    its spectral PCS (when D2Bx / B2Dx tags may be used or it has no colorimetric PCS,
    and the kind is not colorimetric) or its PCS; an abstract profile runs as input with
    perceptual intent. ``spectral``: the profile connects through its spectral PCS."""
    if kind == "mcs":
        if h.device_class not in ("mid ", "scnr", "mvis", "mlnk"):
            raise AppearError(f"a {h.device_class!r} profile cannot connect through an "
                              "MCS", where=where)
        if h.device_class == "mvis":
            is_input = True
        return (h.colour_space if h.device_class == "mid " else h.mcs), is_input, intent, \
            use_d2b, False
    spectral = bool((use_d2b or not h.pcs) and h.spectral_pcs and kind != "colorimetric")
    use_d2b = use_d2b or spectral
    if is_input:
        return h.colour_space, is_input, intent, use_d2b, spectral
    if h.device_class == "link":
        raise AppearError("a device link profile can only start a chain", where=where)
    if h.device_class == "abst":
        is_input, intent = True, PERCEPTUAL
    return (h.spectral_pcs if spectral else h.pcs), is_input, intent, use_d2b, spectral


class Chain:
    """A transform chain built like the reference's CIccNamedColorCmm (see module docstring).

    After construction the chain is ready: ``dst_space``, ``n_in``, ``n_out`` tell its
    ends; ``pipeline`` holds the whole chain as one optimised list of stages
    (:class:`~appear_cli.iccmax.cmm.pipeline.Pipeline`, channel-first blocks), which
    :meth:`run`, :meth:`apply_internal`, :meth:`run_named` and :meth:`trace` all use.

    Parameters
    ----------
    links : list of Link
        The profiles in order (a bare path or Profile is taken as ``Link(it)``).
    src_space : str
        The data's colour space signature; '' when unknown (e.g. TIFF input), then the
        first profile's direction is ``first_input``.
    first_input : bool or None
        True: the first profile runs device -> PCS; False: PCS -> device; None: decided
        from ``src_space`` (a PCS space runs the first profile in reverse unless the
        profile is not abstract and its data space is a PCS too) or forward.

    Raises
    ------
    AppearError
        No profile, an unsupported lookup kind, spaces that do not connect, a profile
        without the transform tag the chain needs.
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
        last_input, last_space, last_intent = not first_input, "", None
        for link, prof in zip(self.links, profiles):
            h, where = prof.header, prof.where
            intent, kind, use_d2b = decode_intent(link.intent, where)
            if h.device_class in ("mid ", "mlnk", "mvis"):
                kind = "mcs"
                if h.device_class != "mvis":
                    intent = PERCEPTUAL
            cc = ConnectionConditions(_load(link.pcc) if link.pcc is not None else prof)
            nsrc, is_input, intent, use_d2b, spectral = _entry(
                h, kind, not last_input, intent, use_d2b, where)
            if h.device_class == "nmcl":
                if self.xforms:
                    raise AppearError("a named colour profile can only start a chain",
                                      where=where)
                if src_space and src_space != "nmcl":
                    raise AppearError(f"a named colour profile takes named colour data, not "
                                      f"{src_space!r}", where=where)
                x = NamedXform(prof, h.rendering_intent if intent is None else intent,
                               spectral, cc, link.env)
                last_space, last_intent, last_input = x.dst_space(), x.intent, True
                self.xforms.append(x)
                continue
            if not self.xforms:
                if src_space and not compatible(src_space, nsrc):
                    raise AppearError(f"the data's colour space {src_space!r} does not connect "
                                      f"to the profile's input space {nsrc!r}", where=where)
            elif not compatible(last_space, nsrc):
                raise AppearError(f"the chain does not connect: the previous profile gives "
                                  f"{last_space!r}, this one takes {nsrc!r}", where=where)
            if intent is None:
                intent = h.rendering_intent if is_input else (last_intent or PERCEPTUAL)
            x = self._create(prof, is_input, intent, kind, use_d2b, cc, link.env)
            last_space, last_intent = x.dst_space(), intent
            last_input = True if h.device_class == "mvis" else \
                (is_input and h.device_class != "link")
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
        raw = connect(self.xforms, self.data_space)
        n_in = 1 if isinstance(first, NamedXform) else first.n_src()
        self.pipeline = Pipeline(optimise(raw), n_in, self.xforms[-1].n_dst())
        self.unoptimised = len(raw)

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
            tag, is_input, mcs, tag_intent, spectral, abs_to_rel = select_mcs_tag(prof, tag_intent)
            if tag is None or not h.mcs:
                raise AppearError("profile has no MCS transform tag (A2M0 / M2Bx / M2Sx)",
                                  where=prof.where)
            return Xform(prof, is_input, intent_used, tag_intent, tag, spectral, abs_to_rel, mcs,
                         cc, env)
        tag, tag_intent, spectral, abs_to_rel = select_colour_tag(
            prof, is_input, tag_intent, kind, use_d2b)
        if tag is None:
            want = "A2Bx / D2Bx" if is_input else "B2Ax / B2Dx"
            raise AppearError(f"profile has no multiProcessElement {want} tag for intent "
                              f"{intent}", where=prof.where)
        return Xform(prof, is_input, intent_used, tag_intent, tag, spectral, abs_to_rel, None,
                     cc, env)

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

    @property
    def stages(self) -> list:
        """The optimised pipeline's stages."""
        return self.pipeline.stages

    def apply_internal(self, x: np.ndarray) -> np.ndarray:
        """Run the chain on values in the reference's internal encoding (no clipping).

        Parameters
        ----------
        x : numpy.ndarray
            (N, n_in) values in the internal encoding
            (:func:`~appear_cli.iccmax.cmm.pcs.to_internal`).

        Returns
        -------
        numpy.ndarray
            (N, n_out) float32 values in the internal encoding.
        """
        self._refuse_named()
        return self.pipeline.run(x)

    def _refuse_named(self) -> None:
        first = self.xforms[0]
        if isinstance(first, NamedXform):
            first.apply(None)  # raises: a named colour profile takes colour names

    def input_space_for_encoding(self) -> tuple[str, bool]:
        """(space, device) the first transform reads: device=True for XYZ/Lab device data."""
        return encoding_space(self.src_space)

    def output_space_for_encoding(self) -> tuple[str, bool]:
        """(space, device) the last transform writes, as :meth:`input_space_for_encoding`."""
        return encoding_space(self.dst_space)

    def run_named(self, names: list[str], tints, output_encoding: str = "icEncodeFloat"):
        """Named colours (names and tints) through the chain.

        Parameters
        ----------
        names : list of str
            Colour names of the chain's first (named colour) profile.
        tints : array_like
            (N,) tints in [0, 1], one per name.
        output_encoding : str
            The reference's encoding of the output values (``icEncodeFloat``, ...).

        Returns
        -------
        numpy.ndarray
            (N, n_out) output values.
        """
        first = self.xforms[0]
        if not isinstance(first, NamedXform):
            raise AppearError("the chain does not start with a named colour profile",
                              where=first.profile.where)
        y = self.pipeline.run(first.apply_named(list(names), tints))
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
        """Run data values as written in a data file through the chain.

        Device inputs are clipped to [0, 1] (unit float encodings); XYZ / Lab device data of
        a profile whose data space is a PCS are passed through unchanged, as the reference
        does with float data.

        Parameters
        ----------
        values : array_like
            (N, n_in) values in ``input_encoding``.
        input_encoding, output_encoding : str
            The reference's encodings of the input and output values (``icEncodeFloat``,
            ``icEncode16Bit``, ...).
        input_space : str or None
            The data's declared colour space (a PCS space read as PCS values), or None.

        Returns
        -------
        numpy.ndarray
            (N, n_out) values in ``output_encoding``.
        """
        x = self._encode_input(values, input_encoding, input_space)
        return self._decode_output(self.apply_internal(x), output_encoding)

    def trace(self, values, labels=None, input_encoding: str = "icEncodeFloat",
              output_encoding: str = "icEncodeFloat", input_space: str | None = None,
              stream=None, names=None) -> list[str]:
        """Run ``values`` as :meth:`run` does, one pixel at a time, with the calculator trace.

        The trace is the reference's ``-debugcalc`` format for every calculator element
        each pixel passes through (:mod:`appear_cli.iccmax.cmm.trace`). Each pixel starts
        with ``; <label>: in ...`` and ends with ``; <label>: out ...`` in
        ``output_encoding``; each calculator block is preceded by
        ``; <profile> <tag> element <k> (...)``.

        Parameters
        ----------
        values : array_like
            (k, n_in) values as :meth:`run` takes them; for a named colour chain the tints.
        labels : list of str or None
            One per row; default ``pixel i``.
        input_encoding, output_encoding : str
            As :meth:`run`.
        input_space : str or None
            As :meth:`run`.
        stream : text stream or None
            Where the lines are written as they come (None: only returned).
        names : list of str or None
            A named colour chain's colour names, one per row.

        Returns
        -------
        list of str
            The trace lines.
        """
        from appear_cli.iccmax.calc.trace import fmt_value
        from appear_cli.iccmax.cmm.trace import ChainTracer

        tracer = ChainTracer(stream)
        values = np.asarray(values, dtype=np.float64)
        values = values.reshape(values.shape[0] if values.ndim else 1, -1)
        if labels is None:
            labels = [f"pixel {i}" for i in range(values.shape[0])]
        for i, (label, row) in enumerate(zip(labels, values)):
            if names is not None:
                tracer.comment(f"{label}: in {names[i]} {fmt_value(row[0])}")
                x = self.xforms[0].apply_named([names[i]], row[:1])
            else:
                self._refuse_named()
                tracer.values(f"{label}: in", row)
                x = self._encode_input(row[None, :], input_encoding, input_space)
            x = self.pipeline.trace(np.asarray(x).T, tracer).T
            tracer.values(f"{label}: out", self._decode_output(x, output_encoding))
        return tracer.lines
