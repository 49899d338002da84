"""The per-step measurements monitors share, compiled (numba) with a plain numpy twin.

Each function here exists twice: `name` (the compiled one, numba when the plant's kernels are
numba, else the numpy twin) and `name_numpy` (plain, obviously correct numpy; the compiled one is
tested against it in tests/outcomes/test_monitors.py). They read the state arrays once and
return a few numbers, so a monitor that watches every step costs one pass over the nodes (or
the springs), not a chain of numpy temporaries.
"""
from __future__ import annotations

import math

import numpy as np

from ...plant import kernels as _kernels
from ...plant.kernels import P_DRAG, P_SCAN, P_WIND, njit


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


#: entries of the spring pass's extension buffer (spring_pass_buffer): the rows of a chunk hold
#: at most this many springs of one offset
SPRING_CHUNK = 2048


def spring_pass_buffer(stencil) -> np.ndarray:
    """The extension buffer _stencil_spring_pass takes for a grid: whole rows of at most
    SPRING_CHUNK entries (one row at least)."""
    band = max(1, min(stencil.rows, SPRING_CHUNK // stencil.cols))
    return np.empty(band * stencil.cols)


@njit(cache=True, boundscheck=False, fastmath={"nsz"})
def _extensions(x, a0, b0, L, L0, ext):
    """ext[:L] = |x_j - x_i| - L0 of the L springs i = a0 .., j = b0 .. (contiguous slices of the
    column-major positions: no index arrays, the loop vectorises)."""
    xa0, xa1, xa2 = _kernels._columns(x, a0, L)
    xb0, xb1, xb2 = _kernels._columns(x, b0, L)
    e = ext[:L]
    for j in range(L):
        d0 = xb0[j] - xa0[j]
        d1 = xb1[j] - xa1[j]
        d2 = xb2[j] - xa2[j]
        e[j] = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - L0


@njit(cache=True, boundscheck=False, fastmath={"reassoc", "nsz"})
def _sum_sq(ext, L):
    """sum ext[:L]^2 (reassociated: the loop vectorises)."""
    e = ext[:L]
    sq = 0.0
    for j in range(L):
        sq += e[j] * e[j]
    return sq


@njit(cache=True, boundscheck=False, fastmath={"nnan", "nsz"})
def _abs_max(ext, L):
    """max |ext[:L]| (-1 for L = 0) of entries none of which is NaN (the caller knows: their sum of
    squares is not NaN); no-NaN math lets the loop vectorise (the compare-and-keep loop it replaces
    cost as much as the lengths)."""
    e = ext[:L]
    t = -1.0
    for j in range(L):
        u = abs(e[j])
        t = u if u > t else t
    return t


@njit(cache=True, inline="always")
def _a_spring(a, cols, c_lo, c_hi):
    """Whether node a's column is one of an offset's i-end columns c_lo .. c_hi - 1."""
    c = a % cols
    return c >= c_lo and c < c_hi


@njit(cache=True, boundscheck=False)
def _stencil_spring_pass(x, rows, cols, offs, L0, k, ext):
    """spring_pass of a regular grid's springs (plant.model.GridStencil: per offset (d_row, d_col)
    one rest length and stiffness): (max |strain|, its spring's i and j nodes, spring energy).

    The rows are taken in chunks of whole rows (as many as fill ``ext``: spring_pass_buffer), every
    offset of a chunk before the next chunk, so the positions are read from memory once (an offset
    at a time over the whole grid read them six times: measured 2x slower at 512x512). In a chunk,
    an offset's springs are one contiguous range of i ends (a0 .. a0 + L), so one vectorised loop
    computes them: with a column offset dj the range also holds the pairs that wrap from a row's
    end to the next row's start, which are no springs; their entries are set to 0 before the
    sums and never named. (A loop per row cost 6.8 us a step at 18x16, short rows' overhead.) An
    offset's rest length is uniform, so its largest |strain| is its largest |ext| divided once by
    that length (division by a positive number keeps the order); the first spring of the largest,
    in row order, is named. NaN extensions are passed over, as spring_pass passes them over."""
    nf = offs.shape[0]
    top = np.full(nf, -1.0)
    ti = np.zeros(nf, dtype=np.int64)
    tj = np.zeros(nf, dtype=np.int64)
    sq = np.zeros(nf)
    band = max(1, ext.shape[0] // cols)
    for r0 in range(0, rows, band):
        r1 = min(rows, r0 + band)
        for q in range(nf):
            di, dj = offs[q, 0], offs[q, 1]
            last = min(r1, rows - di)           # the chunk's rows with springs of this offset: r0 .. last - 1
            if last <= r0:
                continue
            c_lo, c_hi, a0, a1 = _kernels._offset_span(r0, last, cols, dj)
            L = a1 - a0
            b0 = a0 + di * cols + dj
            _extensions(x, a0, b0, L, L0[q], ext)
            _kernels._zero_wrapped(ext, a0, r0, last, cols, c_lo, c_hi)
            row = _sum_sq(ext, L)
            sq[q] += row
            t = top[q]
            if row == row:            # no NaN extension: the largest |ext| by a vectorised max,
                u = _abs_max(ext, L)  # then the first spring that has it (what the loop below finds)
                if u > t:
                    for j in range(L):
                        if abs(ext[j]) == u and _a_spring(a0 + j, cols, c_lo, c_hi):
                            t, ti[q], tj[q] = u, a0 + j, b0 + j
                            break
            else:
                for j in range(L):    # NaN entries are passed over
                    u = abs(ext[j])
                    if u > t and _a_spring(a0 + j, cols, c_lo, c_hi):
                        t, ti[q], tj[q] = u, a0 + j, b0 + j
            top[q] = t
    best, wi, wj, e = -1.0, 0, 0, 0.0
    for q in range(nf):
        e += k[q] * sq[q]
        if top[q] >= 0.0 and top[q] / L0[q] > best:
            best, wi, wj = top[q] / L0[q], ti[q], tj[q]
    return max(best, 0.0), wi, wj, 0.5 * e


@njit(cache=True, boundscheck=False, fastmath={"reassoc", "nsz"})
def _node_sums(x0, x1, v0, v1, mass):
    """The sums of node_pass in one branch-free loop over the twelve component columns and the
    masses (it vectorises; reassociated, so rounded differently from numpy's pairwise sums, within
    1e-12 of them). A NaN or inf in x1 or v1 makes the kinetic sum or a position sum non-finite
    (as it may overflow: the caller then looks, _node_pass)."""
    X00, X01, X02 = x0[:, 0], x0[:, 1], x0[:, 2]
    X10, X11, X12 = x1[:, 0], x1[:, 1], x1[:, 2]
    V00, V01, V02 = v0[:, 0], v0[:, 1], v0[:, 2]
    V10, V11, V12 = v1[:, 0], v1[:, 1], v1[:, 2]
    s0 = s1 = s2 = vdx = ke = p0 = p1 = p2 = 0.0
    for n in range(x1.shape[0]):
        d0 = X10[n] - X00[n]
        d1 = X11[n] - X01[n]
        d2 = X12[n] - X02[n]
        s0 += d0
        s1 += d1
        s2 += d2
        vdx += V00[n] * d0 + V01[n] * d1 + V02[n] * d2
        mn = mass[n]
        ke += mn * (V10[n] * V10[n] + V11[n] * V11[n] + V12[n] * V12[n])
        p0 += mn * X10[n]
        p1 += mn * X11[n]
        p2 += mn * X12[n]
    return s0, s1, s2, vdx, ke, p0, p1, p2


def _node_pass(x0, x1, v0, v1, mass, g):
    """node_pass compiled: the sums in one vectorised pass (_node_sums); the first non-finite node
    is searched for only when a sum of that pass is not finite. (Not a sum of (a - a) in the same
    pass: reassociated, the compiler may fold it to 0, and did.)"""
    s0, s1, s2, vdx, ke, p0, p1, p2 = _node_sums(x0, x1, v0, v1, mass)
    finite = math.isfinite(ke) and math.isfinite(p0) and math.isfinite(p1) and math.isfinite(p2)
    bad = -1 if finite else int(_first_nonfinite(x1, v1))
    pe = -(p0 * float(g[0]) + p1 * float(g[1]) + p2 * float(g[2]))      # Python floats: inf * 0 is NaN, no warning
    return bad, np.array([s0, s1, s2]), vdx, 0.5 * ke, pe


@njit(cache=True, boundscheck=False)
def _stillness_column(x0, x1, f0, f1, move_tol, force_tol, still, longest):
    """stillness of one component's column (1-D arrays), branch-free: the loop vectorises (the
    branching loop over nodes and components it replaces cost half a 512x512 step)."""
    for n in range(x0.shape[0]):
        moving = (abs(x1[n] - x0[n]) > move_tol) | (abs(f1[n] - f0[n]) <= force_tol)
        s = np.int32(0) if moving else still[n] + np.int32(1)
        still[n] = s
        longest[n] = s if s > longest[n] else longest[n]


@njit(cache=True)
def _stillness(x0, x1, f0, f1, move_tol, force_tol, still, longest):
    for a in range(3):
        _stillness_column(x0[:, a], x1[:, a], f0[:, a], f1[:, a], move_tol, force_tol, still[:, a], longest[:, a])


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


def model_spring_pass(model, x):
    """(max |strain|, (i, j) the nodes of that spring, spring energy) of the model's springs at
    positions x: spring_pass over its spring list, or over its grid when the plant steps it as a
    stencil (model.stencil, the rest length and stiffness the stencil kernels use: each offset's
    one value; no index arrays read). Springs of equal largest strain (a node displaced along a
    grid axis) are one answer: the two passes may name different ones of them."""
    st = model.stencil
    if st is None or not _fast() or x.shape[0] != st.rows * st.cols:
        m, w, e = spring_pass(x, model.spring_i, model.spring_j, model.rest_length, model.stiffness)
        if model.n_springs == 0:
            return m, (0, 0), e
        return m, (int(model.spring_i[w]), int(model.spring_j[w])), e
    ext = spring_pass_buffer(st)
    m, i, j, e = _stencil_spring_pass(np.asfortranarray(x), st.rows, st.cols, st.offsets, st.rest_length,
                                      st.stiffness, ext)
    return float(m), (int(i), int(j)), float(e)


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


# ---------------------------------------------------------------------------------------------
# a block of steps with the monitors' per-step measures, in one compiled call
# ---------------------------------------------------------------------------------------------

#: what a step of a block measures besides the node sums (bits of the per-step flags)
STEP_SPRINGS = 1     # the spring pass (largest |strain|, its spring, spring energy)
STEP_LIMIT = 2       # ... and the block stops before a step whose strain is past the limit
STEP_ROW = 4         # a recorded row: the probe nodes' values (and every position, for a memory sink)

#: why a block stopped before the steps it was asked for
BLOCK_DONE, BLOCK_STEP_FAILS, BLOCK_STRAIN = 0, 1, 2

#: the probe quantities of a block's rows, in the order of StepBlock.probes' second axis
ROW_QUANTITIES = ("position", "velocity", "displacement", "effective_force", "force")


def probe_force_numpy(model, x, v, t, nodes):
    """The total force at the probe nodes (P, 3) of the state (x, v, t): plant.forces.total_force."""
    from ...plant.forces import total_force
    return total_force(model, x, v, t)[np.asarray(nodes, dtype=np.int64)]


@njit(cache=True, boundscheck=False)
def _probe_force(x, v, n, cols, offs, kk, LL, m, g, w, drag, out):
    """The total force on node n of a stencil grid (no spring damping, no force term the kernels
    do not know) into out (3,), with the stencil kernels' own arithmetic and order (kernels:
    _stencil_row_springs, _row_force, the gather's external sum), so it equals
    kernels.total_force at that node bit for bit: the force the step used, at one node."""
    rows = x.shape[0] // cols
    r, c = n // cols, n % cols
    nf = kk.shape[0]
    fi = np.zeros((6, 3))       # per slot: the spring with its i end at n, and with its j end at n
    fj = np.zeros((6, 3))
    for q in range(nf):
        di, dj = offs[q, 0], offs[q, 1]
        for end in range(2):
            ri, ci = (r, c) if end == 0 else (r - di, c - dj)
            rj, cj = ri + di, ci + dj
            if ri < 0 or rj >= rows or ci < 0 or ci >= cols or cj < 0 or cj >= cols:
                continue
            a, b = ri * cols + ci, rj * cols + cj
            dx = x[b, 0] - x[a, 0]
            dy = x[b, 1] - x[a, 1]
            dz = x[b, 2] - x[a, 2]
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / length if length > _kernels._TINY_LENGTH else 0.0
            mag = kk[q] * (length - LL[q])
            t = fi if end == 0 else fj
            t[q, 0] = mag * (dx * inv)
            t[q, 1] = mag * (dy * inv)
            t[q, 2] = mag * (dz * inv)
    for a in range(3):
        f = (((fi[0, a] - fj[0, a]) + (fi[1, a] - fj[1, a])) + ((fi[2, a] - fj[2, a]) + (fi[3, a] - fj[3, a]))) + \
            ((fi[4, a] - fj[4, a]) + (fi[5, a] - fj[5, a]))
        f += m * g[a] - drag * v[n, a] + w[a]
        out[a] = f


def _watched_steps(par, *args):
    """_watched_steps_serial or _watched_steps_parallel (the stencil sweep they step with), by ``par``."""
    return (_watched_steps_parallel if par else _watched_steps_serial)(*args)


def _make_watched(parallel: bool):
    """The block kernel of a run (below) for the serial or the parallel sweep, made twice by this
    factory: ``parallel`` is a constant of the compiled code, so the serial one never compiles the
    parallel sweep (kernels._make_block)."""
    par = parallel

    @njit(cache=True)
    def watched(n, mode, x, v, f, xa, va, fa, xb, vb, fb, empty, extra, grid, offs, pinned, prm, winds, curve, work,
                flags, limit, ext, still_on, move_tol, force_tol, still, longest, sat_on, free, sat_scale, sat_lo,
                sat_hi, nodes, g, wrow, sums, springs, beyond, probes, full):
        """n steps of a stencil grid (kernels._stencil_block's arithmetic, one step at a time between
        two buffer sets: A after odd steps, B after even) with the monitors' per-step measures:
        sums[s] = _node_sums of the step; springs[s] = the spring pass (max |strain|, its nodes, spring
        energy) where flags[s] has STEP_SPRINGS; the stillness counts advanced in place (still_on);
        beyond[s] the saturation count (sat_on); and at each STEP_ROW step a row of the probe nodes
        (ROW_QUANTITIES) and, when full has rows, every position. Returns (steps done, why it
        stopped: BLOCK_*): it stops before a step that refuses a controller input, makes a non-finite
        value or (STEP_LIMIT) a strain past the limit, leaving that step to the caller's single step."""
        cols, _, kk, LL, _, _, mass, m_uniform = grid      # (kernels.bundles.Grid's fields)
        rows_n = x.shape[0] // cols
        x0, v0, f0 = x, v, f
        r = 0
        w = wrow                  # (1, 3): this step's wind, as the kernels are given it one step per call
        write = n > 0             # True; runtime values, not constants, to the kernels (kernels._stencil_sweep)
        for s in range(n):
            if s % 2 == 0:
                x1, v1, f1 = xa, va, fa
            else:
                x1, v1, f1 = xb, vb, fb
            ws = s if winds.shape[0] > 1 else 0
            w[0, 0] = winds[ws, 0]
            w[0, 1] = winds[ws, 1]
            w[0, 2] = winds[ws, 2]
            if s == 0:
                done, bad, nf, nin = _kernels._block_steps(par, min(n, 1), mode, (x0, v0, f0), (x1, v1, f1),
                                                           (empty, empty, empty), grid, pinned, extra, prm, w, curve,
                                                           work)
                if bad or nf or nin:
                    return 0, BLOCK_STEP_FAILS
            else:
                prm[P_WIND] = w[0, 0]
                prm[P_WIND + 1] = w[0, 1]
                prm[P_WIND + 2] = w[0, 2]
                prm[P_SCAN] = _kernels.SCAN_NONE
                bad, nf, nin = _kernels._stencil_sweep(par, mode, (x0, v0, f0), (x1, v1, f1), write, write, grid,
                                                       pinned, extra, prm, curve, work)
                if bad or nf:
                    return s, BLOCK_STEP_FAILS
            fl = flags[s]
            if fl & STEP_SPRINGS:
                ms, wi, wj, e = _stencil_spring_pass(x1, rows_n, cols, offs, LL, kk, ext)
                if fl & STEP_LIMIT and ms > limit:
                    return s, BLOCK_STRAIN
                springs[s, 0] = ms
                springs[s, 1] = wi
                springs[s, 2] = wj
                springs[s, 3] = e
            node = _node_sums(x0, x1, v0, v1, mass)      # (sum dx (3), sum v . dx, 2 KE, sum m x (3))
            for i in range(8):
                sums[s, i] = node[i]
            if still_on:
                _stillness(x0, x1, f0, f1, move_tol, force_tol, still, longest)
            if sat_on:
                beyond[s] = _beyond_count(f1, free, sat_scale, sat_lo, sat_hi)
            if fl & STEP_ROW:
                for p in range(nodes.shape[0]):
                    nd = nodes[p]
                    m = m_uniform if m_uniform == m_uniform else mass[nd]
                    for a in range(3):
                        probes[r, 0, p, a] = x1[nd, a]
                        probes[r, 1, p, a] = v1[nd, a]
                        probes[r, 2, p, a] = x1[nd, a] - x0[nd, a]
                        probes[r, 3, p, a] = f1[nd, a]
                    _probe_force(x0, v0, nd, cols, offs, kk, LL, m, g, w[0], prm[P_DRAG], probes[r, 4, p])
                if full.shape[0] > 0:
                    full[r] = x1
                r += 1
            x0, v0, f0 = x1, v1, f1
        return n, BLOCK_DONE

    return watched


_watched_steps_serial = _make_watched(False)
_watched_steps_parallel = _make_watched(True)
