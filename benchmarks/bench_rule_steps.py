"""ms per controlled step at 18x16 for the Mamdani designs, before and after the fused curve lookup
(every one-input rule base tabulated and looked up inside the compiled step), against a
symplectic Euler step timed in the same process.

    python benchmarks/bench_rule_steps.py [TREE ...]

Each TREE (a fuzzycloth source tree; default: this one) is timed in its own subprocess with
PYTHONPATH=TREE, one after the other in this one run; the symplectic step is timed in each, so
the ratios compare like with like. Also times one evaluator call on the 864 components of an
18x16 cloth for the two-input design tests/fuzzy/good_rules/two_inputs.yaml (the cloth
controller takes one observation, so a two-input rule base does not drive a step).
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ("paper", "paper_bisector", "paper_mom")
DT = 0.01


def _child() -> None:
    import inspect

    import numpy as np

    from fuzzycloth.control import controlled_stepper, controller_from_evaluator
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    from fuzzycloth.plant import STEPPERS, Drag, FamilySpec, Gravity, Wind, build_cloth, initial_state
    fam = {"structural": FamilySpec(180.0), "shear": FamilySpec(180.0), "bend": FamilySpec(180.0)}
    model = build_cloth(18, 16, 1.0, 0.3, fam, origin=(0, 0, 0), axis_i=(1, 0, 0), axis_j=(0, -1, 0),
                        pins=[0, 15], forces=[Gravity((0, -9.81, 0)), Drag(3.0), Wind((2.0, 0.0, 0.1))])
    steppers = {"symplectic": STEPPERS["symplectic_euler"]}
    # a tree from before the evaluator's `method` was renamed `path` knows only the old spelling
    old = "path" not in inspect.signature(Evaluator).parameters
    paths = {}
    for d in DESIGNS:
        ev = Evaluator(load_rules(ROOT / "rules" / f"{d}.yaml"))
        paths[d] = ev.method if old else ev.path
        steppers[d] = controlled_stepper(controller_from_evaluator(ev, "effective_force", "displacement"))
    two = Evaluator(load_rules(ROOT / "tests" / "fuzzy" / "good_rules" / "two_inputs.yaml"),
                    **{"method" if old else "path": "exact"})
    rng = np.random.default_rng(0)
    e, r = rng.uniform(-1, 1, 864), rng.uniform(-2, 2, 864)

    def time_step(step, n=30):
        s = initial_state(model)
        for _ in range(3):
            s = step(model, s, DT)     # warm-up (numba compiles)
        out = []
        for _ in range(n):
            t0 = time.perf_counter()
            for _ in range(10):
                s = step(model, s, DT)
            out.append((time.perf_counter() - t0) / 10)
        return statistics.median(out) * 1e3

    res = {}
    for _ in range(2):   # two interleaved passes: the medians of the second are kept
        for name, step in steppers.items():
            res[name] = time_step(step, 10 if name in ("paper_bisector", "paper_mom") else 30)
        t = []
        for _ in range(10):
            t0 = time.perf_counter()
            two(error=e, rate=r)
            t.append(time.perf_counter() - t0)
        res["two_inputs (one evaluator call, 864 inputs)"] = statistics.median(t) * 1e3
    print(json.dumps({"ms": res, "paths": paths}))


def main(trees) -> None:
    rows = []
    for tree in trees:
        env = dict(os.environ, PYTHONPATH=str(tree))
        out = subprocess.run([sys.executable, __file__, "--child"], env=env, capture_output=True, text=True,
                             cwd=tree, check=True)
        rows.append((tree, json.loads(out.stdout.strip().splitlines()[-1])))
    print("| tree | design | evaluator | ms per step | x symplectic |")
    print("|---|---|---|---|---|")
    for tree, r in rows:
        sym = r["ms"]["symplectic"]
        for name, ms in r["ms"].items():
            print(f"| {tree} | {name} | {r['paths'].get(name, '')} | {ms:.4g} | {ms / sym:.3g} |")


if __name__ == "__main__":
    if sys.argv[1:] == ["--child"]:
        _child()
    else:
        main([Path(a).resolve() for a in sys.argv[1:]] or [ROOT])
