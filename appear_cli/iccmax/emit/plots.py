"""Check sheets (PNG) of an emitted profile: what it computes through the project's engine,
beside the Python implementation of the same math (``appear make-profile --plot``).

* ``spectral``: B2A3 reflectances of a few realisable colours, profile against estimator;
* ``brdf-mvis`` / ``brdf-mvis-normal``: Y against the reflection angle for incidences 0-60
  degrees (flat surface; the normal variant with an upright normal), profile against model;
* ``brdf-interp``: each interpolated parameter, profile against the Article V algorithm, on
  mixtures of the primaries.
"""

from __future__ import annotations


import numpy as np

from appear_cli.errors import AppearError


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, png_path, inputs=()):
    from appear_cli.fileio import atomic_output

    with atomic_output(png_path, inputs=inputs) as tmp:
        fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
    import matplotlib.pyplot as plt

    plt.close(fig)


def plot_profile(kind: str, profile_path, model: dict, options: dict, png_path, inputs=()) -> dict:
    """Draw the check sheet of an emitted profile into ``png_path``.

    Parameters
    ----------
    kind : str
        The kind it was emitted as (``spectral``, ``brdf-mvis``, ``brdf-mvis-normal`` or
        ``brdf-interp``).
    profile_path : str or path_like
        The emitted profile.
    model : dict
        The model file it was emitted from.
    options : dict
        The emission options (``form``, ``slopes``).
    png_path : str or path_like
        The PNG written.
    inputs : tuple of path_like, optional
        Input files the PNG must not overwrite.

    Returns
    -------
    dict
        ``{"plot_max_abs_difference": x}``, the largest |profile - Python| seen.

    Raises
    ------
    AppearError
        A kind without a check sheet.
    """
    from appear_cli.iccmax.profile import load_profile

    prof = load_profile(profile_path)
    if kind == "spectral":
        return _spectral(prof, model, png_path, inputs)
    if kind in ("brdf-mvis", "brdf-mvis-normal"):
        return _mvis(prof, model, options, png_path, kind == "brdf-mvis-normal", inputs)
    if kind == "brdf-interp":
        return _interp(prof, model, options, png_path, inputs)
    raise AppearError(f"--plot: no check sheet for {kind} (it passes its channels unchanged)")


def _spectral(prof, model, png_path, inputs):
    from appear_cli.iccmax.emit.spectral import check_colours
    from appear_cli.spectral import load_estimator

    est = load_estimator(model)
    R = check_colours(est.grid, 6, 4)
    xyz = R @ est.A / 100.0
    got = prof.transform("B2A3").apply(xyz.astype(np.float32)).astype(float)
    ref = est.predict(100.0 * xyz)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    wl = est.grid.wavelengths
    for k in range(len(R)):
        line, = ax.plot(wl, ref[k], lw=1.5)
        ax.plot(wl, got[k], "o", ms=3, color=line.get_color())
    err = float(np.abs(got - ref).max())
    ax.set_xlabel("wavelength (nm)")
    ax.set_ylabel("reflectance")
    ax.set_title(f"B2A3 ({model.get('method')}): estimator (lines), profile through the engine (dots); "
                 f"max |diff| {err:.2g}", fontsize=8)
    _save(fig, png_path, inputs)
    return {"plot_max_abs_difference": err}


def _mvis_params(brdf, model):
    samples = model.get("samples") if isinstance(model.get("samples"), dict) else {}
    if samples:
        names = list(samples)[:4]
        return names, np.array([samples[n]["values"] for n in names], dtype=float)
    return [f"{brdf.name} start values"], np.array([brdf.start], dtype=float)


def _mvis(prof, model, options, png_path, normal, inputs):
    from appear_cli.brdf.geometry import vectors_3d
    from appear_cli.iccmax.emit.brdf import read_fit, reference_mvis

    brdf, white, _ = read_fit(model)
    form = options.get("form") or "fit"
    names, P = _mvis_params(brdf, model)
    chain = prof.transform("M2B0")
    tr = np.arange(-80.0, 80.5, 2.5)
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(P), figsize=(4.2 * len(P), 3.6), squeeze=False)
    worst = 0.0
    for k, ax in enumerate(axes[0]):
        for ti in (0.0, 15.0, 30.0, 45.0, 60.0):
            got = np.empty(len(tr))
            for j, r in enumerate(tr):
                if normal:
                    env = {"lZ": ti, "lA": 180.0, "vZ": abs(r), "vA": 0.0 if r >= 0 else 180.0}
                    x = np.r_[P[k], 0.0, 0.0, 1.0][None].astype(np.float32)
                else:
                    env = {"tI": ti, "tR": r}
                    x = P[k][None].astype(np.float32)
                got[j] = chain.apply(x, env=env)[0, 1]
            if normal:
                L, V = vectors_3d(ti, 180.0, np.abs(tr), np.where(tr >= 0, 0.0, 180.0))
                ref = reference_mvis(brdf, P[k], white, form, L=L, V=V, N=np.array([0.0, 0.0, 1.0]))[:, 1]
            else:
                ref = reference_mvis(brdf, P[k], white, form, theta_i=ti, theta_r=tr)[:, 1]
            worst = max(worst, float(np.nanmax(np.abs(got - ref))))
            line, = ax.plot(tr, ref, lw=1.2, label=f"ti {ti:g}")
            ax.plot(tr, got, ".", ms=3, color=line.get_color())
        ax.set_title(f"{names[k]}", fontsize=8)
        ax.set_xlabel("reflection angle (deg, mirror at +ti)")
        ax.set_ylabel("Y (Y = 1 scale)")
        ax.legend(fontsize=6)
    fig.suptitle(f"{brdf.name} MVIS ({form} form): model (lines), profile through the engine (dots); "
                 f"max |diff| {worst:.2g}", fontsize=8)
    fig.tight_layout()
    _save(fig, png_path, inputs)
    return {"plot_max_abs_difference": worst}


def _interp(prof, model, options, png_path, inputs):
    from appear_cli.brdf.interpolate import Interpolator
    from appear_cli.iccmax.emit.interp import mixtures

    it = Interpolator.from_fit(model)
    xyz = mixtures(it.xyz, 600, 11)
    x = (xyz / 100.0).astype(np.float32)
    if options.get("slopes") is not None:
        x = np.c_[x, np.zeros(len(x), np.float32)]   # flat: slope 0
    got = prof.transform("A2M0").apply(x).astype(float)
    ref = it.interpolate(100.0 * x[:, :3].astype(float))
    P = ref.shape[1]
    plt = _pyplot()
    fig, axes = plt.subplots(1, P, figsize=(2.6 * P, 2.8), squeeze=False)
    for k, ax in enumerate(axes[0]):
        ax.plot(ref[:, k], got[:, k], ".", ms=2)
        lo, hi = float(np.min(ref[:, k])), float(np.max(ref[:, k]))
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.6)
        ax.set_title(it.model.parameters[k], fontsize=8)
        ax.set_xlabel("Article V (Python)", fontsize=7)
        ax.set_ylabel("profile (engine)", fontsize=7)
        ax.tick_params(labelsize=6)
    err = float(np.abs(got - ref).max())
    fig.suptitle(f"brdf-interp: {len(xyz)} mixtures of the primaries (flat); max |diff| {err:.2g}", fontsize=8)
    fig.tight_layout()
    _save(fig, png_path, inputs)
    return {"plot_max_abs_difference": err}
