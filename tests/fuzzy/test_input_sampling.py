"""What sampling the input terms on the universe costs against their exact semantics
(probes.input_sampling), stated beside the evaluator's bound."""
import numpy as np

from fuzzycloth.fuzzy.probes import ExactInputs, input_sampling, probe_points
from fuzzycloth.fuzzy.rulefile import load_rules

SYSTEM = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 1]
    points: 11
    terms:
      lo: {shape: trimf, params: [0, 0, 0.5]}
      b: {shape: SHAPE, params: PARAMS}
outputs:
  z:
    universe: [0, 1]
    no_fire: 0
    terms:
      hi: {shape: trimf, params: [0, 1, 1]}
      low: {shape: trimf, params: [0, 0, 1]}
rules:
  - if x is b then z is hi
  - if x is lo then z is low
"""


def spec_of(tmp_path, shape, params):
    p = tmp_path / "s.yaml"
    p.write_text(SYSTEM.replace("SHAPE", shape).replace("PARAMS", params))
    return load_rules(p)


def test_terms_with_breakpoints_on_the_grid_cost_nothing(tmp_path):
    spec = spec_of(tmp_path, "trimf", "[0.5, 1, 1]")
    assert input_sampling(spec, probe_points(spec, 200))["z"] < 1e-12


def test_a_step_between_grid_points_costs_what_a_plain_evaluation_says(tmp_path):
    spec = spec_of(tmp_path, "binary", "[0.55, 1]")
    miss = input_sampling(spec, probe_points(spec, 200))["z"]
    # plainly: at x = 0.52 the exact binary is 0 and lo is 0 (no rule fires: no_fire 0); sampled,
    # b is interpolated between 0 (at 0.5) and 1 (at 0.6): 0.2, and z is the centroid of hi cut at 0.2
    x = {"x": np.array([0.52])}
    exact = ExactInputs(spec)
    assert exact.fuzzify("x", x["x"], "b")[0] == 0.0
    import skfuzzy as fuzz
    g = spec.variable("z").grid
    cut = np.minimum(0.2, fuzz.trimf(g, [0, 1, 1]))
    plain = fuzz.defuzz(g, cut, "centroid")
    assert miss >= plain - 1e-9 and plain > 0.5


def test_the_evaluator_states_it(tmp_path, monkeypatch):
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path / "cache"))
    from fuzzycloth.fuzzy.evaluator import Evaluator
    e = Evaluator(spec_of(tmp_path, "rectangle", "[0.55, 0.95]"), held_out=200)
    assert e.deviation.sampling_rel["z"] > 0.5
    assert "sampled on their universe's points" in e.deviation.describe()
    again = Evaluator(spec_of(tmp_path, "rectangle", "[0.55, 0.95]"), held_out=200)      # from the cache
    assert again.deviation.sampling_rel == e.deviation.sampling_rel
