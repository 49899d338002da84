"""A fast, thread-safe evaluator of a compiled fuzzy system, with a measured error bound.

It answers by one of three paths (its `path`; `method` is the old spelling), all built from the
skfuzzy system itself:

* ``table`` (one input, any defuzzifier; auto's choice when its bound is within TABLE_BOUND
  of the output range): skfuzzy's control curve sampled on nodes that hold every critical point
  of the input and are bisected down to adjacent floats where interpolation misses
  (fuzzy.tables). Evaluation is `np.interp`.
* ``exact`` (any number of inputs, any defuzzifier): the exact path (fuzzy.exact.ExactPath:
  exact vectorised fuzzification, rule strengths and cut levels, then skfuzzy's own aggregation
  and defuzzification), equal to skfuzzy to rounding on any universe; for a system skfuzzy
  cannot hold (Sugeno, Tsukamoto, other operators), fuzzy.pointwise.
* ``grid`` (two inputs, asked for): a bilinear grid table (fuzzy.grid), where its measured
  bound allows, else the exact path.

Whichever it answers by, the evaluator measures its largest deviation from skfuzzy where it
can be worst when it is built (fuzzy.deviation: bounds, breakpoints, crossings and the points
beside them, seeded random points and a held-out set that confirms the claim), and exposes it
as `.deviation` (with `.bound`, the claimed bound). Built tables and their measured deviations
are cached on disk (fuzzy.evaluator_cache, in fuzzycloth.signed_cache: ``$FUZZYCLOTH_CACHE`` or
``~/.cache/fuzzycloth``), keyed by the rule file's content and the versions of everything that
could change them.

Policies: inputs outside the universe are clipped (skfuzzy's behaviour) or rejected, per
input (`out_of_range` in the file, or the `out_of_range` argument); where no rule fires an
output takes the file's `no_fire` value; NaN input raises `ValueError`.

An `Evaluator` holds only read-only numpy arrays: share one between threads or processes.
"""
from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping

import numpy as np

from ..errors import RefusedInput
from . import evaluator_cache, tables
from .deviation import BUILD_SOURCES, Oracle, measure
from .exact import ExactPath
from .operators import skfuzzy_can_hold, why_not_skfuzzy
from .probes import DEFAULT_TOLERANCE, Deviation
from .spec import FuzzySystemSpec

HELD_OUT = 2000
EVALUATOR_PATHS = ("auto", "table", "exact", "grid")
EVALUATOR_METHODS = EVALUATOR_PATHS     # the old name, still importable
OLD_PATH_NAMES = {"mamdani": "exact"}  # "mamdani" named the exact path, which also answers Sugeno systems


class Evaluator:
    def __init__(self, spec: FuzzySystemSpec, *, path: str | None = None, tolerance: float = DEFAULT_TOLERANCE,
                 oversample: int = 1, out_of_range: str | None = None, use_cache: bool = True,
                 held_out: int = HELD_OUT, progress: bool = False, build_with: str = "exact",
                 method: str | None = None):
        """`path`: 'auto' (the default), 'table', 'exact' or 'grid'; `method` is its old
        spelling, still accepted (give one of the two)."""
        path = _path_argument(path, method)
        _check_arguments(spec, path, tolerance, oversample, held_out)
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
        path = OLD_PATH_NAMES.get(path, path)
        if path not in EVALUATOR_PATHS:
            raise ValueError(f"path must be 'auto', 'table', 'exact' or 'grid', got {path!r}")
        if out_of_range not in (None, "clip", "error"):
            raise ValueError(f"out_of_range must be 'clip' or 'error', got {out_of_range!r}")
        if path == "table" and len(spec.inputs) != 1:
            raise ValueError("the table path needs exactly one input")
        if path == "grid" and len(spec.inputs) != 2:
            raise ValueError("the grid path needs exactly two inputs")
        self.spec = spec
        self.requested = path
        # auto: one input is tabulated (any defuzzifier) and kept if its measured deviation is
        # within TABLE_BOUND of the range, else the exact path is used, with a note
        # grid (two inputs, asked for: its build costs 13-34 s of the exact path, worth it only
        # for many points): the exact path until fuzzy.grid has measured the table's bound
        # a Tsukamoto output (fuzzylite's) may be infinite where a sigmoid's activation is 1: no
        # table can follow that, so such a system keeps the exact path
        tabulate = len(spec.inputs) == 1 and not any(spec.output_kind(o) == "tsukamoto" for o in spec.outputs)
        self.path = "table" if path == "auto" and tabulate else \
            ("exact" if path in ("auto", "grid") else path)
        self.tolerance = tolerance
        self.oversample = int(oversample)
        self._policy = {v.name: out_of_range or v.out_of_range for v in spec.inputs}
        self.exact = ExactPath(spec, self.oversample, self.pointwise)
        self._table: dict = {}
        self._grid = None
        key = evaluator_cache.cache_key(self, held_out)
        entry, rejected = evaluator_cache.load(self, key) if use_cache else (None, None)
        if entry is None:
            built = tables.build(self, held_out, progress)
            self._table, self.deviation, self.build_info = built.table, built.deviation, built.info
            self.path, self.build_with = built.path, built.build_with
            if use_cache:
                evaluator_cache.save(key, self._table, self.deviation, self.build_info)
        else:
            self._table, self.deviation, self.build_info = entry
            self.path = self.deviation.path
        self.build_info = dict(self.build_info, cached=entry is not None)
        if rejected:
            self.build_info["cache_rejected"] = rejected
        if path == "grid":
            from .grid import choose   # two inputs: a bilinear grid table, where its measured bound allows
            grid, deviation, info, rejected = choose(self, key, held_out, use_cache, progress)
            if rejected:
                self.build_info["grid_cache_rejected"] = rejected
            if grid is None:
                self.build_info["grid_refused"] = info.get("refused", "no grid")
            else:    # answer from the grid; the exact path's deviation stays in exact_deviation
                self.exact_deviation, self._grid, self.path, self.deviation = self.deviation, grid, "grid", deviation
            self.build_info["grid"] = info

    def __setstate__(self, state):
        # numpy unpickles arrays writeable: keep them read-only in the receiving process too
        self.__dict__.update(state)
        for nodes, values, _ in self._table.values():
            nodes.setflags(write=False)
            values.setflags(write=False)

    # -- public ---------------------------------------------------------------------------
    @property
    def method(self) -> str:
        """The old spelling of `path` (read-only)."""
        return self.path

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
        if self.path == "grid":
            return self._grid.evaluate(x)
        if self.path == "table":
            return self._from_table(x)
        return self.exact.values(x)

    def curve(self, output: str | None = None):
        """(nodes, values, dead, no_fire) of a one-input table evaluator's control curve:
        ``evaluate`` gives np.interp(x, nodes, values) at the clipped input x, and no_fire
        (NaN when the file gives none) where x lies in a closed interval of ``dead``."""
        if self.path != "table":
            raise ValueError(f"only a table evaluator has a control curve (this one is {self.path})")
        o = next((o for o in self.spec.outputs if o.name == (output or self.spec.outputs[0].name)), None)
        if o is None:
            raise ValueError(f"no output {output!r}; outputs: {self.spec.output_names}")
        nodes, values, dead = self._table[o.name]
        return nodes, values, dead, float(o.no_fire) if o.no_fire is not None else float("nan")

    @property
    def grid_table(self):
        """The two-input grid table (fuzzy.grid.GridTable) this evaluator answers from (path
        'grid'), else None."""
        return self._grid if self.path == "grid" else None

    def out_of_range(self, input: str) -> str:
        """The policy for input values outside the universe: 'clip' or 'error'."""
        return self._policy[input]

    @property
    def input_names(self):
        return self.spec.input_names

    @property
    def output_names(self):
        return self.spec.output_names

    def answering_from(self, table) -> "Evaluator":
        """A copy of this evaluator that answers from `table`: one-input tables {output: (nodes,
        values, no-fire intervals)}, a grid table (fuzzy.grid.GridTable), or None for the exact
        path. What a table is measured and checked by."""
        trial = copy.copy(self)
        if table is None:
            trial.path = "exact"
        elif isinstance(table, dict):
            trial._table, trial.path = table, "table"
        else:
            trial._grid, trial.path = table, "grid"
        return trial

    def measure(self, probes: dict, bar=None) -> tuple[Deviation, dict]:
        """(the deviation from skfuzzy measured at `probes`, what the measurement found:
        `held_out_confirms`, `exact_vs_skfuzzy`), its evaluations counted on the progress bar
        `bar`; see `deviation.measure`."""
        info: dict = {}
        return measure(self, probes, info, Oracle(self.exact, self.build_with, bar)), info

    def _from_table(self, x: dict) -> dict:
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


def _path_argument(path, method):
    """The evaluation path asked for by `path=` or by its old spelling `method=`."""
    if path is not None and method is not None:
        raise TypeError("give path= or method= (its old spelling), not both")
    return path if path is not None else method if method is not None else "auto"


def _check_arguments(spec, path, tolerance, oversample, held_out) -> None:
    if not isinstance(spec, FuzzySystemSpec):
        hint = (" (a path: load it first with fuzzycloth.fuzzy.rulefile.load_rules(path))"
                if isinstance(spec, (str, os.PathLike)) else "")
        raise TypeError(f"spec must be a FuzzySystemSpec{hint}, got {type(spec).__name__}")
    if not isinstance(path, str):
        raise TypeError(f"path must be a string, got {type(path).__name__}")
    for name, value, lo, hi in (("oversample", oversample, 1, 64), ("held_out", held_out, 1, 1_000_000)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name} must be a whole number, got {value!r}")
        if not lo <= value <= hi:
            raise ValueError(f"{name} must be in {lo}..{hi}, got {value}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.floating)):
        raise TypeError(f"tolerance must be a number, got {tolerance!r}")
    if not (math.isfinite(tolerance) and 0 < tolerance < 1):
        raise ValueError(f"tolerance must be a fraction of the output range, 0 < tolerance < 1, got {tolerance!r}")
