"""A loader and checks that bound their work, through the real CLI.

Each case must end with exit 2 and exactly one located message naming the limit (or exit 0
where the input is merely large), within the subprocess's time and memory bound: the
subprocess runs with its address space limited (resource.setrlimit), so an input that made
`check` allocate gigabytes fails the test instead of the machine.
"""
from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "rules" / "paper.yaml").read_text(encoding="utf-8")
FLAG = ROOT / "configs" / "paper_flag.yaml"
MEMORY = 1536 * 1024 ** 2
LOCATED = re.compile(r"^[^:\n]+:\d+:\d+: ")


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def check(*args, env=None, timeout=120):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "fuzzycloth", "check", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT, timeout=timeout, preexec_fn=_limit_memory, env=e)


def one_message(r, *words, located=True):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr[-3000:]
    if located:
        assert LOCATED.match(lines[0]), lines[0]
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def write(tmp_path, text, name="f.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_special_files_are_refused_without_reading(tmp_path):
    one_message(check("/dev/zero"), "is a device, not a regular file")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    one_message(check(fifo, timeout=30), "is a FIFO")
    one_message(check(tmp_path), "is a directory")


def test_file_size(tmp_path):
    p = write(tmp_path, PAPER + "\n#" + "x" * (5 * 1024 * 1024))
    one_message(check(p), "file_bytes", "FUZZYCLOTH_LIMIT_FILE_BYTES")


def test_deep_nesting_and_self_reference(tmp_path):
    one_message(check(write(tmp_path, PAPER + "deep: " + "[" * 5000 + "]" * 5000 + "\n")), "limit depth")
    one_message(check(write(tmp_path, PAPER + "self: &s [*s]\n")), "limit depth", "may not refer")
    one_message(check(write(tmp_path, PAPER + "self: &s {a: *s}\n")), "limit depth")


def test_alias_bomb_is_stopped_as_it_expands(tmp_path):
    bomb = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    bomb += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 12)]
    text = PAPER + "\n".join(bomb) + "\n"
    assert len(text) - len(PAPER) < 700   # a few hundred bytes expanding to 9^12 nodes
    one_message(check(write(tmp_path, text)), "limit nodes", "aliases expanded")


def test_long_scalar_is_refused_and_never_echoed(tmp_path):
    r = check(write(tmp_path, PAPER.replace("name: paper", "name: " + "x" * 200_000)))
    one_message(r, "limit scalar_chars")
    r = check(write(tmp_path, PAPER.replace("name: paper", "name: " + "x" * 90_000)))
    assert len(r.stderr) < 1000


def test_five_million_characters_are_not_echoed(tmp_path):
    r = check(write(tmp_path, PAPER.replace("format: fuzzycloth/rules", "format: " + "y" * 5_000_000)))
    assert r.returncode == 2 and len(r.stderr) < 1000, len(r.stderr)


@pytest.mark.parametrize("value, words", [
    ("1" * 400, "an integer of about 400 digits is too large"),
    ("-1" + "0" * 320, "is too large"),
    ("5e-324", "5e-324 is too small"),
    ("!!bool 0.0", "'0.0' cannot be read as !!bool"),
    ("!!int abc", "'abc' cannot be read as !!int"),
    ("!!float x", "cannot be read as !!float"),
    ("!!python/object/apply:os.system ['true']", "python/object/apply"),
])
def test_numbers_and_tags(tmp_path, value, words):
    p = write(tmp_path, PAPER.replace("resolution: 0.01", f"resolution: {value}"))
    one_message(check(p), words)


@pytest.mark.parametrize("value", ["[fuzzycloth/rules]", "{a: 1}", "17"])
def test_format_must_be_a_string(tmp_path, value):
    p = write(tmp_path, PAPER.replace("format: fuzzycloth/rules", f"format: {value}"))
    one_message(check(p), "format must be a string")


def test_overlong_file_names(tmp_path):
    one_message(check("x" * 5000), "limit path_chars", located=False)
    one_message(check(str(tmp_path / ("y" * 300))), "longer than 255 bytes", located=False)
    scene = FLAG.read_text(encoding="utf-8").replace("rules: ../rules/paper.yaml", "rules: " + "z" * 300)
    (tmp_path / "configs").mkdir()
    one_message(check(write(tmp_path / "configs", scene, "s.yaml")), "longer than 255 bytes")


def test_a_rules_path_at_a_non_rule_file_quotes_nothing_of_it(tmp_path):
    secret = "SECRET-CONTENTS " * 80
    (tmp_path / "notes.txt").write_text(secret, encoding="utf-8")
    (tmp_path / "configs").mkdir()
    scene = FLAG.read_text(encoding="utf-8").replace("rules: ../rules/paper.yaml", "rules: ../notes.txt")
    line = one_message(check(write(tmp_path / "configs", scene, "s.yaml")), "not a fuzzycloth file")
    assert "SECRET" not in line


def test_deeply_nested_and_long_rules(tmp_path):
    ors = " or ".join(["effective_force is NB"] * 500)
    text = PAPER.replace("  - if effective_force is NB then displacement is NB",
                         f"  - if {ors} then displacement is NB")
    r = check(write(tmp_path, text))
    assert r.returncode == 0, r.stderr[-2000:]
    parens = "(" * 2000 + "effective_force is NB" + ")" * 2000
    text = PAPER.replace("  - if effective_force is NB then displacement is NB",
                         f"  - if {parens} then displacement is NB")
    one_message(check(write(tmp_path, text)), "limit rule_depth")
    atoms = " and ".join(["effective_force is NB"] * 2500)
    text = PAPER.replace("  - if effective_force is NB then displacement is NB",
                         f"  - if {atoms} then displacement is NB")
    one_message(check(write(tmp_path, text)), "limit rule_atoms")


def test_many_rules_are_checked(tmp_path):
    """2,100 rules: locating is linear now (it was quadratic: 13 s); every rule is read and a
    mistake in the last one located. Without one, the file is refused by the skfuzzy_rules
    budget (skfuzzy's build of 2,100 rules would take hours), located at the first rule past it."""
    rules = [f"  - if effective_force is {t} then displacement is {t}"
             for _ in range(300) for t in ["NB", "NM", "NS", "ZE", "PS", "PM", "PB"]]
    head = PAPER[:PAPER.index("rules:                          # Fig. 6")] + "rules:\n"
    line = one_message(check(write(tmp_path, head + "\n".join(rules[:-1] + [rules[-1].replace("PB", "PX", 1)])
                                     + "\n")), "has no term 'PX'")
    assert line.split(":")[1] == str(head.count("\n") + 2100), line
    line = one_message(check(write(tmp_path, head + "\n".join(rules) + "\n")), "limit skfuzzy_rules",
                       "FUZZYCLOTH_LIMIT_SKFUZZY_RULES", "2100 rules")
    from fuzzycloth.limits import SKFUZZY_RULES
    assert line.split(":")[1] == str(head.count("\n") + SKFUZZY_RULES.value + 1), line


def _six_inputs() -> str:
    inputs = "".join(f"""  x{k}:
    universe: [-1, 1]
    points: 1001
    terms:
{''.join(f'      t{j}: {{shape: trimf, params: [{-1 + 0.25 * j - 0.25:g}, {-1 + 0.25 * j:g}, {-1 + 0.25 * j + 0.25:g}]}}' + chr(10) for j in range(9))}"""
                     for k in range(6))
    rules = "".join(f"  - if x{k} is t{j} then y is t{j % 3}\n" for k in range(6) for j in range(9))
    return f"""format: fuzzycloth/rules
version: 1
inputs:
{inputs}outputs:
  y:
    universe: [-1, 1]
    no_fire: 0
    terms:
      t0: {{shape: trimf, params: [-2, -1, 0]}}
      t1: {{shape: trimf, params: [-1, 0, 1]}}
      t2: {{shape: trimf, params: [0, 1, 2]}}
rules:
{rules}"""


def test_six_inputs_coverage_is_budgeted(tmp_path):
    """Six inputs whose breakpoints alone make 9^6 = 531,441 grid points (each universe has
    1001 points): refused with the estimate and the way past it (the uncapped grid allocated
    3.5 GB), and checked, in bounded memory, when the budget is raised on purpose."""
    p = write(tmp_path, _six_inputs())
    line = one_message(check(p), "coverage check of 6 inputs", "is 531441 points", "limit coverage_points",
                       "FUZZYCLOTH_LIMIT_COVERAGE_POINTS")
    assert "9 x 9 x 9 x 9 x 9 x 9" in line
    r = check(p, env={"FUZZYCLOTH_LIMIT_COVERAGE_POINTS": "600000"}, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "6 input(s)" in r.stdout


def test_terms_and_points_budgets(tmp_path):
    terms = "".join(f"      t{j}: {{shape: trimf, params: [{j - 1}, {j}, {j + 1}]}}\n" for j in range(2000))
    text = PAPER.replace("    terms:                      # Table 3\n",
                         "    terms:                      # Table 3\n" + terms.replace("[", "[").replace("t", "q", 0))
    text = text.replace("universe: [-36, 36]", "universe: [-36, 2036]")
    one_message(check(write(tmp_path, text)), "limit terms")
    one_message(check(write(tmp_path, PAPER.replace("resolution: 0.01", "resolution: 0.00001"))),
                "limit universe_points")


def test_a_budget_can_be_raised_on_purpose(tmp_path):
    p = write(tmp_path, PAPER.replace("resolution: 0.01", "resolution: 0.00005"))   # 1,440,001 points
    one_message(check(p), "limit universe_points")
    r = check(p, env={"FUZZYCLOTH_LIMIT_UNIVERSE_POINTS": "2e6", "FUZZYCLOTH_LIMIT_TERM_SAMPLES": "2e7"})
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("item, words", [
    ("cloth.grid=[100000, 100000]", "limit grid_nodes"),
    ("stepper.duration=1e9", "10000000 allowed"),
    ("cloth.grid=[1000, 1000]", "estimated memory"),
    ("stepper.duration=2000", "limit frames"),
])
def test_scene_budgets(item, words):
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", str(FLAG), "--set", item, "-o", "/nonexistent/x"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120, preexec_fn=_limit_memory)
    line = one_message(r, words, located=False)
    assert line.startswith(f"--set {item}: ") or line.startswith(str(FLAG)), line
    assert not Path("/nonexistent").exists()
