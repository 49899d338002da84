"""A fast, thread-safe evaluator of a compiled fuzzy system, with a measured error bound.

Two paths, both built from the skfuzzy system itself:

* ``table`` (one input, any defuzzifier; auto's choice when its bound is within TABLE_BOUND
  of the output range): skfuzzy's control curve (computed by the exact path below, or by
  skfuzzy itself with ``build_with="skfuzzy"``) sampled on nodes that start uniform, hold
  every critical point of the input (bounds, breakpoints, crossings of two terms and the
  points beside each), and are bisected wherever linear interpolation misses skfuzzy at an
  interval's midpoint by more than the tolerance (`table_tolerance`), down to adjacent
  floats: a jump of mom/som/lom is located exactly. Evaluation is `np.interp`.
* ``mamdani`` (any number of inputs, any method): exact vectorised fuzzification, rule
  strengths and cut levels (`inference.Prepared`), then skfuzzy's own aggregation and
  defuzzification (`inference.consequent_values`: its inserted cut points on its own
  universe, its defuzz case distinctions), so it equals skfuzzy to rounding on any universe.

Either way, when the evaluator is built it measures its largest deviation from skfuzzy
where it can be worst (`probe_points`: bounds, breakpoints, crossings and the points beside
them, in combination for several inputs), at seeded random points, and on a held-out set that
confirms the claim, and exposes it as `.deviation` (with `.bound`, the claimed bound): the
exact path stands for skfuzzy at the probes, and skfuzzy's own `ControlSystemSimulation`
computes SKFUZZY_SAMPLE of them per output, where the exact path must match it to
EXACT_TOLERANCE (else the build is redone with skfuzzy at every node and probe). Built tables and their measured deviations are cached on
disk (``$FUZZYCLOTH_CACHE`` or ``~/.cache/fuzzycloth``), keyed by the rule file's content and
the versions of everything that could change them.

Policies: inputs outside the universe are clipped (skfuzzy's behaviour) or rejected, per
input (`out_of_range` in the file, or the `out_of_range` argument); where no rule fires an
output takes the file's `no_fire` value; NaN input raises `ValueError`.

An `Evaluator` holds only read-only numpy arrays: share one between threads or processes.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import sys
import zipfile
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..errors import RefusedInput
from ..signed_cache import BadCacheEntry, checksum, member_header, read_entry, write_entry
from .inference import Prepared, consequent_values, consequent_values_numpy, consequent_values_plain
from .probes import (DEFAULT_TOLERANCE, SAMPLE_KIND, SKFUZZY_SAMPLE, Deviation, critical_points, input_sampling,
                     probe_points, table_tolerance)
from . import pointwise
from .operators import skfuzzy_can_hold, why_not_skfuzzy
from .spec import FuzzySystemSpec

CACHE_VERSION = 5
HELD_OUT = 2000
GAP_NUDGE = 1e-9               # of the span: how close to a no-fire point the table samples
MAX_EVALUATIONS = 30_000       # skfuzzy evaluations spent on one output's table at most
MAX_ROUNDS = 64                # bisection rounds (enough to reach adjacent floats from 1/1024 of a span)
MAX_KINKS = 4096               # bend points a table takes as nodes, per kind (input_kinks, _cut_bends), at most
TABLE_BOUND = 2e-3             # of the output range: auto keeps a table only if its bound is within this
BOUND_MARGIN = 2.0             # the claimed bound is this times the largest deviation measured
BOUND_FLOOR = 1e-12            # of the output range: the least bound claimed (float rounding)
MAX_TABLE_POINTS = 200_000     # nodes a cached table may hold (a real one has < MAX_EVALUATIONS + 2000)
SPOT_CHECKS = 8                # random inputs recomputed with skfuzzy when a cache entry is loaded
SPOT_BENDS = 24                # and a table's nodes where it bends most
# What a build evaluates a table's nodes and the probes' reference values with: "exact", the
# compiled exact path (inference.consequent_values, skfuzzy's arithmetic repeated), checked
# against skfuzzy's own ControlSystemSimulation at SKFUZZY_SAMPLE points per output at every
# build; or "skfuzzy", one ControlSystemSimulation evaluation per node and probe (the plain
# per-node path: slow, obviously skfuzzy's; tests compare the two, and a build whose sample
# finds the exact path off by more than EXACT_TOLERANCE falls back to it).
BUILD_SOURCES = ("exact", "skfuzzy")
EXACT_TOLERANCE = 1e-12        # of the output range: how far the exact path may be from skfuzzy there


PROGRESS_CHUNK = 128   # skfuzzy evaluations between two updates of the build's progress bar


def _build_bar(spec: FuzzySystemSpec, upper: int):
    from ..progress import bar
    name = Path(spec.source).name if spec.source else spec.name
    # total: an upper bound of the evaluations, set once (what is not needed is counted done)
    return bar(total=upper, desc=f"building evaluator for {name} (once, then cached)", unit=" evals",
               upper_bound=True, measured_after=PROGRESS_CHUNK, leave=True, dynamic_ncols=True)


def input_kinks(v) -> np.ndarray:
    """The points of an input's universe grid where some term's sampled membership bends (its
    second difference is not zero to rounding): skfuzzy fuzzifies by linear interpolation of the
    sampled memberships, so a control curve is smooth between them and has a kink at each. At
    most MAX_KINKS of them; where there are more (a fine grid under a curved term), each kink is
    a small bend, and none is returned."""
    g = v.grid
    bent = np.zeros(len(g), dtype=bool)
    for t in v.terms:
        m = t.membership(g)
        d2 = np.abs(m[:-2] - 2.0 * m[1:-1] + m[2:])
        bent[1:-1] |= d2 > 1e-12 * max(1.0, float(np.max(np.abs(m))) if m.size else 1.0)
    k = np.flatnonzero(bent)
    return g[k] if len(k) <= MAX_KINKS else np.zeros(0)


def _versions() -> dict:
    import skfuzzy
    return {"skfuzzy": skfuzzy.__version__, "numpy": np.__version__, "cache": CACHE_VERSION,
            "code": _code_digest()}


_CODE_DIGEST: list = []


def _code_digest() -> str:
    """SHA-256 of the source of fuzzycloth.fuzzy's modules (this one, inference, compile,
    membership, spec, rulefile's coverage...: what builds a table and measures its bound), so
    an entry built by other code is never found under this code's key. CACHE_VERSION alone
    relied on being bumped by hand, and two changes to what an entry holds (tables' unresolved
    misses, the Mamdani fallback) were made without it. Falls back to the package
    version where the sources cannot be read."""
    if not _CODE_DIGEST:
        h = hashlib.sha256()
        try:
            for p in sorted(Path(__file__).resolve().parent.glob("*.py")):
                h.update(p.name.encode())
                h.update(p.read_bytes())
            _CODE_DIGEST.append(h.hexdigest()[:16])
        except OSError:
            from .. import __version__
            _CODE_DIGEST.append(f"version {__version__}")
    return _CODE_DIGEST[0]


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class Evaluator:
    def __init__(self, spec: FuzzySystemSpec, *, method: str = "auto", tolerance: float = DEFAULT_TOLERANCE,
                 oversample: int = 1, out_of_range: str | None = None, use_cache: bool = True,
                 held_out: int = HELD_OUT, progress: bool = False, build_with: str = "exact"):
        _check_arguments(spec, method, tolerance, oversample, held_out)
        if build_with not in BUILD_SOURCES:
            raise ValueError(f"build_with must be one of {', '.join(BUILD_SOURCES)}, got {build_with!r}")
        self.build_with = build_with
        # a system skfuzzy cannot hold (Sugeno, Tsukamoto, another implication or aggregation):
        # its exact path, and the reference its table and bound are measured against, is
        # fuzzy.pointwise (memberships exact at the input); none of skfuzzy is built
        self.pointwise = not skfuzzy_can_hold(spec)
        if self.pointwise and build_with == "skfuzzy":
            raise ValueError(f"skfuzzy cannot hold this {spec.kind} system ({why_not_skfuzzy(spec)}): "
                             "it is evaluated by fuzzycloth's pointwise evaluator, not built with skfuzzy")
        if method not in ("auto", "table", "mamdani", "grid"):
            raise ValueError(f"method must be 'auto', 'table', 'mamdani' or 'grid', got {method!r}")
        if out_of_range not in (None, "clip", "error"):
            raise ValueError(f"out_of_range must be 'clip' or 'error', got {out_of_range!r}")
        if method == "table" and len(spec.inputs) != 1:
            raise ValueError("the table method needs exactly one input")
        if method == "grid" and len(spec.inputs) != 2:
            raise ValueError("the grid method needs exactly two inputs")
        self.spec = spec
        self.requested = method
        # auto: one input is tabulated (any defuzzifier) and kept if its measured deviation is
        # within TABLE_BOUND of the range, else the exact Mamdani path is used, with a note
        # grid (two inputs, asked for: its build costs 13-34 s of the exact path, worth it only
        # for many points): the exact path until grid.attach has measured the table's bound
        # a Tsukamoto output (fuzzylite's) may be infinite where a sigmoid's activation is 1: no
        # table can follow that, so such a system keeps the exact path
        tabulate = len(spec.inputs) == 1 and not any(spec.output_kind(o) == "tsukamoto" for o in spec.outputs)
        self.method = "table" if method == "auto" and tabulate else \
            ("mamdani" if method in ("auto", "grid") else method)
        self.tolerance = tolerance
        self.oversample = int(oversample)
        self._policy = {v.name: out_of_range or v.out_of_range for v in spec.inputs}
        self._prep = Prepared(spec)
        self._sets = self._build_output_sets()
        self._ranges = {o.name: o.span for o in spec.outputs}
        key = self._cache_key(held_out)
        cached = self._load(key) if use_cache else None
        if cached is None:
            self._build(held_out, progress)
            if use_cache:
                self._save(key)
        else:
            self._table, self.deviation, self.build_info = cached
            self.method = self.deviation.method
        self.build_info = dict(self.build_info, cached=cached is not None)
        if getattr(self, "_cache_rejected", None):
            self.build_info["cache_rejected"] = self._cache_rejected
        if method == "grid":
            from .grid import choose   # two inputs: a bilinear grid table, where its measured bound allows
            grid, deviation, info, rejected = choose(self, key, held_out, use_cache, progress)
            if rejected:
                self.build_info["grid_cache_rejected"] = rejected
            if grid is None:
                self.build_info["grid_refused"] = info.get("refused", "no grid")
            else:    # answer from the grid; the exact path's deviation stays in mamdani_deviation
                self.mamdani_deviation, self._grid, self.method, self.deviation = self.deviation, grid, "grid", deviation
            self.build_info["grid"] = info

    def __setstate__(self, state):
        # numpy unpickles arrays writeable: keep them read-only in the receiving process too
        self.__dict__.update(state)
        for nodes, values, _ in self._table.values():
            nodes.setflags(write=False)
            values.setflags(write=False)
        for grid, mfs, _ in self._sets.values():
            grid.setflags(write=False)
            mfs.setflags(write=False)

    # -- public ---------------------------------------------------------------------------
    def __call__(self, *args, **inputs):
        """evaluator(x) for one input and one output returns an array like x;
        evaluator(name=array, ...) returns {output: array}."""
        if args:
            if len(args) != 1 or inputs or len(self.spec.inputs) != 1:
                raise TypeError("pass one positional array (one-input systems) or keyword inputs")
            inputs = {self.spec.inputs[0].name: args[0]}
            out = self.evaluate(inputs)
            return out[self.spec.outputs[0].name] if len(out) == 1 else out
        return self.evaluate(inputs)

    def evaluate(self, inputs: dict) -> dict:
        x = self._checked_inputs(inputs)
        if self.method == "grid":
            return self._grid.evaluate(x)
        if self.method == "table":
            (name,) = x
            xv = x[name]
            out = {}
            for o in self.spec.outputs:
                nodes, values, dead = self._table[o.name]
                y = np.interp(xv, nodes, values)
                if len(dead):
                    gap = np.zeros(xv.shape, dtype=bool)
                    for lo, hi in dead:
                        gap |= (xv >= lo) & (xv <= hi)
                    y = np.where(gap, o.no_fire if o.no_fire is not None else np.nan, y)
                out[o.name] = y
            return out
        return self._mamdani(x)

    def curve(self, output: str | None = None):
        """(nodes, values, dead, no_fire) of a one-input table evaluator's control curve:
        ``evaluate`` gives np.interp(x, nodes, values) at the clipped input x, and no_fire
        (NaN when the file gives none) where x lies in a closed interval of ``dead``."""
        if self.method != "table":
            raise ValueError(f"only a table evaluator has a control curve (this one is {self.method})")
        o = next((o for o in self.spec.outputs if o.name == (output or self.spec.outputs[0].name)), None)
        if o is None:
            raise ValueError(f"no output {output!r}; outputs: {self.spec.output_names}")
        nodes, values, dead = self._table[o.name]
        return nodes, values, dead, float(o.no_fire) if o.no_fire is not None else float("nan")

    def out_of_range(self, input: str) -> str:
        """The policy for input values outside the universe: 'clip' or 'error'."""
        return self._policy[input]

    @property
    def input_names(self):
        return self.spec.input_names

    @property
    def output_names(self):
        return self.spec.output_names

    # -- inputs ---------------------------------------------------------------------------
    def _checked_inputs(self, inputs: dict) -> dict:
        if not isinstance(inputs, Mapping):
            raise TypeError(f"inputs must be a mapping {{input name: array}}, got {type(inputs).__name__}")
        names = self.spec.input_names
        missing = [n for n in names if n not in inputs]
        unknown = [n for n in inputs if n not in names]
        if missing or unknown:
            raise ValueError(f"inputs {names} expected; missing {missing}, unknown {unknown}")
        out = {}
        for v in self.spec.inputs:
            a = _as_numbers(inputs[v.name], f"input '{v.name}'")
            bad = ~np.isfinite(a)
            if bad.any():
                what = "NaN" if np.isnan(a[bad]).any() else "infinity"
                raise ValueError(f"input '{v.name}' contains {what} ({int(bad.sum())} of {a.size} values); "
                                 "a fuzzy system evaluates finite numbers only")
            lo, hi = v.universe
            if self._policy[v.name] == "error" and ((a < lo) | (a > hi)).any():
                first = a[(a < lo) | (a > hi)].ravel()[0]
                raise RefusedInput(f"input '{v.name}' = {first:g} is outside its universe [{lo:g}, {hi:g}] "
                                   "(out_of_range: error)")
            out[v.name] = np.clip(a, lo, hi)
        try:
            shape = np.broadcast_shapes(*(a.shape for a in out.values()))
        except ValueError:
            raise ValueError("the inputs' shapes do not broadcast together: "
                             + ", ".join(f"'{k}' {a.shape}" for k, a in out.items())) from None
        return {k: np.broadcast_to(a, shape) for k, a in out.items()}

    # -- mamdani path --------------------------------------------------------------------
    def _output_sets(self, o):
        """The consequent's grid, its named terms and their memberships on it (built in __init__)."""
        return self._sets[o.name]

    def _build_output_sets(self) -> dict:
        """Per output: skfuzzy's own universe (refined `oversample` times when asked: the default
        1 is skfuzzy's), the labels of the terms some rule names (skfuzzy aggregates only those)
        and their sampled memberships."""
        sets = {}
        named = {(c.variable, c.term) for r in self.spec.rules for c in r.consequents}
        for o in self.spec.outputs:
            labels = tuple(t.label for t in o.terms if (o.name, t.label) in named and (o.name, t.label) in self._prep.mfs)
            base = self._prep.grids[o.name]
            if self.oversample == 1:
                grid = base
                mfs = [self._prep.mfs[(o.name, t)] for t in labels]
            else:
                grid = np.linspace(*o.universe, (o.points - 1) * self.oversample + 1)
                mfs = [np.interp(grid, base, self._prep.mfs[(o.name, t)]) for t in labels]
            mfs = np.stack(mfs) if mfs else np.zeros((0, len(grid)))
            sets[o.name] = (_frozen(grid), _frozen(mfs), labels)
        return sets

    def _cuts(self, x: dict):
        flat = {k: a.ravel() for k, a in x.items()}
        act = self._prep.activations(flat) if not self.spec.extended else self._pointwise_cuts(flat)
        n = flat[self.spec.inputs[0].name].size
        cuts = {}
        for o in self.spec.outputs:
            labels = self._sets[o.name][2]
            cuts[o.name] = (np.stack([np.broadcast_to(act[(o.name, t)], (n,)) for t in labels], axis=1)
                            if labels else np.zeros((n, 0)))  # (n, T)
        return cuts, n

    def _pointwise_cuts(self, flat: dict) -> dict:
        """{(output, term): the largest degree a rule gives it}, in fuzzylite's order of rules (a
        system with blocks, outputs in conditions or hedged conclusions: where its table bends)."""
        act: dict = {}
        for rule, ds in zip(self.spec.rules, pointwise.conclusions(self.spec, flat)):
            for c, d in zip(rule.consequents, ds):
                key = (c.variable, c.term)
                act[key] = d if key not in act else np.maximum(act[key], d)
        return act

    def _mamdani(self, x: dict, outputs=None, twin: bool = False) -> dict:
        """skfuzzy's aggregation and defuzzification at every point where some rule fires
        (`inference.consequent_values`, compiled), the outputs named (default: all). `twin`:
        the numpy twin instead (`inference.consequent_values_numpy`, no numba loaded), grouping
        the inputs by which terms they activate and working only on the part of the universe
        where those terms are non-zero (the rest adds nothing to any defuzzifier). Both equal
        `_mamdani_plain`, which tests check."""
        shape = next(iter(x.values())).shape
        if self.pointwise:
            return {k: v.reshape(shape) for k, v in pointwise.evaluate(self.spec, x, outputs).items()}
        all_cuts, n = self._cuts(x)
        out = {}
        for o in self.spec.outputs:
            if outputs is not None and o.name not in outputs:
                continue
            grid, mfs, _ = self._output_sets(o)
            cuts = all_cuts[o.name]
            y = np.full(n, o.no_fire if o.no_fire is not None else np.nan)
            if cuts.shape[1] and not twin:
                alive = mfs.max(axis=1) > 0
                rows = np.flatnonzero(((cuts > 0) & alive[None, :]).any(axis=1))
                if rows.size:
                    y[rows] = consequent_values(grid, mfs, cuts[rows], o.defuzzify)
            elif cuts.shape[1]:
                active = cuts > 0
                groups, inverse = np.unique(active, axis=0, return_inverse=True)
                inverse = inverse.ravel()
                for g, terms in enumerate(groups):
                    if not terms.any():
                        continue                       # no rule fires: no_fire
                    rows = np.flatnonzero(inverse == g)
                    nz = np.flatnonzero(mfs[terms].max(axis=0) > 0)
                    if not nz.size:
                        continue                       # the fired terms are zero on the universe
                    lo, hi = max(nz[0] - 1, 0), min(nz[-1] + 2, len(grid))
                    sub_mfs = mfs[:, lo:hi]
                    step = max(1, int(2e6 // (sub_mfs.size or 1)))
                    for s in range(0, len(rows), step):
                        r = rows[s:s + step]
                        y[r] = consequent_values_numpy(grid[lo:hi], sub_mfs, cuts[r], o.defuzzify)
            out[o.name] = y.reshape(shape)
        return out

    def _mamdani_plain(self, x: dict) -> dict:
        """The obvious version of `_mamdani`: skfuzzy's own functions, one input point at a time."""
        x = self._checked_inputs(x)
        shape = next(iter(x.values())).shape
        all_cuts, n = self._cuts(x)
        out = {}
        for o in self.spec.outputs:
            grid, mfs, _ = self._output_sets(o)
            cuts = all_cuts[o.name]
            # fired: some term's cut set is not empty (as the grouped path decides it)
            fired = (np.minimum(cuts[:, :, None], mfs[None]).max(axis=(1, 2)) > 0 if cuts.shape[1]
                     else np.zeros(n, dtype=bool))
            y = np.full(n, o.no_fire if o.no_fire is not None else np.nan)
            if fired.any():
                y[fired] = consequent_values_plain(grid, mfs, cuts[fired], o.defuzzify)
            out[o.name] = y.reshape(shape)
        return out

    # -- building -------------------------------------------------------------------------
    def _cache_key(self, held_out: int) -> str:
        blob = json.dumps({"spec": _meaning(self.spec), "method": self.requested, "tol": self.tolerance,
                           "over": self.oversample, "held": held_out, "build_with": self.build_with,
                           **_versions()}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:32]

    def _fired(self, x: dict) -> dict:
        """Per output: where some rule fires on a term that is not zero on the whole universe
        (elsewhere the evaluator gives no_fire and skfuzzy gives no value); for a pointwise
        system, where its value is not no_fire because some rule fires (and gives a set with an
        area: a rule at 5e-324 whose clipped set underflows to 0 gives no_fire there too)."""
        if self.pointwise:
            flat = {k: np.ravel(v) for k, v in x.items()}
            alive = pointwise.fired(self.spec, flat)
            if any(self.spec.output_kind(o) == "mamdani" for o in self.spec.outputs):
                with np.errstate(all="ignore"):
                    value = pointwise.evaluate(self.spec, flat, [o.name for o in self.spec.outputs
                                                                 if self.spec.output_kind(o) == "mamdani"])
                for name, y in value.items():
                    o = self.spec.variable(name)
                    alive[name] = alive[name] & ~((y == o.no_fire) | (np.isnan(y) & (o.no_fire is None or o.no_fire != o.no_fire)))
            return alive
        cuts, n = self._cuts(x)
        out = {}
        for o in self.spec.outputs:
            c = cuts[o.name]
            _, mfs, _ = self._sets[o.name]
            alive = mfs.max(axis=1) > 0 if mfs.size else np.zeros(0, dtype=bool)
            out[o.name] = ((c > 0) & alive[None, :]).any(axis=1) if c.shape[1] else np.zeros(n, dtype=bool)
        return out

    def _build(self, held_out: int, progress: bool) -> None:
        """Build from the exact path; should its skfuzzy sample disagree, once more from skfuzzy
        itself (the plain per-node path), with a note on stderr and in build_info."""
        method = self.method
        try:
            self._build_from(held_out, progress)
        except ExactPathDisagrees as e:
            print(f"note: {e}; building the evaluator with skfuzzy at every node instead (slow)", file=sys.stderr)
            self.method, self.build_with = method, "skfuzzy"
            self._build_from(held_out, progress)
            self.build_info["exact_path_refused"] = str(e)

    def _build_from(self, held_out: int, progress: bool) -> None:
        info: dict = {"build_with": self.build_with}
        self._sub = {}                 # skfuzzy systems of one output each, while building with skfuzzy
        self._table = {}
        self._table_floor = {}
        probes = probe_points(self.spec, held_out)
        n_probe = sum(len(next(iter(p.values()))) for p in probes.values())
        n_out = len(self.spec.outputs)
        # progress: a tqdm bar on stderr counting evaluations (exact or skfuzzy), shown only when the
        # evaluator is built, not loaded. Its total, set once, is an upper bound (every table's
        # evaluation budget, the measurement, and a second measurement should the table be
        # refused); budget the work turns out not to need is counted done: the bar only moves forward.
        self._bar = None
        if progress:
            upper = n_probe * n_out + (SKFUZZY_SAMPLE * n_out if self.build_with == "exact" else 0)
            if self.method == "table":
                upper += n_out * MAX_EVALUATIONS + (n_probe * n_out if self.requested == "auto" else 0)
            self._bar = _build_bar(self.spec, upper)
        try:
            if self.method == "table":
                for o in self.spec.outputs:
                    self._table[o.name] = self._sample_table(o, info)
                if any(t is None for t in self._table.values()):
                    if self.requested != "auto":
                        raise ValueError("the table method needs some rule to fire at two or more input values")
                    self.method, self._table = "mamdani", {}
                    info["table_refused"] = "a rule fires at fewer than two input values: nothing to tabulate"
                    self.deviation = self._measure(probes, info)
                elif self.requested == "auto" and self._measured(probes, info).bound_worst_rel > TABLE_BOUND:
                    info["table_refused"] = (f"the table's deviation bound {self.deviation.bound_worst_rel:.3g} of "
                                             f"the range exceeds {TABLE_BOUND:g}: the exact Mamdani path is used")
                    self.method, self._table = "mamdani", {}
                    self.deviation = self._measure(probes, info)
                elif self.requested == "table":
                    self._measured(probes, info)   # asked for a table: measured, never refused
                elif self._bar is not None:
                    self._skip(n_probe * n_out)
            else:
                self.deviation = self._measure(probes, info)
        finally:
            if self._bar is not None:
                if self._bar.total > self._bar.n:
                    self._bar.update(self._bar.total - self._bar.n)   # any budget left unspent
                self._bar.close()
            del self._bar
            del self._sub
        info["method"] = self.method
        self.build_info = info

    def _measured(self, probes: dict, info: dict) -> Deviation:
        self.deviation = self._measure(probes, info)
        return self.deviation

    def _skip(self, by: int) -> None:
        """Budgeted evaluations the build turned out not to need: counted done, so the bar's total
        is set once and it only moves forward."""
        bar = getattr(self, "_bar", None)
        if bar is not None and by > 0:
            bar.update(min(by, bar.total - bar.n))

    def _values(self, o, xs: dict) -> np.ndarray:
        """Output o's reference values at the points xs (where some rule fires): the exact path,
        or skfuzzy's own ControlSystemSimulation when building with skfuzzy."""
        if self.build_with == "skfuzzy":
            subs = getattr(self, "_sub", {})
            if o.name not in subs:
                from .compile import compile_spec
                subs[o.name] = compile_spec(self.spec, only_outputs=[o.name])
            return self._skfuzzy(subs[o.name], xs, o.name)
        n = len(next(iter(xs.values()))) if xs else 0
        y = self._mamdani(xs, outputs=[o.name])[o.name].reshape(n) if n else np.zeros(0)
        bar = getattr(self, "_bar", None)
        if bar is not None:
            bar.update(n)
        return y

    def _skfuzzy(self, sub, xs: dict, output: str) -> np.ndarray:
        """skfuzzy's output for the inputs xs, in chunks when a progress bar is shown (skfuzzy
        computes each input point on its own, so chunking does not change a value)."""
        bar = getattr(self, "_bar", None)
        n = len(next(iter(xs.values()))) if xs else 0
        if bar is None or n <= PROGRESS_CHUNK:
            y = sub.compute(xs)[output] if n else np.zeros(0)
            if bar is not None:
                bar.update(n)
            return np.asarray(y, dtype=float).reshape(n)
        parts = []
        for i in range(0, n, PROGRESS_CHUNK):
            parts.append(np.asarray(sub.compute({k: v[i:i + PROGRESS_CHUNK] for k, v in xs.items()})[output],
                                    dtype=float).reshape(-1))
            bar.update(len(parts[-1]))
        return np.concatenate(parts)

    def _dead_intervals(self, output) -> list[tuple[float, float]]:
        from .rulefile import coverage
        return [g.intervals[self.spec.inputs[0].name] for g in coverage(self.spec) if g.output == output.name]

    def _sample_table(self, o, info: dict):
        """skfuzzy's control curve on nodes that start uniform, hold every critical point of the
        input (bounds, breakpoints, crossings of two terms, and points just beside each), and
        are bisected wherever linear interpolation misses skfuzzy at an interval's midpoint by
        more than the tolerance, down to adjacent floats: a jump (mom, som, lom switch from
        one term's plateau to another's) is then located exactly, with no float in between."""
        inp = self.spec.inputs[0]
        lo, hi = inp.universe
        span = hi - lo
        dead = self._dead_intervals(o)

        def is_dead(xs):
            m = np.zeros(np.shape(xs), dtype=bool)
            for a, b in dead:
                m |= (xs >= a) & (xs <= b)
            return m

        nodes = np.union1d(np.union1d(np.linspace(lo, hi, 1025), critical_points(inp)), input_kinks(inp))
        for a, b in dead:  # sample just outside each gap: the one-sided limits
            nodes = np.union1d(nodes, [a - GAP_NUDGE * span, b + GAP_NUDGE * span,
                                       np.nextafter(a, -np.inf), np.nextafter(b, np.inf)])
        nodes = nodes[(nodes >= lo) & (nodes <= hi) & ~is_dead(nodes)]
        bends = self._cut_bends(o, nodes, info)
        if bends.size:
            nodes = np.union1d(nodes, bends[(bends >= lo) & (bends <= hi) & ~is_dead(bends)])
        fired = self._fired({inp.name: nodes})[o.name]
        nodes = nodes[fired]
        if len(nodes) < 2:
            return None          # a rule fires at fewer than two nodes: nothing to tabulate

        def f(xs):
            return self._values(o, {inp.name: xs})

        values = f(nodes)
        tol = table_tolerance(o.defuzzify, self.tolerance) * self._ranges[o.name]
        evaluated = len(nodes)
        rounds = 0
        active = np.ones(len(nodes) - 1, dtype=bool)
        misses = [0.0, 0.0]          # the largest misses of the last two rounds' failed intervals
        unresolved = False
        while True:
            mids = 0.5 * (nodes[:-1] + nodes[1:])
            # an interval whose midpoint lies in a gap straddles it: never interpolated across;
            # adjacent floats have no midpoint
            cand = active & ~is_dead(mids) & (mids > nodes[:-1]) & (mids < nodes[1:])
            idx = np.flatnonzero(cand)
            if not idx.size:
                break
            room = MAX_EVALUATIONS - evaluated
            if room <= 0 or rounds >= MAX_ROUNDS:
                unresolved = True
                break
            if len(idx) > room:
                unresolved = True
                idx = idx[:room]
            xm = mids[idx]
            ym = f(xm)
            evaluated += len(xm)
            miss = np.abs(ym - 0.5 * (values[idx] + values[idx + 1]))
            bad = miss > tol
            misses = [misses[1], float(miss[bad].max()) if bad.any() else 0.0]
            # every evaluated midpoint joins the table; only the halves of intervals that
            # missed are tested again
            order = np.argsort(np.r_[nodes, xm], kind="stable")
            nodes = np.r_[nodes, xm][order]
            values = np.r_[values, ym][order]
            missed = xm[bad]
            active = np.isin(nodes[:-1], missed) | np.isin(nodes[1:], missed)
            rounds += 1
            if unresolved:
                break
        # what the table is known to guarantee: the bisection test everywhere it was passed;
        # where the budget ran out first, the misses of the intervals left untested
        floor = tol
        tie = self._rounding_tie_step(o, nodes)
        if tie:
            # skfuzzy's own value flickers at isolated inputs (see _rounding_tie_step): no
            # table can follow it, so the claim holds only with that step added
            floor = tol + tie
            info.setdefault("rounding_tie_step", {})[o.name] = tie / self._ranges[o.name]
        if unresolved:
            floor = max(floor, *misses)
            info.setdefault("table_unresolved_miss", {})[o.name] = max(misses) / self._ranges[o.name]
        self._table_floor[o.name] = floor
        self._skip(MAX_EVALUATIONS - evaluated)
        info.setdefault("table_points", {})[o.name] = int(len(nodes))
        key = "skfuzzy_evaluations" if self.build_with == "skfuzzy" else "exact_evaluations"
        info[key] = info.get(key, 0) + evaluated
        info["bisection_rounds"] = max(rounds, info.get("bisection_rounds", 0))
        if unresolved:
            info.setdefault("table_budget_spent", []).append(o.name)
        return _frozen(nodes), _frozen(values), tuple(tuple(map(float, d)) for d in dead)

    def _cut_bends(self, o, nodes: np.ndarray, info: dict) -> np.ndarray:
        """The inputs between the given nodes where skfuzzy's control curve bends because its
        aggregated set changes form: where a term's cut level c_t(x) passes the sampled
        membership value of some term at some point of the output's grid (a clipped set's
        corner moves past a grid point, or two clipped sets trade places there), or where two
        cut levels cross. Between such points (and the input kinks of `input_kinks`) the curve
        is smooth, so the bisection's midpoint test means what it says; across one, a midpoint
        can pass while the interval misses by ten times the tolerance (a dense check found
        such intervals: tests/fuzz/generated_breakers). Each is located by bisection on the
        exact cut levels (no skfuzzy evaluation), to adjacent floats. Crossings are found where
        a cut level is monotone between two nodes (the other nodes are dense enough for that);
        at most MAX_KINKS in all: where there are more (a fine output grid), each is a small
        bend, and none is returned (build_info['cut_bends_skipped'] counts them)."""
        name = self.spec.inputs[0].name
        grid, mfs, _ = self._sets[o.name]
        if len(nodes) < 2 or not mfs.size:
            return np.zeros(0)
        c = self._cuts({name: nodes})[0][o.name]                               # (n, T)
        n_t = c.shape[1]
        levels = np.unique(mfs[(mfs > 0.0) & (mfs < 1.0)])
        lo_c, hi_c = np.minimum(c[:-1], c[1:]), np.maximum(c[:-1], c[1:])      # (n - 1, T)
        first = np.searchsorted(levels, lo_c, side="right")
        # levels strictly between the cut levels at two nodes (none where the cut is flat, as
        # on a plateau that sits exactly at a level: there the count would come out -1)
        count = np.maximum(np.searchsorted(levels, hi_c, side="left") - first, 0)
        pairs = [(t, u) for t in range(n_t) for u in range(t + 1, n_t)]
        cross = {(t, u): np.flatnonzero((c[:-1, t] - c[:-1, u]) * (c[1:, t] - c[1:, u]) < 0.0) for t, u in pairs}
        total = int(count.sum()) + sum(len(v) for v in cross.values())
        if total == 0:
            return np.zeros(0)
        if total > MAX_KINKS:
            info.setdefault("cut_bends_skipped", {})[o.name] = total
            return np.zeros(0)
        # one row per crossing: interval i, term t, other term u (-1: a level), level
        i_k, t_k = np.nonzero(count)
        reps = count[i_k, t_k]
        iv = np.repeat(i_k, reps)
        tv = np.repeat(t_k, reps)
        offs = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
        lv = levels[np.repeat(first[i_k, t_k], reps) + offs]
        uv = np.full(len(iv), -1)
        for (t, u), idx in cross.items():
            iv = np.r_[iv, idx]
            tv = np.r_[tv, np.full(len(idx), t)]
            uv = np.r_[uv, np.full(len(idx), u)]
            lv = np.r_[lv, np.zeros(len(idx))]
        rows = np.arange(len(iv))

        def g(x):
            cx = self._cuts({name: x})[0][o.name]
            other = np.where(uv >= 0, cx[rows, np.maximum(uv, 0)], lv)
            return cx[rows, tv] - other

        left, right = nodes[iv].astype(float), nodes[iv + 1].astype(float)
        g_left = g(left)
        for _ in range(MAX_ROUNDS * 2):
            mid = 0.5 * (left + right)
            open_ = (mid > left) & (mid < right)
            if not open_.any():
                break
            same = np.sign(g(mid)) == np.sign(g_left)
            left = np.where(open_ & same, mid, left)
            right = np.where(open_ & ~same, mid, right)
        info.setdefault("cut_bends", {})[o.name] = len(iv)
        return np.unique(np.r_[left, right])

    def _rounding_tie_step(self, o, nodes: np.ndarray) -> float:
        """The largest output grid step where skfuzzy's mom, som, lom or bisector value is
        decided by a rounding tie at some table node, else 0.

        Where the top of the aggregated set is a term's cut level c below that term's peak,
        skfuzzy inserts the points where the sampled membership crosses c; their membership,
        min(c, interp(crossing)), is c or falls an ulp short of it depending on the input's
        rounding, while the grid point beside them holds exactly c. So whether a crossing
        point is one of the maxima (mom, som, lom: picked by exact equality), or whether its
        segment counts as a rectangle or as a nearly flat slope (bisector's case distinction,
        whose formula then loses its digits), changes from one float input to the next: at
        isolated inputs skfuzzy's value moves to within the grid interval holding the
        crossing. A dense check found such isolated inputs (tests/fuzz/generated_breakers:
        stress1_36_lom, 58 of 200,001 inputs, 0.099 of the range on an 11-point output)."""
        if o.defuzzify == "centroid" or self.pointwise:
            return 0.0          # the pointwise path computes its maxima exactly: no rounding tie
        grid, mfs, _ = self._sets[o.name]
        if not mfs.size:
            return 0.0
        cuts = self._cuts({self.spec.inputs[0].name: nodes})[0][o.name]      # (n, T)
        peak = mfs.max(axis=1)                                                # (T,)
        level = np.minimum(cuts, peak[None, :])
        top = level.max(axis=1, keepdims=True)
        tied = (cuts > 0.0) & (cuts < peak[None, :]) & (level >= top * (1.0 - 1e-12))
        return float(np.max(np.diff(grid))) if tied.any() else 0.0

    def measure(self, probes: dict) -> tuple[Deviation, dict]:
        """(the deviation from skfuzzy measured at `probes`, what the measurement found:
        `held_out_confirms`, `exact_vs_skfuzzy`); see `_measure`."""
        info: dict = {}
        return self._measure(probes, info), info

    def answering_from(self, grid, bar=None) -> "Evaluator":
        """A copy of this evaluator that answers from the grid table `grid` (fuzzy.grid), its
        skfuzzy evaluations counted on the progress bar `bar`: what a grid measures itself by."""
        import copy
        trial = copy.copy(self)
        trial._grid, trial.method, trial._bar = grid, "grid", bar
        return trial

    def _measure(self, probes: dict, info: dict) -> Deviation:
        """The largest |evaluator - skfuzzy| per output over the probe points: where it can be
        worst (bounds, breakpoints, crossings and points beside them, every combination for
        several inputs), seeded random points, and a held-out random set that confirms the
        claim (`info['held_out_confirms']`: it does when the held-out set finds no larger one).

        The reference at every probe is `_values`: skfuzzy itself when building with skfuzzy;
        else the exact path, and then SKFUZZY_SAMPLE of the probes per output (`_skfuzzy_sample`:
        each kind's worst, the rest evenly spread) are also evaluated by skfuzzy's own
        ControlSystemSimulation: the evaluator's miss there joins the measurement as the kind
        SAMPLE_KIND (in the measured deviation, not in the claim: its points are probes already),
        the exact path's miss there (`info['exact_vs_skfuzzy']`, as a fraction of the range) is
        added to the claimed bound, and above EXACT_TOLERANCE the build is refused
        (ExactPathDisagrees)."""
        max_abs, max_rel, worst, where, bound = {}, {}, {}, {}, {}
        confirms = {}
        points = 0
        mine = {kind: self.evaluate(x) for kind, x in probes.items()}
        fired = {kind: self._fired(x) for kind, x in probes.items()}
        counts = {kind: len(next(iter(x.values()))) for kind, x in probes.items()}
        for o in self.spec.outputs:
            best, errs = {}, {}
            for kind, x in probes.items():
                ok = fired[kind][o.name]
                self._skip(counts[kind] - int(np.count_nonzero(ok)))  # only where a rule fires
                xs = {k: v[ok] for k, v in x.items()}
                if not ok.any():
                    best[kind] = (0.0, {n: float(x[n][0]) for n in x})
                    continue
                ref = self._values(o, xs)
                err = pointwise.difference(mine[kind][o.name][ok], ref)
                errs[kind] = (xs, err)
                points += int(ok.sum())
                k = int(np.argmax(err))
                best[kind] = (float(err[k]), {n: float(xs[n][k]) for n in xs})
            off = 0.0
            if self.build_with == "exact" and not self.pointwise:
                xs, err, off = self._skfuzzy_sample(o, errs)
                counts[SAMPLE_KIND] = max(counts.get(SAMPLE_KIND, 0), len(err))
                if len(err):
                    points += len(err)
                    k = int(np.argmax(err))
                    best[SAMPLE_KIND] = (float(err[k]), {n: float(xs[n][k]) for n in xs})
            floor = BOUND_FLOOR * self._ranges[o.name]
            if self.method == "table":
                floor = max(floor, self._table_floor.get(o.name, 0.0))
            # the claim as from skfuzzy at every probe: the exact path's miss at the sample added
            # (the sample's points are probes already: they are not counted twice)
            claim = max(BOUND_MARGIN * max(best[k][0] for k in best if k not in ("held-out", SAMPLE_KIND)),
                        floor) + off
            confirms[o.name] = best["held-out"][0] <= claim
            if not confirms[o.name]:
                claim = BOUND_MARGIN * best["held-out"][0] + off
            bound[o.name] = claim
            kind = max(best, key=lambda k: best[k][0])
            max_abs[o.name] = best[kind][0]
            max_rel[o.name] = best[kind][0] / self._ranges[o.name]
            worst[o.name] = best[kind][1]
            where[o.name] = kind
            if self.build_with == "exact" and not self.pointwise:
                info.setdefault("exact_vs_skfuzzy", {})[o.name] = off / self._ranges[o.name]
        info["held_out_confirms"] = confirms
        # what sampling the input terms costs against their exact semantics: the skfuzzy path samples
        # them; the pointwise path (the reference of systems skfuzzy cannot hold) evaluates them exactly
        sampling = {} if self.pointwise else input_sampling(self.spec, probes)
        return Deviation(max_abs, max_rel, worst, points, self.method, where, counts, bound,
                         {o: b / self._ranges[o] for o, b in bound.items()},
                         {o: d / self._ranges[o] for o, d in sampling.items()})

    def _skfuzzy_sample(self, o, errs: dict):
        """(points, |evaluator - skfuzzy| there, max |exact path - skfuzzy| there) at up to
        SKFUZZY_SAMPLE of the probes where output o fires: each kind's worst against the exact
        path, and the rest spread evenly over the kinds and within each. Raises
        ExactPathDisagrees where the exact path misses skfuzzy by more than EXACT_TOLERANCE."""
        from .compile import compile_spec
        names = self.spec.input_names
        if not errs:
            return {n: np.zeros(0) for n in names}, np.zeros(0), 0.0
        per = max(1, SKFUZZY_SAMPLE // len(errs))
        picks = {n: [] for n in names}
        for xs, err in errs.values():
            idx = np.unique(np.r_[int(np.argmax(err)), np.linspace(0, len(err) - 1, min(len(err), per - 1)).round()
                                  .astype(int)])
            for n in names:
                picks[n].append(xs[n][idx])
        xs = {n: np.concatenate(picks[n]) for n in names}
        ref = self._skfuzzy(compile_spec(self.spec, only_outputs=[o.name]), xs, o.name)
        exact = self._mamdani(xs, outputs=[o.name])[o.name]
        off = float(np.max(np.abs(exact - ref)))
        if not off <= EXACT_TOLERANCE * self._ranges[o.name]:
            k = int(np.argmax(np.abs(exact - ref)))
            at = ", ".join(f"{n} = {xs[n][k]!r}" for n in names)
            raise ExactPathDisagrees(f"the exact path gives {o.name} = {exact[k]!r} where skfuzzy gives {ref[k]!r} "
                                     f"({at}), {off / self._ranges[o.name]:.3g} of the range, more than "
                                     f"{EXACT_TOLERANCE:g}")
        return xs, np.abs(self.evaluate(xs)[o.name] - ref), off

    # -- cache ----------------------------------------------------------------------------
    # Entries live in fuzzycloth.signed_cache (a regular file of bounded size, HMAC-signed with
    # this install's key); `_read_entry` checks what one holds (its arrays' headers before
    # anything is allocated, no pickle, their shapes, finiteness, order and range), and
    # `_spot_check` recomputes a few inputs (the recorded worst one and the universe's corners
    # among them) with the exact path's numpy twin (skfuzzy's arithmetic; nothing is built). An
    # entry that fails is removed and rebuilt once, with a note on stderr and in
    # build_info["cache_rejected"].
    def _load(self, key: str):
        def parse(data: bytes, secret: bytes):
            table, deviation, info = _read_entry(data, key, self.spec, self.requested, secret)
            self._spot_check(table, deviation)
            return table, deviation, info
        entry, self._cache_rejected = read_entry(key, parse, "evaluator cache entry")
        return entry

    def _spot_check(self, table: dict, deviation: Deviation) -> None:
        """Recompute the recorded worst input, the universe's corners and a few random inputs
        with the exact path's numpy twin (skfuzzy's arithmetic, `inference.consequent_values_numpy`:
        no skfuzzy system is built and numba is not loaded for a table): the entry's evaluator
        must miss it by the recorded deviation at the worst input, and by no more than the
        recorded bound elsewhere."""
        saved_table, saved_method = getattr(self, "_table", None), self.method
        self._table, self.method = table, deviation.method
        try:
            rng = np.random.default_rng(20261216)
            corners = np.meshgrid(*(np.asarray(v.universe, dtype=float) for v in self.spec.inputs), indexing="ij")
            x = {v.name: np.r_[c.ravel(), rng.uniform(*v.universe, SPOT_CHECKS)]
                 for v, c in zip(self.spec.inputs, corners)}
            fired = self._fired(x)
            for o in self.spec.outputs:
                ok = np.flatnonzero(fired[o.name])
                worst = deviation.worst_input[o.name]
                xs = {n: np.r_[float(worst[n]), x[n][ok]] for n in self.spec.input_names}
                if o.name in table:
                    # and the table's own nodes where it bends most (an edited value makes a
                    # zigzag there), and a few at random: each must be skfuzzy's value
                    nodes, values, _ = table[o.name]
                    bend = np.zeros(len(nodes))
                    if len(nodes) > 2:
                        slope = np.diff(values) / np.diff(nodes)
                        bend[1:-1] = np.abs(np.diff(slope)) * np.minimum(np.diff(nodes)[:-1], np.diff(nodes)[1:])
                    pick = np.r_[np.argsort(bend)[-SPOT_BENDS:], rng.integers(0, len(nodes), SPOT_CHECKS)]
                    xs = {n: np.r_[xs[n], nodes[pick]] for n in xs}
                    keep = self._fired(xs)[o.name]
                    keep[0] = True
                    xs = {n: v[keep] for n, v in xs.items()}
                if not self._fired(xs)[o.name][0]:
                    raise BadCacheEntry(f"output '{o.name}': no rule fires at its recorded worst input")
                mine = self.evaluate(xs)[o.name]
                ref = self._mamdani(xs, outputs=[o.name], twin=True)[o.name]   # no numba, no skfuzzy system
                err = pointwise.difference(mine, ref)
                slack = 1e-9 * self._ranges[o.name]
                claimed = float(deviation.max_abs[o.name])
                if not np.all(np.isfinite(err)):
                    raise BadCacheEntry(f"output '{o.name}' is not finite at a checked input")
                if abs(err[0] - claimed) > slack + 1e-3 * claimed:
                    raise BadCacheEntry(f"output '{o.name}': the recorded deviation {claimed:.3g} is not what the "
                                        f"entry gives at its recorded worst input ({err[0]:.3g})")
                bound = float(deviation.bound.get(o.name, claimed))
                if err.max() > bound + slack:
                    raise BadCacheEntry(f"output '{o.name}' misses skfuzzy by {err.max():.3g} at a checked input, "
                                        f"more than its recorded bound {bound:.3g}")
        finally:
            self.method = saved_method
            if saved_table is None:
                with contextlib.suppress(AttributeError):
                    del self._table
            else:
                self._table = saved_table

    def _save(self, key: str) -> None:
        arrays = {}
        dead = {}
        for name, (nodes, values, gaps) in self._table.items():
            arrays[f"n_{name}"], arrays[f"v_{name}"] = nodes, values
            dead[name] = [list(g) for g in gaps]
        info = {k: v for k, v in self.build_info.items() if k != "cache_rejected"}
        write_entry(key, json.dumps({"deviation": asdict(self.deviation), "info": info, "dead": dead}), arrays)


class ExactPathDisagrees(Exception):
    """The exact path missed skfuzzy's own ControlSystemSimulation by more than EXACT_TOLERANCE."""


def _finite_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _table_value_range(o) -> tuple[float, float]:
    """The values skfuzzy's defuzzifier can give for output o, so the values a table built from
    it can hold. mom, som, lom and bisector give points of the universe. centroid gives
    sum(moment * area) / max(sum(area), eps): where the cut set's area is below eps (a rule
    fires at ~1e-16, as at the adjacent float beside a no-fire gap, which a table samples),
    that is the centroid scaled towards 0 by area / eps, so anywhere between 0 and the
    universe (an entry the evaluator wrote must not be refused by its own loader)."""
    lo, hi = (float(v) for v in o.universe)
    from .defuzzifiers import DEFUZZIFIERS
    if o.defuzzify not in DEFUZZIFIERS:          # Sugeno and Tsukamoto: a linear term may leave the universe
        return -math.inf, math.inf
    if not DEFUZZIFIERS[o.defuzzify].universe_points:
        return min(lo, 0.0), max(hi, 0.0)
    return lo, hi


def _read_entry(data: bytes, key: str, spec: FuzzySystemSpec, requested: str, secret: bytes):
    """The entry's (table, Deviation, info), after every check that needs no skfuzzy."""
    import hmac
    import io
    outputs = spec.output_names
    tables = {f"{p}_{o}.npy" for o in outputs for p in "nv"}
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        names = set(zf.namelist())
        base = {"meta.npy", "checksum.npy"}
        # a grid is asked for: this entry is the exact path's (the grid's is beside it, grid.load)
        allowed = {"table": [base | tables], "mamdani": [base], "grid": [base], "auto": [base | tables, base]}[requested]
        if names not in allowed:
            raise BadCacheEntry(f"it holds {sorted(names)[:6]}, expected {sorted(allowed[0])[:6]}")
        method = "table" if names == base | tables and len(spec.inputs) == 1 else "mamdani"
        for member in sorted(names):
            shape, dtype = member_header(zf, member)
            if member in ("meta.npy", "checksum.npy"):
                if dtype.kind != "U" or shape != () or dtype.itemsize > 4 * 1024 ** 2:
                    raise BadCacheEntry(f"{member} is not a short text ({dtype}, shape {shape})")
            else:
                if dtype != np.dtype("<f8") or len(shape) != 1 or not 2 <= shape[0] <= MAX_TABLE_POINTS:
                    raise BadCacheEntry(f"{member} is not a list of 2 to {MAX_TABLE_POINTS} floats "
                                        f"({dtype}, shape {shape})")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:  # no code is ever loaded from an entry
        meta_text = str(z["meta"])
        signature = str(z["checksum"])
        arrays = {m[:-4]: np.array(z[m[:-4]], dtype=float) for m in names if m[:2] in ("n_", "v_")}
    if not hmac.compare_digest(checksum(key, meta_text, arrays, secret), signature):
        raise BadCacheEntry("its checksum (an HMAC with this install's key) does not match its contents")
    meta = json.loads(meta_text)
    dev = meta.get("deviation") if isinstance(meta, dict) else None
    if not isinstance(dev, dict) or not isinstance(meta.get("info"), dict):
        raise BadCacheEntry("its metadata is not in the expected form")
    for field_name in ("max_abs", "max_rel", "worst_input"):
        if not isinstance(dev.get(field_name), dict) or sorted(dev[field_name]) != sorted(outputs):
            raise BadCacheEntry(f"deviation.{field_name} does not name the outputs {outputs}")
    for o in outputs:
        if not (_finite_number(dev["max_abs"][o]) and dev["max_abs"][o] >= 0 and _finite_number(dev["max_rel"][o])):
            raise BadCacheEntry(f"the deviation of '{o}' is not a finite number >= 0")
        w = dev["worst_input"][o]
        if not isinstance(w, dict) or sorted(w) != sorted(spec.input_names) or \
                not all(_finite_number(v) for v in w.values()):
            raise BadCacheEntry(f"the worst input of '{o}' is not a point of the inputs")
    if not (isinstance(dev.get("points"), int) and 0 <= dev["points"] <= 10 ** 7) or dev.get("method") != method:
        raise BadCacheEntry("its probe count or method is wrong")
    extra = {k: dev.get(k) for k in ("worst_kind", "probes", "bound", "bound_rel", "sampling_rel")}
    if not all(isinstance(v, dict) for v in extra.values()):
        raise BadCacheEntry("its metadata is not in the expected form")
    for o in outputs:
        b = extra["bound"].get(o)
        if not (_finite_number(b) and b >= dev["max_abs"][o] and _finite_number(extra["bound_rel"].get(o))):
            raise BadCacheEntry(f"the bound of '{o}' is not a finite number >= its deviation")
    deviation = Deviation(max_abs=dev["max_abs"], max_rel=dev["max_rel"], worst_input=dev["worst_input"],
                          points=dev["points"], method=dev["method"], **extra)
    table = {}
    if method == "table":
        lo, hi = spec.inputs[0].universe
        for o in spec.outputs:
            nodes, values = arrays[f"n_{o.name}"], arrays[f"v_{o.name}"]
            if nodes.shape != values.shape:
                raise BadCacheEntry(f"the table of '{o.name}' has {len(nodes)} nodes but {len(values)} values")
            if not (np.isfinite(nodes).all() and np.isfinite(values).all()):
                raise BadCacheEntry(f"the table of '{o.name}' holds non-finite numbers")
            if not (np.all(np.diff(nodes) > 0) and nodes[0] >= lo and nodes[-1] <= hi):
                raise BadCacheEntry(f"the nodes of '{o.name}' are not increasing inside [{lo:g}, {hi:g}]")
            olo, ohi = _table_value_range(o)
            pad = 1e-9 * (o.universe[1] - o.universe[0])
            if values.min() < olo - pad or values.max() > ohi + pad:
                raise BadCacheEntry(f"the table of '{o.name}' leaves its universe [{o.universe[0]:g}, "
                                    f"{o.universe[1]:g}]" + (f" (or [{olo:g}, {ohi:g}], where skfuzzy's centroid "
                                    "of a tiny cut set can land)" if o.defuzzify == "centroid" else ""))
            dead = meta.get("dead", {}).get(o.name) if isinstance(meta.get("dead"), dict) else None
            if not isinstance(dead, list) or not all(
                    isinstance(g, list) and len(g) == 2 and all(_finite_number(v) for v in g) and g[0] <= g[1]
                    for g in dead):
                raise BadCacheEntry(f"the no-fire intervals of '{o.name}' are not pairs low <= high")
            table[o.name] = (_frozen(nodes), _frozen(values), tuple(tuple(map(float, g)) for g in dead))
    return table, deviation, meta["info"]


def _as_numbers(value, what: str) -> np.ndarray:
    """A float array from a number or an array of numbers; TypeError naming `what` otherwise
    (None, strings, mappings, booleans, complex numbers, objects)."""
    if value is None or isinstance(value, (str, bytes, dict, set)):
        raise TypeError(f"{what} must be a number or an array of numbers, got {type(value).__name__}")
    try:
        a = np.asarray(value)
    except Exception as e:  # noqa: BLE001 - ragged lists and the like
        raise TypeError(f"{what} must be a number or an array of numbers ({e})") from None
    if a.dtype.kind not in "iuf":
        raise TypeError(f"{what} must be a number or an array of numbers, got "
                        f"{'booleans' if a.dtype.kind == 'b' else f'an array of dtype {a.dtype}'}")
    return a.astype(float, copy=False)


def _check_arguments(spec, method, tolerance, oversample, held_out) -> None:
    if not isinstance(spec, FuzzySystemSpec):
        hint = (" (a path: load it first with fuzzycloth.fuzzy.rulefile.load_rules(path))"
                if isinstance(spec, (str, os.PathLike)) else "")
        raise TypeError(f"spec must be a FuzzySystemSpec{hint}, got {type(spec).__name__}")
    if not isinstance(method, str):
        raise TypeError(f"method must be a string, got {type(method).__name__}")
    for name, value, lo, hi in (("oversample", oversample, 1, 64), ("held_out", held_out, 1, 1_000_000)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name} must be a whole number, got {value!r}")
        if not lo <= value <= hi:
            raise ValueError(f"{name} must be in {lo}..{hi}, got {value}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.floating)):
        raise TypeError(f"tolerance must be a number, got {tolerance!r}")
    if not (math.isfinite(tolerance) and 0 < tolerance < 1):
        raise ValueError(f"tolerance must be a fraction of the output range, 0 < tolerance < 1, got {tolerance!r}")


def _meaning(spec: FuzzySystemSpec):
    """What the cache key depends on: the system's meaning, not where it was read from
    (repr(spec) holds the file path and every node's location, so the same file loaded as
    'rules/x.yaml' and '/abs/rules/x.yaml' would be built twice)."""
    def walk(obj):
        if dataclasses.is_dataclass(obj):
            return [type(obj).__name__] + [[f.name, walk(getattr(obj, f.name))]
                                           for f in dataclasses.fields(obj) if f.compare]
        if isinstance(obj, (tuple, list)):
            return [walk(v) for v in obj]
        return repr(obj)
    return walk(dataclasses.replace(spec, name="", description="", source="", sha256=""))

