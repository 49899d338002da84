"""Every input the fuzzer ever broke (tests/fuzz/corpus/<format>/), replayed.

The `.why` file beside each input records what it broke (a traceback, a hang, a message
without a location, a file written outside the output folder) in the version it was found
against. The property is the fuzzer's: accepted, or refused with located messages only; no
traceback, no hang, nothing written. Formats: rules, scene, set, study, tune (YAML), fis, fll,
fcl (through `check`, and `rules convert` when accepted), interrupted_tune (the signal and
delay of a `tune` that was stopped, then resumed: tests/fuzz/interrupt.py).

KNOWN_BROKEN lists the breakers that still break the property, each with what breaks: they
are expected to fail (not strictly) until their fix is merged; then remove the entry.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from .harness import check_overrides, check_text

CORPUS = Path(__file__).resolve().parent / "corpus"
SUFFIXES = (".yaml", ".json", ".fis", ".fll", ".fcl")
CASES = sorted(p for p in CORPUS.glob("*/*") if p.suffix in SUFFIXES)
KNOWN_BROKEN: dict[str, str] = {}


def test_corpus_is_kept():
    assert len(CASES) >= 20


def _param(p: Path):
    key = f"{p.parent.name}/{p.stem}"
    marks = [pytest.mark.xfail(strict=False, reason=KNOWN_BROKEN[key])] if key in KNOWN_BROKEN else []
    return pytest.param(p, id=key, marks=marks)


def test_known_broken_are_kept():
    kept = {f"{p.parent.name}/{p.stem}" for p in CASES}
    assert set(KNOWN_BROKEN) <= kept, set(KNOWN_BROKEN) - kept


@pytest.mark.parametrize("path", [_param(p) for p in CASES])
def test_replay(path):
    kind = path.parent.name
    if kind == "set":
        outcome = check_overrides(json.loads(path.read_text(encoding="utf-8")))
    elif kind == "interrupted_tune":
        from .interrupt import run_interrupted
        outcome = run_interrupted(json.loads(path.read_text(encoding="utf-8")))
    else:
        text = path.read_bytes().decode("utf-8", "surrogatepass")
        outcome = check_text("." + kind if kind in ("fis", "fll", "fcl") else kind, text)
    assert outcome.good, f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-3000:]}"
