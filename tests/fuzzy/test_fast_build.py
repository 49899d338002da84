"""Tables and grids are built from the compiled exact path, checked against skfuzzy.

The references: skfuzzy's own functions (`consequent_values_plain`), a skfuzzy ControlSystem
written here from a rule file's numbers with skfuzzy's membership functions (never through
fuzzycloth's compiler), and the plain per-node build (`build_with="skfuzzy"`: one
ControlSystemSimulation evaluation per table node and probe).
"""
from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from fuzzycloth.fuzzy import compile as C
from fuzzycloth.fuzzy import defuzz_numba
from fuzzycloth.fuzzy import deviation as D
from fuzzycloth.fuzzy import evaluator as E
from fuzzycloth.fuzzy import probes as P
from fuzzycloth.fuzzy import tables as T
from fuzzycloth.fuzzy.operators import skfuzzy_can_hold
from fuzzycloth.fuzzy.inference import consequent_values, consequent_values_numpy, consequent_values_plain
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.fuzzy.spec import And, Is, Not, Or

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
#: the shipped designs skfuzzy can hold (the rest, Sugeno ones, have the pointwise path as their
#: reference: tests/fuzzy/test_pointwise_evaluator.py)
SHIPPED = [p for p in sorted((ROOT / "rules").glob("*.yaml")) if skfuzzy_can_hold(load_rules(p))]
SMALL = HERE / "table_rules" / "flat_cut_at_a_level.yaml"
GRID = HERE / "grid_rules" / "tipper_small.yaml"
DEFUZZIFIER_NAMES = ["centroid", "bisector", "mom", "som", "lom"]


def with_defuzzifier(spec, defuzzify):
    return dataclasses.replace(spec, outputs=tuple(dataclasses.replace(o, defuzzify=defuzzify) for o in spec.outputs))


def hand_built(spec) -> ctrl.ControlSystem:
    """The spec's numbers as a plain skfuzzy system: skfuzzy's membership functions by name."""
    def mf(x, t):
        p = list(t.params)
        return getattr(fuzz, t.shape)(x, p) if t.shape in ("trimf", "trapmf", "piecemf") else \
            getattr(fuzz, t.shape)(x, *p)
    ants = {}
    for v in spec.inputs:
        a = ctrl.Antecedent(np.linspace(*v.universe, v.points), v.name)
        for t in v.terms:
            a[t.label] = mf(a.universe, t)
        ants[v.name] = a
    named = {(c.variable, c.term) for r in spec.rules for c in r.consequents}
    cons = {}
    for v in spec.outputs:
        c = ctrl.Consequent(np.linspace(*v.universe, v.points), v.name, defuzzify_method=v.defuzzify)
        for t in v.terms:
            if (v.name, t.label) in named:
                c[t.label] = mf(c.universe, t)
        cons[v.name] = c
    and_f = {"min": np.fmin, "product": np.multiply}[spec.and_op]
    or_f = {"max": np.fmax, "probsum": lambda a, b: a + b - a * b}[spec.or_op]

    def expr(e):
        if isinstance(e, Is):
            return ~ants[e.variable][e.term] if e.negated else ants[e.variable][e.term]
        if isinstance(e, Not):
            return ~expr(e.operand)
        if isinstance(e, And):
            return expr(e.left) & expr(e.right)
        assert isinstance(e, Or)
        return expr(e.left) | expr(e.right)
    rules = []
    for r in spec.rules:
        then = [cons[c.variable][c.term] % r.weight if r.weight != 1.0 else cons[c.variable][c.term]
                for c in r.consequents]
        rules.append(ctrl.Rule(expr(r.antecedent), then, and_func=and_f, or_func=or_f))
    return ctrl.ControlSystem(rules)


def sample_points(ev, n_random=24, seed=5) -> dict:
    """Random points and critical ones (bounds, breakpoints, crossings, the floats beside
    them), where a rule of every output fires."""
    rng = np.random.default_rng(seed)
    x = {v.name: np.r_[rng.uniform(*v.universe, n_random), rng.choice(P.critical_points(v), 16)]
         for v in ev.spec.inputs}
    fired = ev.exact.fired(x)
    ok = np.all([fired[o] for o in ev.spec.output_names], axis=0)
    return {k: v[ok] for k, v in x.items()}


def check_against_hand_built(ev, sk):
    x = sample_points(ev)
    assert len(next(iter(x.values()))) >= 20
    ref = sk(hand_built(ev.spec), x)
    mine, exact = ev.evaluate(x), ev.exact.values(x)
    for o in ev.spec.outputs:
        span = o.universe[1] - o.universe[0]
        assert np.max(np.abs(exact[o.name] - ref[o.name])) <= D.EXACT_TOLERANCE * span, o.name
        assert np.max(np.abs(mine[o.name] - ref[o.name])) <= ev.deviation.bound[o.name], (o.name, ev.deviation)
        assert ev.build_info["exact_vs_skfuzzy"][o.name] <= D.EXACT_TOLERANCE


# --- the compiled exact path is skfuzzy's arithmetic ---------------------------------------
@pytest.mark.parametrize("path", SHIPPED + [GRID, HERE / "good_rules" / "two_inputs.yaml", SMALL],
                         ids=lambda p: p.name)
def test_compiled_consequent_equals_skfuzzy_functions_for_every_defuzzifier(path):
    """Bit for bit, at random and critical points, including where several terms fire."""
    spec = load_rules(path)
    ev = E.Evaluator(spec, path="exact", use_cache=False, held_out=1)
    x = sample_points(ev, n_random=30)
    cuts, _ = ev.exact.cuts({k: np.asarray(v) for k, v in x.items()})
    for o in spec.outputs:
        grid, mfs, _ = ev.exact.sets[o.name]
        c = cuts[o.name][:12]
        assert (np.count_nonzero(c > 0, axis=1) >= 2).any()      # some points fire two terms
        for defuzzify in DEFUZZIFIER_NAMES:
            plain = consequent_values_plain(grid, mfs, c, defuzzify)
            np.testing.assert_array_equal(consequent_values(grid, mfs, c, defuzzify), plain, err_msg=defuzzify)
            np.testing.assert_allclose(consequent_values_numpy(grid, mfs, c, defuzzify), plain, rtol=0,
                                       atol=1e-15 * (o.universe[1] - o.universe[0]), err_msg=defuzzify)


def test_pairwise_sum_is_numpys():
    """mom is np.mean: numpy's pairwise summation in buffers of 8192, not a plain loop."""
    rng = np.random.default_rng(2)
    for n in (1, 7, 8, 9, 127, 128, 129, 300, 1000, 8192, 9000, 20001):
        a = rng.uniform(-1, 1, n) * 10.0 ** rng.integers(-4, 4, n)
        assert defuzz_numba._pairwise_sum(a, n) == np.add.reduce(a), n
    a = rng.uniform(0, 1, 9000)
    assert sum(a.tolist()) != np.add.reduce(a)          # the order matters at this size


# --- the fast build against hand-built skfuzzy ----------------------------------------------
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_design_is_built_fast_and_within_its_bound(path, sk):
    check_against_hand_built(E.Evaluator(load_rules(path)), sk)


@pytest.mark.parametrize("defuzzify", DEFUZZIFIER_NAMES)
def test_every_defuzzifier_is_built_fast_and_within_its_bound(defuzzify, sk):
    ev = E.Evaluator(with_defuzzifier(load_rules(ROOT / "rules" / "paper.yaml"), defuzzify))
    assert ev.path == "table"
    check_against_hand_built(ev, sk)


def test_a_two_input_grid_is_built_fast_and_within_its_bound(sk):
    ev = E.Evaluator(load_rules(GRID), path="grid")
    assert ev.path == "grid"
    check_against_hand_built(ev, sk)


# --- the same tables as the plain per-node build -------------------------------------------
@pytest.mark.parametrize("defuzzify", DEFUZZIFIER_NAMES)
def test_tables_are_those_of_the_per_node_skfuzzy_build(defuzzify, monkeypatch):
    monkeypatch.setattr(T, "MAX_EVALUATIONS", 2000)    # the staircases' bisection, cut short alike in both
    spec = with_defuzzifier(load_rules(SMALL), defuzzify)
    fast = E.Evaluator(spec, path="table", use_cache=False, held_out=200)
    plain = E.Evaluator(spec, path="table", use_cache=False, held_out=200, build_with="skfuzzy")
    assert fast.build_info["build_with"] == "exact" and plain.build_info["build_with"] == "skfuzzy"
    for o in spec.output_names:
        (n1, v1, d1), (n2, v2, d2) = fast.curve(o)[:3], plain.curve(o)[:3]
        np.testing.assert_array_equal(n1, n2)
        np.testing.assert_array_equal(v1, v2)
        assert d1 == d2
        assert fast.deviation.max_abs[o] == plain.deviation.max_abs[o]
        assert fast.deviation.bound[o] == plain.deviation.bound[o]
    assert fast.build_info["exact_evaluations"] == plain.build_info["skfuzzy_evaluations"]


# --- skfuzzy is asked for a sample only, and refuses a disagreeing exact path --------------
@pytest.fixture
def counted(monkeypatch):
    """How many points skfuzzy's own ControlSystemSimulation computes."""
    seen = []
    original = C.SkfuzzySystem.compute

    def compute(self, inputs, outputs=None):
        seen.append(int(np.size(next(iter(inputs.values())))))
        return original(self, inputs, outputs)
    monkeypatch.setattr(C.SkfuzzySystem, "compute", compute)
    return seen


@pytest.mark.parametrize("path", [SMALL, ROOT / "rules" / "paper.yaml"], ids=lambda p: p.name)
def test_a_table_build_asks_skfuzzy_for_a_sample_only(counted, path):
    spec = load_rules(path)
    counted.clear()                                      # the rule file's own check evaluates a few points
    ev = E.Evaluator(spec, use_cache=False)
    assert ev.path == "table" and ev.build_info["exact_evaluations"] > 1000
    assert 0 < sum(counted) <= P.SKFUZZY_SAMPLE
    assert ev.deviation.probes[P.SAMPLE_KIND] == sum(counted)


def test_a_grid_build_asks_skfuzzy_for_a_sample_only(counted):
    spec = load_rules(GRID)
    counted.clear()
    ev = E.Evaluator(spec, path="grid", use_cache=False)
    assert ev.path == "grid"
    assert 0 < sum(counted) <= 2 * P.SKFUZZY_SAMPLE      # the exact path's measurement, then the grid's


def test_an_exact_path_that_misses_skfuzzy_is_refused_for_the_per_node_build(monkeypatch, capsys):
    spec = load_rules(SMALL)
    good = E.Evaluator(spec, use_cache=False, held_out=200, build_with="skfuzzy")
    compiled = defuzz_numba.consequent_values
    monkeypatch.setattr(defuzz_numba, "consequent_values",
                        lambda grid, mfs, cuts, defuzzify: compiled(grid, mfs, cuts, defuzzify) + 1e-9)
    ev = E.Evaluator(spec, use_cache=False, held_out=200)
    assert ev.build_with == "skfuzzy" and ev.build_info["build_with"] == "skfuzzy"
    assert "the exact path gives y = " in ev.build_info["exact_path_refused"]
    assert "building the evaluator with skfuzzy at every node instead" in capsys.readouterr().err
    np.testing.assert_array_equal(ev.curve("y")[1], good.curve("y")[1])
    assert ev.deviation.bound == good.deviation.bound


# --- a warm read builds nothing -------------------------------------------------------------
def test_a_cached_table_is_read_without_skfuzzy_or_the_compiled_path(tmp_path, monkeypatch):
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))
    spec = load_rules(SMALL)
    built = E.Evaluator(spec)

    def refuse(*args, **kwargs):
        raise AssertionError("a cache read computed with skfuzzy or the compiled path")
    monkeypatch.setattr(C.SkfuzzySystem, "compute", refuse)
    monkeypatch.setattr(C, "compile_spec", refuse)
    monkeypatch.setattr(defuzz_numba, "consequent_values", refuse)
    loaded = E.Evaluator(spec)
    assert loaded.build_info["cached"] and "cache_rejected" not in loaded.build_info
    assert loaded.deviation == built.deviation
    code = ("import sys; from fuzzycloth.fuzzy.rulefile import load_rules; from fuzzycloth.fuzzy.evaluator "
            f"import Evaluator; ev = Evaluator(load_rules({str(SMALL)!r})); "
            "print(ev.build_info['cached'], 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.stdout.split() == ["True", "False"], out.stdout + out.stderr


def test_a_cached_grid_evaluator_is_read_without_skfuzzy(tmp_path, monkeypatch):
    """Both entries of a grid evaluator (the exact path's measurement, then the grid) are read,
    not rebuilt (the exact path's entry was refused as unreadable and measured again)."""
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))
    spec = load_rules(GRID)
    built = E.Evaluator(spec, path="grid", held_out=200)

    def refuse(*args, **kwargs):
        raise AssertionError("a cache read computed with skfuzzy")
    monkeypatch.setattr(C.SkfuzzySystem, "compute", refuse)
    loaded = E.Evaluator(spec, path="grid", held_out=200)
    assert loaded.path == "grid" and loaded.build_info["cached"] and loaded.build_info["grid"]["cached"]
    assert "cache_rejected" not in loaded.build_info and "grid_cache_rejected" not in loaded.build_info
    assert loaded.deviation == built.deviation and loaded.exact_deviation == built.exact_deviation


def test_rules_show_reports_the_same_bound_built_and_loaded(tmp_path):
    env = dict(os.environ, FUZZYCLOTH_CACHE=str(tmp_path), PYTHONPATH=str(ROOT))
    runs = [subprocess.run([sys.executable, "-m", "fuzzycloth", "rules", "show", str(SMALL), "--quiet"],
                           capture_output=True, text=True, env=env) for _ in range(2)]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr + runs[1].stderr
    cold, warm = (r.stdout.split("\nevaluator: ")[1] for r in runs)
    assert "exact evaluations" in cold and "built now" in cold and "loaded from the cache" in warm
    assert f"{P.SAMPLE_KIND} inputs" in cold and "skfuzzy's own values at the sample" in cold
    assert cold.splitlines()[1:] == warm.splitlines()[1:]          # the same measured deviation and bound
