"""What fuzzycloth compiles is the system the paper (or the rule file) describes.

The references are hand-built skfuzzy systems (conftest.py), written from the paper's Tables
3-4 / Fig. 6 and from good_rules/two_inputs.yaml without any fuzzycloth code.
"""
from __future__ import annotations

import numpy as np
import pytest
from skfuzzy import control as ctrl

from fuzzycloth.fuzzy.compile import compile_spec

N = 1000


@pytest.fixture(scope="module")
def paper_inputs():
    x = np.random.default_rng(7).uniform(-36, 36, N)
    assert np.all((x > -36) & (x < 36))   # the open interval: some rule fires everywhere there
    return x


@pytest.fixture(scope="module")
def paper_reference(paper_inputs, paper_skfuzzy, sk):
    """The hand-built paper system's outputs at the module's 1000 inputs."""
    return sk(paper_skfuzzy, {"effective_force": paper_inputs})["displacement"]


@pytest.fixture(scope="module")
def two_inputs():
    rng = np.random.default_rng(11)
    return {"error": rng.uniform(-1, 1, N), "rate": rng.uniform(-2, 2, N)}


@pytest.fixture(scope="module")
def two_reference(two_inputs, two_skfuzzy, sk):
    return sk(two_skfuzzy, two_inputs)


# --- compiled == hand-built ---------------------------------------------------------------
def test_compiled_paper_is_a_plain_skfuzzy_system(paper_spec):
    system = compile_spec(paper_spec)
    assert isinstance(system.control_system, ctrl.ControlSystem)
    (ante,) = list(system.control_system.antecedents)
    (cons,) = list(system.control_system.consequents)
    assert np.array_equal(ante.universe, np.linspace(-36, 36, 7201))
    assert np.array_equal(cons.universe, np.linspace(-0.012, 0.012, 2401))
    assert cons.defuzzify_method == "centroid"
    assert len(list(system.control_system.rules)) == 7


def test_compiled_paper_equals_hand_built_skfuzzy(paper_spec, paper_inputs, paper_reference, sk):
    compiled = compile_spec(paper_spec)
    got = sk(compiled.control_system, {"effective_force": paper_inputs})["displacement"]
    assert got.shape == (N,)
    assert np.all(np.isfinite(paper_reference))
    # the outputs span the operating range (so the comparison is not over a flat region)
    assert paper_reference.min() < -0.0085 and paper_reference.max() > 0.0085
    assert np.max(np.abs(got - paper_reference)) <= 1e-12


def test_compiled_paper_compute_helper_equals_hand_built(paper_spec, paper_inputs, paper_reference):
    """SkfuzzySystem.compute (what the evaluator samples) is skfuzzy's compute too."""
    got = compile_spec(paper_spec).compute({"effective_force": paper_inputs})["displacement"]
    assert np.max(np.abs(got - paper_reference)) <= 1e-12


def test_compiled_two_inputs_equals_hand_built_skfuzzy(two_spec, two_inputs, two_reference, sk):
    assert two_spec.and_op == "product" and two_spec.or_op == "probsum"
    assert [r.weight for r in two_spec.rules] == [1.0, 1.0, 0.6, 1.0, 0.8]
    compiled = compile_spec(two_spec)
    got = sk(compiled.control_system, two_inputs)
    assert set(got) == set(two_reference) == {"action", "gain"}
    for name in ("action", "gain"):
        assert np.all(np.isfinite(two_reference[name]))
        assert np.max(np.abs(got[name] - two_reference[name])) <= 1e-12, name


def test_two_inputs_operators_matter(two_spec, two_inputs, two_reference, sk):
    """The comparison above would catch a compiler that ignored product/probsum or weights:
    the same rules with min/max (or without the weights) give clearly different outputs."""
    from dataclasses import replace
    minmax = compile_spec(replace(two_spec, and_op="min", or_op="max"))
    got = sk(minmax.control_system, two_inputs)
    assert np.max(np.abs(got["action"] - two_reference["action"])) > 1e-3
    unweighted = compile_spec(replace(two_spec, rules=tuple(replace(r, weight=1.0) for r in two_spec.rules)))
    got = sk(unweighted.control_system, two_inputs)
    assert np.max(np.abs(got["action"] - two_reference["action"])) > 1e-3
    assert np.max(np.abs(got["gain"] - two_reference["gain"])) > 1e-3


# --- evaluator == skfuzzy -----------------------------------------------------------------
def test_evaluator_matches_skfuzzy_on_fresh_inputs(paper_evaluator, paper_inputs, paper_reference, paper_tables):
    ev = paper_evaluator
    assert ev.path == "table"
    got = ev(paper_inputs)
    measured = np.max(np.abs(got - paper_reference)) / paper_tables["range"]
    reported = ev.deviation.max_rel["displacement"]
    assert measured <= 1e-6
    assert reported <= 1e-6
    assert ev.deviation.points >= 1000
    # the figure the evaluator reports is what one measures on other inputs: same order of magnitude
    assert reported / 10 <= measured <= reported * 10, (measured, reported)


def test_mamdani_path_matches_skfuzzy_within_its_reported_deviation(two_evaluator, two_inputs, two_reference):
    ev = two_evaluator
    assert ev.path == "exact"
    got = ev(**two_inputs)
    for name in ("action", "gain"):
        reported = ev.deviation.max_abs[name]
        measured = np.max(np.abs(got[name] - two_reference[name]))
        assert np.isfinite(reported)
        assert measured <= 2 * reported, (name, measured, reported)
