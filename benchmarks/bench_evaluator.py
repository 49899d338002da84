"""Evaluator speed and accuracy against skfuzzy, measured in one run.

    python benchmarks/bench_evaluator.py                # every rules/*.yaml, paper.yaml first
    python benchmarks/bench_evaluator.py --no-cache     # also time each evaluator's build
    python benchmarks/bench_evaluator.py rules/paper.yaml --sk-runs 9 --ev-runs 1000
    python benchmarks/bench_evaluator.py --two-inputs      # two-input rule bases: skfuzzy, vectorised, grid

For each rule file: 864 seeded inputs (the values one cloth step of 288 mass points x 3
components needs), drawn uniformly over the input universe where some rule fires (skfuzzy
raises where none does). skfuzzy's array `ControlSystemSimulation.compute()` on them is timed
(median of --sk-runs), then `Evaluator` on the same array (median of --ev-runs), and the
evaluator's largest deviation from skfuzzy is measured right there on those 864 inputs, next
to the deviation it measured itself on its held-out set when it was built. Deviations are
fractions of the output range.

Targets (for rules/paper.yaml): speed-up >= 1000x, deviation <= 1e-6 of the range.
The other designs are shown against the same figures for comparison; the exit status is 0
when rules/paper.yaml meets both targets, 1 otherwise.

--builds [FILE ...] prints instead the build times (the targets: rules/paper.yaml's table
<= 2 s CPU, every shipped one-input design <= 3 s, a two-input grid <= 5 s; a warm read): for
each file, the CPU and wall time of a cold Evaluator build in an empty temporary FUZZYCLOTH_CACHE
(a fresh folder per repeat; medians of --repeats; numba's compiled code is loaded first, outside
the timing) and of a warm read of the entry it wrote, with the load average before and after.
Default files: every rules/*.yaml and the two-input grid files (built with path="grid").

--two-inputs [FILE ...] prints instead, for two-input rule bases (default: TWO_INPUT_FILES), the
time per point of skfuzzy's compute(), of the exact vectorised path and of the grid lookup (when
the evaluator tabulated the rule base; otherwise why not), side by side on the same seeded
inputs, with their ratios and the grid's deviation from skfuzzy there.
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
        "design": path.name, "path": ev.path, "sk_ms": 1e3 * sk_s, "ev_ms": 1e3 * ev_s, "speed": speed,
        "dev_here": here, "dev_held": held, "held_points": ev.deviation.points,
        "build_s": build, "cached": ev.build_info.get("cached", False),
        "ok": speed >= SPEED_TARGET and here <= DEVIATION_TARGET and held <= DEVIATION_TARGET,
    }


TWO_INPUT_FILES = ["tests/fuzzy/grid_rules/tipper_small.yaml", "tests/fuzzy/grid_rules/tipper_small_mom.yaml",
                   "tests/fuzzy/good_rules/two_inputs.yaml", "tests/interop/data/fuzzylite/tipper.fis",
                   "tests/interop/data/fuzzylite/mam21.fis", "tests/interop/data/fuzzylite/shower.fis"]


def bench_two_inputs(path: Path, sk_runs: int, ev_runs: int) -> dict:
    """Two-input evaluation per point, side by side on the same N_INPUTS seeded inputs:
    skfuzzy's array compute(), the exact vectorised path (Evaluator(path='exact')) and the
    grid lookup (Evaluator(path='grid'), when it tabulated the rule base; else '-'), each a
    median over its runs; and the grid's deviation from skfuzzy on those inputs."""
    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.grid import bilinear_numba
    from fuzzycloth.fuzzy.inference import Prepared
    from fuzzycloth.fuzzy.rulefile import check_rules

    spec = check_rules(path).spec
    t0 = time.perf_counter()
    auto = Evaluator(spec, path="grid")
    build = time.perf_counter() - t0
    exact = Evaluator(spec, path="exact")
    x = seeded_inputs(spec, Prepared(spec), N_INPUTS, SEED)
    sk_s, ref = time_skfuzzy(compile_spec(spec).control_system, x, sk_runs)
    vec_s, vec = time_evaluator(exact, x, max(5, ev_runs // 20))
    row = {"design": path.name, "defuzz": "/".join(sorted({o.defuzzify for o in spec.outputs})),
           "sk_us": 1e6 * sk_s / N_INPUTS, "vec_us": 1e6 * vec_s / N_INPUTS, "path": auto.path,
           "build_s": build, "cached": auto.build_info.get("grid", {}).get("cached", False),
           "vec_dev": max(float(np.max(np.abs(vec[o.name] - ref[o.name]))) / (o.universe[1] - o.universe[0])
                          for o in spec.outputs)}
    if auto.path == "grid":
        grid_s, got = time_evaluator(auto, x, ev_runs)
        g = auto.grid_table
        a, b = spec.input_names
        kernel = []
        for _ in range(ev_runs):
            t1 = time.perf_counter()
            for v in g.values.values():
                bilinear_numba(g.xs, g.ys, v, x[a], x[b])
            kernel.append(time.perf_counter() - t1)
        row.update(grid_us=1e6 * grid_s / N_INPUTS, kernel_us=1e6 * statistics.median(kernel) / N_INPUTS,
                   grid_dev=max(float(np.max(np.abs(got[o.name] - ref[o.name]))) / (o.universe[1] - o.universe[0])
                                for o in spec.outputs),
                   bound=auto.deviation.bound_worst_rel, lines="x".join(map(str, g.xs.shape + g.ys.shape)))
    else:
        row.update(note=auto.build_info.get("grid_refused", ""))
    return row


def print_two_inputs(files, sk_runs: int, ev_runs: int) -> None:
    print(f"\ntwo-input rule bases, per point on {N_INPUTS} seeded inputs (medians: skfuzzy compute() of "
          f"{sk_runs}, vectorised path of {max(5, ev_runs // 20)}, grid of {ev_runs}):")
    head = (f"{'design':<22} {'defuzz':<9} {'skfuzzy us':>10} {'vectorised us':>13} {'grid us':>9} "
            f"{'kernel us':>9} {'sk/vec':>7} {'vec/grid':>9} {'sk/grid':>8} {'grid dev':>9} {'bound':>9} "
            f"{'lines':>8} {'build s':>9}")
    print(head)
    print("-" * len(head))
    notes = []
    for f in files:
        r = bench_two_inputs(Path(f), sk_runs, ev_runs)
        build = f"{r['build_s']:.1f}" + (" (c)" if r["cached"] else "")
        if r["path"] == "grid":
            print(f"{r['design']:<22} {r['defuzz']:<9} {r['sk_us']:>10.1f} {r['vec_us']:>13.2f} {r['grid_us']:>9.4f} "
                  f"{r['kernel_us']:>9.4f} {r['sk_us'] / r['vec_us']:>6.1f}x {r['vec_us'] / r['grid_us']:>8.0f}x "
                  f"{r['sk_us'] / r['grid_us']:>7.0f}x {r['grid_dev']:>9.2e} {r['bound']:>9.2e} {r['lines']:>8} "
                  f"{build:>9}", flush=True)
        else:
            print(f"{r['design']:<22} {r['defuzz']:<9} {r['sk_us']:>10.1f} {r['vec_us']:>13.2f} {'-':>9} {'-':>9} "
                  f"{r['sk_us'] / r['vec_us']:>6.1f}x {'-':>9} {'-':>8} {'-':>9} {'-':>9} {'-':>8} {build:>9}",
                  flush=True)
            notes.append(f"  {r['design']}: not tabulated: {r['note']}")
    print("grid us: Evaluator.evaluate (input checks included) on the grid; kernel us: the compiled bilinear lookup "
          "alone, every output;")
    print("grid dev: max |grid - skfuzzy| on these inputs; bound: the bound the grid claims (both fractions of the "
          "output range); build s: the auto evaluator's construction ((c): its grid loaded from the cache).")
    for n in notes:
        print(n)


GRID_FILES = ["tests/fuzzy/grid_rules/tipper_small.yaml", "tests/fuzzy/grid_rules/tipper_small_mom.yaml"]
BUILD_TARGETS = {"paper.yaml": 2.0, "one-input": 3.0, "grid": 5.0}


def time_builds(path: Path, repeats: int) -> dict:
    """Medians of a cold build (CPU and wall seconds) and of a warm read of its cache entry."""
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    spec = load_rules(path)
    how = "grid" if len(spec.inputs) == 2 else "auto"
    cold, warm, ev = [], [], None
    for _ in range(repeats):
        d = tempfile.mkdtemp(prefix="fuzzycloth-bench-")
        os.environ["FUZZYCLOTH_CACHE"] = d
        try:
            for kind, out in (("cold", cold), ("warm", warm)):
                c0, w0 = time.process_time(), time.perf_counter()
                ev = Evaluator(spec, path=how)
                out.append((time.process_time() - c0, time.perf_counter() - w0))
                assert ev.build_info.get("cached", False) == (kind == "warm"), (kind, ev.build_info)
        finally:
            shutil.rmtree(d, ignore_errors=True)
    med = lambda rows, i: statistics.median(r[i] for r in rows)  # noqa: E731
    return {"design": path.name, "path": ev.path, "inputs": len(spec.inputs), "cold_cpu": med(cold, 0),
            "cold_wall": med(cold, 1), "warm_cpu": med(warm, 0), "warm_wall": med(warm, 1),
            "bound": ev.deviation.bound_worst_rel}


def print_builds(files, repeats: int) -> int:
    try:      # the compiled exact path's machine code, from numba's cache (or compiled now), not timed
        from fuzzycloth.fuzzy import defuzz_numba  # noqa: F401
        import numba  # noqa: F401
    except ImportError:
        pass
    print(f"evaluator builds, medians of {repeats} (cold: an empty FUZZYCLOTH_CACHE; warm: reading the entry "
          f"it wrote); load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    head = (f"{'design':<24} {'path':<8} {'cold CPU s':>10} {'cold wall s':>11} {'warm CPU s':>10} "
            f"{'warm wall s':>11} {'bound':>9}  target")
    print(head)
    print("-" * len(head))
    ok = True
    for f in files:
        r = time_builds(Path(f), repeats)
        target = BUILD_TARGETS["paper.yaml"] if r["design"] == PAPER else \
            BUILD_TARGETS["grid" if r["inputs"] == 2 else "one-input"]
        met = r["cold_cpu"] <= target
        ok &= met
        print(f"{r['design']:<24} {r['path']:<8} {r['cold_cpu']:>10.2f} {r['cold_wall']:>11.2f} "
              f"{r['warm_cpu']:>10.3f} {r['warm_wall']:>11.3f} {r['bound']:>9.2e}  <= {target:g} s CPU "
              f"{'meets' if met else 'misses'}", flush=True)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0 if ok else 1


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="*", help="rule files (default: rules/*.yaml)")
    p.add_argument("--sk-runs", type=int, default=5, help="skfuzzy compute() runs, median taken (>= 5)")
    p.add_argument("--ev-runs", type=int, default=200, help="evaluator runs, median taken (>= 200)")
    p.add_argument("--two-inputs", nargs="*", metavar="FILE", default=None,
                   help="only the two-input table: skfuzzy, the vectorised path and the grid lookup per point, "
                        "side by side (default files: " + ", ".join(Path(f).name for f in TWO_INPUT_FILES) + ")")
    p.add_argument("--builds", nargs="*", metavar="FILE", default=None,
                   help="only the build times: cold (empty cache) and warm, CPU and wall, medians of --repeats "
                        "(default files: rules/*.yaml and " + ", ".join(Path(f).name for f in GRID_FILES) + ")")
    p.add_argument("--repeats", type=int, default=3, help="repeats of each build for --builds (median taken)")
    p.add_argument("--no-cache", action="store_true",
                   help="build every evaluator from scratch (FUZZYCLOTH_CACHE set to a temporary directory) "
                        "and report the build time")
    args = p.parse_args(argv)
    if args.sk_runs < 5 or args.ev_runs < 200:
        p.error("--sk-runs must be >= 5 and --ev-runs >= 200")
    files = [Path(f) for f in args.files] or sorted((ROOT / "rules").glob("*.yaml"),
                                                    key=lambda f: (f.name != PAPER, f.name))
    if args.builds is not None:
        return print_builds([Path(f) for f in args.builds] or files + [ROOT / f for f in GRID_FILES],
                            max(1, args.repeats))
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
    if args.two_inputs is not None:
        try:
            print_two_inputs([ROOT / f for f in (args.two_inputs or TWO_INPUT_FILES)], args.sk_runs, args.ev_runs)
        finally:
            if tmp:
                shutil.rmtree(tmp, ignore_errors=True)
        return 0
    print(f"targets (rules/{PAPER}): speed-up >= {SPEED_TARGET:g}x, deviation <= {DEVIATION_TARGET:g} of output range")
    print()
    head = (f"{'design':<20} {'path':<8} {'skfuzzy ms':>11} {'evaluator ms':>13} {'speed-up':>10} "
            f"{'dev (864)':>10} {'dev (held-out)':>15} {'build s':>9}  vs the paper targets")
    print(head)
    print("-" * len(head))
    rows = []
    try:
        for f in files:
            r = bench(f, args.sk_runs, args.ev_runs)
            rows.append(r)
            build = f"{r['build_s']:.2f}" + (" (c)" if r["cached"] else "")
            print(f"{r['design']:<20} {r['path']:<8} {r['sk_ms']:>11.1f} {r['ev_ms']:>13.4f} {r['speed']:>9.0f}x "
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
