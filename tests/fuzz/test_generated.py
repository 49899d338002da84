"""The generated-input fuzzers in CI: rule files and scenes written from scratch by
tests/fuzz/grammar.py go through `check` and, when accepted, through the real later commands
(`rules show`, `rules curve`; `run`), in-process, each under a time bound.

Properties: no traceback, no hang, every refusal located; every file `check` accepts is usable
by the later commands (no traceback, no Python warning on stderr, exit 0, no cache entry the
evaluator wrote refused by its loader); and the evaluator deviates from a plain skfuzzy system
built from the same numbers by no more than its claimed bound (`deviation.bound_rel`; not
`max_rel`, the largest deviation it found at its own probes, which other points exceed).

Budgets (FUZZ_GEN_EXAMPLES, default 150 rule files checked, a third of them also used; 40
scenes, each run when accepted): a couple of minutes. The long run is
`python -m tests.fuzz.long_run --generated` (see its docstring).
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .generated import judge_rules, judge_scene
from .grammar import rule_file, scene
from .mutate import Chooser, HypothesisChooser

EXAMPLES = int(os.environ.get("FUZZ_GEN_EXAMPLES", "150"))


def _settings(n):
    return settings(max_examples=max(1, n), derandomize=True, deadline=None, database=None, print_blob=True,
                    suppress_health_check=list(HealthCheck))


def _seeded(data) -> Chooser:
    """A random.Random chooser seeded by hypothesis: the grammar's own distribution (hypothesis'
    draws favour the degenerate branches, so few files would pass check), reproducible, no
    shrinking. Used where the property is about accepted files."""
    import random
    return Chooser(random.Random(data.draw(st.integers(0, 2 ** 32 - 1), label="seed")))


def _report(v, text):
    return f"{v.problems}\ninput:\n{text[:4000]}"


@_settings(EXAMPLES)
@given(st.data())
def test_generated_rule_files_check(data):
    text, model = rule_file(HypothesisChooser(data))
    v = judge_rules(text, model, use=False)
    assert not v.problems, _report(v, text)


@_settings(EXAMPLES // 3)
@given(st.data())
def test_generated_rule_files_accepted_are_usable(data):
    c = _seeded(data)
    text, model = rule_file(c)
    v = judge_rules(text, model, c, differential=False)
    assert not v.problems, _report(v, text)


@_settings(EXAMPLES // 3)
@given(st.data())
def test_generated_rule_files_deviation_within_claim(data):
    c = _seeded(data)
    text, model = rule_file(c)
    v = judge_rules(text, model, c, differential=True)
    assert not {"deviation", "differential-error", "cache-rejected"} & v.kinds, _report(v, text)


@_settings(max(1, EXAMPLES * 4 // 15))
@given(st.data())
def test_generated_scenes_check_and_run(data):
    text = scene(HypothesisChooser(data))
    v = judge_scene(text)
    assert not v.problems, _report(v, text)


BREAKERS = sorted((Path(__file__).parent / "generated_breakers" / "rules").glob("*.yaml"))
DENSE = {1: 4001, 2: 81, 3: 11}     # grid points per input, by number of inputs


def _dense_deviation(spec, ev) -> dict:
    """{output: max |evaluator - skfuzzy| / range} on a dense grid over the inputs' universes
    (their bounds included) and the differential's grid (k/1000 of each universe, as
    grammar.probe_points writes it), where some rule of the output fires. The reference is
    fuzzycloth's own skfuzzy build (compile_spec), one array call per output."""
    import itertools

    import numpy as np

    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.inference import Prepared
    n = DENSE.get(len(spec.inputs), 11)
    axes = []
    for v in spec.inputs:
        lo, hi = v.universe
        grid = [float(f"{lo + (hi - lo) * k / 1000:.12g}") for k in range(0, 1001, max(1, 1000 // (n - 1)))]
        axes.append(np.unique(np.clip(np.r_[np.linspace(lo, hi, n), grid], lo, hi)))
    pts = np.array(list(itertools.product(*axes)))
    x = {v.name: pts[:, i].copy() for i, v in enumerate(spec.inputs)}
    prep = Prepared(spec)
    worst = {}
    for o in spec.outputs:
        fired = prep.fired(prep.activations(x), o.name)
        if not fired.any():
            continue
        xs = {k: a[fired] for k, a in x.items()}
        ref = np.ravel(compile_spec(spec, only_outputs=[o.name]).compute(xs, [o.name])[o.name])
        got = np.ravel(ev(**xs)[o.name])
        lo, hi = o.universe
        worst[o.name] = float(np.max(np.abs(got - ref)) / (hi - lo))
    return worst


@pytest.mark.parametrize("path", BREAKERS, ids=[p.stem for p in BREAKERS])
def test_generated_breakers_deviation_within_claim(path):
    """Rule files on which a run found the evaluator further from skfuzzy than a check allowed
    (kept with a .why): on a dense grid over the inputs' universes, the deviation is within
    the claimed bound (`deviation.bound_rel`)."""
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    spec = load_rules(path)
    ev = Evaluator(spec)
    worst = _dense_deviation(spec, ev)
    assert worst, "no rule fires anywhere on the grid: the file checks nothing"
    over = {k: (v, ev.deviation.bound_rel[k]) for k, v in worst.items() if v > ev.deviation.bound_rel[k] + 1e-9}
    assert not over, f"(measured, claimed bound) of the range: {over}"


@pytest.mark.parametrize("name", ["claim_excess_parked_narrow_bell", "claim_excess_lom_wide_input"])
def test_a_claim_of_only_the_measured_maximum_is_caught(name, monkeypatch):
    """A residual of the claim's check: the generated differential compared the deviation with
    `max_rel`, the largest one the evaluator found at its own probe points, which other points
    exceed (by 1.39e-8 and 2.58e-7 of the range on these two files). The claim is the bound,
    BOUND_MARGIN x that maximum. With the margin set to 1 (a claim of only the measured
    maximum) the dense check above must find these files over their claim: it has the
    power to catch an unsound claim. (The output grid step a lom table's claim now adds where
    skfuzzy's value is decided by a rounding tie, as on the lom file, is left out too: it is
    not a measured maximum; so is the floor of a table's claim, its bisection tolerance, since
    the tables hold their curves' bends as nodes and are now within it on these files.)"""
    from fuzzycloth.fuzzy import deviation as D
    from fuzzycloth.fuzzy import evaluator as E
    from fuzzycloth.fuzzy import tables as T
    from fuzzycloth.fuzzy.rulefile import load_rules
    monkeypatch.setattr(D, "BOUND_MARGIN", 1.0)
    monkeypatch.setattr(D, "BOUND_FLOOR", 0.0)
    monkeypatch.setattr(T, "rounding_tie_step", lambda exact, o, nodes: 0.0)
    sample = T.sample_table

    def sample_without_floor(exact, o, info, oracle, tolerance):
        table, _ = sample(exact, o, info, oracle, tolerance)
        return table, 0.0
    monkeypatch.setattr(T, "sample_table", sample_without_floor)
    spec = load_rules(Path(__file__).parent / "generated_breakers" / "rules" / f"{name}.yaml")
    ev = E.Evaluator(spec, use_cache=False)
    worst = _dense_deviation(spec, ev)
    # any excess counts here (1e-12 of the range: far above rounding at these magnitudes); on
    # the parked bell file, now that its table holds its bends, the dense grid exceeds the
    # measured maximum by 5e-10 of the range, less than the 1e-9 slack the tests above allow
    over = {k: v - ev.deviation.bound_rel[k] for k, v in worst.items() if v > ev.deviation.bound_rel[k] + 1e-12}
    assert over, (worst, ev.deviation.bound_rel)


def test_differential_compares_with_the_claimed_bound():
    """The long run's rule file #907 (seed 4), replayed with the grammar's model and the very
    probe points the differential drew then: one of them misses skfuzzy by more than the
    largest deviation the evaluator found itself (max_rel; 2.58e-7 of the range more, which
    the differential reported as a deviation above the claim), and by less than the claimed
    bound, which is what the differential now compares with. (Since the tables hold their
    curves' bends as nodes, the evaluator's own probes reach that point's deviation too: max_rel
    is now 1.0e-3, the point 1.0e-3, so the test no longer shows the point above max_rel; that
    a claim of only max_rel is caught on this file is test_a_claim_of_only_the_measured_maximum_is_caught.)"""
    import json
    import random

    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules

    from .generated import differential_excess
    from .mutate import Chooser
    base = Path(__file__).parent / "generated_breakers" / "rules" / "claim_excess_lom_wide_input"
    saved = json.loads(base.with_suffix(".model.json").read_text(encoding="utf-8"))
    rng = random.Random()
    state = saved["chooser_state"]
    rng.setstate((state[0], tuple(state[1]), state[2]))
    excess, ratio = differential_excess(base.with_suffix(".yaml"), saved["model"], Chooser(rng))
    dev = Evaluator(load_rules(base.with_suffix(".yaml"))).deviation
    assert excess == 0.0 and 0.0 < ratio <= 1.0, (excess, ratio, dev.bound_rel, dev.max_rel)


# the dense check's finds whose claim is now sound (their .json: the point and what was found)
RECORDED = sorted(p.with_suffix(".yaml") for p in (Path(__file__).parent / "generated_breakers" / "rules").glob("stress*.json"))
# of them, the centroid tables that exceeded their claim by 1.03-2.4x (#17 item 3, last round)
CENTROID_FINDS = [p for p in RECORDED if p.stem.endswith("_centroid")]


def _over_at_recorded_point(path, use_cache=True) -> tuple[dict, dict]:
    """(record, {output: (|evaluator - skfuzzy| / range, claimed bound)} where the first exceeds
    the second) at the input point recorded in path's .json."""
    import json

    import numpy as np

    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    rec = json.loads(path.with_suffix(".json").read_text(encoding="utf-8"))
    spec = load_rules(path)
    ev = Evaluator(spec, use_cache=use_cache)
    x = {rec["input"]: np.array([rec["x"]])}
    fired = ev.exact.fired(x)
    over = {}
    for o in spec.outputs:
        if not fired[o.name][0]:
            continue
        ref = float(np.ravel(compile_spec(spec, only_outputs=[o.name]).compute(x, [o.name])[o.name])[0])
        got = float(np.ravel(ev(**x)[o.name])[0])
        lo, hi = o.universe
        if abs(got - ref) / (hi - lo) > ev.deviation.bound_rel[o.name] + 1e-9:
            over[o.name] = (abs(got - ref) / (hi - lo), ev.deviation.bound_rel[o.name])
    return rec, over


def test_the_bends_of_a_centroid_curve_are_what_made_those_tables_sound(monkeypatch):
    """The five centroid tables a dense check found above their claim: skfuzzy's curve bends
    at the input grid points where a sampled membership bends (`input_kinks`) and where a cut
    level passes a sampled output membership value or another cut level (`tables.cut_bends`); an
    interval holding a bend could pass its midpoint test and miss by ten times the tolerance
    elsewhere. With those points left out of the table's nodes (the evaluator before the
    fix), each file is again over its claim at its recorded point; with them (the test above),
    none is."""
    import numpy as np

    from fuzzycloth.fuzzy import tables as T
    monkeypatch.setattr(T, "input_kinks", lambda v: np.zeros(0))
    monkeypatch.setattr(T, "cut_bends", lambda exact, o, nodes, info: np.zeros(0))
    for path in CENTROID_FINDS:
        rec, over = _over_at_recorded_point(path, use_cache=False)   # never cache a crippled table
        assert over, f"{path.stem}: within its claim even without the bends as nodes: the test has no power"


@pytest.mark.parametrize("path", RECORDED, ids=[p.stem for p in RECORDED])
def test_recorded_points_where_a_table_exceeded_its_claim_are_within_it(path):
    """The dense check's finds on mom/som/lom/bisector outputs (stress1_36_lom: 190x the claim
    then): skfuzzy's value flickers at isolated inputs (a rounding tie decides whether an
    inserted crossing point is a maximum, see tables.rounding_tie_step), which no table
    follows; the claim now adds the output grid step where such a tie occurs, and auto uses
    the exact Mamdani path where that exceeds TABLE_BOUND. And the centroid finds (1.03-2.4x):
    their tables now hold the curve's bends as nodes (see the test above). At the recorded
    point the deviation is within the claim (the dense grid test above covers the rest of the
    universe)."""
    rec, over = _over_at_recorded_point(path)
    assert not over, f"{rec['found']}; now (measured, claimed bound) of the range: {over}"
