"""Each monitor alone, the compiled measurements against their numpy twins, the engine's block
stepping hook, and the physics the outcomes rest on (linear = symplectic Euler per node)."""
from pathlib import Path

import numpy as np
import pytest

from .cases import PLUCK

ROOT = Path(__file__).resolve().parents[2]
HANG = ROOT / "configs" / "hanging_cloth.yaml"
SMALL = ["cloth.grid=[5, 5]", "stepper.duration=0.3", "reference.method=none", "outputs.plots=[]", "probes.nodes=[]"]


def _scene(extra=(), path=HANG):
    from fuzzycloth.scene.config import load_scene
    return load_scene(path, SMALL + list(extra) if path == HANG else list(extra))


def _pluck(tmp_path, *sets):
    from fuzzycloth.scene.config import load_scene
    p = tmp_path / "pluck.yaml"
    p.write_text(PLUCK, encoding="utf-8")
    return load_scene(p, list(sets))


# -- compiled measurements = numpy twins ----------------------------------------------------------

def test_compiled_measurements_equal_their_numpy_twins():
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.scene.monitors import measure as M
    if not K.HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(1)
    n, s = 50, 120
    x0, x1, v0, v1, f0, f1 = (rng.normal(size=(n, 3)) for _ in range(6))
    x1[3, 1] = x0[3, 1]                          # one still component
    f1[7] = f0[7]                                # and one without force
    si, sj = rng.integers(0, n, s), rng.integers(0, n, s)
    sj[si == sj] = (sj[si == sj] + 1) % n
    L0, k, mass, g = rng.uniform(0.5, 1.5, s), rng.uniform(1, 10, s), rng.uniform(0.1, 1, n), np.array([0, -9.8, 0.3])
    a, b = M._spring_pass(x1, si, sj, L0, k), M.spring_pass_numpy(x1, si, sj, L0, k)
    assert a[1] == b[1] and a[0] == pytest.approx(b[0], rel=1e-14) and a[2] == pytest.approx(b[2], rel=1e-12)
    bad, sdx, vdx, ke, pe = M._node_pass(x0, x1, v0, v1, mass, g)
    rb, rs, rv, rk, rp = M.node_pass_numpy(x0, x1, v0, v1, mass, g)
    assert bad == rb == -1
    np.testing.assert_allclose(sdx, rs, rtol=1e-12)
    assert (vdx, ke, pe) == pytest.approx((rv, rk, rp), rel=1e-12)
    x1[9, 2] = np.nan
    assert M._node_pass(x0, x1, v0, v1, mass, g)[0] == M.node_pass_numpy(x0, x1, v0, v1, mass, g)[0] == 9
    x1[9, 2] = 0.0
    st, lg = np.zeros((n, 3), np.int32), np.zeros((n, 3), np.int32)
    st2, lg2 = st.copy(), lg.copy()
    for _ in range(3):
        M._stillness(x0, x1, f0, f1, 1e-12, 1e-3, st, lg)
        M.stillness_numpy(x0, x1, f0, f1, 1e-12, 1e-3, st2, lg2)
    np.testing.assert_array_equal(st, st2)
    np.testing.assert_array_equal(lg, lg2)
    assert st[3, 1] == 3 and st[7].max() == 0
    free = rng.random(n) > 0.2
    assert M._beyond_count(f1, free, 2.0, -1.0, 1.0) == M.beyond_count_numpy(f1, free, 2.0, -1.0, 1.0) > 0


def test_node_pass_finds_the_first_non_finite_node_in_either_layout():
    """The compiled node pass sums without a branch and looks for the bad node only when a sum is
    not finite: a NaN or an inf of x1 or v1 anywhere, in C or column-major arrays, is found, and
    the first one named, as the numpy twin names it; the sums stay within 1e-12 of numpy's."""
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.scene.monitors import measure as M
    if not K.HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(5)
    n = 3001
    mass, g = rng.uniform(0.1, 1, n), np.array([0.0, -9.8, 0.0])
    for order in ("C", "F"):
        x0, x1, v0, v1 = (np.asarray(rng.normal(size=(n, 3)), order=order) for _ in range(4))
        got, ref = M._node_pass(x0, x1, v0, v1, mass, g), M.node_pass_numpy(x0, x1, v0, v1, mass, g)
        assert got[0] == ref[0] == -1
        np.testing.assert_allclose(got[1], ref[1], rtol=1e-12)
        assert got[2:] == pytest.approx(ref[2:], rel=1e-12)
        for arr, node, a, bad in ((x1, 2999, 0, np.nan), (v1, 1234, 2, np.inf), (x1, 17, 1, -np.inf),
                                  (v1, 0, 1, np.nan)):
            keep = arr[node, a]
            arr[node, a] = bad
            with np.errstate(invalid="ignore"):
                assert M._node_pass(x0, x1, v0, v1, mass, g)[0] == M.node_pass_numpy(x0, x1, v0, v1, mass, g)[0] == node
            arr[node, a] = keep
        x1[400, 1], x1[40, 2] = np.nan, np.inf                   # two: the first is named
        with np.errstate(invalid="ignore"):
            assert M._node_pass(x0, x1, v0, v1, mass, g)[0] == M.node_pass_numpy(x0, x1, v0, v1, mass, g)[0] == 40


@pytest.mark.parametrize("shape", [(18, 16), (7, 40), (3, 3)])
def test_grid_spring_pass_equals_the_spring_list_pass(shape):
    """On a model the plant steps as a stencil, the monitors' spring pass runs over the grid (no
    index arrays): the same largest strain and the same spring (its two nodes; random positions,
    so no tie: see the next test) as spring_pass_numpy over the model's spring list, and the same
    energy within the rounding of the rest lengths
    (the grid uses each offset's one length, as the stencil kernels do); a NaN position is passed
    over by both."""
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.plant import FamilySpec, build_cloth
    from fuzzycloth.scene.monitors import measure as M
    if not K.HAVE_NUMBA:
        pytest.skip("numba not installed")
    fam = {"structural": FamilySpec(180.0), "shear": FamilySpec(90.0), "bend": FamilySpec(20.0)}
    m = build_cloth(shape[0], shape[1], 0.1, 0.01, fam, pins=[0])
    assert m.stencil is not None
    rng = np.random.default_rng(shape[0])
    for trial in range(4):
        x = np.asfortranarray(m.rest_positions + rng.normal(scale=0.004, size=m.rest_positions.shape))
        if trial == 3:
            x[rng.integers(m.n_nodes), 1] = np.nan
        ref = M.spring_pass_numpy(x, m.spring_i, m.spring_j, m.rest_length, m.stiffness)
        got = M.model_spring_pass(m, x)
        if trial < 3:
            assert got[1] == (m.spring_i[ref[1]], m.spring_j[ref[1]])
            assert got[0] == pytest.approx(ref[0], rel=1e-12)
            assert got[2] == pytest.approx(ref[2], rel=1e-9)
        else:                         # numpy's argmax stops at the NaN; both maxima pass over it
            lst = M._spring_pass(x, m.spring_i, m.spring_j, m.rest_length, m.stiffness)
            assert got[1] == (m.spring_i[lst[1]], m.spring_j[lst[1]]) and got[0] == pytest.approx(lst[0], rel=1e-12)
            assert np.isnan(got[2]) and np.isnan(ref[2])


def test_grid_spring_pass_names_a_spring_of_the_largest_strain_when_springs_tie():
    """A node moved along a grid axis stretches its springs by exactly equal amounts: the list
    pass and the grid pass may name different springs of the tie, each of the largest strain."""
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.plant import FamilySpec, build_cloth
    from fuzzycloth.scene.monitors import measure as M
    if not K.HAVE_NUMBA:
        pytest.skip("numba not installed")
    fam = {"structural": FamilySpec(180.0), "shear": FamilySpec(90.0), "bend": FamilySpec(20.0)}
    m = build_cloth(3, 3, 1.0, 0.01, fam)
    x = np.asfortranarray(m.rest_positions.copy())
    x[4, 2] += 0.5                              # the middle node, out of the plane
    ref = M.spring_pass_numpy(x, m.spring_i, m.spring_j, m.rest_length, m.stiffness)
    got = M.model_spring_pass(m, x)
    assert got[0] == pytest.approx(ref[0], rel=1e-12)
    i, j = got[1]
    s = int(np.flatnonzero((m.spring_i == i) & (m.spring_j == j))[0])
    strain = abs(np.linalg.norm(x[j] - x[i]) - m.rest_length[s]) / m.rest_length[s]
    assert strain == pytest.approx(ref[0], rel=1e-12) and 4 in (i, j)


# -- each monitor alone -----------------------------------------------------------------------------

def _alone(scene, *monitors):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.run import run_monitored
    return run_monitored(scene, build(scene), monitors=list(monitors))


def test_strain_monitor_alone_finds_the_peak_and_stops_past_the_limit():
    from fuzzycloth.plant.diagnostics import max_strain
    from fuzzycloth.scene.monitors.strain import StrainMonitor
    from fuzzycloth.scene.build import build
    from fuzzycloth.plant import STEPPERS
    scene = _scene(["stepper.method=symplectic_euler", "stepper.controller=null"])
    rec, ctx, end = _alone(scene, StrainMonitor())
    b = build(scene)
    s, peak = b.state, 0.0
    for _ in range(scene.steps):
        s = STEPPERS["symplectic_euler"](b.model, s, scene.dt)
        peak = max(peak, max_strain(b.model, s.x))
    assert rec.max_strain == pytest.approx(peak, rel=1e-12) and rec.outcome.value == "ok"
    rec, _, end = _alone(_scene(["stepper.method=symplectic_euler", "stepper.controller=null",
                                 f"stepper.max_strain={peak / 2}"]), StrainMonitor())
    assert rec.outcome.value == "diverged" and "past the limit" in rec.failure["reason"] and end.done < scene.steps


def test_energy_monitor_alone_calls_the_pluck_unstable(tmp_path):
    """Forward Euler on the undamped pluck, 100 steps: energy 25 -> ~1e6, no NaN,
    no strain past the limit; the energy balance alone makes it unstable. Symplectic Euler: ok."""
    from fuzzycloth.scene.monitors.energy import EnergyMonitor
    rec, _, _ = _alone(_pluck(tmp_path, "reference.method=none"), EnergyMonitor())
    e = rec.energy_final
    assert e["initial_total"] == pytest.approx(25.0, rel=1e-3) and e["total"] > 1e5
    assert rec.failure is None and rec.outcome.value == "unstable" and rec.energy_gain_share > 1e3
    rec, _, _ = _alone(_pluck(tmp_path, "reference.method=none", "stepper.method=symplectic_euler"), EnergyMonitor())
    assert rec.outcome.value == "ok" and abs(rec.energy_gain_share) < 0.5


def test_energy_monitor_work_equals_the_plain_step_work():
    from fuzzycloth.plant import diagnostics as diag
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.monitors.energy import EnergyMonitor
    scene = _scene(["stepper.method=symplectic_euler", "stepper.controller=null", "forces.wind={force: [1, 0, 0.5]}"])
    rec, _, _ = _alone(scene, EnergyMonitor())
    b = build(scene)
    s, w = b.state, {"wind": 0.0, "drag": 0.0}
    for _ in range(scene.steps):
        n = b.stepper(b.model, s, scene.dt)
        d = diag.step_work(b.model, s.x, s.v, s.t, n.x - s.x)
        w["wind"] += d["wind"]
        w["drag"] += d["drag"]
        s = n
    assert rec.energy_final["work_wind"] == pytest.approx(w["wind"], rel=1e-9)
    assert rec.energy_final["work_drag"] == pytest.approx(w["drag"], rel=1e-9)
    assert rec.energy_final["total"] == pytest.approx(diag.mechanical_energy(b.model, s), rel=1e-9)


def test_stillness_monitor_judges_the_whole_run_not_the_last_step():
    """A component held still for a window in the middle of the run is frozen even though it
    moves again at the end: fed by hand, state by state."""
    from types import SimpleNamespace as NS
    from fuzzycloth.scene.monitors.base import RunContext, RunEnd, RunOptions
    from fuzzycloth.scene.monitors.stillness import StillnessMonitor
    from fuzzycloth.scene.build import build
    scene = _scene(["stepper.method=linear", "stepper.controller={}"])
    b = build(scene)
    ctx = RunContext(scene, b, RunOptions())
    ctx.monitors = []
    m = StillnessMonitor()
    s0 = b.state
    m.start(ctx, s0)
    w = m.window
    n = b.model.n_nodes
    x, f = s0.x.copy(), np.zeros((n, 3))
    prev = NS(x=x.copy(), f_eff=f.copy(), t=0.0)
    for k in range(1, 3 * w):
        f = f + 1.0                                  # a force acts on every component, every step
        x = x + (0.0 if w <= k < 2 * w else 1e-3)     # all still in the middle window, moving before and after
        new = NS(x=x.copy(), f_eff=f.copy(), t=k * scene.dt)
        m.observe(ctx, k, prev, new)
        prev = new
    fields = m.finish(ctx, RunEnd(final=NS(t=prev.t, f_eff=f), failure=None, done=3 * w,
                                  step_seconds=np.zeros(0)))
    free = 3 * int((~b.model.pinned_mask(0.0)).sum())
    assert fields["frozen_components"] == free and fields["frozen_at_end"] == 0
    assert ctx.findings and ctx.findings[0][0].value == "frozen"


def test_speed_monitor_uses_each_nodes_own_mass():
    from fuzzycloth.scene.monitors.speed import node_time_scales
    from fuzzycloth.scene.build import build
    scene = _scene(["cloth.heavy_nodes=[{node: [4, 4], mass: 30.0}]"])      # fuzzy, paper rule base, 100x heavy node
    b = build(scene)
    s = node_time_scales(b, scene.dt)
    k = b.model.node(4, 4)
    assert s[k] == pytest.approx(10 * np.median(s), rel=1e-9)
    assert np.median(s) == pytest.approx(1.0, rel=0.01)
    rec, _, _ = _alone(scene, __import__("fuzzycloth.scene.monitors.speed", fromlist=["SpeedMonitor"]).SpeedMonitor())
    assert rec.outcome.value == "wrong_speed" and rec.wrong_speed_nodes == 1 and rec.speed_factor == pytest.approx(s[k])


def test_reference_monitor_accuracy_is_relative_to_the_references_motion(tmp_path):
    from fuzzycloth.scene.monitors.reference_error import ReferenceErrorMonitor
    rec, _, _ = _alone(_pluck(tmp_path, "stepper.method=symplectic_euler", "stepper.dt=2e-5", "stepper.steps=1000"),
                       ReferenceErrorMonitor())
    assert rec.error_relative == pytest.approx(rec.error_rms / rec.reference_motion_rms)
    assert rec.accuracy.value == "accurate"
    rec, _, _ = _alone(_pluck(tmp_path), ReferenceErrorMonitor())                  # forward Euler: blown up
    assert rec.accuracy.value == "wrong" and rec.error_relative > 1


# -- the engine ------------------------------------------------------------------------------------

def test_engine_advances_blocks_when_the_monitors_allow():
    """A stepper offering advance(model, state, dt, n) is advanced to the next step any monitor
    asked for; with every-step monitors it is stepped one by one. Same final state either way."""
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.monitors.base import Monitor
    from fuzzycloth.scene.monitors.speed import SpeedMonitor
    from fuzzycloth.scene.run import run_monitored
    from dataclasses import replace
    scene = _scene(["stepper.method=symplectic_euler", "stepper.controller=null"])
    b = build(scene)
    calls = []

    def stepper(model, state, dt):
        calls.append(1)
        return b.stepper(model, state, dt)

    def advance(model, state, dt, n):
        calls.append(n)
        for _ in range(n):
            state = b.stepper(model, state, dt)
        return state

    stepper.advance = advance

    class Every7(Monitor):
        name, every = "every7", 7
        seen = []

        def observe(self, ctx, k, prev, new):
            self.seen.append((k, new.step))

    bb = replace(b, stepper=stepper)
    m = Every7()
    _, _, end = run_monitored(scene, bb, monitors=[m, SpeedMonitor()])
    assert scene.steps == 30 and end.final.step == 30
    assert [k for k, _ in m.seen] == [7, 14, 21, 28] and all(k == s for k, s in m.seen)
    assert calls[1:] == [7, 7, 7, 7, 2]                  # calls[0]: the warm-up step
    calls.clear()
    _, _, end2 = run_monitored(scene, bb)                 # default monitors, drag 3: work every step
    assert set(calls) == {1} and np.array_equal(end2.final.x, end.final.x)
    # without a force that does work, energy needs no step of its own, but strain watches every
    # step on small models (its peak, and a stop past the limit, are exact): still single steps,
    # the same state, the same verdict, the same peak
    plain = _scene(["stepper.method=symplectic_euler", "stepper.controller=null", "forces.damping=null"])
    pb = build(plain)
    cb = replace(pb, stepper=stepper)
    calls.clear()
    rec_b, _, end_b = run_monitored(plain, cb)
    rec_1, _, end_1 = run_monitored(plain, pb)
    assert set(calls) == {1} and np.array_equal(end_b.final.x, end_1.final.x)
    assert rec_b.outcome == rec_1.outcome and rec_b.energy_final["total"] == pytest.approx(rec_1.energy_final["total"])
    assert rec_b.max_strain == rec_1.max_strain


def test_a_new_monitor_is_one_registration():
    from fuzzycloth.scene import monitors as M
    from fuzzycloth.scene.monitors.base import AT_END, Monitor

    class Steps(Monitor):
        name, every = "count", AT_END

        def finish(self, ctx, end):
            ctx.note(f"{end.done} steps counted")
            return {}

    M.REGISTRY.append(M.Registration("count", Steps, lambda scene, built, options: True))
    try:
        rec, ctx, _ = _alone(_scene(["stepper.method=symplectic_euler", "stepper.controller=null"]))
        from fuzzycloth.scene.run import run_monitored
        from fuzzycloth.scene.build import build
        sc = _scene(["stepper.method=symplectic_euler", "stepper.controller=null"])
        rec, ctx, _ = run_monitored(sc, build(sc))
        assert ctx.monitor("count") is not None and "30 steps counted" in rec.outcome_reason
    finally:
        M.REGISTRY.pop()


# -- physics the outcomes rest on ------------------------------------------------------------------

def test_linear_default_gain_is_symplectic_euler_with_a_heavy_node():
    """gain dt^2/m per node: the controlled step equals symplectic Euler step by step, with one
    node 1000x heavier (the README's claim; was: the first node's mass for all)."""
    from fuzzycloth.plant import STEPPERS
    from fuzzycloth.scene.build import build
    heavy = ["cloth.heavy_nodes=[{node: [4, 4], mass: 300.0}]", "stepper.controller={}"]
    lin = build(_scene(heavy + ["stepper.method=linear"]))
    sym = build(_scene(heavy[:1] + ["stepper.method=symplectic_euler", "stepper.controller=null"]))
    a, b = lin.state, sym.state
    for _ in range(100):
        a = lin.stepper(lin.model, a, 0.01)
        b = STEPPERS["symplectic_euler"](sym.model, b, 0.01)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
    assert lin.calibration["ratio_min"] == pytest.approx(1.0) and lin.calibration["ratio_max"] == pytest.approx(1.0)


def test_pin_monitor_reports_no_drift():
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.run import run_monitored
    sc = _scene(["stepper.method=symplectic_euler", "stepper.controller=null"])
    rec, ctx, _ = run_monitored(sc, build(sc))
    assert ctx.monitor("pins") is not None and rec.extras["pin_drift"] == 0.0
    assert rec.as_dict()["extras"] == {"pin_drift": 0.0}


@pytest.mark.parametrize("order", ["C", "F"])
def test_compiled_stillness_and_saturation_counts_equal_numpys_in_either_layout(order):
    """The compiled stillness pass and saturation count (on C-order arrays, and on a stencil model's
    column-major states) count as their numpy twins do, step after step: components that move,
    stay still under force, or feel no force, NaN and inf entries (a NaN move is not a move; a NaN
    force change is not "no force"), the longest still run kept when a run ends, pinned nodes left
    out of the saturation count."""
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.scene.monitors import measure as M
    if not K.HAVE_NUMBA:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(5)
    n = 333
    x0 = np.array(rng.normal(size=(n, 3)), order=order)
    f0 = np.array(rng.normal(size=(n, 3)), order=order)
    st, lg = np.zeros((n, 3), np.int32, order=order), np.zeros((n, 3), np.int32, order=order)
    st2, lg2 = np.zeros((n, 3), np.int32), np.zeros((n, 3), np.int32)
    free = rng.random(n) > 0.2
    counts = []
    for step in range(12):
        x1 = np.array(x0 + np.where(rng.random((n, 3)) < 0.6, 0.0, rng.normal(size=(n, 3))), order=order)
        f1 = np.array(f0 + np.where(rng.random((n, 3)) < 0.2, 0.0, rng.normal(size=(n, 3))), order=order)
        x1[rng.integers(0, n, 3), rng.integers(0, 3, 3)] = [np.nan, np.inf, -np.inf]
        f1[rng.integers(0, n, 2), rng.integers(0, 3, 2)] = [np.nan, np.inf]
        M._stillness(x0, x1, f0, f1, 1e-12, 1e-3, st, lg)
        with np.errstate(invalid="ignore"):                 # inf - inf
            M.stillness_numpy(x0, x1, f0, f1, 1e-12, 1e-3, st2, lg2)
        np.testing.assert_array_equal(st, st2)
        np.testing.assert_array_equal(lg, lg2)
        got, want = M._beyond_count(f1, free, 2.0, -1.0, 1.0), M.beyond_count_numpy(f1, free, 2.0, -1.0, 1.0)
        assert got == want
        counts.append(want)
        x0, f0 = x1, f1
    assert lg.max() >= 3 and (lg > st).any() and (st == 0).any()    # runs that grew, ended, never began
    assert min(counts) > 0 and counts[0] < 3 * free.sum()
