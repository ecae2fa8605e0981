"""The seed's Table 5.1 protocol on Munsell (5-fold): A -> D65 and F11 -> D65, mean and p95 Delta E00.

Published values (seed, Table 5.1, Article III): weighted pseudo-inverse 0.74 / 0.95 (mean),
1.90 / 2.68 (p95); third-order polynomial 0.79 / 1.05 (mean), 2.39 / 2.75 (p95). Our folds,
grid (380-730 nm, 10 nm) and data (UEF matt Munsell, 1269 chips) differ in detail from the
article's, so the check allows for that; the ranking claims of Article III are checked too.
"""

import pytest

from appear_cli.io.spectra import read_spectra
from appear_cli.sat import compare_sat
from tests.conftest import shared_path

SEED = {  # method -> pair -> (mean, p95)
    "se-wpi": {"A:D65": (0.74, 1.90), "F11:D65": (0.95, 2.68)},
    "se-poly3": {"A:D65": (0.79, 2.39), "F11:D65": (1.05, 2.75)},
}


@pytest.fixture(scope="module")
def result():
    munsell = read_spectra(shared_path("data", "spectra", "munsell_uef_matt", "munsell_uef_matt_1269_380-780_5nm.csv"))
    return compare_sat(munsell, pairs="A:D65,F11:D65",
                       methods="bradford,cat02,cat16,waypoint,burns,burns-cat,se-wpi,se-poly3")


@pytest.mark.parametrize("method", sorted(SEED))
@pytest.mark.parametrize("pair", ["A:D65", "F11:D65"])
def test_spectral_estimation_matches_the_seed_table_5_1(result, method, pair):
    mean, p95 = SEED[method][pair]
    got = result["pairs"][pair][method]
    assert got["mean"] == pytest.approx(mean, abs=0.12)
    assert got["p95"] == pytest.approx(p95, abs=0.35)


def test_article_iii_ranking_on_munsell(result):
    for pair, methods in result["pairs"].items():
        se = max(methods["se-wpi"]["mean"], methods["se-poly3"]["mean"])
        material = min(methods["waypoint"]["mean"], methods["burns"]["mean"])
        cats = min(methods[m]["mean"] for m in ("bradford", "cat02", "cat16", "burns-cat"))
        # spectral estimation best; Waypoint MAT and Burns' estimate next; the CATs last
        assert se < material < cats, pair
