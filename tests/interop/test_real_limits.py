"""Limits that fit real systems: a 6-input, 200-rule file imports and evaluates (and agrees with the
plain evaluator); skfuzzy's ControlSystem is composed once, giving the graph rule-by-rule
addition gives; the rule limit still bounds the build."""
import itertools
import random

import numpy as np
import pytest
from skfuzzy import control as ctrl

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.rulefile import check_foreign

from .reference_fis import read_fis


def six_input_fis(n_rules: int, seed: int = 3) -> str:
    rng = random.Random(seed)
    out = ["[System]", "Name='six'", "Type='mamdani'", "NumInputs=6", "NumOutputs=1", f"NumRules={n_rules}",
           "AndMethod='min'", "OrMethod='max'", "ImpMethod='min'", "AggMethod='max'", "DefuzzMethod='centroid'"]
    for k in range(1, 7):
        out += [f"[Input{k}]", f"Name='in {k}'", "Range=[0 10]", "NumMFs=3", "MF1='lo':'trimf',[-5 0 5]",
                "MF2='mid':'trimf',[0 5 10]", "MF3='hi':'trimf',[5 10 15]"]
    out += ["[Output1]", "Name='out'", "Range=[0 1]", "NumMFs=5"]
    out += [f"MF{j + 1}='o{j}':'trimf',[{j / 4 - 0.25:g} {j / 4:g} {j / 4 + 0.25:g}]" for j in range(5)]
    out.append("[Rules]")
    combos = list(itertools.product(range(1, 4), repeat=6))
    rng.shuffle(combos)
    for combo in combos[:n_rules]:
        out.append(" ".join(map(str, combo)) + f", {1 + (sum(combo) - 6) * 4 // 12} (1) : 1")
    return "\n".join(out) + "\n"


def test_a_six_input_200_rule_system_imports_evaluates_and_matches_the_plain_evaluator():
    from fuzzycloth.fuzzy.evaluator import Evaluator
    text = six_input_fis(200)
    spec = check_foreign("six.fis", text).spec
    assert len(spec.inputs) == 6 and len(spec.rules) == 200
    x = np.random.default_rng(1).uniform(0, 10, (300, 6))
    ours = Evaluator(spec).evaluate({v.name: x[:, k] for k, v in enumerate(spec.inputs)})["out"]
    ref = read_fis(text).evaluate(x, [spec.outputs[0].points])[:, 0]
    assert np.max(np.abs(ours - ref)) <= 1e-3


def test_the_rule_limit_still_bounds_the_build(monkeypatch):
    monkeypatch.setenv("FUZZYCLOTH_LIMIT_SKFUZZY_RULES", "150")
    text = six_input_fis(200)
    with pytest.raises(InputError) as e:
        check_foreign("six.fis", text)
    p = e.value.problems[0]
    rules_at = text.split("\n").index("[Rules]") + 1
    assert "more than the limit skfuzzy_rules = 150" in p.message and p.location.line == rules_at + 151


def test_the_composed_control_system_is_the_one_rule_by_rule_addition_builds():
    from fuzzycloth.fuzzy.compile import compile_spec
    spec = check_foreign("six.fis", six_input_fis(40)).spec
    fast = compile_spec(spec)
    plain = ctrl.ControlSystem(list(fast.rules))        # skfuzzy's own addrule, one by one
    assert set(fast.control_system.graph.nodes) == set(plain.graph.nodes)
    assert set(fast.control_system.graph.edges) == set(plain.graph.edges)
    x = {v.name: np.random.default_rng(2).uniform(0, 10, 50) for v in spec.inputs}
    a = ctrl.ControlSystemSimulation(fast.control_system, cache=False)
    b = ctrl.ControlSystemSimulation(plain, cache=False)
    for sim in (a, b):
        for n, v in x.items():
            sim.input[n] = v
        sim.compute()
    assert np.array_equal(np.asarray(a.output["out"]), np.asarray(b.output["out"]))
