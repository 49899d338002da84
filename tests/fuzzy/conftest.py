"""Shared fixtures for the fuzzy tests.

The reference systems here are written with plain scikit-fuzzy (Antecedent, Consequent,
skfuzzy.membership functions, Rule), straight from the paper's Tables 3-4 / Fig. 6 and from
tests/fuzzy/good_rules/two_inputs.yaml, never through fuzzycloth code, so that comparing them
with what fuzzycloth compiles tests the compiler.

Evaluators are built once per session (their tables and measured deviations are cached on
disk, by default in ~/.cache/fuzzycloth, after the first build).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

ROOT = Path(__file__).resolve().parents[2]
RULES_DIR = ROOT / "rules"
FUZZY_TESTS = Path(__file__).resolve().parent
BAD_DIR = FUZZY_TESTS / "bad_rules"
GOOD_DIR = FUZZY_TESTS / "good_rules"
PAPER = RULES_DIR / "paper.yaml"
TWO_INPUTS = GOOD_DIR / "two_inputs.yaml"

# The paper, Table 3 (input terms), Table 4 (output terms), Fig. 6 (rule k: term k -> term k).
LABELS = ["NB", "NM", "NS", "ZE", "PS", "PM", "PB"]
TABLE3 = {
    "NB": [-36, -27, -18], "NM": [-27, -18, -9], "NS": [-18, -9, 0], "ZE": [-9, 0, 9],
    "PS": [0, 9, 18], "PM": [9, 18, 27], "PB": [18, 27, 36],
}
TABLE4 = {
    "NB": [-0.012, -0.009, -0.005999], "NM": [-0.009, -0.005999, -0.003001],
    "NS": [-0.005999, -0.003001, 0], "ZE": [-0.003001, 0, 0.003001],
    "PS": [0, 0.003001, 0.005999], "PM": [0.003001, 0.005999, 0.009],
    "PB": [0.005999, 0.009, 0.01201],
}
PAPER_OUTPUT_RANGE = 0.024


def build_paper_skfuzzy(defuzzify: str = "centroid") -> ctrl.ControlSystem:
    """The paper's system by hand, in plain skfuzzy."""
    force = ctrl.Antecedent(np.linspace(-36, 36, 7201), "effective_force")
    disp = ctrl.Consequent(np.linspace(-0.012, 0.012, 2401), "displacement", defuzzify_method=defuzzify)
    for label in LABELS:
        force[label] = fuzz.trimf(force.universe, TABLE3[label])
        disp[label] = fuzz.trimf(disp.universe, TABLE4[label])
    return ctrl.ControlSystem([ctrl.Rule(force[label], disp[label]) for label in LABELS])


def _probsum(a, b):
    return a + b - a * b


def build_two_inputs_skfuzzy() -> ctrl.ControlSystem:
    """tests/fuzzy/good_rules/two_inputs.yaml, written by hand in plain skfuzzy."""
    error = ctrl.Antecedent(np.linspace(-1, 1, 201), "error")          # resolution 0.01
    error["neg"] = fuzz.trimf(error.universe, [-2, -1, 0])
    error["zero"] = fuzz.gaussmf(error.universe, 0, 0.3)
    error["pos"] = fuzz.trapmf(error.universe, [0, 0.5, 1, 2])
    rate = ctrl.Antecedent(np.linspace(-2, 2, 201), "rate")            # points 201
    rate["down"] = fuzz.trimf(rate.universe, [-4, -2, 0])              # family: spacing 2
    rate["steady"] = fuzz.trimf(rate.universe, [-2, 0, 2])
    rate["up"] = fuzz.trimf(rate.universe, [0, 2, 4])
    action = ctrl.Consequent(np.linspace(-10, 10, 401), "action", defuzzify_method="centroid")
    action["low"] = fuzz.trimf(action.universe, [-10, -10, 0])
    action["mid"] = fuzz.gbellmf(action.universe, 3, 2, 0)
    action["high"] = fuzz.trimf(action.universe, [0, 10, 10])
    gain = ctrl.Consequent(np.linspace(0, 1, 101), "gain")
    gain["small"] = fuzz.zmf(gain.universe, 0.1, 0.6)
    gain["large"] = fuzz.smf(gain.universe, 0.4, 0.9)
    ops = dict(and_func=np.multiply, or_func=_probsum)
    rules = [
        ctrl.Rule(error["neg"] & (rate["down"] | ~rate["up"]), action["low"], **ops),
        ctrl.Rule((error["zero"] | rate["steady"]) & ~error["pos"], action["mid"], **ops),
        ctrl.Rule(error["pos"] | (rate["up"] & ~error["neg"]), action["high"] % 0.6, **ops),
        ctrl.Rule(error["zero"], [action["mid"], gain["small"]], **ops),
        ctrl.Rule(error["neg"] | error["pos"], gain["large"] % 0.8, **ops),
    ]
    return ctrl.ControlSystem(rules)


def sk_compute(system: ctrl.ControlSystem, inputs: dict) -> dict:
    """skfuzzy's own array compute() on a fresh simulation."""
    sim = ctrl.ControlSystemSimulation(system, cache=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, value in inputs.items():
            sim.input[name] = value
        sim.compute()
    return {name: np.asarray(value, dtype=float) for name, value in sim.output.items()}


# --- fixtures ---------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def paper_spec():
    from fuzzycloth.fuzzy.rulefile import load_rules
    return load_rules(PAPER)


@pytest.fixture(scope="session")
def two_spec():
    from fuzzycloth.fuzzy.rulefile import load_rules
    return load_rules(TWO_INPUTS)


@pytest.fixture(scope="session")
def paper_evaluator(paper_spec):
    from fuzzycloth.fuzzy.evaluator import Evaluator
    return Evaluator(paper_spec)


@pytest.fixture(scope="session")
def two_evaluator(two_spec):
    from fuzzycloth.fuzzy.evaluator import Evaluator
    return Evaluator(two_spec, path="exact")


@pytest.fixture(scope="session")
def paper_skfuzzy():
    return build_paper_skfuzzy()


@pytest.fixture(scope="session")
def two_skfuzzy():
    return build_two_inputs_skfuzzy()


@pytest.fixture(scope="session")
def sk():
    """skfuzzy's own array compute: sk(control_system, {input: array}) -> {output: array}."""
    return sk_compute


@pytest.fixture(scope="session")
def paper_skfuzzy_with():
    """A factory: the hand-built paper system with a given defuzzifier."""
    return build_paper_skfuzzy


@pytest.fixture(scope="session")
def paper_tables():
    return {"labels": LABELS, "table3": TABLE3, "table4": TABLE4, "range": PAPER_OUTPUT_RANGE}
