"""A dense check of the evaluator's claimed bound on grammar-generated rule files.

    PYTHONPATH=. FUZZYCLOTH_CACHE=off python -m tests.fuzz.dense_claim_check SEED MINUTES [FOLDER [grid]]
    PYTHONPATH=. FUZZYCLOTH_CACHE=off python -m tests.fuzz.dense_claim_check FILE.yaml ...   (every output printed)

Files from tests/fuzz/grammar.py (random.Random(f"stress-{SEED}")) that `check` accepts, with 1
or 2 inputs: the evaluator (built fresh) against skfuzzy (compile_spec) on a dense grid
(20,001 + 5,000 uniform points for one input, 126 x 126 for two), per output. Prints every
output whose deviation exceeds 0.8 of its claimed bound (OVER: above it; the file is written to
FOLDER, default /tmp, as claim-stress-over-N.yaml), then the counts. Far denser than the
generated differential's 80 probes. With `grid`, only two-input files, each evaluated with a grid
table (path="grid"; the exact path where the grid is refused, which is then skipped): it found the stress1_* files in generated_breakers/rules/.
"""
import itertools
import random
import sys
import time
import warnings
import numpy as np
from tests.fuzz.grammar import rule_file
from tests.fuzz.mutate import Chooser
from tests.fuzz.harness import check_text
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.inference import Prepared
files = [a for a in sys.argv[1:] if a.endswith((".yaml", ".fis", ".fll", ".fcl"))]
if files:          # the named rule files, each once (no time limit)
    seed, minutes, folder, grid = "files", float("inf"), "/tmp", False
else:
    seed, minutes = sys.argv[1], float(sys.argv[2])
    folder = sys.argv[3] if len(sys.argv) > 3 else "/tmp"
    grid = len(sys.argv) > 4 and sys.argv[4] == "grid"
rng = random.Random(f"stress-{seed}")
queue = iter(files)   # each named file is taken once, whether it is checked or skipped
t0 = time.time(); n = 0; rows = []; name = ""
while time.time() - t0 < minutes * 60:
    if files:
        name = next(queue, None)
        if name is None:
            break
        spec, text = load_rules(name), open(name).read()
    else:
        c = Chooser(rng)
        text, model = rule_file(c)
        if check_text("rules", text).kind != "ok":
            continue
        spec = load_rules("g.yaml", text=text)
    if len(spec.inputs) > 2 or (grid and len(spec.inputs) != 2):
        continue
    try:
        ev = Evaluator(spec, use_cache=False, path="grid" if grid else "auto")
    except Exception as e:
        print("build error", e); continue
    if grid and ev.path != "grid":
        continue
    n += 1
    axes = []
    per = 20001 if len(spec.inputs) == 1 else 101
    r2 = np.random.default_rng(n)
    for v in spec.inputs:
        lo, hi = v.universe
        axes.append(np.unique(np.r_[np.linspace(lo, hi, per), r2.uniform(lo, hi, per // 4)]))
    pts = np.array(list(itertools.product(*axes)))
    x = {v.name: pts[:, i].copy() for i, v in enumerate(spec.inputs)}
    prep = Prepared(spec)
    for o in spec.outputs:
        f = ev.exact.fired(x)[o.name]
        if not f.any(): continue
        xs = {k: a[f] for k, a in x.items()}
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            ref = np.ravel(compile_spec(spec, only_outputs=[o.name]).compute(xs, [o.name])[o.name])
        got = np.ravel(ev(**xs)[o.name])
        rel = np.abs(got - ref) / (o.universe[1] - o.universe[0])
        k = int(np.argmax(rel))
        ratio = rel[k] / ev.deviation.bound_rel[o.name]
        rows.append(ratio)
        tag = "OVER" if rel[k] > ev.deviation.bound_rel[o.name] + 1e-9 else ""
        if ratio > 0.8 or tag or files:
            print(f"#{n} {name} {ev.path} {len(spec.inputs)}in {o.defuzzify} dense {rel[k]:.3g} bound {ev.deviation.bound_rel[o.name]:.3g} max_rel {ev.deviation.max_rel[o.name]:.3g} ratio {ratio:.3f} at {[float(a[k]) for a in xs.values()]} {tag}", flush=True)
            if tag:
                open(f"{folder}/claim-stress-over-{n}.yaml", "w").write(text)
r = np.array(rows)
print(f"files {n}, outputs {len(r)}, ratio max {r.max():.3f}, >1: {(r > 1).sum()}, >0.6: {(r > 0.6).sum()}, median {np.median(r):.3g}, {time.time()-t0:.0f} s")
