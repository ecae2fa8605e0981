"""Rendering through the emitted MID and MVIS profiles (Article VI / VII; seed Fig. 3.2, 5.1).

:class:`ProfileRenderer`: MID (A2M0, appearance channels -> MCS) linked to MVIS (M2B0 with
per-pixel normals, MCS -> XYZ, env ``lZ, lA, vZ, vA``) by :class:`appear_cli.iccmax.cmm.Chain`.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from appear_cli.errors import AppearError


class ProfileRenderer:
    """Render blocks through an emitted MID profile and an MVIS profile with per-pixel normals.

    The MID (A2M0: appearance channels -> MCS) and the MVIS (M2B0: MCS -> XYZ, env
    ``lZ, lA, vZ, vA``) are linked by the project's CMM (:class:`appear_cli.iccmax.cmm.Chain`: MCS channels matched by name)
    and run by its engine (Article VI / VII workflow, seed Fig. 3.2 and 5.1).

    ``encoding="unit"`` (default) is what a reference CMM can carry: device and MCS values
    live in [0, 1], so each appearance sample enters as ``(v - lo) / (hi - lo)`` over the
    model's parameter bounds (normals over [-1, 1]), clipped to [0, 1] like the reference
    clips device data (the count of clipped samples is kept in ``clipped_samples``), and the
    MVIS profile decodes it. ``encoding="raw"`` passes the stored floats unclipped (the MID's
    raw encoding, through the chain's internal path). The output is XYZ on the Y = 1 scale.

    Parameters
    ----------
    mid_path, mvis_path : path
        The MID and MVIS profiles (XML or binary).
    lo, hi : array_like, shape (P + 3,), optional
        Bounds of the appearance channels for ``encoding="unit"``; None for ``"raw"``.
    """

    engine = "profiles"

    def __init__(self, mid_path, mvis_path, lo=None, hi=None):
        from appear_cli.iccmax.profile import load_profile

        self.profiles = {"mid": str(mid_path), "mvis": str(mvis_path)}
        self._mid, self._mvis = load_profile(mid_path), load_profile(mvis_path)
        self._lo = None if lo is None else np.asarray(lo, dtype=np.float64)
        self._span = None if hi is None else np.asarray(hi, dtype=np.float64) - self._lo
        self.encoding = "raw" if lo is None else "unit"
        self.clipped_samples = 0
        self._lock = threading.Lock()
        self._chain = None
        self._geometry = None
        self.n_in = self._chain_for((0.0, 180.0), (45.0, 0.0)).n_in

    @classmethod
    def emit(cls, fit: dict, profile_dir: Path, inputs=(), encoding: str = "unit") -> "ProfileRenderer":
        """Emit ``brdf-mid`` (with normals) and ``brdf-mvis-normal`` for ``fit`` and load them.

        Parameters
        ----------
        fit : dict
            The primaries' BRDF fit.
        profile_dir : path
            Where the two profiles are written (created when missing).
        inputs : tuple of str, optional
            Input paths the profiles may not overwrite.
        encoding : {"unit", "raw"}, optional
            The MID's device encoding (see the class).

        Returns
        -------
        ProfileRenderer

        Raises
        ------
        AppearError
            An unknown encoding.
        """
        from appear_cli.iccmax.emit import write_profile
        from appear_cli.iccmax.emit.brdf import channel_ranges
        from appear_cli.brdf.models import get_model

        if encoding not in ("unit", "raw"):
            raise AppearError(f"unknown MID encoding {encoding!r}; use unit or raw")
        profile_dir = Path(profile_dir)
        if not profile_dir.is_dir():
            profile_dir.mkdir(parents=True)
        name = fit["model"]
        mid_path = profile_dir / f"{name}-mid.xml"
        mvis_path = profile_dir / f"{name}-mvis-normal.xml"
        opts = {"encoding": encoding}
        write_profile("brdf-mid", fit, mid_path, dict(opts, normal=True), inputs=inputs)
        write_profile("brdf-mvis-normal", fit, mvis_path, opts, inputs=inputs)
        if encoding == "raw":
            return cls(mid_path, mvis_path)
        _, lo, hi = channel_ranges(get_model(name), True)
        return cls(mid_path, mvis_path, lo, hi)

    def _chain_for(self, light, view):
        from appear_cli.iccmax.cmm import Chain, Link

        geometry = (tuple(light), tuple(view))
        if self._geometry != geometry:
            env = {"lZ": float(light[0]), "lA": float(light[1]),
                   "vZ": float(view[0]), "vA": float(view[1])}
            self._chain = Chain([Link(self._mid), Link(self._mvis, env=env)], first_input=True)
            self._geometry = geometry
        return self._chain

    def __call__(self, params, normals, light, view):
        from appear_cli.iccmax import pcs

        h, w = params.shape[:2]
        # one channel-first float64 buffer (the engine's layout), scaled in place (the same
        # operations as (x - lo) / span); the chain gets its pixel-major view, so every step
        # after this one runs on contiguous rows instead of transposing 8 channels
        n_par, m = params.shape[-1], h * w
        X = np.empty((n_par + 3, m), dtype=np.float64)
        X[:n_par] = params.reshape(m, n_par).T
        X[n_par:] = normals.reshape(m, 3).T
        x = X.T
        chain = self._chain_for(light, view)
        if x.shape[1] != chain.n_in:
            raise AppearError(f"the MID profile takes {chain.n_in} channels, the appearance image "
                              f"has {x.shape[1]}", where=self.profiles["mid"])
        if self.encoding == "unit":
            u = x
            u -= self._lo
            u /= self._span
            clipped = int(np.count_nonzero(u < 0.0)) + int(np.count_nonzero(u > 1.0))
            with self._lock:                      # blocks may render on several threads
                self.clipped_samples += clipped
            xyz = chain.run(u, "icEncodeFloat", "icEncodeFloat")      # clips device data as the reference
        else:
            y = chain.apply_internal(x)                              # raw floats, unclipped
            space, device = chain.output_space_for_encoding()
            xyz = pcs.from_internal(space, "icEncodeFloat", y, device=device)
        return np.asarray(xyz, dtype=np.float64).reshape(h, w, 3)
