"""Compiled kernels for the cloth's hot loops (numba), and the switch between them and numpy.

The plain numpy code in :mod:`.forces`, :mod:`.steppers` and :mod:`fuzzycloth.control.stepper`
is the reference; every kernel here is tested against it to rounding (tests/plant/
test_kernels.py).  Which one runs:

* ``FUZZYCLOTH_KERNELS=numba`` (or unset, or ``auto``): the kernels, when numba imports;
  otherwise the numpy path, with a one-time note on stderr;
* ``FUZZYCLOTH_KERNELS=numpy``: always the numpy reference;
* :func:`use` (a context manager) overrides both, for tests and benchmarks;
* ``FUZZYCLOTH_THREADS=n`` (or :func:`set_threads`): threads of the parallel kernels, used for
  models of at least PARALLEL_MIN_SPRINGS springs. Default 1 (the serial kernels): sweeps
  already use one worker process per core, and on a shared, loaded machine a second thread
  often waits for a core.

How a step is computed (no races, no atomics):

1. *spring pass*, one iteration per spring: the spring's force on its ``i`` end,
   ``f_s = (k (l - L0) + c (w . u)) u``, written to a (S, 3) scratch array;
2. *node pass*, one iteration per node: the node gathers ``+f_s`` / ``-f_s`` of its springs
   through a node-centred CSR adjacency (built once per model), adds gravity, drag, wind and
   any other declared force, and integrates (forward / symplectic Euler, or the controlled
   step: effective force, controller, pins) in the same loop.

Each pass writes only its own row, so the parallel kernels (``prange``) give results equal
bit for bit to the serial ones (the sum over a node's springs is always taken in the same
CSR order); the serial kernels run for small models, where starting threads costs more than
it saves (:data:`PARALLEL_MIN_SPRINGS`).
"""
from __future__ import annotations

import math
import os
import sys
import threading
import weakref
from contextlib import contextmanager

import numpy as np

ENV = "FUZZYCLOTH_KERNELS"
CHOICES = ("auto", "numba", "numpy")
#: below this many springs the serial kernels run (thread start-up outweighs the work)
PARALLEL_MIN_SPRINGS = 20_000
_TINY_LENGTH = 1e-300          # as forces._TINY_LENGTH

# libgomp's default spin before a waiting worker sleeps was too short on our loaded VM: each
# parallel region then waited a scheduler tick (~16 ms) for its second thread. Spin ~1 ms
# instead (set before numba loads its OpenMP layer; a user's own setting wins).
os.environ.setdefault("GOMP_SPINCOUNT", "2000000")
THREADS_ENV = "FUZZYCLOTH_THREADS"

try:  # numba is optional at run time: without it everything runs on the numpy reference
    import numba as _nb
    from numba import njit, prange
    HAVE_NUMBA = True
    _IMPORT_ERROR = None
except ImportError as _e:       # pragma: no cover - exercised in a subprocess test
    _nb = None
    HAVE_NUMBA = False
    _IMPORT_ERROR = _e
    prange = range

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


def _noalias_option() -> dict:
    """``{"noalias": True}`` for njit when this numba can take it, else ``{}``.

    numba compiles a function's array arguments as pointers that may alias, so a loop that stores
    to one array while it gathers from another (the control curve's cells, looked up by index) is
    not vectorised: the compiler cannot bound the gathered addresses to check them against the
    stores. numba's compiler has the flag that marks the arguments noalias (its parallel backend
    sets it); its njit does not expose it, so it is mapped here. Only kernels whose array arguments
    are never the same buffer take it (_controlled_row). Without the flag the kernel is the same
    code, slower, not different."""
    if not HAVE_NUMBA:
        return {}
    try:
        from numba.core.compiler import Flags
        from numba.core.cpu import CPUTargetOptions
        from numba.core.options import TargetOptions
        if not hasattr(Flags, "noalias"):
            return {}
        if not isinstance(getattr(CPUTargetOptions, "noalias", None), TargetOptions.Mapping):
            CPUTargetOptions.noalias = TargetOptions.Mapping("noalias")
        return {"noalias": True}
    except Exception:          # pragma: no cover - a numba whose internals moved
        return {}


_NOALIAS = _noalias_option()

_override: str | None = None
_noted = False


_chosen = None                 # the backend chosen from the environment (once: see fast())


def backend() -> str:
    """'numba' or 'numpy': the kernels the steppers use now. Reads FUZZYCLOTH_KERNELS and makes
    that the choice the steppers use (fast() chooses once, at the first step, by calling this)."""
    global _chosen
    choice = _override or os.environ.get(ENV, "auto").strip().lower() or "auto"
    resolved = _resolve(choice)
    if not _override:
        _chosen = resolved
    return resolved


def _resolve(choice: str) -> str:
    global _noted
    if choice not in CHOICES:
        raise ValueError(f"{ENV}={choice!r}: allowed values are {', '.join(CHOICES)}")
    if choice == "numpy":
        return "numpy"
    if not HAVE_NUMBA:
        if not _noted:
            _noted = True
            print(f"fuzzycloth: numba is not importable ({_IMPORT_ERROR}); the cloth runs on the "
                  f"numpy reference kernels (slower, same results). pip install numba for the fast path.",
                  file=sys.stderr)
        return "numpy"
    return "numba"


def fast() -> bool:
    """True when the numba kernels run. Called on every step: the environment is not read here
    (the backend is chosen once, by the first call, or again by an explicit backend())."""
    if _override:
        return _override == "numba"
    return (_chosen or backend()) == "numba"


@contextmanager
def use(kind: str):
    """Run the block with kernels ``kind`` ('numba' or 'numpy')."""
    global _override
    if kind not in ("numba", "numpy"):
        raise ValueError(f"kernels must be 'numba' or 'numpy', got {kind!r}")
    if kind == "numba" and not HAVE_NUMBA:
        raise RuntimeError("numba is not installed")
    old, _override = _override, kind
    try:
        yield
    finally:
        _override = old


def set_threads(n: int) -> None:
    """Threads the kernels use (numba.set_num_threads); 1 = the serial kernels."""
    global _threads_set
    _threads_set = True
    if HAVE_NUMBA:
        _nb.set_num_threads(int(n))


def threads() -> int:
    return int(_nb.get_num_threads()) if HAVE_NUMBA else 1


# ---------------------------------------------------------------------------
# scratch buffers: reused between steps, per model and per thread (fresh large arrays cost
# page faults on every step); never part of a result
# ---------------------------------------------------------------------------

_local = threading.local()


def _model_store(model) -> dict:
    """This thread's dict of buffers and constants for ``model`` (dropped with the model)."""
    bufs = getattr(_local, "bufs", None)
    if bufs is None:
        bufs = _local.bufs = weakref.WeakKeyDictionary()
    per = bufs.get(model)
    if per is None:
        per = bufs[model] = {}
    return per


def _scratch(model, key: str, shape) -> np.ndarray:
    per = _model_store(model)
    a = per.get(key)
    if a is None or a.shape != tuple(shape):
        a = per[key] = np.empty(shape)
    return a


# ---------------------------------------------------------------------------
# per-model data (built once, cached on the model)
# ---------------------------------------------------------------------------


def adjacency(spring_i: np.ndarray, spring_j: np.ndarray, n_nodes: int):
    """Node-centred CSR over the springs: node n's springs are ``adj[ptr[n]:ptr[n+1]]``
    (those where n is the i end, then those where it is the j end, each in spring order),
    ``sign`` +1 where n is the spring's i end, -1 at its j end."""
    s = spring_i.shape[0]
    ends = np.concatenate([spring_i, spring_j]).astype(np.int64)
    springs = np.concatenate([np.arange(s), np.arange(s)]).astype(np.int64)
    sign = np.concatenate([np.ones(s), -np.ones(s)])
    order = np.argsort(ends, kind="stable")
    ptr = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(np.bincount(ends, minlength=n_nodes), out=ptr[1:])
    return ptr, springs[order], sign[order]


class ExternalForces:
    """The declared force terms reduced to what the kernels need:
    per node ``m g + wind - c v + extra``."""

    __slots__ = ("g", "wind", "drag", "extra", "generic")

    def __init__(self, g, wind, drag, generic):
        self.g = g
        self.wind = wind
        self.drag = drag
        self.generic = generic     # terms the kernels do not know: evaluated by their .force()


def static_terms(model):
    """(g, drag, wind terms, generic terms) of the model's force terms, computed once per model
    (ClothModel._kernel_terms)."""
    from .forces import Drag, Gravity, Wind
    g = np.zeros(3)
    drag = 0.0
    winds, generic = [], []
    for term in model.forces:
        kind = type(term)
        if kind is Gravity:
            g += term.g
        elif kind is Drag:
            drag += term.c
        elif kind is Wind:
            winds.append(term)
        else:
            generic.append(term)
    return g, float(drag), tuple(winds), tuple(generic)


def external(model, t: float) -> ExternalForces:
    g, drag, winds, generic = model._kernel_terms
    wind = np.zeros(3)
    for term in winds:
        wind += term.force_vector(t)
    return ExternalForces(g, wind, drag, generic)


def generic_force(model, ext: ExternalForces, x, v, t):
    """(N, 3) sum of the force terms the kernels do not know, or a (0, 3) placeholder."""
    if not ext.generic:
        return np.zeros((0, 3))
    f = np.zeros((model.n_nodes, 3))
    for term in ext.generic:
        f += term.force(model, x, v, t)
    return f


# ---------------------------------------------------------------------------
# numba kernels, each made twice by a factory: serial (range) and parallel (prange).
# The loop bodies are written out in full (no per-item helper functions: a call that
# passes arrays costs reference counting per argument per item).
# ---------------------------------------------------------------------------

# node pass modes
GATHER, FORWARD, SYMPLECTIC, CONTROLLED_OUTSIDE, CONTROLLED_LINEAR, CONTROLLED_CURVE = range(6)


#: rows of a uniform curve table (curve_uniform) before its cells: (inv_w, last node), (universe low,
#: curve there), (universe high, curve there)
UNIFORM_HEAD = 3


@njit(cache=True, inline="always", _nrt=False)
def _clipped(z, u_lo, u_hi):
    """A controller input as the curve reads it: NaN as 0 (the step refuses it anyway), then
    clipped to the universe [u_lo, u_hi]."""
    if z != z:
        z = 0.0
    if z < u_lo:
        z = u_lo
    elif z > u_hi:
        z = u_hi
    return z


@njit(cache=True, inline="always", _nrt=False)
def _curve_value(z, tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last):
    """A control curve at z (already clipped to its universe), as the kernels look it up: the exact
    lookup (:func:`_curve_exact`) when ``utab`` is empty, else the uniform resample of
    :func:`curve_uniform` (its layout there): for z strictly between the end nodes
    t = (z - nodes[0]) inv_w, k = int(t) (at most cells - 1), value + rise (t - k); at the
    universe's ends (where the clipped inputs land) the stored values; uncovered cells (NaN)
    and the floats between an end node and the universe's end take the exact lookup, bit for
    bit. (Measured: selects instead of these branches made the lookup slower, not faster.)"""
    y = 0.0
    exact = True
    if utab.shape[0] <= UNIFORM_HEAD:
        pass
    elif z > x_first and z < utab[0, 1]:
        t = (z - x_first) * utab[0, 0]
        k = int(t)
        ncell = utab.shape[0] - UNIFORM_HEAD
        if k >= ncell:
            k = ncell - 1
        y = utab[k + UNIFORM_HEAD, 0] + utab[k + UNIFORM_HEAD, 1] * (t - k)
        exact = y != y
    elif z >= utab[2, 0]:
        y = utab[2, 1]
        exact = False
    elif z <= utab[1, 0]:
        y = utab[1, 1]
        exact = False
    if exact:     # one inlined copy of the exact lookup
        y = _curve_exact(z, tab, bucket, dead, no_fire, x_first, inv_h, nb, last)
    return y


@njit(cache=True, inline="always", _nrt=False)
def _curve_exact(z, tab, bucket, dead, no_fire, x_first, inv_h, nb, last):
    """A control curve at z (already clipped to its universe): np.interp(z, nodes, values) by
    numpy's formula, no_fire inside a dead (no rule fires) interval, bit for bit. The one lookup
    both the spring-list node pass and the stencil rows use. ``tab`` is (L, 3): node, value,
    slope of each segment (interleaved: one cache line per lookup; measured, three separate rows
    made the lookup several times slower).

    The segment comes from the exact two-level bucket index of :func:`curve_index` (``nb`` its
    first level's buckets, ``inv_h`` = nb / span): an entry e >= 0 means the z lie in segment e
    or e + 1, one compare; a scanned first-level bucket sends z to its slots on the finer grid;
    a slot entry -(lo + 1) (a cluster of adjacent-float nodes, a dead interval, an end) is
    clamped to the ends, bisected from lo, and checked against the dead intervals."""
    b = int((z - x_first) * inv_h)
    b = 0 if b < 0 else (nb - 1 if b >= nb else b)
    e = bucket[2 + b]
    if e < 0:
        sub = bucket[1]
        first = b * sub
        fb = int((z - x_first) * ((nb * sub) / (tab[last, 0] - tab[0, 0])))
        fb = first if fb < first else (first + sub - 1 if fb > first + sub - 1 else fb)
        e = bucket[2 + nb + (-e - 1) * sub + (fb - first)]
    if e >= 0:
        lo = e + 1 if tab[e + 1, 0] <= z else e
        xn = tab[lo, 0]
        y = tab[lo, 1] if xn == z else tab[lo, 2] * (z - xn) + tab[lo, 1]
    else:
        if z <= tab[0, 0]:
            y = tab[0, 1]
        elif z >= tab[last, 0]:
            y = tab[last, 1]
        else:
            # the last segment start <= z from lo on, by bisection (a slot may hold a cluster of
            # dozens of adjacent-float nodes, as the paper design's jumps at 0 and its ends)
            lo = -e - 1
            hi = last - 1
            while lo < hi:
                mid = (lo + hi + 1) >> 1
                if tab[mid, 0] <= z:
                    lo = mid
                else:
                    hi = mid - 1
            xn = tab[lo, 0]
            y = tab[lo, 1] if xn == z else tab[lo, 2] * (z - xn) + tab[lo, 1]
        for q in range(dead.shape[1]):
            if z >= dead[0, q] and z <= dead[1, q]:
                y = no_fire
    return y


def _make_kernels(parallel: bool):
    loop = prange if parallel else range
    tag = 1 if parallel else 0   # referenced in the bodies: keeps the two versions apart in numba's cache

    @njit(cache=True, parallel=parallel)
    def spring_pass(x, v, si, sj, L0, k, c, damped, fs):
        assert tag >= 0
        for s in loop(si.shape[0]):
            i = si[s]
            j = sj[s]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            length = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / length if length > _TINY_LENGTH else 0.0
            ux = dx * inv
            uy = dy * inv
            uz = dz * inv
            mag = k[s] * (length - L0[s])
            if damped:
                mag += c[s] * ((v[j, 0] - v[i, 0]) * ux + (v[j, 1] - v[i, 1]) * uy
                               + (v[j, 2] - v[i, 2]) * uz)
            fs[s, 0] = mag * ux
            fs[s, 1] = mag * uy
            fs[s, 2] = mag * uz

    @njit(cache=True, parallel=parallel, _nrt=parallel)   # NRT off: no refcounts per lookup (prange needs it)
    def node_pass(mode, x, v, feff, fs, ptr, adj, sign, mass, inv_mass, extra, pinned, prm, tab, bucket, dead, utab,
                  x_out, v_out, feff_out):
        """Gather each node's spring forces, add the external ones, then by ``mode``:
        GATHER: feff_out = force; FORWARD / SYMPLECTIC: Euler step (x_out, v_out, feff_out =
        m v'/dt); CONTROLLED_*: feff_out = f_eff + force (0 on pins) and, for LINEAR / CURVE,
        dx = gain f_eff' / out_scale curve(clip(in_scale f_eff')), x_out = x + dx, v_out = dx/dt.
        Returns how many controller inputs the curve refused (NaN, or outside the universe
        with clip_error)."""
        assert tag >= 0
        g0, g1, g2, w0, w1, w2, drag, dt = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7]
        gain, in_scale, out_scale, u_lo, u_hi = prm[8], prm[9], prm[10], prm[11], prm[12]
        clip_error = prm[13] != 0.0
        no_fire = prm[14]
        last = tab.shape[0] - 1
        nb = bucket[0]
        x_first = tab[0, 0]
        inv_h = nb / (tab[last, 0] - tab[0, 0]) if last > 0 else 0.0
        bad = 0
        has_extra = extra.shape[0] > 0
        for n in loop(mass.shape[0]):
            if mode != GATHER and pinned[n]:
                for a in range(3):
                    feff_out[n, a] = 0.0
                    if mode != CONTROLLED_OUTSIDE:
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
                continue
            fx = 0.0
            fy = 0.0
            fz = 0.0
            for q in range(ptr[n], ptr[n + 1]):
                sp = adj[q]
                sg = sign[q]
                fx += sg * fs[sp, 0]
                fy += sg * fs[sp, 1]
                fz += sg * fs[sp, 2]
            m = mass[n]
            fx += m * g0 - drag * v[n, 0] + w0
            fy += m * g1 - drag * v[n, 1] + w1
            fz += m * g2 - drag * v[n, 2] + w2
            if has_extra:
                fx += extra[n, 0]
                fy += extra[n, 1]
                fz += extra[n, 2]
            if mode == GATHER:
                feff_out[n, 0] = fx
                feff_out[n, 1] = fy
                feff_out[n, 2] = fz
                continue
            for a in range(3):
                f = fx if a == 0 else (fy if a == 1 else fz)
                if mode == FORWARD or mode == SYMPLECTIC:
                    vn = v[n, a] + (f * inv_mass[n]) * dt
                    if mode == SYMPLECTIC:
                        x_out[n, a] = x[n, a] + vn * dt
                    else:
                        x_out[n, a] = x[n, a] + v[n, a] * dt
                    v_out[n, a] = vn
                    feff_out[n, a] = m * vn / dt
                    continue
                fe = feff[n, a] + f
                feff_out[n, a] = fe
                if mode == CONTROLLED_OUTSIDE:
                    continue
                if mode == CONTROLLED_LINEAR:
                    d = gain * fe
                else:
                    z = in_scale * fe
                    if z != z:
                        bad += 1
                        z = 0.0
                    if z < u_lo:
                        if clip_error:
                            bad += 1
                        z = u_lo
                    elif z > u_hi:
                        if clip_error:
                            bad += 1
                        z = u_hi
                    y = _curve_value(z, tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last)
                    d = out_scale * y
                x_out[n, a] = x[n, a] + d
                v_out[n, a] = d / dt
        return bad

    return spring_pass, node_pass


if HAVE_NUMBA:
    _spring_pass_serial, _node_pass_serial = _make_kernels(False)
    _spring_pass_parallel, _node_pass_parallel = _make_kernels(True)


# ---------------------------------------------------------------------------
# Python entry points (called by forces / steppers / control.stepper when fast())
# ---------------------------------------------------------------------------


_threads_set = False


def _parallel(model) -> bool:
    if not _threads_set:
        env = os.environ.get(THREADS_ENV, "").strip() or "1"
        try:
            n = int(env)
        except ValueError:
            from ..errors import BadSetting
            raise BadSetting(THREADS_ENV, f"{env!r}: expected a whole number of threads") from None
        set_threads(max(1, min(n, _nb.config.NUMBA_NUM_THREADS)))
    return model.n_springs >= PARALLEL_MIN_SPRINGS and _nb.get_num_threads() > 1


def _spring_pass(model, x, v):
    fs = _scratch(model, "fs", (model.n_springs, 3))
    if model.n_springs:
        run = _spring_pass_parallel if _parallel(model) else _spring_pass_serial
        run(x, v, model.spring_i, model.spring_j, model.rest_length, model.stiffness,
            model.spring_damping, model.has_spring_damping, fs)
    return fs


_EMPTY = np.zeros((0, 3))
_NO_TAB = np.zeros((2, 3))
_NO_TAB[1, 0] = 1.0
_NO_BUCKET = np.array([1, 1, 0], dtype=np.int64)   # curve_index's layout
_NO_DEAD = np.zeros((2, 0))
_NO_UTAB = np.zeros((0, 2))     # no uniform curve table: the exact lookup


def _node_pass(mode, model, x, v, feff, fs, ext, extra, pinned, dt, gain=0.0, curve=None, outputs=True):
    ptr, adj, sign = model._adjacency
    n = model.n_nodes
    feff_out = np.empty((n, 3))
    x_out = np.empty((n, 3)) if outputs else _EMPTY
    v_out = np.empty((n, 3)) if outputs else _EMPTY
    prm = np.empty(16)
    prm[0:3] = ext.g
    prm[3:6] = ext.wind
    prm[6] = ext.drag
    prm[7] = dt
    prm[8] = gain
    if curve is None:
        prm[9:15] = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
        tab, bucket, dead, utab = _NO_TAB, _NO_BUCKET, _NO_DEAD, _NO_UTAB
    else:
        prm[9:15] = (curve.input_scale, curve.output_scale, curve.lo, curve.hi, float(curve.clip_error),
                     curve.no_fire)
        tab, bucket, dead, utab = curve.tab, curve.bucket, curve.dead_bounds, curve.utab
    run = _node_pass_parallel if _parallel(model) else _node_pass_serial
    bad = run(mode, x, v, feff, fs, ptr, adj, sign, model.mass, model.inv_mass, extra, pinned, prm, tab, bucket,
              dead, utab, x_out, v_out, feff_out)
    return x_out, v_out, feff_out, int(bad)


def _c(a):
    return np.ascontiguousarray(a, dtype=float)


_NO_PINS = np.zeros(0, dtype=bool)


def spring_forces(model, x, v):
    """As forces.spring_forces (springs only)."""
    if model.stencil is not None:
        ext = ExternalForces(np.zeros(3), np.zeros(3), 0.0, ())
        return _stencil_gather(model, x, v, ext, _EMPTY)
    x, v = _c(x), _c(v)
    fs = _spring_pass(model, x, v)
    ext = ExternalForces(np.zeros(3), np.zeros(3), 0.0, ())
    zero = np.zeros(model.n_nodes)
    ptr, adj, sign = model._adjacency
    out = np.empty((model.n_nodes, 3))
    prm = np.zeros(16)
    run = _node_pass_parallel if _parallel(model) else _node_pass_serial
    run(GATHER, x, v, _EMPTY, fs, ptr, adj, sign, zero, zero, _EMPTY, _NO_PINS, prm, _NO_TAB, _NO_BUCKET,
        _NO_DEAD, _NO_UTAB, _EMPTY, _EMPTY, out)
    return out


def total_force(model, x, v, t):
    """As forces.total_force."""
    if model.stencil is not None:
        ext = external(model, t)
        return _stencil_gather(model, x, v, ext, generic_force(model, ext, x, v, t))
    x, v = _c(x), _c(v)
    ext = external(model, t)
    extra = generic_force(model, ext, x, v, t)
    fs = _spring_pass(model, x, v)
    return _node_pass(GATHER, model, x, v, _EMPTY, fs, ext, extra, _NO_PINS, 1.0, outputs=False)[2]


def explicit_step(model, x, v, t, dt, pinned, symplectic: bool, feff=_EMPTY):
    """(x', v', f_eff') of forward (symplectic=False) or symplectic Euler; ``v`` has the pinned
    nodes' velocity zeroed already (on a stencil model it need not: the kernel zeroes it). On a
    stencil model the kernel also checks that x, v and ``feff`` (the state's, when given: the
    explicit steps do not read it) are finite, raising check_state's error if not."""
    if model.stencil is not None:
        mode = STENCIL_SYMPLECTIC if symplectic else STENCIL_FORWARD
        ext = external(model, t)
        extra = generic_force(model, ext, x, v, t)
        x_out, v_out, feff, _, _, _ = stencil_steps(model, mode, x, v, feff, t, dt, pinned, 1, extra=extra, ext=ext)
        return x_out, v_out, feff
    x, v = _c(x), _c(v)
    ext = external(model, t)
    extra = generic_force(model, ext, x, v, t)
    fs = _spring_pass(model, x, v)
    x_out, v_out, feff, _ = _node_pass(SYMPLECTIC if symplectic else FORWARD, model, x, v, _EMPTY, fs, ext,
                                       extra, pinned, dt)
    return x_out, v_out, feff


def controlled_step(model, x, v, feff, t, dt, pinned, kind: int, gain=0.0, curve=None):
    """The controlled step's compiled part. kind 0 returns (None, None, f_eff', 0): the caller
    runs the controller; kind 1 (linear, ``gain``) and 2 (``curve``, a CurveController's
    compiled table) return (x', v', f_eff', refused) where refused counts the node components
    whose controller input the curve refuses (the caller then re-runs the plain path, which
    raises the controller's own error)."""
    if model.stencil is not None:
        mode = (STENCIL_OUTSIDE, STENCIL_LINEAR, STENCIL_CURVE)[kind]
        ext = external(model, t)
        extra = generic_force(model, ext, x, v, t)
        x_out, v_out, feff_out, _, bad, _ = stencil_steps(model, mode, x, v, feff, t, dt, pinned, 1, gain, curve,
                                                          extra=extra, outputs=kind != 0, ext=ext)
        if kind == 0:
            return None, None, feff_out, 0
        return x_out, v_out, feff_out, bad
    x, v, feff = _c(x), _c(v), _c(feff)
    ext = external(model, t)
    extra = generic_force(model, ext, x, v, t)
    fs = _spring_pass(model, x, v)
    mode = (CONTROLLED_OUTSIDE, CONTROLLED_LINEAR, CONTROLLED_CURVE)[kind]
    x_out, v_out, feff_out, bad = _node_pass(mode, model, x, v, feff, fs, ext, extra, pinned, dt, gain, curve,
                                             outputs=kind != 0)
    if kind == 0:
        return None, None, feff_out, 0
    return x_out, v_out, feff_out, bad


def _bucket_of(z, x_first, inv_h, nb):
    """The bucket the compiled lookup puts each z in: int((z - x_first) * inv_h), clamped to
    [0, nb - 1] (the same float operations as _curve_exact, so the same buckets bit for bit)."""
    b = ((z - x_first) * inv_h).astype(np.int64)
    return np.clip(b, 0, nb - 1)


def _float_key(x):
    """Floats as int64 in the same order (adjacent floats are adjacent integers; -0.0 is 0.0)."""
    i = np.asarray(x, dtype=float).view(np.int64)
    return np.where(i < 0, -(i & 0x7FFFFFFFFFFFFFFF), i)


def _key_float(k):
    k = np.asarray(k, dtype=np.int64)
    return np.where(k < 0, (-k) | np.int64(-0x8000000000000000), k).view(float)


def _first_key(pred, lo_k, hi_k):
    """Per entry, the smallest float key in [lo_k, hi_k] where the monotone ``pred`` (of floats)
    holds, by bisection over the floats in their order; hi_k where it holds nowhere below."""
    lo_k, hi_k = np.array(lo_k, dtype=np.int64), np.array(hi_k, dtype=np.int64)
    at_lo = pred(_key_float(lo_k))
    while True:          # invariant (where not at_lo): not pred(lo_k), pred(hi_k) or hi_k the bound
        open_ = (hi_k - lo_k > 1) & ~at_lo
        if not open_.any():
            break
        mid = lo_k + (hi_k - lo_k) // 2
        ok = pred(_key_float(mid))
        hi_k = np.where(open_ & ok, mid, hi_k)
        lo_k = np.where(open_ & ~ok, mid, lo_k)
    return np.where(at_lo, lo_k, hi_k)


#: sub-buckets per scanned bucket in the curve index's second level
CURVE_SUB_BUCKETS = 64


def curve_index(nodes: np.ndarray, dead=(), per_node: int = 4, sub: int = CURVE_SUB_BUCKETS) -> np.ndarray:
    """The exact two-level bucket index of the compiled exact curve lookup (_curve_exact), one int64
    array: ``[nb, sub, main (nb entries), second level (sub entries per scanned bucket)]``.

    Level one: ``nb = per_node * len(nodes)`` uniform buckets over [nodes[0], nodes[-1]],
    b = int((z - nodes[0]) * inv_h) clamped (inv_h = nb / span). Entry b >= 0 is ``lo``, the
    segment (nodes[lo] <= z < nodes[lo + 1], lo clipped to [0, len - 2]) of the smallest float z
    the lookup's own formula puts in bucket b (found by bisection over the floats), when the
    bucket's largest z lies in segment lo or lo + 1 (one compare finds it). A bucket that spans
    more nodes, touches one of the closed ``dead`` intervals ((a, b) pairs) or is the first or
    last (which hold the z beyond the nodes) has the entry ``-(1 + i)``: the i-th scanned bucket,
    whose z are put by the finer grid fb = int((z - nodes[0]) * inv_h2) (inv_h2 = nb sub / span),
    clamped to the bucket's own ``sub`` slots, into the second level, built the same way; a slot
    there that is still not one compare (a cluster of adjacent-float nodes, a dead interval, an
    end) is ``-(lo + 1)``, which the lookup clamps, bisects from lo and checks against the dead
    intervals. So the lookup finds numpy's segment for every z; measured on the paper design,
    the first level alone left 90 % of a flag run's inputs (near a jump at 0) to the bisection."""
    nodes = np.asarray(nodes, dtype=float)
    n = len(nodes)
    if n < 2:
        return np.array([1, 1, 0], dtype=np.int64)
    nb = max(1, per_node * n)
    last = n - 1
    x_first = nodes[0]
    span = nodes[last] - nodes[0]
    inv_h = nb / span
    inv_h2 = (nb * sub) / span
    big = _float_key(x_first - span)          # below every z a bucket can hold (z is clipped)
    top = _float_key(nodes[last] + span)

    def seg(z):
        return np.clip(np.searchsorted(nodes, z, side="right") - 1, 0, last - 1)

    def slots(starts_k, ends_k, ends_flags):
        """lo and 'one compare' of each slot [start, end] (float keys)."""
        z0, z1 = _key_float(starts_k), _key_float(ends_k)
        lo, hi = seg(z0), seg(z1)
        simple = (hi - lo <= 1) & (ends_k >= starts_k) & ~ends_flags
        for da, db in dead:
            simple &= ~((z0 <= db) & (z1 >= da))
        return lo, simple

    # level one: g[b] = the smallest float of bucket b (b >= 1)
    bs = np.arange(1, nb)
    g0 = x_first + bs / inv_h
    pad = 1e-6 * span / nb
    lo_k, hi_k = _float_key(g0 - pad), _float_key(g0 + pad)
    if (_bucket_of(_key_float(lo_k), x_first, inv_h, nb) >= bs).any() or \
            (_bucket_of(_key_float(hi_k), x_first, inv_h, nb) < bs).any():
        raise ValueError("curve_index: the bucket starts are not where they should be")
    gk = _first_key(lambda z: _bucket_of(z, x_first, inv_h, nb) >= bs, lo_k, hi_k)
    start = np.concatenate([[big], gk])
    end = np.concatenate([gk - 1, [top]])
    ends = np.zeros(nb, dtype=bool)
    ends[0] = ends[-1] = True
    lo1, simple1 = slots(start, end, ends)
    scanned = np.flatnonzero(~simple1)
    main = np.where(simple1, lo1, 0)
    main[scanned] = -(1 + np.arange(scanned.size))
    # level two: the scanned buckets' slots on the finer grid, clamped to each bucket's own slots
    second = np.empty((scanned.size, sub), dtype=np.int64)
    if scanned.size:
        b = np.repeat(scanned, sub - 1)
        k = np.tile(np.arange(1, sub), scanned.size)
        first_slot = b * sub

        def slot_of(z):
            fb = ((z - x_first) * inv_h2).astype(np.int64)
            return np.clip(fb, first_slot, first_slot + sub - 1) - first_slot

        sk = _first_key(lambda z: slot_of(z) >= k, start[b], end[b])
        sk = sk.reshape(scanned.size, sub - 1)
        s_start = np.concatenate([start[scanned, None], sk], axis=1)
        s_end = np.concatenate([sk - 1, end[scanned, None]], axis=1)
        s_ends = np.zeros_like(s_start, dtype=bool)
        s_ends[scanned == 0, 0] = True
        s_ends[scanned == nb - 1, -1] = True
        lo2, simple2 = slots(s_start.ravel(), s_end.ravel(), s_ends.ravel())
        second[:] = np.where(simple2, lo2, -(lo2 + 1)).reshape(scanned.size, sub)
    return np.concatenate([[nb, sub], main, second.ravel()]).astype(np.int64)


def curve_slopes(nodes: np.ndarray, values: np.ndarray) -> np.ndarray:
    """np.interp's slopes, (len-1,), plus a trailing 0."""
    out = np.zeros(len(nodes))
    if len(nodes) > 1:
        out[:-1] = (values[1:] - values[:-1]) / (nodes[1:] - nodes[:-1])
    return out


#: the cell counts the uniform curve resample tries, fewest first (16 bytes a cell: 64 KiB to 1 MiB,
#: within a core's L2)
UNIFORM_CELLS = (4096, 8192, 16384, 32768, 65536)
#: the resample is refused (the exact lookup kept) when more than this share of its cells is not covered
UNIFORM_MAX_UNCOVERED = 0.01
_EPS = float(np.finfo(float).eps)


def exact_curve(z, nodes, values, dead, no_fire):
    """The plain curve: np.interp(z, nodes, values), no_fire in the closed ``dead`` intervals (z as
    the lookup gets it: clipped to the universe)."""
    y = np.interp(z, nodes, values)
    for a, b in dead:
        y = np.where((z >= a) & (z <= b), no_fire, y)
    return y


def _uniform_cells(z, x_first, utab):
    """The resample's cell formula with numpy for z strictly between the end nodes: the float
    operations of _curve_value's, in order. (value, cell)."""
    ncell = utab.shape[0] - UNIFORM_HEAD
    t = (z - x_first) * utab[0, 0]
    k = np.minimum(t.astype(np.int64), ncell - 1)
    return utab[k + UNIFORM_HEAD, 0] + utab[k + UNIFORM_HEAD, 1] * (t - k), k


def uniform_curve(z, nodes, values, dead, no_fire, utab):
    """The uniform resample ``utab`` (of :func:`curve_uniform`) at z (clipped to the universe), with
    numpy: the float operations of the compiled lookup (_curve_value), so its values bit for bit;
    the exact curve in the cells the resample does not cover and between an end node and the
    universe's end."""
    z = np.asarray(z, dtype=float)
    x_first = nodes[0]
    inside = (z > x_first) & (z < utab[0, 1])
    y, _ = _uniform_cells(np.where(inside, z, x_first), x_first, utab)
    y = np.where(inside, y, np.where(z >= utab[2, 0], utab[2, 1], np.where(z <= utab[1, 0], utab[1, 1], np.nan)))
    exact = y != y
    if exact.any():
        y = np.where(exact, exact_curve(z, nodes, values, dead, no_fire), y)
    return y


def curve_uniform(nodes, values, dead, no_fire, universe, tolerance: float, cells=UNIFORM_CELLS):
    """An optional uniform resample of the piecewise-linear curve np.interp(., nodes, values) (with
    no_fire in the closed ``dead`` intervals, inputs clipped to ``universe``) for the compiled
    lookup: ``(utab, info)``, or ``(None, info)`` when it is refused (info['refused'] says why)
    and the exact lookup stays.

    Layout: row 0 (inv_w = N / span, last node), row 1 (universe low, curve there), row 2
    (universe high, curve there), then the N equal cells over [nodes[0], nodes[-1]], cell k its
    exact value at its left edge and its rise to the right edge (NaN value: not covered). The
    lookup is t = (z - nodes[0]) inv_w, k = int(t), value + rise (t - k); at the universe's ends
    the stored values; in an uncovered cell and between an end node and the universe's end the
    exact lookup.

    Its added deviation is measured exactly: within a cell both the resample and the curve are
    linear between the curve's nodes and the cell's edges, so their largest difference is at one
    of those points; every node, every edge and the floats beside each edge are evaluated with
    the lookup's own float operations (a cluster of adjacent-float nodes, as a mom / som / lom
    jump is tabulated, is a run of such nodes, so both sides of a jump are evaluated). A rounding
    allowance (8 eps of the values and of the largest slope times the span) covers the floats
    in between.

    Policy: a cell whose measured deviation exceeds ``tolerance`` (absolute, > 0), or that
    touches a dead interval (within one cell), is not covered: the lookup takes the exact lookup
    there, so jumps and dead intervals are exact. The first N of ``cells`` (fewest first) that
    covers all but UNIFORM_MAX_UNCOVERED of its cells is kept; if none does, the resample is
    refused. info: cells, uncovered (cells), added (the largest deviation over the covered
    cells plus the rounding allowance: what the resample adds to the table's own bound),
    rounding (that allowance), tolerance."""
    nodes = np.asarray(nodes, dtype=float)
    values = np.asarray(values, dtype=float)
    info = {"tolerance": float(tolerance)}
    if not (tolerance > 0.0) or len(nodes) < 2 or not np.isfinite(values).all():
        info["refused"] = "no positive tolerance" if not (tolerance > 0.0) else "not a finite curve of two nodes"
        return None, info
    x_first, x_last = nodes[0], nodes[-1]
    u_lo, u_hi = float(universe[0]), float(universe[1])
    span = x_last - x_first
    slopes = curve_slopes(nodes, values)[:-1]
    ends = exact_curve(np.array([u_lo, u_hi]), nodes, values, dead, no_fire)
    last_reason = ""
    for ncell in cells:
        inv_w = ncell / span
        edges = x_first + np.arange(ncell + 1) / inv_w
        edges[-1] = x_last
        g = np.interp(edges, nodes, values)
        utab = np.empty((ncell + UNIFORM_HEAD, 2))
        utab[0] = (inv_w, x_last)
        utab[1] = (u_lo, ends[0])
        utab[2] = (u_hi, ends[1])
        utab[UNIFORM_HEAD:, 0] = g[:-1]
        utab[UNIFORM_HEAD:, 1] = g[1:] - g[:-1]
        probes = np.concatenate([nodes, edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf)])
        probes = probes[(probes > max(x_first, u_lo)) & (probes < min(x_last, u_hi))]
        fast, k = _uniform_cells(probes, x_first, utab)
        dev = np.abs(fast - np.interp(probes, nodes, values))
        cell_dev = np.zeros(ncell)
        np.maximum.at(cell_dev, k, dev)
        uncovered = cell_dev > tolerance
        for a, b in dead:
            if b < x_first or a > x_last:
                continue                      # beyond the nodes: the ends' values hold it
            ka = int(np.clip(np.floor((max(a, x_first) - x_first) * inv_w) - 1, 0, ncell - 1))
            kb = int(np.clip(np.floor((min(b, x_last) - x_first) * inv_w) + 1, 0, ncell - 1))
            uncovered[ka:kb + 1] = True
        share = uncovered.mean()
        if share > UNIFORM_MAX_UNCOVERED:
            last_reason = f"{ncell} cells leave {share:.1%} uncovered (at most {UNIFORM_MAX_UNCOVERED:.0%})"
            continue
        covered = ~uncovered[k]
        seg = np.clip(np.searchsorted(nodes, probes[covered], side="right") - 1, 0, len(nodes) - 2)
        steep = max(float(np.abs(utab[UNIFORM_HEAD:, 1][~uncovered]).max(initial=0.0)) * inv_w,
                    float(np.abs(slopes[seg]).max(initial=0.0)))
        rounding = 8 * _EPS * (2 * float(np.abs(values).max()) + steep * (max(abs(x_first), abs(x_last)) + span))
        utab[UNIFORM_HEAD:, 0][uncovered] = np.nan
        info.update(cells=ncell, uncovered=int(uncovered.sum()), rounding=rounding,
                    added=float(cell_dev[~uncovered].max(initial=0.0)) + rounding)
        return np.ascontiguousarray(utab), info
    info["refused"] = last_reason
    return None, info


# ---------------------------------------------------------------------------
# implicit Euler: the linear system in a fixed block pattern, block-Jacobi CG / BiCGSTAB
# ---------------------------------------------------------------------------
#
# The matrix A = M - dt df/dv - dt^2 df/dx has, per spring s, the 3x3 block
# G_s = dt (df_i/dw) + dt^2 (df_i/dd) on (i,i) and (j,j) with +, on (i,j) and (j,i) with -,
# and (m + dt c_drag) I on every diagonal. Its pattern is fixed by the springs: the diagonal
# blocks D (N, 3, 3), assembled, and the off-diagonal blocks -G_s, one per spring, kept in
# the factored form G_s = alpha I + beta u u^T + gamma u pw^T (3 + 3 + 3 numbers, of which
# pw only with spring damping), which halves the memory a product reads compared with a
# 3x3 block CSR. A matrix-vector product is D p plus one pass over the springs; pinned
# nodes' rows and columns are left out (dv = 0 there exactly). G_s is symmetric when no
# spring is damped (CG), not otherwise (BiCGSTAB).

#: relative residual ||b - A dv|| / ||b|| the Krylov solve stops at
IMPLICIT_RTOL = 1e-10
IMPLICIT_MAXITER = 2000


@njit(cache=True)
def _implicit_assemble(x, v, si, sj, L0, k, c, damped, dt, mass, g, wind, drag, extra, pinned, rhs, D, coef,
                       uvec, pw, f, kv):
    """Per spring, G_s = alpha I + beta u u^T + gamma u pw^T (coef = (alpha, beta, gamma),
    uvec = u, pw = P (v_j - v_i)); D = (m + dt c_drag) I + sum of the node's G_s; rhs =
    dt (f + dt df/dx v), 0 on pins. One serial pass over the springs (scattering into D and
    the force), one over the nodes."""
    S = si.shape[0]
    N = mass.shape[0]
    dt2 = dt * dt
    f[:] = 0.0
    kv[:] = 0.0
    D[:] = 0.0
    for s in range(S):
        i = si[s]
        j = sj[s]
        d0 = x[j, 0] - x[i, 0]
        d1 = x[j, 1] - x[i, 1]
        d2 = x[j, 2] - x[i, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if length > _TINY_LENGTH:
            safe = length
            u0 = d0 / safe
            u1 = d1 / safe
            u2 = d2 / safe
        else:
            safe = 1.0
            u0 = 0.0
            u1 = 0.0
            u2 = 0.0
        w0 = v[j, 0] - v[i, 0]
        w1 = v[j, 1] - v[i, 1]
        w2 = v[j, 2] - v[i, 2]
        wu = w0 * u0 + w1 * u1 + w2 * u2
        kk = k[s]
        ratio = L0[s] / safe
        mag = kk * (length - L0[s])
        # df_i/dd = a1 I + b1 u u^T + c1 u pw^T
        a1 = kk * (1.0 - ratio)
        b1 = kk * ratio
        c1 = 0.0
        p0 = 0.0
        p1 = 0.0
        p2 = 0.0
        bv = 0.0
        if damped:
            cs = c[s]
            mag += cs * wu
            cl = cs / safe
            a1 += cl * wu
            b1 -= cl * wu
            c1 = cl
            p0 = w0 - wu * u0
            p1 = w1 - wu * u1
            p2 = w2 - wu * u2
            bv = cs
        alpha = dt2 * a1
        beta = dt * bv + dt2 * b1
        gamma = dt2 * c1
        coef[s, 0] = alpha
        coef[s, 1] = beta
        coef[s, 2] = gamma
        uvec[s, 0] = u0
        uvec[s, 1] = u1
        uvec[s, 2] = u2
        pw[s, 0] = p0
        pw[s, 1] = p1
        pw[s, 2] = p2
        # force and df_i/dd w
        f0 = mag * u0
        f1 = mag * u1
        f2 = mag * u2
        pww = p0 * w0 + p1 * w1 + p2 * w2
        k0 = a1 * w0 + (b1 * wu + c1 * pww) * u0
        k1 = a1 * w1 + (b1 * wu + c1 * pww) * u1
        k2 = a1 * w2 + (b1 * wu + c1 * pww) * u2
        f[i, 0] += f0
        f[i, 1] += f1
        f[i, 2] += f2
        f[j, 0] -= f0
        f[j, 1] -= f1
        f[j, 2] -= f2
        kv[i, 0] += k0
        kv[i, 1] += k1
        kv[i, 2] += k2
        kv[j, 0] -= k0
        kv[j, 1] -= k1
        kv[j, 2] -= k2
        g00 = alpha + beta * u0 * u0 + gamma * u0 * p0
        g01 = beta * u0 * u1 + gamma * u0 * p1
        g02 = beta * u0 * u2 + gamma * u0 * p2
        g10 = beta * u1 * u0 + gamma * u1 * p0
        g11 = alpha + beta * u1 * u1 + gamma * u1 * p1
        g12 = beta * u1 * u2 + gamma * u1 * p2
        g20 = beta * u2 * u0 + gamma * u2 * p0
        g21 = beta * u2 * u1 + gamma * u2 * p1
        g22 = alpha + beta * u2 * u2 + gamma * u2 * p2
        for e in (i, j):
            D[e, 0, 0] += g00
            D[e, 0, 1] += g01
            D[e, 0, 2] += g02
            D[e, 1, 0] += g10
            D[e, 1, 1] += g11
            D[e, 1, 2] += g12
            D[e, 2, 0] += g20
            D[e, 2, 1] += g21
            D[e, 2, 2] += g22
    for n in range(N):
        m = mass[n]
        for a in range(3):
            D[n, a, a] += m + dt * drag
            fa = f[n, a] + m * g[a] - drag * v[n, a] + wind[a]
            if extra.shape[0]:
                fa += extra[n, a]
            rhs[n, a] = 0.0 if pinned[n] else dt * (fa + dt * kv[n, a])


@njit(cache=True)
def _matvec(D, coef, uvec, pw, si, sj, pinned, p, y):
    """y = A p on the free nodes (0 on pins; p is 0 there): y = D p, then per spring
    y_i -= G_s p_j and y_j -= G_s p_i (serial, so the scatter has no race)."""
    N = D.shape[0]
    for n in range(N):
        if pinned[n]:
            y[n, 0] = 0.0
            y[n, 1] = 0.0
            y[n, 2] = 0.0
            continue
        for a in range(3):
            y[n, a] = D[n, a, 0] * p[n, 0] + D[n, a, 1] * p[n, 1] + D[n, a, 2] * p[n, 2]
    for s in range(si.shape[0]):
        i = si[s]
        j = sj[s]
        al = coef[s, 0]
        be = coef[s, 1]
        ga = coef[s, 2]
        u0 = uvec[s, 0]
        u1 = uvec[s, 1]
        u2 = uvec[s, 2]
        # G p_j -> node i
        qj0 = p[j, 0]
        qj1 = p[j, 1]
        qj2 = p[j, 2]
        qi0 = p[i, 0]
        qi1 = p[i, 1]
        qi2 = p[i, 2]
        sj_ = be * (u0 * qj0 + u1 * qj1 + u2 * qj2)
        si_ = be * (u0 * qi0 + u1 * qi1 + u2 * qi2)
        if ga != 0.0:
            sj_ += ga * (pw[s, 0] * qj0 + pw[s, 1] * qj1 + pw[s, 2] * qj2)
            si_ += ga * (pw[s, 0] * qi0 + pw[s, 1] * qi1 + pw[s, 2] * qi2)
        if not pinned[i]:
            y[i, 0] -= al * qj0 + sj_ * u0
            y[i, 1] -= al * qj1 + sj_ * u1
            y[i, 2] -= al * qj2 + sj_ * u2
        if not pinned[j]:
            y[j, 0] -= al * qi0 + si_ * u0
            y[j, 1] -= al * qi1 + si_ * u1
            y[j, 2] -= al * qi2 + si_ * u2


@njit(cache=True)
def _block_inverse(D, pinned, inv):
    N = D.shape[0]
    inv[:] = 0.0
    for n in range(N):
        if pinned[n]:
            continue
        a = D[n]
        c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
        c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
        c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
        det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
        if det == 0.0 or det != det:
            inv[n, 0, 0] = 1.0 / a[0, 0] if a[0, 0] != 0 else 1.0   # Jacobi fallback
            inv[n, 1, 1] = 1.0 / a[1, 1] if a[1, 1] != 0 else 1.0
            inv[n, 2, 2] = 1.0 / a[2, 2] if a[2, 2] != 0 else 1.0
            continue
        r = 1.0 / det
        inv[n, 0, 0] = c00 * r
        inv[n, 1, 0] = c01 * r
        inv[n, 2, 0] = c02 * r
        inv[n, 0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * r
        inv[n, 1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * r
        inv[n, 2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * r
        inv[n, 0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * r
        inv[n, 1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * r
        inv[n, 2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * r


@njit(cache=True)
def _precond(inv, r, z):
    for n in range(inv.shape[0]):
        for a in range(3):
            z[n, a] = inv[n, a, 0] * r[n, 0] + inv[n, a, 1] * r[n, 1] + inv[n, a, 2] * r[n, 2]


@njit(cache=True)
def _dot(a, b):
    acc = 0.0
    for n in range(a.shape[0]):
        acc += a[n, 0] * b[n, 0] + a[n, 1] * b[n, 1] + a[n, 2] * b[n, 2]
    return acc


@njit(cache=True)
def _axpy(alpha, xv, y):
    """y += alpha * x"""
    for n in range(y.shape[0]):
        for a in range(3):
            y[n, a] += alpha * xv[n, a]


@njit(cache=True)
def _xpby(xv, beta, y):
    """y = x + beta * y"""
    for n in range(y.shape[0]):
        for a in range(3):
            y[n, a] = xv[n, a] + beta * y[n, a]


@njit(cache=True)
def _sub(a_, b_, out):
    """out = a - b"""
    for n in range(out.shape[0]):
        for a in range(3):
            out[n, a] = a_[n, a] - b_[n, a]


@njit(cache=True)
def _krylov(D, coef, uvec, pw, si, sj, pinned, b, x, symmetric, rtol, maxiter, work, inv):
    """Solve A x = b (x holds the start, zero on pins) by block-Jacobi preconditioned CG
    (symmetric) or BiCGSTAB. Returns (iterations, relative residual, converged)."""
    N = b.shape[0]
    _block_inverse(D, pinned, inv)
    bnorm = math.sqrt(_dot(b, b))
    if bnorm == 0.0:
        x[:] = 0.0
        return 0, 0.0, True
    target = rtol * bnorm
    r = work[0]
    _matvec(D, coef, uvec, pw, si, sj, pinned, x, r)
    _sub(b, r, r)
    z = work[1]
    ap = work[2]
    it = 0
    ok = False
    if symmetric:
        _precond(inv, r, z)
        p = work[3]
        p[:] = z
        rz = _dot(r, z)
        while it < maxiter:
            if math.sqrt(_dot(r, r)) <= target:
                ok = True
                break
            _matvec(D, coef, uvec, pw, si, sj, pinned, p, ap)
            pap = _dot(p, ap)
            if not pap > 0.0:        # not positive definite along p: give up (LU takes over)
                break
            alpha = rz / pap
            _axpy(alpha, p, x)
            _axpy(-alpha, ap, r)
            _precond(inv, r, z)
            rz_new = _dot(r, z)
            _xpby(z, rz_new / rz, p)
            rz = rz_new
            it += 1
    else:
        rhat = work[3]
        rhat[:] = r
        rho = 1.0
        alpha = 1.0
        omega = 1.0
        vv = work[4]
        vv[:] = 0.0
        p = work[5]
        p[:] = 0.0
        phat = work[6]
        sv = work[7]
        shat = work[8]
        t = z
        while it < maxiter:
            if math.sqrt(_dot(r, r)) <= target:
                ok = True
                break
            rho_new = _dot(rhat, r)
            if rho_new == 0.0 or omega == 0.0:
                break
            beta = (rho_new / rho) * (alpha / omega)
            _axpy(-omega, vv, p)          # p = r + beta (p - omega v)
            _xpby(r, beta, p)
            _precond(inv, p, phat)
            _matvec(D, coef, uvec, pw, si, sj, pinned, phat, vv)
            den = _dot(rhat, vv)
            if den == 0.0:
                break
            alpha = rho_new / den
            sv[:] = r
            _axpy(-alpha, vv, sv)         # s = r - alpha v
            it += 1
            if math.sqrt(_dot(sv, sv)) <= target:
                _axpy(alpha, phat, x)
                r[:] = sv
                ok = True
                break
            _precond(inv, sv, shat)
            _matvec(D, coef, uvec, pw, si, sj, pinned, shat, t)
            tt = _dot(t, t)
            if tt == 0.0:
                break
            omega = _dot(t, sv) / tt
            _axpy(alpha, phat, x)
            _axpy(omega, shat, x)
            r[:] = sv
            _axpy(-omega, t, r)           # r = s - omega t
            rho = rho_new
    # the true residual of what is returned
    _matvec(D, coef, uvec, pw, si, sj, pinned, x, ap)
    _sub(b, ap, ap)
    res = math.sqrt(_dot(ap, ap)) / bnorm
    return it, res, ok and res <= 10.0 * rtol


def implicit_system(model, x, v, t, dt, pinned):
    """(rhs, D, (coef, u, pw)) of the implicit step's linear system (see above); rhs is 0 on pins.
    The arrays are scratch buffers of the model, valid until its next implicit step."""
    ext = external(model, t)
    extra = generic_force(model, ext, x, v, t)
    n, s = model.n_nodes, model.n_springs
    rhs = _scratch(model, "rhs", (n, 3))
    D = _scratch(model, "D", (n, 3, 3))
    coef = _scratch(model, "coef", (s, 3))
    uvec = _scratch(model, "uvec", (s, 3))
    pw = _scratch(model, "pw", (s, 3))
    _implicit_assemble(x, v, model.spring_i, model.spring_j, model.rest_length, model.stiffness,
                       model.spring_damping, model.has_spring_damping, dt, model.mass, ext.g, ext.wind, ext.drag,
                       extra, pinned, rhs, D, coef, uvec, pw, _scratch(model, "f", (n, 3)),
                       _scratch(model, "kv", (n, 3)))
    return rhs, D, (coef, uvec, pw)


def implicit_solve(model, rhs, D, G, pinned, start=None, rtol=IMPLICIT_RTOL, maxiter=IMPLICIT_MAXITER):
    """dv (N, 3), iterations, relative residual, converged."""
    coef, uvec, pw = G
    dv = np.zeros((model.n_nodes, 3)) if start is None else np.array(start, dtype=float)
    dv[pinned] = 0.0
    work = tuple(_scratch(model, f"krylov{q}", (model.n_nodes, 3)) for q in range(9))
    inv = _scratch(model, "blockinv", (model.n_nodes, 3, 3))
    it, res, ok = _krylov(D, coef, uvec, pw, model.spring_i, model.spring_j, pinned, rhs, dv,
                          not model.has_spring_damping, float(rtol), int(maxiter), work, inv)
    return dv, int(it), float(res), bool(ok)


def known_terms_only(model) -> bool:
    """Whether every force term is one the compiled implicit step knows (its Jacobian)."""
    from .forces import Drag, Gravity, Wind
    return all(type(f) in (Gravity, Drag, Wind) for f in model.forces)


# ---------------------------------------------------------------------------
# the state check's finiteness scan (plant.model.check_state)
# ---------------------------------------------------------------------------

#: arrays of fewer entries are scanned by numpy (a compiled call costs more than it saves)
FINITE_SCAN_MIN = 4096


@njit(cache=True, inline="always", boundscheck=False, _nrt=False)
def _nonfinite_1d(r):
    """How many entries of a 1-D float array are NaN or infinite (the loop vectorises)."""
    bad = 0
    for j in range(r.shape[0]):
        bad += 0 if r[j] - r[j] == 0.0 else 1
    return bad


@njit(cache=True, boundscheck=False, _nrt=False)
def _count_nonfinite(a):
    """How many entries of a 2-D float array are NaN or infinite, in one pass in memory order
    (a column-major array by columns, any other by rows)."""
    bad = 0
    if a.strides[0] <= a.strides[1]:
        for j in range(a.shape[1]):
            bad += _nonfinite_1d(a[:, j])
    else:
        for i in range(a.shape[0]):
            bad += _nonfinite_1d(a[i])
    return bad


def all_finite(a: np.ndarray) -> bool:
    """Whether every entry of a 2-D float array is finite: numpy's two reductions (min and max
    propagate NaN and cannot overflow), or on the compiled kernels, for arrays of at least
    FINITE_SCAN_MIN entries, one compiled pass (half the memory traffic: at 512x512 the state
    check was a third of a symplectic step). Equal answers (tests/plant/test_kernels.py)."""
    if a.size >= FINITE_SCAN_MIN and a.ndim == 2 and a.dtype == np.float64 and fast():
        return _count_nonfinite(a) == 0
    return math.isfinite(np.minimum.reduce(a, axis=None)) and math.isfinite(np.maximum.reduce(a, axis=None))


# ---------------------------------------------------------------------------
# stencil kernels: a regular grid with uniform springs per offset (model.stencil)
# ---------------------------------------------------------------------------
#
# No spring index arrays, no (S, 3) scratch, one pass per step. Rows are taken in order; each
# spring is computed once, from its i end's row (the offsets point forward: to the same row's
# later columns or to the next two rows), into a ring of spring-force rows: per offset, the last
# three rows of springs, each padded with zero columns. When row r's springs are done, every
# spring touching row r is in the ring (i ends in row r, j ends in rows r-2 .. r), so row r's
# forces are gathered in one pass (_node_sum: per node, the sum over the offsets of its force as
# an i end minus its force as a j end) and the row is integrated at once. (Adding each spring's
# force into two accumulator rows instead, per offset, cost a third of a 128x128 step; with the
# gather a block step is 1.03-1.15x faster, measured side by side.) A thread takes a contiguous
# band of rows [r0, r1) and first replays the springs of rows r0-2 and r0-1 into its own ring: no
# atomics, and a node's forces are summed in the same order whatever the number of threads, so any
# thread count gives the serial result bit for bit.
#
# A block call advances n steps in one compiled call, ping-ponging between the output arrays and
# one scratch array per quantity. f_eff of the explicit steps (m v / dt) is written at the last
# step only. (The controlled step's v' = act(f_eff')/dt could be recomputed from f_eff instead of
# stored: measured, the second curve lookup per component cost more than the bytes it saves.)

STENCIL_GATHER, STENCIL_FORWARD, STENCIL_SYMPLECTIC, STENCIL_OUTSIDE, STENCIL_LINEAR, STENCIL_CURVE = range(6)


@njit(cache=True, inline="always", _nrt=False)
def _columns(a, lo, L):
    """Rows lo .. lo+L-1 of an (N, 3) array as three 1-D views, one per component."""
    return a[lo:lo + L, 0], a[lo:lo + L, 1], a[lo:lo + L, 2]


@njit(cache=True, boundscheck=False, _nrt=False)
def _stencil_row_springs(x, v, pinned, a0, b0, L, k, L0, c, damped, zero_pin, t0, t1, t2):
    """Forces on the i ends of L springs of one offset: i ends a0 .. a0+L-1, j ends b0 .. b0+L-1,
    into t0[:L], t1[:L], t2[:L] (one per component). One loop over contiguous nodes (the compiler
    vectorises it when the state arrays are column-major, (N, 3) order 'F'). Every array is read
    through a slice indexed by the loop counter alone: numba wraps a negative index, and an index
    the compiler cannot prove non-negative (a0 + j) made every load a gather (measured: the loop
    ran at half speed)."""
    xa0, xa1, xa2 = _columns(x, a0, L)
    xb0, xb1, xb2 = _columns(x, b0, L)
    if damped:
        va0, va1, va2 = _columns(v, a0, L)
        vb0, vb1, vb2 = _columns(v, b0, L)
        pa_ = pinned[a0:a0 + L]
        pb_ = pinned[b0:b0 + L]
    for j in range(L):
        dx = xb0[j] - xa0[j]
        dy = xb1[j] - xa1[j]
        dz = xb2[j] - xa2[j]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        inv = 1.0 / length if length > _TINY_LENGTH else 0.0
        ux = dx * inv
        uy = dy * inv
        uz = dz * inv
        mag = k * (length - L0)
        if damped:
            # the explicit steppers move pinned nodes with v = 0; the force and the
            # controlled step read v as given
            pa = zero_pin and pa_[j]
            pb = zero_pin and pb_[j]
            w0 = (0.0 if pb else vb0[j]) - (0.0 if pa else va0[j])
            w1 = (0.0 if pb else vb1[j]) - (0.0 if pa else va1[j])
            w2 = (0.0 if pb else vb2[j]) - (0.0 if pa else va2[j])
            mag += c * (w0 * ux + w1 * uy + w2 * uz)
        t0[j] = mag * ux
        t1[j] = mag * uy
        t2[j] = mag * uz


@njit(cache=True, boundscheck=False, _nrt=False)
def _explicit_row(acc, xa, va, xo, vo, fo, base, cols, mga, wa, drag, m, inv_m, dt, symplectic, write_f):
    """Forward / symplectic Euler of one component of one row (uniform masses, no extra force
    term), with the same arithmetic as the general loop of _stencil_rows, branch-free (pinned
    nodes are computed too and overwritten after): the compiler vectorises it. Returns how many
    of the row's (x', v') are not finite."""
    nonfinite = 0
    xa = xa[base:base + cols]     # slices indexed by the loop counter alone (see _stencil_row_springs)
    va = va[base:base + cols]
    xo = xo[base:base + cols]
    vo = vo[base:base + cols]
    fo = fo[base:base + cols] if write_f else fo
    acc = acc[:cols]
    for j in range(cols):
        v_ = va[j]
        f = acc[j] + (mga - drag * v_ + wa)
        vn = v_ + (f * inv_m) * dt
        xn = xa[j] + (vn if symplectic else v_) * dt
        xo[j] = xn
        vo[j] = vn
        if write_f:
            fo[j] = m * vn / dt
        nonfinite += 0 if (xn - xn == 0.0 and vn - vn == 0.0) else 1
    return nonfinite


@njit(cache=True, inline="always", _nrt=False)
def _moved(xa, xo, vo, j, d, dt, fe):
    """The controlled step's move of component j by d: x' = x + d, v' = d / dt. 1 when x', v' or
    the effective force fe is not finite, else 0."""
    xn = xa[j] + d
    xo[j] = xn
    vn = d / dt
    vo[j] = vn
    return 0 if (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0) else 1


@njit(cache=True, boundscheck=False, _nrt=False, **_NOALIAS)
def _controlled_row(acc, xa, va, fa, xo, vo, fo, base, cols, mga, wa, drag, dt, curve, gain, in_scale, out_scale,
                    u_lo, u_hi, clip_error, no_fire, tab, bucket, dead, utab, x_first, inv_h, nb, last, ybuf):
    """The controlled step (linear, or the control curve when ``curve``) of one component of one
    row (uniform masses, no extra force term), with the same arithmetic as the general loop of
    _stencil_rows and no per-node pin test (pinned nodes are computed too and overwritten
    after). Returns (refused inputs, non-finite outputs) of the row."""
    bad = 0
    nonfinite = 0
    xa = xa[base:base + cols]     # slices indexed by the loop counter alone (see _stencil_row_springs)
    va = va[base:base + cols]
    fa = fa[base:base + cols]
    xo = xo[base:base + cols]
    vo = vo[base:base + cols]
    fo = fo[base:base + cols]
    acc = acc[:cols]
    if curve and utab.shape[0] > UNIFORM_HEAD:
        # the control curve's uniform resample, the lookup of _curve_value's with the same float
        # operations (so the same values, bit for bit), in three branch-free loops (selects) that
        # vectorise, which a loop calling the exact lookup does not: the clipped inputs; their
        # lookups, NaN where the exact lookup is needed (a cell the resample does not cover, the
        # floats between an end node and the universe's end); the step. Then those few components
        # again with the exact lookup. (Measured on one 512-column row in L1: the inputs and the
        # lookups in one loop took 1.3x as long as in two; the lookups and the step in one loop
        # were not vectorised.)
        ncell = utab.shape[0] - UNIFORM_HEAD
        inv_w = utab[0, 0]
        x_hi = utab[0, 1]
        lo_node = utab[1, 0]
        lo_value = utab[1, 1]
        hi_node = utab[2, 0]
        hi_value = utab[2, 1]
        cell_value = utab[UNIFORM_HEAD:, 0]
        cell_rise = utab[UNIFORM_HEAD:, 1]
        yb = ybuf[:cols]
        for j in range(cols):
            f = acc[j] + (mga - drag * va[j] + wa)
            fe = fa[j] + f
            fo[j] = fe
            z = in_scale * fe
            bad += 1 if (z != z or (clip_error and (z < u_lo or z > u_hi))) else 0
            yb[j] = _clipped(z, u_lo, u_hi)
        for j in range(cols):
            zc = yb[j]
            inside = zc > x_first and zc < x_hi
            t = (zc - x_first) * inv_w if inside else 0.0
            k = int(t)
            k = ncell - 1 if k >= ncell else (0 if k < 0 else k)
            y = cell_value[k] + cell_rise[k] * (t - k)
            if not inside:
                y = hi_value if zc >= hi_node else (lo_value if zc <= lo_node else math.nan)
            yb[j] = y
        nexact = 0
        for j in range(cols):
            y = yb[j]
            nexact += 1 if y != y else 0
            nonfinite += _moved(xa, xo, vo, j, out_scale * y, dt, fo[j])
        if nexact:
            for j in range(cols):
                if yb[j] != yb[j]:
                    y = _curve_exact(_clipped(in_scale * fo[j], u_lo, u_hi), tab, bucket, dead, no_fire, x_first,
                                     inv_h, nb, last)
                    yb[j] = y
                    nonfinite += _moved(xa, xo, vo, j, out_scale * y, dt, fo[j]) - 1
        return bad, nonfinite
    if not curve:
        # the linear controller: its own loop (a loop holding the exact lookup is not vectorised)
        for j in range(cols):
            f = acc[j] + (mga - drag * va[j] + wa)
            fe = fa[j] + f
            fo[j] = fe
            nonfinite += _moved(xa, xo, vo, j, gain * fe, dt, fe)
        return bad, nonfinite
    # the curve with no uniform resample: the exact lookup for every component
    for j in range(cols):
        f = acc[j] + (mga - drag * va[j] + wa)
        fe = fa[j] + f
        fo[j] = fe
        z = in_scale * fe
        if z != z or (clip_error and (z < u_lo or z > u_hi)):
            bad += 1
        d = out_scale * _curve_value(_clipped(z, u_lo, u_hi), tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last)
        nonfinite += _moved(xa, xo, vo, j, d, dt, fe)
    return bad, nonfinite


#: columns of zeros on each side of a row of spring forces (the largest column offset): a node's
#: j-end force is read at its column minus the offset's, with no test for the row's ends
STENCIL_PAD = 2
#: slots of the spring-force ring, one per offset of model.STENCIL_OFFSETS (a model's own offsets
#: take the first slots; the others stay zero)
STENCIL_SLOTS = 6


@njit(cache=True, boundscheck=False, _nrt=False, **_NOALIAS)
def _node_sum(out, i0, i1, i2, i3, i4, i5, j0, j1, j2, j3, j4, j5, n):
    """out[:n] = the sum over the six offsets of (force at the node as a spring's i end) - (force
    at it as a j end): twelve row slices read in one loop and one store, branch-free (the force
    rows are zero where no spring is). Written in place of adding each spring's force into two
    accumulator rows, which read and wrote the accumulators once per offset (measured: a third
    of a step at 128x128). The array arguments never overlap out (noalias: it vectorises)."""
    o = out[:n]
    for c in range(n):
        o[c] = (((i0[c] - j0[c]) + (i1[c] - j1[c])) + ((i2[c] - j2[c]) + (i3[c] - j3[c]))) + \
               ((i4[c] - j4[c]) + (i5[c] - j5[c]))


@njit(cache=True, inline="always", _nrt=False)
def _row_force(frows, slots, a, cols, r, acc):
    """acc[a, :cols] = the spring forces on row r's nodes, component a, from the force ring
    (frows[q, ring row, component, PAD + column]: ring row r % 3 of slot q holds the springs of
    offset slots[q] whose i end is in row r; a slot of no offset is zero, at offset (0, 0))."""
    P = STENCIL_PAD
    o = r % 3
    return _node_sum(acc[a], frows[0, o, a, P:P + cols], frows[1, o, a, P:P + cols], frows[2, o, a, P:P + cols],
                     frows[3, o, a, P:P + cols], frows[4, o, a, P:P + cols], frows[5, o, a, P:P + cols],
                     frows[0, (r - slots[0, 0]) % 3, a, P - slots[0, 1]:P - slots[0, 1] + cols],
                     frows[1, (r - slots[1, 0]) % 3, a, P - slots[1, 1]:P - slots[1, 1] + cols],
                     frows[2, (r - slots[2, 0]) % 3, a, P - slots[2, 1]:P - slots[2, 1] + cols],
                     frows[3, (r - slots[3, 0]) % 3, a, P - slots[3, 1]:P - slots[3, 1] + cols],
                     frows[4, (r - slots[4, 0]) % 3, a, P - slots[4, 1]:P - slots[4, 1] + cols],
                     frows[5, (r - slots[5, 0]) % 3, a, P - slots[5, 1]:P - slots[5, 1] + cols], cols)


@njit(cache=True, boundscheck=False, _nrt=False)
def _stencil_rows(r0, r1, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f,
                  cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, prm, tab, bucket, dead, utab, frows, tmp):
    """One step of rows [r0, r1) (see above). Returns (refused controller inputs, non-finite outputs,
    non-finite inputs counted in the rows: prm[15] says which, see _stencil_block: entries of x and
    v for SCAN_ALL, and of feff, when it has a row per node, for SCAN_ALL and SCAN_FEFF).
    write_v / write_f: whether v_out / feff_out are written (explicit modes)."""
    rows = x.shape[0] // cols
    g0, g1, g2, w0, w1, w2, drag, dt = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7]
    gain, in_scale, out_scale, u_lo, u_hi = prm[8], prm[9], prm[10], prm[11], prm[12]
    clip_error = prm[13] != 0.0
    no_fire = prm[14]
    last = tab.shape[0] - 1
    nb = bucket[0]
    x_first = tab[0, 0]
    inv_h = nb / (tab[last, 0] - tab[0, 0]) if last > 0 else 0.0
    uniform = m_uniform == m_uniform
    has_extra = extra.shape[0] > 0
    nf = kk.shape[0]          # the model's offsets: offs[:nf] (offs has STENCIL_SLOTS rows, the rest (0, 0))
    zero_pin = mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC
    bad = 0
    nonfinite = 0
    nonfinite_in = 0
    # the block's first step: count the input state's non-finite entries of x and v (SCAN_ALL) and
    # of feff (SCAN_ALL, SCAN_FEFF) while each row is in cache (see _stencil_block)
    scan = prm[15] == SCAN_ALL
    scan_f = prm[15] != SCAN_NONE and feff.shape[0] == x.shape[0]
    frows[:] = 0.0        # the rows above the band's first (none, or replayed below) and the pads: zero
    acc = tmp[:3]
    ybuf = tmp[3]
    start = r0 - 2 if r0 >= 2 else 0
    for r in range(start, r1):
        # -- the springs whose i end is in row r, into ring row r % 3 of their offset's slot
        for q in range(nf):
            di = offs[q, 0]
            dj = offs[q, 1]
            fq = frows[q, r % 3]
            if r + di >= rows:
                fq[:] = 0.0           # no springs of this offset from row r (it held row r - 3's)
                continue
            j0 = -dj if dj < 0 else 0
            j1 = cols - dj if dj > 0 else cols
            L = j1 - j0
            c0 = STENCIL_PAD + j0
            _stencil_row_springs(x, v, pinned, r * cols + j0, (r + di) * cols + dj + j0, L, kk[q], LL[q], cc[q],
                                 damped, zero_pin, fq[0, c0:c0 + L], fq[1, c0:c0 + L], fq[2, c0:c0 + L])
        if r < r0:            # a replayed row of the band above: only its springs are needed here
            continue
        # -- every spring touching row r is in the ring (i ends in row r, j ends in rows r - 2 .. r)
        for a in range(3):
            _row_force(frows, offs, a, cols, r, acc)
        # -- row r is complete: external forces and the step
        base = r * cols
        if scan_f or scan:
            # the input state's NaN / inf, counted while the row is in cache (the steppers' check_state
            # leaves this scan to the kernel)
            for a in range(3):
                if scan:
                    nonfinite_in += _nonfinite_1d(x[base:base + cols, a]) + _nonfinite_1d(v[base:base + cols, a])
                if scan_f:
                    nonfinite_in += _nonfinite_1d(feff[base:base + cols, a])
        if zero_pin and uniform and not has_extra and write_v:
            # forward / symplectic Euler, the common case: one branch-free loop per component,
            # then the row's pinned nodes are set (and their computed values not counted)
            for a in range(3):
                ga = g0 if a == 0 else (g1 if a == 1 else g2)
                wa = w0 if a == 0 else (w1 if a == 1 else w2)
                nonfinite += _explicit_row(acc[a], x[:, a], v[:, a], x_out[:, a], v_out[:, a], feff_out[:, a], base,
                                           cols, m_uniform * ga, wa, drag, m_uniform, 1.0 / m_uniform, dt,
                                           mode == STENCIL_SYMPLECTIC, write_f)
            for j in range(cols):
                n = base + j
                if pinned[n]:
                    for a in range(3):
                        xn = x_out[n, a]
                        vn = v_out[n, a]
                        if not (xn - xn == 0.0 and vn - vn == 0.0):
                            nonfinite -= 1
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
                        if write_f:
                            feff_out[n, a] = 0.0
            continue
        if (mode == STENCIL_LINEAR or mode == STENCIL_CURVE) and uniform and not has_extra and write_v:
            for a in range(3):
                ga = g0 if a == 0 else (g1 if a == 1 else g2)
                wa = w0 if a == 0 else (w1 if a == 1 else w2)
                b_, nf_ = _controlled_row(acc[a], x[:, a], v[:, a], feff[:, a], x_out[:, a], v_out[:, a],
                                          feff_out[:, a], base, cols, m_uniform * ga, wa, drag, dt,
                                          mode == STENCIL_CURVE, gain, in_scale, out_scale, u_lo, u_hi, clip_error,
                                          no_fire, tab, bucket, dead, utab, x_first, inv_h, nb, last, ybuf)
                bad += b_
                nonfinite += nf_
            for j in range(cols):
                n = base + j
                if pinned[n]:
                    for a in range(3):
                        fe = feff_out[n, a]
                        xn = x_out[n, a]
                        vn = v_out[n, a]
                        z = in_scale * fe
                        if mode == STENCIL_CURVE and (z != z or (clip_error and (z < u_lo or z > u_hi))):
                            bad -= 1
                        if not (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0):
                            nonfinite -= 1
                        feff_out[n, a] = 0.0
                        x_out[n, a] = x[n, a]
                        v_out[n, a] = 0.0
            continue
        for a in range(3):
            ga = g0 if a == 0 else (g1 if a == 1 else g2)
            wa = w0 if a == 0 else (w1 if a == 1 else w2)
            for j in range(cols):
                n = base + j
                f = acc[a, j]
                pin = pinned[n]
                if mode != STENCIL_GATHER and pin:
                    feff_out[n, a] = 0.0
                    if mode != STENCIL_OUTSIDE:
                        x_out[n, a] = x[n, a]
                        if write_v:
                            v_out[n, a] = 0.0
                    continue
                m = m_uniform if uniform else mass[n]
                if pin and zero_pin:
                    va = 0.0
                else:
                    va = v[n, a]
                f += m * ga - drag * va + wa
                if has_extra:
                    f += extra[n, a]
                if mode == STENCIL_GATHER:
                    feff_out[n, a] = f
                    continue
                if mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC:
                    vn = va + (f * (1.0 / m)) * dt
                    if mode == STENCIL_SYMPLECTIC:
                        xn = x[n, a] + vn * dt
                    else:
                        xn = x[n, a] + va * dt
                    x_out[n, a] = xn
                    if write_v:
                        v_out[n, a] = vn
                    if write_f:
                        feff_out[n, a] = m * vn / dt
                    if not (xn - xn == 0.0 and vn - vn == 0.0):
                        nonfinite += 1
                    continue
                fe = feff[n, a] + f
                feff_out[n, a] = fe
                if mode == STENCIL_OUTSIDE:
                    continue
                if mode == STENCIL_CURVE:
                    z0 = in_scale * fe
                    if z0 != z0 or (clip_error and (z0 < u_lo or z0 > u_hi)):
                        bad += 1
                # the controller's displacement for fe
                if mode == STENCIL_LINEAR:
                    d = gain * fe
                else:
                    y = _curve_value(_clipped(in_scale * fe, u_lo, u_hi), tab, bucket, dead, utab, no_fire, x_first, inv_h,
                                     nb, last)
                    d = out_scale * y
                xn = x[n, a] + d
                x_out[n, a] = xn
                vn = d / dt
                if write_v:
                    v_out[n, a] = vn
                if not (xn - xn == 0.0 and vn - vn == 0.0 and fe - fe == 0.0):
                    nonfinite += 1
    return bad, nonfinite, nonfinite_in


# (module-level functions, not made by a factory: numba's cache reloads these in a new process)
@njit(cache=True, _nrt=False)
def _stencil_sweep_serial(bands, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f, cols, offs, kk, LL,
              cc, damped, mass, m_uniform, pinned, extra, prm, tab, bucket, dead, utab, rings, tmps, counts):
    nbands = bands.shape[0] - 1
    for t in range(nbands):
        b_, nf_, ni_ = _stencil_rows(bands[t], bands[t + 1], mode, x, v, feff, x_out, v_out, feff_out,
                                write_v, write_f, cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned,
                                extra, prm, tab, bucket, dead, utab, rings[t], tmps[t])
        counts[t, 0] = b_
        counts[t, 1] = nf_
        counts[t, 2] = ni_
    bad = 0
    nonfinite = 0
    nonfinite_in = 0
    for t in range(nbands):
        bad += counts[t, 0]
        nonfinite += counts[t, 1]
        nonfinite_in += counts[t, 2]
    return bad, nonfinite, nonfinite_in


@njit(cache=True, parallel=True)
def _stencil_sweep_parallel(bands, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f, cols, offs, kk, LL,
              cc, damped, mass, m_uniform, pinned, extra, prm, tab, bucket, dead, utab, rings, tmps, counts):
    nbands = bands.shape[0] - 1
    for t in prange(nbands):
        b_, nf_, ni_ = _stencil_rows(bands[t], bands[t + 1], mode, x, v, feff, x_out, v_out, feff_out,
                                write_v, write_f, cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned,
                                extra, prm, tab, bucket, dead, utab, rings[t], tmps[t])
        counts[t, 0] = b_
        counts[t, 1] = nf_
        counts[t, 2] = ni_
    bad = 0
    nonfinite = 0
    nonfinite_in = 0
    for t in range(nbands):
        bad += counts[t, 0]
        nonfinite += counts[t, 1]
        nonfinite_in += counts[t, 2]
    return bad, nonfinite, nonfinite_in


@njit(cache=True, _nrt=False)
def _stencil_sweep(par, bands, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f, cols, offs, kk,
                   LL, cc, damped, mass, m_uniform, pinned, extra, prm, tab, bucket, dead, utab, rings, tmps, counts):
    if par:
        return _stencil_sweep_parallel(bands, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f,
                                       cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, prm, tab,
                                       bucket, dead, utab, rings, tmps, counts)
    return _stencil_sweep_serial(bands, mode, x, v, feff, x_out, v_out, feff_out, write_v, write_f,
                                 cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, prm, tab,
                                 bucket, dead, utab, rings, tmps, counts)


#: the first step's scan of the input state (prm[15] of _stencil_rows)
SCAN_NONE, SCAN_ALL, SCAN_FEFF = 0.0, 1.0, 2.0


@njit(cache=True, boundscheck=False, _nrt=False)
def _pinned_nonfinite(x, v, feff, pinned):
    """Whether a pinned node has a NaN or infinite entry of x, v or (when it has a row per node) feff."""
    with_f = feff.shape[0] == x.shape[0]
    for n in range(pinned.shape[0]):
        if pinned[n]:
            for a in range(3):
                if not (x[n, a] - x[n, a] == 0.0 and v[n, a] - v[n, a] == 0.0):
                    return True
                if with_f and not feff[n, a] - feff[n, a] == 0.0:
                    return True
    return False


@njit(cache=True, _nrt=False)
def _stencil_block(par, nsteps, bands, mode, x, v, feff, x_out, v_out, feff_out, x_s, v_s, f_s, cols, offs, kk, LL,
                   cc, damped, mass, m_uniform, pinned, extra, prm, winds, tab, bucket, dead, utab, rings, tmps, counts):
    """nsteps steps from (x, v, feff) into (x_out, v_out, feff_out) (x_s, v_s, f_s: scratch of the
    same shapes), threads over row bands when ``par``. Returns (steps done, refused inputs,
    non-finite outputs, non-finite entries of the input state): it stops after the first step that
    refuses a controller input or makes a non-finite value, or after the first when its input
    state has one (the caller raises check_state's error)."""
    controlled = mode == STENCIL_LINEAR or mode == STENCIL_CURVE
    explicit = mode == STENCIL_FORWARD or mode == STENCIL_SYMPLECTIC
    stepping = controlled or explicit
    # the input state's scan (first step). A stepping mode counts every free node's non-finite x, v
    # and (controlled) feff among its non-finite outputs: x' and v' are sums with them (0 * inf is
    # NaN, so a drag of 0 passes v's on too), and the controlled step tests feff' = feff + f. Only
    # the explicit modes' feff (given, not read) is scanned in the rows; a pinned node's entries
    # are looked at here; and only when the first step makes a non-finite value, refuses an input
    # or finds a pinned node's entry is the whole input counted, in a pass of its own (measured at
    # 512x512, one step per call, paired medians: leaving x and v out of the rows' scan made a
    # symplectic step 1.09x faster; leaving feff out too would have given another 1.09x). The
    # controller-outside mode counts no outputs: it scans everything in the rows; the force
    # gather's count is not read.
    if explicit:
        first_scan = SCAN_FEFF
    elif mode == STENCIL_OUTSIDE:
        first_scan = SCAN_ALL
    else:
        first_scan = SCAN_NONE
    p = prm                 # (a fresh array of each call: its wind entries are set per step)
    for s in range(nsteps):
        w = winds[s] if winds.shape[0] > 1 else winds[0]
        p[3] = w[0]
        p[4] = w[1]
        p[5] = w[2]
        lastone = s == nsteps - 1
        p[15] = first_scan if s == 0 else SCAN_NONE
        to_out = (nsteps - 1 - s) % 2 == 0
        write_v = True
        write_f = lastone or controlled
        if s == 0:
            if to_out:
                bad, nf, nin = _stencil_sweep(par, bands, mode, x, v, feff, x_out, v_out, feff_out, write_v,
                                         write_f, cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, p,
                                         tab, bucket, dead, utab, rings, tmps, counts)
            else:
                bad, nf, nin = _stencil_sweep(par, bands, mode, x, v, feff, x_s, v_s, f_s, write_v, write_f,
                                         cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, p, tab,
                                         bucket, dead, utab, rings, tmps, counts)
        elif to_out:
            bad, nf, nin = _stencil_sweep(par, bands, mode, x_s, v_s, f_s, x_out, v_out, feff_out, write_v,
                                     write_f, cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, p, tab,
                                     bucket, dead, utab, rings, tmps, counts)
        else:
            bad, nf, nin = _stencil_sweep(par, bands, mode, x_out, v_out, feff_out, x_s, v_s, f_s, write_v,
                                     write_f, cols, offs, kk, LL, cc, damped, mass, m_uniform, pinned, extra, p, tab,
                                     bucket, dead, utab, rings, tmps, counts)
        if s == 0 and stepping and (nf or bad or nin or _pinned_nonfinite(x, v, feff, pinned)):
            nin = _count_nonfinite(x) + _count_nonfinite(v) + (_count_nonfinite(feff) if feff.shape[0] == x.shape[0]
                                                                else 0)
        if s == 0 and nin:
            return 1, bad, nf, nin
        if bad or nf:
            return s + 1, bad, nf, 0
    return nsteps, 0, 0, 0




#: placeholder for an array a kernel call does not touch: (2, 3) so that it is column-major only
#: (a (0, 3) array is also row-major, which numba would type, and compile, apart)
_EMPTY_F = np.zeros((2, 3), order="F")


def _f(a):
    """a as a column-major float array (the stencil kernels' layout: each component contiguous)."""
    if a.shape[0] == 0:
        return _EMPTY_F
    return np.asfortranarray(a, dtype=float)


def _scratch_f(model, key, n):
    a = _scratch(model, key, (3, n))
    return a.T            # (n, 3), column-major


def _stencil_setup(model):
    """What every stencil call needs besides its arrays: (threads, row bands, force rings, row
    buffers, per-band counts), the buffers reused from call to call."""
    nthr = _stencil_threads(model)
    bands = _bands(model, nthr)
    rings, tmps = _stencil_buffers(model, len(bands) - 1)
    counts = _per_model(model, ("counts", len(bands)), lambda: np.zeros((len(bands) - 1, 3), dtype=np.int64))
    return nthr, bands, rings, tmps, counts


def _stencil_buffers(model, nbands):
    """Per band: the ring of spring-force rows (slot per offset, three rows, three components,
    padded columns) and the row accumulators (three) with the curve's buffer (one)."""
    cols = model.stencil.cols
    return (_scratch(model, f"stencil_frows{nbands}", (nbands, STENCIL_SLOTS, 3, 3, cols + 2 * STENCIL_PAD)),
            _scratch(model, f"stencil_tmp{nbands}", (nbands, 4, cols)))


def _per_model(model, key, build):
    """A small constant of the model's stencil calls (bands, a writable pin mask), built once
    per model and thread (as _scratch): the per-call path of a single step then allocates
    only the new state."""
    per = _model_store(model)
    a = per.get(key)
    if a is None:
        a = per[key] = build()
    return a


def _bands(model, threads: int) -> np.ndarray:
    rows = model.stencil.rows
    nb = max(1, min(int(threads), rows))
    return _per_model(model, ("bands", nb), lambda: np.linspace(0, rows, nb + 1).round().astype(np.int64))


def _pin_flags(model, pinned) -> np.ndarray:
    """pinned as a writable bool array (one compiled version, not one for read-only masks too);
    the model's constant mask (no pin ever released) is copied once, any other per call."""
    N = model.n_nodes
    if pinned.shape[0] != N:
        return _per_model(model, "no_pins", lambda: np.zeros(N, dtype=bool))
    if pinned is model._pins_forever:
        return _per_model(model, "pins_forever", lambda: np.array(pinned, dtype=bool))
    return np.array(pinned, dtype=bool)


def _slots(model) -> np.ndarray:
    """The model's stencil offsets padded to STENCIL_SLOTS rows with (0, 0) (the kernels step the
    first len(stiffness) of them; the rest name force rows that stay zero)."""
    def build():
        offs = model.stencil.offsets
        out = np.zeros((STENCIL_SLOTS, 2), dtype=np.int64)
        out[:len(offs)] = offs
        return out
    return _per_model(model, "stencil_slots", build)


def _stencil_threads(model) -> int:
    return _nb.get_num_threads() if _parallel(model) else 1


def stencil_steps(model, mode, x, v, feff, t, dt, pinned, n=1, gain=0.0, curve=None, winds=None, extra=_EMPTY,
                  outputs=True, ext=None):
    """n steps (mode STENCIL_*) of a model with ``model.stencil`` in one compiled call:
    (x', v', f_eff', steps done, refused, non-finite). ``winds``: (n, 3) wind force per step or
    None (the wind at ``t`` for every step); ``extra``: (N, 3) forces of terms the kernels do not
    know (single steps only). Stops after the first step that refuses a controller input or
    makes a non-finite value."""
    st = model.stencil
    N = model.n_nodes
    if ext is None:
        ext = external(model, t)
    if winds is None:
        winds = ext.wind.reshape(1, 3)
    x, v, feff = _f(x), _f(v), _f(feff)
    feff_out = np.empty((N, 3), order="F")
    x_out = np.empty((N, 3), order="F") if outputs else _EMPTY_F
    v_out = np.empty((N, 3), order="F") if outputs else _EMPTY_F
    if n > 1:
        x_s = _scratch_f(model, "stencil_x", N)
        v_s = _scratch_f(model, "stencil_v", N)
        f_s = _scratch_f(model, "stencil_f", N)
    else:
        x_s = v_s = f_s = _EMPTY_F
    prm = np.zeros(16)
    prm[0:3] = ext.g
    prm[6] = ext.drag
    prm[7] = dt
    prm[8] = gain
    if curve is None:
        prm[9:15] = (1.0, 1.0, 0.0, 0.0, 0.0, 0.0)
        tab, bucket, dead, utab = _NO_TAB, _NO_BUCKET, _NO_DEAD, _NO_UTAB
    else:
        prm[9:15] = (curve.input_scale, curve.output_scale, curve.lo, curve.hi, float(curve.clip_error),
                     curve.no_fire)
        tab, bucket, dead, utab = curve.tab, curve.bucket, curve.dead_bounds, curve.utab
    nthr, bands, rings, tmps, counts = _stencil_setup(model)
    pinned = _pin_flags(model, pinned)
    done, bad, nf, nin = _stencil_block(nthr > 1, int(n), bands, int(mode), x, v, feff, x_out, v_out, feff_out, x_s, v_s, f_s, st.cols,
                        _slots(model), st.stiffness, st.rest_length, st.damping, st.damped, model.mass, st.mass,
                        pinned, extra, prm, np.ascontiguousarray(winds, dtype=float), tab, bucket, dead, utab, rings,
                        tmps, counts)
    if nin:
        # the input state has a NaN or inf: check_state's own error (the steppers leave this scan to
        # the kernel: see _stencil_block; feff when it is given, as the explicit steppers give it
        # though they do not read it)
        from .model import check_finite
        for name, a in (("x", x), ("v", v), ("f_eff", feff)):
            if a.shape[0] == N:
                check_finite(name, a)
        raise AssertionError(f"the stencil kernel counted {nin} non-finite input entries; numpy finds none")
    return x_out, v_out, feff_out, int(done), int(bad), int(nf)


def _stencil_gather(model, x, v, ext, extra):
    st = model.stencil
    N = model.n_nodes
    prm = np.zeros(16)
    prm[0:3] = ext.g
    prm[3:6] = ext.wind
    prm[6] = ext.drag
    prm[7] = 1.0
    prm[9:11] = 1.0
    x, v = _f(x), _f(v)
    out = np.empty((N, 3), order="F")
    nthr, bands, rings, tmps, counts = _stencil_setup(model)
    _stencil_block(nthr > 1, 1, bands, STENCIL_GATHER, x, v, _EMPTY_F, _EMPTY_F, _EMPTY_F, out, _EMPTY_F, _EMPTY_F,
                   _EMPTY_F, st.cols, _slots(model), st.stiffness, st.rest_length, st.damping, st.damped, model.mass,
                   st.mass, _pin_flags(model, _NO_PINS), extra, prm, prm[3:6].reshape(1, 3).copy(), _NO_TAB, _NO_BUCKET,
                   _NO_DEAD, _NO_UTAB, rings, tmps, counts)
    return out



@njit(cache=True)
def _spring_lengths(x, si, sj, out):
    for s in range(si.shape[0]):
        i = si[s]
        j = sj[s]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        out[s] = math.sqrt(dx * dx + dy * dy + dz * dz)


def spring_lengths(model, x):
    """As forces.spring_lengths: (S,) lengths, no (S, 3) temporaries."""
    x = _f(x) if model.stencil is not None else _c(x)
    out = np.empty(model.n_springs)
    _spring_lengths(x, model.spring_i, model.spring_j, out)
    return out
