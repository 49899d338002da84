"""The compiled part of a two-input controlled step (a `GridController`).

After the compiled force pass has left every node's effective force (plant.kernels,
``controlled_step`` kind 0), one more pass over the nodes computes each node's two
observations (`observations`: its own effective force, its structural neighbours' mean or
Laplacian of it, its velocity, its strain), scales and clips them to the input universes,
looks the action up in the grid table by bilinear interpolation (the cells and float
operations of `fuzzy.grid.bilinear_numpy`; each cell found from a uniform index of the grid
lines) and moves the node. Pinned nodes do not move. Inputs that are
NaN, or outside a universe whose policy is 'error', are counted, not acted on: the caller
then re-runs the plain step, which raises the controller's own message.
"""
from __future__ import annotations

import numpy as np

from ..plant.kernels import njit
from .observations import grid_neighbours


@njit(cache=True, inline="always")
def _pick(code, own, mean, laplacian, vel, strain):
    if code == 0:
        return own
    if code == 1:
        return mean
    if code == 2:
        return laplacian
    if code == 3:
        return vel
    return strain


#: buckets per grid line of the uniform index that starts each cell search
BUCKETS_PER_LINE = 4


def axis_index(lines: np.ndarray):
    """(starts, inv_h) of a uniform index over the lines: bucket k = int((q - lines[0]) * inv_h)
    starts the search for q's cell at starts[k], the cell of the bucket's lower end."""
    n = len(lines)
    nb = BUCKETS_PER_LINE * n
    inv_h = nb / (lines[-1] - lines[0])
    edges = lines[0] + np.arange(nb) / inv_h
    starts = np.clip(np.searchsorted(lines, edges, side="right") - 1, 0, n - 2).astype(np.int64)
    return starts, float(inv_h)


@njit(cache=True, inline="always")
def _cell(lines, q, starts, inv_h):
    """The cell [lines[i], lines[i + 1]] of q inside the lines (the last cell for q = lines[-1]),
    as bilinear_numpy finds it: from its bucket's start, a step or two either way."""
    n = lines.shape[0]
    k = min(max(int((q - lines[0]) * inv_h), 0), starts.shape[0] - 1)
    i = starts[k]
    while i > 0 and lines[i] > q:          # (rounding put q in the next bucket)
        i -= 1
    while i < n - 2 and lines[i + 1] <= q:
        i += 1
    return i


@njit(cache=True)
def _grid_move(x, v, feff, pinned, dt, ptr, idx, rest, codes, prm, xs, ys, values, out_scale, x_new, v_new,
               xstarts, xinv, ystarts, yinv):
    refused = 0
    want_nb = codes[0] == 1 or codes[0] == 2 or codes[1] == 1 or codes[1] == 2
    want_strain = codes[0] == 4 or codes[1] == 4
    total = np.zeros(3)
    for i in range(x.shape[0]):
        if pinned[i]:
            for c in range(3):
                x_new[i, c] = x[i, c]
                v_new[i, c] = 0.0
            continue
        lo, hi = ptr[i], ptr[i + 1]
        count = hi - lo
        total[0] = total[1] = total[2] = 0.0
        if want_nb:
            for e in range(lo, hi):
                j = idx[e]
                for c in range(3):
                    total[c] += feff[j, c]
        strain = 0.0
        if want_strain:
            for e in range(lo, hi):
                j = idx[e]
                d0, d1, d2 = x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], x[j, 2] - x[i, 2]
                strain += np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) / rest[e] - 1.0
            strain /= max(count, 1)
        for c in range(3):
            own = feff[i, c]
            mean = total[c] / max(count, 1)
            laplacian = total[c] - count * own
            za = prm[0, 0] * _pick(codes[0], own, mean, laplacian, v[i, c], strain)
            zb = prm[1, 0] * _pick(codes[1], own, mean, laplacian, v[i, c], strain)
            if za != za or zb != zb or (prm[0, 3] > 0.0 and (za < prm[0, 1] or za > prm[0, 2])) or \
                    (prm[1, 3] > 0.0 and (zb < prm[1, 1] or zb > prm[1, 2])):
                refused += 1
                x_new[i, c] = x[i, c]
                v_new[i, c] = 0.0
                continue
            za = min(max(za, prm[0, 1]), prm[0, 2])
            zb = min(max(zb, prm[1, 1]), prm[1, 2])
            a = _cell(xs, za, xstarts, xinv)
            b = _cell(ys, zb, ystarts, yinv)
            tx = (za - xs[a]) / (xs[a + 1] - xs[a])
            ty = (zb - ys[b]) / (ys[b + 1] - ys[b])
            y = ((values[a, b] * (1.0 - tx) + values[a + 1, b] * tx) * (1.0 - ty)
                 + (values[a, b + 1] * (1.0 - tx) + values[a + 1, b + 1] * tx) * ty)
            dx = out_scale * y
            x_new[i, c] = x[i, c] + dx
            v_new[i, c] = dx / dt
    return refused


_NEIGHBOURS: dict = {}


def _neighbours(model):
    """(ptr, idx, rest length per neighbour entry) of the model's grid, computed once per grid."""
    key = (tuple(model.shape), model.rest_positions.tobytes())
    got = _NEIGHBOURS.get(key)
    if got is None:
        ptr, idx = grid_neighbours(model.shape)
        owner = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
        rest = np.linalg.norm(model.rest_positions[idx] - model.rest_positions[owner], axis=1)
        if len(_NEIGHBOURS) > 8:
            _NEIGHBOURS.clear()
        got = _NEIGHBOURS[key] = (ptr, idx, np.ascontiguousarray(rest))
    return got


def grid_move(compiled, model, x, v, f_eff, pinned, dt):
    """(x', v', refused) of the two-input step from the effective forces f_eff (pinned nodes'
    zero): `compiled` is a GridController's compiled arrays."""
    ptr, idx, rest = _neighbours(model)
    index = getattr(compiled, "index", None)
    if index is None:
        index = compiled.index = axis_index(compiled.xs) + axis_index(compiled.ys)
    x = np.ascontiguousarray(x, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    f_eff = np.ascontiguousarray(f_eff, dtype=float)
    x_new = np.empty_like(x)
    v_new = np.empty_like(v)
    refused = _grid_move(x, v, f_eff, np.ascontiguousarray(pinned, dtype=np.bool_), float(dt), ptr, idx, rest,
                         compiled.codes, compiled.prm, compiled.xs, compiled.ys, compiled.values,
                         compiled.output_scale, x_new, v_new, *index)
    return x_new, v_new, int(refused)
