"""Rule files of every kind (fuzzy.operators.KINDS): a Sugeno YAML file loads to the system its
text says, and each misfit of a term, defuzzifier or operator to the kind gets one located
message that lists what is allowed."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy import pointwise as pw
from fuzzycloth.fuzzy.rulefile import load_rules

ROOT = Path(__file__).resolve().parents[2]
SUGENO = ROOT / "rules" / "paper_sugeno.yaml"
CENTRES = [-0.009, -0.005999, -0.003001, 0.0, 0.003001, 0.005999, 0.009]


def test_paper_sugeno_is_the_weighted_average_of_the_table4_centres():
    spec = load_rules(SUGENO)
    assert (spec.kind, spec.aggregation, spec.outputs[0].defuzzify) == ("sugeno", "sum", "wtaver")
    x = np.linspace(-35.9, 35.9, 301)
    feet = np.arange(-27, 28, 9)
    w = np.clip(1 - np.abs(x[:, None] - feet[None, :]) / 9.0, 0, 1)     # the seven triangles, by hand
    want = (w * np.array(CENTRES)).sum(axis=1) / w.sum(axis=1)
    got = pw.evaluate(spec, {"effective_force": x})["displacement"]
    assert np.allclose(got, want, rtol=0, atol=1e-15)
    assert pw.evaluate(spec, {"effective_force": np.array([36.0])})["displacement"][0] == 0.0   # no_fire


def _mutant(tmp_path, old, new):
    text = SUGENO.read_text()
    assert old in text
    p = tmp_path / "m.yaml"
    p.write_text(text.replace(old, new, 1))
    return p


def _message(path):
    with pytest.raises(InputError) as e:
        load_rules(path)
    return [str(p) for p in e.value.problems]


@pytest.mark.parametrize("old,new,line,words", [
    ("params: [-0.009]", "params: [1, -0.009, 3]", 29, ["constant takes 1 parameter [c], got 3"]),
    ("defuzzify: wtaver", "defuzzify: centroid", 26, ["a sugeno output cannot be defuzzified by 'centroid'",
                                                      "'wtaver', 'wtsum'"]),
    ("kind: sugeno", "kind: sugeno\noperators: {aggregation: maxx}", 8, ["'maxx' is not allowed", "'normalized_sum'"]),
    ("kind: sugeno", "kind: sugen", 7, ["'sugen' is not allowed", "'tsukamoto'"]),
])
def test_a_misfit_is_located_and_lists_what_is_allowed(tmp_path, old, new, line, words):
    msgs = _message(_mutant(tmp_path, old, new))
    assert len(msgs) == 1, msgs
    assert f"m.yaml:{line}:" in msgs[0], msgs
    for w in words:
        assert w in msgs[0], msgs


def test_constant_terms_in_a_mamdani_file_name_the_kind(tmp_path):
    msgs = _message(_mutant(tmp_path, "kind: sugeno\n", ""))
    assert any("m.yaml:28:" in m and "declare 'kind: sugeno'" in m for m in msgs), msgs


def test_linear_takes_one_coefficient_per_input_and_a_constant(tmp_path):
    msgs = _message(_mutant(tmp_path, "shape: constant, params: [0]}", "shape: linear, params: [0]}"))
    assert len(msgs) == 1 and "linear takes 2 parameters [c1, c0]" in msgs[0], msgs
    spec = load_rules(_mutant(tmp_path, "shape: constant, params: [0]}", "shape: linear, params: [0.0001, 0.0]}"))
    assert pw.evaluate(spec, {"effective_force": np.array([0.0, 4.5])})["displacement"][1] == pytest.approx(
        0.5 * 0.00045 + 0.5 * 0.003001, abs=1e-15)


def test_no_fire_nan_gives_nan_where_no_rule_fires(tmp_path):
    spec = load_rules(_mutant(tmp_path, "no_fire: 0.0 ", "no_fire: nan "))
    assert math.isnan(spec.outputs[0].no_fire)
    y = pw.evaluate(spec, {"effective_force": np.array([-36.0, 0.0])})["displacement"]
    assert math.isnan(y[0]) and y[1] == 0.0
