"""Outcomes (ok / diverged / frozen / saturated), energy terms and their balance, runs whose memory
does not grow with their length, and diverged runs reported consistently (through the real CLI)."""
import csv
import json
import os
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
NO_PICTURES = ["--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]"]


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=900, env={**os.environ, "PYTHONPATH": str(ROOT)})


def _csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, k] for k, name in enumerate(rows[0])}


HANG = """\
format: fuzzycloth/scene
version: 1
name: hang
cloth: {grid: [4, 4], spacing: 0.1, mass: 0.1}
springs: {structural: {stiffness: 200}, shear: {stiffness: 200}}
forces: {gravity: [0, -9.81, 0]DRAG}
pins: [{corner: top_left}, {corner: top_right}]
stepper: {method: symplectic_euler, dt: 0.002, duration: 2.0}
probes: {nodes: [[3, 3]], quantities: [position]}
"""


def _hang(tmp_path, drag=None, dt=0.002):
    from fuzzycloth.scene.config import load_scene
    p = tmp_path / f"hang{drag}.yaml"
    p.write_text(HANG.replace("DRAG", f", damping: {drag}" if drag else ""), encoding="utf-8")
    return load_scene(p, [f"stepper.dt={dt}"])


# ---------------------------------------------------------------------------------------------
# energy
# ---------------------------------------------------------------------------------------------

def test_undamped_symplectic_energy_balance_is_bounded(tmp_path):
    """No damping, no wind: W = 0, and symplectic Euler's energy error oscillates without drift,
    with an amplitude O(dt)."""
    from fuzzycloth.scene.run import simulate
    amp = []
    for dt in (0.002, 0.001):
        r = simulate(_hang(tmp_path, dt=dt), progress=False)
        e = r.energy
        assert np.all(e["work_drag"] == 0) and np.all(e["work_wind"] == 0)
        swing = np.ptp(e["gravity"])                 # the energy that moves between the terms
        b = np.abs(e["balance"])
        q = len(b) // 4
        assert b.max() < 0.05 * swing
        assert b[-q:].max() < 1.5 * b[:q].max()      # bounded: no growth over the run
        amp.append(b.max())
    assert 1.6 < amp[0] / amp[1] < 2.5               # O(dt)


def test_drag_work_is_negative_and_matches_the_energy_drop(tmp_path):
    from fuzzycloth.scene.run import simulate
    rel = []
    for dt in (0.002, 0.001):
        r = simulate(_hang(tmp_path, drag=0.5, dt=dt), progress=False)
        e = r.energy
        total = e["kinetic"] + e["spring"] + e["gravity"]
        w = e["work_drag"][-1]
        assert w < 0 and np.all(np.diff(e["work_drag"]) <= 0)
        np.testing.assert_allclose(e["balance"], total - total[0] - e["work_drag"], rtol=1e-9, atol=1e-12)
        rel.append(np.abs(e["balance"]).max() / abs(w))
    assert rel[0] < 0.05
    assert rel[0] / rel[1] > 1.6                     # the mismatch falls with dt, at least as O(dt)


def test_energy_csv_and_summary_agree(tmp_path):
    p = tmp_path / "hang.yaml"
    p.write_text(HANG.replace("DRAG", ", damping: 0.5, wind: {force: [0.2, 0, 0]}"), encoding="utf-8")
    out = tmp_path / "out"
    r = _cli("run", p, "-o", out, "--quiet", "--set", "stepper.duration=0.2")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    e = _csv(out / "energy.csv")
    assert len(e["step"]) == 101
    for key in ("kinetic", "spring", "gravity", "work_wind", "work_drag", "balance"):
        assert e[key][-1] == pytest.approx(s["energy_final"][key], rel=1e-8, abs=1e-12), key
    assert s["energy_final"]["work_wind"] > 0 > s["energy_final"]["work_drag"]
    assert "balance (E - E0 - W)" in r.stdout


# ---------------------------------------------------------------------------------------------
# outcomes
# ---------------------------------------------------------------------------------------------

def test_verdict_precedence():
    """diverged, then unstable (energy the cloth was never given outranks what else a run did:
    a run that saturated its rule base while gaining energy is unstable), frozen, saturated,
    wrong_speed; every reason for the winning outcome is kept, the others are named once."""
    from fuzzycloth.scene import outcome as O
    from fuzzycloth.scene.record import Outcome as E
    fail = {"step": 3, "time": 0.03, "reason": "non-finite"}
    assert O.verdict(fail, [(E.FROZEN, "x")], [])[0] == "diverged"
    assert O.verdict(None, [(E.FROZEN, "f"), (E.UNSTABLE, "u")], [])[0] == "unstable"
    assert O.verdict(None, [(E.SATURATED, "s"), (E.UNSTABLE, "u")], [])[0] == "unstable"
    assert O.verdict(None, [(E.WRONG_SPEED, "w"), (E.SATURATED, "s")], [])[0] == "saturated"
    assert O.verdict(None, [(E.WRONG_SPEED, "w"), (E.FROZEN, "f")], [])[0] == "frozen"
    out, why = O.verdict(None, [(E.SATURATED, "s"), (E.UNSTABLE, "energy"), (E.UNSTABLE, "kinetic"),
                                (E.WRONG_SPEED, "w"), (E.SATURATED, "s2")], [])
    assert out == "unstable" and why == "energy; and kinetic; also saturated, wrong_speed"
    assert O.verdict(None, [], ["a", "b"]) == ("ok", "a; b (below the thresholds)")
    assert O.still_steps_needed(0.01) == 50 and O.still_steps_needed(0.05) == O.FROZEN_STILL_STEPS


@pytest.mark.parametrize("dt, label", [(0.01, None), (0.1, "slow"), (0.001, "fast")])
def test_a_fuzzy_step_at_the_wrong_speed_for_its_dt_is_wrong_speed(dt, label):
    """The paper's rule base has no dt in it: calibrated for dt = 0.01, at dt = 0.1 it moves the
    cloth at sqrt(gain / (dt^2/m)) ~ 0.1x real speed, at dt = 0.001 at ~10x. Both are
    'wrong_speed' (was: 'slowed' for the first, 'ok' for the second), with the factor."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_case
    scene = load_scene(FLAG, [f"stepper.dt={dt}", "stepper.duration=0.3", "reference.method=none",
                              "outputs.plots=[]", "outputs.cloth_times=[]", "forces.wind.force=[0.2,0,0]"])
    r = run_case(scene)
    if label:
        assert r["outcome"] == "wrong_speed" and label in r["outcome_reason"]
        assert r["time_scale"] == pytest.approx(0.01 / dt, rel=0.05)    # the gain is that of dt = 0.01
        assert r["wrong_speed_nodes"] == 18 * 16 - 2
    else:
        assert r["outcome"] != "wrong_speed" and r["time_scale"] == pytest.approx(1.0, rel=0.05)


def test_frozen_fuzzy_run_is_reported_and_strict_fails(tmp_path):
    base = ["run", FLAG, "--quiet", "--set", "forces.wind.force=[200,0,10]", "--set", "stepper.duration=2",
            "--set", "reference.method=none", *NO_PICTURES]
    r = _cli(*base, "-o", tmp_path / "a")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["outcome"] == "frozen" and s["failure"] is None
    assert s["frozen_components"] >= s["thresholds"]["frozen_share"] * s["free_components"]
    assert s["no_fire_components"] > 0 and s["clipped_components"] > 0
    assert s["free_components"] == 3 * (18 * 16 - 2)
    assert f"{s['frozen_components']} frozen of {s['free_components']} free" in r.stdout
    assert "outcome               frozen" in r.stdout
    strict = _cli(*base, "-o", tmp_path / "b", "--strict")
    assert strict.returncode == 1 and "not ok" in strict.stderr
    ok = _cli("run", FLAG, "--quiet", "--set", "stepper.duration=0.2", "--set", "reference.method=none",
              *NO_PICTURES, "-o", tmp_path / "c", "--strict")
    assert ok.returncode == 0 and "outcome               ok" in ok.stdout


def test_saturated_share_equals_a_plain_count(tmp_path):
    """The share of (free component, step) inputs beyond the operating range, counted by hand from
    every node's effective force."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import simulate
    nodes = [[i, j] for i in range(18) for j in range(16)]
    scene = load_scene(FLAG, ["stepper.duration=0.5", "reference.method=none", "outputs.plots=[]",
                              "outputs.cloth_times=[]", "probes.quantities=[effective_force]",
                              f"probes.nodes={json.dumps(nodes)}", "forces.wind.force=[6,0,1]"])
    r = simulate(scene, progress=False)
    f = r.probes["effective_force"][1:]                      # the observation of each step
    free = ~r.built.model.pinned_mask(0.0)
    share = float(np.mean(np.abs(f[:, free]) > 27))
    assert 0 < share < 1
    assert r.info["saturated_share"] == pytest.approx(share, rel=1e-12)
    assert r.info["outcome"] == ("saturated" if share >= 0.10 and r.info["outcome"] != "frozen" else r.info["outcome"])


def test_non_fuzzy_run_has_no_rule_counts(tmp_path):
    from fuzzycloth.scene.run import run_case
    r = run_case(_hang(tmp_path))
    assert r["no_fire_components"] is None and r["clipped_components"] is None and r["saturated_share"] is None
    assert r["frozen_components"] == 0 and r["outcome"] == "ok" and r["free_components"] == 3 * 14


# ---------------------------------------------------------------------------------------------
# memory
# ---------------------------------------------------------------------------------------------

def test_run_case_memory_does_not_grow_with_steps(tmp_path):
    """Peak traced allocation of run_case at 200 and 800 steps differs by far less than the 600
    frames a frame-keeping run would hold (numpy reports its buffers to tracemalloc)."""
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.run import run_case
    from fuzzycloth.scene.config import load_scene
    p = tmp_path / "big.yaml"
    p.write_text(HANG.replace("grid: [4, 4]", "grid: [20, 20]").replace("DRAG", ", damping: 0.5"), encoding="utf-8")
    peaks = []
    for steps in (200, 800):
        s = load_scene(p, [f"stepper.steps={steps}", "stepper.duration=null", "reference.method=DOP853"])
        b = build(s)
        tracemalloc.start()
        run_case(s, built=b)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    frame = 20 * 20 * 3 * 8
    assert peaks[1] - peaks[0] < 0.05 * 600 * frame, peaks


# ---------------------------------------------------------------------------------------------
# diverged runs
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fe_diverged(tmp_path_factory):
    out = tmp_path_factory.mktemp("fe")
    r = _cli("run", FLAG, "-o", out, "--quiet", "--set", "stepper.method=forward_euler", "--set", "stepper.dt=0.02",
             "--set", "stepper.controller=null")
    assert r.returncode == 0, r.stderr
    return out, r, json.loads((out / "summary.json").read_text())


def test_diverged_last_row_is_the_failing_state(fe_diverged):
    out, r, s = fe_diverged
    f = s["failure"]
    assert s["outcome"] == "diverged" and f["step"] == 23
    p = _csv(out / "probes.csv")
    assert p["step"][-1] == f["step"] and p["failed"][-1] == 1 and not p["failed"][:-1].any()
    assert p["time"][-1] == pytest.approx(f["time"])
    # the strain plot draws this column: its top is the summary's max strain
    assert p["max_strain"].max() == pytest.approx(s["max_strain"], rel=1e-9)
    assert p["max_strain"][-1] > 5.0
    e = _csv(out / "energy.csv")
    assert e["step"][-1] == f["step"] and e["kinetic"][-1] == pytest.approx(s["final_kinetic_energy"], rel=1e-8)


def test_diverged_cloth_panels_distinct_and_error_up_to_failure(fe_diverged):
    out, r, s = fe_diverged
    panels = s["cloth_panels"]
    assert len(set(panels)) == len(panels) >= 2
    assert panels[-1] == pytest.approx(s["failure"]["time"])
    assert (out / "cloth.png").is_file()
    assert s["error_rms"] is not None and s["error_final_time"] == pytest.approx(s["failure"]["time"])
    assert "DOP853" in s["reference"] and "up to t = 0.46" in s["reference"]


def test_huge_wind_reports_real_energy_and_error(tmp_path):
    out = tmp_path / "o"
    r = _cli("run", FLAG, "-o", out, "--quiet", "--set", "stepper.method=symplectic_euler",
             "--set", "forces.wind.force=[1e6,0,0]", "--set", "stepper.controller=null")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["outcome"] == "diverged" and s["failure"]["step"] == 1
    # the failing step's state: every free node moved by F dt^2 / m in one step
    v = 1e6 * 0.01 / 0.3
    assert s["final_kinetic_energy"] == pytest.approx(0.5 * 0.3 * v * v * 286, rel=0.01)
    assert s["error"] is not None and s["error_rms"] > 0 and "DOP853" in s["reference"]
    assert "reference: none" not in r.stdout


def test_animate_shows_progress_unless_quiet(tmp_path):
    p = tmp_path / "hang.yaml"
    p.write_text(HANG.replace("DRAG", ""), encoding="utf-8")
    loud = _cli("run", p, "-o", tmp_path / "a", "--animate", "--set", "stepper.duration=0.1")
    quiet = _cli("run", p, "-o", tmp_path / "b", "--animate", "--quiet", "--set", "stepper.duration=0.1")
    assert loud.returncode == 0 and quiet.returncode == 0, loud.stderr + quiet.stderr
    assert "cloth.gif" in loud.stderr and "frame" in loud.stderr
    assert quiet.stderr == ""
    from PIL import Image
    with Image.open(tmp_path / "b" / "cloth.gif") as im:
        assert im.n_frames == 51          # steps 0..50, every one of them a frame (fewer steps than 80)
    assert not list(tmp_path.glob("b/.*"))  # no temporary files left beside the outputs


def test_record_every_keeps_summary_peak_and_error_on_every_step(tmp_path):
    """Rows every 7 steps; the error is still measured at every step and the peak strain over all."""
    from fuzzycloth.scene.run import run_case
    p = tmp_path / "hang.yaml"
    p.write_text(HANG.replace("DRAG", "") + "reference: {method: DOP853}\noutputs: {record_every: 7, plots: [strain]}\n",
                 encoding="utf-8")
    out = tmp_path / "o"
    r = _cli("run", p, "-o", out, "--quiet", "--set", "stepper.duration=0.1")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    rows = _csv(out / "probes.csv")
    assert list(rows["step"]) == list(range(0, 50, 7)) + [50]
    assert s["error_compared_times"] == 51 and s["max_strain"] >= rows["max_strain"].max() * (1 - 1e-9)
    from fuzzycloth.scene.config import load_scene
    assert run_case(load_scene(p, ["stepper.duration=0.1"]))["error_rms"] == pytest.approx(s["error_rms"], rel=1e-9)
