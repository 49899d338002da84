"""The fuzzer in CI for study files, tuning files, `.fis`/`.fll`/`.fcl` rule files and an
interrupted `tune`: a small seeded sample of each kind, through the real CLI in-process
(tests/fuzz/harness.py: `check`, and `rules convert` for a foreign file check accepts) or as
real processes (tests/fuzz/interrupt.py).

Property: exit 0, or exit 2 with located messages only (`path:line:col: `), within
FUZZ_TIME_BOUND seconds, no traceback, nothing written outside the output folder (the
working folder, the input's folder and the source tree unchanged); an interrupted tuning
resumes to its budget with no repeated trial number and stores that open.

Budgets: FUZZ_KIND_EXAMPLES inputs per file kind (default 4: a few seconds each),
FUZZ_INTERRUPT_EXAMPLES interrupted tunings (default 1: about 40 s, two `tune` processes).
The long campaign is `python -m tests.fuzz.long_run --kinds study,tune,fis,fll,fcl,interrupted_tune`.
"""
from __future__ import annotations

import os
import random

import pytest

from . import foreign
from .harness import check_text
from .interrupt import draw, run_interrupted
from .mutate import Chooser, mutant

EXAMPLES = int(os.environ.get("FUZZ_KIND_EXAMPLES", "4"))
INTERRUPTS = int(os.environ.get("FUZZ_INTERRUPT_EXAMPLES", "1"))
KINDS = ["study", "tune", ".fis", ".fll", ".fcl"]


def _chooser(kind: str, i: int) -> Chooser:
    return Chooser(random.Random(f"ci-{kind}-{i}"))


def _assert_good(outcome, payload: str):
    assert outcome.good, f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-3000:]}\ninput:\n{payload[:3000]!r}"


@pytest.mark.parametrize("i", range(EXAMPLES))
@pytest.mark.parametrize("kind", KINDS)
def test_fuzzed_file_is_accepted_or_refused_with_located_messages(kind, i):
    c = _chooser(kind, i)
    text = foreign.mutant(kind, c) if kind.startswith(".") else mutant(kind, c)
    _assert_good(check_text(kind, text), text)


@pytest.mark.parametrize("i", range(INTERRUPTS))
def test_interrupted_tuning_resumes(i):
    params = draw(_chooser("interrupted_tune", i))
    outcome = run_interrupted(params)
    assert outcome.kind == "ok", f"{params}: {outcome.kind}: {outcome.detail}\n{outcome.stderr[-3000:]}"


def test_the_harness_sees_what_it_must_catch(tmp_path, monkeypatch):
    """The judge has the power to fail: a traceback, a message without a location and a
    file written beside the input are each classified as such (through a patched command)."""
    from fuzzycloth import cli

    from . import harness

    def crash(argv):
        raise IndexError("boom")

    def unlocated(argv):
        import sys
        print("something is wrong", file=sys.stderr)
        return 2

    def stray(argv):
        from pathlib import Path
        (Path(argv[1]).parent / "stray.txt").write_text("x")
        return 0
    for fake, kind in ((crash, "traceback"), (unlocated, "unlocated"), (stray, "wrote")):
        monkeypatch.setattr(cli, "main", fake)
        assert harness.check_text(".fcl", "FUNCTION_BLOCK x\n").kind == kind
