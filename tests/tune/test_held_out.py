"""Held-out judging: a validation case that is a training case is refused where the file says it;
every goal on the training cases is checked on the held-out cases too; a cost goal is judged by
costs timed side by side on the same scene, not by a baseline's few steps before it diverged."""
from pathlib import Path
from types import SimpleNamespace

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.tune import report
from fuzzycloth.tune.spec import load_tuning

ROOT = Path(__file__).resolve().parents[2]

TUNING = """\
format: fuzzycloth/tune
version: 1
name: heldout
rules: {rules}
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 2]}}
training:
  scene: {scene}
  set: {{stepper.dt: 0.03, stepper.duration: 1.0, outputs.plots: [], probes.nodes: []}}
validation:
  scene: {scene}
  set: {{stepper.dt: 0.03, stepper.duration: 1.0, outputs.plots: [], probes.nodes: []}}
  axes:
    - {{key: cloth.mass, values: [0.2, 0.3]}}
objective: {{metric: error_rms, aggregate: gmean}}
non_ok: {{penalty: 10.0}}
"""


def _write(tmp_path, text):
    p = tmp_path / "t.yaml"
    p.write_text(text.format(rules=ROOT / "rules" / "paper.yaml", scene=ROOT / "configs" / "paper_flag.yaml"),
                 encoding="utf-8")
    return p


def test_a_validation_list_with_a_training_case_is_refused_at_validation(tmp_path):
    p = _write(tmp_path, TUNING)          # mass 0.3 is the flag's own: the training case
    with pytest.raises(InputError) as e:
        load_tuning(p)
    msg = str(e.value)
    line = next(i for i, t in enumerate(p.read_text().splitlines(), 1) if t.startswith("validation:"))
    assert msg.startswith(f"{p}:{line}:1:") and "validation case (cloth.mass=0.3) is training case" in msg, msg
    # a longer run of the same flag is held out (another case): accepted
    load_tuning(_write(tmp_path, TUNING.replace("values: [0.2, 0.3]", "values: [0.2]").replace(
        "validation:\n  scene: {scene}\n  set: {{stepper.dt: 0.03, stepper.duration: 1.0",
        "validation:\n  scene: {scene}\n  set: {{stepper.dt: 0.03, stepper.duration: 2.0")))


def test_the_shipped_dt003_tuning_holds_out_long_runs_and_unseen_flags():
    t = load_tuning(ROOT / "configs" / "tuning" / "claim_dt003.yaml")
    labels = {c.labels["held_out"] for c in t.validation.cases}
    assert {"10 s", "20 s", "grid 24x24", "mass 0.2", "wind x2", "dt 0.025", "dt 0.035"} <= labels


def _case(**labels):
    return SimpleNamespace(labels=labels)


def _result(design_rows, base_rows, val_rows, val_base):
    return SimpleNamespace(training_rows={"trial 3": design_rows}, baselines={"training": {"symplectic_euler": base_rows}},
                           validation={"trial 3": val_rows, "symplectic_euler": val_base})


def test_every_training_goal_is_checked_on_the_held_out_cases_and_costs_side_by_side():
    goals = ({"name": "ok", "cases": "training", "outcome": "ok"},
             {"name": "cost at most 1.2x symplectic", "cases": "training", "metric": "ms_per_step",
              "at_most": "symplectic_euler", "factor": 1.2},
             {"name": "ok over 10 and 20 s", "cases": "validation", "where": {"held_out": ["10 s", "20 s"]},
              "outcome": "ok"})
    tuning = SimpleNamespace(goals=goals, training=SimpleNamespace(cases=[_case()]),
                             validation=SimpleNamespace(cases=[_case(held_out="10 s"), _case(held_out="20 s"),
                                                               _case(held_out="mass 0.2")]))
    ok = {"outcome": "ok", "ms_per_step": 0.9, "cost_ratio": 1.31}
    # the baseline's ms_per_step is the median of the few steps it took before diverging
    diverged = {"outcome": "diverged", "ms_per_step": 1.0}
    result = _result([ok], [diverged], [ok, ok, {"outcome": "unstable", "ms_per_step": 0.9, "cost_ratio": 1.2}],
                     [diverged] * 3)
    got = {g["text"]: g for g in report.check_goals(tuning, result, SimpleNamespace(number=3))}
    assert list(got) == ["ok", "ok — on the held-out cases", "cost at most 1.2x symplectic",
                         "cost at most 1.2x symplectic — on the held-out cases", "ok over 10 and 20 s"]
    assert got["ok"]["met"] and not got["ok — on the held-out cases"]["met"]
    assert "2 of 3 ok (not ok: unstable)" == got["ok — on the held-out cases"]["detail"]
    cost = got["cost at most 1.2x symplectic"]
    assert not cost["met"] and "side by side" in cost["detail"] and "x1.31" in cost["detail"], cost  # not x0.9
    assert got["ok over 10 and 20 s"]["met"] and got["ok over 10 and 20 s"]["detail"] == "2 of 2 ok"


def test_a_goal_the_file_already_asks_on_the_held_out_cases_is_not_checked_twice():
    goals = ({"name": "ok", "cases": "training", "outcome": "ok"},
             {"name": "ok held out", "cases": "validation", "outcome": "ok"})
    tuning = SimpleNamespace(goals=goals, training=SimpleNamespace(cases=[_case()]),
                             validation=SimpleNamespace(cases=[_case(held_out="10 s")]))
    ok = {"outcome": "ok"}
    got = [g["text"] for g in report.check_goals(tuning, _result([ok], [ok], [ok], [ok]), SimpleNamespace(number=3))]
    assert got == ["ok", "ok held out"]
