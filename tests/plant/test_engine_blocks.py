"""The run engine (fuzzycloth.scene.run.run_monitored) with the real block steppers: when its
monitors let it, it advances several steps per call through `stepper.advance` (the compiled
blocks of plant.steppers.block_advance), and the run ends in the state that one call per step
gives, bit for bit."""
import os

import numpy as np
import pytest

from fuzzycloth.plant import kernels as K

pytestmark = pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))


@pytest.mark.parametrize("sets", [["stepper.method=symplectic_euler", "stepper.controller=null"], []],
                         ids=["symplectic", "fuzzy"])
def test_engine_blocks_equal_single_steps(sets):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.monitors.base import Monitor
    from fuzzycloth.scene.monitors.speed import SpeedMonitor
    from fuzzycloth.scene.run import run_monitored
    scene = load_scene(os.path.join(ROOT, "configs", "paper_flag.yaml"),
                       ["stepper.duration=0.3", "reference.method=none", *sets])
    b = build(scene)
    assert b.model.stencil is not None and hasattr(b.stepper, "advance")
    calls = []
    adv = b.stepper.advance

    def counted(model, state, dt, n):
        calls.append(n)
        return adv(model, state, dt, n)

    b.stepper.advance = counted

    class Every7(Monitor):
        name, every = "every7", 7

        def observe(self, ctx, k, prev, new):
            assert new.step == k

    try:
        with K.use("numba"):
            _, _, end = run_monitored(scene, b, monitors=[Every7(), SpeedMonitor()])
            s = b.state
            for _ in range(scene.steps):
                s = b.stepper(b.model, s, scene.dt)
    finally:
        b.stepper.advance = adv
    assert scene.steps == 30 and end.final.step == 30
    assert calls == [7, 7, 7, 7, 2]
    for q in ("x", "v", "f_eff"):
        assert np.array_equal(getattr(end.final, q), getattr(s, q)), q
