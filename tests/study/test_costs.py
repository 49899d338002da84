"""Honest cost (#12 item 4): each case's stepper timed alone after the study ran, its spread stored,
and a Pareto front that does not choose between runs whose costs are equal within that spread."""
import sqlite3

import pytest

from fuzzycloth.study.executors import run_study
from fuzzycloth.study.report import pareto
from fuzzycloth.study.spec import load_study

from study_helpers import DATA, write_study


def test_costs_within_the_noise_are_equal_on_the_front():
    # (cost, error): b costs 4 % more than a, with 5 % noise: the same cost; their errors agree to 3e-9
    a, b = (1.00, 0.0100000000), (1.04, 0.0100000000003)
    assert sorted(pareto([a, b], [0.05, 0.05])) == [0, 1]       # both stay: no choice on timing noise
    assert pareto([a, b], [0.01, 0.01]) == [0]                  # 4 % beyond 1 % noise: b is dominated
    c = (1.02, 0.005)                                           # as cheap within the noise, more accurate
    assert pareto([a, b, c], [0.05] * 3) == [2]
    d = (0.5, 0.02)                                             # cheaper beyond any noise, less accurate
    assert pareto([a, b, c, d], [0.05] * 4) == [3, 2]
    assert pareto([a, b, c, d]) == [3, 0, 2]                     # no noise: a is cheaper than c, b than nothing


def test_every_case_that_ran_gets_a_quiet_pass_cost_and_a_resume_does_not_retime(tmp_path):
    study = load_study(write_study(tmp_path, """
axes:
  - {key: stepper.dt, values: [0.01, 0.02]}
  - name: method
    variants:
      - {label: se, set: {stepper.method: symplectic_euler}}
      - {label: linear, set: {stepper.method: linear}}
      - {label: refused, set: {stepper.dt: -1}}
"""))
    out = run_study(study, tmp_path / "out", workers=2, progress=False)
    ran = [r for r in out.rows if r["outcome"] != "failed"]
    assert len(ran) == 4 and len(out.rows) == 6
    for r in ran:
        assert r["cost_s_per_sim_s"] > 0 and r["cost_s_per_sim_s"] == pytest.approx(r["cost_s_per_step"] / r["dt"], rel=1e-12)
        assert r["cost_spread"] >= 0 and 1 <= r["cost_steps"] <= r["steps"] and r["cost_repeats"] == 7
    assert all("cost_s_per_sim_s" not in r for r in out.rows if r["outcome"] == "failed")
    con = sqlite3.connect(tmp_path / "out" / "study.sqlite")
    before = dict(con.execute("SELECT key, cost FROM costs"))
    con.close()
    assert len(before) == 4
    again = run_study(study, tmp_path / "out", workers=1, progress=False)
    assert again.ran == 0 and again.cost_seconds < out.cost_seconds + 5
    con = sqlite3.connect(tmp_path / "out" / "study.sqlite")
    assert dict(con.execute("SELECT key, cost FROM costs")) == before   # stored costs are kept, not retimed
    con.close()


def test_the_quiet_pass_times_a_reference_step_beside_the_case_and_gives_their_ratio():
    """Each case's cost comes with a symplectic Euler step on the same model timed interleaved
    with it; the reference restarts when it diverges, so a stepper stable past its limit is timed too."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.study.cases import CaseJob, time_case
    for method, dt in (("symplectic_euler", 0.01), ("implicit_euler", 0.2)):   # 0.2: symplectic Euler diverges
        scene = load_scene(DATA / "tiny.yaml", [f"stepper.method={method}", f"stepper.dt={dt}", "stepper.duration=2"])
        c = time_case(CaseJob(scene), 10, repeats=2, budget_s=0.002)
        assert c["cost_ref_s_per_step"] > 0 and c["cost_s_per_step"] > 0
        assert c["cost_ratio"] == pytest.approx(c["cost_s_per_step"] / c["cost_ref_s_per_step"], rel=1e-12)
