"""Article II protocol: folds, schema, and the seed's finding on the shared print data."""

from __future__ import annotations

import numpy as np
import pytest

from appear_cli.colorimetry import Grid
from appear_cli.io.spectra import SpectralSet
from appear_cli.spectral import read_spectra
from appear_cli.spectral.evaluation import evaluate, format_table, kfold_indices, parse_methods
from appear_cli.spectral.plots import write_plots
from tests.conftest import shared_path

GRID = Grid(380, 730, 10)
NON_SOURCE = ("D65", "A", "F11", "LED-V1")


def _synthetic(n=60, seed=3, name="synthetic"):
    rng = np.random.default_rng(seed)
    wl = GRID.wavelengths
    R = np.clip(0.45 + sum(rng.normal(0, 0.12, (n, 1)) * np.cos(k * np.pi * (wl - 380) / 350) for k in range(5)),
                0.02, 0.95)
    return SpectralSet(names=[str(i) for i in range(n)], reflectance=R, grid=GRID, source=name)


def test_kfold_partition_is_deterministic():
    folds = kfold_indices(23, 5, seed=11)
    allidx = np.sort(np.concatenate(folds))
    assert np.array_equal(allidx, np.arange(23))
    assert [len(f) for f in folds] == [5, 5, 5, 4, 4]
    assert all(np.array_equal(a, b) for a, b in zip(folds, kfold_indices(23, 5, seed=11)))
    assert not all(np.array_equal(a, b) for a, b in zip(folds, kfold_indices(23, 5, seed=12)))


def test_schema_and_exactness_on_synthetic_data():
    ev = evaluate(_synthetic(), None, kfold=5, methods=parse_methods("all"), seed=4, timing=False)
    s = ev.summary
    assert s["protocol"] == "kfold" and s["seed"] == 4 and s["illuminants"] == ["D50", "D65", "A", "F11", "LED-V1"]
    for name, e in s["methods"].items():
        assert set(e["rmse"]) == {"mean", "max"}
        for key in ("de00", "deab"):
            assert set(e[key]) == set(s["illuminants"])
            assert all(set(v) == {"mean", "p95", "max"} for v in e[key].values())
        for key in ("gfc", "sci", "ci"):
            assert "mean" in e[key]
        assert e["fit_seconds"] == 0.0 and e["predict_seconds"] == 0.0
        assert e["source_de00_max"] < 1e-6, name
    assert "pi" in format_table(s) and format_table(s, markdown=True).startswith("| method")


def test_kfold_estimates_each_sample_out_of_fold():
    """A sample that is its own training data would be reproduced exactly by poly3 on 20 terms
    with few samples; k-fold must not see it, so errors are non-zero for every sample."""
    ev = evaluate(_synthetic(40), None, kfold=4, methods=["poly3"], seed=0)
    assert (ev.per_sample["poly3"]["rmse"] > 0).all()


def test_cross_protocol_and_plots(tmp_path):
    ev = evaluate(_synthetic(50, 1, "A"), _synthetic(30, 2, "B"), methods=["pi", "poly2"])
    assert ev.summary["protocol"] == "cross" and ev.summary["train"] == "A" and ev.summary["test"] == "B"
    names = write_plots(ev, tmp_path / "plots")
    assert sorted(names) == ["de00_boxplots.png", "rmse_boxplot.png", "spectral_error.png"]
    for n in names:
        assert (tmp_path / "plots" / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _aptec(name):
    return read_spectra(shared_path("data", "spectra", "aptec_pc10_pc11", name), GRID)


@pytest.fixture(scope="module")
def pc10():
    return _aptec("APTEC_PC10_CardBoard_2023_v1_Spectral.txt")


@pytest.fixture(scope="module")
def pc11():
    return _aptec("APTEC_PC11_CCNB_2023_v1_Spectral.txt")


METHODS = ["pi", "pca", "wpi", "poly3"]


def _mean(e, ill):
    return e["de00"][ill]["mean"]


@pytest.mark.parametrize("protocol", ["test1-pc11", "test2-pc10-pc11"])
def test_seed_finding_polynomial_and_weighted_beat_pi_and_pca(pc10, pc11, protocol):
    ev = evaluate(pc11, None, 5, METHODS, seed=0) if protocol == "test1-pc11" else evaluate(pc10, pc11, methods=METHODS)
    m = ev.summary["methods"]
    for good in ("wpi", "poly3"):
        for plain in ("pi", "pca"):
            assert m[good]["rmse"]["mean"] < m[plain]["rmse"]["mean"]
            for ill in NON_SOURCE:
                assert _mean(m[good], ill) < _mean(m[plain], ill), (good, plain, ill)


def test_seed_finding_close_training_set_beats_distant(pc10, pc11):
    munsell = read_spectra(shared_path("data", "spectra", "munsell_uef_matt", "munsell_uef_matt_1269_380-780_5nm.csv"),
                           GRID)
    close = evaluate(pc10, pc11, methods=["wpi", "poly3"]).summary["methods"]
    far = evaluate(munsell, pc11, methods=["wpi", "poly3"]).summary["methods"]
    for m in ("wpi", "poly3"):
        assert close[m]["rmse"]["mean"] < far[m]["rmse"]["mean"]
        for ill in NON_SOURCE:
            assert _mean(close[m], ill) < _mean(far[m], ill), (m, ill)
