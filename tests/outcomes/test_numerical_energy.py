"""Numerical energy: drag and spring damping working the wrong way is the step's own gain, and a
cloth that moves where the reference has settled (kinetic energy at the end, jitter) is judged
against the reference."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
HANG = ROOT / "configs" / "hanging_cloth.yaml"
SMALL = ["cloth.grid=[5, 5]", "stepper.duration=0.5", "reference.method=none", "outputs.plots=[]", "probes.nodes=[]",
         "stepper.method=symplectic_euler", "stepper.controller=null"]

#: rules/tuned_across_dt.yaml as shipped when the issue measured it (trial 9; since regenerated)
OLD_ACROSS_DT = ROOT / "tests" / "outcomes" / "designs" / "tuned_across_dt_trial9.yaml"


def _scene(*sets, path=HANG, base=SMALL):
    from fuzzycloth.scene.config import load_scene
    return load_scene(path, list(base) + list(sets))


def test_the_issue_flag_run_is_unstable_through_the_cli(tmp_path):
    """The across-dt tuning on the flag at dt 0.03 for 5 s was 'ok (fair)' with drag work +33,963 J:
    now unstable, with the positive drag work reported as the step's own gain."""
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", "paper_flag", "--quiet", "-o", str(out),
                        "--set", "stepper.method=fuzzy",
                        "--set", f"stepper.controller.rules={OLD_ACROSS_DT}",
                        "--set", "stepper.dt=0.03", "--set", "stepper.duration=5", "--set", "reference.method=none",
                        "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]"],
                       cwd=ROOT, capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    e = s["energy_final"]
    assert s["outcome"] == "unstable", s["outcome_reason"]
    assert e["work_drag"] > 1e4 and e["gain_drag"] >= e["work_drag"]
    # the balance counts the gain: E - E0 - (W - gain)
    w = e["work_wind"] + e["work_drag"] + e["work_spring_damping"]
    assert e["balance"] == pytest.approx(e["total"] - e["initial_total"] - w + e["gain_drag"] + e["gain_spring_damping"],
                                         rel=1e-9)
    assert s["energy_dissipative_gain_share"] > s["thresholds"]["dissipative_gain_share"]
    assert "drag and damping put in" in r.stdout


def test_a_stable_damped_run_has_no_gain_from_drag_or_damping():
    from fuzzycloth.scene.run import run_record
    rec = run_record(_scene("springs.structural.damping=0.5"))
    assert rec.outcome.value == "ok", rec.outcome_reason
    assert rec.energy_final["work_drag"] < 0 and rec.energy_final["work_spring_damping"] < 0
    assert rec.energy_final["gain_drag"] == 0.0 and rec.energy_final["gain_spring_damping"] == 0.0
    assert rec.energy_dissipative_gain_share == 0.0


def test_positive_work_of_a_dissipative_force_is_summed_step_by_step():
    """A stepper that sends the cloth back against its velocity every other step: the drag's
    positive work in those steps is the gain, summed per step (not netted over the run)."""
    from fuzzycloth.plant import diagnostics as diag
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.monitors.energy import EnergyMonitor
    from dataclasses import replace
    from fuzzycloth.scene.run import run_monitored
    scene = _scene("initial.velocity=[0, 0, 1]", "forces.gravity=[0, 0, 0]")
    b = build(scene)
    plain = b.stepper

    def shaking(model, state, dt):
        new = plain(model, state, dt)
        if new.step % 2 == 0:     # every other step goes back the way it came, at the speed it came
            new = type(new)(x=2 * state.x - new.x, v=-new.v, f_eff=new.f_eff, t=new.t, step=new.step)
        return new
    b = replace(b, stepper=shaking)
    rec, _, _ = run_monitored(scene, b, monitors=[EnergyMonitor()])
    s, gain = b.state, 0.0
    for _ in range(scene.steps):
        n = shaking(b.model, s, scene.dt)
        w = diag.step_work(b.model, s.x, s.v, s.t, n.x - s.x)["drag"]
        gain += max(w, 0.0)
        s = n
    assert gain > 0
    assert rec.energy_final["gain_drag"] == pytest.approx(gain, rel=1e-9)
    assert rec.outcome.value == "unstable"


def _track(scene):
    from fuzzycloth.scene.reference import solve_reference
    return solve_reference(scene, np.arange(scene.steps + 1) * scene.dt, method="DOP853")


def test_kinetic_energy_above_the_references_is_unstable_and_jitter_is_measured():
    """Against its own reference the run is ok, its jitter about the reference's; against the
    reference of a heavily damped cloth (which has settled by the end) the same run keeps
    moving: unstable, however its energy balance looks."""
    from fuzzycloth.scene.run import run_record
    base = ["forces.damping=0.05", "stepper.dt=0.002", "stepper.duration=1.0"]
    scene = _scene(*base)
    rec = run_record(scene, reference=_track(scene))
    assert rec.outcome.value == "ok", rec.outcome_reason
    assert 0.8 < rec.jitter_ratio < 1.25 and rec.jitter_rms > 0
    assert rec.final_kinetic_energy == pytest.approx(rec.final_kinetic_energy_reference, rel=0.05)
    settled = _track(_scene(*base[1:], "forces.damping=20"))
    rec = run_record(scene, reference=settled)
    assert rec.outcome.value == "unstable", rec.outcome_reason
    assert "faster than the reference" in rec.outcome_reason
    assert rec.energy_gain_share < 0.5 and rec.energy_dissipative_gain_share == 0.0   # the energy alone says ok


GENERATED_BREAKER = """\
format: fuzzycloth/scene
version: 1
name: generated
cloth:
  grid: [1, 1]
  spacing: 1.0
  mass: 0.3
  axis_i: [0, 0, 1]
  axis_j: [1, 0, 0]
  heavy_nodes:
  - node: [0, 0]
    mass: 3.0
springs:
  structural: {stiffness: 180.0, damping: 0.0}
  shear: {stiffness: 180.0, damping: 0.0}
  bend: {stiffness: 180.0}
initial: {stretch: 1.0}
stepper:
  method: fuzzy
  dt: 0.0002
  steps: 1
  max_strain: 100.0
  controller: {rules: paper, input: effective_force, output: displacement, output_scale: 3.0}
reference: {method: DOP853}

"""


def test_a_reference_with_no_kinetic_energy_at_the_end_gives_no_crash(tmp_path):
    """The generated-scene fuzzer's breaker (kept as it was drawn): one free heavy node, one step of
    0.0002 s, a solved reference. The kinetic check divided by the reference's kinetic scale, 0
    here (ZeroDivisionError). A reference with no kinetic energy gives no scale to judge against:
    the run is recorded and its outcome says nothing of kinetic energy."""
    scene = tmp_path / "generated.yaml"
    scene.write_text(GENERATED_BREAKER)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", str(scene), "--quiet", "-o", str(out)],
                       capture_output=True, text=True, cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert "kinetic energy" not in (summary.get("outcome_reason") or "")
