"""Cloth step benchmarks: one command, one printed table, everything side by side.

    python -m benchmarks                      # 18x16, 64x64, 128x128, 512x512; memory run of 300 steps
    python -m benchmarks --quick              # 18x16, 64x64, 128x128, fewer repeats, 50-step memory run
    python -m benchmarks --sizes 18x16,128x128 --steppers symplectic,fuzzy
    python -m benchmarks --memory-steps 10000 # the long memory run (512x512, in a subprocess)
    python -m benchmarks --cold-jit           # also time numba's compilation from an empty cache

The cloth is the paper's flag topology (structural + shear + bend springs, k = 180, m = 0.3,
spacing 1, gravity, drag 3, wind (2, 0, 0.1), two pins), on each grid. Every candidate at a
size (our steppers on the compiled kernels, the same steppers on the numpy reference, on one
thread and on two, warp-lang's CPU step when installed) is timed in the same process, in
interleaved rounds (one block of steps of each in turn), so that the load of a shared machine
falls on all of them alike; the table shows per-step median, min and max over the rounds and
the ratios of medians. JIT compilation never falls inside a timing: every candidate takes
warm-up steps first, and the compile (or cache load) time is reported on its own.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stdout
from io import StringIO
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SIZES = ((18, 16), (64, 64), (128, 128), (512, 512))
STEPPERS = ("forward", "symplectic", "fuzzy", "implicit")
DT = 0.01
#: the clock the per-step times are read from: "wall" (time.perf_counter) or "cpu"
#: (time.thread_time: the CPU time of the thread that runs the step, so time spent waiting for a
#: core on a shared machine is not counted, nor are numba's worker threads, which spin for a
#: while after a two-thread candidate's parallel region (GOMP_SPINCOUNT) and which the process's
#: CPU time would charge to the next one-thread candidate; every one-thread candidate, ours,
#: warp-lang's CPU launches, the plain loop and the copy, runs in the calling thread; the
#: two-thread rows always use the wall clock, since CPU time sums the threads)
CLOCK = {"wall": time.perf_counter, "cpu": time.thread_time}
_clock = time.perf_counter
RULES = ROOT / "rules" / "paper.yaml"
SCENE = ROOT / "configs" / "paper_flag.yaml"
#: implicit Euler is timed up to this many nodes (the numpy/splu reference up to the second)
IMPLICIT_MAX_NODES, IMPLICIT_REF_MAX_NODES = 128 * 128, 128 * 128


def flag_model(rows: int, cols: int):
    from fuzzycloth.plant import Drag, FamilySpec, Gravity, Wind, build_cloth
    fam = {"structural": FamilySpec(180.0), "shear": FamilySpec(180.0), "bend": FamilySpec(180.0)}
    return build_cloth(rows, cols, 1.0, 0.3, fam, origin=(0, 0, 0), axis_i=(1, 0, 0), axis_j=(0, -1, 0),
                       pins=[0, cols - 1], forces=[Gravity((0, -9.81, 0)), Drag(3.0), Wind((2.0, 0.0, 0.1))])


_EVALUATOR = None


def fuzzy_controller():
    global _EVALUATOR
    from fuzzycloth.control import controller_from_evaluator
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    if _EVALUATOR is None:
        _EVALUATOR = Evaluator(load_rules(RULES))
    return controller_from_evaluator(_EVALUATOR, "effective_force", "displacement")


def stepper_fn(name: str):
    from fuzzycloth.control import controlled_stepper
    from fuzzycloth.plant import STEPPERS as PS
    if name == "fuzzy":
        return controlled_stepper(fuzzy_controller())
    return PS[{"forward": "forward_euler", "symplectic": "symplectic_euler", "implicit": "implicit_euler"}[name]]


class Candidate:
    """One thing to time: advances its own state in blocks of `block` steps."""

    def __init__(self, label, model, step, *, kernels="numba", threads=1, block=1, warp=None, advance=False,
                 copy=None):
        from fuzzycloth.plant import initial_state
        self.label, self.model, self.step, self.kernels = label, model, step, kernels
        self.threads, self.block, self.warp, self.advance, self.copy = threads, block, warp, advance, copy
        self.state = self.start = initial_state(model)
        self.times: list[float] = []
        self.stats: list = []

    def run_block(self) -> None:
        from fuzzycloth.plant import kernels as K
        clock = _clock if self.threads == 1 else time.perf_counter
        if self.warp is not None:
            t0 = clock()
            for _ in range(self.block):
                self.warp.step(DT)
            self.times.append((clock() - t0) / self.block)
            return
        if self.copy is not None:
            K.set_threads(self.threads)
            src, dst, fn = self.copy
            t0 = clock()
            for _ in range(self.block):
                fn(src, dst)
            self.times.append((clock() - t0) / self.block)
            return
        K.set_threads(self.threads)
        with K.use(self.kernels):
            s = self.state
            if self.advance:
                from fuzzycloth.plant.steppers import advance
                t0 = clock()
                s = advance(self.step, self.model, s, DT, self.block)
                self.times.append((clock() - t0) / self.block)
                if not (np.isfinite(s.x).all() and np.isfinite(s.v).all() and np.isfinite(s.f_eff).all()):
                    s = self.start      # forward Euler diverged (the block stopped there): start again
                self.state = s
                return
            t0 = clock()
            for _ in range(self.block):
                try:
                    s = self.step(self.model, s, DT)
                except ValueError:  # forward Euler diverges on the flag: steppers refuse a non-finite state,
                    s = self.start  # so time it from the start again (a step of a finite state)
            self.times.append((clock() - t0) / self.block)
        if s.solve is not None:
            self.stats.append(s.solve)
        self.state = s

    @property
    def median(self) -> float:
        return statistics.median(self.times)


def _block_for(model, kernels: str) -> int:
    """Steps per timed block: enough that a block takes ~2 ms on the fast path."""
    per_step = 1e-8 * model.n_springs * (20 if kernels == "numpy" else 1)
    return max(1, int(2e-3 / max(per_step, 1e-6)))


def _copy_kernels():
    from numba import njit, prange

    @njit(cache=True)
    def copy1(src, dst):
        for i in range(src.shape[0]):
            dst[i] = src[i]

    @njit(cache=True, parallel=True)
    def copy2(src, dst):
        for i in prange(src.shape[0]):
            dst[i] = src[i]

    return copy1, copy2


#: the arithmetic floor's in-cache buffer (16 KB: it stays in L1, so no memory traffic is timed)
FLOOR_CHUNK = 2048


def _floor_kernel():
    from numba import njit

    @njit(cache=True)
    def sqrt_div(src, dst, reps, rest):
        """One IEEE square root and one division per element, reps times over an L1-resident
        buffer: the two operations every spring of a step needs (its length, then 1 / length),
        vectorised, with nothing else: the kernel's own form (length = sqrt, then 1 / length
        unless the length is ~0). (Shifting the input per pass kept the compiler from
        vectorising it.)"""
        for r in range(reps + 1):
            n = src.shape[0] if r < reps else rest       # reps full passes, then `rest` elements
            for j in range(n):
                length = math.sqrt(src[j])
                dst[j] = 1.0 / length if length > 1e-300 else 0.0

    return sqrt_div


def floor_candidate(model, blk):
    """The arithmetic floor of a step (as many sqrt + divide as the model has springs), timed as
    a candidate beside the others; its median is seconds per step."""
    fn = _floor_kernel()
    reps, rest = divmod(model.n_springs, FLOOR_CHUNK)      # exactly one sqrt and one divide per spring
    src = np.random.default_rng(2).uniform(0.5, 2.0, FLOOR_CHUNK)
    return Candidate("sqrt + divide per spring", model, None, block=max(4, blk),
                     copy=(src, np.empty_like(src), lambda a, b: fn(a, b, reps, rest)))


def step_bytes(model, name: str, block: bool) -> int:
    """Bytes a stencil step must move at least (each array read or written once per step;
    write-allocate not counted, as STREAM does not): symplectic / forward Euler read x, v and
    write x', v' (and f_eff' = m v'/dt on a single step or a block's last); the fuzzy (controlled)
    step reads x, v, f_eff and writes all three. Plus the pinned flags (1 byte a node), and the
    masses when they differ."""
    n = model.n_nodes
    arrays = {"symplectic": 4 if block else 5, "forward": 4 if block else 5, "fuzzy": 6}.get(name)
    if arrays is None or model.stencil is None:
        return 0
    extra = n + (0 if model.stencil.mass == model.stencil.mass else 8 * n)
    return arrays * 24 * n + extra


def compile_times(cold: bool) -> dict:
    """Seconds to get each compiled step ready on 18x16: in a fresh subprocess, with numba's
    cache as it is (a cache load, usually) or, with cold=True, with an empty cache
    (a full compilation)."""
    code = (
        "import time, sys, json\n"
        f"sys.path.insert(0, {str(ROOT)!r}); sys.path.insert(0, {str(ROOT / 'benchmarks')!r})\n"
        "t0 = time.perf_counter()\n"
        "import cloth as B\n"
        "from fuzzycloth.plant import initial_state, kernels as K\n"
        "t_import = time.perf_counter() - t0\n"
        "m = B.flag_model(18, 16); out = {'import': t_import}\n"
        "for name in ('symplectic', 'forward', 'fuzzy', 'implicit'):\n"
        "    f = B.stepper_fn(name); s = initial_state(m)\n"
        "    t0 = time.perf_counter(); f(m, s, 0.01); out[name] = time.perf_counter() - t0\n"
        "print(json.dumps(out))\n"
    )
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            env["NUMBA_CACHE_DIR"] = tmp
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        return {"error": p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "failed"}
    return json.loads(p.stdout.strip().splitlines()[-1])


def memory_run(steps: int, grid=(512, 512)) -> dict:
    """Peak resident memory of a run of `steps` steps of the paper flag scene on `grid`, in a
    subprocess (run_case if present, else scene.run.simulate). `baseline_mib`: the interpreter
    with fuzzycloth, numpy, numba and the compiled kernels loaded (a 4x4 scene built and stepped),
    before the big model exists; then a 2-step run of the big scene compiles whatever numba's
    cache lacks for it, and the peak is reset (Linux: /proc/self/clear_refs) before the measured
    run; `arrays_mib`: the model's arrays (rest positions, masses, springs)
    plus one state (x, v, f_eff); the target is peak <= baseline + 3 x arrays."""
    code = (
        "import sys, json, resource, time\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "import numpy as np\n"
        "from fuzzycloth.scene.config import load_scene\n"
        "from fuzzycloth.scene import run as R\n"
        "from fuzzycloth.scene.build import build\n"
        "def rss():\n"
        "    for line in open('/proc/self/status'):\n"
        "        if line.startswith('VmRSS:'): return int(line.split()[1]) / 1024\n"
        f"steps = {int(steps)}\n"
        "def scene_for(grid, n):\n"
        f"    ov = {scene_overrides(*grid)!r} if grid == {tuple(grid)!r} else {scene_overrides(4, 4)!r}\n"
        f"    ov = ov + ['reference.method=none', 'stepper.duration=' + repr(n * {DT}),\n"
        "          'outputs.cloth_times=[' + repr(n * 0.25 * 0.01) + ', ' + repr(n * 0.01) + ']']\n"
        f"    return load_scene({str(SCENE)!r}, ov)\n"
        "def hwm():\n"
        "    for line in open('/proc/self/status'):\n"
        "        if line.startswith('VmHWM:'): return int(line.split()[1]) / 1024\n"
        "go = R.run_case if hasattr(R, 'run_case') else R.simulate\n"
        "small = scene_for((4, 4), 3)\n"
        "go(small, progress=False)\n"
        "base = rss()\n"
        "base_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
        "# a 2-step run of the big scene first: whatever numba still compiles for it (a cache miss)\n"
        "# is compiled here, and the peak is then reset (/proc/self/clear_refs), so the run's peak\n"
        "# counts the run, not the compiler\n"
        f"go(scene_for({tuple(grid)!r}, 2), progress=False)\n"
        "import gc; gc.collect()\n"
        "warm_peak = hwm()\n"
        "try:\n"
        "    open('/proc/self/clear_refs', 'w').write('5'); reset = True\n"
        "except OSError:\n"
        "    reset = False\n"
        "after_warm = rss()\n"
        f"scene = scene_for({tuple(grid)!r}, steps)\n"
        "b = build(scene)\n"
        "m = b.model\n"
        "model_b = sum(a.nbytes for a in (m.rest_positions, m.mass, m.spring_i, m.spring_j, m.rest_length, m.stiffness, m.spring_damping, m.spring_family))\n"
        "state_b = sum(a.nbytes for a in (b.state.x, b.state.v, b.state.f_eff))\n"
        "t0 = time.perf_counter()\n"
        "if hasattr(R, 'run_case'):\n"
        "    res = R.run_case(scene, progress=False, built=b); how = 'run_case'; done = res.get('steps')\n"
        "else:\n"
        "    res = R.simulate(scene, progress=False, built=b); how = 'simulate'; done = steps\n"
        "wall = time.perf_counter() - t0\n"
        "peak = hwm() if reset else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
        "print(json.dumps({'how': how, 'steps': int(done) if done is not None else None, 'peak_mib': peak,\n"
        "                  'peak_reset': reset, 'warmup_peak_mib': warm_peak, 'after_warmup_mib': after_warm,\n"
        "                  'baseline_mib': base, 'baseline_peak_mib': base_peak, 'model_mib': model_b / 2**20,\n"
        "                  'state_mib': state_b / 2**20, 'arrays_mib': (model_b + state_b) / 2**20, 'wall_s': wall}))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if p.returncode != 0:
        tail = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "failed"
        return {"error": tail}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["budget_mib"] = out["baseline_mib"] + 3 * out["arrays_mib"]
    return out


def scene_overrides(rows: int, cols: int) -> list:
    """--set overrides that put configs/paper_flag.yaml on a rows x cols grid (pins at the
    hoist corners, as flag_model; the probe in the middle)."""
    return [f"cloth.grid=[{rows}, {cols}]", f"pins=[{{node: [0, 0]}}, {{node: [0, {cols - 1}]}}]",
            f"probes.nodes=[[{rows // 2}, {cols // 2}]]"]


def build_times(rows: int, cols: int, repeats: int) -> dict:
    """build_cloth alone, and a whole scene build (scene.build.build: model, state, fuzzy
    controller from its cached evaluator, calibration), medians."""
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    scene = load_scene(SCENE, scene_overrides(rows, cols))
    out = {"cloth": [], "scene": []}
    for _ in range(repeats):
        t0 = time.perf_counter()
        flag_model(rows, cols)
        out["cloth"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        build(scene)
        out["scene"].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in out.items()}


def fit_exponent(springs, times) -> float | None:
    if len(springs) < 2:
        return None
    return float(np.polyfit(np.log(springs), np.log(times), 1)[0])


def _fmt_t(s: float) -> str:
    if s >= 1.0:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e6:.3g} us"


def _fmt_r(r) -> str:
    return "—" if r is None else f"{r[0]:.2f} ({r[1]:.2f})"


RUN_STEPS = 1000          # the small-grid target: a 1,000-step run, one call against 1,000 launches
BLOCKED = ("forward", "symplectic", "fuzzy")


def bench_size(rows, cols, steppers, rounds, *, warp_ok, two_threads, quick):
    """Candidates keyed (stepper, kernels, threads, variant): variant "" = one stepper call per
    step, "block" = advance() over a block of steps in one compiled call, "run" = a RUN_STEPS-step
    run (ours in one advance() call, warp-lang's RUN_STEPS launches), "copy" = the STREAM-like copy
    of as many bytes as a symplectic block step must move."""
    from fuzzycloth.plant import kernels as K
    model = flag_model(rows, cols)
    n = model.n_nodes
    cands = {}
    big = model.n_springs >= K.PARALLEL_MIN_SPRINGS
    blk = _block_for(model, "numba")
    for name in steppers:
        if name == "implicit" and n > IMPLICIT_MAX_NODES:
            continue
        f = stepper_fn(name)
        cands[(name, "numba", 1, "")] = Candidate(f"{name}", model, f, block=blk)
        if name in BLOCKED and model.stencil is not None:
            cands[(name, "numba", 1, "block")] = Candidate(f"{name} block", model, f, block=max(blk, 4), advance=True)
        if name != "implicit" or n <= IMPLICIT_REF_MAX_NODES:
            nb = 1 if name == "implicit" else _block_for(model, "numpy")
            cands[(name, "numpy", 1, "")] = Candidate(f"{name} numpy", model, f, kernels="numpy", block=nb)
        if two_threads and name in ("symplectic", "fuzzy") and big:
            cands[(name, "numba", 2, "")] = Candidate(f"{name} 2 threads", model, f, threads=2, block=blk)
            if model.stencil is not None:
                cands[(name, "numba", 2, "block")] = Candidate(f"{name} block 2 threads", model, f, threads=2,
                                                               block=max(blk, 4), advance=True)
        if name in ("symplectic", "fuzzy") and n <= 1000 and model.stencil is not None:
            cands[(name, "numba", 1, "run")] = Candidate(f"{name} {RUN_STEPS}-step run", model, f, block=RUN_STEPS,
                                                         advance=True)
    if warp_ok:
        from warp_cloth import WarpCloth
        with redirect_stdout(StringIO()):
            w = WarpCloth(model)
            w.step(DT)
        cands[("warp", "warp", 1, "")] = Candidate("warp-lang CPU", model, None, warp=w, block=blk)
        if n <= 1000:
            with redirect_stdout(StringIO()):
                w2 = WarpCloth(model)
            cands[("warp", "warp", 1, "run")] = Candidate(f"warp-lang {RUN_STEPS} launches", model, None, warp=w2,
                                                          block=RUN_STEPS)
    from plain_loop import PlainCloth
    pc = PlainCloth(model)
    pc.step(DT)
    cands[("plain", "plain", 1, "")] = Candidate("plain numba loop", model, None, warp=pc, block=blk)
    nbytes = step_bytes(model, "symplectic", True)
    if nbytes:
        copy1, copy2 = _copy_kernels()
        half = max(1, nbytes // 16)
        for thr, fn in ((1, copy1), (2, copy2)) if (two_threads and big) else ((1, copy1),):
            src = np.random.default_rng(0).standard_normal(half)
            dst = np.empty_like(src)
            cands[("copy", "numba", thr, "copy")] = Candidate(f"copy {thr} thread", model, None, threads=thr,
                                                              block=max(4, blk), copy=(src, dst, fn))
        src = np.random.default_rng(1).standard_normal(half)
        cands[("copy", "numpy", 1, "copy")] = Candidate("numpy copyto", model, None, block=max(4, blk),
                                                        copy=(src, np.empty_like(src), np.copyto))
        cands[("floor", "numba", 1, "floor")] = floor_candidate(model, blk)
    # warm-up (JIT / cache load, first-touch of arrays), then interleaved rounds
    for c in cands.values():
        c.run_block()
        c.times.clear()
        c.stats.clear()
    slow_rounds = max(3, rounds // 4)
    for r in range(rounds):
        for key, c in cands.items():
            slow = c.kernels == "numpy" and (model.n_springs > 200_000 or key[0] == "implicit")
            if slow and r >= slow_rounds:
                continue
            c.run_block()
    K.set_threads(K._nb.config.NUMBA_NUM_THREADS if K.HAVE_NUMBA else 1)
    return model, cands


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", help="comma-separated RxC grids (default 18x16,64x64,128x128,512x512)")
    ap.add_argument("--steppers", default=",".join(STEPPERS), help=f"subset of {','.join(STEPPERS)}")
    ap.add_argument("--rounds", type=int, help="interleaved timing rounds per size (default 30, quick 10)")
    ap.add_argument("--quick", action="store_true", help="small sizes, fewer rounds, a short memory run")
    ap.add_argument("--memory-steps", type=int, help="steps of the 512x512 memory run (default 300, quick 50; "
                                                       "the target's figure: 10000); 0 skips it")
    ap.add_argument("--no-warp", action="store_true", help="leave out the warp-lang comparison")
    ap.add_argument("--cold-jit", action="store_true", help="also time numba's compilation from an empty cache")
    ap.add_argument("--json", help="also write the measurements to this JSON file")
    ap.add_argument("--readme", help="also put the printed table into this file's ```text block after the line "
                                     f"{README_MARKER!r} (the README's performance section)")
    ap.add_argument("--clock", choices=sorted(CLOCK), default="wall",
                    help="per-step times from the wall clock (default) or this process's CPU time (a machine "
                         "shared with other jobs; two-thread rows stay on the wall clock)")
    a = ap.parse_args(argv)
    global _clock
    _clock = CLOCK[a.clock]
    if a.readme:
        check_readme(Path(a.readme))          # before the run: a missing marker is found at once
        tee = _Tee(sys.stdout)
        with redirect_stdout(tee):
            status = _main(a, ap)
        if status == 0:
            write_readme(Path(a.readme), tee.text())
            print(f"{a.readme}: benchmark table replaced")
        return status
    return _main(a, ap)


def _main(a, ap) -> int:

    from fuzzycloth.plant import kernels as K
    if not K.HAVE_NUMBA:
        print("numba is not installed: only the numpy reference can be timed; pip install numba", file=sys.stderr)
        return 1
    sizes = SIZES[:3] if a.quick else SIZES
    if a.sizes:
        sizes = tuple(tuple(int(p) for p in s.lower().split("x")) for s in a.sizes.split(","))
    steppers = tuple(s.strip() for s in a.steppers.split(",") if s.strip())
    bad = [s for s in steppers if s not in STEPPERS]
    if bad:
        ap.error(f"unknown stepper {bad[0]!r}; choose from {', '.join(STEPPERS)}")
    rounds = a.rounds or (10 if a.quick else 30)
    mem_steps = a.memory_steps if a.memory_steps is not None else (50 if a.quick else 300)
    try:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import warp_cloth
        warp_ok = warp_cloth.HAVE_WARP and not a.no_warp
        warp_note = "not installed" if not warp_cloth.HAVE_WARP else ("left out" if a.no_warp else "")
    except Exception as e:  # pragma: no cover
        warp_ok, warp_note = False, f"unavailable ({e})"
    ncores = os.cpu_count()
    two = (K._nb.config.NUMBA_NUM_THREADS >= 2)

    print(f"# fuzzycloth cloth benchmark — {platform.processor() or platform.machine()}, {ncores} cores, "
          f"python {platform.python_version()}, numpy {np.__version__}, numba {K._nb.__version__}, "
          f"warp-lang {warp_cloth.wp.__version__ if warp_ok else warp_note}; load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    clock_note = ("CPU time of the stepping thread; the two-thread rows and the two-thread copy on the wall clock" if a.clock == "cpu"
                  else "wall clock")
    print(f"# paper flag topology, dt = {DT}; per-step times ({clock_note}): median (min-max) over {rounds} "
          "interleaved rounds; "
          "ratios: of medians (of minimums), measured side by side in this process; > 1 = ours faster for "
          "warp/ours, numpy/ours, 1thr/2thr", flush=True)

    t0 = time.perf_counter()
    fuzzy_controller()      # the evaluator (cached on disk after the first build)
    t_eval = time.perf_counter() - t0
    jit = compile_times(cold=False)
    cold = compile_times(cold=True) if a.cold_jit else None

    results = []
    fit = {}
    for rows, cols in sizes:
        model, cands = bench_size(rows, cols, steppers, rounds, warp_ok=warp_ok, two_threads=two, quick=a.quick)
        bt = build_times(rows, cols, 1 if rows * cols > 100_000 else 3)
        res = {"grid": f"{rows}x{cols}", "springs": model.n_springs, "nodes": model.n_nodes,
               "stencil": model.stencil is not None, "build_cloth_s": bt["cloth"], "build_scene_s": bt["scene"],
               "rows": []}
        med = {k: c.median for k, c in cands.items()}
        mins = {k: min(c.times) for k, c in cands.items()}

        def ratios(num, den):
            """(ratio of medians, ratio of minimums) of candidates num / den, or None."""
            if num not in med or den not in med:
                return None
            return med[num] / med[den], mins[num] / mins[den]

        # the machine's bandwidth, measured here: the best copy (numba loop or numpy) of as many
        # bytes as a symplectic block step moves, GB/s counting read + write as STREAM does
        bw = {}
        for thr in (1, 2):
            keys = [k for k in cands if k[0] == "copy" and k[2] == thr]
            if keys:
                size = 2 * cands[keys[0]].copy[0].nbytes
                bw[thr] = max(size / med[k] for k in keys) / 1e9
        res["copy_gbs"] = bw
        fk = ("floor", "numba", 1, "floor")
        if fk in med:
            res["floor_s"] = med[fk]
            if nb := step_bytes(model, "symplectic", True):
                if 1 in bw:
                    res["floor_vs_limit"] = med[fk] / (nb / (bw[1] * 1e9))
        for (name, kern, thr, var), c in cands.items():
            if kern != "numba" or thr != 1 or var not in ("", "block"):
                continue
            me = (name, "numba", 1, var)
            m = c.median
            nbytes = step_bytes(model, name, var == "block")
            row = {"stepper": name + (" block" if var else ""), "median": m, "min": min(c.times), "max": max(c.times),
                   "updates_per_s": model.n_springs / m,
                   "vs_warp": ratios(("warp", "warp", 1, ""), me) if name != "implicit" else None,
                   "vs_plain": ratios(("plain", "plain", 1, ""), me) if name != "implicit" else None,
                   "vs_numpy": ratios((name, "numpy", 1, ""), me),
                   "two_threads": ratios(me, (name, "numba", 2, var)),
                   "vs_symplectic": (ratios(me, ("symplectic", "numba", 1, var))
                                     if name in ("fuzzy", "implicit", "forward") else None),
                   "numpy_median": med.get((name, "numpy", 1, "")), "rounds": len(c.times), "bytes": nbytes}
            if nbytes and 1 in bw:
                row["gbs"] = nbytes / m / 1e9
                row["limit_s"] = nbytes / (bw[1] * 1e9)
                row["vs_limit"] = m / row["limit_s"]
            two_key = (name, "numba", 2, var)
            if two_key in med and nbytes and 2 in bw:
                row["two_median"] = med[two_key]
                row["two_vs_limit"] = med[two_key] / (nbytes / (bw[2] * 1e9))
            if c.stats:
                row["iterations"] = statistics.median(s.iterations for s in c.stats)
                row["residual"] = max(s.residual for s in c.stats)
                row["solve"] = sorted({s.solver for s in c.stats})
            res["rows"].append(row)
            if not var:
                fit.setdefault(name, []).append((model.n_springs, m, min(c.times), rows * cols >= 64 * 64))
        plain = med.get(("plain", "plain", 1, ""))
        if plain:
            c = cands[("plain", "plain", 1, "")]
            res["plain_median"], res["plain_min"], res["plain_max"] = plain, min(c.times), max(c.times)
        warp = med.get(("warp", "warp", 1, ""))
        if warp:
            res["warp_median"] = warp
            c = cands[("warp", "warp", 1, "")]
            res["warp_min"], res["warp_max"] = min(c.times), max(c.times)
        runs = {}
        for name in ("symplectic", "fuzzy"):
            r = ratios(("warp", "warp", 1, "run"), (name, "numba", 1, "run"))
            if (name, "numba", 1, "run") in med:
                runs[name] = {"ours_s": med[(name, "numba", 1, "run")] * RUN_STEPS, "vs_warp": r,
                              "warp_s": med[("warp", "warp", 1, "run")] * RUN_STEPS if r else None}
        res["runs"] = runs
        results.append(res)
        _print_size(res)

    # the exponent target's span: 64x64 and up, when at least two such grids were run
    fit = {k: ([p for p in v if p[3]] if sum(p[3] for p in v) >= 2 else v) for k, v in fit.items()}
    exps = {k: (fit_exponent([p[0] for p in v], [p[1] for p in v]),
                fit_exponent([p[0] for p in v], [p[2] for p in v])) for k, v in fit.items() if len(v) >= 2}
    if exps:
        first = min(p[0] for v in fit.values() for p in v)
        span = f"{[r['grid'] for r in results if r['springs'] >= first][0]} .. {results[-1]['grid']}"
        print(f"\nfitted exponent of time per step vs springs, {span} (target <= 1.05), medians (minimums): " +
              ", ".join(f"{k} {v[0]:.3f} ({v[1]:.3f})" for k, v in exps.items()))
    print(f"\nJIT: compiled kernels ready in a fresh process (numba cache as found): import {jit.get('import', 0):.2f} s, "
          + ", ".join(f"{k} {v:.2f} s" for k, v in jit.items() if k != "import") if "error" not in jit else f"\nJIT: {jit}")
    if cold:
        print("JIT, empty numba cache (full compile): " + (", ".join(f"{k} {v:.2f} s" for k, v in cold.items())
                                                           if "error" not in cold else str(cold)))
    print(f"fuzzy evaluator for {RULES.name} ready in {t_eval:.2f} s (disk cache as found)")
    mem = None
    if mem_steps:
        mem = memory_run(mem_steps)
        if "error" in mem:
            print(f"memory run: failed: {mem['error']}")
        else:
            print(f"memory: 512x512 paper-flag run of {mem['steps']} steps ({mem['how']}): peak RSS "
                  f"{mem['peak_mib']:.0f} MiB; interpreter baseline {mem['baseline_mib']:.0f} MiB (fuzzycloth and "
                  f"the compiled kernels loaded), model arrays {mem['model_mib']:.0f} MiB + state {mem['state_mib']:.0f} "
                  f"MiB = {mem['arrays_mib']:.0f} MiB; budget baseline + 3 x arrays = {mem['budget_mib']:.0f} MiB; "
                  f"wall {mem['wall_s']:.1f} s" +
                  (f"; peak counted from after a 2-step warm-up run of the same scene (its own peak, numba "
                   f"compiling what the cache lacked included: {mem['warmup_peak_mib']:.0f} MiB; RSS after it "
                   f"{mem['after_warmup_mib']:.0f} MiB)" if mem.get("peak_reset") else ""))
    targets = check_targets(results, mem)
    print(f"\nperformance targets (medians side by side; load average now "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())} on {ncores} cores):")
    for t in targets:
        print(f"   {'MET    ' if t['met'] else ('NOT MET' if t['met'] is not None else 'n/a    ')}  {t['what']}: {t['figure']}")
    if a.json:
        Path(a.json).write_text(json.dumps({"sizes": results, "exponents": exps, "jit": jit, "jit_cold": cold,
                                            "memory": mem, "targets": targets}, indent=1, default=str))
    return 0


README_MARKER = "<!-- benchmark-table -->"


class _Tee:
    """stdout that also keeps what was written (for --readme)."""

    def __init__(self, out):
        self.out, self.parts = out, []

    def write(self, s):
        self.parts.append(s)
        return self.out.write(s)

    def flush(self):
        self.out.flush()

    def text(self) -> str:
        return "".join(self.parts)


def _readme_block(lines, path):
    """(first, last) line indexes of the ```text block after README_MARKER: the fences."""
    try:
        at = next(i for i, line in enumerate(lines) if line.strip() == README_MARKER)
        first = next(i for i in range(at + 1, len(lines)) if lines[i].strip() == "```text")
        last = next(i for i in range(first + 1, len(lines)) if lines[i].strip() == "```")
    except StopIteration:
        raise SystemExit(f"{path}: no line {README_MARKER!r} followed by a ```text ... ``` block: nothing to "
                         "replace (add the marker above the block)") from None
    return first, last


def check_readme(path: Path) -> None:
    _readme_block(path.read_text(encoding="utf-8").splitlines(), path)


def write_readme(path: Path, table: str) -> None:
    """Replace the block after README_MARKER by `table` (written to a temporary file, then renamed:
    the README is never left half-written)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    first, last = _readme_block(lines, path)
    body = [line.rstrip() for line in table.strip("\n").splitlines()]
    new = "\n".join(lines[:first + 1] + body + lines[last:]) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(new, encoding="utf-8")
    os.replace(tmp, path)


def check_targets(results, mem) -> list:
    """The performance targets, each with the measured figure (ratio of medians) and met / not met
    (None when not measured in this run)."""
    out = []

    def add(what, value, ok, fmt):
        out.append({"what": what, "figure": fmt if value is not None else "not measured",
                    "met": (bool(ok) if value is not None else None), "value": value})

    for res in results:
        g = res["grid"]
        rows = {r["stepper"]: r for r in res["rows"]}
        for name, r in res.get("runs", {}).items():
            v = r["vs_warp"][0] if r["vs_warp"] else None
            add(f"{g}: a {RUN_STEPS}-step {name} run >= 3x faster than warp-lang's {RUN_STEPS} launches", v,
                v is not None and v >= 3, f"{v:.2f}x" if v else "")
        if res["nodes"] >= 128 * 128:
            for key in ("symplectic", "symplectic block", "fuzzy", "fuzzy block"):
                r = rows.get(key)
                if r is None:
                    continue
                v = r["vs_warp"][0] if r["vs_warp"] else None
                add(f"{g}: {key} step >= 1.5x warp-lang CPU", v, v is not None and v >= 1.5,
                    f"{v:.2f}x" if v else "")
                v = r.get("vs_limit")
                add(f"{g}: {key} step within 2x of the copy bandwidth limit", v, v is not None and v <= 2,
                    f"{v:.2f}x the limit ({_fmt_t(r['limit_s'])} at {res['copy_gbs'].get(1, 0):.1f} GB/s), "
                    f"{r['gbs']:.1f} GB/s achieved" + (f"; a sqrt and a divide per spring alone take "
                                                        f"{res['floor_s'] / r['limit_s']:.2f}x it"
                                                        if res.get("floor_s") else "") if v else "")
        for key in ("fuzzy", "fuzzy block"):
            r = rows.get(key)
            if r and r["vs_symplectic"]:
                v = r["vs_symplectic"][0]
                add(f"{g}: {key} step <= 1.1x a symplectic step", v, v <= 1.1, f"{v:.2f}x")
        if res["nodes"] >= 512 * 512:
            for key in ("symplectic", "symplectic block", "fuzzy", "fuzzy block"):
                r = rows.get(key)
                if r and r["two_threads"]:
                    v = r["two_threads"][0]
                    add(f"{g}: {key}: two threads >= 1.7x one", v, v >= 1.7, f"{v:.2f}x")
    if mem and "error" not in mem:
        v = mem["peak_mib"]
        add("512x512 run: peak RSS <= baseline + 3 x (model + state arrays)", v, v <= mem["budget_mib"],
            f"{v:.0f} MiB against {mem['baseline_mib']:.0f} + 3 x {mem['arrays_mib']:.0f} = {mem['budget_mib']:.0f} MiB")
    return out


def _print_size(res) -> None:
    print(f"\n## {res['grid']}: {res['springs']:,} springs; build_cloth {_fmt_t(res['build_cloth_s'])}, "
          f"scene build {_fmt_t(res['build_scene_s'])}; "
          f"{'stencil kernels (regular grid)' if res['stencil'] else 'spring-list kernels'}")
    if "warp_median" in res:
        print(f"   warp-lang CPU symplectic step: {_fmt_t(res['warp_median'])} "
              f"({_fmt_t(res['warp_min'])}-{_fmt_t(res['warp_max'])}), {res['springs'] / res['warp_median'] / 1e6:.1f} M spring updates/s")
    if "plain_median" in res:
        print(f"   plain numba loop (spring list scattered into forces, then the nodes; benchmarks/plain_loop.py) "
              f"symplectic step: {_fmt_t(res['plain_median'])} ({_fmt_t(res['plain_min'])}-{_fmt_t(res['plain_max'])}), "
              f"{res['springs'] / res['plain_median'] / 1e6:.1f} M spring updates/s")
    if res.get("copy_gbs"):
        print("   STREAM-like copy of a symplectic block step's bytes (read + write): " +
              ", ".join(f"{t} thread{'s' if t > 1 else ''} {g:.1f} GB/s" for t, g in sorted(res["copy_gbs"].items())))
    if res.get("floor_s"):
        fl = res.get("floor_vs_limit")
        print(f"   arithmetic floor, one IEEE sqrt and one divide per spring (vectorised, L1-resident, nothing "
              f"else): {_fmt_t(res['floor_s'])} per step" +
              (f" = {fl:.2f}x the copy limit of a symplectic block step's bytes" if fl else ""))
    for name, r in res.get("runs", {}).items():
        wr = f"warp-lang's {RUN_STEPS} launches {_fmt_t(r['warp_s'])}, warp/ours {_fmt_r(r['vs_warp'])}" if r["vs_warp"] else "warp-lang not run"
        print(f"   a {RUN_STEPS}-step {name} run in one advance() call: {_fmt_t(r['ours_s'])}; {wr}")
    hdr = (f"   {'stepper':<17}{'median':>10}{'min':>10}{'max':>10}{'M upd/s':>9}{'warp/ours':>14}{'numpy/ours':>15}"
           f"{'1thr/2thr':>14}{'ours/sympl':>14}{'B/step':>9}{'GB/s':>7}{'ours/limit':>11}{'plain/ours':>14}  numpy ref median; solver")
    print(hdr)
    for r in res["rows"]:
        extra = f"{_fmt_t(r['numpy_median'])}" if r.get("numpy_median") else "—"
        if "iterations" in r:
            extra += f"; {'/'.join(r['solve'])}, median {r['iterations']:.0f} it, residual <= {r['residual']:.1e}"
        if "two_vs_limit" in r:
            extra += f"; 2 threads {_fmt_t(r['two_median'])} = {r['two_vs_limit']:.2f}x their copy limit"
        mb = f"{r['bytes'] / 1e6:.3g}M" if r.get("bytes") else "—"
        gbs = f"{r['gbs']:.1f}" if "gbs" in r else "—"
        lim = f"{r['vs_limit']:.2f}" if "vs_limit" in r else "—"
        print(f"   {r['stepper']:<17}{_fmt_t(r['median']):>10}{_fmt_t(r['min']):>10}{_fmt_t(r['max']):>10}"
              f"{r['updates_per_s'] / 1e6:>9.1f}{_fmt_r(r['vs_warp']):>14}{_fmt_r(r['vs_numpy']):>15}"
              f"{_fmt_r(r['two_threads']):>14}{_fmt_r(r['vs_symplectic']):>14}{mb:>9}{gbs:>7}{lim:>11}"
              f"{_fmt_r(r.get('vs_plain')):>14}  {extra}", flush=True)
