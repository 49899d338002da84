"""`check` messages (through the real CLI): problems in line order, one
message per mistake, unused terms and inputs are warnings (exit 0), a name error inside a
rule points at the name. The one-mistake files are in bad_rules/ (test_rule_files.py); the
warning files, each with '# expect:' and '# at:' headers, are in warn_rules/."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WARN = sorted((HERE / "warn_rules").glob("*.yaml"))


def _check(*paths):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", "check", *map(str, paths)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)


def _header(path: Path):
    lines = path.read_text(encoding="utf-8").splitlines()
    expect = re.fullmatch(r"# expect: (.+)", lines[0]).group(1)
    line, col = map(int, re.fullmatch(r"# at: (\d+):(\d+)", lines[1]).groups())
    return expect, line, col


@pytest.mark.parametrize("path", WARN, ids=[p.stem for p in WARN])
def test_unused_is_a_warning(path):
    expect, line, col = _header(path)
    r = _check(path)
    assert r.returncode == 0, r.stderr
    msgs = [m for m in r.stderr.splitlines() if m.strip()]
    assert msgs == [m for m in msgs if m.startswith(f"{path}:{line}:{col}: warning: ")] and len(msgs) == 1, r.stderr
    assert expect in msgs[0]
    assert f"{path}: ok" in r.stdout


def test_problems_come_in_line_order(tmp_path):
    text = (ROOT / "rules" / "paper.yaml").read_text(encoding="utf-8")
    text = text.replace("NB: {shape: trimf, params: [-36, -27, -18]}", "NB: {shape: trimf, parms: [-36, -27, -18]}")
    text = text.replace("defuzzify: centroid", "defuzzify: centriod")
    text = text.replace("  effective_force:\n    universe: [-36, 36]", "  effective_force:\n    universe: [-36, 36]\n    colour: red")
    p = tmp_path / "three.yaml"
    p.write_text(text, encoding="utf-8")
    r = _check(p)
    assert r.returncode == 2
    msgs = [m for m in r.stderr.splitlines() if m.strip()]
    assert len(msgs) == 3, r.stderr          # three mistakes, three messages
    where = [tuple(map(int, re.match(rf"{re.escape(str(p))}:(\d+):(\d+): ", m).groups())) for m in msgs]
    assert where == sorted(where), r.stderr
    assert "colour" in msgs[0] and "parms" in msgs[1] and "centriod" in msgs[2]


def test_a_form_error_does_not_hide_the_meaning_errors_beside_it(tmp_path):
    """One form error (a misspelt shape) and two meaning errors elsewhere (parameters out of
    order, a rule naming no term): three messages in line order; the rules naming the broken
    term are not checked (what they would say depends on it)."""
    text = (ROOT / "rules" / "paper.yaml").read_text(encoding="utf-8")
    text = text.replace("NM: {shape: trimf, params: [-27, -18, -9]}", "NM: {shape: trimff, params: [-27, -18, -9]}")
    text = text.replace("PB: {shape: trimf, params: [0.005999, 0.009, 0.01201]}",
                        "PB: {shape: trimf, params: [0.009, 0.005999, 0.01201]}")
    text = text.replace("if effective_force is ZE then displacement is ZE", "if effective_force is ZE then displacement is ZEE")
    p = tmp_path / "three.yaml"
    p.write_text(text, encoding="utf-8")
    r = _check(p)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    msgs = [m for m in r.stderr.splitlines() if m.strip()]
    assert len(msgs) == 3, r.stderr
    where = [tuple(map(int, re.match(rf"{re.escape(str(p))}:(\d+):(\d+): ", m).groups())) for m in msgs]
    assert where == sorted(where), r.stderr
    assert "'trimff'" in msgs[0] and "term 'PB'" in msgs[1] and "no term 'ZEE'" in msgs[2], r.stderr
