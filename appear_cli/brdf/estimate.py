"""Article IV: estimating whole gonio tables of a print from four measurements per sample.

For every target geometry a third-order polynomial in two *base* reflectance factors, applied
wavelength by wavelength, is fitted on the training samples (substrate, C, M, Y):

    r_target(lambda) = sum_k a_k t_k(x1(lambda), x2(lambda)),
    t = [1, x1, x2, x1^2, x1 x2, x2^2, x1^3, x1^2 x2, x1 x2^2, x2^3]

with ``x1, x2`` the sample's reflectance factors at the two base geometries; the coefficients
``a`` (10 per target geometry) are the least-squares solution over all training samples and
wavelengths together (the seed's eq. 1 and 2 stack the four samples' 1 x 81 spectra). Base
geometries (GUIDE.md, seed convention -> GUIDE.md convention): ``(-45, 0)`` and ``(-60, 65)``
-> (45, 0) and (60, 65) for diffuse and near-specular targets; ``(-45, 45)`` and ``(-60, 60)``
-> (45, 45) and (60, 60) for specular targets. A new sample's table is then predicted from its
four base measurements. Base geometries themselves are returned as measured and left out of
the error statistics.

Errors per region (diffuse, near-specular, specular): NRMSD (root mean square difference of the
spectrum divided by the range of the reference spectrum) and Delta E00 (CIELAB relative to the
perfect diffuser under the table's illuminant and observer). Tables without spectra are handled
channel-wise on X, Y, Z (a documented fallback, reported).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from appear_cli.errors import AppearError

#: Base geometries in the GUIDE.md convention: (theta_i, theta_r).
BASES_DIFFUSE = ((45.0, 0.0), (60.0, 65.0))
BASES_SPECULAR = ((45.0, 45.0), (60.0, 60.0))
TRAINING = ("W", "C", "M", "Y")
TERMS = ("1", "x1", "x2", "x1^2", "x1*x2", "x2^2", "x1^3", "x1^2*x2", "x1*x2^2", "x2^3")


def poly3_terms(x1, x2) -> np.ndarray:
    """The 10 third-order terms of two predictors, in :data:`TERMS` order (Article IV).

    Parameters
    ----------
    x1, x2 : array_like
        The reflectance factors at the two base geometries (same shape).

    Returns
    -------
    ndarray, shape (..., 10)
        ``1, x1, x2, x1^2, x1 x2, x2^2, x1^3, x1^2 x2, x1 x2^2, x2^3``.
    """
    x1 = np.asarray(x1, float)
    x2 = np.asarray(x2, float)
    return np.stack([np.ones_like(x1), x1, x2, x1 * x1, x1 * x2, x2 * x2,
                     x1 ** 3, x1 * x1 * x2, x1 * x2 * x2, x2 ** 3], axis=-1)


@dataclass
class EstimationModel:
    """Per target geometry: coefficients (10) and which base pair it uses.

    Parameters
    ----------
    geometries : ndarray, shape (G, 2)
        ``theta_i, theta_r`` of the targets, degrees (GUIDE.md).
    regions : ndarray, shape (G,)
        Their region names.
    coefficients : ndarray, shape (G, 10)
        The polynomial coefficients ``a``.
    base_pair : ndarray of int, shape (G,)
        0 = diffuse bases, 1 = specular bases.
    bases : tuple
        ``(BASES_DIFFUSE, BASES_SPECULAR)`` as used.
    training : tuple of str
        The training samples.
    channels : str
        ``"spectral"`` or ``"xyz"``.
    base_keys : frozenset, optional
        The base geometries (rounded angle pairs).
    """

    geometries: np.ndarray    # (G, 2) theta_i, theta_r (GUIDE.md)
    regions: np.ndarray       # (G,) region names
    coefficients: np.ndarray  # (G, 10)
    base_pair: np.ndarray     # (G,) 0 = diffuse bases, 1 = specular bases
    bases: tuple              # (BASES_DIFFUSE, BASES_SPECULAR)
    training: tuple
    channels: str             # "spectral" or "xyz"
    base_keys: frozenset = frozenset()   # the base geometries (rounded angle pairs)

    def to_dict(self) -> dict:
        """The model as JSON-able data (``format="appear-brdf-estimator"``).

        Returns
        -------
        dict
            Terms, training, channels, bases and per geometry its angles, region, bases and
            coefficients.
        """
        return {"format": "appear-brdf-estimator", "version": 1, "terms": list(TERMS),
                "training": list(self.training), "channels": self.channels,
                "bases": {"diffuse": [list(b) for b in self.bases[0]],
                          "specular": [list(b) for b in self.bases[1]]},
                "geometries": [{"theta_i": float(g[0]), "theta_r": float(g[1]), "region": str(r),
                                "bases": "specular" if bp else "diffuse",
                                "coefficients": [float(c) for c in a]}
                               for g, r, bp, a in zip(self.geometries, self.regions, self.base_pair,
                                                      self.coefficients)]}


def _values(table):
    return (table.spectra, "spectral") if table.spectra is not None else (table.xyz / 100.0, "xyz")


def _geometry_index(table, rows):
    """``{(theta_i, theta_r): row}`` for in-plane rows of one sample."""
    out = {}
    for r in rows:
        if table.inplane[r]:
            out[(round(float(table.theta_i[r]), 6), round(float(table.theta_r[r]), 6))] = int(r)
    return out


def _base_values(table, vals, sample, bases):
    idx = _geometry_index(table, table.rows_of(sample))
    out = []
    for pair in bases:
        got = []
        for g in pair:
            key = (round(g[0], 6), round(g[1], 6))
            if key not in idx:
                raise AppearError(f"sample {sample!r} lacks the base geometry theta_i {g[0]:g}, "
                                  f"theta_r {g[1]:g} (GUIDE.md convention)", where=table.source)
            got.append(vals[idx[key]])
        out.append(got)
    return out, idx


def train(table, training=TRAINING, bases_diffuse=BASES_DIFFUSE, bases_specular=BASES_SPECULAR) -> EstimationModel:
    """Fit the per-geometry polynomials (Article IV eq. 1-2) on the ``training`` samples of ``table``.

    Parameters
    ----------
    table : GonioTable
        Gonio measurements (spectral or XYZ) with the training samples.
    training : sequence of str, optional
        The training samples (substrate, C, M, Y: :data:`TRAINING`).
    bases_diffuse : tuple of (float, float), optional
        Base geometries ``(theta_i, theta_r)`` of diffuse and near-specular targets, degrees.
    bases_specular : tuple of (float, float), optional
        Base geometries of specular targets, degrees.

    Returns
    -------
    EstimationModel
        Coefficients for every geometry all training samples have.

    Raises
    ------
    AppearError
        A training sample or base geometry missing from the table.
    """
    from appear_cli.brdf.geometry import region_of

    vals, channels = _values(table)
    missing = [s for s in training if s not in table.samples]
    if missing:
        raise AppearError(f"training samples {missing} are not in the table (has {table.samples})",
                          where=table.source)
    bases = (tuple(bases_diffuse), tuple(bases_specular))
    per = [_base_values(table, vals, s, bases) for s in training]
    common = set(per[0][1])
    for _, idx in per[1:]:
        common &= set(idx)
    base_keys = {(round(g[0], 6), round(g[1], 6)) for pair in bases for g in pair}
    geos = sorted(common)
    G = len(geos)
    regions = region_of(np.array([g[0] for g in geos]), np.array([g[1] for g in geos]))
    coef = np.zeros((G, len(TERMS)))
    pair = np.array([1 if r == "specular" else 0 for r in regions])
    for k, g in enumerate(geos):
        X, y = [], []
        for (bv, idx) in per:
            x1, x2 = bv[pair[k]]
            X.append(poly3_terms(x1, x2))
            y.append(vals[idx[g]])
        X = np.concatenate(X)
        y = np.concatenate(y)
        coef[k] = np.linalg.lstsq(X, y, rcond=None)[0]
    model = EstimationModel(geometries=np.array(geos, float).reshape(-1, 2), regions=regions,
                            coefficients=coef, base_pair=pair, bases=bases, training=tuple(training),
                            channels=channels, base_keys=frozenset(base_keys))
    return model


def predict(model: EstimationModel, base_values) -> np.ndarray:
    """Predicted values at the model's geometries from one sample's four base values.

    Parameters
    ----------
    model : EstimationModel
        The trained model.
    base_values : tuple
        ``((x1_diffuse, x2_diffuse), (x1_specular, x2_specular))``, each ndarray of shape (n,).

    Returns
    -------
    ndarray, shape (G, n)
        Reflectance factors (spectral, or XYZ on the Y = 1 scale).
    """
    out = []
    for k in range(len(model.geometries)):
        x1, x2 = base_values[model.base_pair[k]]
        out.append(poly3_terms(x1, x2) @ model.coefficients[k])
    return np.array(out)


def nrmsd(ref, est) -> np.ndarray:
    """RMSD over the last axis divided by the reference's range (max - min) along it.

    Parameters
    ----------
    ref : array_like, shape (..., n)
        Reference values.
    est : array_like, shape (..., n)
        Estimates.

    Returns
    -------
    ndarray, shape (...)
        NRMSD (a flat reference divides by 1).
    """
    ref = np.asarray(ref, float)
    est = np.asarray(est, float)
    rng = ref.max(-1) - ref.min(-1)
    rmsd = np.sqrt(((ref - est) ** 2).mean(-1))
    return rmsd / np.where(rng > 0, rng, 1.0)


def parse_bases(text: str) -> tuple:
    """``"45:0,60:65"`` -> ``((45.0, 0.0), (60.0, 65.0))`` (GUIDE.md convention).

    Parameters
    ----------
    text : str
        Two geometries ``THETA_I:THETA_R,THETA_I:THETA_R``, degrees.

    Returns
    -------
    tuple of (float, float)
        The two geometries.

    Raises
    ------
    AppearError
        Not two pairs of numbers.
    """
    try:
        pairs = tuple(tuple(float(v) for v in part.split(":")) for part in str(text).split(","))
    except ValueError:
        pairs = ()
    if len(pairs) != 2 or any(len(p) != 2 for p in pairs):
        raise AppearError(f"bases {text!r}: expected two geometries THETA_I:THETA_R,THETA_I:THETA_R")
    return pairs


def estimate_table(train_table, test_table=None, training=TRAINING, samples=None,
                   bases_diffuse=BASES_DIFFUSE, bases_specular=BASES_SPECULAR) -> tuple:
    """Train on ``train_table`` and predict every test sample.

    Parameters
    ----------
    train_table : GonioTable
        The table with the training samples.
    test_table : GonioTable, optional
        The samples to predict (default ``train_table``).
    training
        As :func:`train`.
    samples : sequence of str, optional
        Test samples (default: every sample that is not a training sample).
    bases_diffuse, bases_specular
        As :func:`train`.

    Returns
    -------
    report : dict
        ``format="appear-brdf-estimate"``: NRMSD and Delta E00 per region, per sample and in
        summary, and the model.
    predictions : dict
        ``{sample: (geometries (G, 2), values (G, n), measured (G, n) or NaN)}``.

    Raises
    ------
    AppearError
        Tables of different kinds or grids, missing bases, or no test samples.
    """
    from appear_cli import colorimetry
    from appear_cli.brdf.fit import region_stats

    test_table = train_table if test_table is None else test_table
    model = train(train_table, training, bases_diffuse, bases_specular)
    if test_table.spectra is None and model.channels == "spectral" or \
            test_table.spectra is not None and model.channels == "xyz":
        raise AppearError("training and test tables must both be spectral or both XYZ",
                          where=test_table.source)
    if model.channels == "spectral" and test_table.grid != train_table.grid:
        raise AppearError(f"test grid {test_table.grid} differs from the training grid {train_table.grid}",
                          where=test_table.source)
    vals, _ = _values(test_table)
    names = [s for s in test_table.samples if s not in training] if samples is None else list(samples)
    if not names:
        raise AppearError("no test samples (all samples are training samples)", where=test_table.source)
    white = test_table.white
    Wm = None if model.channels == "xyz" else colorimetry.weighting_matrix(
        test_table.grid, test_table.illuminant, test_table.observer)
    keys = [(round(g[0], 6), round(g[1], 6)) for g in model.geometries]
    is_base = np.array([k in model.base_keys for k in keys])
    report_samples, preds = {}, {}
    all_n, all_de, all_reg = [], [], []
    for s in names:
        bv, idx = _base_values(test_table, vals, s, model.bases)
        est = predict(model, bv)
        meas = np.full_like(est, np.nan)
        have = np.array([k in idx for k in keys])
        for k, key in enumerate(keys):
            if have[k]:
                meas[k] = vals[idx[key]]
                if is_base[k]:
                    est[k] = meas[k]
        preds[s] = (model.geometries, est, meas)
        use = have & ~is_base
        if not use.any():
            continue
        e_xyz = est[use] @ Wm if Wm is not None else est[use] * 100.0
        m_xyz = meas[use] @ Wm if Wm is not None else meas[use] * 100.0
        de = colorimetry.delta_e_xyz(np.maximum(e_xyz, 0.0), m_xyz, white, "de00")
        nr = nrmsd(meas[use], est[use])
        reg = model.regions[use]
        report_samples[s] = {"nrmsd": region_stats(nr, reg), "de00": region_stats(de, reg),
                             "n_geometries": int(use.sum())}
        all_n.append(nr)
        all_de.append(de)
        all_reg.append(reg)
    summary = {}
    if all_n:
        reg = np.concatenate(all_reg)
        summary = {"nrmsd": region_stats(np.concatenate(all_n), reg),
                   "de00": region_stats(np.concatenate(all_de), reg)}
    report = {"format": "appear-brdf-estimate", "version": 1, "method": "Article IV poly3, two bases",
              "convention": "guide", "channels": model.channels, "training": list(training),
              "illuminant": test_table.illuminant, "observer": test_table.observer,
              "bases": {"diffuse": [list(b) for b in model.bases[0]],
                        "specular": [list(b) for b in model.bases[1]]},
              "n_target_geometries": int(len(model.geometries) - is_base.sum()),
              "summary": summary, "samples": report_samples, "model": model.to_dict()}
    return report, preds
