"""What the run engine's monitors cost: a `run` step (fuzzycloth.scene.run.run_monitored with the
default monitors of the scene: divergence, strain, energy and work, and for a controlled step
stillness, saturation and speed) against the stepper's own step, side by side.

    python -m benchmarks run                          # 18x16, 128x128, 512x512; symplectic and fuzzy
    python -m benchmarks run --sizes 18x16 --steppers fuzzy --rounds 5

The scene is configs/paper_flag.yaml on each grid (pins at the hoist corners), no reference, no
probes, no pictures. Each round times, in turn, `steps` calls of the stepper alone and one run of
`steps` steps (the whole call: monitors' start and finish included), so the load of a shared
machine falls on both alike; the table gives the medians over the rounds and their ratio. The
targets (issue 12): at 512x512 a run step at most 1.25x the stepper step; at 18x16 a 1,000-step
run at most 2x its steps.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SCENE = ROOT / "configs" / "paper_flag.yaml"
SIZES = ((18, 16), (128, 128), (512, 512))
STEPS = {18 * 16: 1000, 128 * 128: 100, 512 * 512: 30}
TARGETS = {18 * 16: 2.0, 512 * 512: 1.25}


def scene_for(rows, cols, stepper, steps):
    from fuzzycloth.scene.config import load_scene
    ov = [f"cloth.grid=[{rows}, {cols}]", f"pins=[{{node: [0, 0]}}, {{node: [0, {cols - 1}]}}]",
          "probes.nodes=[]", "reference.method=none", "outputs.plots=[]", "outputs.cloth_times=[]",
          "stepper.duration=null", f"stepper.steps={steps}", "stepper.max_strain=1e9"]
    if stepper == "symplectic":
        ov += ["stepper.method=symplectic_euler", "stepper.controller=null"]
    return load_scene(SCENE, ov)


def measure(rows, cols, stepper, rounds):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.run import run_monitored
    n = rows * cols
    steps = STEPS.get(n, max(10, min(1000, 2_000_000 // n)))
    scene = scene_for(rows, cols, stepper, steps)
    built = build(scene)
    model, dt = built.model, float(scene.dt)
    run_monitored(scene, built)                     # warm: numba compiles or loads every kernel
    step_t, run_t = [], []
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(rounds):
            s = built.state
            t0 = time.perf_counter()
            for _ in range(steps):
                s = built.stepper(model, s, dt)
            step_t.append((time.perf_counter() - t0) / steps)
            t0 = time.perf_counter()
            rec, _, _ = run_monitored(scene, built)
            run_t.append((time.perf_counter() - t0) / steps)
    return {"grid": f"{rows}x{cols}", "stepper": stepper, "steps": steps, "outcome": rec.outcome.value,
            "done": rec.steps, "step_ms": 1e3 * statistics.median(step_t), "run_ms": 1e3 * statistics.median(run_t),
            "ratio": statistics.median(run_t) / statistics.median(step_t), "target": TARGETS.get(n)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks run", description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", help="comma-separated RxC grids (default 18x16,128x128,512x512)")
    ap.add_argument("--steppers", default="symplectic,fuzzy")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args(argv)
    sizes = SIZES
    if a.sizes:
        sizes = tuple(tuple(int(p) for p in s.lower().split("x")) for s in a.sizes.split(","))
    rows = []
    print(f"{'grid':>9} {'stepper':>10} {'steps':>6} {'stepper ms':>11} {'run ms':>9} {'run/step':>9} "
          f"{'target':>7}  outcome")
    for r, c in sizes:
        for st in a.steppers.split(","):
            m = measure(r, c, st.strip(), a.rounds)
            rows.append(m)
            tgt = f"{m['target']:.2f}" if m["target"] else "-"
            print(f"{m['grid']:>9} {m['stepper']:>10} {m['steps']:>6} {m['step_ms']:>11.4f} {m['run_ms']:>9.4f} "
                  f"{m['ratio']:>9.3f} {tgt:>7}  {m['outcome']} ({m['done']} steps)", flush=True)
    print("medians over rounds; run = run_monitored with the scene's default monitors (whole call), "
          "stepper = the same number of bare stepper calls")
    return 0


if __name__ == "__main__":
    sys.exit(main())
