"""The per-step measurements monitors share, compiled (numba) with a plain numpy twin.

Each function here exists twice: `name` (the compiled one, numba when the plant's kernels are
numba, else the numpy twin) and `name_numpy` (plain, obviously correct numpy; the compiled one is
tested against it in tests/outcomes/test_monitors.py). They read the state arrays once and
return a few numbers, so a monitor that watches every step costs one pass over the nodes (or
the springs), not a chain of numpy temporaries.
"""
from __future__ import annotations

import numpy as np

from ...plant import kernels as _kernels
from ...plant.kernels import njit


# ---------------------------------------------------------------------------------------------
# numpy twins (the reference)
# ---------------------------------------------------------------------------------------------

def first_nonfinite_numpy(x, v) -> int:
    bad = ~(np.isfinite(x).all(axis=1) & np.isfinite(v).all(axis=1))
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else -1


def spring_pass_numpy(x, si, sj, L0, k):
    """(max |strain|, index of that spring, spring energy 1/2 sum k (l - L0)^2)."""
    if len(si) == 0:
        return 0.0, 0, 0.0
    d = x[sj] - x[si]
    ln = np.sqrt(np.einsum("sa,sa->s", d, d))
    ext = ln - L0
    s = np.abs(ext / L0)
    w = int(np.argmax(s))
    return float(s[w]), w, float(0.5 * np.sum(k * ext * ext))


def node_energies_numpy(x, v, mass, g):
    """(kinetic 1/2 sum m |v|^2, gravity potential -sum m g.x)."""
    return (float(0.5 * np.sum(mass * np.einsum("na,na->n", v, v))), float(-np.sum(mass * (x @ g))))


def step_sums_numpy(x0, x1, v0):
    """(sum of dx over nodes (3,), sum v0 . dx) for the work of wind and drag over one step."""
    dx = x1 - x0
    return dx.sum(axis=0), float(np.einsum("na,na->", v0, dx))


def node_pass_numpy(x0, x1, v0, v1, mass, g):
    """One pass over the nodes of a step x0 -> x1: (first node with a non-finite position or
    velocity, or -1; sum of dx (3,); sum v0 . dx; kinetic energy of v1; gravity potential of x1)."""
    bad = first_nonfinite_numpy(x1, v1)
    sdx, vdx = step_sums_numpy(x0, x1, v0)
    ke, pe = node_energies_numpy(x1, v1, mass, g)
    return bad, sdx, vdx, ke, pe


def stillness_numpy(x0, x1, f0, f1, move_tol, force_tol, still, longest):
    """Advance each component's count of consecutive still steps under force (in place) and
    its longest such run. A component is still in a step when |dx| <= move_tol while the
    force of the step (the change of the effective force) exceeds force_tol."""
    moving = (np.abs(x1 - x0) > move_tol) | (np.abs(f1 - f0) <= force_tol)
    still += 1
    still[moving] = 0
    np.maximum(longest, still, out=longest)


def beyond_count_numpy(f, free, scale, lo, hi) -> int:
    u = f[free] * scale
    return int(np.count_nonzero((u < lo) | (u > hi)))


# ---------------------------------------------------------------------------------------------
# compiled
# ---------------------------------------------------------------------------------------------

@njit(cache=True)
def _first_nonfinite(x, v):
    for n in range(x.shape[0]):
        for a in range(3):
            if not (np.isfinite(x[n, a]) and np.isfinite(v[n, a])):
                return n
    return -1


@njit(cache=True)
def _spring_pass(x, si, sj, L0, k):
    best, worst, e = -1.0, 0, 0.0
    for s in range(si.shape[0]):
        i, j = si[s], sj[s]
        d0 = x[j, 0] - x[i, 0]
        d1 = x[j, 1] - x[i, 1]
        d2 = x[j, 2] - x[i, 2]
        ext = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - L0[s]
        a = abs(ext / L0[s])
        if a > best:
            best, worst = a, s
        e += k[s] * ext * ext
    if si.shape[0] == 0:
        best = 0.0
    return best, worst, 0.5 * e


@njit(cache=True)
def _node_energies(x, v, mass, g):
    ke, pe = 0.0, 0.0
    for n in range(x.shape[0]):
        ke += mass[n] * (v[n, 0] * v[n, 0] + v[n, 1] * v[n, 1] + v[n, 2] * v[n, 2])
        pe -= mass[n] * (x[n, 0] * g[0] + x[n, 1] * g[1] + x[n, 2] * g[2])
    return 0.5 * ke, pe


@njit(cache=True)
def _step_sums(x0, x1, v0):
    s = np.zeros(3)
    vdx = 0.0
    for n in range(x0.shape[0]):
        for a in range(3):
            d = x1[n, a] - x0[n, a]
            s[a] += d
            vdx += v0[n, a] * d
    return s, vdx


@njit(cache=True)
def _node_pass(x0, x1, v0, v1, mass, g):
    bad = -1
    s = np.zeros(3)
    vdx, ke, pe = 0.0, 0.0, 0.0
    for n in range(x1.shape[0]):
        vv = 0.0
        for a in range(3):
            if bad < 0 and not (np.isfinite(x1[n, a]) and np.isfinite(v1[n, a])):
                bad = n
            d = x1[n, a] - x0[n, a]
            s[a] += d
            vdx += v0[n, a] * d
            vv += v1[n, a] * v1[n, a]
        ke += mass[n] * vv
        pe -= mass[n] * (x1[n, 0] * g[0] + x1[n, 1] * g[1] + x1[n, 2] * g[2])
    return bad, s, vdx, 0.5 * ke, pe


@njit(cache=True)
def _stillness(x0, x1, f0, f1, move_tol, force_tol, still, longest):
    for n in range(x0.shape[0]):
        for a in range(3):
            if abs(x1[n, a] - x0[n, a]) > move_tol or abs(f1[n, a] - f0[n, a]) <= force_tol:
                still[n, a] = 0
            else:
                still[n, a] += 1
                if still[n, a] > longest[n, a]:
                    longest[n, a] = still[n, a]


@njit(cache=True)
def _beyond_count(f, free, scale, lo, hi):
    c = 0
    for n in range(f.shape[0]):
        if free[n]:
            for a in range(3):
                u = f[n, a] * scale
                if u < lo or u > hi:
                    c += 1
    return c


_FAST = None


def refresh() -> None:
    """Read the plant's kernel choice (numba or numpy) once; the run engine calls this when a run
    starts, so the choice is not read from the environment on every step."""
    global _FAST
    _FAST = _kernels.fast()


def _fast() -> bool:
    if _FAST is None:
        refresh()
    return _FAST


def first_nonfinite(x, v) -> int:
    return int(_first_nonfinite(x, v)) if _fast() else first_nonfinite_numpy(x, v)


def spring_pass(x, si, sj, L0, k):
    if not _fast():
        return spring_pass_numpy(x, si, sj, L0, k)
    m, w, e = _spring_pass(x, si, sj, L0, k)
    return float(m), int(w), float(e)


def node_energies(x, v, mass, g):
    if not _fast():
        return node_energies_numpy(x, v, mass, g)
    ke, pe = _node_energies(x, v, mass, g)
    return float(ke), float(pe)


def step_sums(x0, x1, v0):
    if not _fast():
        return step_sums_numpy(x0, x1, v0)
    s, vdx = _step_sums(x0, x1, v0)
    return s, float(vdx)


def node_pass(x0, x1, v0, v1, mass, g):
    if not _fast():
        return node_pass_numpy(x0, x1, v0, v1, mass, g)
    bad, sdx, vdx, ke, pe = _node_pass(x0, x1, v0, v1, mass, g)
    return int(bad), sdx, float(vdx), float(ke), float(pe)


def stillness(x0, x1, f0, f1, move_tol, force_tol, still, longest):
    if not _fast():
        return stillness_numpy(x0, x1, f0, f1, move_tol, force_tol, still, longest)
    _stillness(x0, x1, f0, f1, move_tol, force_tol, still, longest)


def beyond_count(f, free, scale, lo, hi) -> int:
    if not _fast():
        return beyond_count_numpy(f, free, scale, lo, hi)
    return int(_beyond_count(f, free, scale, lo, hi))
