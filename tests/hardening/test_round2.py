"""Hardening, round two: each reproducer through the real CLI.

Items 1, 2, 6, 7, 8 (the test), 9, 10 and 11; items 3-5 are the evaluator's (tests/fuzzy,
tests/hardening/test_cache.py). Every refusal must be one located line, exit 2, no traceback.
"""
from __future__ import annotations

import json
import os
import re
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WARN = sorted((ROOT / "tests" / "fuzzy" / "warn_rules").glob("*.yaml"))
LOCATED = re.compile(r"^[^\n]+:\d+:\d+: ")
TINY = ROOT / "tests" / "study" / "data" / "tiny.yaml"


def cli(*args, cwd=None, env=None, timeout=300):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, env=e, timeout=timeout)


def messages(r) -> list[str]:
    """stderr lines that are not a progress bar."""
    return [ln for ln in r.stderr.replace("\r", "\n").splitlines() if ln.strip() and "%|" not in ln]


def refused(r, *words, located=True) -> str:
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    lines = messages(r)
    assert len(lines) == 1, lines
    if located:
        assert LOCATED.match(lines[0]), lines[0]
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def ok(r):
    assert r.returncode == 0, (r.returncode, r.stdout[-1000:], r.stderr[-3000:])
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr, r.stderr[-3000:]
    return r


PARKED = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [-1, 1]
    terms:
      neg: {shape: trimf, params: [-2, -1, 1]}
      pos: {shape: trimf, params: [-1, 1, 2]}
outputs:
  displacement:
    universe: [-1, 1]
    defuzzify: DEFUZZ
    terms:
      down: {shape: trimf, params: [-2, -1, 0]}
      up: {shape: trimf, params: [0, 1, 2]}
      spare: {shape: trimf, params: [0, 0.5, 1]}
rules:
  - if x is neg then displacement is down
  - if x is pos then displacement is up
"""


def scene_with(rules: Path, folder: Path, input_name: str = "x", output: str = "displacement") -> Path:
    p = folder / "scene.yaml"
    p.write_text(TINY.read_text().replace("stepper: {method: symplectic_euler, dt: 0.01, duration: 0.2}",
                                          f"stepper: {{method: fuzzy, dt: 0.01, duration: 0.05, controller: "
                                          f"{{rules: {rules}, input: {input_name}, output: {output}, "
                                          "input_scale: 0.01}}")
                 .replace("reference: {method: DOP853, rtol: 1.0e-9, atol: 1.0e-11}", "reference: {method: none}"))
    return p


# --- item 1: what check accepts (with warnings), the later commands can use --------------------
@pytest.mark.parametrize("defuzz", ["centroid", "mom"])
def test_parked_output_term_is_usable_everywhere(tmp_path, defuzz):
    rules = tmp_path / "parked.yaml"
    rules.write_text(PARKED.replace("DEFUZZ", defuzz))
    r = ok(cli("check", rules))
    assert "term 'spare' of 'displacement' is not used by any rule" in r.stderr
    show = ok(cli("rules", "show", "--quiet", rules))
    assert "spare" in show.stdout          # still listed: it is the user's file
    curve = ok(cli("rules", "curve", "--quiet", "--points", "5", rules))
    ys = [float(line.split(",")[1]) for line in curve.stdout.splitlines()[1:]]
    assert len(ys) == 5 and ys[0] < 0 < ys[-1]
    ok(cli("rules", "explain", rules, "--input", "x=0.3"))
    run = ok(cli("run", scene_with(rules, tmp_path), "-o", tmp_path / "out"))
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["steps"] == 5, run.stdout


@pytest.mark.parametrize("path", WARN, ids=[p.stem for p in WARN])
def test_every_warned_rule_file_is_usable(tmp_path, path):
    r = cli("check", path)
    assert r.returncode == 0 and "warning" in r.stderr, r.stderr
    ok(cli("rules", "show", "--quiet", path))
    ok(cli("rules", "curve", "--quiet", "--points", "5", path))


def test_warned_rule_file_runs(tmp_path):
    path = ROOT / "tests" / "fuzzy" / "warn_rules" / "unused_output_term.yaml"
    ok(cli("run", scene_with(path, tmp_path, "x", "y"), "-o", tmp_path / "out"))


# --- item 2: memberships outside [0, 1] are refused by check, located -------------------------
def test_piecemf_out_of_range_refused_at_check(tmp_path):
    p = tmp_path / "piece.yaml"
    p.write_text(PARKED.replace("DEFUZZ", "centroid").replace(
        "universe: [-1, 1]\n    terms:\n      neg: {shape: trimf, params: [-2, -1, 1]}",
        "universe: [-4, 0]\n    terms:\n      neg: {shape: piecemf, params: [-3, -2, -1]}", 1)
        .replace("pos: {shape: trimf, params: [-1, 1, 2]}", "pos: {shape: trimf, params: [-8, 0, 8]}", 1))
    line = refused(cli("check", p), "piecemf [-3, -2, -1]", "outside [0, 1]")
    assert line.startswith(f"{p}:7:7:"), line
    refused(cli("rules", "show", p), "piecemf")


# --- item 6: a --set key of 1,000 dotted parts ---------------------------------------------------
def test_set_key_of_a_thousand_parts(tmp_path):
    key = ".".join(["a"] * 1000)
    line = refused(cli("run", "hanging_cloth", "--set", f"{key}=1", "-o", tmp_path / "o"),
                   "1000 dotted parts", "limit depth", located=False)
    assert line.startswith("--set a.a.a") and len(line) < 600, line


# --- item 7: an output folder that takes no files -------------------------------------------
def test_output_folder_that_takes_no_files(tmp_path):
    refused(cli("run", "hanging_cloth", "-o", "/proc/self/fd", "--set", "stepper.duration=0.02"),
            "cannot write a file into '/proc/self/fd'", located=False)


# --- item 10: messages ---------------------------------------------------------------------
def test_long_set_value_is_not_echoed_whole(tmp_path):
    r = cli("run", "hanging_cloth", "--set", "stepper.dt=" + "1" * 100_000, "-o", tmp_path / "o")
    line = refused(r, "stepper.dt=111", located=False)
    assert len(line) < 500, len(line)


def test_steep_sigmoid_prints_no_runtime_warning(tmp_path):
    p = tmp_path / "steep.yaml"
    p.write_text(PARKED.replace("DEFUZZ", "centroid")
                 .replace("neg: {shape: trimf, params: [-2, -1, 1]}", "neg: {shape: sigmf, params: [0.5, -10000]}")
                 .replace("pos: {shape: trimf, params: [-1, 1, 2]}", "pos: {shape: sigmf, params: [0.5, 10000]}")
                 .replace("      spare: {shape: trimf, params: [0, 0.5, 1]}\n", ""))
    for args in (("check", p), ("rules", "show", "--quiet", p), ("rules", "curve", "--quiet", "--points", "7", p)):
        r = cli(*args)
        assert r.returncode == 0, r.stderr
        assert "Warning" not in r.stderr and "overflow" not in r.stderr, r.stderr


def test_file_name_with_a_newline_gives_one_line(tmp_path):
    p = tmp_path / "two\nlines.yaml"
    p.write_text(PARKED.replace("DEFUZZ", "nonsense"))
    line = refused(cli("check", p), "two\\nlines.yaml")
    assert "defuzzify" in line


def test_foreign_yaml_format_is_not_quoted(tmp_path):
    p = tmp_path / "other.yaml"
    p.write_text("format: s3cr3t-TOKEN-0123456789abcdef\nkey: value\n")
    for args in (("check", p), ("rules", "show", p), ("run", p, "-o", tmp_path / "o")):
        line = refused(cli(*args), "not a fuzzycloth file")
        assert "s3cr3t" not in line and "TOKEN" not in line, line
    typo = tmp_path / "typo.yaml"
    typo.write_text("format: fuzzycloth/rulez\n")
    refused(cli("check", typo), "did you mean 'fuzzycloth/rules'")


# --- item 9: Radau has DOP853's budget -------------------------------------------------------
STIFF = """format: fuzzycloth/scene
version: 1
name: stiff_radau
cloth: {grid: [6, 6], spacing: 0.1, mass: 0.01}
springs: {structural: {stiffness: 20000}, shear: {stiffness: 20000}, bend: {stiffness: 2000}}
forces: {gravity: [0, -9.81, 0]}
pins: [{corner: top_left}, {corner: top_right}]
stepper: {method: symplectic_euler, dt: 0.0001, duration: 0.125}
reference: {method: Radau, rtol: 1.0e-10, atol: 1.0e-12}
"""


def test_radau_over_budget_falls_back_to_dop853(tmp_path):
    """The scene takes Radau ~70,000 evaluations (~30 s here); DOP853 ~9,000 (< 2 s). With a
    budget of 5 s Radau's estimate (from its first steps) is over it: DOP853 is used, named."""
    scene = tmp_path / "stiff.yaml"
    scene.write_text(STIFF)
    r = ok(cli("run", scene, "-o", tmp_path / "out", env={"FUZZYCLOTH_LIMIT_REFERENCE_SECONDS": "5"}))
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["reference"].startswith("scipy DOP853"), s["reference"]
    assert "fallback: Radau" in s["reference"] and "> budget 5 s" in s["reference"], s["reference"]
    evals = int(re.search(r"\((\d+) evaluations\)", s["reference"]).group(1))
    est = float(re.search(r"estimated \d+ s and ([0-9.e+]+) evaluations", s["reference"]).group(1))
    assert evals < 20_000 < est, s["reference"]
    assert s["error_max"] < 1e-4, r.stdout


def test_radau_estimate_tracks_its_cost():
    """The estimate from Radau's first steps is within a factor 3 of its real evaluations."""
    from fuzzycloth.plant.reference import ReferenceIntegrator
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import _model_and_state, choose_method
    scene = load_scene("stiff.yaml", ["stepper.duration=0.02"], text=STIFF)
    model, state = _model_and_state(scene)
    c = choose_method(scene, model, state)
    assert c["method"] == "Radau" and c["estimate"]["evaluations"] > 0
    integ = ReferenceIntegrator(model, state, 0.02, method="Radau", rtol=1e-10, atol=1e-12)
    integ.positions_at(0.02)
    assert c["estimate"]["evaluations"] / 3 < integ.evaluations() < 3 * c["estimate"]["evaluations"]


# --- item 8: a blow-up is not ok (the energy criterion is built by branch verdicts) -----------
BLOWUP = """format: fuzzycloth/scene
version: 1
name: blowup
cloth: {grid: [4, 4], spacing: 1.0, mass: 0.01}
springs: {structural: {stiffness: 10000}}
initial: {displace: [{node: [1, 1], by: [0.05, 0, 0]}]}
stepper: {method: forward_euler, dt: 0.0002, steps: 100}
reference: {method: DOP853}
"""


def _blowup_outcome(tmp_path):
    scene = tmp_path / "blowup.yaml"
    scene.write_text(BLOWUP)
    r = cli("run", scene, "-o", tmp_path / "out", "--strict")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    return r, s


def test_blowup_reproducer_is_what_the_issue_says(tmp_path):
    """The reproducer itself (so the test below tests the right thing): energy 25 -> 1.2e6."""
    _, s = _blowup_outcome(tmp_path)
    rows = (tmp_path / "out" / "energy.csv").read_text().splitlines()
    head = rows[0].split(",")
    first, last = (dict(zip(head, rows[k].split(","))) for k in (1, -1))
    e0 = float(first["kinetic"]) + float(first["spring"])
    e1 = float(last["kinetic"]) + float(last["spring"])
    assert 24 < e0 < 26 and e1 > 1e6, (e0, e1)
    assert s["max_strain"] > 5 and s["error_max"] > 5


def test_blowup_is_not_ok(tmp_path):
    r, s = _blowup_outcome(tmp_path)
    assert s["outcome"] == "unstable", s["outcome_reason"]   # the energy criterion, with no NaN
    assert r.returncode != 0, "--strict must fail a run that is not ok"


# --- item 11: the study store is checked on open ---------------------------------------------
STUDY = f"""format: fuzzycloth/study
version: 1
scene: {TINY}
set: {{stepper.duration: 0.05, reference.method: none}}
axes:
  - {{key: forces.damping, values: [1, 2]}}
"""


def test_damaged_study_store(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(STUDY)
    out = tmp_path / "out"
    ok(cli("study", study, "-o", out, "--quiet", "--workers", "1"))
    db = out / "study.sqlite"
    for suffix in ("-wal", "-shm"):
        Path(str(db) + suffix).unlink(missing_ok=True)
    db.write_bytes(os.urandom(8192))
    line = refused(cli("study", study, "-o", out, "--quiet", "--workers", "1"), "study store is damaged", "--fresh",
                   located=False)
    assert line.startswith(str(db)), line
    ok(cli("study", study, "-o", out, "--quiet", "--workers", "1", "--fresh"))


def test_edited_case_is_recomputed_with_a_note(tmp_path):
    study = tmp_path / "s.yaml"
    study.write_text(STUDY)
    out = tmp_path / "out"
    ok(cli("study", study, "-o", out, "--quiet", "--workers", "1"))
    con = sqlite3.connect(out / "study.sqlite")
    (key, result), = con.execute("SELECT key, result FROM cases ORDER BY key LIMIT 1").fetchall()
    rec = json.loads(result)
    true_strain = rec["max_strain"]
    rec["max_strain"] = 123.0
    with con:
        con.execute("UPDATE cases SET result = ? WHERE key = ?", (json.dumps(rec), key))
    con.close()
    r = cli("study", study, "-o", out, "--quiet", "--workers", "1")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert "does not match its checksum" in r.stderr and "computing them again" in r.stderr, r.stderr
    assert "1 computed, 1 from the store" in r.stdout, r.stdout
    con = sqlite3.connect(out / "study.sqlite")
    (result,), = con.execute("SELECT result FROM cases WHERE key = ?", (key,)).fetchall()
    con.close()
    assert json.loads(result)["max_strain"] == true_strain


def test_store_without_signatures_is_recomputed(tmp_path):
    """A store written before signatures: its cases cannot be told from forged ones (a forger
    could blank a signature), so they are removed and computed again, with a note of how many;
    the store's signed cases are kept."""
    from fuzzycloth.study.store import Store
    db = tmp_path / "study.sqlite"
    con = sqlite3.connect(db)
    con.executescript("CREATE TABLE cases (key TEXT PRIMARY KEY, outcome TEXT NOT NULL, result TEXT NOT NULL, "
                      "scene TEXT NOT NULL, overrides TEXT NOT NULL, finished REAL NOT NULL);"
                      "CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);")
    with con:
        con.execute("INSERT INTO cases VALUES ('k1', 'ok', '{\"outcome\": \"ok\"}', 's', '[]', 0)")
    con.close()
    notes = []
    with Store(db, note=notes.append) as s:
        assert s.keys() == set() and s.recomputed == ["k1"]
        assert len(notes) == 1 and "1 case(s)" in notes[0]
        s.put("k2", {"outcome": "ok"}, "s", [])
    with Store(db, note=notes.append) as s:
        assert s.keys() == {"k2"} and len(notes) == 1


# --- found by the generated fuzzer ---------------------------------------------------------
def test_smf_with_equal_breakpoints_is_refused(tmp_path):
    """skfuzzy's smf divides by b - a: with a == b the membership is NaN at a, which skfuzzy
    accepts and the evaluator would carry into every output. check refuses it, located."""
    p = tmp_path / "smf.yaml"
    p.write_text(PARKED.replace("DEFUZZ", "centroid").replace("neg: {shape: trimf, params: [-2, -1, 1]}",
                                                              "neg: {shape: smf, params: [0, 0]}"))
    refused(cli("check", p), "smf [0, 0]", "not a number")


@pytest.mark.parametrize("variable, value, allowed", [("FUZZYCLOTH_CURVE_LOOKUP", "fast", "exact, uniform"),
                                                       ("FUZZYCLOTH_THREADS", "abc", "whole number")])
def test_a_bad_environment_setting_is_refused_like_a_bad_file(tmp_path, variable, value, allowed):
    """A bad value in an environment variable the package reads was a ValueError traceback, exit 1
    (found reading the change that added FUZZYCLOTH_CURVE_LOOKUP; FUZZYCLOTH_THREADS had the same):
    now one message located at the variable, exit 2, and the run writes nothing."""
    out = tmp_path / "run"
    r = cli("run", "paper_flag", "--set", "stepper.duration=0.02", "--set", "outputs.cloth_times=[]", "--quiet",
            "-o", out, env={variable: value})
    msg = refused(r, value, allowed, located=False)
    assert msg.startswith(f"{variable}: "), msg
    assert not out.exists() or not any(out.iterdir())
