"""The evaluator's contract (threads, processes, input policies, shapes, read-only state),
coverage reports, the family shorthand, every shape and defuzzifier, and `explain`."""
from __future__ import annotations

import multiprocessing
import os
import pickle
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.explain import explain
from fuzzycloth.fuzzy.membership import SHAPES, family_terms
from fuzzycloth.fuzzy.rulefile import check_rules, load_rules
from fuzzycloth.schema import load_schema

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "rules" / "paper.yaml"
THREADS, CALLS = 8, 200


def _random_batches(seed: int, n_batches: int, draw):
    rng = np.random.default_rng(seed)
    return [draw(rng) for _ in range(n_batches)]


def _paper_batch(rng):
    return rng.uniform(-40, 40, int(rng.integers(1, 300)))   # some beyond the universe: clipped


def _two_batch(rng):
    n = int(rng.integers(1, 40))
    return {"error": rng.uniform(-1.2, 1.2, n), "rate": rng.uniform(-2, 2, n)}


def _call(ev, batch):
    return ev(**batch) if isinstance(batch, dict) else ev(batch)


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    return np.array_equal(a, b)


# --- threads and processes ----------------------------------------------------------------
@pytest.mark.parametrize("which", ["paper", "two"])
def test_one_evaluator_serves_many_threads(which, paper_evaluator, two_evaluator):
    ev, draw = (paper_evaluator, _paper_batch) if which == "paper" else (two_evaluator, _two_batch)
    batches = [_random_batches(1000 + t, CALLS, draw) for t in range(THREADS)]
    sequential = [[_call(ev, b) for b in thread] for thread in batches]
    start = threading.Barrier(THREADS)

    def work(thread):
        start.wait()
        return [_call(ev, b) for b in thread]

    with ThreadPoolExecutor(THREADS) as pool:
        threaded = list(pool.map(work, batches))
    for t in range(THREADS):
        for i in range(CALLS):
            assert _same(threaded[t][i], sequential[t][i]), (t, i)
    # the batches really differ, so a result served to the wrong caller would be caught
    assert not _same(sequential[0][0], sequential[1][0])


def test_evaluator_pickles_and_stays_read_only(paper_evaluator, two_evaluator):
    for ev, batch in ((paper_evaluator, np.linspace(-40, 40, 999)),
                      (two_evaluator, {"error": np.linspace(-1, 1, 50), "rate": np.linspace(2, -2, 50)})):
        copy = pickle.loads(pickle.dumps(ev))
        assert _same(_call(copy, batch), _call(ev, batch))
        assert copy.deviation == ev.deviation
        arrays = _arrays(copy)
        assert arrays and not any(a.flags.writeable for a in arrays)


_WORKER_EV = None


def _init_worker(payload):
    global _WORKER_EV
    _WORKER_EV = pickle.loads(payload)


def _in_worker(batch):
    return _call(_WORKER_EV, batch), all(not a.flags.writeable for a in _arrays(_WORKER_EV))


@pytest.mark.parametrize("which", ["paper", "two"])
def test_evaluator_in_worker_processes_equals_sequential(which, paper_evaluator, two_evaluator):
    ev, draw = (paper_evaluator, _paper_batch) if which == "paper" else (two_evaluator, _two_batch)
    batches = _random_batches(77, 20, draw)
    sequential = [_call(ev, b) for b in batches]
    ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: nothing shared but the pickle
    with ProcessPoolExecutor(2, mp_context=ctx, initializer=_init_worker, initargs=(pickle.dumps(ev),)) as pool:
        results = list(pool.map(_in_worker, batches))
    for (got, read_only), want in zip(results, sequential):
        assert read_only
        assert _same(got, want)


# --- input policies ---------------------------------------------------------------------
def test_nan_input_raises_clear_error(paper_evaluator, two_evaluator, paper_spec):
    with pytest.raises(ValueError, match=r"input 'effective_force' contains NaN \(1 of 3 values\)"):
        paper_evaluator(np.array([1.0, np.nan, 2.0]))
    with pytest.raises(ValueError, match=r"input 'rate' contains NaN"):
        two_evaluator(error=np.zeros(4), rate=np.array([0.0, 0.1, np.nan, 0.2]))
    with pytest.raises(ValueError, match="NaN"):
        explain(compile_spec(paper_spec), {"effective_force": float("nan")})


def test_out_of_range_error_policy(paper_spec):
    ev = Evaluator(paper_spec, out_of_range="error")
    with pytest.raises(ValueError, match=r"'effective_force' = 40 is outside its universe \[-36, 36\]"):
        ev(np.array([0.0, 40.0]))
    with pytest.raises(ValueError, match="outside its universe"):
        ev(-36.5)
    assert float(ev(36.0)) == 0.0 and float(ev(-36.0)) == 0.0  # the universe's ends are inside it


def test_out_of_range_clip_policy_is_the_default(paper_evaluator, paper_spec, paper_skfuzzy, sk):
    ev = paper_evaluator
    assert paper_spec.inputs[0].out_of_range == "clip"
    assert float(ev(40.0)) == float(ev(36.0))
    assert float(ev(-1e9)) == float(ev(-36.0))
    x = np.array([-50.0, -36.0, -35.9, 35.9, 36.0, 50.0])
    y = ev(x)
    assert y[0] == y[1] and y[4] == y[5]
    # clipping is what skfuzzy does (clip_to_bounds) wherever a rule fires
    ref = sk(paper_skfuzzy, {"effective_force": np.array([-35.9, 35.9])})["displacement"]
    assert np.max(np.abs(y[2:4] - ref)) <= 1e-6 * 0.024


def test_out_of_range_policy_per_input_from_file(two_evaluator, two_spec, two_skfuzzy, sk):
    assert {v.name: v.out_of_range for v in two_spec.inputs} == {"error": "clip", "rate": "error"}
    with pytest.raises(ValueError, match="'rate' = 3 is outside"):
        two_evaluator(error=0.0, rate=3.0)
    a = two_evaluator(error=5.0, rate=0.3)
    b = two_evaluator(error=1.0, rate=0.3)
    assert _same(a, b)
    clip_all = Evaluator(two_spec, path="exact", out_of_range="clip")
    assert _same(clip_all(error=0.2, rate=3.0), clip_all(error=0.2, rate=2.0))
    ref = sk(two_skfuzzy, {"error": np.array([1.0]), "rate": np.array([0.3])})
    for name in ("action", "gain"):
        assert abs(float(b[name]) - ref[name][0]) <= 2 * two_evaluator.deviation.max_abs[name]


def test_no_rule_firing_gives_no_fire(paper_evaluator, paper_spec):
    no_fire = paper_spec.outputs[0].no_fire
    assert no_fire == 0.0
    y = paper_evaluator(np.array([-36.0, 36.0]))
    assert np.array_equal(y, [no_fire, no_fire])
    # only exactly there: just inside, the outer rules fire and the output is near the extremes
    inside = paper_evaluator(np.array([-35.99, 35.99]))
    assert inside[0] < -0.008 and inside[1] > 0.008


# --- shapes and read-only state -------------------------------------------------------------
@pytest.mark.parametrize("shape", [(), (0,), (1,), (7,), (3, 4), (2, 3, 4)])
def test_paper_output_keeps_input_shape(paper_evaluator, shape):
    x = np.random.default_rng(3).uniform(-36, 36, shape)
    kept = x.copy()
    y = paper_evaluator(x)
    assert np.shape(y) == shape
    assert np.array_equal(np.ravel(y), paper_evaluator(x.ravel()))
    assert np.array_equal(x, kept)   # the input is not touched


def test_scalar_and_list_inputs(paper_evaluator):
    assert np.shape(paper_evaluator(5.0)) == ()
    assert float(paper_evaluator(5.0)) == paper_evaluator(np.array([5.0]))[0]
    assert np.array_equal(paper_evaluator([1.0, 2.0]), paper_evaluator(np.array([1.0, 2.0])))


@pytest.mark.parametrize("shapes", [((), ()), ((0,), (0,)), ((5,), (5,)), ((2, 3, 4), (2, 3, 4)),
                                    ((3, 1), (1, 4)), ((6,), ())])
def test_two_inputs_output_shape_broadcasts(two_evaluator, shapes):
    rng = np.random.default_rng(5)
    e, r = rng.uniform(-1, 1, shapes[0]), rng.uniform(-2, 2, shapes[1])
    out = two_evaluator(error=e, rate=r)
    want = np.broadcast_shapes(*shapes)
    assert set(out) == {"action", "gain"}
    for name, y in out.items():
        assert y.shape == want
        eb, rb = np.broadcast_arrays(e, r)
        flat = two_evaluator(error=eb.ravel(), rate=rb.ravel())[name]
        assert np.array_equal(y.ravel(), flat)


def _arrays(obj, seen=None) -> list:
    """Every numpy array reachable from an evaluator's attributes."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return [obj]
    if isinstance(obj, dict):
        return [a for k, v in obj.items() for a in _arrays(k, seen) + _arrays(v, seen)]
    if isinstance(obj, (list, tuple)):
        return [a for v in obj for a in _arrays(v, seen)]
    if hasattr(obj, "__dict__") and not isinstance(obj, type) and type(obj).__module__.startswith("fuzzycloth"):
        return _arrays(vars(obj), seen)
    return []


@pytest.mark.parametrize("which", ["paper", "two"])
def test_evaluator_arrays_are_read_only(which, paper_evaluator, two_evaluator):
    ev = paper_evaluator if which == "paper" else two_evaluator
    arrays = _arrays(ev)
    assert len(arrays) >= 4
    for a in arrays:
        assert not a.flags.writeable
        with pytest.raises(ValueError):
            a.flat[0] = 1.0
    if which == "paper":
        nodes, values, _ = ev.curve("displacement")[:3]
        assert any(a is nodes for a in arrays) and any(a is values for a in arrays)
    # a caller may change what it got back without changing the evaluator
    x = np.linspace(-30, 30, 11)
    batch = x if which == "paper" else {"error": x / 30, "rate": x / 15}
    first = _call(ev, batch)
    for y in (first.values() if isinstance(first, dict) else [first]):
        y[...] = 99.0
    again = _call(ev, batch)
    for y in (again.values() if isinstance(again, dict) else [again]):
        assert not np.any(y == 99.0)


# --- coverage -------------------------------------------------------------------------------
def test_paper_gaps_are_exactly_the_universe_ends():
    gaps = check_rules(PAPER).gaps
    assert [(g.output, g.intervals, g.points) for g in gaps] == [
        ("displacement", {"effective_force": (-36.0, -36.0)}, 1),
        ("displacement", {"effective_force": (36.0, 36.0)}, 1),
    ]


HOLE = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-4, 0, 4]}
      hi: {shape: trimf, params: [6, 10, 14]}
outputs:
  y:
    universe: [0, 1]
    no_fire: 0.5
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
"""


def test_hole_between_triangles_is_reported_with_its_interval(sk):
    report = check_rules("hole.yaml", text=HOLE)
    assert [(g.output, g.intervals, g.points) for g in report.gaps] == [("y", {"x": (4.0, 6.0)}, 201)]
    assert report.gaps[0].describe() == "x in [4, 6]"
    # the table evaluator honours the gap: no_fire on [4, 6], skfuzzy's value outside it
    ev = Evaluator(report.spec)
    assert ev.path == "table"
    x = np.array([4.0, 4.5, 5.0, 6.0])
    assert np.array_equal(ev(x), np.full(4, 0.5))
    outside = np.array([0.0, 2.0, 3.99, 6.01, 8.0, 10.0])
    ref = sk(compile_spec(report.spec).control_system, {"x": outside})["y"]
    assert np.max(np.abs(ev(outside) - ref)) <= 1e-6
    assert ev.deviation.worst_rel <= 1e-6


TWO_GAP = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {shape: trimf, params: [-10, 0, 10]}
      hi: {shape: trimf, params: [0, 10, 20]}
  z:
    universe: [-1, 1]
    terms:
      up: {shape: trimf, params: [0, 1, 2]}
outputs:
  y:
    universe: [0, 1]
    no_fire: 0.25
    terms:
      lo: {shape: trimf, params: [-1, 0, 1]}
      hi: {shape: trimf, params: [0, 1, 2]}
rules:
  - if x is lo and z is up then y is lo
  - if x is hi and z is up then y is hi
"""


def test_two_input_gap_is_reported(sk):
    report = check_rules("gap2.yaml", text=TWO_GAP)
    assert len(report.gaps) == 1
    g = report.gaps[0]
    assert g.output == "y"
    assert g.intervals == {"x": (0.0, 10.0), "z": (-1.0, 0.0)}
    assert g.example["z"] <= 0.0
    ev = Evaluator(report.spec)
    assert ev.path == "exact"
    out = ev(x=np.array([1.0, 5.0, 9.0, 5.0]), z=np.array([-1.0, -0.5, 0.0, 0.5]))["y"]
    assert np.array_equal(out[:3], [0.25, 0.25, 0.25])
    ref = sk(compile_spec(report.spec).control_system, {"x": np.array([5.0]), "z": np.array([0.5])})["y"]
    assert abs(out[3] - ref[0]) <= 2 * ev.deviation.max_abs["y"] + 1e-12


def test_the_same_file_without_no_fire_is_rejected():
    from fuzzycloth.errors import InputError
    with pytest.raises(InputError, match=r"x in \[0, 10\] and z in \[-1, 0\]"):
        check_rules("gap2.yaml", text=TWO_GAP.replace("    no_fire: 0.25\n", ""))


# --- family shorthand ---------------------------------------------------------------------
def test_trimf_family_over_operating_span_is_the_papers_table_3(paper_spec, paper_tables):
    family = family_terms(paper_tables["labels"], "trimf", (-27, 27))
    assert family == [(label, [float(v) for v in paper_tables["table3"][label]]) for label in paper_tables["labels"]]
    text = PAPER.read_text()
    start, end = text.index("    terms:                      # Table 3"), text.index("outputs:")
    family_text = text[:start] + ("    family: {labels: [NB, NM, NS, ZE, PS, PM, PB], shape: trimf, span: [-27, 27]}\n"
                                  + text[end:])
    spec = load_rules("family.yaml", text=family_text)
    assert spec.inputs[0].terms == paper_spec.inputs[0].terms
    for a, b in zip(spec.inputs[0].terms, paper_spec.inputs[0].terms):
        assert np.array_equal(a.membership(spec.inputs[0].grid), b.membership(paper_spec.inputs[0].grid))


# --- every shape, every defuzzifier ----------------------------------------------------------
VALID = {   # valid parameters on the universe [0, 10], and skfuzzy's own function for the shape
    "trimf": ([2.0, 5.0, 8.0], lambda x: fuzz.trimf(x, [2.0, 5.0, 8.0])),
    "trapmf": ([1.0, 3.0, 6.0, 9.0], lambda x: fuzz.trapmf(x, [1.0, 3.0, 6.0, 9.0])),
    "gaussmf": ([5.0, 1.5], lambda x: fuzz.gaussmf(x, 5.0, 1.5)),
    "gauss2mf": ([3.0, 1.0, 6.0, 2.0], lambda x: fuzz.gauss2mf(x, 3.0, 1.0, 6.0, 2.0)),
    "gbellmf": ([2.0, 3.0, 5.0], lambda x: fuzz.gbellmf(x, 2.0, 3.0, 5.0)),
    "sigmf": ([5.0, 2.0], lambda x: fuzz.sigmf(x, 5.0, 2.0)),
    "dsigmf": ([3.0, 2.0, 7.0, 2.0], lambda x: fuzz.dsigmf(x, 3.0, 2.0, 7.0, 2.0)),
    "psigmf": ([3.0, 2.0, 7.0, -2.0], lambda x: fuzz.psigmf(x, 3.0, 2.0, 7.0, -2.0)),
    "pimf": ([1.0, 3.0, 6.0, 9.0], lambda x: fuzz.pimf(x, 1.0, 3.0, 6.0, 9.0)),
    "smf": ([2.0, 8.0], lambda x: fuzz.smf(x, 2.0, 8.0)),
    "zmf": ([2.0, 8.0], lambda x: fuzz.zmf(x, 2.0, 8.0)),
    "piecemf": ([1.0, 4.0, 8.0], lambda x: fuzz.piecemf(x, [1.0, 4.0, 8.0])),
}

ONE_TERM = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 10]
    terms:
      t: {{shape: {shape}, params: {params}}}
outputs:
  y:
    universe: [0, 1]
    no_fire: 0.5
    terms:
      a: {{shape: trimf, params: [0, 0.3, 0.6]}}
rules:
  - if x is t then y is a
"""


def test_every_shape_has_a_test_and_is_in_the_schema():
    """A shape skfuzzy has a function for is tested against it here; one it has none for (fuzzylite's
    term classes) against pyfuzzylite's own term, in tests/interop/test_terms.py."""
    import re
    from pathlib import Path
    cases = (Path(__file__).resolve().parents[1] / "interop" / "test_terms.py").read_text()
    tested_by_fuzzylite = set(re.findall(r'\("([A-Za-z]+)", \[', cases[cases.index("CASES = ["):]))
    for name, shape in SHAPES.items():
        assert name in VALID or (shape.fuzzylite and shape.fuzzylite[0] in tested_by_fuzzylite), name
    from fuzzycloth.fuzzy.operators import SUGENO_TERMS   # and the Sugeno output functions
    assert set(load_schema("rules-1")["$defs"]["term_map"]["additionalProperties"]["properties"]["shape"]["enum"]) \
        == set(SHAPES) | set(SUGENO_TERMS) | {"function"}     # and fuzzylite's formula term (fuzzy/formula.py)


@pytest.mark.parametrize("shape", sorted(VALID))
def test_every_shape_is_accepted_and_equals_skfuzzy(shape, sk):
    params, reference = VALID[shape]
    spec = load_rules(f"{shape}.yaml", text=ONE_TERM.format(shape=shape, params=params))
    (term,) = spec.inputs[0].terms
    assert term.shape == shape and list(term.params) == params
    grid = spec.inputs[0].grid
    want = reference(grid)
    assert np.max(want) > 0.5   # the reference is a real, visible term on this universe
    np.testing.assert_array_equal(term.membership(grid), want)
    # and skfuzzy computes the compiled system where the term fires
    system = compile_spec(spec)
    x = grid[np.argmax(want)]
    y = sk(system.control_system, {"x": np.array([x])})["y"]
    assert 0.0 <= y[0] <= 0.6


DEFUZZIFIER_NAMES = ["centroid", "bisector", "mom", "som", "lom"]


def test_schema_offers_every_skfuzzy_defuzzifier():
    from fuzzycloth.fuzzy.operators import WEIGHTED      # and the Sugeno / Tsukamoto weighted ones
    enum = load_schema("rules-1")["$defs"]["output"]["properties"]["defuzzify"]["enum"]
    assert sorted(enum) == sorted(list(DEFUZZIFIER_NAMES) + list(WEIGHTED))


def test_every_defuzzifier_compiles_and_skfuzzy_accepts_it(paper_skfuzzy_with, sk):
    text = PAPER.read_text()
    assert text.count("defuzzify: centroid") == 1
    x = np.array([-30.0, -13.3, 0.0, 5.0, 21.7, 33.0])
    results = {}
    for defuzzify in DEFUZZIFIER_NAMES:
        spec = load_rules(f"paper_{defuzzify}.yaml", text=text.replace("defuzzify: centroid", f"defuzzify: {defuzzify}"))
        system = compile_spec(spec)
        assert system.consequents["displacement"].defuzzify_method == defuzzify
        got = sk(system.control_system, {"effective_force": x})["displacement"]
        want = sk(paper_skfuzzy_with(defuzzify), {"effective_force": x})["displacement"]
        assert np.all(np.isfinite(got)) and np.all(np.abs(got) <= 0.012)
        assert np.max(np.abs(got - want)) <= 1e-12, defuzzify
        results[defuzzify] = got
    # the defuzzifier really reaches skfuzzy: at x = 5 (two rules fire unequally) they differ
    at5 = {m: r[3] for m, r in results.items()}
    assert len({round(v, 9) for v in at5.values()}) == 5, at5


def test_mamdani_is_the_old_spelling_of_the_exact_path(two_spec):
    """method="mamdani" (the old name of the exact path, which answers Sugeno systems too) is
    still accepted, and is the exact path."""
    old, new = Evaluator(two_spec, method="mamdani"), Evaluator(two_spec, path="exact")
    assert old.path == new.path == "exact" and old.requested == "exact"
    assert old.deviation == new.deviation and old.deviation.path == "exact"


def test_method_is_the_old_spelling_of_path(two_spec):
    """`method=` (the old keyword) asks for the same path as `path=`, and `.method` (of the
    evaluator and of its deviation) reads `path`, read-only; giving both keywords is refused."""
    old, new = Evaluator(two_spec, method="exact"), Evaluator(two_spec, path="exact")
    assert old.requested == new.requested == "exact" and old.path == new.path == old.method == "exact"
    assert old.deviation == new.deviation and new.deviation.method == new.deviation.path == "exact"
    with pytest.raises(AttributeError):
        new.method = "table"
    with pytest.raises(TypeError, match="not both"):
        Evaluator(two_spec, path="exact", method="exact")
    with pytest.raises(ValueError, match="path must be"):
        Evaluator(two_spec, method="fast")


@pytest.mark.parametrize("path", ["auto", "exact"])
@pytest.mark.parametrize("defuzzify", ["bisector", "mom", "som", "lom"])
def test_other_defuzzifiers_within_their_claimed_bound(defuzzify, path, sk):
    """Every defuzzifier, both paths: one input is tabulated (auto; the table is kept when its
    bound is within TABLE_BOUND), the exact path is skfuzzy's own arithmetic. Checked at fresh
    random points and just beside every breakpoint and crossing (where mom/som/lom jump)."""
    from fuzzycloth.fuzzy.tables import TABLE_BOUND
    text = PAPER.read_text().replace("defuzzify: centroid", f"defuzzify: {defuzzify}")
    spec = load_rules(f"paper_{defuzzify}.yaml", text=text)
    ev = Evaluator(spec, held_out=300, path=path, tolerance=1e-5)
    if path == "exact":
        assert ev.path == "exact" and ev.deviation.bound_rel["displacement"] <= 1e-9
    else:
        assert ev.path == "table" and ev.deviation.bound_rel["displacement"] <= TABLE_BOUND, ev.build_info
    rng = np.random.default_rng(9)
    beside = np.r_[[-31.5, -22.5, -13.5, -4.5, 4.5, 13.5, 22.5, 31.5], np.arange(-27, 28, 9.0)]
    beside = np.r_[beside, np.nextafter(beside, -np.inf), np.nextafter(beside, np.inf), beside + 1e-7, beside - 1e-7]
    x = np.r_[rng.uniform(-35.5, 35.5, 200), beside]
    ref = sk(compile_spec(spec).control_system, {"effective_force": x})["displacement"]
    assert np.max(np.abs(ev(x) - ref)) <= ev.deviation.bound["displacement"]


# --- explain -----------------------------------------------------------------------------------
def _triangle(x, abc):
    a, b, c = abc
    return max(0.0, min((x - a) / (b - a), (c - x) / (c - b)))


@pytest.mark.parametrize("x", [5.0, -20.0, 0.0, 13.5, 27.0, -31.7])
def test_explain_strengths_and_crisp_value(x, paper_spec, paper_skfuzzy, paper_tables, sk):
    ex = explain(compile_spec(paper_spec), {"effective_force": x})
    by_hand = [_triangle(x, paper_tables["table3"][label]) for label in paper_tables["labels"]]
    assert sum(s > 0 for s in by_hand) >= 1
    np.testing.assert_allclose(ex.strengths, by_hand, rtol=0, atol=1e-12)
    # the rule k fires term k of the output: the cut levels are the same numbers
    np.testing.assert_allclose([ex.cuts["displacement"][label] for label in paper_tables["labels"]],
                               by_hand, rtol=0, atol=1e-12)
    universe, mf = ex.aggregated["displacement"]
    assert abs(mf.max() - max(by_hand)) <= 1e-12
    sim = ctrl.ControlSystemSimulation(paper_skfuzzy)
    sim.input["effective_force"] = x
    sim.compute()
    assert ex.fired["displacement"]
    assert abs(ex.crisp["displacement"] - sim.output["displacement"]) <= 1e-12
    assert abs(ex.crisp["displacement"] - sk(paper_skfuzzy, {"effective_force": np.array([x])})["displacement"][0]) \
        <= 1e-12


def test_explain_where_no_rule_fires(paper_spec):
    ex = explain(compile_spec(paper_spec), {"effective_force": 36.0})
    assert ex.strengths == [0.0] * 7
    assert not ex.fired["displacement"]
    assert ex.crisp["displacement"] == paper_spec.outputs[0].no_fire
    ex = explain(compile_spec(paper_spec), {"effective_force": -80.0})   # clipped to -36
    assert ex.inputs == {"effective_force": -36.0}
    assert not ex.fired["displacement"]


# --- the build's progress bar -------------------------------------------------
@pytest.mark.parametrize("rules, path", [("tests/hardening/small_rules.yaml", "auto"),
                                           ("tests/fuzzy/good_rules/two_inputs.yaml", "auto")])
def test_build_progress_bar_only_moves_forward(rules, path, monkeypatch):
    """Its total never grows and its fraction never falls (it went 51% -> 39% when a table's
    bisection added to the total); it ends full."""
    from tqdm import tqdm

    from fuzzycloth.fuzzy import tables as T
    seen = []

    class Recording(tqdm):
        def update(self, n=1):
            r = super().update(n)
            seen.append((self.n, self.total))
            return r

        def refresh(self, *a, **k):
            seen.append((self.n, self.total))
            return super().refresh(*a, **k)

    def bar(spec, upper):
        return Recording(total=upper, file=open(os.devnull, "w"))
    monkeypatch.setattr(T, "_build_bar", bar)
    ev = Evaluator(load_rules(ROOT / rules), path=path, use_cache=False, held_out=300, progress=True)
    assert len(seen) >= 3
    totals = [t for _, t in seen]
    fractions = [n / t for n, t in seen]
    assert all(b <= a for a, b in zip(totals, totals[1:])), totals
    assert len(set(totals)) == 1, totals     # the total is set once (it went 38114 -> 13653 -> 13651 -> 9594)
    assert all(b >= a - 1e-12 for a, b in zip(fractions, fractions[1:])), fractions
    assert seen[-1][0] == seen[-1][1]
    assert ev.build_info["cached"] is False


def test_a_rounding_tie_in_skfuzzy_is_in_a_table_claim():
    """On this lom output (11 grid points) skfuzzy's value near x0 = 847 is either the grid point
    9005 or the crossing point near 9953: whether the inserted crossing point is a maximum is
    decided by an ulp, and which inputs fall on the tie depends on the CPU's float paths (846.9,
    847.0, 847.1 on one machine; none of those three on another). So the inputs are scanned for
    the tie. The table cannot follow such isolated inputs, so its claim includes the output grid
    step (here 1000), which puts it above the jump; auto then takes the exact Mamdani path,
    equal to skfuzzy at every scanned point."""
    path = Path(__file__).parents[1] / "fuzz" / "generated_breakers" / "rules" / "stress1_36_lom.yaml"
    spec = load_rules(path)
    x = np.union1d(np.linspace(846.9, 847.1, 401), np.nextafter(847.0, [0.0, 2000.0]))
    x = np.union1d(x, [847.0])
    ref = np.ravel(compile_spec(spec).compute({"x0": x}, ["y0"])["y0"])
    table = Evaluator(spec, path="table", use_cache=False)
    assert table.build_info["rounding_tie_step"]["y0"] == pytest.approx(0.1)
    # the claim covers the table's miss at every scanned input, ties included
    assert table.deviation.bound["y0"] >= np.max(np.abs(table(x) - ref)), (table.deviation.bound, table(x), ref)
    auto = Evaluator(spec, use_cache=False)
    assert auto.path == "exact" and "table_refused" in auto.build_info
    assert np.array_equal(auto(x), ref)
    ties = np.flatnonzero(np.abs(ref - np.median(ref)) > 900.0)
    if len(ties) == 0:
        pytest.skip("this CPU's rounding puts no scanned input near 847 on the tie; the claim was checked anyway")
    assert set(np.round(ref[ties])) == {9005.0}, ref[ties]
