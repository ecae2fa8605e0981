"""Data generated from known parameters for the SAT tests (helpers only; no tests here)."""

from __future__ import annotations

import numpy as np

from appear_cli.colorimetry import DEFAULT_GRID


def linear_model_set(n: int = 60, seed: int = 3, grid=DEFAULT_GRID) -> np.ndarray:
    """Smooth reflectances in a 3-dimensional linear model: ``R = c0 + c1 b1 + c2 b2`` in (0.03, 0.95).

    Any linear least-squares estimator trained on such a set recovers every member exactly
    from its XYZ (the model has 3 degrees of freedom and XYZ determine them).
    """
    wl = grid.wavelengths
    x = (wl - wl.min()) / (wl.max() - wl.min())
    basis = np.stack([np.ones_like(x), np.cos(np.pi * x), np.sin(np.pi * x) - 2 / np.pi])
    rng = np.random.default_rng(seed)
    coef = np.column_stack([rng.uniform(0.35, 0.55, n), rng.uniform(-0.15, 0.15, n), rng.uniform(-0.2, 0.2, n)])
    R = coef @ basis
    assert R.min() > 0.0 and R.max() < 1.0
    return R


def write_csv(path, R, grid=DEFAULT_GRID, names=None) -> None:
    """One row per sample, wavelengths as column headers (the Munsell CSV layout)."""
    names = names or [f"s{i}" for i in range(len(R))]
    lines = ["name," + ",".join(str(int(w)) for w in grid.wavelengths)]
    lines += [f"{nm}," + ",".join(f"{v:.6f}" for v in row) for nm, row in zip(names, R)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
