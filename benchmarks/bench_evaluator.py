"""Evaluator speed and accuracy against skfuzzy, measured in one run.

    python benchmarks/bench_evaluator.py                # every rules/*.yaml, paper.yaml first
    python benchmarks/bench_evaluator.py --no-cache     # also time each evaluator's build
    python benchmarks/bench_evaluator.py rules/paper.yaml --sk-runs 9 --ev-runs 1000

For each rule file: 864 seeded inputs (the values one cloth step of 288 mass points x 3
components needs), drawn uniformly over the input universe where some rule fires (skfuzzy
raises where none does). skfuzzy's array `ControlSystemSimulation.compute()` on them is timed
(median of --sk-runs), then `Evaluator` on the same array (median of --ev-runs), and the
evaluator's largest deviation from skfuzzy is measured right there on those 864 inputs, next
to the deviation it measured itself on its held-out set when it was built. Deviations are
fractions of the output range.

Targets (issue 2, for rules/paper.yaml): speed-up >= 1000x, deviation <= 1e-6 of the range.
The other designs are shown against the same figures for comparison; the exit status is 0
when rules/paper.yaml meets both targets, 1 otherwise.
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

N_INPUTS = 864
SEED = 20261215
SPEED_TARGET = 1000.0
DEVIATION_TARGET = 1e-6
PAPER = "paper.yaml"


def seeded_inputs(spec, prep, n: int, seed: int) -> dict:
    """n input vectors, uniform over the universes, keeping only those where a rule of every
    output fires (rejection sampling, so the draw is the same for every design with no gaps)."""
    rng = np.random.default_rng(seed)
    kept = {v.name: np.empty(0) for v in spec.inputs}
    while len(next(iter(kept.values()))) < n:
        x = {v.name: rng.uniform(*v.universe, n) for v in spec.inputs}
        act = prep.activations(x)
        ok = np.all([prep.fired(act, o.name) for o in spec.outputs], axis=0)
        kept = {k: np.r_[kept[k], x[k][ok]] for k in kept}
    return {k: v[:n] for k, v in kept.items()}


def time_skfuzzy(control_system, x: dict, runs: int):
    from skfuzzy import control as ctrl
    times, out = [], None
    for _ in range(runs):
        sim = ctrl.ControlSystemSimulation(control_system, cache=False)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for name, value in x.items():
                sim.input[name] = value
            t0 = time.perf_counter()
            sim.compute()
            times.append(time.perf_counter() - t0)
        out = {k: np.asarray(v, dtype=float) for k, v in sim.output.items()}
    return statistics.median(times), out


def time_evaluator(ev, x: dict, runs: int):
    ev.evaluate(x)  # warm up
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = ev.evaluate(x)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench(path: Path, sk_runs: int, ev_runs: int) -> dict:
    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.inference import Prepared
    from fuzzycloth.fuzzy.rulefile import load_rules

    spec = load_rules(path)
    t0 = time.perf_counter()
    ev = Evaluator(spec)
    build = time.perf_counter() - t0
    x = seeded_inputs(spec, Prepared(spec), N_INPUTS, SEED)
    sk_s, ref = time_skfuzzy(compile_spec(spec).control_system, x, sk_runs)
    ev_s, got = time_evaluator(ev, x, ev_runs)
    here = max(float(np.max(np.abs(got[o.name] - ref[o.name]))) / (o.universe[1] - o.universe[0])
               for o in spec.outputs)
    held = ev.deviation.worst_rel
    speed = sk_s / ev_s
    return {
        "design": path.name, "method": ev.method, "sk_ms": 1e3 * sk_s, "ev_ms": 1e3 * ev_s, "speed": speed,
        "dev_here": here, "dev_held": held, "held_points": ev.deviation.points,
        "build_s": build, "cached": ev.build_info.get("cached", False),
        "ok": speed >= SPEED_TARGET and here <= DEVIATION_TARGET and held <= DEVIATION_TARGET,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="*", help="rule files (default: rules/*.yaml)")
    p.add_argument("--sk-runs", type=int, default=5, help="skfuzzy compute() runs, median taken (>= 5)")
    p.add_argument("--ev-runs", type=int, default=200, help="evaluator runs, median taken (>= 200)")
    p.add_argument("--no-cache", action="store_true",
                   help="build every evaluator from scratch (FUZZYCLOTH_CACHE set to a temporary directory) "
                        "and report the build time")
    args = p.parse_args(argv)
    if args.sk_runs < 5 or args.ev_runs < 200:
        p.error("--sk-runs must be >= 5 and --ev-runs >= 200")
    files = [Path(f) for f in args.files] or sorted((ROOT / "rules").glob("*.yaml"),
                                                    key=lambda f: (f.name != PAPER, f.name))
    tmp = None
    if args.no_cache:
        tmp = tempfile.mkdtemp(prefix="fuzzycloth-bench-")
        os.environ["FUZZYCLOTH_CACHE"] = tmp

    import skfuzzy
    print(f"fuzzycloth evaluator benchmark: {N_INPUTS} seeded inputs (seed {SEED}), skfuzzy compute() median of "
          f"{args.sk_runs}, evaluator median of {args.ev_runs}")
    print(f"python {platform.python_version()}, numpy {np.__version__}, scikit-fuzzy {skfuzzy.__version__}, "
          f"{platform.machine()} x{os.cpu_count()}; evaluator cache: "
          f"{'off (fresh builds in ' + tmp + ')' if tmp else os.environ.get('FUZZYCLOTH_CACHE', '~/.cache/fuzzycloth')}")
    print(f"targets (rules/{PAPER}): speed-up >= {SPEED_TARGET:g}x, deviation <= {DEVIATION_TARGET:g} of output range")
    print()
    head = (f"{'design':<20} {'method':<8} {'skfuzzy ms':>11} {'evaluator ms':>13} {'speed-up':>10} "
            f"{'dev (864)':>10} {'dev (held-out)':>15} {'build s':>9}  vs the paper targets")
    print(head)
    print("-" * len(head))
    rows = []
    try:
        for f in files:
            r = bench(f, args.sk_runs, args.ev_runs)
            rows.append(r)
            build = f"{r['build_s']:.2f}" + (" (c)" if r["cached"] else "")
            print(f"{r['design']:<20} {r['method']:<8} {r['sk_ms']:>11.1f} {r['ev_ms']:>13.4f} {r['speed']:>9.0f}x "
                  f"{r['dev_here']:>10.2e} {r['dev_held']:>10.2e} ({r['held_points']}) {build:>9}  "
                  f"{('PASS' if r['ok'] else 'FAIL') if r['design'] == PAPER else ('meets' if r['ok'] else 'misses')}",
                  flush=True)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    print()
    print("dev (864): max |evaluator - skfuzzy| on the 864 inputs above; dev (held-out): the evaluator's own")
    print("measurement when built (number of held-out inputs in brackets); both as fractions of the output range.")
    print("build s: time to construct the Evaluator ((c) = loaded from the cache; --no-cache to time real builds).")
    paper = [r for r in rows if r["design"] == PAPER]
    if paper:
        r = paper[0]
        print(f"\nrules/{PAPER}: speed-up {r['speed']:.0f}x (target >= {SPEED_TARGET:g}x) "
              f"{'PASS' if r['speed'] >= SPEED_TARGET else 'FAIL'}; largest deviation "
              f"{max(r['dev_here'], r['dev_held']):.2e} of range (target <= {DEVIATION_TARGET:g}) "
              f"{'PASS' if max(r['dev_here'], r['dev_held']) <= DEVIATION_TARGET else 'FAIL'}")
        return 0 if r["ok"] else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
