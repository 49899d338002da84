"""`fuzzycloth run`: what a run writes, and that a diverging run is a result too."""
import csv
import hashlib
import json
import re
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER_FLAG = ROOT / "configs" / "paper_flag.yaml"

SUMMARY_KEYS = {"stepper", "dt", "steps", "sim_time", "outcome", "outcome_reason", "failure", "ms_per_step", "max_strain",
                "final_kinetic_energy", "error", "files", "config_sha256", "versions"}
PNG = b"\x89PNG\r\n\x1a\n"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def _strict_json(path: Path) -> dict:
    """summary.json must be standard JSON: no NaN / Infinity tokens."""
    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token} in {path}")
    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


def _read_csv(path: Path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    assert all(len(r) == len(header) for r in body)
    data = np.array([[float(v) for v in r] for r in body]) if body else np.zeros((0, len(header)))
    return header, {name: data[:, k] for k, name in enumerate(header)}


def _columns(cols, prefix):
    return np.stack([cols[f"{prefix}_{c}"] for c in "xyz"], axis=1)


def _check_files(summary, out: Path):
    files = [Path(f) for f in summary["files"]]
    assert all(f.is_file() for f in files), [f for f in files if not f.is_file()]
    assert {f.resolve() for f in files} == {p.resolve() for p in out.iterdir()}   # nothing else, no temp files
    for f in files:
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == PNG, f
    return {f.name for f in files}


def _check_summary_types(s):
    assert SUMMARY_KEYS <= set(s), SUMMARY_KEYS - set(s)
    assert isinstance(s["stepper"], str) and s["outcome"] in ("ok", "diverged", "frozen", "saturated")
    assert isinstance(s["steps"], int) and s["steps"] >= 1
    assert s["sim_time"] == pytest.approx(s["steps"] * s["dt"], rel=1e-12)
    assert isinstance(s["ms_per_step"], float) and 0 < s["ms_per_step"] < 1e4
    for key in ("max_strain", "final_kinetic_energy"):
        if s[key] is None:      # a number past float range: only after a divergence
            assert s["outcome"] == "diverged", key
        else:
            assert isinstance(s[key], float) and 0 <= s[key] < math.inf, key
    sha = s["config_sha256"]
    assert isinstance(sha, str) and len(sha) == 64 and set(sha) <= set("0123456789abcdef")
    v = s["versions"]
    assert v["numpy"] == np.__version__ and v["fuzzycloth"] and v["python"]
    if s["failure"] is None:
        assert s["outcome"] != "diverged"
    else:
        assert s["outcome"] == "diverged"
        assert set(s["failure"]) == {"step", "time", "reason"}
    for key in ("frozen_share", "frozen_still_seconds", "frozen_still_steps", "saturated_share", "force_scale"):
        assert isinstance(s["thresholds"][key], (int, float)), key
    if s["error"] is not None:
        e = s["error"]
        assert set(e) == {"reference", "rms_position", "max_position", "final_position", "final_time"}
        assert isinstance(e["reference"], str) and e["reference"]
        assert 0 < e["rms_position"] <= e["max_position"] < math.inf


# ---------------------------------------------------------------------------
# the paper's flag, shortened
# ---------------------------------------------------------------------------

PAPER_SET = ["stepper.duration=0.3", "outputs.cloth_times=[0.1, 0.3]"]


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_run")
    args = ["run", PAPER_FLAG.relative_to(ROOT), "-o", out, "--quiet"]
    for s in PAPER_SET:
        args += ["--set", s]
    proc = _cli(*args)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_paper_run_summary(paper_run):
    out, proc = paper_run
    s = _strict_json(out / "summary.json")
    _check_summary_types(s)
    assert s["stepper"] == "fuzzy" and s["dt"] == 0.01 and s["steps"] == 30
    assert s["sim_time"] == pytest.approx(0.3)
    assert s["outcome"] == "ok" and s["failure"] is None
    assert s["final_kinetic_energy"] > 0
    assert s["error"] is not None and "DOP853" in s["error"]["reference"]
    assert s["overrides"] == PAPER_SET
    names = _check_files(s, out)
    assert names == {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png", "strain.png", "cloth.png"}
    # the table at the end names the same things
    assert "outcome               ok" in proc.stdout and "error vs reference" in proc.stdout
    assert str(out / "summary.json") in proc.stdout


def test_paper_run_probes_csv(paper_run):
    out, _ = paper_run
    s = _strict_json(out / "summary.json")
    header, cols = _read_csv(out / "probes.csv")
    expected = ["step", "time"]
    for q in ("position", "displacement", "force", "effective_force"):
        expected += [f"{q}_8_7_{c}" for c in "xyz"]
    assert header == expected + ["max_strain", "failed"]
    assert not cols["failed"].any()
    np.testing.assert_array_equal(cols["step"], np.arange(31))
    np.testing.assert_allclose(cols["time"], cols["step"] * 0.01, rtol=1e-9, atol=1e-12)
    pos = _columns(cols, "position_8_7")
    # node (8, 7) rests at origin + spacing (8 axis_i + 7 axis_j) = (8, -7, 0)
    np.testing.assert_array_equal(pos[0], [8.0, -7.0, 0.0])
    disp = _columns(cols, "displacement_8_7")
    np.testing.assert_allclose(disp[1:], np.diff(pos, axis=0), rtol=0, atol=1e-8)
    np.testing.assert_array_equal(disp[0], 0.0)
    # Eq. 9: the effective force is the running sum of the force (printed to 10 digits)
    force, f_eff = _columns(cols, "force_8_7"), _columns(cols, "effective_force_8_7")
    np.testing.assert_allclose(f_eff, np.cumsum(force, axis=0), rtol=1e-8, atol=1e-8)
    # at rest only gravity and wind act on the node: m g + wind
    np.testing.assert_allclose(force[1], [2.0, -0.3 * 9.81, 0.1], rtol=1e-9)
    # the fuzzy step never moves a component more than its output universe
    assert np.abs(disp).max() <= 0.012
    assert cols["max_strain"].max() == pytest.approx(s["max_strain"], rel=1e-9)


def test_config_sha256_follows_config_and_overrides(tmp_path):
    from fuzzycloth.scene.config import load_scene
    text = PAPER_FLAG.read_text()
    a = load_scene(PAPER_FLAG, PAPER_SET)
    b = load_scene(PAPER_FLAG, PAPER_SET)
    c = load_scene(PAPER_FLAG, PAPER_SET + ["stepper.dt=0.02"])
    text = text.replace("../rules/paper.yaml", str(ROOT / "rules" / "paper.yaml"))   # the copy lives elsewhere
    same, heavier = tmp_path / "same.yaml", tmp_path / "heavier.yaml"
    same.write_text(text)
    heavier.write_text(text.replace("mass: 0.3", "mass: 0.31"))
    d, e = load_scene(same, PAPER_SET), load_scene(heavier, PAPER_SET)
    assert a.sha256 == b.sha256
    assert len({a.sha256, c.sha256, d.sha256, e.sha256}) == 4
    assert a.sha256 != hashlib.sha256(b"").hexdigest()


# ---------------------------------------------------------------------------
# small scenes written here
# ---------------------------------------------------------------------------

SMALL = """\
format: fuzzycloth/scene
version: 1
name: small
cloth: {grid: [5, 4], spacing: 0.1, mass: 0.3}
springs: {structural: {stiffness: 180}, shear: {stiffness: 180}}
forces: {gravity: [0, -9.81, 0], damping: 1.0, wind: {force: [1.0, 0, 0.2]}}
pins: [{corner: top_left}, {corner: top_right}]
stepper: {method: symplectic_euler, dt: 0.004, duration: 0.4}
probes: {nodes: [[4, 0], [2, 1]], quantities: [position, velocity, displacement, force, effective_force]}
"""


def _write(tmp_path, text, name="scene.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_small_run_probes_consistent(tmp_path):
    cfg = _write(tmp_path, SMALL + "outputs: {plots: [probes, energy]}\n")
    out = tmp_path / "out"
    proc = _cli("run", cfg, "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    s = _strict_json(out / "summary.json")
    _check_summary_types(s)
    assert s["stepper"] == "symplectic_euler" and s["steps"] == 100 and s["error"] is None
    assert _check_files(s, out) == {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png"}
    header, cols = _read_csv(out / "probes.csv")
    assert len(header) == 2 + 5 * 2 * 3 + 2
    assert len(cols["step"]) == 101
    dt, m = 0.004, 0.3
    for node in ("4_0", "2_1"):
        v = _columns(cols, f"velocity_{node}")
        disp = _columns(cols, f"displacement_{node}")
        force = _columns(cols, f"force_{node}")
        f_eff = _columns(cols, f"effective_force_{node}")
        scale = np.abs(v).max()
        assert scale > 0.05                                            # it moved
        np.testing.assert_allclose(disp, v * dt, rtol=0, atol=1e-8 * scale * dt + 1e-12)   # x' = x + v' dt
        np.testing.assert_allclose(f_eff, m * v / dt, rtol=0, atol=1e-8 * m * scale / dt)  # f_eff = m v / dt
        # v' = v + F dt / m, with F recorded on the row of the step it drives
        np.testing.assert_allclose(np.diff(v, axis=0), force[1:] * dt / m, rtol=0, atol=1e-8 * scale)


def test_record_every_and_pinned_probe(tmp_path):
    text = (SMALL.replace("duration: 0.4", "steps: 10")
            .replace("nodes: [[4, 0], [2, 1]]", "nodes: [[0, 0]]") + "outputs: {record_every: 3}\n")
    out = tmp_path / "out"
    proc = _cli("run", _write(tmp_path, text), "-o", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    _, cols = _read_csv(out / "probes.csv")
    np.testing.assert_array_equal(cols["step"], [0, 3, 6, 9, 10])
    pos = _columns(cols, "position_0_0")                 # the pinned corner
    assert np.all(pos == pos[0]) and np.all(_columns(cols, "velocity_0_0") == 0)


def test_error_against_reference_is_first_order(tmp_path):
    """Symplectic Euler's position error against DOP853 halves with dt (global order 1)."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_scene
    cfg = _write(tmp_path, SMALL + "reference: {method: DOP853}\n")
    rms = []
    for dt in (0.004, 0.002):
        s = run_scene(load_scene(cfg, [f"stepper.dt={dt}"]), tmp_path / f"out{dt}", progress=False)
        assert s["error"] is not None and "DOP853" in s["error"]["reference"]
        rms.append(s["error"]["rms_position"])
    order = math.log2(rms[0] / rms[1])
    assert 0.85 < order < 1.15, rms


def test_animate_writes_gif(tmp_path):
    cfg = _write(tmp_path, SMALL.replace("duration: 0.4", "steps: 6"))
    out = tmp_path / "out"
    proc = _cli("run", cfg, "-o", out, "--quiet", "--animate")
    assert proc.returncode == 0, proc.stderr
    s = _strict_json(out / "summary.json")
    names = _check_files(s, out)
    assert "cloth.gif" in names
    assert (out / "cloth.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_progress_bar_unless_quiet(tmp_path):
    cfg = _write(tmp_path, SMALL.replace("duration: 0.4", "steps: 20"))
    loud = _cli("run", cfg, "-o", tmp_path / "loud")
    quiet = _cli("run", cfg, "-o", tmp_path / "quiet", "--quiet")
    assert loud.returncode == 0 and quiet.returncode == 0
    assert "step" in loud.stderr and "small" in loud.stderr     # tqdm: "small [symplectic_euler, ...] ... step"
    assert quiet.stderr == ""
    for p in (loud, quiet):
        assert "ms per step" in p.stdout and "max strain" in p.stdout


# ---------------------------------------------------------------------------
# diverging runs
# ---------------------------------------------------------------------------


def _check_diverged(out: Path, proc, dt, steps_requested):
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    s = _strict_json(out / "summary.json")
    _check_summary_types(s)
    f = s["failure"]
    assert s["outcome"] == "diverged" and f is not None
    assert isinstance(f["step"], int) and 1 <= f["step"] < steps_requested
    assert f["time"] == pytest.approx(f["step"] * dt, rel=1e-9)
    assert isinstance(f["reason"], str) and f["reason"]
    assert s["steps"] == f["step"] and s["steps_requested"] == steps_requested
    assert "DIVERGED" in proc.stdout and f["reason"] in proc.stdout
    header, cols = _read_csv(out / "probes.csv")
    if f["reason"].startswith("strain"):
        # every step is recorded, the failing one last and marked as such
        np.testing.assert_array_equal(cols["step"], np.arange(f["step"] + 1))
        np.testing.assert_array_equal(cols["failed"], np.arange(f["step"] + 1) == f["step"])
        assert s["final_step"] == f["step"]
    else:
        # a non-finite state is not recorded: the last row is the last finite state, as the summary says
        np.testing.assert_array_equal(cols["step"], np.arange(f["step"]))
        assert not cols["failed"].any() and s["final_step"] == f["step"] - 1
    _, energy = _read_csv(out / "energy.csv")
    np.testing.assert_array_equal(energy["step"], cols["step"])
    return s


def test_forward_euler_diverges_on_paper_flag_at_dt_003(tmp_path):
    out = tmp_path / "out"
    proc = _cli("run", PAPER_FLAG.relative_to(ROOT), "-o", out, "--quiet", "--set", "stepper.method=forward_euler",
                "--set", "stepper.dt=0.03", "--set", "stepper.controller=null")
    s = _check_diverged(out, proc, 0.03, round(5.0 / 0.03))
    assert "strain" in s["failure"]["reason"] and "past the limit 5" in s["failure"]["reason"]
    assert s["error"] is not None                       # measured up to the failure
    assert _check_files(s, out) == {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png",
                                    "strain.png", "cloth.png"}


def test_stiff_scene_with_huge_strain_limit_still_writes_standard_json(tmp_path):
    """Forward Euler on a stiff chain overflows; the summary must stay parseable JSON."""
    text = """\
format: fuzzycloth/scene
version: 1
cloth: {grid: [3, 3], spacing: 0.1, mass: 0.3}
springs: {structural: {stiffness: 10000}}
forces: {gravity: [0, -9.81, 0]}
pins: [{corner: top_left}]
stepper: {method: forward_euler, dt: 0.05, steps: 2000, max_strain: 1.0e+300}
probes: {nodes: [[2, 2]], quantities: [position, velocity]}
outputs: {plots: [probes, strain, energy, cloth]}
"""
    out = tmp_path / "out"
    proc = _cli("run", _write(tmp_path, text), "-o", out, "--quiet")
    s = _check_diverged(out, proc, 0.05, 2000)
    assert s["final_kinetic_energy"] is None          # it overflowed to inf: written as null
    assert re.search(r"final kinetic energy\s+inf", proc.stdout)   # ... and the table still shows it
    assert _check_files(s, out) == {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png",
                                    "strain.png", "cloth.png"}


def test_non_finite_state_is_caught_at_its_step(tmp_path):
    """A stepper that returns NaN at step 7 stops the run there, named as non-finite."""
    from fuzzycloth.plant import ClothState, symplectic_euler
    from fuzzycloth.scene.build import Built, build
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import simulate
    scene = load_scene(_write(tmp_path, SMALL))
    real = build(scene)

    def poisoned(model, state, dt):
        new = symplectic_euler(model, state, dt)
        if new.step == 7:
            x = new.x.copy()
            x[model.node(3, 2), 1] = np.nan
            return ClothState(x=x, v=new.v, f_eff=new.f_eff, t=new.t, step=new.step)
        return new

    result = simulate(scene, progress=False, built=Built(real.model, real.state, poisoned, None, "poisoned"))
    assert result.failure["step"] == 7
    assert result.failure["time"] == pytest.approx(7 * 0.004)
    assert "non-finite" in result.failure["reason"] and "(3,2)" in result.failure["reason"]
    assert np.isfinite(result.final_state.x).all() and result.final_state.step == 6
    assert len(result.step_seconds) == 7 and len(result.times) == 7
