"""Tuning files: the form (schema) and the meaning, each mistake one located message; the CLI
exits 2 without a traceback."""
import subprocess
import sys
from pathlib import Path

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.tune.spec import load_tuning

ROOT = Path(__file__).resolve().parents[2]
GOOD = f"""\
format: fuzzycloth/tune
version: 1
name: t
rules: {ROOT}/rules/paper.yaml
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 8]}}
  terms:
    - {{variable: displacement, symmetric: true}}
training:
  scene: {ROOT}/configs/paper_flag.yaml
  set: {{stepper.dt: 0.01, stepper.duration: 0.5}}
objective: {{metric: error_rms, aggregate: gmean}}
non_ok: {{penalty: 10.0}}
"""


def _load(tmp_path, text):
    p = tmp_path / "t.yaml"
    p.write_text(text)
    return load_tuning(p)


def _error(tmp_path, text) -> str:
    with pytest.raises(InputError) as e:
        _load(tmp_path, text)
    return str(e.value)


def test_good_file_loads(tmp_path):
    t = _load(tmp_path, GOOD)
    assert t.sampler == "tpe" and t.input == "effective_force" and t.output == "displacement"
    assert len(t.training.cases) == 1 and t.objectives[0].direction == "minimize"


@pytest.mark.parametrize("old,new,where,words", [
    ("variable: displacement, symmetric", "variable: displacment, symmetric", ":9:", "did you mean 'displacement'"),
    ("range: [0.5, 8]", "range: [2, 8]", ":7:", "contain 1"),
    ("metric: error_rms, aggregate: gmean", "metric: error_rms, aggregate: geomean", ":13:", "gmean"),
    ("non_ok: {penalty: 10.0}\n", "", ":13:", "non_ok: {penalty"),
    ("stepper.duration: 0.5", "stepper.duraton: 0.5", ":12:", "duration"),
    ("  set: {", "  sett: {", ":12:", "'sett' is not a key of training"),
    ("free:\n", "sampler: {name: cmaes}\nsecond: {metric: ms_per_step}\nfree:\n", ":5:", "cmaes searches one objective"),
])
def test_mistakes_are_located(tmp_path, old, new, where, words):
    msg = _error(tmp_path, GOOD.replace(old, new))
    assert f"t.yaml{where}" in msg and words in msg, msg


def test_symmetric_needs_a_symmetric_start(tmp_path):
    text = GOOD.replace("{variable: displacement, symmetric: true}",
                        "{variable: displacement, symmetric: true, terms: [PS, PM, PB]}")
    msg = _error(tmp_path, text)
    assert "t.yaml:9:" in msg and "as many breakpoints" in msg


def test_cli_exit_2_without_traceback(tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text(GOOD.replace("aggregate: gmean", "aggregate: nope"))
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "tune", str(p), "-o", str(tmp_path / "out")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "t.yaml:13:" in r.stderr
    assert not (tmp_path / "out").exists()          # nothing written for a refused file


def test_a_nan_in_both_sets_is_said_once_each():
    """NaN in training.set and in validation.set: two mistakes, two located lines (each was printed
    twice, found by a new user)."""
    text = GOOD.replace("stepper.dt: 0.01,", "stepper.dt: .nan,") + (
        f"validation:\n  scene: {ROOT}/configs/paper_flag.yaml\n  set: {{stepper.dt: .nan}}\n")
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "t.yaml"
        p.write_text(text)
        with pytest.raises(InputError) as e:
            load_tuning(p)
    lines = str(e.value).splitlines()
    assert len(lines) == 2 and all("nan is not allowed here" in ln for ln in lines), lines
    assert lines[0].split(":")[1] != lines[1].split(":")[1], lines     # two different lines of the file
