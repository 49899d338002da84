"""Runs in compiled blocks (fuzzycloth.scene.blocks): a run whose monitors read each block's
per-step measures gives the same record and rows, bit for bit, as the same run one step at a
time, for every stepper, with drag, wind and gusts, pins (one released mid-run) and probes of
every quantity; the compiled block agrees with its plain twin (blocks.advance_numpy)."""
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.plant import kernels as K
from fuzzycloth.scene import blocks as B
from fuzzycloth.scene.build import build
from fuzzycloth.scene.config import load_scene
from fuzzycloth.scene.monitors import RunContext, RunOptions, measure, monitors_for
from fuzzycloth.scene.run import _MemorySink, _block_runner, run_monitored

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"

pytestmark = pytest.mark.skipif(not K.HAVE_NUMBA, reason="the compiled blocks need numba")

STEPPERS = {
    "fuzzy": [],
    "linear": ["stepper.method=linear", "stepper.controller=null"],
    "symplectic_euler": ["stepper.method=symplectic_euler", "stepper.controller=null"],
    "forward_euler": ["stepper.method=forward_euler", "stepper.controller=null", "stepper.dt=0.002"],
    "implicit_euler": ["stepper.method=implicit_euler", "stepper.controller=null"],
}
SCENES = {
    "drag+wind": [],
    "gusts+release": ["forces.wind.gust={amplitude: 0.5, frequency: 1.3}",
                      "pins=[{node: [0, 0]}, {node: [0, 15], release_at: 0.05}]"],
}
TIMING = {"ms_per_step", "cpu_s", "cpu_s_per_sim_s"}


def _scene(stepper, extra, steps=60):
    ov = ["cloth.grid=[9, 8]", "pins=[{node: [0, 0]}, {node: [0, 7]}]", "probes.nodes=[[4, 3], [0, 7]]",
          "probes.quantities=[position, velocity, displacement, force, effective_force]", "reference.method=none",
          "stepper.duration=null", f"stepper.steps={steps}", "outputs.record_every=3",
          *STEPPERS[stepper], *[e.replace("[0, 15]", "[0, 7]") for e in extra]]
    return load_scene(FLAG, ov)


def _run(scene, built, blocks):
    cols = built.model.shape[1]
    nodes = [i * cols + j for i, j in scene.data["probes"]["nodes"]]
    sink = _MemorySink(list(scene.data["probes"]["quantities"]), nodes)
    with np.errstate(over="ignore", invalid="ignore"):
        record, ctx, end = run_monitored(scene, built, RunOptions(sink=sink, blocks=blocks))
    d = {k: v for k, v in record.as_dict().items() if k not in TIMING}
    rows = {"steps": sink.steps, "times": sink.times, "strain": sink.strain, "failed": sink.failed,
            "positions": sink.arrays()[0], **{f"probe {q}": v for q, v in sink.arrays()[1].items()},
            **{f"energy {k}": np.array(v) for k, v in sink.energy.items()}}
    return d, rows, np.array(end.final.x)


def _same(a, b):
    assert a[0].keys() == b[0].keys()
    assert [k for k in a[0] if repr(a[0][k]) != repr(b[0][k])] == []
    for k in a[1]:
        assert np.array_equal(np.asarray(a[1][k]), np.asarray(b[1][k])), k
    assert np.array_equal(a[2], b[2])


@pytest.mark.parametrize("scene_kind", list(SCENES))
@pytest.mark.parametrize("stepper", list(STEPPERS))
def test_a_run_in_blocks_is_the_run_one_step_at_a_time_bit_for_bit(stepper, scene_kind):
    scene = _scene(stepper, SCENES[scene_kind])
    built = build(scene, progress=False)
    one_by_one = _run(scene, built, 0)             # no compiled blocks: one stepper call per step
    for blocks in (1, 7, None):                    # blocks of one step, of seven, the default
        _same(one_by_one, _run(scene, built, blocks))
    assert one_by_one[0]["steps"] == 60 and len(one_by_one[1]["steps"]) == 21


def test_a_failing_run_stops_at_the_same_step_in_blocks():
    # past its step limit forward Euler diverges: the block stops before the step that fails and
    # the engine takes it on its own, so the failure, its step and the rows are the same
    scene = _scene("forward_euler", ["stepper.dt=0.03", "stepper.max_strain=3"], steps=200)
    built = build(scene, progress=False)
    one_by_one = _run(scene, built, 0)
    assert one_by_one[0]["failure"] is not None
    for blocks in (1, 16, None):
        _same(one_by_one, _run(scene, built, blocks))


def _ctx(scene, built, sink):
    options = RunOptions(sink=sink)
    ctx = RunContext(scene, built, options)
    ctx.monitors = monitors_for(scene, built, options)
    ctx.finite = True
    for m in ctx.monitors:
        m.start(ctx, built.state)
    return ctx


@pytest.mark.parametrize("stepper", ["fuzzy", "symplectic_euler", "linear"])
def test_the_default_monitors_of_a_scene_with_drag_and_wind_run_in_blocks(stepper):
    scene = _scene(stepper, [])
    built = build(scene, progress=False)
    ctx = _ctx(scene, built, _MemorySink(["position"], [3]))
    for m in ctx.monitors:
        m._in_blocks = m.in_blocks(ctx)
    assert {m.name for m in ctx.monitors} >= {"divergence", "strain", "energy", "recording"}
    assert _block_runner(ctx, built.stepper, ctx.options) is not None


@pytest.mark.parametrize("stepper", ["fuzzy", "symplectic_euler", "linear", "forward_euler"])
def test_the_compiled_block_agrees_with_its_plain_twin(stepper):
    scene = _scene(stepper, SCENES["gusts+release"], steps=40)
    built = build(scene, progress=False)
    nodes = [4 * 8 + 3, 7]
    quantities = list(measure.ROW_QUANTITIES)
    got = []
    for twin in (False, True):
        ctx = _ctx(scene, built, _MemorySink(quantities, nodes))
        runner = B.BlockRunner(ctx, *B.block_mode(built.stepper, built.model))
        state, blocks = built.state, []
        while state.step < 40:
            blk = (B.advance_numpy(runner, built.stepper, state, 40 - state.step) if twin
                   else runner.advance(state, 40 - state.step))
            assert blk.done > 0 and blk.stopped == measure.BLOCK_DONE
            blocks.append({f: np.array(getattr(blk, f)) for f in ("ks", "t_new", "sdx", "vdx", "ke", "pe", "strain",
                                                                  "spring_energy", "beyond", "probes", "positions")})
            state = blk.state
        still = ctx.monitor("stillness")
        got.append((blocks, state, None if still is None else (still.still.copy(), still.longest.copy())))
    (fast, s_fast, st_fast), (plain, s_plain, st_plain) = got
    assert len(fast) == len(plain) == 2            # the pin release at t = 0.05 ends the first block
    assert np.array_equal(s_fast.x, s_plain.x) and np.array_equal(s_fast.f_eff, s_plain.f_eff)
    for a, b in zip(fast, plain):
        for f in a:
            np.testing.assert_allclose(a[f], b[f], rtol=1e-12, atol=1e-12, err_msg=f)
    if st_fast is not None:
        assert np.array_equal(st_fast[0], st_plain[0]) and np.array_equal(st_fast[1], st_plain[1])
