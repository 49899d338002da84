"""stepper.substeps: k plant steps of dt / k per step of dt. The same arithmetic as a run at
dt / k (bit for bit), first order in the substep, refused (located, exit 2) where it does not
apply."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
HANG = ROOT / "configs" / "hanging_cloth.yaml"
BASE = ["cloth.grid=[5, 5]", "stepper.duration=0.4", "outputs.plots=[]", "probes.nodes=[]",
        "stepper.controller=null", "reference.method=none"]


def _scene(*sets):
    from fuzzycloth.scene.config import load_scene
    return load_scene(HANG, BASE + list(sets))


@pytest.mark.parametrize("method", ["symplectic_euler", "forward_euler", "implicit_euler"])
@pytest.mark.parametrize("k", [2, 3])
def test_k_substeps_at_dt_are_one_step_at_dt_over_k_bit_for_bit(method, k):
    from fuzzycloth.scene.run import simulate
    dt = 0.01
    pins = "pins=[{corner: top_left}, {corner: top_right, release_at: 0.2}]"   # a release inside a step of dt
    a = simulate(_scene(f"stepper.method={method}", f"stepper.dt={dt!r}", f"stepper.substeps={k}", pins),
                 progress=False)
    b = simulate(_scene(f"stepper.method={method}", f"stepper.dt={dt / k!r}", pins), progress=False)
    assert a.final_state.step * k == b.final_state.step
    np.testing.assert_array_equal(a.final_state.x, b.final_state.x)
    np.testing.assert_array_equal(a.final_state.v, b.final_state.v)
    np.testing.assert_array_equal(a.positions, b.positions[::k])       # every recorded frame, not only the end
    assert a.info["outcome"] == "ok" and "substeps" in a.info["method_label"]


def test_substeps_are_first_order_in_the_substep():
    """Symplectic Euler's position error is O(dt): k substeps at a fixed dt divide it by about k."""
    from fuzzycloth.scene.reference import solve_reference
    from fuzzycloth.scene.run import run_record
    base = _scene("stepper.method=symplectic_euler", "stepper.dt=0.01")
    track = solve_reference(base, np.arange(base.steps + 1) * base.dt, method="DOP853")
    err = [run_record(_scene("stepper.method=symplectic_euler", "stepper.dt=0.01", f"stepper.substeps={k}"),
                      reference=track).error_rms for k in (1, 2, 4)]
    assert err[0] > err[1] > err[2] > 0
    for coarse, fine in zip(err, err[1:]):
        assert 1.7 < coarse / fine < 2.3, err


def _run(out, *sets):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", "run", str(HANG), "--quiet", "-o", str(out),
                           *[a for s in sets for a in ("--set", s)]], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("value, says", [("0", "must be >= 1, got 0"), ("2.5", "must be a whole number"),
                                         ("true", "must be a whole number")])
def test_a_bad_substep_count_is_one_located_message(tmp_path, value, says):
    r = _run(tmp_path / "o", "stepper.method=symplectic_euler", f"stepper.substeps={value}")
    assert r.returncode == 2 and "Traceback" not in r.stderr and not (tmp_path / "o").exists()
    assert r.stderr.startswith(f"--set stepper.substeps={value}:") and says in r.stderr, r.stderr


def test_substeps_are_refused_for_a_controlled_step(tmp_path):
    cfg = tmp_path / "s.yaml"
    text = HANG.read_text(encoding="utf-8").replace("  dt:", "  substeps: 2\n  dt:", 1)
    cfg.write_text(text, encoding="utf-8")
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", str(cfg), "--quiet", "-o", str(tmp_path / "o")],
                       cwd=ROOT, capture_output=True, text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    line = next(i for i, t in enumerate(text.splitlines(), 1) if "substeps" in t)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith(f"{cfg}:{line}:") and "takes one step per dt" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()
