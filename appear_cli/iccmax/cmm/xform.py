"""One profile's transform in a chain (the reference's ``CIccXformMpe``): the tag's element
chain between the profile's source and destination spaces, with the absolute-intent media
white scaling of ``CIccXform::Begin`` / ``AdjustPCS``."""

from __future__ import annotations

import numpy as np

from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.spaces import DEVICE, ABSOLUTE
from appear_cli.iccmax.cmm.pcs import ConnectionConditions, f32


def _fixed(v) -> np.ndarray:
    """s15Fixed16 representation (the reference compares white points as fixed numbers)."""
    return np.floor(np.asarray(v, dtype=np.float64) * 65536.0 + 0.5)


class Xform:
    """One profile's transform in a chain (the reference's CIccXformMpe).

    Parameters
    ----------
    profile : Profile
        The loaded profile.
    is_input : bool
        Device (or MCS) -> PCS; False: PCS -> device.
    intent : int
        The rendering intent asked for (absolute intent scales by the media white).
    tag_intent : int
        The intent of the tag chosen (:mod:`~appear_cli.iccmax.cmm.tags`'s fall-backs).
    tag : str
        The transform tag's signature (``A2B1``, ``D2B3``, ``M2S0``, ...).
    use_spectral : bool
        The transform connects through the spectral PCS.
    abs_to_rel : bool
        An absolute tag stands in for a relative one.
    mcs : str or None
        'to' (A2M0: into the MCS), 'from' (M2Bx / M2Sx / M2A0) or None.
    cc : ConnectionConditions
        The connection conditions (the profile's own or a 'pcc' profile's).
    env : dict
        Name -> value of the environment variables for this profile alone.
    load_chain : bool
        False: a transform that is not a tag's element chain (named colours).
    """

    def __init__(self, profile, is_input: bool, intent: int, tag_intent: int, tag: str,
                 use_spectral: bool, abs_to_rel: bool, mcs: str | None,
                 cc: ConnectionConditions, env: dict, load_chain: bool = True):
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
        self.chain = profile.transform(tag) if load_chain else None
        self.src_pcs_conversion = True
        self.dst_pcs_conversion = True
        self.adjust = False
        self.pcs_scale = np.ones(3)
        self.pcs_offset = np.zeros(3)
        if self.chain is not None:
            self._check_channels()

    def _check_channels(self) -> None:
        """The tag's input channels against the header's source space (a damaged or
        mismatched profile would otherwise fail deep inside its first element). The output
        side is not checked: the reference runs spectral tags chosen for a colorimetric
        request (SixChanCameraRef's D2B3) with the tag's own count."""
        got, want = getattr(self.chain, "n_in", None), self.n_src()
        if got is not None and want and got != want:
            from appear_cli.errors import AppearError

            raise AppearError(f"tag {self.tag} takes {got} channels, the header's space has "
                              f"{want}", where=self.profile.where)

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
            return DEVICE.get(space, space)
        return space

    def src_space(self) -> str:
        """The colour space signature this transform reads (device aliases ``dXYZ`` / ``dLab``)."""
        h = self.header
        if self.is_input:
            if self.mcs == "from":
                return h.mcs
            return self._device(h.colour_space)
        if not self.use_spectral or not h.spectral_pcs:
            return h.pcs
        return h.spectral_pcs

    def dst_space(self) -> str:
        """The colour space signature this transform writes (as :meth:`src_space`)."""
        h = self.header
        if self.mcs == "to":
            return h.mcs
        if self.is_input:
            return h.spectral_pcs if (self.use_spectral and h.spectral_pcs) else h.pcs
        return self._device(h.colour_space)

    def n_src(self) -> int:
        """The number of channels this transform reads."""
        h = self.header
        if self.mcs == "from":
            return h.mcs_channels
        if self.is_input:
            return h.colour_channels
        if not self.use_spectral or not h.spectral_pcs:
            return h.pcs_channels
        return h.spectral_channels

    def n_dst(self) -> int:
        """The number of channels this transform writes."""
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

    def stages(self) -> list:
        """This transform as pipeline stages (CIccXformMpe::Apply).

        AdjustPCS and the PCS decoding on the PCS side of an output transform, one stage
        per element of the tag (run with this profile's ``env``), the PCS encoding and
        AdjustPCS on the PCS side of an input transform. Taken after the chain's
        connections set the ``*_pcs_conversion`` flags.

        Returns
        -------
        list of Stage
            In order, channel-first (:mod:`~appear_cli.iccmax.cmm.pipeline`).
        """
        from appear_cli.iccmax.cmm.pipeline import ChainStage, FunctionStage, element_stages

        label = self.label
        n_src, n_dst = self.n_src(), self.n_dst()
        adjust_src = [FunctionStage(self._adjust_pcs, n_src, f"{label} AdjustPCS")]
        adjust_dst = [FunctionStage(self._adjust_pcs, n_dst, f"{label} AdjustPCS")]
        if getattr(self.chain, "internal_pcs", False):  # lutAtoB / lutBtoA (CIccXform3DLut)
            return ((adjust_src if not self.is_input and self.src_pcs_conversion
                     and self.adjust else [])
                    + [ChainStage(self.chain, label)]
                    + (adjust_dst if self.is_input and self.dst_pcs_conversion
                       and self.adjust else []))
        skip_abs = self.intent == ABSOLUTE and self.intent == self.tag_intent
        out = []
        if not self.is_input:
            if not skip_abs and self.src_pcs_conversion and self.adjust:
                out += adjust_src
            space = self.src_space()
            if space == "XYZ ":
                out.append(FunctionStage(pcs.xyz_from_internal, 3, f"{label} icXyzFromPcs"))
            elif space == "Lab ":
                out.append(FunctionStage(pcs.lab_from_internal, 3, f"{label} icLabFromPcs"))
        out += element_stages(self.chain, self.env, label)
        if self.is_input:
            space = self.dst_space()
            if space == "XYZ ":
                out.append(FunctionStage(pcs.xyz_to_internal, 3, f"{label} icXyzToPcs"))
            elif space == "Lab ":
                out.append(FunctionStage(pcs.lab_to_internal, 3, f"{label} icLabToPcs"))
            if not skip_abs and self.dst_pcs_conversion and self.adjust:
                out += adjust_dst
        return out

    def apply(self, x: np.ndarray, tracer=None) -> np.ndarray:
        """Run internal-encoded values through :meth:`stages`.

        Parameters
        ----------
        x : numpy.ndarray
            (N, n_src) values in the internal encoding.
        tracer : ChainTracer or None
            With one pixel: the element chain runs element by element, its calculators
            traced (:class:`~appear_cli.iccmax.cmm.trace.ChainTracer`).

        Returns
        -------
        numpy.ndarray
            (N, n_dst) values in the internal encoding.
        """
        X = np.asarray(x).T
        for stage in self.stages():
            X = stage.run(X) if tracer is None else stage.trace(X, tracer)
        return X.T
