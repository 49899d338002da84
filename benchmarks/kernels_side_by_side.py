"""Two versions of the plant's kernels side by side in one process: this checkout's
`fuzzycloth/plant/kernels` against another checkout's (a git worktree of an older commit, say: its
`kernels/` package or, before the split, its `kernels.py`), the other loaded as a sibling module,
each stencil mode timed alternately on the same state, so the
load of a shared machine falls on both alike. Prints medians and the median of the paired ratios
(> 1: this checkout is faster), after checking that both give the same state.

    git worktree add --detach /tmp/old HEAD~1
    python benchmarks/kernels_side_by_side.py /tmp/old --size 512 --steps 1 --rounds 41
    python benchmarks/kernels_side_by_side.py /tmp/old --size 128 --steps 50

The grid is the paper flag's topology on a size x size grid (benchmarks/cloth.py), stepped 20
steps of the fuzzy step from rest first; modes: symplectic Euler, the linear controller (gain
1e-4) and the paper design's control curve, each given the external forces this checkout's kernels
reduce the model's terms to (so the other checkout's reads nothing else of the model). Time is the
CPU time of this thread, one kernel thread. numba's cache goes to a temporary folder, removed at the
end (the other checkout's kernels would otherwise be cached under the sibling module's name in that
checkout's own __pycache__)."""
from __future__ import annotations

import argparse
import atexit
import importlib.util
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("other", help="the other checkout (its fuzzycloth/plant/kernels package or kernels.py is loaded)")
    ap.add_argument("--size", type=int, default=128, help="grid rows = columns (default 128)")
    ap.add_argument("--steps", type=int, default=10, help="steps per timed call (default 10)")
    ap.add_argument("--rounds", type=int, default=15, help="alternating rounds (default 15)")
    args = ap.parse_args(argv)
    other = Path(args.other) / "fuzzycloth" / "plant" / "kernels"
    if (other / "__init__.py").is_file():
        where = {"location": other / "__init__.py", "submodule_search_locations": [str(other)]}
    elif other.with_suffix(".py").is_file():
        where = {"location": other.with_suffix(".py")}
    else:
        print(f"{other}: no such file or package (give the root of another fuzzycloth checkout)", file=sys.stderr)
        return 2
    cache = tempfile.mkdtemp(prefix="fuzzycloth-sbs-")
    atexit.register(shutil.rmtree, cache, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = cache
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    import numpy as np

    import cloth as B
    from fuzzycloth.plant import initial_state
    from fuzzycloth.plant import kernels as ours
    from fuzzycloth.plant.steppers import advance
    spec = importlib.util.spec_from_file_location("fuzzycloth.plant.kernels_other", **where)
    theirs = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = theirs
    spec.loader.exec_module(theirs)
    ours.set_threads(1)
    theirs.set_threads(1)
    model = B.flag_model(args.size, args.size)
    curve = B.fuzzy_controller().compiled
    s = advance(B.stepper_fn("fuzzy"), model, initial_state(model), 0.01, 20)
    pinned = model._pinned(s.t)
    ext = ours.external(model, s.t)
    exts = {id(ours): ext, id(theirs): theirs.ExternalForces(ext.g, ext.wind, ext.drag, ext.generic)}
    modes = {"symplectic": ("STENCIL_SYMPLECTIC", None), "linear": ("STENCIL_LINEAR", None),
             "curve": ("STENCIL_CURVE", curve)}

    def call(K, name):
        mode, c = modes[name]
        return K.stencil_steps(model, getattr(K, mode), s.x, s.v, s.f_eff, s.t, 0.01, pinned, args.steps,
                               gain=1e-4, curve=c, ext=exts[id(K)])

    for name in modes:
        a, b = call(ours, name), call(theirs, name)
        same = all(np.array_equal(p, q) for p, q in zip(a[:3], b[:3])) and a[3:] == b[3:]
        print(f"{name}: {a[3]} steps, same state as the other checkout: {'yes' if same else 'NO'}")
    times = {(name, who): [] for name in modes for who in ("ours", "theirs")}
    for _ in range(args.rounds):
        for name in modes:
            for who, K in (("ours", ours), ("theirs", theirs)):
                t0 = time.thread_time()
                call(K, name)
                times[(name, who)].append((time.thread_time() - t0) / args.steps)
    print(f"\n{args.size}x{args.size}, {args.steps} steps per call, {args.rounds} rounds (CPU time per step)")
    print(f"{'mode':<12}{'this checkout':>15}{'other':>12}{'other/this':>12}{'paired':>9}")
    for name in modes:
        a, b = np.array(times[(name, "ours")]), np.array(times[(name, "theirs")])
        print(f"{name:<12}{np.median(a) * 1e3:>12.3f} ms{np.median(b) * 1e3:>9.3f} ms"
              f"{np.median(b) / np.median(a):>12.3f}{np.median(b / a):>9.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
