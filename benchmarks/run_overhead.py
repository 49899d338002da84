"""What the run engine's monitors cost: a `run` step (fuzzycloth.scene.run.run_monitored with the
default monitors of the scene: divergence, strain, energy and work, and for a controlled step
stillness, saturation and speed) against the stepper's own step, side by side.

    python -m benchmarks run                          # 18x16, 128x128, 512x512; symplectic and fuzzy
    python -m benchmarks run --sizes 18x16 --steppers fuzzy --rounds 5

The scene is configs/paper_flag.yaml on each grid (pins at the hoist corners), no reference, no
probes, no pictures. Each round times, in turn, 2n calls of the stepper alone, one run of n steps
and one run of 2n steps (whole calls: the monitors' start and finish included), so the load of a
shared machine falls on all alike; the table gives medians over the rounds:

* `run/step`: a 2n-step run's wall time against 2n stepper steps (what a short run costs);
* `marginal`: (run(2n) - run(n)) / n against a stepper step: what one more step of a run costs,
  without the once-per-run work (the monitors' start and finish: at the end a fuzzy run
  classifies every component against the rule base, a few steps' worth at 512x512).

The run advances in compiled blocks that also measure what the monitors read
(fuzzycloth.scene.blocks); `--blocks 0` times the engine stepping one call per step instead.
Targets: at 512x512 a run step at most 1.15x the stepper step (`marginal`).

    python -m benchmarks run --warp               # and: simulate() against warp-lang at 18x16

`--warp` adds the documented API's run against warp-lang's CPU step, side by side: 1,000 steps
at 18x16 through `scene.run.simulate` (configs/paper_flag.yaml, no reference, its one probe,
the default monitors and rows) for symplectic Euler and the fuzzy design, the same with the
engine stepping one call per step (`blocks 0`), and 1,000 warp-lang launches of the same cloth
(symplectic Euler), alternated in each round. Targets: warp/simulate >= 3 (symplectic), >= 2.5
(fuzzy).
"""
from __future__ import annotations

import argparse
import os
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
STEPS = {18 * 16: 500, 128 * 128: 50, 512 * 512: 15}    # n; the runs take n and 2n steps
TARGETS = {512 * 512: 1.15}
WARP_STEPS = 1000
WARP_TARGETS = {"symplectic": 3.0, "fuzzy": 2.5}


def scene_for(rows, cols, stepper, steps):
    from fuzzycloth.scene.config import load_scene
    ov = [f"cloth.grid=[{rows}, {cols}]", f"pins=[{{node: [0, 0]}}, {{node: [0, {cols - 1}]}}]",
          "probes.nodes=[]", "reference.method=none", "outputs.plots=[]", "outputs.cloth_times=[]",
          "stepper.duration=null", f"stepper.steps={steps}", "stepper.max_strain=1e9"]
    if stepper == "symplectic":
        ov += ["stepper.method=symplectic_euler", "stepper.controller=null"]
    return load_scene(SCENE, ov)


def versus_warp(rounds):
    """Medians over rounds of 1,000 steps at 18x16: simulate() (blocks, and one call per step) for
    symplectic Euler and the fuzzy design, and warp-lang's 1,000 launches, alternated."""
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.monitors import RunOptions
    from fuzzycloth.scene.run import _MemorySink, run_monitored, simulate as api_simulate
    from warp_cloth import WarpCloth
    ov = ["reference.method=none", "stepper.duration=null", f"stepper.steps={WARP_STEPS}", "outputs.plots=[]"]
    scenes = {"symplectic": load_scene(SCENE, ov + ["stepper.method=symplectic_euler", "stepper.controller=null"]),
              "fuzzy": load_scene(SCENE, ov)}
    built = {k: build(sc) for k, sc in scenes.items()}

    def simulate(kind, blocks):
        sc, b = scenes[kind], built[kind]
        if blocks is None:         # the documented API
            res = api_simulate(sc, built=b, progress=False)
            assert res.record.steps == WARP_STEPS and len(res.steps) == WARP_STEPS + 1
            return res
        # simulate's own path (a memory sink of every row), the engine stepping one call per step
        nodes = [i * b.model.shape[1] + j for i, j in sc.data["probes"]["nodes"]]
        sink = _MemorySink(list(sc.data["probes"]["quantities"]), nodes)
        with np.errstate(over="ignore", invalid="ignore"):
            rec, _, _ = run_monitored(sc, b, RunOptions(sink=sink, blocks=blocks))
        assert rec.steps == WARP_STEPS and len(sink.steps) == WARP_STEPS + 1
        return rec

    w = WarpCloth(built["symplectic"].model)
    times = {}
    jobs = [(f"simulate {k}{'' if blocks is None else ', blocks 0'}", lambda k=k, blocks=blocks: simulate(k, blocks))
            for k in scenes for blocks in (None, 0)]
    jobs.append((f"warp-lang {WARP_STEPS} launches", lambda: [w.step(0.01) for _ in range(WARP_STEPS)]))
    for _, job in jobs:
        job()                       # warm: compile or load every kernel
    for _ in range(rounds):
        for name, job in jobs:
            t0 = time.perf_counter()
            job()
            times.setdefault(name, []).append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    warp = med[f"warp-lang {WARP_STEPS} launches"]
    print(f"{WARP_STEPS} steps at 18x16 ({SCENE.name}, no reference, one probe, default monitors), medians of "
          f"{rounds} rounds, load average {_load()}")
    print(f"{'':>30} {'wall s':>8} {'warp/this':>10} {'target':>7}")
    for name, t in med.items():
        kind = name.split()[1]
        tgt = f"{WARP_TARGETS[kind]:.2f}" if name.startswith("simulate") and "blocks 0" not in name else "-"
        print(f"{name:>30} {t:>8.4f} {warp / t:>10.2f} {tgt:>7}", flush=True)
    return med


def _load():
    try:
        return " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def measure(rows, cols, stepper, rounds, blocks=None):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.monitors import RunOptions
    from fuzzycloth.scene.run import run_monitored
    n = rows * cols
    steps = STEPS.get(n, max(5, min(500, 1_000_000 // n)))
    short, long_ = scene_for(rows, cols, stepper, steps), scene_for(rows, cols, stepper, 2 * steps)
    built = build(long_)
    model, dt = built.model, float(long_.dt)
    opts = RunOptions(blocks=blocks)
    run_monitored(short, built, opts)               # warm: numba compiles or loads every kernel
    step_t, run1, run2 = [], [], []
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(rounds):
            s = built.state
            t0 = time.perf_counter()
            for _ in range(2 * steps):
                s = built.stepper(model, s, dt)
            step_t.append((time.perf_counter() - t0) / (2 * steps))
            t0 = time.perf_counter()
            run_monitored(short, built, opts)
            run1.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            rec, _, _ = run_monitored(long_, built, opts)
            run2.append(time.perf_counter() - t0)
    st = statistics.median(step_t)
    whole = statistics.median(run2) / (2 * steps)
    marginal = statistics.median([b - a for a, b in zip(run1, run2)]) / steps
    return {"grid": f"{rows}x{cols}", "stepper": stepper, "steps": 2 * steps, "outcome": rec.outcome.value,
            "done": rec.steps, "step_ms": 1e3 * st, "run_ms": 1e3 * whole, "ratio": whole / st,
            "marginal_ms": 1e3 * marginal, "marginal": marginal / st, "target": TARGETS.get(n)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks run", description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", help="comma-separated RxC grids (default 18x16,128x128,512x512)")
    ap.add_argument("--steppers", default="symplectic,fuzzy")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1,
                    help="threads of the stepper (the monitors run in the calling thread); default 1, one core")
    ap.add_argument("--blocks", type=int, default=None,
                    help="largest compiled block of the run (default: the engine's; 0: one stepper call per step)")
    ap.add_argument("--warp", action="store_true", help="also simulate() at 18x16 against warp-lang, side by side")
    ap.add_argument("--only-warp", action="store_true", help="only the warp-lang comparison")
    a = ap.parse_args(argv)
    from fuzzycloth.plant import kernels as K
    K.set_threads(max(1, min(a.threads, K._nb.config.NUMBA_NUM_THREADS if K.HAVE_NUMBA else 1)))
    threads = K.threads()
    sizes = SIZES
    if a.sizes:
        sizes = tuple(tuple(int(p) for p in s.lower().split("x")) for s in a.sizes.split(","))
    if a.warp or a.only_warp:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        versus_warp(a.rounds)
        if a.only_warp:
            return 0
    rows = []
    print(f"load average {_load()}")
    print(f"{'grid':>9} {'stepper':>10} {'steps':>6} {'stepper ms':>11} {'run ms':>9} {'run/step':>9} "
          f"{'marginal':>9} {'target':>7}  outcome")
    for r, c in sizes:
        for st in a.steppers.split(","):
            m = measure(r, c, st.strip(), a.rounds, a.blocks)
            rows.append(m)
            tgt = f"{m['target']:.2f}" if m["target"] else "-"
            print(f"{m['grid']:>9} {m['stepper']:>10} {m['steps']:>6} {m['step_ms']:>11.4f} {m['run_ms']:>9.4f} "
                  f"{m['ratio']:>9.3f} {m['marginal']:>9.3f} {tgt:>7}  {m['outcome']} ({m['done']} steps)", flush=True)
    print("medians over rounds; run = run_monitored with the scene's default monitors (whole call of `steps` "
          "steps), stepper = bare stepper calls; marginal = (run(steps) - run(steps/2)) / (steps/2) per stepper step; "
          f"stepper threads {threads} (--threads)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
