"""The malformed-rule-file corpus, run through the real CLI.

Every file in tests/fuzzy/bad_rules/ holds one mistake and starts with two comment lines:

    # expect: <a substring of the message>
    # at: LINE:COL            (1-based, the node the message must point at)

`python -m fuzzycloth check FILE` must exit 2, print `FILE:LINE:COL: ...` containing the
substring on stderr as its only message (one mistake, one message), and no traceback.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.rulefile import load_rules

FUZZY_TESTS = Path(__file__).resolve().parent
ROOT = FUZZY_TESTS.parents[1]
BAD = sorted((FUZZY_TESTS / "bad_rules").glob("*.yaml"))
GOOD = sorted((FUZZY_TESTS / "good_rules").glob("*.yaml"))
SHIPPED = sorted((ROOT / "rules").glob("*.yaml"))


def _header(path: Path) -> tuple[str, int, int]:
    lines = path.read_text(encoding="utf-8").splitlines()
    m1 = re.fullmatch(r"# expect: (.+)", lines[0]) if lines else None
    m2 = re.fullmatch(r"# at: (\d+):(\d+)", lines[1]) if len(lines) > 1 else None
    assert m1 and m2, f"{path.name} must start with '# expect: ...' and '# at: LINE:COL'"
    return m1.group(1), int(m2.group(1)), int(m2.group(2))


def _check(*paths: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fuzzycloth", "check", *map(str, paths)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


@pytest.fixture(scope="module")
def corpus_runs():
    """One CLI process per corpus file, run concurrently (each is a separate interpreter)."""
    with ThreadPoolExecutor(max_workers=min(16, 2 * (os.cpu_count() or 2))) as pool:
        return dict(zip(BAD, pool.map(_check, BAD)))


def test_corpus_is_large_enough():
    assert len(BAD) >= 24


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_rule_file_is_rejected_with_located_message(path, corpus_runs):
    expect, line, col = _header(path)
    r = corpus_runs[path]
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout, r.stderr
    messages = [m for m in r.stderr.splitlines() if m.strip()]
    prefix = f"{path}:{line}:{col}: "
    located = [m for m in messages if m.startswith(prefix)]
    assert located, f"no message at {line}:{col}; got:\n{r.stderr}"
    assert expect in located[0], f"expected {expect!r} in:\n{located[0]}"
    assert len(messages) == 1, f"one mistake should give one message, got:\n{r.stderr}"
    assert f"{path}: ok" not in r.stdout


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_rule_file_raises_input_error_in_process(path):
    """The library API (load_rules) rejects the same node, with an InputError, not a crash.
    (The document *format* is judged by the CLI first, so there only the location is compared.)"""
    _, line, col = _header(path)
    with pytest.raises(InputError) as info:
        load_rules(path)
    locations = [(p.location.line, p.location.col) for p in info.value.problems]
    assert (line, col) in locations, info.value


def test_shipped_and_good_rule_files_check_clean():
    r = _check(*SHIPPED, *GOOD)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    for path in SHIPPED + GOOD:
        assert f"{path}: ok (rules:" in r.stdout
    assert len(SHIPPED) >= 8


def test_missing_file_is_a_located_error_not_a_crash(tmp_path):
    missing = tmp_path / "nope.yaml"
    r = _check(missing)
    assert r.returncode == 2
    assert f"{missing}: file not found" in r.stderr
    assert "Traceback" not in r.stderr


_TAGGED = """format: fuzzycloth/rules
version: 1
name: {tag}
inputs:
  x:
    universe: [0, 10]
    terms:
      lo: {{shape: trimf, params: [-10, 0, 10]}}
      hi: {{shape: trimf, params: [0, 10, 20]}}
outputs:
  y:
    universe: [0, 1]
    terms:
      lo: {{shape: trimf, params: [-1, 0, 1]}}
      hi: {{shape: trimf, params: [0, 1, 2]}}
rules:
  - if x is lo then y is lo
  - if x is hi then y is hi
"""


@pytest.mark.parametrize("form", ["sequence", "scalar", "mapping", "name"])
def test_yaml_tags_are_never_executed(tmp_path, form):
    marker = tmp_path / "executed"
    cmd = f"touch {marker}"
    tag = {
        "sequence": f'!!python/object/apply:os.system ["{cmd}"]',
        "scalar": f'!!python/object/apply:os.system "{cmd}"',
        "mapping": f'!!python/object/apply:os.system {{args: ["{cmd}"]}}',
        "name": "!!python/name:os.system",
    }[form]
    f = tmp_path / "tagged.yaml"
    f.write_text(_TAGGED.format(tag=tag))
    r = _check(f)
    assert r.returncode == 2, r.stdout
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith(f"{f}:3:7: "), r.stderr      # the tagged node: line 3, after 'name: '
    assert "tag" in r.stderr and "python/" in r.stderr
    with pytest.raises(InputError):
        load_rules(f)
    assert not marker.exists(), "a YAML tag was executed"


def test_untagged_version_of_the_tag_file_is_valid(tmp_path):
    """The tag files above fail only because of the tag."""
    f = tmp_path / "plain.yaml"
    f.write_text(_TAGGED.format(tag="plain"))
    r = _check(f)
    assert r.returncode == 0, r.stderr
