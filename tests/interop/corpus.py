"""The real-file corpus (tests/interop/data/real/, sources in SOURCES.md): which files import, which
are refused (and for what), and how far fuzzycloth's outputs are from the plain evaluator of
reference_fis.py, on a grid and just beside every input term's breakpoint.

    PYTHONPATH=. python -m tests.interop.corpus          # prints the table and the counts
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REAL = HERE / "data" / "real"
BESIDE = 1e-6          # a point 'just beside' a breakpoint: this fraction of the input's range away


@dataclass
class Row:
    name: str
    source: str
    status: str                 # imported | refused
    why: str = ""               # the refusal, or what the reference cannot evaluate
    points: int = 0
    grid_dev: float | None = None    # largest |fuzzycloth - reference| / output range on the grid rows
    beside_dev: float | None = None  # the same on the rows just beside a breakpoint
    bound: float | None = None       # one output-grid step / range
    worst: str = ""                  # where the largest deviation is
    exact_dev: float | None = None   # the largest of both for `rules eval --exact` (pointwise.ExactEvaluator)

    @property
    def max_dev(self):
        return None if self.grid_dev is None else max(self.grid_dev, self.beside_dev)


def sources() -> dict:
    """file name -> repository, from SOURCES.md."""
    out = {}
    for line in (REAL / "SOURCES.md").read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0].startswith("`") and cells[0].endswith("`"):
            out[cells[0].strip("`")] = cells[1]
    return out


def files() -> list[Path]:
    return sorted(p for p in REAL.iterdir() if p.suffix in (".fis", ".fcl", ".fll"))


def sample(system, seed: int = 5):
    """Rows of inputs: a grid (21 per input for one or two inputs, 400 random rows for more) and,
    for every breakpoint of every input term inside the range, the points BESIDE either side of
    it, the other inputs at three random rows."""
    rng = np.random.default_rng(seed)
    lo = np.array([v[0] for v in system.inputs])
    hi = np.array([v[1] for v in system.inputs])
    n = len(lo)
    if n <= 2:
        axes = [np.linspace(a, b, 21) for a, b in zip(lo, hi)]
        grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    else:
        grid = lo + (hi - lo) * rng.random((400, n))
    rows = [grid]
    n_grid = len(grid)
    base = lo + (hi - lo) * rng.random((3, n))
    for k in range(n):
        d = BESIDE * (hi[k] - lo[k])
        for b in system.breakpoints(k):
            for x in (b - d, b + d):
                if lo[k] <= x <= hi[k]:
                    r = base.copy()
                    r[:, k] = x
                    rows.append(r)
    return np.concatenate(rows), n_grid


def evaluate_one(path: Path, source: str = "") -> Row:
    from fuzzycloth.errors import InputError
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import check_rules
    from .reference_fis import Unreadable, from_spec, read_fis
    try:
        spec = check_rules(path).spec
    except InputError as e:
        p = e.problems[0]
        return Row(path.name, source, "refused", f"{p.location.line}:{p.location.col}: {p.message}")
    try:
        system = read_fis(path.read_text(encoding="utf-8", errors="replace")) if path.suffix == ".fis" \
            else from_spec(spec)
    except Unreadable as e:
        return Row(path.name, source, "imported", f"not compared: the plain evaluator has no {e}")
    from fuzzycloth.fuzzy.pointwise import ExactEvaluator
    x, n_grid = sample(system)
    inputs = {v.name: x[:, k] for k, v in enumerate(spec.inputs)}
    ours = Evaluator(spec).evaluate(inputs)
    exact = ExactEvaluator(spec).evaluate(inputs)
    ref = system.evaluate(x, [o.points for o in spec.outputs])
    worst, where, bound, on_grid, beside, exact_dev = 0.0, "", 0.0, 0.0, 0.0, 0.0

    def deviation(a, b, span):
        dev = np.where(np.isnan(a) & np.isnan(b), 0.0, np.abs(a - b) / span)
        return np.where(np.isnan(dev), np.inf, dev)
    for j, o in enumerate(spec.outputs):
        span = o.universe[1] - o.universe[0]
        bound = max(bound, 1.0 / (o.points - 1))
        a, b = np.asarray(ours[o.name], dtype=float), ref[:, j]
        dev = deviation(a, b, span)
        exact_dev = max(exact_dev, float(deviation(np.asarray(exact[o.name], dtype=float), b, span).max()))
        on_grid, beside = max(on_grid, float(dev[:n_grid].max())), max(beside, float(dev[n_grid:].max(initial=0)))
        i = int(np.argmax(dev))
        if dev[i] > worst or not where:
            worst = float(dev[i])
            at = ", ".join(f"{v.name}={x[i, k]:.6g}" for k, v in enumerate(spec.inputs))
            where = f"{o.name} at {at}: {a[i]:.6g} vs {b[i]:.6g}"
    return Row(path.name, source, "imported", "", len(x), on_grid, beside, bound, where, exact_dev)


def survey() -> list[Row]:
    src = sources()
    return [evaluate_one(p, src.get(p.name, "?")) for p in files()]


def table(rows) -> str:
    out = ["| file | source | status | why / worst point | points | deviation on the grid | beside breakpoints "
           "| --exact, both | bound |", "|---|---|---|---|---|---|---|---|---|"]
    f = lambda v: "" if v is None else f"{v:.3g}"
    for r in rows:
        out.append(f"| {r.name} | {r.source} | {r.status} | {(r.why or r.worst)[:150]} | {r.points or ''} | "
                   f"{f(r.grid_dev)} | {f(r.beside_dev)} | {f(r.exact_dev)} | {f(r.bound)} |")
    imported = [r for r in rows if r.status == "imported"]
    grid_ok = [r for r in imported if r.grid_dev is not None and r.grid_dev <= r.bound]
    matched = [r for r in grid_ok if r.beside_dev <= r.bound]
    out.append("")
    out.append(f"{len(rows)} files: {len(imported)} import, {len(rows) - len(imported)} refused; of those imported "
               f"{len(grid_ok)} match the plain evaluator within one output-grid step on the grid, {len(matched)} "
               "also just beside every breakpoint; with --exact (the exact semantics), "
               f"{sum(1 for r in imported if r.exact_dev is not None and r.exact_dev <= r.bound)} on both")
    return "\n".join(out)


if __name__ == "__main__":
    sys.path.insert(0, str(HERE.parents[1]))
    print(table(survey()))
