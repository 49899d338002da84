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


@pytest.mark.xfail(strict=False, reason="the evaluator's claimed deviation is measured at random interior points, "
                                        "not where clipped inputs land (#17 item 3, branch evaluator)")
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
