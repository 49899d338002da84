"""The pointwise evaluator (fuzzy.pointwise): the fast version against the plain one on every
shipped design and on random systems of every kind and operator; the Mamdani min/max case
against skfuzzy's own ControlSystemSimulation at inputs on the universe grid (where skfuzzy's
interpolated memberships are exact); the operators against pyfuzzylite's (test-time only);
memberships exact at the input and no area floor."""
from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzycloth.fuzzy import pointwise as pw
from fuzzycloth.fuzzy.operators import S_NORMS, T_NORMS, TSUKAMOTO_INVERSES
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.fuzzy.spec import And, FuzzySystemSpec, Is, Not, Or, Rule, Term, Variable

ROOT = Path(__file__).resolve().parents[2]
DESIGNS = sorted((ROOT / "rules").glob("*.yaml"))


def _inputs(spec, n, seed, on_grid=False):
    rng = np.random.default_rng(seed)
    if on_grid:
        return {v.name: rng.choice(v.grid, n) for v in spec.inputs}
    return {v.name: rng.uniform(*v.universe, n) for v in spec.inputs}


def _close(a, b, spec, tol=1e-9):
    for o in spec.outputs:
        r = o.universe[1] - o.universe[0]
        x, y = np.asarray(a[o.name]), np.asarray(b[o.name])
        assert np.array_equal(np.isnan(x), np.isnan(y)), o.name
        assert np.array_equal(np.isinf(x), np.isinf(y)) and np.array_equal(x[np.isinf(x)], y[np.isinf(y)]), o.name
        ok = np.isfinite(x)      # a Tsukamoto sigmoid at activation 1 lies at infinity (as in fuzzylite)
        assert np.all(np.abs(x[ok] - y[ok]) <= tol * r), (o.name, np.max(np.abs(x[ok] - y[ok])) / r)


@pytest.mark.parametrize("path", DESIGNS, ids=lambda p: p.stem)
def test_fast_equals_plain_on_every_shipped_design(path):
    spec = load_rules(path)
    x = _inputs(spec, 15, 1)
    _close(pw.evaluate(spec, x), pw.evaluate_plain(spec, x), spec)


@pytest.mark.parametrize("path", DESIGNS, ids=lambda p: p.stem)
def test_mamdani_equals_skfuzzy_on_grid_inputs(path):
    from fuzzycloth.fuzzy.compile import compile_spec
    spec = load_rules(path)
    if spec.kind != "mamdani":
        pytest.skip("skfuzzy holds Mamdani systems only")
    x = _inputs(spec, 80, 2, on_grid=True)
    prep_fired = pw.activations(spec, x)
    every = np.all([np.any([a > 0 for a, r in zip(prep_fired, spec.rules)
                            if any(c.variable == o.name for c in r.consequents)], axis=0) for o in spec.outputs], axis=0)
    x = {k: v[every] for k, v in x.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = compile_spec(spec).compute(x)
    # skfuzzy's bisector leaves a skipped (zero) segment's running area at 0, so it can pick a
    # later segment: there it is held to one output grid step, the others to rounding
    step = max(1.0 / (o.points - 1) for o in spec.outputs)      # of the range
    bisector = any(o.defuzzify == "bisector" for o in spec.outputs)
    _close(pw.evaluate(spec, x), ref, spec, tol=step if bisector else 1e-12)


def _tri(label, a, b, c):
    return Term(label, "trimf", (a, b, c))


def test_membership_is_exact_at_the_input_not_interpolated():
    # trimf [43 65 90] at 42.986767 is 0 in MATLAB's semantics: the only other rule decides
    inp = Variable("h", "input", (0.0, 100.0), 101, (_tri("low", -50, 0, 43.0), _tri("mid", 43.0, 65, 90)))
    out = Variable("y", "output", (0.0, 1000.0), 1001, (_tri("a", 0, 100, 200), _tri("b", 400, 545.5, 691)))
    rules = (Rule(Is("h", "low"), (Is("y", "a"),)), Rule(Is("h", "mid"), (Is("y", "b"),)))
    spec = FuzzySystemSpec("t", (inp,), (out,), rules)
    y = pw.evaluate(spec, {"h": np.array([42.986767, 43.0 + 1e-9])})["y"]
    assert y[0] == pytest.approx(100.0, abs=1e-9)        # only 'low' fires (weakly)
    assert y[1] == pytest.approx(545.5, abs=1e-6)        # only 'mid' fires


def test_no_area_floor_for_a_tiny_firing():
    inp = Variable("x", "input", (0.0, 1.0), 11, (Term("g", "gaussmf", (0.0, 0.01)),))
    out = Variable("y", "output", (0.0, 1.0), 101, (_tri("t", 0.75, 0.875, 1.0),))
    spec = FuzzySystemSpec("t", (inp,), (out,), (Rule(Is("x", "g"), (Is("y", "t"),)),))
    x = {"x": np.array([0.19])}                        # exp(-180.5): about 4e-79
    assert pw.activations(spec, x)[0][0] < 1e-70
    assert pw.evaluate(spec, x)["y"][0] == pytest.approx(0.875, abs=1e-12)
    assert pw.evaluate_plain(spec, x)["y"][0] == pytest.approx(0.875, abs=1e-12)


def test_sugeno_weighted_average_and_sum_by_hand():
    inp = Variable("x", "input", (0.0, 10.0), 11, (_tri("lo", -10, 0, 10), _tri("hi", 0, 10, 20)))
    out = Variable("y", "output", (-100.0, 100.0), 2,
                   (Term("c", "constant", (3.0,)), Term("l", "linear", (2.0, 1.0))), defuzzify="wtaver")
    rules = (Rule(Is("x", "lo"), (Is("y", "c"),)), Rule(Is("x", "hi"), (Is("y", "l"),), weight=0.5))
    spec = FuzzySystemSpec("s", (inp,), (out,), rules, kind="sugeno", aggregation="sum")
    x = np.array([0.0, 2.5, 10.0])
    w1, w2 = 1 - x / 10, 0.5 * x / 10
    want = (w1 * 3.0 + w2 * (2 * x + 1)) / (w1 + w2)
    assert np.allclose(pw.evaluate(spec, {"x": x})["y"], want, rtol=0, atol=1e-12)
    wsum = replace(spec, outputs=(replace(out, defuzzify="wtsum"),))
    assert np.allclose(pw.evaluate(wsum, {"x": x})["y"], w1 * 3.0 + w2 * (2 * x + 1), rtol=0, atol=1e-12)


def test_no_fire_nan_and_value():
    inp = Variable("x", "input", (0.0, 10.0), 11, (_tri("lo", 0, 0, 5),))
    out = Variable("y", "output", (0.0, 1.0), 11, (Term("c", "constant", (0.5,)),), defuzzify="wtaver")
    spec = FuzzySystemSpec("s", (inp,), (out,), (Rule(Is("x", "lo"), (Is("y", "c"),)),), kind="sugeno")
    assert np.isnan(pw.evaluate(spec, {"x": np.array([7.0])})["y"][0])
    given_value = replace(spec, outputs=(replace(out, no_fire=0.25),))
    assert pw.evaluate(given_value, {"x": np.array([7.0])})["y"][0] == 0.25
    assert pw.evaluate_plain(given_value, {"x": np.array([7.0])})["y"][0] == 0.25


@pytest.mark.parametrize("shape,params", [("sigmf", (0.4, 12.0)), ("sigmf", (0.6, -8.0)),
                                          ("smf", (0.2, 0.9)), ("zmf", (0.1, 0.7))])
def test_tsukamoto_inverse_is_the_membership_inverse(shape, params):
    t = Term("t", shape, params)
    y = np.linspace(0.02, 0.98, 49)
    x = TSUKAMOTO_INVERSES[shape](y, params)
    assert np.allclose(t.membership(x), y, atol=1e-12)


def test_operators_are_fuzzylites():
    norm = pytest.importorskip("fuzzylite.norm")
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0, 1, 500), rng.uniform(0, 1, 500)
    a[:50], b[50:100] = 0.0, 1.0
    for op in list(T_NORMS.values()) + list(S_NORMS.values()):
        ref = getattr(norm, op.fll)().compute(a, b)
        assert np.allclose(op.compute(a, b), ref, rtol=0, atol=1e-15), op.name


# --- random systems ----------------------------------------------------------------------
@st.composite
def systems(draw):
    kind = draw(st.sampled_from(["mamdani", "sugeno", "tsukamoto"]))
    n_in = draw(st.integers(1, 2))
    inputs = []
    for i in range(n_in):
        lo = draw(st.sampled_from([-3.0, 0.0, 1.0]))
        w = draw(st.sampled_from([1.0, 4.0]))
        terms = []
        for k in range(draw(st.integers(1, 3))):
            c = draw(st.floats(lo, lo + w))
            h = draw(st.floats(0.05 * w, w))
            shape = draw(st.sampled_from(["trimf", "gaussmf"]))
            terms.append(_tri(f"t{k}", c - h, c, c + h) if shape == "trimf" else Term(f"t{k}", "gaussmf", (c, h / 2)))
        inputs.append(Variable(f"x{i}", "input", (lo, lo + w), 21, tuple(terms)))
    if kind == "mamdani":
        oterms = []
        for k in range(draw(st.integers(1, 3))):
            c = draw(st.floats(0.0, 1.0))
            h = draw(st.floats(0.05, 0.6))
            oterms.append(_tri(f"o{k}", c - h, c, c + h))
        defuzz = draw(st.sampled_from(["centroid", "bisector", "mom", "som", "lom"]))
        points = draw(st.sampled_from([11, 101]))
    elif kind == "sugeno":
        oterms = [Term(f"o{k}", "constant", (draw(st.floats(-1, 1)),)) if draw(st.booleans()) else
                  Term(f"o{k}", "linear", tuple(draw(st.floats(-2, 2)) for _ in range(n_in + 1)))
                  for k in range(draw(st.integers(1, 3)))]
        defuzz, points = draw(st.sampled_from(["wtaver", "wtsum"])), 2
    else:
        oterms = [Term(f"o{k}", "sigmf", (draw(st.floats(0.2, 0.8)), draw(st.sampled_from([-10.0, 6.0]))))
                  if draw(st.booleans()) else Term(f"o{k}", draw(st.sampled_from(["smf", "zmf"])), (0.1, 0.9))
                  for k in range(draw(st.integers(1, 3)))]
        defuzz, points = draw(st.sampled_from(["wtaver", "wtsum"])), 2
    out = Variable("y", "output", (-1.0, 2.0) if kind == "mamdani" else (-10.0, 10.0), points, tuple(oterms),
                   defuzzify=defuzz, no_fire=draw(st.sampled_from([None, 0.5])))
    rules = []
    for _ in range(draw(st.integers(1, 5))):
        atoms = [Is(v.name, draw(st.sampled_from(v.labels)), draw(st.booleans())) for v in inputs]
        e = atoms[0]
        for a in atoms[1:]:
            e = draw(st.sampled_from([And, Or]))(e, a)
        if draw(st.integers(0, 4)) == 0:
            e = Not(e)
        rules.append(Rule(e, (Is("y", draw(st.sampled_from(out.labels))),),
                          weight=draw(st.sampled_from([1.0, 0.5, 0.01]))))
    return FuzzySystemSpec("r", tuple(inputs), (out,), tuple(rules), kind=kind,
                           and_op=draw(st.sampled_from(list(T_NORMS))),
                           or_op=draw(st.sampled_from(list(S_NORMS))),
                           implication=draw(st.sampled_from(list(T_NORMS))),
                           aggregation=draw(st.sampled_from(list(S_NORMS))))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(systems(), st.integers(0, 2 ** 31))
def test_fast_equals_plain_on_random_systems(spec, seed):
    x = _inputs(spec, 12, seed)
    with np.errstate(all="ignore"):
        _close(pw.evaluate(spec, x), pw.evaluate_plain(spec, x), spec, tol=1e-9)


def test_a_negative_degree_fires_nothing_in_either_evaluator():
    """A negated unbounded sum gives a rule a negative degree (1 - (a + b) with a + b > 1): that
    conclusion adds nothing, in `evaluate` and in its plain twin alike, so the system answers as it
    does without that rule there. (The case hypothesis found: the plain twin aggregated the
    negative degree and gave -6.07 and no_fire where `evaluate` gave the other rule's centroid.)"""
    tri = lambda label, a, b, c: Term(label, "trimf", (a, b, c))     # noqa: E731
    x0 = Variable("x0", "input", (-3.0, -2.0), 21, (tri("t0", -3, -2, -1), tri("t1", -3, -2, -1)))
    x1 = Variable("x1", "input", (-3.0, -2.0), 21, (tri("t0", -3, -2, -1),))
    y = Variable("y", "output", (-1.0, 2.0), 11, (tri("o0", -0.5, 0.0, 0.5),), defuzzify="centroid", no_fire=0.5)
    negated_sum = Rule(Not(Or(Is("x0", "t0"), Is("x1", "t0"))), (Is("y", "o0"),))
    other = Rule(Not(And(Is("x0", "t0"), Is("x1", "t0"))), (Is("y", "o0"),))
    spec = FuzzySystemSpec("r", (x0, x1), (y,), (negated_sum, other), kind="mamdani", and_op="min", or_op="sum",
                           implication="min", aggregation="probsum")
    alone = replace(spec, rules=(other,))
    x = _inputs(spec, 12, 0)
    negative = (x["x0"] + 3.0) + (x["x1"] + 3.0) > 1.0       # the t0 memberships sum past 1
    assert negative.any() and not negative.all()
    with np.errstate(all="ignore"):
        fast, plain = pw.evaluate(spec, x)["y"], pw.evaluate_plain(spec, x)["y"]
        without = pw.evaluate_plain(alone, x)["y"]
    _close({"y": fast}, {"y": plain}, spec, tol=1e-9)
    np.testing.assert_allclose(plain[negative], without[negative], rtol=0, atol=1e-12)
