"""Every input the fuzzer ever broke (tests/fuzz/corpus/<format>/), replayed.

The `.why` file beside each input records what it broke (a traceback, a hang, a message
without a location) in the version it was found against. The property is the fuzzer's:
accepted, or rejected with located messages only; no traceback, no hang, nothing written.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from .harness import check_overrides, check_text

CORPUS = Path(__file__).resolve().parent / "corpus"
CASES = sorted(p for p in CORPUS.glob("*/*") if p.suffix in (".yaml", ".json"))


def test_corpus_is_kept():
    assert len(CASES) >= 20


@pytest.mark.parametrize("path", CASES, ids=[f"{p.parent.name}/{p.stem}" for p in CASES])
def test_replay(path):
    if path.parent.name == "set":
        outcome = check_overrides(json.loads(path.read_text(encoding="utf-8")))
    else:
        outcome = check_text(path.parent.name, path.read_bytes().decode("utf-8", "surrogatepass"))
    assert outcome.good, f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-3000:]}"
