"""The small-signal stability check of a design: its slope at the operating point against the
scene's bound (largest eigenvalue of the plant's stiffness), in `rules show --scene` and in every
tuning report."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RULES = ROOT / "rules"
FLAG = ROOT / "configs" / "paper_flag.yaml"
#: rules/tuned_dt003.yaml as shipped before it was regenerated (trial 140 of claim_dt003)
OLD_DT003 = ROOT / "tests" / "outcomes" / "designs" / "tuned_dt003_trial140.yaml"


def _check(rules, *sets, loaded=False):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.tune.stability import check
    sc = load_scene(FLAG, ["reference.method=none", "outputs.plots=[]", f"stepper.controller.rules={rules}", *sets])
    return check(sc, loaded=loaded)


def test_the_dt003_tuning_is_above_the_flags_bound_though_its_stated_slope_is_below():
    """The dt 0.03 design once shipped states a slope of 0.50 (least squares over +-46 N); at the
    operating point its curve is steeper than the flag's bound at rest (omega_max dt = 2.32)."""
    c = _check(OLD_DT003, "stepper.dt=0.03")
    assert c["r_max_rest"] == pytest.approx(0.671, abs=0.002)
    assert c["r_stated"] == pytest.approx(0.50, abs=0.01)
    assert c["r_small_signal"] > 0.8 > c["r_max_rest"]
    assert c["stable_at_rest"] is False and c["stable_loaded"] is None


def test_a_design_on_the_symplectic_line_at_its_own_dt_is_stable():
    c = _check(RULES / "tuned_sanity.yaml", "stepper.dt=0.01")
    assert 0.5 < c["r_small_signal"] < 2.0 and c["r_max_rest"] > 4 and c["stable_at_rest"] is True


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_rules_show_scene_gives_the_check_at_rest_and_loaded():
    small = ["--set", "cloth.grid=[6, 6]", "--set", "probes.nodes=[]", "--set", "stepper.dt=0.03"]
    r = _cli("rules", "show", "tuned_dt003", "--scene", "hanging_cloth", *small, "--quiet")
    assert r.returncode == 0, r.stderr
    text = r.stdout.split("small-signal stability on hanging_cloth (dt 0.03 s, 6 x 6 nodes):")[1]
    assert "small-signal slope r = " in text and "at rest ω_max = " in text and "at the loaded equilibrium" in text
    r = _cli("rules", "show", "tuned_dt003", "--scene", "hanging_cloth", *small, "--quiet", "--json")
    assert r.returncode == 0, r.stderr
    st = json.loads(r.stdout)["stability"]
    assert st["r_max_loaded"] <= st["r_max_rest"] and st["stable_at_rest"] == (st["r_small_signal_max"] <= st["r_max_rest"])


def test_rules_show_set_without_a_scene_is_refused():
    r = _cli("rules", "show", "tuned_dt003", "--set", "stepper.dt=0.03", "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "give --scene SCENE" in r.stderr
