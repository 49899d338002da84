"""A two-input rule base as a grid table with bilinear lookup, and its measured bound.

The table is built from the evaluator's exact vectorised path (fuzzy.exact, which repeats
skfuzzy's arithmetic, `inference.consequent_values`), on a rectilinear grid of the two input
universes whose lines start as every critical point of each input (the universe bounds, every
term's breakpoints and centre, every crossing of two terms: `probes.critical_points`, less
the points beside each) and a uniform set, and are refined where the surface bends: each
round, every cell's centre and edge midpoints are computed exactly, and an interval of either
input whose midpoints miss bilinear interpolation by more than the tolerance (a fraction of
the output range, `grid_tolerance`) is split in two, the largest misses first, until no
interval misses or the grid would hold more than `limits.TABLE_GRID_POINTS` nodes. A jump
(mom, som and lom switch plateaus along curves of the input plane; centroid and bisector where
rules switch abruptly) cannot be followed by grid lines: its miss does not shrink as the
cells do, and the refinement stops early when the largest miss, above GRID_BOUND, lies in an
interval narrower than JUMP_WIDTH of the span.

The deviation bound is measured against skfuzzy as the evaluator's is (`deviation.measure`:
the exact path at every probe, skfuzzy's own `ControlSystemSimulation` at a sample of them;
`probes.probe_points`): at the bounds, breakpoints, crossings, the floats
adjacent to each and the corners; at grid-cell centres and edge midpoints (the cells that
bend most, and random ones); at seeded random points; the claim is BOUND_MARGIN times the
largest found (at least the refinement's tolerance), confirmed on a held-out random set.
A grid whose bound exceeds GRID_BOUND of an output's range is refused: the evaluator keeps
its exact vectorised path, and its build_info says why, with the figure.

Lookup: `bilinear_numba` (compiled, for batches) and `bilinear_numpy` (plain numpy, the
obviously-correct twin a test compares it with). Both clip nothing: the evaluator clips
inputs to the universes first.

Grids and refusals are cached beside the evaluator's entries, signed with the same per-install
HMAC key and checked on load like them (fuzzycloth.signed_cache).
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import zipfile
from dataclasses import asdict, dataclass

import numpy as np

from .. import limits
from .exact import frozen

GRID_VERSION = 2               # 2: an entry's deviation records its evaluation path as 'path' (was 'method')
INITIAL_LINES = 33             # uniform lines per input the grid starts from (with the critical points)
GRID_TOLERANCE = 1e-5          # of the output range: the refinement test of centroid grids
GRID_BOUND = 2e-3              # of the output range: a grid is used only if its measured bound is within this
SPLIT_SHARE = 0.25            # of an input's intervals split in one round at most
MAX_GRID_ROUNDS = 60           # refinement rounds
JUMP_WIDTH = 1e-4              # of an input's span: a miss above GRID_BOUND in a narrower interval is a jump
CELL_PROBES = 300              # random cells whose centre and edge midpoints are compared with skfuzzy
BENT_PROBES = 100              # and the cells that bend most
REFINE_SHARE = 4               # exact evaluations per grid node the progress bar allows the refinement
SPOT_NODES = 16                # grid nodes recomputed (exact path) when a cache entry is loaded


def grid_tolerance(defuzzify: str) -> float:
    """The refinement test of a grid, as a fraction of the output range (the 1-D table's test
    for the staircases of bisector, mom, som and lom; GRID_TOLERANCE for centroid)."""
    from .probes import DEFAULT_TOLERANCE, table_tolerance
    return max(GRID_TOLERANCE, table_tolerance(defuzzify, DEFAULT_TOLERANCE))


# --- lookup ------------------------------------------------------------------------------
def _cells(lines: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.clip(np.searchsorted(lines, q, side="right") - 1, 0, len(lines) - 2)


def bilinear_numpy(xs, ys, values, qx, qy) -> np.ndarray:
    """Bilinear interpolation of values (nx, ny) on the lines xs (nx,), ys (ny,) at the points
    (qx, qy) inside the grid: the plain version."""
    qx = np.asarray(qx, dtype=float)
    qy = np.asarray(qy, dtype=float)
    i = _cells(xs, qx)
    j = _cells(ys, qy)
    tx = (qx - xs[i]) / (xs[i + 1] - xs[i])
    ty = (qy - ys[j]) / (ys[j + 1] - ys[j])
    v00, v10 = values[i, j], values[i + 1, j]
    v01, v11 = values[i, j + 1], values[i + 1, j + 1]
    return (v00 * (1.0 - tx) + v10 * tx) * (1.0 - ty) + (v01 * (1.0 - tx) + v11 * tx) * ty


try:
    from numba import njit
    HAVE_NUMBA = True
except ImportError:            # pragma: no cover - numba is an install requirement
    HAVE_NUMBA = False

if HAVE_NUMBA:
    @njit(cache=True)
    def _bilinear_kernel(xs, ys, values, qx, qy, out):
        nx, ny = xs.shape[0], ys.shape[0]
        for k in range(qx.shape[0]):
            x, y = qx[k], qy[k]
            i = min(max(np.searchsorted(xs, x, side="right") - 1, 0), nx - 2)
            j = min(max(np.searchsorted(ys, y, side="right") - 1, 0), ny - 2)
            tx = (x - xs[i]) / (xs[i + 1] - xs[i])
            ty = (y - ys[j]) / (ys[j + 1] - ys[j])
            out[k] = ((values[i, j] * (1.0 - tx) + values[i + 1, j] * tx) * (1.0 - ty)
                      + (values[i, j + 1] * (1.0 - tx) + values[i + 1, j + 1] * tx) * ty)


def bilinear_numba(xs, ys, values, qx, qy) -> np.ndarray:
    """`bilinear_numpy`, compiled (numpy where numba is missing)."""
    if not HAVE_NUMBA:         # pragma: no cover
        return bilinear_numpy(xs, ys, values, qx, qy)
    qx = np.asarray(qx, dtype=float)
    qy = np.asarray(qy, dtype=float)
    shape = np.broadcast_shapes(qx.shape, qy.shape)
    fx = np.ascontiguousarray(np.broadcast_to(qx, shape)).ravel()
    fy = np.ascontiguousarray(np.broadcast_to(qy, shape)).ravel()
    out = np.empty(fx.size)
    _bilinear_kernel(xs, ys, values, fx, fy, out)
    return out.reshape(shape)


@dataclass(frozen=True, eq=False)
class GridTable:
    """Every output of a two-input rule base on one rectilinear grid: values[o] (nx, ny) at
    the lines xs (first input) and ys (second input)."""
    inputs: tuple            # (first input, second input)
    xs: np.ndarray
    ys: np.ndarray
    values: dict             # output -> (nx, ny)

    @property
    def points(self) -> int:
        return len(self.xs) * len(self.ys)

    def evaluate(self, x: dict, lookup=None) -> dict:
        """{output: array} at the (already clipped, broadcast) inputs x."""
        lookup = lookup or bilinear_numba
        a, b = self.inputs
        qx, qy = x[a], x[b]
        return {o: lookup(self.xs, self.ys, v, qx, qy).reshape(np.shape(qx)) for o, v in self.values.items()}

    def __setstate__(self, state):
        # numpy unpickles arrays writeable: keep them read-only in the receiving process too
        object.__setattr__(self, "__dict__", state)
        for arr in (self.xs, self.ys, *self.values.values()):
            arr.setflags(write=False)


# --- building ----------------------------------------------------------------------------
def axis_lines(v) -> np.ndarray:
    """The grid lines an input starts with: INITIAL_LINES uniform, its universe bounds, and its
    critical points (`probes.critical_points`: breakpoints, centres, crossings) without the
    points beside each (a run of critical points closer than 3e-6 of the span is one line, its
    middle one; none closer than that to a bound)."""
    from .probes import critical_points
    lo, hi = (float(u) for u in v.universe)
    c = critical_points(v)
    span = hi - lo
    starts = np.flatnonzero(np.r_[True, np.diff(c) > 3e-6 * span])
    ends = np.r_[starts[1:], len(c)]
    middles = c[(starts + ends - 1) // 2]
    # a run at a bound is one-sided (its middle is not the bound): the bound is a line anyway
    middles = middles[(middles - lo > 3e-6 * span) & (hi - middles > 3e-6 * span)]
    return np.union1d(np.union1d(np.linspace(lo, hi, INITIAL_LINES), middles), [lo, hi])


class _Exact:
    """The evaluator's exact vectorised path at points of the plane, each point computed once."""

    def __init__(self, ev, bar=None):
        self.ev = ev
        self.bar = bar
        self.names = ev.spec.input_names
        self.outputs = ev.spec.output_names
        self.known: dict = {}
        self.evaluations = 0

    def __call__(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """(len(outputs), n) exact values at the points (px, py)."""
        px, py = np.ravel(px), np.ravel(py)
        keys = list(zip(px.tolist(), py.tolist()))
        missing = [k for k in dict.fromkeys(keys) if k not in self.known]
        if missing:
            mx = np.array([k[0] for k in missing])
            my = np.array([k[1] for k in missing])
            got = self.ev.exact.values({self.names[0]: mx, self.names[1]: my})
            cols = np.stack([got[o] for o in self.outputs], axis=1)
            self.known.update(zip(missing, cols))
            self.evaluations += len(missing)
            if self.bar is not None:      # never past the refinement's share of the bar's total
                self.bar.update(max(0, min(len(missing), self.bar.limit - self.bar.n)))
        return np.stack([self.known[k] for k in keys], axis=1) if keys else np.zeros((len(self.outputs), 0))

    def on(self, xs, ys) -> np.ndarray:
        """(len(outputs), len(xs), len(ys)) on the grid of lines xs, ys."""
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        return self(gx, gy).reshape(len(self.outputs), len(xs), len(ys))


def _mids(lines):
    m = 0.5 * (lines[:-1] + lines[1:])
    return m, (m > lines[:-1]) & (m < lines[1:])


def refine(ev, ranges: dict, tolerances: dict, max_points: int, bar=None):
    """(xs, ys, values (outputs, nx, ny), the exact evaluations, info) of the refined grid (see
    the module's text). Misses are counted in units of each output's tolerance; info's
    unresolved_tolerances is the largest left above 1 (a jump, adjacent floats, a full grid)."""
    a, b = ev.spec.inputs
    exact = _Exact(ev, bar)
    xs, ys = axis_lines(a), axis_lines(b)
    scale = np.array([1.0 / (ranges[o] * tolerances[o]) for o in exact.outputs])[:, None, None]
    info = {"rounds": 0}
    history = []
    unresolved = 0.0
    jump = False
    if len(xs) * len(ys) > max_points:
        info["initial_points"] = len(xs) * len(ys)     # the critical lines alone are too many
        return xs, ys, None, exact, info
    while True:
        V = exact.on(xs, ys)
        if not np.all(np.isfinite(V)):
            info["no_fire_nodes"] = int(np.count_nonzero(~np.all(np.isfinite(V), axis=0)))
            return xs, ys, V, exact, info
        if info["rounds"] >= MAX_GRID_ROUNDS:
            break
        xm, xok = _mids(xs)
        ym, yok = _mids(ys)
        # misses in units of each output's tolerance, the worst output at each point
        h = (np.abs(exact.on(xm, ys) - 0.5 * (V[:, :-1, :] + V[:, 1:, :])) * scale).max(axis=0)   # (nx-1, ny)
        w = (np.abs(exact.on(xs, ym) - 0.5 * (V[:, :, :-1] + V[:, :, 1:])) * scale).max(axis=0)   # (nx, ny-1)
        c = (np.abs(exact.on(xm, ym) - 0.25 * (V[:, :-1, :-1] + V[:, 1:, :-1] + V[:, :-1, 1:] + V[:, 1:, 1:]))
             * scale).max(axis=0)                                                                 # (nx-1, ny-1)
        miss_x = np.maximum(h.max(axis=1), c.max(axis=1))
        miss_y = np.maximum(w.max(axis=0), c.max(axis=0))
        worst = float(max(miss_x.max(initial=0.0), miss_y.max(initial=0.0)))
        history.append(worst)
        info["worst_at"] = _worst_point(a.name, b.name, xs, ys, xm, ym, h, w, c)
        info["rounds"] += 1
        cand = [(m, 0, i) for i, m in enumerate(miss_x) if m > 1.0] + [(m, 1, j) for j, m in enumerate(miss_y) if m > 1.0]
        if not cand:
            break
        m, axis, k = max(cand)
        lines = xs if axis == 0 else ys
        # (in tolerances of the output that missed: times the least tolerance, never overstated)
        if m * min(tolerances.values()) > GRID_BOUND and \
                lines[k + 1] - lines[k] < JUMP_WIDTH * (lines[-1] - lines[0]):
            jump, unresolved = True, worst     # the largest miss, in a cell this narrow: a jump
            break
        cand.sort(key=lambda t: -t[0])
        add = ([], [])
        nx, ny = len(xs), len(ys)
        # at most SPLIT_SHARE of each input's intervals split in a round, the largest misses
        # first: the lines gather where the surface bends most
        cap = (max(1, int(SPLIT_SHARE * (nx - 1))), max(1, int(SPLIT_SHARE * (ny - 1))))
        for m, axis, k in cand:
            ok = (xok if axis == 0 else yok)[k]
            grow = (nx + len(add[0]) + (axis == 0)) * (ny + len(add[1]) + (axis == 1))
            if not ok or grow > max_points:
                unresolved = max(unresolved, m)        # adjacent floats, or the grid is full
                continue
            if len(add[axis]) < cap[axis]:
                add[axis].append(k)
        if not add[0] and not add[1]:
            break
        xs = np.union1d(xs, xm[add[0]])
        ys = np.union1d(ys, ym[add[1]])
        if unresolved:
            V = exact.on(xs, ys)
            break
    info.update(largest_miss_tolerances=history[-1] if history else 0.0, unresolved_tolerances=unresolved,
                jump=jump, exact_evaluations=exact.evaluations)
    return xs, ys, V, exact, info


def _worst_point(a, b, xs, ys, xm, ym, h, w, c) -> dict:
    """The tested point (an edge midpoint or a cell centre) with the largest miss."""
    best = max(((m.max(), m, px, py) for m, px, py in ((h, xm, ys), (w, xs, ym), (c, xm, ym)) if m.size),
               key=lambda t: t[0])
    i, j = np.unravel_index(int(np.argmax(best[1])), best[1].shape)
    return {a: float(best[2][i]), b: float(best[3][j])}


# --- measuring ----------------------------------------------------------------------------
def cell_probes(xs, ys, rng) -> dict:
    """Centres and edge midpoints of CELL_PROBES random cells (first input, second input)."""
    nx, ny = len(xs) - 1, len(ys) - 1
    i = rng.integers(0, nx, CELL_PROBES)
    j = rng.integers(0, ny, CELL_PROBES)
    return _cell_points(xs, ys, i, j)


def _cell_points(xs, ys, i, j):
    x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    return (np.concatenate([xm, xm, xm, x0, x1]), np.concatenate([ym, y0, y1, ym, ym]))


def bent_cells(xs, ys, values: dict, ranges: dict, n: int):
    """(i, j) of the n cells whose four corners are least like a plane (relative to the range)."""
    bend = np.zeros((len(xs) - 1, len(ys) - 1))
    for o, v in values.items():
        bend = np.maximum(bend, np.abs(v[:-1, :-1] - v[1:, :-1] - v[:-1, 1:] + v[1:, 1:]) / ranges[o])
    flat = np.argsort(bend, axis=None)[-n:]
    return np.unravel_index(flat, bend.shape)


def measure(ev, table: GridTable, probes: dict, floors: dict, bar=None):
    """(Deviation, held-out confirms) of the grid from skfuzzy at the probes: the evaluator's own
    measurement (`Evaluator.measure`) of the answers of its copy with the grid in place
    (`Evaluator.answering_from`), each output's claim raised to at least floors[output] (what the
    refinement left unresolved)."""
    import dataclasses
    dev, info = ev.answering_from(table).measure(probes, bar)
    bound = {o: max(float(b), floors[o]) for o, b in dev.bound.items()}
    return (dataclasses.replace(dev, bound=bound, bound_rel={o: b / ev.exact.ranges[o] for o, b in bound.items()}),
            info["held_out_confirms"])


def build_grid(ev, held_out: int, progress: bool = False):
    """(GridTable or None, Deviation or None, info): the grid of a two-input evaluator `ev` and
    its measured deviation, or None and info["refused"] saying why (with the figure)."""
    from .probes import SKFUZZY_SAMPLE, probe_points
    from .rulefile import coverage
    spec = ev.spec
    ranges = ev.exact.ranges
    tolerances = {o.name: grid_tolerance(o.defuzzify) for o in spec.outputs}
    max_points = int(limits.TABLE_GRID_POINTS.value)
    gaps = coverage(spec)
    if gaps:
        return None, None, {"refused": f"no rule of '{gaps[0].output}' fires where {gaps[0].describe()}: a grid cannot "
                                       "interpolate to the edge of a no-fire region; the exact vectorised path is used"}
    # progress: one bar on stderr counting evaluations (exact ones while refining, then skfuzzy's),
    # its total an upper bound (REFINE_SHARE x the node limit, then the probes), only ever lowered
    n_cells = 5 * (CELL_PROBES + BENT_PROBES)
    n_probe = sum(len(next(iter(p.values()))) for p in probe_points(spec, held_out).values()) + n_cells
    n_probe += SKFUZZY_SAMPLE if ev.build_with == "exact" else 0
    bar = _grid_bar(spec, REFINE_SHARE * max_points + n_probe * len(spec.outputs), REFINE_SHARE * max_points) \
        if progress else None
    try:
        return _build_grid(ev, spec, bar, held_out, ranges, tolerances, max_points)
    finally:
        if bar is not None:
            if bar.total > bar.n:
                bar.update(bar.total - bar.n)     # any budget left unspent
            bar.close()


def _grid_bar(spec, upper: int, limit: int):
    from pathlib import Path
    from ..progress import bar as progress_bar
    name = Path(spec.source).name if spec.source else spec.name
    bar = progress_bar(total=upper, desc=f"tabulating {name} on a grid (once, then cached)", unit=" evals",
                       upper_bound=True, leave=True, dynamic_ncols=True)
    bar.limit = limit
    return bar


def _build_grid(ev, spec, bar, held_out, ranges, tolerances, max_points):
    from .probes import probe_points
    a, b = spec.inputs
    xs, ys, V, exact, info = refine(ev, ranges, tolerances, max_points, bar)
    if bar is not None:                           # the refinement is done: its unspent share goes
        bar.total = max(bar.n, bar.total - (bar.limit - bar.n))
        bar.limit = bar.n
        bar.refresh()
    info.update(lines=[len(xs), len(ys)], points=len(xs) * len(ys),
                tolerance={o: tolerances[o] for o in tolerances})
    if "initial_points" in info:
        info["refused"] = (f"its inputs' critical points alone make a grid of {info['initial_points']} nodes, more "
                           f"than the limit {limits.TABLE_GRID_POINTS.name} = {max_points} "
                           f"({limits.TABLE_GRID_POINTS.env}); the exact vectorised path is used")
        return None, None, info
    if "no_fire_nodes" in info:
        info["refused"] = (f"no rule fires at {info['no_fire_nodes']} of the grid's nodes: a grid cannot "
                           "interpolate to the edge of a no-fire region; the exact vectorised path is used")
        return None, None, info
    # what the refinement left above its tolerance (a jump, adjacent floats, a full grid), as a
    # fraction of the output range, against the exact path: the least bound claimed
    left = info["unresolved_tolerances"] * max(tolerances.values())   # never understated
    values = {o: frozen(V[k]) for k, o in enumerate(exact.outputs)}
    table = GridTable((a.name, b.name), frozen(xs), frozen(ys), values)
    probes = probe_points(spec, held_out)
    rng = np.random.default_rng(20261217)
    cx, cy = cell_probes(table.xs, table.ys, rng)
    bi, bj = bent_cells(table.xs, table.ys, values, ranges, BENT_PROBES)
    bx, by = _cell_points(table.xs, table.ys, bi, bj)
    probes = {"critical": probes["critical"], "cells": {a.name: np.r_[cx, bx], b.name: np.r_[cy, by]},
              "random": probes["random"], "held-out": probes["held-out"]}
    dead = sum(int(np.count_nonzero(~f)) for x in probes.values() for f in ev.exact.fired(x).values())
    if dead:
        info["refused"] = (f"no rule fires at {dead} of the probe points (output x point): a grid cannot interpolate "
                           "to the edge of a no-fire region; the exact vectorised path is used")
        return None, None, info
    floors = {o: ranges[o] * max(tolerances[o], left) for o in ranges}
    dev, confirms = measure(ev, table, probes, floors, bar)
    info["held_out_confirms"] = confirms
    if dev.bound_worst_rel > GRID_BOUND:
        o = max(dev.bound_rel, key=dev.bound_rel.get)
        why = ""
        if left > 0:
            why = (f"; the refinement left misses of the exact path up to {left:.3g} of the range unresolved ("
                   + (f"a jump: the miss did not shrink as the cells did, down to {JUMP_WIDTH:g} of the span"
                      if info["jump"] else f"the grid is full at {info['points']} nodes, limit "
                                           f"{limits.TABLE_GRID_POINTS.name} = {max_points}") + ")")
        info["refused"] = (f"the {info['lines'][0]} x {info['lines'][1]} grid's deviation bound {dev.bound_rel[o]:.3g} "
                           f"of the range ('{o}': {dev.max_rel[o]:.3g} measured against skfuzzy at "
                           f"{_point(dev.worst_input[o])}{why}) exceeds {GRID_BOUND:g}: the exact vectorised path "
                           "is used")
        info["refused_deviation"] = asdict(dev)
        return None, None, info
    return table, dev, info


def _point(p: dict) -> str:
    return ", ".join(f"{k} = {v:.6g}" for k, v in p.items())


# --- the evaluator's hook -------------------------------------------------------------------
def choose(ev, key: str, held_out: int, use_cache: bool, progress: bool):
    """(grid table or None, its Deviation or None, info, why a cached entry was refused or None)
    for a two-input evaluator that asks for a grid: the table when the grid's measured bound
    allows (the evaluator then answers from it), else None and info['refused'] says why. Either
    outcome is cached (signed) beside the evaluator's own entry."""
    gkey = grid_key(key)
    entry, rejected = load(ev, gkey) if use_cache else (None, None)
    cached = entry is not None
    if entry is None:
        entry = build_grid(ev, held_out, progress)
        if use_cache:
            save(gkey, *entry)
    table, dev, info = entry
    return table, dev, dict(info, cached=cached), rejected


def grid_key(key: str) -> str:
    blob = json.dumps({"evaluator": key, "grid": GRID_VERSION, "points": limits.TABLE_GRID_POINTS.value,
                       "tol": GRID_TOLERANCE, "bound": GRID_BOUND, "lines": INITIAL_LINES}, sort_keys=True)
    return "grid-" + hashlib.sha256(blob.encode()).hexdigest()[:32]


# --- cache ----------------------------------------------------------------------------------
def save(gkey: str, table, dev, info) -> None:
    from ..signed_cache import write_entry
    arrays = {}
    if table is not None:
        arrays = {"gx": table.xs, "gy": table.ys, **{f"gv_{o}": v for o, v in table.values.items()}}
    meta = json.dumps({"deviation": asdict(dev) if dev is not None else None, "info": info,
                       "inputs": list(table.inputs) if table is not None else None})
    write_entry(gkey, meta, arrays)


def load(ev, gkey: str):
    """((table, deviation, info) of a verified cache entry or None, why an entry was refused or
    None): a refused entry is removed, with a note on stderr."""
    from ..signed_cache import read_entry

    def parse(data: bytes, secret: bytes):
        entry = _read_grid_entry(data, gkey, ev, secret)
        if entry[0] is not None:
            _spot_check(ev, *entry)
        return entry
    return read_entry(gkey, parse, "evaluator grid cache entry")


def _read_grid_entry(data: bytes, gkey: str, ev, secret: bytes):
    import hmac
    from ..signed_cache import BadCacheEntry, checksum, member_header
    from .probes import Deviation
    spec = ev.spec
    outputs = spec.output_names
    limit = int(limits.TABLE_GRID_POINTS.value)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        names = set(zf.namelist())
        base = {"meta.npy", "checksum.npy"}
        full = base | {"gx.npy", "gy.npy"} | {f"gv_{o}.npy" for o in outputs}
        if names not in (base, full):
            raise BadCacheEntry(f"it holds {sorted(names)[:6]}, expected {sorted(full)[:6]}")
        shapes = {}
        for member in sorted(names):
            shape, dtype = member_header(zf, member)
            if member in base:
                if dtype.kind != "U" or shape != () or dtype.itemsize > 4 * 1024 ** 2:
                    raise BadCacheEntry(f"{member} is not a short text ({dtype}, shape {shape})")
            elif dtype != np.dtype("<f8") or not 1 <= len(shape) <= 2 or math.prod(shape) > limit:
                raise BadCacheEntry(f"{member} is not an array of at most {limit} floats ({dtype}, shape {shape})")
            shapes[member[:-4]] = shape
    if names == full:
        nx, ny = shapes["gx"], shapes["gy"]
        if len(nx) != 1 or len(ny) != 1 or nx[0] < 2 or ny[0] < 2 or nx[0] * ny[0] > limit or \
                any(shapes[f"gv_{o}"] != (nx[0], ny[0]) for o in outputs):
            raise BadCacheEntry("its grid lines and values do not have matching shapes")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:  # no code is ever loaded from an entry
        meta_text, signature = str(z["meta"]), str(z["checksum"])
        arrays = {m[:-4]: np.array(z[m[:-4]], dtype=float) for m in names if m not in base}
    if not hmac.compare_digest(checksum(gkey, meta_text, arrays, secret), signature):
        raise BadCacheEntry("its checksum (an HMAC with this install's key) does not match its contents")
    meta = json.loads(meta_text)
    if not isinstance(meta, dict) or not isinstance(meta.get("info"), dict):
        raise BadCacheEntry("its metadata is not in the expected form")
    if names == base:
        if not isinstance(meta["info"].get("refused"), str) or meta.get("deviation") is not None:
            raise BadCacheEntry("an entry without a grid must say why the grid was refused")
        return None, None, meta["info"]
    dev = meta.get("deviation")
    fields = ("max_abs", "max_rel", "worst_input", "bound", "bound_rel")
    if not isinstance(dev, dict) or dev.get("path") != "grid" or meta.get("inputs") != spec.input_names or \
            not all(isinstance(dev.get(f), dict) and sorted(dev[f]) == sorted(outputs) for f in fields):
        raise BadCacheEntry("its deviation does not name the outputs, inputs and path")
    for o in outputs:
        if not all(isinstance(dev[f][o], (int, float)) and math.isfinite(dev[f][o]) and dev[f][o] >= 0
                   for f in ("max_abs", "max_rel", "bound", "bound_rel")) or dev["bound"][o] < dev["max_abs"][o]:
            raise BadCacheEntry(f"the deviation or bound of '{o}' is not a finite number >= 0 (bound >= deviation)")
        if dev["bound_rel"][o] > GRID_BOUND:
            raise BadCacheEntry(f"the bound of '{o}' exceeds {GRID_BOUND:g}: such a grid is never kept")
        w = dev["worst_input"][o]
        if not isinstance(w, dict) or sorted(w) != sorted(spec.input_names) or \
                not all(isinstance(v, (int, float)) and math.isfinite(v) for v in w.values()):
            raise BadCacheEntry(f"the worst input of '{o}' is not a point of the inputs")
    xs, ys = arrays["gx"], arrays["gy"]
    for lines, v in ((xs, spec.inputs[0]), (ys, spec.inputs[1])):
        if not (np.all(np.isfinite(lines)) and np.all(np.diff(lines) > 0)
                and lines[0] == v.universe[0] and lines[-1] == v.universe[1]):
            raise BadCacheEntry(f"the grid lines of '{v.name}' are not increasing from one end of its universe "
                                "to the other")
    values = {}
    for o in spec.outputs:
        v = arrays[f"gv_{o.name}"]
        lo, hi = o.universe
        pad = 1e-9 * (hi - lo)
        if not np.all(np.isfinite(v)) or v.min() < lo - pad or v.max() > hi + pad:
            raise BadCacheEntry(f"the grid of '{o.name}' leaves its universe [{lo:g}, {hi:g}]")
        values[o.name] = frozen(v)
    extra = {k: dev.get(k) for k in ("worst_kind", "probes", "bound", "bound_rel", "sampling_rel")}
    if not all(isinstance(v, dict) for v in extra.values()) or not isinstance(dev.get("points"), int):
        raise BadCacheEntry("its metadata is not in the expected form")
    deviation = Deviation(max_abs=dev["max_abs"], max_rel=dev["max_rel"], worst_input=dev["worst_input"],
                          points=dev["points"], path="grid", **extra)
    return GridTable(tuple(spec.input_names), frozen(xs), frozen(ys), values), deviation, meta["info"]


def _spot_check(ev, table: GridTable, dev, info) -> None:
    """The grid's corners, its most bent nodes and a few at random must be the exact path's
    values; at the recorded worst input the grid must miss skfuzzy by the recorded deviation
    (skfuzzy's arithmetic by the exact path's numpy twin: no skfuzzy system is built)."""
    from ..signed_cache import BadCacheEntry
    a, b = table.inputs
    rng = np.random.default_rng(20261218)
    nx, ny = len(table.xs), len(table.ys)
    bi, bj = bent_cells(table.xs, table.ys, table.values, ev.exact.ranges, SPOT_NODES)
    i = np.r_[0, 0, nx - 1, nx - 1, bi, bi + 1, rng.integers(0, nx, SPOT_NODES)]
    j = np.r_[0, ny - 1, 0, ny - 1, bj, bj + 1, rng.integers(0, ny, SPOT_NODES)]
    got = ev.exact.values({a: table.xs[i], b: table.ys[j]}, twin=True)
    for o, v in table.values.items():
        slack = 1e-9 * ev.exact.ranges[o]
        if np.any(np.abs(v[i, j] - got[o]) > slack):
            raise BadCacheEntry(f"output '{o}': a grid node is not the exact path's value there")
        w = dev.worst_input[o]
        x = {a: np.array([float(w[a])]), b: np.array([float(w[b])])}
        if not ev.exact.fired(x)[o][0]:
            raise BadCacheEntry(f"output '{o}': no rule fires at its recorded worst input")
        err = abs(float(table.evaluate(x)[o][0]) - float(ev.exact.values(x, outputs=[o], twin=True)[o][0]))
        claimed = float(dev.max_abs[o])
        if abs(err - claimed) > slack + 1e-3 * claimed:
            raise BadCacheEntry(f"output '{o}': the recorded deviation {claimed:.3g} is not what the grid gives at "
                                f"its recorded worst input ({err:.3g})")
