"""Every limit and budget fuzzycloth enforces, named and documented in one place.

Two kinds:

* **Loader limits** bound the work of reading any YAML file (size, nesting, nodes after
  alias expansion, scalar length, number range, file-name length). They protect against
  hostile or broken files; a real fuzzycloth file is far below each of them.
* **Budgets** bound the work that valid-looking input asks for (coverage grid points,
  terms, rules, universe points; cloth nodes, steps, recorded frames, estimated memory).
  Each is estimated *before* the work starts; past the budget the input is refused with the
  estimate and the way to go past it on purpose.

Every limit can be raised (or lowered) on purpose with an environment variable
``FUZZYCLOTH_LIMIT_<NAME>`` (upper case), e.g. ``FUZZYCLOTH_LIMIT_COVERAGE_POINTS=5e6``.
Messages name the limit, its value and that variable. `describe()` lists them all
(the README's "Limits" section is generated from it).
"""
from __future__ import annotations

import os
from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    name: str
    default: float
    unit: str
    doc: str

    @property
    def env(self) -> str:
        return f"FUZZYCLOTH_LIMIT_{self.name.upper()}"

    @property
    def value(self) -> float:
        """The limit in force: the environment variable if set and readable, else the default."""
        text = os.environ.get(self.env)
        if text:
            try:
                v = float(text)
                if v == v and v > 0:
                    return int(v) if float(v).is_integer() and abs(v) < 2 ** 63 else v
            except ValueError:
                pass
        return self.default

    def exceeded(self, what: str, estimate) -> str:
        """Message tail for an input past this limit: what, the estimate, the limit, how to pass it."""
        est = _fmt(estimate)
        return (f"{what} is {est} {self.unit}, more than the limit {self.name} = {_fmt(self.value)} {self.unit}; "
                f"to go past it on purpose set {self.env}=N")


def _fmt(v) -> str:
    if isinstance(v, float) and (not v == v or abs(v) > 1e18 or not v.is_integer()):
        return f"{v:.3g}"
    if isinstance(v, int) and abs(v) > 10 ** 18:
        return f"{float(v):.3g}"
    v = int(v)
    return str(v)


_ALL: dict[str, Limit] = {}


def _limit(name: str, default, unit: str, doc: str) -> Limit:
    lim = Limit(name, default, unit, doc)
    _ALL[name] = lim
    return lim


# --- loader limits (any YAML file) ------------------------------------------------------------
FILE_BYTES = _limit("file_bytes", 4 * 1024 * 1024, "bytes",
                    "Largest YAML file read. Checked from the file's size before reading; only regular "
                    "files are read (a FIFO, device or folder is refused without opening it).")
PATH_CHARS = _limit("path_chars", 4096, "characters",
                    "Longest file path accepted (a single path component may have at most 255).")
DEPTH = _limit("depth", 64, "levels",
               "Deepest nesting of mappings and lists in a YAML file (counted while composing, so "
               "a deeply nested or self-referencing document never reaches Python's recursion limit).")
NODES = _limit("nodes", 200_000, "nodes",
               "Most YAML nodes in a document after alias expansion. Aliases are counted each time "
               "they are expanded, and loading stops at the limit: a few hundred bytes of nested "
               "aliases cannot expand to millions of nodes.")
SCALAR_CHARS = _limit("scalar_chars", 100_000, "characters",
                      "Longest single scalar (string, number) in a YAML file.")
NUMBER_MAGNITUDE = _limit("number_magnitude", 1e300, "",
                          "Largest magnitude of a number in a file: integers of hundreds of digits would "
                          "overflow floating point, and below 1e300 the sum or difference of two numbers "
                          "stays finite. (Use a large number such as 1e300 to mean 'no limit'.)")
NUMBER_TINY = _limit("number_tiny", 1e-15, "",
                     "Smallest magnitude of a non-zero number in a file (5e-324 and other subnormal "
                     "numbers overflow when divided by).")
EXCERPT_CHARS = _limit("excerpt_chars", 60, "characters",
                       "Longest piece of a user's value quoted in a message (longer ones are cut with '...').")

# --- budgets: rule files ------------------------------------------------------------------------
FORMULA_CHARS = _limit("formula_chars", 2_000, "characters",
                       "Longest formula of a fuzzylite Function term (read into whitelisted numpy operations, "
                       "never evaluated as code).")
FORMULA_NODES = _limit("formula_nodes", 1_000, "nodes", "Most numbers, names and operations in one formula.")
FORMULA_DEPTH = _limit("formula_depth", 200, "levels", "Deepest nesting of operations in one formula (walked "
                       "without recursion; Python's parser itself stops at 200 nested parentheses).")
TERMS = _limit("terms", 500, "terms", "Most terms in one rule file (all variables together).")
RULES = _limit("rules", 10_000, "rules", "Most rules in one rule file.")
TERM_POINTS = _limit("term_points", 2_000, "points",
                     "Most (x, y) points of one discrete (piecewise-linear) term.")
UNIVERSE_POINTS = _limit("universe_points", 1_000_001, "points",
                         "Most sample points of one variable's universe ('points', or span / resolution + 1).")
TERM_SAMPLES = _limit("term_samples", 20_000_000, "samples",
                      "Budget for sampled membership values: the sum over variables of points x terms "
                      "(each is one float of memory, 8 bytes, and one skfuzzy evaluation).")
COVERAGE_POINTS = _limit("coverage_points", 400_000, "points",
                         "Most grid points of the coverage check (the product of the per-input grids, "
                         "breakpoints included). The grid is thinned to stay below it; if the "
                         "breakpoints alone are more, the file is refused.")
COVERAGE_WORK = _limit("coverage_work", 400_000_000, "point-arrays",
                       "Budget of the coverage check's work: grid points x (distinct atoms + rules + output "
                       "terms). With many rules the grid is thinned further to stay below it.")
SKFUZZY_RULES = _limit("skfuzzy_rules", 1000, "rules",
                       "Most rules concluding on one output (the rules handed to one skfuzzy ControlSystem). "
                       "skfuzzy's own `ControlSystem(rules)` re-derives the rule order for each rule added "
                       "(about n^3: 100 rules 20 s, 196 rules 100 s); fuzzycloth composes the system's graph "
                       "once instead (fuzzy/compile.py), and skfuzzy orders the rules once, on the first "
                       "evaluation, which still grows about as the square of the count (measured with "
                       "`check`: a 6-input file of 200 rules 7.8 s, of 700 rules 36 s).")
RULE_ATOMS = _limit("rule_atoms", 2_000, "atoms", "Most 'var is term' atoms in one rule's condition.")
RULE_DEPTH = _limit("rule_depth", 100, "levels",
                    "Deepest nesting of parentheses and 'not' in one rule's condition.")

CACHE_ENTRY_BYTES = _limit("cache_entry_bytes", 8 * 1024 ** 2, "bytes",
                           "Largest evaluator cache entry loaded (checked from the file's size and every "
                           "array's header before anything is allocated; a larger one is rebuilt).")

TABLE_GRID_POINTS = _limit("table_grid_points", 40_000, "nodes",
                           "Most nodes of a two-input rule base's lookup grid (the product of its two line "
                           "counts; every output shares the lines). Each node costs one exact evaluation and "
                           "its refinement about three more; a grid that would need more keeps the exact "
                           "vectorised path, with a note.")

# --- budgets: scenes ----------------------------------------------------------------------------
GRID_NODES = _limit("grid_nodes", 1_000_000, "nodes", "Most cloth nodes (rows x cols).")
STEPS = _limit("steps", 10_000_000, "steps", "Most time steps of one run.")
FRAMES = _limit("frames", 100_000, "frames",
                "Most recorded rows of one run's probes.csv and energy.csv (steps / outputs.record_every + 1), "
                "written to disk as the run goes.")
RUN_MEMORY = _limit("run_memory", 4 * 1024 ** 3, "bytes",
                    "Estimated memory of one run (state, springs and the cloth frames kept for cloth.png) "
                    "before it starts.")
REFERENCE_SECONDS = _limit("reference_seconds", 120, "seconds",
                           "Time budget of a scene's reference solution, estimated before it starts: for "
                           "DOP853/RK45 from the stiffness bound and the time per evaluation, for Radau from its "
                           "first steps. Past it DOP853 is used instead (an implicit method), then a looser "
                           "tolerance; the summary names the fallback and the estimate.")

# --- budgets: studies ---------------------------------------------------------------------------
GLOB_ENTRIES = _limit("glob_entries", 20_000, "entries",
                      "Most file-system entries the folders a study or tuning file's rule glob can reach may "
                      "hold (counted without following links, before the glob is taken): a `**` over a large "
                      "tree is refused at the glob instead of walked.")
STUDY_CASES = _limit("study_cases", 100_000, "cases",
                     "Most cases of one study or tuning section (the product of its axes, summed over its "
                     "groups), counted from the axes' lengths before any point or case is made; an axis "
                     "of more points alone is refused the same way.")


def get(name: str) -> Limit:
    return _ALL[name]


def all_limits() -> list[Limit]:
    return list(_ALL.values())


def describe() -> str:
    """A Markdown table of every limit: name, default, environment variable, meaning."""
    rows = ["| limit | default | override | meaning |", "|---|---|---|---|"]
    for lim in _ALL.values():
        rows.append(f"| `{lim.name}` | {_fmt(lim.default) if lim.default >= 1 else lim.default} {lim.unit} "
                    f"| `{lim.env}` | {lim.doc} |")
    return "\n".join(rows)


def excerpt(value, limit: int | None = None) -> str:
    """A short quotable piece of a user's value: at most EXCERPT_CHARS characters, one line."""
    n = int(limit or EXCERPT_CHARS.value)
    from .errors import escape
    s = escape(str(value))
    return s if len(s) <= n else s[: max(1, n - 3)] + "..."


# --- scene budget estimate --------------------------------------------------------------------
def scene_estimate(rows: int, cols: int, steps: int, record_every: int = 1, probes: int = 0,
                   quantities: int = 0, cloth_frames: int = 0) -> dict:
    """What a run of a scene will ask for, before it starts: nodes, springs, recorded rows and
    the memory in bytes (state and forces ~ 20 arrays of N x 3 floats, springs ~ 96 numbers
    each, and the cloth frames kept for cloth.png: one N x 3 position array per cloth time plus
    the last state). Recorded rows (probes, energy) are streamed to disk as the run goes and
    cost no memory; they are bounded by FRAMES for the size of the files."""
    n = int(rows) * int(cols)
    springs = 6 * n  # structural + shear + bend, about six per node
    frames = int(steps) // max(1, int(record_every)) + 1
    state = 20 * n * 3 * 8
    # ~96 numbers per spring: the spring arrays, the sorted topology, the node adjacency and the
    # build's temporaries; calibrated on `fuzzycloth run` of a 512 x 512 flag (1.57 M springs),
    # whose peak resident memory was 1.27 GiB, the same at 100 and 400 steps
    spring_mem = springs * 96 * 8
    frame_mem = (int(cloth_frames) + 1) * n * 3 * 8
    return {"nodes": n, "springs": springs, "frames": frames, "memory": state + spring_mem + frame_mem,
            "rows_bytes": frames * (probes * max(1, quantities) * 3 * 17 + 200)}


def scene_budget_problems(rows: int, cols: int, steps: int, record_every: int = 1, probes: int = 0,
                          quantities: int = 0, cloth_frames: int = 0) -> list[tuple[str, str]]:
    """[(which, message)] for each scene budget the estimate exceeds; which is one of
    'grid', 'steps', 'frames', 'memory' (the caller locates it)."""
    e = scene_estimate(rows, cols, steps, record_every, probes, quantities, cloth_frames)
    out = []
    if e["nodes"] > GRID_NODES.value:
        out.append(("grid", GRID_NODES.exceeded(f"the cloth grid {rows} x {cols}", e["nodes"])))
    if steps > STEPS.value:
        out.append(("steps", f"{steps} steps is more than the {_fmt(STEPS.value)} allowed (limit steps; to go "
                             f"past it on purpose set {STEPS.env}=N)"))
    if not out and e["frames"] > FRAMES.value:
        out.append(("frames", FRAMES.exceeded(f"recording every {record_every} step(s) of {steps}", e["frames"])
                    + " (or raise outputs.record_every)"))
    if not out and e["memory"] > RUN_MEMORY.value:
        gib = e["memory"] / 1024 ** 3
        out.append(("memory", RUN_MEMORY.exceeded(f"the run's estimated memory ({gib:.3g} GiB)", e["memory"])))
    return out
