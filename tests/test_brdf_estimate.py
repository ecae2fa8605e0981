"""Article IV measurement estimation on synthetic data and on an exact cubic relation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from appear_cli.brdf import synthetic
from appear_cli.brdf.estimate import TERMS, estimate_table, nrmsd, poly3_terms, predict, train
from appear_cli.cli import main
from appear_cli.errors import AppearError
from appear_cli.io.gonio import read_gonio


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    ss = synthetic.generate("ct5", synthetic.TEST_MIXTURES)
    p = tmp_path_factory.mktemp("est") / "syn.csv"
    p.write_text(synthetic.to_csv(ss))
    return read_gonio(p)


def test_terms_order():
    t = poly3_terms(2.0, 3.0)
    assert list(TERMS) == ["1", "x1", "x2", "x1^2", "x1*x2", "x2^2", "x1^3", "x1^2*x2", "x1*x2^2", "x2^3"]
    np.testing.assert_array_equal(t, [1, 2, 3, 4, 6, 9, 8, 12, 18, 27])


def test_exact_cubic_relation_is_recovered(table):
    """Targets built as a known cubic of the two bases are predicted exactly."""
    t = table.subset(np.arange(table.n))
    rng = np.random.default_rng(0)
    vals = t.spectra.copy()
    a_true = rng.normal(0, 0.3, 10)
    for s in t.samples:
        rows = t.rows_of(s)
        key = {(round(a, 6), round(b, 6)): r for r, a, b in zip(rows, t.theta_i[rows], t.theta_r[rows])}
        x1, x2 = vals[key[(45.0, 0.0)]], vals[key[(60.0, 65.0)]]
        vals[key[(30.0, -10.0)]] = poly3_terms(x1, x2) @ a_true
    t.spectra = vals
    m = train(t, ("W", "C", "M", "Y"))
    k = [i for i, g in enumerate(m.geometries) if tuple(g) == (30.0, -10.0)][0]
    np.testing.assert_allclose(m.coefficients[k], a_true, atol=1e-8)
    # and a test sample's value at that geometry follows
    rows = t.rows_of("T7")
    key = {(round(a, 6), round(b, 6)): r for r, a, b in zip(rows, t.theta_i[rows], t.theta_r[rows])}
    bv = ((vals[key[(45.0, 0.0)]], vals[key[(60.0, 65.0)]]), (vals[key[(45.0, 45.0)]], vals[key[(60.0, 60.0)]]))
    np.testing.assert_allclose(predict(m, bv)[k], vals[key[(30.0, -10.0)]], atol=1e-8)


def test_synthetic_estimation_accuracy(table):
    mixtures = list(synthetic.TEST_MIXTURES)
    rep, preds = estimate_table(table, samples=mixtures)
    assert set(rep["samples"]) == set(mixtures)
    assert rep["n_target_geometries"] == 92 - 4
    s = rep["summary"]
    # the seed's finding on synthetic data: diffuse well estimated, specular nearly exact here
    # (the flat specular spectrum is linear in the bases), near-specular worst
    assert s["de00"]["diffuse"]["median"] < 1.0
    assert s["de00"]["specular"]["max"] < 0.01
    assert s["nrmsd"]["diffuse"]["median"] < 0.05
    geo, est, meas = preds["T1"]
    assert est.shape == meas.shape == (92, table.grid.n)


def test_training_samples_are_fitted_well(table):
    rep, _ = estimate_table(table, samples=["C"])
    assert rep["samples"]["C"]["de00"]["all"]["mean"] < 1.0


def test_nrmsd():
    ref = np.array([0.0, 1.0, 2.0, 3.0])
    assert nrmsd(ref, ref + 0.3) == pytest.approx(0.1)


def test_missing_base_geometry(table):
    rows = np.flatnonzero(~((table.sample_index == table.samples.index("T2"))
                            & (table.theta_i == 60) & (table.theta_r == 65)))
    t = table.subset(rows)
    with pytest.raises(AppearError, match="'T2' lacks the base geometry theta_i 60, theta_r 65"):
        estimate_table(t, samples=["T2"])
    with pytest.raises(AppearError, match="not in the table"):
        estimate_table(table, training=("W", "C", "M", "X"))


def test_cli_estimate(tmp_path, table):
    out = tmp_path / "est.json"
    pred = tmp_path / "pred.csv"
    r = CliRunner().invoke(main, ["estimate-brdf", table.source, "--sample", "T4", "--predictions", str(pred),
                                  "-o", str(out)])
    assert r.exit_code == 0, r.output
    rep = json.loads(out.read_text())
    assert list(rep["samples"]) == ["T4"]
    back = read_gonio(pred)
    assert back.samples == ["T4"] and back.n == 92


def test_cli_bases_option(tmp_path, table):
    out = tmp_path / "est.json"
    r = CliRunner().invoke(main, ["estimate-brdf", table.source, "--sample", "T4", "--bases-diffuse", "45:0,60:60",
                                  "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert json.loads(out.read_text())["bases"]["diffuse"] == [[45.0, 0.0], [60.0, 60.0]]
    r = CliRunner().invoke(main, ["estimate-brdf", table.source, "--bases-diffuse", "45:0", "-o", str(out)])
    assert r.exit_code == 2 and "expected two geometries" in r.output
    r = CliRunner().invoke(main, ["estimate-brdf", table.source, "--bases-diffuse", "45:1,60:60", "-o", str(tmp_path / "x.json")])
    assert r.exit_code == 2 and "lacks the base geometry theta_i 45, theta_r 1" in r.output
    assert not (tmp_path / "x.json").exists()
