"""iccMAX profiles in the reference XML format, read into :class:`Profile` objects.

A profile is its header (device class including ``'mid '`` and ``'mvis'``, data colour
space including ``ncNNNN`` / ``mcNNNN``, PCS, spectral PCS and range, MCS) and its tags.
Transforms (multiProcessElementType tags: A2Bx, B2Ax, D2Bx, B2Dx, A2M0, M2Bx, M2Sx, and the
custom PCC conversions c2sp / s2cp) are parsed on first use by the engine's
:func:`appear_cli.iccmax.mpe.parse_mpe` and kept for the profile's lifetime.
The other tags a chain needs are read into plain values: ``mcta`` channel names (tagArrayType
of utf8 texts), ``svcn`` spectral viewing conditions, ``wtpt`` media white, ``desc`` and
``cprt`` texts, ``mdv `` material default values and ``ncl2`` named colours.

The file is parsed without network access, DTD loading or entity expansion
(:mod:`appear_cli.iccmax.xmlsafe`).

Profiles in the seed: Article VI (MID, MVIS, MCS, environment variables, custom PCC tags
c2sp / s2cp, spectralViewingConditions) and Appendix B (Listings B.1-B.3).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError, located
from appear_cli.fileio import require_file
from appear_cli.iccmax.float16 import round_f16
from appear_cli.io.colourdata import space_channels

INTENTS = {
    "perceptual": 0, "relative": 1, "relative colorimetric": 1, "saturation": 2,
    "absolute": 3, "absolute colorimetric": 3,
}

#: Largest number of values a numeric tag may hold (an allocation cap).
MAX_TAG_VALUES = 1 << 24

DEVICE_CLASSES = ("scnr", "mntr", "prtr", "link", "spac", "abst", "nmcl", "cenc", "mid ",
                  "mlnk", "mvis")


@dataclass(frozen=True)
class SpectralRange:
    """Wavelength sampling ``start``..``end`` nm in ``steps`` samples (inclusive).

    Parameters
    ----------
    start, end : float
        The first and last wavelengths, nm.
    steps : int
        The number of samples.
    """

    start: float
    end: float
    steps: int

    @property
    def wavelengths(self) -> np.ndarray:
        """The sampled wavelengths, nm, shape (steps,)."""
        return np.linspace(self.start, self.end, self.steps)


@dataclass
class Header:
    """The header fields a CMM needs (signatures as 4- or 6-character strings, '' if unset).

    Parameters
    ----------
    device_class : str
        The profile class (``prtr``, ``mntr``, ``mvis`` ...; :data:`DEVICE_CLASSES`).
    colour_space : str
        The data colour space signature.
    pcs : str
        The colorimetric PCS (``XYZ `` or ``Lab ``), '' without one.
    version : float, optional
        The profile version (5.0 for iccMAX).
    sub_class : str, optional
        The profile sub-class.
    rendering_intent : int, optional
        The header's rendering intent, 0-3.
    illuminant : tuple, optional
        The PCS illuminant XYZ (Y = 1).
    spectral_pcs : str, optional
        The spectral PCS signature (``rs``, ``es``, ``ts``, ``bs``, ``sm`` + channels), ''
        without one.
    spectral_range, bispectral_range : SpectralRange or None, optional
        The spectral PCS's sampling, and the excitation sampling of a bi-spectral PCS.
    mcs : str, optional
        The multiplex connection space signature, '' without one.
    mcs_needs_subset : bool, optional
        The header's ``MCSNeedsSubset`` flag: each of this profile's MCS channels must be
        matched by name in the other profile of an MCS connection.
    """

    device_class: str
    colour_space: str
    pcs: str
    version: float = 5.0
    sub_class: str = ""
    rendering_intent: int = 0
    illuminant: tuple = PCS_WHITE
    spectral_pcs: str = ""
    spectral_range: SpectralRange | None = None
    bispectral_range: SpectralRange | None = None
    mcs: str = ""
    mcs_needs_subset: bool = False

    @property
    def colour_channels(self) -> int:
        """Channels of the data colour space (0 when unset)."""
        return space_channels(self.colour_space) if self.colour_space else 0

    @property
    def pcs_channels(self) -> int:
        """Channels of the colorimetric PCS (0 when unset)."""
        return space_channels(self.pcs) if self.pcs else 0

    @property
    def spectral_channels(self) -> int:
        """Samples of the spectral PCS: steps, times the bi-spectral steps for 'bs' / 'sm'."""
        if not self.spectral_range:
            return 0
        n = self.spectral_range.steps
        if self.spectral_pcs[:2] in ("bs", "sm") and self.bispectral_range:
            n *= self.bispectral_range.steps
        return n

    @property
    def mcs_channels(self) -> int:
        """Channels of the multiplex connection space (0 when unset)."""
        return space_channels(self.mcs) if self.mcs else 0


@dataclass
class ViewingConditions:
    """A ``spectralViewingConditionsType`` tag (svcn).

    Parameters
    ----------
    observer : numpy.ndarray or None
        Colour matching functions, shape (3, n), on ``observer_range``.
    observer_range : SpectralRange or None
        Their sampling.
    illuminant : numpy.ndarray or None
        Spectral power, shape (m,), on ``illuminant_range``.
    illuminant_range : SpectralRange or None
        Its sampling.
    illuminant_xyz, surround_xyz : tuple or None
        Absolute XYZ of the illuminant and the surround (Y in cd/m2).
    std_illuminant, std_observer : str, optional
        The standard illuminant and observer as written.
    colour_temperature : float or None, optional
        The illuminant's colour temperature, K.
    """

    observer: np.ndarray | None
    observer_range: SpectralRange | None
    illuminant: np.ndarray | None
    illuminant_range: SpectralRange | None
    illuminant_xyz: tuple | None
    surround_xyz: tuple | None
    std_illuminant: str = ""
    std_observer: str = ""
    colour_temperature: float | None = None


@dataclass
class NamedColour:
    """One named colour of an ``ncl2`` array.

    Parameters
    ----------
    name : str
        The colour's name ('' for the array's tint-zero entry).
    pcs, spectral : numpy.ndarray or None
        PCS and spectral values: one vector per tint step, flattened; None if absent.
        float16 members hold float16 values.
    tint : numpy.ndarray or None, optional
        The tint of each step (None: one step at tint 1 over the tint-zero entry).
    """

    name: str
    pcs: np.ndarray | None
    spectral: np.ndarray | None
    tint: np.ndarray | None = None


@dataclass
class Tag:
    """A raw tag: its XML type name, its signature and the element (parsed on demand).

    Parameters
    ----------
    type : str
        The XML type name (``multiProcessElementType``, ``XYZType`` ...).
    signature : str
        The tag signature, 4 characters.
    node : lxml.etree._Element
        The type's element.
    """

    type: str
    signature: str
    node: object = field(repr=False)


def _floats(text: str | None, where: str, limit: int = MAX_TAG_VALUES) -> np.ndarray:
    parts = (text or "").split()
    if len(parts) > limit:
        raise AppearError(f"{len(parts)} values exceed the cap of {limit}", where=where)
    try:
        return np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError as exc:
        raise AppearError(f"bad number ({exc})", where=where) from None


_LEADING_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _leading_float(text: str | None) -> float | None:
    """The number a C ``atof`` reads at the start of ``text`` (the reference is that lenient)."""
    m = _LEADING_NUMBER.match(text or "")
    return float(m.group(0)) if m else None


def _range(node, where: str) -> SpectralRange | None:
    if node is None:
        return None
    try:
        start, end = _leading_float(node.get("start")), _leading_float(node.get("end"))
        steps = int(_leading_float(node.get("steps")))
        if start is None or end is None:
            raise ValueError
    except (TypeError, ValueError):
        raise AppearError("spectral range needs start, end and steps", where=where) from None
    if not 0 < steps <= 65535 or end < start:
        raise AppearError(f"bad spectral range {start}-{end} nm in {steps} steps", where=where)
    return SpectralRange(start, end, steps)


def _signature(text: str | None) -> str:
    """A signature as written ('' when empty); 1-3 characters are padded to 4 with spaces."""
    text = (text or "").replace("\n", "").strip("\t\r")
    if not text.strip():
        return ""
    return text.ljust(4) if len(text) < 4 else text


def s15fixed16(v: float) -> float:
    """A number as a binary profile stores it and reads it back.

    float32, then s15Fixed16 rounded half away from zero (the reference's icDtoF), read back
    (icFtoD).

    Parameters
    ----------
    v : float
        The value (clipped to [-32768, 32767]).

    Returns
    -------
    float
        The value read back.
    """
    x = float(np.float32(min(max(v, -32768.0), 32767.0))) * 65536.0
    return float(np.float32(int(x + 0.5 if x >= 0 else x - 0.5) / 65536.0))


def _xyz(node, where: str, fixed: bool = False):
    """XYZ attributes of a node; ``fixed``: s15Fixed16 like the header and XYZType tags."""
    if node is None:
        return None
    try:
        xyz = (float(node.get("X")), float(node.get("Y")), float(node.get("Z")))
    except (TypeError, ValueError):
        raise AppearError("XYZ needs numbers X, Y and Z", where=where) from None
    if not all(np.isfinite(xyz)):
        raise AppearError(f"XYZ {xyz} is not finite", where=where)
    return tuple(s15fixed16(v) for v in xyz) if fixed else xyz


class Profile:
    """An iccMAX profile read from the reference XML format (see :func:`load_profile`).

    Parameters
    ----------
    path : str or os.PathLike
        The profile's file: named in errors, its folder is where imports resolve.
    header : Header
        The header fields.
    tags : dict
        Signature -> :class:`Tag`.
    """

    def __init__(self, path, header: Header, tags: dict[str, Tag]):
        self.path = Path(path)
        self.header = header
        self.tags = tags
        self._transforms: dict[str, object] = {}

    def __repr__(self) -> str:
        h = self.header
        return (f"Profile({self.path.name!r}, class={h.device_class!r}, space={h.colour_space!r}, "
                f"pcs={h.pcs!r}, tags={sorted(self.tags)})")

    @property
    def where(self) -> str:
        """The profile's path, as errors name it."""
        return str(self.path)

    def has(self, signature: str) -> bool:
        """Whether the profile holds a tag.

        Parameters
        ----------
        signature : str
            The tag signature, 4 characters (``A2B0``, ``wtpt`` ...).

        Returns
        -------
        bool
            True when the tag is present.
        """
        return signature in self.tags

    def transform(self, signature: str):
        """The transform of a tag, parsed once.

        Parameters
        ----------
        signature : str
            An A2Bx / B2Ax / D2Bx / B2Dx / A2M0 ... tag signature.

        Returns
        -------
        object
            The :class:`ElementChain` of a multiProcessElementType tag, a
            :class:`LutTransform` of a lutAtoB / lutBtoA tag, an ICC.1 transform (lut8 /
            lut16, matrix/TRC), or an :class:`IdentityTransform` of an empty element list.

        Raises
        ------
        AppearError
            No such tag, or one that is not a transform.
        """
        if signature in self._transforms:
            return self._transforms[signature]
        tag = self.tags.get(signature)
        from appear_cli.iccmax.cmm import icc1   # ICC.1 v2 / v4 transforms (issue #11)

        if tag is None and self._matrix_trc(signature):
            chain = icc1.matrix_trc(self, signature.startswith("A2B"))
            self._transforms[signature] = chain
            return chain
        if tag is None:
            raise AppearError(f"profile has no {signature} tag", where=self.where)
        if icc1.is_icc1_lut(tag):
            chain = icc1.profile_lut(self, signature)
            self._transforms[signature] = chain
            return chain
        if tag.type in ("lutAtoBType", "lutBtoAType"):
            chain = LutTransform.parse(tag.node, f"{self.where} (tag {signature})")
            self._transforms[signature] = chain
            return chain
        if tag.type != "multiProcessElementType":
            raise AppearError(f"tag {signature} is a {tag.type}, not a multiProcessElementType; "
                              "it cannot be run as an iccMAX transform", where=self.where)
        chain = _empty_chain(tag.node, f"{self.where} (tag {signature})")
        if chain is None:
            from appear_cli.iccmax.mpe import parse_mpe

            chain = parse_mpe(tag.node, self.path.parent)
        self._transforms[signature] = chain
        return chain

    def is_transform(self, signature: str) -> bool:
        """Whether :meth:`transform` can run a tag (or the matrix/TRC fall-back of A2B0 / B2A0).

        Parameters
        ----------
        signature : str
            The tag signature, as for :meth:`transform`.

        Returns
        -------
        bool
            True for a transform type or the reference's CIccXformMatrixTRC fall-back.
        """
        tag = self.tags.get(signature)
        if tag is None:
            return self._matrix_trc(signature)
        return tag.type in ("multiProcessElementType", "lutAtoBType", "lutBtoAType",
                            "lut8Type", "lut16Type")

    def _matrix_trc(self, signature: str) -> bool:
        """A2B0 / B2A0 of a matrix/TRC or gray TRC profile without lut tags of that
        direction (the reference's CIccXformMatrixTRC fall-back)."""
        if signature not in ("A2B0", "B2A0") or self.header.device_class in ("link", "abst"):
            return False
        prefix = signature[:3]
        if any(f"{prefix}{i}" in self.tags for i in range(4)):
            return False
        from appear_cli.iccmax.cmm.icc1 import has_matrix_trc

        return has_matrix_trc(self)

    # -- plain tags --------------------------------------------------------------------

    def text(self, signature: str) -> str | None:
        """Text of a desc / cprt style tag (first localized text), else None.

        Parameters
        ----------
        signature : str
            ``desc``, ``cprt`` or another text tag's signature.

        Returns
        -------
        str or None
            The text, stripped.
        """
        tag = self.tags.get(signature)
        if tag is None:
            return None
        for name in ("LocalizedText", "TextData", "ASCII", "Text"):
            node = tag.node.find(f".//{name}")
            if node is not None:
                return (node.text or "").strip()
        return None

    @property
    def description(self) -> str | None:
        """The ``desc`` tag's text, else None."""
        return self.text("desc")

    @property
    def copyright(self) -> str | None:
        """The ``cprt`` tag's text, else None."""
        return self.text("cprt")

    def channel_names(self, signature: str = "mcta") -> list[str] | None:
        """Names of a tagArrayType of utf8 texts, else None.

        Parameters
        ----------
        signature : str, optional
            The tag signature (``mcta``: the MCS channels' names).

        Returns
        -------
        list of str or None
            The names in order.
        """
        tag = self.tags.get(signature)
        if tag is None or tag.type != "tagArrayType":
            return None
        array = tag.node.find("ArrayTags")
        names = []
        for item in (array if array is not None else []):
            if not isinstance(item.tag, str):
                continue
            if item.tag != "utf8TextType":
                raise AppearError(f"{signature} holds a {item.tag}, utf8TextType expected",
                                  where=self.where)
            names.append((item.findtext("TextData") or "").strip())
        return names

    def numbers(self, signature: str) -> np.ndarray | None:
        """Values of a numeric array tag (uInt16NumberType, float16NumberType, ...), else None.

        Parameters
        ----------
        signature : str
            A numeric tag's signature (``mdv `` for the MCS defaults).

        Returns
        -------
        numpy.ndarray or None
            The values, float64.
        """
        tag = self.tags.get(signature)
        if tag is None or not tag.type.endswith(("NumberType", "ArrayType")) or \
                tag.type in ("tagArrayType", "XYZArrayType"):
            return None
        return _floats(tag.node.findtext("Data"), f"{self.where} (tag {signature})")

    def xyz(self, signature: str) -> tuple | None:
        """First XYZ of an XYZType tag, else None.

        Parameters
        ----------
        signature : str
            The tag signature (``wtpt``, ...).

        Returns
        -------
        tuple or None
            X, Y, Z (Y = 1) as a binary profile stores them (:func:`s15fixed16`).
        """
        tag = self.tags.get(signature)
        if tag is None or tag.type not in ("XYZType", "XYZArrayType"):
            return None
        return _xyz(tag.node.find("XYZNumber"), self.where, fixed=True)

    @property
    def media_white(self) -> tuple | None:
        """The media white point (``wtpt``, Y = 1), else None."""
        return self.xyz("wtpt")

    @cached_property
    def viewing_conditions(self) -> ViewingConditions | None:
        """The ``svcn`` tag, else None."""
        tag = self.tags.get("svcn")
        if tag is None or tag.type != "spectralViewingConditionsType":
            return None
        node, where = tag.node, f"{self.where} (tag svcn)"
        obs_node = node.find("ObserverFuncs")
        obs_range = _range(obs_node, where)
        observer = None
        if obs_range is not None:
            observer = _floats(obs_node.text, where, 3 * obs_range.steps)
            if observer.size != 3 * obs_range.steps:
                raise AppearError(f"ObserverFuncs holds {observer.size} values, "
                                  f"{3 * obs_range.steps} expected", where=where)
            observer = observer.reshape(3, obs_range.steps)
        ill_node = node.find("IlluminantSPD")
        ill_range = _range(ill_node, where)
        illuminant = None
        if ill_range is not None:
            illuminant = _floats(ill_node.text, where, ill_range.steps)
            if illuminant.size != ill_range.steps:
                raise AppearError(f"IlluminantSPD holds {illuminant.size} values, "
                                  f"{ill_range.steps} expected", where=where)
        cct = node.findtext("ColorTemperature")
        return ViewingConditions(
            observer, obs_range, illuminant, ill_range,
            _xyz(node.find("IlluminantXYZ"), where), _xyz(node.find("SurroundXYZ"), where),
            (node.findtext("StdIlluminant") or "").strip(),
            (node.findtext("StdObserver") or "").strip(),
            _leading_float(cct))

    @cached_property
    def named_colours(self) -> dict[str, NamedColour] | None:
        """The ``ncl2`` named colour array: name -> colour; the tint-zero entry as key ''."""
        tag = self.tags.get("ncl2")
        if tag is None or tag.type != "tagArrayType":
            return None
        out: dict[str, NamedColour] = {}
        for item in tag.node.iterfind("ArrayTags/tagStructureType"):
            sig = (item.findtext("StructureSignature") or "").strip()
            members = {}
            for m in item.iterfind("MemberTags/*"):
                if isinstance(m.tag, str):
                    members[_signature(m.findtext("TagSignature"))] = m
            name = ""
            if "name" in members:
                name = (members["name"].findtext("TextData") or "").strip()
            elif sig != "tnt0":
                continue

            def values(key):
                node = members.get(key)
                if node is None:
                    return None
                v = _floats(node.findtext("Data"), f"{self.where} (ncl2 {name or sig})")
                if node.tag.startswith("float16"):
                    v = round_f16(v).astype(np.float64)          # icFtoF16
                elif node.tag.startswith("float32"):
                    v = v.astype(np.float32).astype(np.float64)
                return v

            out[name] = NamedColour(name, values("pcs "), values("spec"), values("tint"))
        return out


class IdentityTransform:
    """A multiProcessElementType with no elements: the identity on ``n`` channels.

    The reference accepts such tags (the PCC test profiles use them for D2B3 / B2D3 of a
    reflectance data space that equals the spectral PCS).

    Parameters
    ----------
    n : int
        The channel count in and out.
    """

    def __init__(self, n: int):
        self.n_in = self.n_out = n

    def apply(self, x, env=None):
        """Return the values unchanged (a float32 copy).

        Parameters
        ----------
        x : array_like, shape (N, n)
            Values.
        env : dict or None, optional
            CMM environment variables (not used).

        Returns
        -------
        numpy.ndarray
            float32 copy of ``x``, shape (N, n).

        Raises
        ------
        AppearError
            ``x`` does not have ``n`` channels.
        """
        x = np.asarray(x, dtype=np.float32)
        if x.shape[-1] != self.n_in:
            raise AppearError(f"identity transform takes {self.n_in} channels, got {x.shape[-1]}")
        return x.copy()


class LutTransform:
    """A lutAtoBType / lutBtoAType tag made of curves (and a matrix).

    It runs on the PCS's internal (integer-style) encoding, as the reference's
    CIccXform3DLut applies it. Curves of 0 entries or the 2-entry ramp 0..65535 are the
    identity and are skipped (as the reference does, so their inputs are not clipped);
    other tabulated curves clip to [0, 1] and interpolate linearly. A CLUT is not supported
    (no kit profile uses one here).

    Parameters
    ----------
    n_in, n_out : int
        The channel counts in and out.
    stages : list of tuple
        In order: ``("matrix", m, offset)`` (3 x 3 and 3) or ``("curves", tables)`` (one
        table on [0, 1] per channel, None for an identity curve).
    """

    internal_pcs = True

    def __init__(self, n_in: int, n_out: int, stages: list):
        self.n_in, self.n_out, self.stages = n_in, n_out, stages

    @classmethod
    def parse(cls, node, where: str) -> "LutTransform":
        """Read a lutAtoBType / lutBtoAType element.

        Parameters
        ----------
        node : lxml.etree._Element
            The tag's type element.
        where : str
            The profile and tag, named in errors.

        Returns
        -------
        LutTransform
            A2B: A curves, M curves, matrix, B curves; B2A the reverse (CIccXform3DLut).

        Raises
        ------
        AppearError
            No channel counts, a CLUT, or curve and matrix values that are not numbers.
        """
        ch = node.find("Channels")
        try:
            n_in, n_out = int(ch.get("InputChannels")), int(ch.get("OutputChannels"))
        except (AttributeError, TypeError, ValueError):
            raise AppearError("lut tag needs <Channels InputChannels= OutputChannels=>",
                              where=where) from None
        if node.find("CLUT") is not None:
            raise AppearError("lutAtoB / lutBtoA tags with a CLUT are not supported",
                              where=where)
        # CIccXform3DLut: A2B applies A, (CLUT), M, matrix, B; B2A the reverse
        order = (["ACurves", "MCurves", "Matrix", "BCurves"] if node.tag == "lutAtoBType"
                 else ["BCurves", "Matrix", "MCurves", "ACurves"])
        stages = []
        for name in order:
            sub = node.find(name)
            if sub is None:
                continue
            if name == "Matrix":
                vals = _floats(sub.text if sub.text and sub.text.strip() else
                               " ".join(sub.itertext()), where, 12)
                m = np.zeros(12)
                m[:vals.size] = vals
                stages.append(("matrix", m[:9].reshape(3, 3), m[9:12]))
                continue
            curves = []
            for c in sub.iterfind("Curve"):
                table = _floats(c.text, where)
                curves.append(None if table.size == 0 or np.array_equal(table, [0, 65535])
                              else table / 65535.0)
            if any(c is not None for c in curves):
                stages.append(("curves", curves))
        return cls(n_in, n_out, stages)

    def apply(self, x, env=None):
        """Run values through the curves and matrix.

        Parameters
        ----------
        x : array_like, shape (N, n_in)
            Values in the PCS's internal encoding (0-1).
        env : dict or None, optional
            CMM environment variables (not used).

        Returns
        -------
        numpy.ndarray
            float32, shape (N, n_out).
        """
        x = np.array(x, dtype=np.float64)
        for stage in self.stages:
            if stage[0] == "matrix":
                x = x @ stage[1].T + stage[2]
            else:
                for i, table in enumerate(stage[1]):
                    if table is not None:
                        grid = np.linspace(0.0, 1.0, table.size)
                        x[:, i] = np.interp(np.clip(x[:, i], 0, 1), grid, table)
        return x.astype(np.float32)


def _empty_chain(node, where: str):
    mpe = node.find("MultiProcessElements")
    if mpe is None or any(isinstance(c.tag, str) for c in mpe):
        return None
    try:
        n_in, n_out = int(mpe.get("InputChannels")), int(mpe.get("OutputChannels"))
    except (TypeError, ValueError):
        raise AppearError("MultiProcessElements needs InputChannels and OutputChannels",
                          where=where) from None
    if n_in != n_out or not 0 < n_in <= 65535:
        raise AppearError(f"a tag without elements must map {n_in} channels to as many, "
                          f"not {n_out}", where=where)
    return IdentityTransform(n_in)


_TAG_NAMES = {
    "copyrightTag": "cprt", "profileDescriptionTag": "desc", "mediaWhitePointTag": "wtpt",
    "customToStandardPccTag": "c2sp", "standardToCustomPccTag": "s2cp",
    "spectralViewingConditionsTag": "svcn", "spectralWhitePointTag": "swpt",
    "materialTypeArrayTag": "mcta", "materialDefaultValuesTag": "mdv ",
    "namedColorV5Tag": "ncl2", "AToM0Tag": "A2M0", "MToA0Tag": "M2A0",
    "luminanceTag": "lumi", "spectralDataInfoTag": "sdin",
}


def tag_signature(name: str) -> str | None:
    """Signature of a tag written by name (``AToB1Tag`` -> 'A2B1'), else None.

    Parameters
    ----------
    name : str
        The XML element name of the tag.

    Returns
    -------
    str or None
        The 4-character signature.
    """
    if name in _TAG_NAMES:
        return _TAG_NAMES[name]
    m = re.fullmatch(r"(A|B|D|M)To(A|B|D|S)([0-3])Tag", name)
    if m:
        return f"{m.group(1)}2{m.group(2)}{m.group(3)}"
    return None


def _parse_header(node, where: str) -> Header:
    if node is None:
        raise AppearError("profile has no Header", where=where)

    def text(name):
        return node.findtext(name)

    device_class = _signature(text("ProfileDeviceClass"))
    if device_class not in DEVICE_CLASSES:
        raise AppearError(f"unknown profile class {device_class!r}", where=where)
    colour_space = _signature(text("DataColourSpace"))
    pcs = _signature(text("PCS"))
    for label, sig in (("data colour space", colour_space), ("PCS", pcs),
                       ("spectral PCS", _signature(text("SpectralPCS"))),
                       ("MCS", _signature(text("MCS")))):
        if sig:
            try:
                space_channels(sig)
            except ValueError:
                raise AppearError(f"unknown {label} {sig!r}", where=where) from None
    try:
        version = float((text("ProfileVersion") or "5.0").strip())
    except ValueError:
        raise AppearError(f"bad ProfileVersion {text('ProfileVersion')!r}", where=where) from None
    intent_text = (text("RenderingIntent") or "perceptual").strip().lower()
    if intent_text.isdigit():
        intent = int(intent_text)
    elif intent_text in INTENTS:
        intent = INTENTS[intent_text]
    else:
        raise AppearError(f"unknown rendering intent {intent_text!r}", where=where)
    ill = node.find("PCSIlluminant/XYZNumber")
    illuminant = _xyz(ill, where, fixed=True) if ill is not None else PCS_WHITE
    flags = node.find("ProfileFlags")
    subset = flags is not None and (flags.get("MCSNeedsSubset") or "").lower() == "true"
    sr = node.find("SpectralRange/Wavelengths")
    bsr = node.find("BiSpectralRange/Wavelengths")
    header = Header(device_class, colour_space, pcs, version,
                    _signature(text("ProfileDeviceSubClass")), intent, illuminant,
                    _signature(text("SpectralPCS")), _range(sr, where), _range(bsr, where),
                    _signature(text("MCS")), subset)
    if header.spectral_pcs and header.spectral_range is None:
        raise AppearError("spectral PCS without a SpectralRange", where=where)
    return header


def load_profile(path) -> Profile:
    """Read a profile: the reference's XML, or a binary ICC profile.

    A binary profile is recognised by its first bytes, not its name, and decoded by
    :mod:`appear_cli.iccmax.binary` into the same XML tree.

    Parameters
    ----------
    path : str or os.PathLike
        The profile file; errors name it.

    Returns
    -------
    Profile
        The profile (tags parsed on demand).

    Raises
    ------
    AppearError
        A missing or unreadable file, XML or binary that does not parse, a header or tag
        that is not well formed.
    """
    path = Path(path)
    require_file(path, "profile")
    from appear_cli.iccmax import binary

    if binary.sniff_file(path):
        return profile_from_tree(binary.decode_file(path), path)
    from appear_cli.iccmax.xmlsafe import parse_xml_file

    return profile_from_tree(parse_xml_file(path), path)


def profile_from_tree(root, path) -> Profile:
    """The :class:`Profile` of an ``<IccProfile>`` tree.

    Parameters
    ----------
    root : lxml.etree._Element
        The tree: parsed XML, or what :func:`appear_cli.iccmax.binary.decode` makes of a
        binary.
    path : str or os.PathLike
        Named in errors; its folder is where imports resolve.

    Returns
    -------
    Profile
        The profile.

    Raises
    ------
    AppearError
        Another root element, a header that is not well formed, an unknown tag element.
    """
    path = Path(path)
    where = str(path)
    if root.tag != "IccProfile":
        raise AppearError(f"root element is <{root.tag}>, <IccProfile> expected", where=where)
    header = _parse_header(root.find("Header"), where)
    tags: dict[str, Tag] = {}
    tags_node = root.find("Tags")
    for node in (tags_node if tags_node is not None else []):
        if not isinstance(node.tag, str):
            continue
        sig_nodes = node.findall("TagSignature")
        if not sig_nodes:
            # the other spelling: <AToB1Tag><multiProcessElementType>...</...></AToB1Tag>
            sig = tag_signature(node.tag)
            inner = [c for c in node if isinstance(c.tag, str)]
            if sig is None or len(inner) != 1:
                raise AppearError(f"unknown tag <{node.tag}>",
                                  where=located(where, getattr(node, "sourceline", None)))
            tags[sig] = Tag(inner[0].tag, sig, inner[0])
            continue
        for sig_node in sig_nodes:
            sig = _signature(sig_node.text)
            if sig:
                tags[sig] = Tag(node.tag, sig, node)
    return Profile(path, header, tags)
