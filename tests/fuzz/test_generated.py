"""The generated-input fuzzers in CI (issue 17): rule files and scenes written from scratch by
tests/fuzz/grammar.py go through `check` and, when accepted, through the real later commands
(`rules show`, `rules curve`; `run`), in-process, each under a time bound.

Properties: no traceback, no hang, every refusal located; every file `check` accepts is usable
by the later commands (no traceback, no Python warning on stderr, exit 0); and the evaluator
deviates from a plain skfuzzy system built from the same numbers by no more than it claims.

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


@pytest.mark.xfail(strict=False, reason="open (#17 item 3): run after the other fuzz tests in one process, one "
                                        "generated file (kept in generated_breakers/rules/claim_excess_parked_"
                                        "narrow_bell.yaml) exceeds the claimed deviation by 1.4e-8 of the range at "
                                        "the differential's probe points; alone, the test passes")
@_settings(EXAMPLES // 3)
@given(st.data())
def test_generated_rule_files_deviation_within_claim(data):
    c = _seeded(data)
    text, model = rule_file(c)
    v = judge_rules(text, model, c, differential=True)
    assert "deviation" not in v.kinds, _report(v, text)


@_settings(max(1, EXAMPLES * 4 // 15))
@given(st.data())
def test_generated_scenes_check_and_run(data):
    text = scene(HypothesisChooser(data))
    v = judge_scene(text)
    assert not v.problems, _report(v, text)


BREAKERS = sorted((Path(__file__).parent / "generated_breakers" / "rules").glob("*.yaml"))


@pytest.mark.parametrize("path", BREAKERS, ids=[p.stem for p in BREAKERS])
def test_generated_breakers_deviation_within_claim(path):
    """Rule files on which the long run found the evaluator further from skfuzzy than it claims
    (here against fuzzycloth's own skfuzzy build, on a grid over the inputs' universes
    including their bounds, where some rule of the output fires)."""
    import itertools

    import numpy as np

    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.inference import Prepared
    from fuzzycloth.fuzzy.rulefile import load_rules
    spec = load_rules(path)
    ev, prep = Evaluator(spec), Prepared(spec)
    axes = [np.linspace(*v.universe, 9) for v in spec.inputs]
    worst = {}
    for o in spec.outputs:
        sub = compile_spec(spec, only_outputs=[o.name])
        lo, hi = o.universe
        for point in itertools.product(*axes):
            x = {v.name: np.asarray([p]) for v, p in zip(spec.inputs, point)}
            if not prep.fired(prep.activations(x), o.name)[0]:
                continue
            ref = float(np.ravel(sub.compute(x, [o.name])[o.name])[0])
            got = float(np.ravel(ev(**x)[o.name])[0])
            worst[o.name] = max(worst.get(o.name, 0.0), abs(got - ref) / (hi - lo))
    over = {k: (v, ev.deviation.max_rel[k]) for k, v in worst.items() if v > ev.deviation.max_rel[k] + 1e-9}
    assert not over, f"(measured, claimed) of the range: {over}"
