"""A named colour profile (``nmcl`` class, ``ncl2`` array) as a chain's first transform:
colour names and tints -> spectral PCS or PCS values (``CIccXformNamedColor``,
``CIccStructNamedColor::GetTint``)."""

from __future__ import annotations

import numpy as np

from appear_cli.defaults import PCS_WHITE
from appear_cli.errors import AppearError
from appear_cli.iccmax.cmm import pcs
from appear_cli.iccmax.cmm.spaces import PERCEPTUAL
from appear_cli.iccmax.cmm.xform import Xform
from appear_cli.iccmax.cmm.pcs import ConnectionConditions, f32


_REF_BLACK = np.array([0.00336, 0.0034731, 0.00287])
_REF_WHITE = np.array(PCS_WHITE)


class NamedXform(Xform):
    """A named colour profile's ``ncl2`` array as a chain's first transform.

    Colour names and tints -> spectral PCS (when the profile has one and D2B tags are
    allowed) or PCS (CIccXformNamedColor with CIccArrayNamedColor /
    CIccStructNamedColor::GetTint).

    Parameters
    ----------
    profile : Profile
        The ``nmcl`` profile (:class:`~appear_cli.iccmax.cmm.profile.Profile`).
    intent : int
        The rendering intent, 0-3 (also the tag's intent).
    use_spectral : bool
        The colours' spectral values (``spec``) are given, else their PCS values.
    cc : ConnectionConditions
        The profile's connection conditions
        (:class:`~appear_cli.iccmax.cmm.pcs.ConnectionConditions`).
    env : dict
        Name -> value of the CMM environment variables for this profile.

    Raises
    ------
    AppearError
        The profile holds no ``ncl2`` colours.
    """

    def __init__(self, profile, intent: int, use_spectral: bool, cc: ConnectionConditions,
                 env: dict):
        super().__init__(profile, is_input=True, intent=intent, tag_intent=intent, tag="ncl2",
                         use_spectral=use_spectral, abs_to_rel=False, mcs=None, cc=cc, env=env,
                         load_chain=False)
        colours = profile.named_colours
        if not colours:
            raise AppearError("named colour profile has no ncl2 colours", where=profile.where)
        self.colours = colours

    def src_space(self) -> str:
        """``nmcl``: this transform reads colour names."""
        return "nmcl"

    def n_src(self) -> int:
        """One: a colour name (with its tint) a value."""
        return 1

    def begin(self) -> None:
        """Media white scaling as :meth:`Xform.begin`, and the v2 -> v4 black point.

        The black point adjustment is made for perceptual intent on a colorimetric PCS
        (no perceptual handling in the profile).
        """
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
        """Look up named colours at their tints.

        Parameters
        ----------
        names : list of str
            N colour names of the profile.
        tints : array_like, shape (N,)
            The tint of each, 0-1 (clipped), interpolated between the colour's tint steps
            and the tint-zero entry as CIccStructNamedColor::GetTint.

        Returns
        -------
        numpy.ndarray
            (N, n_dst) values in the internal encoding (spectral or PCS, AdjustPCS applied).

        Raises
        ------
        AppearError
            A name not in the profile, a colour without values of the channel count, tints
            that do not match its steps, no tint-zero entry where one is needed.
        """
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

    def stages(self) -> list:
        """No stages: the named colours enter through :meth:`apply_named`.

        Returns
        -------
        list
            Empty; the pipeline starts after the named colours.
        """
        return []

    def apply(self, x):
        """Refuse device values: a named colour profile takes colour names.

        Parameters
        ----------
        x : numpy.ndarray
            Values given as to any transform (not read).

        Raises
        ------
        AppearError
            Always: give a named colour data file ('nmcl') instead.
        """
        raise AppearError("a named colour profile takes colour names; give a named colour "
                          "data file ('nmcl')", where=self.profile.where)
