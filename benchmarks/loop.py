"""The user's edit-run loop, step by step, as wall time of the real command in a fresh process.

    python -m benchmarks loop                       # every step; cheap steps 5 times, heavy ones once
    python -m benchmarks loop --repeats 3 --heavy-repeats 2 --json after.json
    python -m benchmarks loop --before before.json  # a column of earlier figures beside the new ones
    python -m benchmarks loop --only startup,check  # some steps only

Each step is `python -m fuzzycloth ...` run from this checkout (PYTHONPATH = the checkout) in a
subprocess, timed from its start to its exit (wall clock; the CPU column is the child's user +
system time). Every step has its own output folder in a temporary directory, and the evaluator
cache (`FUZZYCLOTH_CACHE`) is a temporary one: empty for each cold build, full for the warm one
and for the steps after it (the paper design's evaluator and compare's other two designs are put
there untimed before a step that reads them).
Beside the steps whose work is stepping the cloth, the same number of steps of a bare fuzzy stepper
(the paper flag at 18x16, one call a step, timed in this process) is shown. The table gives
medians over the repeats and the load average before and after.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: name, label, arguments after `python -m fuzzycloth`, heavy (repeated --heavy-repeats times),
#: cache ("cold": an empty one per repeat; "warm": the shared one), plant steps it takes
#: ({out} is replaced by the repeat's output folder)
STEPS = (
    ("startup", "fuzzycloth --version", ["--version"], False, "warm", 0),
    ("help", "fuzzycloth run --help", ["run", "--help"], False, "warm", 0),
    ("check", "check rules/paper.yaml", ["check", "rules/paper.yaml"], False, "warm", 0),
    ("cold", "rules show paper, empty cache", ["rules", "show", "paper", "--quiet"], True, "cold", 0),
    ("warm", "rules show paper, full cache", ["rules", "show", "paper", "--quiet"], False, "warm", 0),
    ("run", "run paper_flag, 1 s (100 steps)",
     ["run", "paper_flag", "--quiet", "-o", "{out}", "--set", "stepper.duration=1.0",
      "--set", "outputs.cloth_times=[0.5, 1.0]"], False, "warm", 100),
    ("compare", "compare paper_flag paper tri5 tri9",
     ["compare", "paper_flag", "paper", "tri5", "tri9", "--quiet", "--workers", "2", "-o", "{out}"],
     True, "warm", 3 * 500),
    ("tune", "tune sanity (30 trials, 2 workers)",
     ["tune", "configs/tuning/sanity.yaml", "--quiet", "--workers", "2", "-o", "{out}"], True, "warm", 30 * 200),
)
#: rule files built (untimed) into the shared cache before `compare` is timed
COMPARE_OTHERS = ("tri5", "tri9")


def _env(cache: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["FUZZYCLOTH_CACHE"] = cache
    return env


def run_once(args: list, cache: str) -> tuple[float, float, int, str]:
    """Wall and CPU seconds of one `python -m fuzzycloth ARGS`, its exit status and the end of its stderr."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", *args], cwd=ROOT, env=_env(cache),
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, p.returncode, p.stderr.strip()[-400:]


_filled: set = set()


def _fill(shared: str, tmp: str, rules: str) -> None:
    """Put `rules`' evaluator into the shared cache, untimed: a copy of the cold step's cache
    for the paper design when there is one, else a build."""
    if rules in _filled or _cached(shared, rules):
        return
    _filled.add(rules)
    cold = Path(tmp) / "cold-cache-0"
    if rules == "paper" and cold.is_dir():
        shutil.copytree(cold, shared, dirs_exist_ok=True)
    else:
        run_once(["rules", "show", rules, "--quiet"], shared)


def _cached(cache: str, rules: str) -> bool:
    """Whether `rules show RULES` finds its evaluator in `cache` (its stderr shows no build)."""
    if not Path(cache).is_dir():
        return False
    wall, cpu, rc, err = run_once(["rules", "show", rules], cache)
    return rc == 0 and "building evaluator" not in err


def bare_stepper_step(cache: str, steps: int = 1000, rounds: int = 5) -> float:
    """Seconds per step of the paper design's fuzzy stepper on the 18x16 flag, one call a step
    (median over rounds, after a warm-up), with its evaluator read from `cache`."""
    os.environ["FUZZYCLOTH_CACHE"] = cache
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import cloth
    from fuzzycloth.plant import initial_state
    model = cloth.flag_model(18, 16)
    step = cloth.stepper_fn("fuzzy")
    s = initial_state(model)
    for _ in range(20):
        s = step(model, s, cloth.DT)
    times = []
    for _ in range(rounds):
        s = initial_state(model)
        t0 = time.perf_counter()
        for _ in range(steps):
            s = step(model, s, cloth.DT)
        times.append((time.perf_counter() - t0) / steps)
    return statistics.median(times)


def _fmt(s) -> str:
    if s is None:
        return "-"
    return f"{s * 1e3:.0f} ms" if s < 1 else f"{s:.2f} s" if s < 100 else f"{s:.0f} s"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks loop", description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the cheap steps (default 5)")
    ap.add_argument("--heavy-repeats", type=int, default=1,
                    help="repeats of the cold build, compare and tune (default 1)")
    ap.add_argument("--only", help=f"comma-separated steps to run, of {','.join(s[0] for s in STEPS)}")
    ap.add_argument("--json", help="also write the measurements to this JSON file")
    ap.add_argument("--before", help="a JSON file of an earlier run (--json) to show beside this one")
    ap.add_argument("--cache", help="start the shared evaluator cache as a copy of this folder (e.g. "
                                    "~/.cache/fuzzycloth), so that the warm steps need no untimed build first")
    a = ap.parse_args(argv)
    only = set(a.only.split(",")) if a.only else {s[0] for s in STEPS}
    unknown = only - {s[0] for s in STEPS}
    if unknown:
        ap.error(f"unknown step(s) {', '.join(sorted(unknown))}; steps: {', '.join(s[0] for s in STEPS)}")
    before = json.loads(Path(a.before).read_text())["steps"] if a.before else {}
    load0 = os.getloadavg()
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="fuzzycloth-loop-") as tmp:
        shared = str(Path(tmp) / "cache")
        if a.cache:
            shutil.copytree(Path(a.cache).expanduser(), shared)
        for name, label, args, heavy, cache, steps in STEPS:
            if name not in only:
                continue
            if (cache == "warm" and "show" in args) or name in ("run", "compare", "tune"):
                _fill(shared, tmp, "paper")
            if name == "compare":
                for other in COMPARE_OTHERS:
                    _fill(shared, tmp, other)
            walls, cpus, fail = [], [], None
            for i in range(a.heavy_repeats if heavy else a.repeats):
                out = str(Path(tmp) / f"{name}-{i}")
                use = str(Path(tmp) / f"cold-cache-{i}") if cache == "cold" else shared
                wall, cpu, rc, err = run_once([x.replace("{out}", out) for x in args], use)
                if rc != 0:
                    fail = f"exit {rc}: {err}"
                    break
                walls.append(wall)
                cpus.append(cpu)
            results[name] = {"label": label, "repeats": len(walls), "wall": statistics.median(walls) if walls else None,
                             "cpu": statistics.median(cpus) if cpus else None, "steps": steps, "failed": fail}
            print(f"  {label}: {_fmt(results[name]['wall'])}" + (f"  FAILED {fail}" if fail else ""),
                  file=sys.stderr, flush=True)
        per_step = bare_stepper_step(shared)
    load1 = os.getloadavg()
    width = max(len(r["label"]) for r in results.values())
    head = f"{'step':<{width}}  {'wall':>8}  {'CPU':>8}  {'n':>2}  {'bare stepper':>12}"
    if before:
        head += f"  {'before':>8}  {'before/now':>10}"
    print(f"# fuzzycloth edit-run loop: {os.cpu_count()} cores, python {sys.version.split()[0]}; load average "
          f"{', '.join(f'{x:.1f}' for x in load0)} before, {', '.join(f'{x:.1f}' for x in load1)} after")
    print(f"# medians of n repeats, each a fresh `python -m fuzzycloth` process; bare stepper = the same "
          f"number of steps of the paper design's fuzzy stepper at 18x16 ({per_step * 1e6:.1f} us a step) "
          f"in one process")
    print(head)
    for name, r in results.items():
        bare = _fmt(r["steps"] * per_step) if r["steps"] else "-"
        line = (f"{r['label']:<{width}}  {_fmt(r['wall']):>8}  {_fmt(r['cpu']):>8}  {r['repeats']:>2}  {bare:>12}")
        if before:
            b = before.get(name, {}).get("wall")
            ratio = f"{b / r['wall']:.1f}x" if b and r["wall"] else "-"
            line += f"  {_fmt(b):>8}  {ratio:>10}"
        print(line + (f"  FAILED {r['failed'][:200]}" if r["failed"] else ""))
    if results.get("tune", {}).get("steps"):
        print("# tune's bare stepper: the 30 trials' training steps only (not the baselines' or the validation's)")
    if a.json:
        Path(a.json).write_text(json.dumps({"load": [load0, load1], "bare_step": per_step, "steps": results},
                                           indent=2))
    return 1 if any(r["failed"] for r in results.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
