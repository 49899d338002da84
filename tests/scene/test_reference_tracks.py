"""Reference tracks and run_case (contract 2 of the team brief)."""
import math

import numpy as np
import pytest

SMALL = """\
format: fuzzycloth/scene
version: 1
name: small
cloth: {grid: [5, 4], spacing: 0.1, mass: 0.3}
springs: {structural: {stiffness: 180}, shear: {stiffness: 180}}
forces: {gravity: [0, -9.81, 0], damping: 1.0, wind: {force: [1.0, 0, 0.2]}}
pins: [{corner: top_left}, {corner: top_right}]
stepper: {method: symplectic_euler, dt: 0.004, duration: 0.4}
reference: {method: DOP853}
"""

CONTRACT_KEYS = {"outcome", "outcome_reason", "failure", "steps", "steps_requested", "dt", "sim_time", "ms_per_step",
                 "cpu_s", "cpu_s_per_sim_s", "max_strain", "final_kinetic_energy", "free_components",
                 "no_fire_components", "clipped_components", "frozen_components", "saturated_share", "error_rms",
                 "error_final", "error_max", "reference", "energy_final"}


@pytest.fixture
def cfg(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL, encoding="utf-8")
    return p


def test_comparison_times(cfg):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import MAX_ERROR_FRAMES, comparison_times
    s = load_scene(cfg)
    t = comparison_times(s)
    np.testing.assert_allclose(t, np.arange(101) * 0.004)
    long = load_scene(cfg, ["stepper.duration=40"])
    t = comparison_times(long)
    assert len(t) == MAX_ERROR_FRAMES and t[0] == 0 and t[-1] == pytest.approx(40.0, rel=1e-12)
    k = t / long.dt
    np.testing.assert_allclose(k, np.round(k), atol=1e-6)          # every one a step time


def test_run_case_contract_and_passed_track_equals_own(cfg, tmp_path):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import ReferenceTrack, comparison_times, solve_reference
    from fuzzycloth.scene.run import run_case
    s = load_scene(cfg)
    own = run_case(s)
    assert CONTRACT_KEYS <= set(own)
    assert own["outcome"] == "ok" and own["failure"] is None and own["steps"] == 100
    assert "DOP853" in own["reference"]
    track = solve_reference(s, comparison_times(s))
    assert track.positions.shape == (101, 20, 3) and track.method == "DOP853"
    passed = run_case(s, reference=track)
    for key in ("error_rms", "error_final", "error_max"):
        assert passed[key] == pytest.approx(own[key], rel=1e-9, abs=1e-15), key
    # saved and loaded: identical errors
    track.save(tmp_path / "track")
    loaded = ReferenceTrack.load(tmp_path / "track")
    np.testing.assert_array_equal(loaded.positions, track.positions)
    again = run_case(s, reference=loaded)
    for key in ("error_rms", "error_final", "error_max"):
        assert again[key] == passed[key], key
    assert loaded.description == track.description


def test_track_at_union_of_times_serves_two_dts(cfg):
    """One track solved at the union of two cases' comparison times serves both."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import comparison_times, solve_reference
    from fuzzycloth.scene.run import run_case
    a, b = load_scene(cfg), load_scene(cfg, ["stepper.dt=0.002"])
    times = np.unique(np.round(np.concatenate([comparison_times(a), comparison_times(b)]), 12))
    track = solve_reference(a, times)
    for s in (a, b):
        shared, own = run_case(s, reference=track), run_case(s)
        assert shared["error_compared_times"] == own["error_compared_times"] == s.steps + 1
        assert shared["error_rms"] == pytest.approx(own["error_rms"], rel=1e-7)


def test_symplectic_error_falls_with_dt_order_one(cfg):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import comparison_times, solve_reference
    from fuzzycloth.scene.run import run_case
    base = load_scene(cfg)
    track = solve_reference(base, comparison_times(base))      # dt = 0.004 step times are all dt/2 and dt/4 ones too
    errs = [run_case(load_scene(cfg, [f"stepper.dt={dt}"]), reference=track)["error_final"]
            for dt in (0.004, 0.002, 0.001)]
    orders = [math.log2(errs[0] / errs[1]), math.log2(errs[1] / errs[2])]
    assert all(0.8 < o < 1.2 for o in orders), (errs, orders)


def test_reference_integrator_matches_solve_ivp(cfg):
    from fuzzycloth.plant import reference_solution
    from fuzzycloth.plant.reference import ReferenceIntegrator
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    b = build(load_scene(cfg, ["pins.1.release_at=0.1"]))
    times = np.linspace(0, 0.4, 41)
    sol = reference_solution(b.model, b.state, times)
    integ = ReferenceIntegrator(b.model, b.state, 0.4)
    got = np.array([integ.positions_at(t) for t in times])
    np.testing.assert_allclose(got, sol.positions, rtol=0, atol=1e-8)
    with pytest.raises(ValueError):
        integ.positions_at(0.2)


def test_fallback_named_when_dop853_too_slow(cfg, monkeypatch):
    from fuzzycloth.scene import reference as R
    from fuzzycloth.scene.config import load_scene
    s = load_scene(cfg, ["stepper.duration=0.1"])
    monkeypatch.setattr(R, "REFERENCE_BUDGET_S", 0.0)
    track = R.solve_reference(s, R.comparison_times(s))
    assert "fallback: DOP853 at rtol=1e-10 estimated" in track.description
    assert f"DOP853 rtol={R.FALLBACK_RTOL:g}" in track.description and "still over budget" in track.description
    monkeypatch.setattr(R, "REFERENCE_BUDGET_S", 1e9)
    exact = R.solve_reference(s, R.comparison_times(s))
    assert "fallback" not in exact.description and exact.info["estimate"]["evaluations"] > 0
    np.testing.assert_allclose(track.positions, exact.positions, rtol=0, atol=1e-6)
    radau = R.solve_reference(s, R.comparison_times(s), method="Radau")       # asked for by name
    assert radau.method == "Radau"
    np.testing.assert_allclose(radau.positions, exact.positions, rtol=0, atol=1e-6)


def test_cost_estimate_is_not_below_the_real_count(cfg):
    """The evaluation count estimated before a DOP853 solve is not an underestimate."""
    from fuzzycloth.scene import reference as R
    from fuzzycloth.scene.config import load_scene
    for over in ([], ["springs.structural.stiffness=5000"], ["forces.damping=0"]):
        s = load_scene(cfg, over)
        track = R.solve_reference(s, R.comparison_times(s))
        est = track.info["estimate"]["evaluations"]
        assert track.info["evaluations"] <= est < 4 * track.info["evaluations"], (over, est, track.info)


def test_stability_want(cfg):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_case
    r = run_case(load_scene(cfg, ["reference.method=none"]), want=("stability",))
    assert r["error_rms"] is None and r["reference"] is None
    assert r["omega_max_rest"] > 0 and r["omega_max_deformed"] > 0


def test_reference_progress_on_stderr_unless_quiet(cfg, capsys):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import comparison_times, solve_reference
    s = load_scene(cfg)
    solve_reference(s, comparison_times(s), progress=False)
    assert capsys.readouterr().err == ""
    solve_reference(s, comparison_times(s), progress=True)
    err = capsys.readouterr().err
    assert "reference small" in err and "sim s" in err


def test_reference_starts_where_the_scene_starts(cfg):
    """A cloth thrown at speed and started stretched: run and reference share the initial state,
    so the error still falls as O(dt) (a reference from rest would leave an O(1) error)."""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import comparison_times, solve_reference
    from fuzzycloth.scene.run import run_case
    over = ["initial.velocity=[2.0, 1.0, 0.5]", "initial.stretch=1.5", "stepper.duration=0.2"]
    base = load_scene(cfg, over)
    track = solve_reference(base, comparison_times(base))
    np.testing.assert_allclose(track.positions[1] - track.positions[0], 0.004 * np.array([2.0, 1.0, 0.5]) *
                               ~np.isin(np.arange(20), [0, 3])[:, None], atol=2e-3)
    errs = [run_case(load_scene(cfg, over + [f"stepper.dt={dt}"]), reference=track)["error_final"]
            for dt in (0.004, 0.002)]
    assert 1.7 < errs[0] / errs[1] < 2.3, errs
