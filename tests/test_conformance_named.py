"""The kit's Named cases: rebuilding the inputs the case files do not record.

The Named case files give 25 / 15 rows of tint 1.0 and no colour names. The runner rebuilds
them as each colour of the profile in XML order x tints 0, .25, .5, .75, 1; the recorded
reference outputs (not our own) decide whether that is right, and a case file that does
record names is run on its names.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from appear_cli.errors import AppearError
from tools import conformance
from tests.conftest import SHARED

KIT = SHARED / "iccmax-conformance"
NAMED = KIT / "cases" / "Named"


def _need_kit():
    if not NAMED.is_dir():
        pytest.skip(f"{NAMED} is absent")


def test_rebuilt_inputs_follow_colours_then_tints():
    case = {"inputs": [[1.0]] * 10}
    names, tints, note = conformance.named_inputs(case, ["Blue", "Red"])
    assert names == ["Blue"] * 5 + ["Red"] * 5
    assert tints.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0] * 2
    assert "rebuilt" in note and "2 colours" in note


@pytest.mark.parametrize("inputs, why", [
    ([[1.0]] * 9, "9 inputs"),                     # not 5 per colour
    ([[1.0]] * 9 + [[0.5]], "10 inputs"),          # not the kit's all-1.0 placeholder
])
def test_reconstruction_refused_when_the_case_does_not_fit(inputs, why):
    with pytest.raises(AppearError, match=why):
        conformance.named_inputs({"inputs": inputs}, ["Blue", "Red"])


def test_recorded_names_are_used_as_given():
    case = {"inputs": [[0.3], [1.0]], "names": ["Red", "Blue"]}
    names, tints, note = conformance.named_inputs(case, ["Blue", "Red"])
    assert names == ["Red", "Blue"] and tints.tolist() == [0.3, 1.0] and note is None
    with pytest.raises(AppearError, match="1 names for 2 input rows"):
        conformance.named_inputs({"inputs": [[0.3], [1.0]], "names": ["Red"]}, ["Red"])


@pytest.mark.parametrize("profile, n_colours", [("NamedColor", 5), ("FluorescentNamedColor", 3)])
def test_kit_cases_match_on_rebuilt_inputs(profile, n_colours):
    _need_kit()
    for path in sorted((NAMED / profile).glob("*.json")):
        r = conformance.run_case(path, KIT)
        assert r.error is None, r.error
        assert r.matched == r.total == 5 * n_colours, (r.matched, r.total, r.max_error)
        assert r.max_error <= conformance.TOLERANCE
        assert f"{n_colours} colours" in r.note


def test_a_case_with_names_runs_them(tmp_path):
    """The reference's rows of NamedColor/named_i3, shuffled, with the names and tints
    written into the case file: the runner must use them (no reconstruction)."""
    _need_kit()
    case = json.loads((NAMED / "NamedColor" / "named_i3.json").read_text())
    colours = ["Gray", "Black", "Blue", "Red", "Green"]       # NamedColor.xml's order
    names = [c for c in colours for _ in range(5)]
    tints = [t for _ in colours for t in (0.0, 0.25, 0.5, 0.75, 1.0)]
    order = np.random.default_rng(5).permutation(len(names))
    case["names"] = [names[i] for i in order]
    case["inputs"] = [[tints[i]] for i in order]
    case["outputs"] = [case["outputs"][i] for i in order]
    folder = tmp_path / "cases" / "Named"
    folder.mkdir(parents=True)
    (tmp_path / "profiles").symlink_to(KIT / "profiles")
    path = folder / "shuffled.json"
    path.write_text(json.dumps(case))
    r = conformance.run_case(path, tmp_path)
    assert r.error is None and r.note is None
    assert r.matched == r.total == 25
    # the same rows with two names swapped no longer match
    case["names"][0], case["names"][1] = case["names"][1], case["names"][0]
    path.write_text(json.dumps(case))
    r = conformance.run_case(path, tmp_path)
    assert r.matched < r.total


def test_report_says_which_inputs_were_rebuilt():
    _need_kit()
    results = [conformance.run_case(p, KIT) for p in sorted(NAMED.rglob("*.json"))]
    text = conformance.report(results)
    assert "Named         4 / 4        80 / 80" in text
    assert "reconstructed inputs" in text and text.count("inputs rebuilt") == 4


def test_named_input_space_without_a_named_profile_is_reported(tmp_path):
    """'nmcl' data through a profile without an ncl2 array: the case is not run, with a
    reason, rather than crashing the runner."""
    _need_kit()
    case = json.loads((NAMED / "NamedColor" / "named_i3.json").read_text())
    case["chain"] = [{"profile": "Calc/argbCalc.xml", "intent": 1, "env": {}}]
    folder = tmp_path / "cases" / "Named"
    folder.mkdir(parents=True)
    (tmp_path / "profiles").symlink_to(KIT / "profiles")
    path = folder / "not_named.json"
    path.write_text(json.dumps(case))
    r = conformance.run_case(path, tmp_path)
    assert r.error and r.matched == 0 and not r.ok
