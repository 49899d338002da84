"""Symplectic Euler with two substeps per step as a tuning baseline (`symplectic_euler_x2`): a
tuning file may name it in `baselines` and in a goal's `at_most`, and the case it runs is the
scene with `stepper.substeps: 2`, whose run is, bit for bit, symplectic Euler at dt/2 seen every
second step."""
from pathlib import Path

import numpy as np

from fuzzycloth.methods import SUBSTEPS_BASELINE_LABEL, TUNE_BASELINES, baseline_overrides

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_neighbour_tuning_names_the_substep_baseline():
    from fuzzycloth.tune.spec import load_tuning
    t = load_tuning(ROOT / "configs" / "tuning" / "neighbour_dt003.yaml")
    assert SUBSTEPS_BASELINE_LABEL in t.baselines and SUBSTEPS_BASELINE_LABEL in TUNE_BASELINES
    assert any(g.get("at_most") == SUBSTEPS_BASELINE_LABEL for g in t.goals)


def test_the_substep_baseline_runs_symplectic_euler_at_half_the_step():
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import simulate
    common = ["outputs.cloth_times=null", "stepper.duration=null", "reference.method=none", "probes.nodes=[]",
              "outputs.plots=[]"]
    two = load_scene(ROOT / "configs" / "paper_flag.yaml",
                     [*common, "stepper.dt=0.03", "stepper.steps=20", *baseline_overrides(SUBSTEPS_BASELINE_LABEL)])
    half = load_scene(ROOT / "configs" / "paper_flag.yaml",
                      [*common, "stepper.dt=0.015", "stepper.steps=40", "stepper.method=symplectic_euler"])
    assert two.stepper.substeps == 2 and two.method == "symplectic_euler"
    a, b = simulate(two, progress=False).final_state, simulate(half, progress=False).final_state
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v)
    assert baseline_overrides("implicit_euler") == ("stepper.method=implicit_euler",)
