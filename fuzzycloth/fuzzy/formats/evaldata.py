"""Evaluate a rule file on a data set: rows of a CSV (or of a fuzzylite .fld file), or a grid.

Rows are read, evaluated and written in blocks (`BLOCK` rows at a time), so memory does not
grow with the number of rows. Columns are named by the rule file's input variables; a column
named like an output is a reference (another engine's outputs, as in a fuzzylite .fld
file): the largest difference between it and ours is reported per output, relative to the
output's range.

Python::

    from fuzzycloth.fuzzy.formats.evaldata import evaluate_file, evaluate_grid
    cmp = evaluate_file("tipper.fll", "tipper.fld", "ours.csv")   # writes ours.csv
    cmp.describe()                                                # deviations per output
"""
from __future__ import annotations

import csv
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from ... import limits
from ...errors import InputError, Location, Problem, RefusedInput, one_of
from ...yamlsource import check_path
from ..pointwise import difference

BLOCK = 4096
MAX_GRID_ROWS = 10_000_000


@dataclass
class Comparison:
    """Largest |ours - reference| per output column found in the data, and where."""
    rows: int = 0
    max_abs: dict = field(default_factory=dict)
    max_rel: dict = field(default_factory=dict)
    worst_row: dict = field(default_factory=dict)       # output -> (line of the data file, {input: value})
    both_nan: dict = field(default_factory=dict)        # rows where neither engine gives a value
    nan_mismatch: dict = field(default_factory=dict)    # rows where exactly one of them gives NaN
    outside: int = 0                                    # rows with an input outside its range
    first_outside: tuple = ()                           # (line, input, value, (low, high)) of the first
    exact_rel: dict = field(default_factory=dict)       # output -> max |ours - pointwise exact| / range over the rows

    def describe(self) -> str:
        if not self.max_abs:
            return f"{self.rows} row(s) evaluated; no reference output columns to compare with" + self.exact_text()
        parts = []
        for o in self.max_abs:
            line, where = self.worst_row.get(o, (0, {}))
            at = ", ".join(f"{k} = {v:g}" for k, v in where.items())
            extra = ""
            if self.both_nan.get(o):
                extra += f"; {self.both_nan[o]} row(s) where no rule fires in either (NaN)"
            if self.nan_mismatch.get(o):
                extra += f"; {self.nan_mismatch[o]} row(s) where only one engine gives NaN"
            parts.append(f"{o}: max |ours - reference| = {self.max_abs[o]:.3g} ({self.max_rel[o]:.3g} of its range)"
                         + (f" at line {line} ({at})" if at else "") + extra)
        return f"{self.rows} row(s) compared; " + "; ".join(parts) + self.exact_text()

    def exact_text(self) -> str:
        """How far the evaluator is from the exact semantics (memberships at the input, no area
        floor: fuzzy.pointwise) on the rows evaluated."""
        if not self.exact_rel:
            return ""
        return ("; from the exact semantics (memberships at the input, fuzzy.pointwise): " + ", ".join(
            f"{o} {v:.3g} of its range" for o, v in self.exact_rel.items()))

    def outside_text(self) -> str:
        """'3 row(s) have an input outside its range, the first at line 5 (x = 12 outside [0, 10])'."""
        line, name, value, (lo, hi) = self.first_outside
        return (f"{self.outside} row(s) have an input outside its range, the first at line {line} "
                f"({name} = {value!r} outside [{lo:g}, {hi:g}])")

    def as_dict(self) -> dict:
        return {"rows": self.rows, "max_abs": self.max_abs, "max_rel": self.max_rel, "outside": self.outside,
                "exact_rel": self.exact_rel,
                "both_nan": self.both_nan, "nan_mismatch": self.nan_mismatch,
                "worst": {o: {"line": w[0], "inputs": w[1]} for o, w in self.worst_row.items()}}


def _reader(path: str) -> tuple[Iterator, str]:
    """(rows as (line number, [fields])) and the separator kind, from a CSV or .fld file."""
    check_path(path)
    p = Path(path)
    if not p.is_file():
        raise InputError(Problem(Location(path), "file not found (or not a regular file)"))
    fld = p.suffix.lower() == ".fld"
    fh = open(p, newline="", encoding="utf-8", errors="replace")

    def rows():
        with fh:
            if fld:
                for n, line in enumerate(fh, 1):
                    if len(line) > limits.SCALAR_CHARS.value:
                        raise InputError(Problem(Location(path, n, 1), "line longer than "
                                                 f"{limits.SCALAR_CHARS.value} characters"))
                    s = line.split("#", 1)[0].strip()
                    if s:
                        yield n, s.split()
            else:
                for row in csv.reader(l for l in fh if not l.startswith("#")):
                    if row and any(c.strip() for c in row):
                        yield None, [c.strip() for c in row]
    return rows(), "fld" if fld else "csv"


def _columns(path: str, header: list[str], line: int, spec) -> tuple[list[int], dict]:
    names = spec.input_names
    outs = spec.output_names
    if not any(h in names or h in outs for h in header):   # not recognised: nothing of it is quoted
        raise InputError(Problem(Location(path, line, 1),
                                 f"the first line is not a header of input names (none of its {len(header)} "
                                 f"field(s) names an input or output of the rule file; not quoted here); the "
                                 f"header names the inputs {one_of(names)} and, as reference values, any of the "
                                 f"outputs {one_of(outs)}"))
    seen = {}
    for i, h in enumerate(header):
        if h in seen:
            raise InputError(Problem(Location(path, line, 1), f"column '{h}' is given twice"))
        if h not in names and h not in outs:
            raise InputError(Problem(Location(path, line, 1),
                                     f"unknown column '{limits.excerpt(h)}'; columns are the inputs "
                                     f"{one_of(names)} and, as reference values, the outputs {one_of(outs)}"))
        seen[h] = i
    missing = [n for n in names if n not in seen]
    if missing:
        raise InputError(Problem(Location(path, line, 1), f"no column for input(s) {', '.join(missing)}; "
                                                          f"the header must name every input: {', '.join(names)}"))
    return [seen[n] for n in names], {o: seen[o] for o in outs if o in seen}


def _blocks(path, rows, width, kind):
    """Blocks of (lines, float array rows x width)."""
    lines, values = [], []
    counter = itertools.count(2)
    for n, fields in rows:
        n = n if n is not None else next(counter)
        if len(fields) != width:
            raise InputError(Problem(Location(path, n, 1), f"{len(fields)} value(s) where the header has {width}"))
        try:
            row = [float(f) for f in fields]
        except ValueError:
            bad = next(f for f in fields if not _is_float(f))
            raise InputError(Problem(Location(path, n, 1), f"'{limits.excerpt(bad)}' is not a number")) from None
        lines.append(n)
        values.append(row)
        if len(values) == BLOCK:
            yield lines, np.array(values, dtype=float)
            lines, values = [], []
    if values:
        yield lines, np.array(values, dtype=float)


def _is_float(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def _finite(path, lines, x: dict) -> None:
    for name, a in x.items():
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(Problem(Location(path, lines[i], 1), f"input '{name}' is {a[i]}; inputs must be "
                                                                  "finite numbers"))


def _evaluate(ev, path, lines, x: dict) -> dict:
    _finite(path, lines, x)
    try:
        return ev.evaluate(x)
    except RefusedInput as e:
        v = next(v for v in ev.spec.inputs if ev.out_of_range(v.name) == "error"
                 and ((x[v.name] < v.universe[0]) | (x[v.name] > v.universe[1])).any())
        bad = (x[v.name] < v.universe[0]) | (x[v.name] > v.universe[1])
        i = int(np.flatnonzero(bad)[0])
        raise InputError(Problem(Location(path, lines[i], 1), f"{e}; the rule file refuses inputs outside the "
                                                              "universe")) from None


def header_comment(spec, ev, what: str) -> list[str]:
    return [f"# fuzzycloth rules eval of {spec.source} (sha256 {spec.sha256[:16]}) on {what}",
            f"# evaluator: {ev.path}; deviation bound: {ev.deviation.describe()}"]


def _writer(output):
    if output in (None, "-"):
        import sys
        return None, sys.stdout
    from ...atomic import atomic_path
    ctx = atomic_path(Path(output))
    tmp = ctx.__enter__()
    return ctx, open(tmp, "w", encoding="utf-8", newline="")


def _finish(ctx, fh, ok: bool):
    if ctx is None:
        fh.flush()
        return
    fh.close()
    if ok:
        ctx.__exit__(None, None, None)
    else:
        ctx.__exit__(RuntimeError, RuntimeError(), None)


def _format(a: np.ndarray) -> list[str]:
    """Each number as the shortest text that reads back to the same double (Python's repr)."""
    return [repr(v) for v in a.astype(float).tolist()]


OUTSIDE = ("refuse", "clip", "nan")


def evaluate_file(rules, data: str, output: str | None = None, *, evaluator=None,
                  outside: str = "refuse") -> Comparison:
    """Evaluate the rule file (path or spec) on every row of `data` (CSV with a header, or a
    fuzzylite .fld file) and write inputs and outputs as CSV to `output` (None: no file,
    "-": standard output). Reference output columns in the data are compared with ours.
    Rows with an input outside its range (as MATLAB's evalfis, counted and the first one
    named): `outside="refuse"` raises InputError once they are counted (nothing is written to a
    file), "clip" evaluates them at the range's end, "nan" writes NaN outputs for them."""
    if outside not in OUTSIDE:
        raise ValueError(f"outside must be one of {OUTSIDE}, got {outside!r}")
    spec, ev = _spec_and_evaluator(rules, evaluator)
    rows, kind = _reader(str(data))
    first = next(rows, None)
    if first is None:
        raise InputError(Problem(Location(str(data)), "no header line; the first line names the columns"))
    hline, header = first
    hline = hline or 1
    in_cols, ref_cols = _columns(str(data), header, hline, spec)
    cmp = Comparison()
    ranges = {o.name: o.span for o in spec.outputs}
    ctx, fh = (None, None) if output is None else _writer(output)
    ok = False
    try:
        if fh is not None:
            fh.write("\n".join(header_comment(spec, ev, str(data))) + "\n")
            fh.write(",".join(spec.input_names + spec.output_names) + "\n")
        for lines, block in _blocks(str(data), rows, len(header), kind):
            x = {n: block[:, c] for n, c in zip(spec.input_names, in_cols)}
            _finite(str(data), lines, x)
            away = _outside(spec, lines, x, cmp)
            if outside == "refuse" and cmp.outside:
                continue   # count them all, evaluate and write nothing more
            if outside == "nan" and away.any():   # evaluated inside the range, then blanked
                inside = {v.name: np.clip(x[v.name], *v.universe) for v in spec.inputs}
                out = {o: np.where(away, np.nan, np.asarray(y, dtype=float))
                       for o, y in _evaluate(ev, str(data), lines, inside).items()}
            else:
                out = _evaluate(ev, str(data), lines, x)
            _exact_difference(spec, x, out, away if outside == "nan" else None, cmp)
            cmp.rows += len(lines)
            for o, c in ref_cols.items():
                ours, ref = np.asarray(out[o], dtype=float), block[:, c]
                nan_o, nan_r = np.isnan(ours), np.isnan(ref)
                cmp.both_nan[o] = cmp.both_nan.get(o, 0) + int((nan_o & nan_r).sum())
                cmp.nan_mismatch[o] = cmp.nan_mismatch.get(o, 0) + int((nan_o ^ nan_r).sum())
                d = np.where(nan_o | nan_r, -1.0, difference(ours, ref))   # the same infinity: equal
                i = int(np.argmax(d))
                if d[i] >= 0 and d[i] >= cmp.max_abs.get(o, -1.0):
                    cmp.max_abs[o] = float(d[i])
                    cmp.max_rel[o] = float(d[i] / ranges[o])
                    cmp.worst_row[o] = (lines[i], {n: float(x[n][i]) for n in spec.input_names})
            if fh is not None:
                cols = [_format(x[n]) for n in spec.input_names] + [_format(np.asarray(out[o], dtype=float))
                                                                     for o in spec.output_names]
                fh.write("\n".join(",".join(r) for r in zip(*cols)) + "\n")
        if outside == "refuse" and cmp.outside:
            raise InputError(Problem(Location(str(data), cmp.first_outside[0], 1),
                                     f"{cmp.outside_text()}; give --clip to evaluate them at the range's end "
                                     "(as a scene's controller does), or --nan-outside to write NaN outputs for them"))
        ok = True
    finally:
        if fh is not None:
            _finish(ctx, fh, ok)
    return cmp


def _exact_difference(spec, x: dict, out: dict, away, cmp: Comparison) -> None:
    """The largest |evaluator - pointwise exact| per output on these rows, into cmp.exact_rel
    (the inputs clipped to their universes as the evaluator takes them; NaN on both: equal)."""
    from ..pointwise import evaluate
    inside = {v.name: np.clip(x[v.name], *v.universe) for v in spec.inputs}
    with np.errstate(all="ignore"):
        exact = evaluate(spec, inside)
    for o in spec.outputs:
        ours, ref = np.asarray(out[o.name], dtype=float), np.asarray(exact[o.name], dtype=float)
        keep = np.ones(ours.shape, dtype=bool) if away is None else ~away
        both = np.isnan(ours) & np.isnan(ref)
        d = np.where(both | ~keep, 0.0, difference(ours, ref))
        d = np.where(np.isnan(d), np.inf, d)       # a value on one side only: as far as can be
        r = float(d.max(initial=0.0)) / o.span
        cmp.exact_rel[o.name] = max(cmp.exact_rel.get(o.name, 0.0), r)


def _outside(spec, lines, x: dict, cmp: Comparison) -> np.ndarray:
    """Which rows of a block have an input outside its range; counted into `cmp` (the first
    one kept)."""
    away = np.zeros(len(lines), dtype=bool)
    first = None
    for v in spec.inputs:
        lo, hi = v.universe
        out = (x[v.name] < lo) | (x[v.name] > hi)
        if out.any():
            i = int(np.flatnonzero(out)[0])
            if first is None or i < first[0]:
                first = (i, v)
        away |= out
    if first is not None and not cmp.outside:
        i, v = first
        cmp.first_outside = (lines[i], v.name, float(x[v.name][i]), v.universe)
    cmp.outside += int(away.sum())
    return away


def grid_rows(spec, n: int) -> int:
    return int(n) ** len(spec.inputs)


def check_grid(spec, n: int) -> int:
    """The row count of an n-point-per-input grid of `spec`, or one message at --grid when it is
    too small or too large (checked from the rule file alone, before any evaluator is built)."""
    total = grid_rows(spec, n)
    if n < 2 or total > MAX_GRID_ROWS:
        raise InputError(Problem(Location("--grid"), f"--grid {n}: give at least 2 points per input and at most "
                                                     f"{MAX_GRID_ROWS} rows in all ({len(spec.inputs)} input(s): "
                                                     f"{n}^{len(spec.inputs)} = {total:.3g})"))
    return total


def evaluate_grid(rules, n: int, output: str | None = None, *, evaluator=None) -> int:
    """Evaluate on an n-point-per-input grid over the universes (first input slowest) and write
    it as CSV; returns the number of rows. Streamed in blocks."""
    spec, _ = _spec_and_evaluator(rules, evaluator=False)
    total = check_grid(spec, n)          # before the evaluator is built
    _, ev = _spec_and_evaluator(spec, evaluator)
    axes = [np.linspace(*v.universe, n) for v in spec.inputs]
    ctx, fh = _writer(output)
    ok = False
    try:
        fh.write("\n".join(header_comment(spec, ev, f"a {' x '.join([str(n)] * len(axes))} grid")) + "\n")
        fh.write(",".join(spec.input_names + spec.output_names) + "\n")
        shape = tuple(len(a) for a in axes)
        for start in range(0, total, BLOCK):
            idx = np.unravel_index(np.arange(start, min(total, start + BLOCK)), shape)
            x = {v.name: axes[k][i] for k, (v, i) in enumerate(zip(spec.inputs, idx))}
            out = ev.evaluate(x)
            cols = [_format(x[v]) for v in spec.input_names] + [_format(np.asarray(out[o], dtype=float))
                                                                 for o in spec.output_names]
            fh.write("\n".join(",".join(r) for r in zip(*cols)) + "\n")
        ok = True
    finally:
        _finish(ctx, fh, ok)
    return total


def _spec_and_evaluator(rules, evaluator):
    from ..evaluator import Evaluator
    from ..rulefile import load_rules
    from ..spec import FuzzySystemSpec
    spec = rules if isinstance(rules, FuzzySystemSpec) else load_rules(rules)
    if evaluator is False:   # the spec alone
        return spec, None
    if evaluator is None and any(o.lock_previous for o in spec.outputs):
        from ..pointwise import ExactEvaluator       # rows in order: each takes the state of the rows before
        return spec, ExactEvaluator(spec)
    return spec, evaluator or Evaluator(spec)
