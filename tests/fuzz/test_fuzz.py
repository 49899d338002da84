"""The fuzzer in CI: hypothesis, structure-aware, fixed seed, small budget.

Mutated YAML trees and texts of rules/paper.yaml and configs/paper_flag.yaml go through
`fuzzycloth check` in-process, and mutated `--set` items through `load_scene` (what `run`
does before any work). The property (tests/fuzz/harness.py): exit 0, or exit 2 with only
located messages, within FUZZ_TIME_BOUND seconds, no traceback, nothing written.

FUZZ_EXAMPLES sets the examples per format (default 300: under a minute in all). The long
run is `python -m tests.fuzz.long_run --inputs 10000` (see its docstring).
"""
from __future__ import annotations

import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .harness import check_overrides, check_text
from .mutate import HypothesisChooser, mutant, set_items

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "300"))
SETTINGS = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None, print_blob=True,
                    suppress_health_check=list(HealthCheck))


def _assert_good(outcome, payload):
    assert outcome.good, f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-3000:]}\ninput:\n{payload[:3000]!r}"


@SETTINGS
@given(st.data())
def test_fuzz_rule_files(data):
    text = mutant("rules", HypothesisChooser(data))
    _assert_good(check_text("rules", text), text)


@SETTINGS
@given(st.data())
def test_fuzz_scene_configs(data):
    text = mutant("scene", HypothesisChooser(data))
    _assert_good(check_text("scene", text), text)


@SETTINGS
@given(st.data())
def test_fuzz_set_overrides(data):
    items = set_items(HypothesisChooser(data))
    _assert_good(check_overrides(items), repr(items))
