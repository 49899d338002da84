"""The control curve's two compiled lookups side by side in one process: per step, a symplectic
Euler block step, and the fuzzy (controlled) block step of each design with the exact lookup
(np.interp bit for bit, lookup='exact') and with the uniform resample (lookup='uniform',
controller_from_evaluator's default), on the paper-flag cloth of `python -m benchmarks`.

    python benchmarks/bench_curve_lookup.py [--sizes 18x16,128x128,512x512] [--rounds 6]
                                            [--designs paper,paper_mom,paper_bisector]

Rounds are interleaved (every candidate once per round, in a fresh order); each round times a
block of steps in one advance() call on the CPU clock of this thread; medians (and minimums)
per step. Also printed per design: the resample's cells, its uncovered cells (looked up
exactly) and the deviation it adds, next to the table's own claimed bound (fractions of the
output range).
"""
from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.cloth import DT, flag_model  # noqa: E402


def _steps(n_nodes: int) -> int:
    return max(3, min(300, 3_000_000 // (20 * n_nodes)))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="18x16,128x128,512x512")
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--designs", default="paper,paper_mom,paper_bisector")
    a = p.parse_args(argv)
    from fuzzycloth.control import controlled_stepper, controller_from_evaluator
    from fuzzycloth.control.controllers import claimed_deviation
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    from fuzzycloth.plant import STEPPERS, initial_state
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.plant.steppers import advance
    K.set_threads(1)
    steppers = {"symplectic": STEPPERS["symplectic_euler"]}
    for d in a.designs.split(","):
        ev = Evaluator(load_rules(ROOT / "rules" / f"{d}.yaml"))
        inp, out = "effective_force", "displacement"
        uni = controller_from_evaluator(ev, inp, out, lookup="uniform")
        info = uni.compiled.uniform_info
        claim_rel = ev.deviation.bound_rel[out]
        total_rel = claimed_deviation(ev, uni, out)[1]
        if "refused" in info:
            print(f"{d}: uniform resample refused ({info['refused']}); exact lookup only")
        else:
            print(f"{d}: {info['cells']} cells, {info['uncovered']} looked up exactly; adds "
                  f"{total_rel - claim_rel:.3g} of range to the table's claimed {claim_rel:.3g} "
                  f"(claim {total_rel:.3g}, {total_rel / claim_rel:.3f}x)")
        steppers[f"{d} exact"] = controlled_stepper(replace(uni, lookup="exact"))
        steppers[f"{d} uniform"] = controlled_stepper(uni)
    print(f"\nper block step (one advance() call of n steps), CPU time, median (min) over {a.rounds} interleaved "
          "rounds; ratios of medians")
    for size in a.sizes.split(","):
        rows, cols = (int(v) for v in size.split("x"))
        model = flag_model(rows, cols)
        n = _steps(model.n_nodes)
        states = {k: initial_state(model) for k in steppers}
        times = {k: [] for k in steppers}
        with K.use("numba"):
            for k, st in steppers.items():
                states[k] = advance(st, model, states[k], DT, 2)       # compile / warm up
            order = list(steppers)
            for _ in range(a.rounds):
                random.shuffle(order)
                for k in order:
                    t0 = time.process_time()
                    states[k] = advance(steppers[k], model, states[k], DT, n)
                    times[k].append((time.process_time() - t0) / n)
        sym = statistics.median(times["symplectic"])
        print(f"\n## {size} ({n} steps a block)")
        print(f"   {'stepper':<24} {'median':>10} {'min':>10} {'/symplectic':>12} {'exact/uniform':>14}")
        for k in steppers:
            med = statistics.median(times[k])
            gain = ""
            if k.endswith(" uniform"):
                gain = f"{statistics.median(times[k[:-8] + ' exact']) / med:.2f}"
            print(f"   {k:<24} {med * 1e6:>8.1f}us {min(times[k]) * 1e6:>8.1f}us {med / sym:>12.2f} {gain:>14}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
