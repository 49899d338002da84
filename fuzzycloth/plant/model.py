"""Static cloth model and per-step state (Warp style).

:class:`ClothModel` is frozen: topology, rest geometry, masses, spring
parameters, pins and the declared force terms.  :class:`ClothState` holds what
changes each step (positions, velocities, the paper's effective force, time).
Steppers are pure functions ``(model, state, dt) -> new state``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence

import numpy as np

from .topology import KNOWN_FAMILIES, FamilyLike, check_grid_size, family_specs, grid_edges

if TYPE_CHECKING:
    import networkx as nx       # imported by ClothModel.graph only: a run never builds a graph

__all__ = [
    "Pin",
    "ClothModel",
    "ClothState",
    "SolveStats",
    "build_cloth",
    "from_graph",
    "initial_state",
    "check_dt",
    "GridStencil",
    "detect_stencil",
]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Pin:
    """Node ``node`` is held fixed while ``t < release_time`` (inf = forever)."""

    node: int
    release_time: float = math.inf

    def __post_init__(self) -> None:
        if isinstance(self.node, bool) or not isinstance(self.node, numbers.Integral):
            raise ValueError(f"pin node must be an integer node id, got {self.node!r}")
        if self.node < 0:
            raise ValueError(f"pin node must be >= 0, got {self.node!r}")
        r = self.release_time
        if isinstance(r, bool) or not isinstance(r, numbers.Real) or math.isnan(r):
            raise ValueError(f"pin release_time must be a number, got {r!r}")
        if r < 0:
            raise ValueError(f"pin release_time must be >= 0, got {r!r}")
        object.__setattr__(self, "node", int(self.node))
        object.__setattr__(self, "release_time", float(r))


def _as_pin(p: Any) -> Pin:
    if isinstance(p, Pin):
        return p
    if isinstance(p, numbers.Integral) and not isinstance(p, bool):
        return Pin(int(p))
    if isinstance(p, (tuple, list)) and len(p) == 2:
        return Pin(p[0], p[1])
    raise ValueError(f"a pin must be a Pin, a node id or (node, release_time), got {p!r}")


#: the spring offsets (d_row, d_col) from a spring's i end to its j end that the stencil kernels
#: step (structural (0,1) (1,0); shear (1,1) (1,-1); bend (0,2) (2,0)); a row reaches <= 2 rows on
STENCIL_OFFSETS = ((0, 1), (1, 0), (1, 1), (1, -1), (0, 2), (2, 0))
#: rest lengths of one offset count as uniform when their spread is within this many units of
#: rounding of the rest geometry (eps times the largest rest coordinate or the length, whichever
#: is larger): lengths computed from positions differ from spring to spring by that rounding
STENCIL_LENGTH_ULPS = 64


@dataclass(frozen=True, eq=False)
class GridStencil:
    """What the stencil kernels need of a model whose springs are a regular grid (detected from
    the model's own arrays by :func:`detect_stencil`, never from a label): per offset class
    ``offsets[q] = (d_row, d_col)``, every grid position that has both ends inside the grid has
    exactly one spring of that offset, all with stiffness ``stiffness[q]``, damping ``damping[q]``
    and rest length ``rest_length[q]`` (the class's mean; the spread is within
    STENCIL_LENGTH_ULPS of the rest geometry's rounding), and there is no other spring.
    ``mass``: the one mass of every node, or NaN when masses differ (the kernels then read
    ``model.mass``)."""

    rows: int
    cols: int
    offsets: np.ndarray          # (F, 2) int64
    stiffness: np.ndarray        # (F,)
    damping: np.ndarray          # (F,)
    rest_length: np.ndarray      # (F,)
    mass: float

    @cached_property
    def damped(self) -> bool:
        return bool(np.any(self.damping != 0.0))


def detect_stencil(shape, mass, si, sj, L0, k, c, x0=None) -> Optional[GridStencil]:
    """The model's :class:`GridStencil`, or None when its springs are not a full regular grid of
    the STENCIL_OFFSETS with uniform parameters per offset (a torn cloth, springs of mixed
    stiffness within an offset, a spring joining far nodes: the general spring-list kernels)."""
    rows, cols = shape
    s = len(si)
    if s == 0:
        return None
    # one (S,) difference of node ids, then per offset its springs' columns only: a few MB of
    # temporaries at the 1,000,000-node limit, not (S,) arrays of rows and columns
    diff = sj - si
    assigned = 0
    members = []
    for q, (a, b) in enumerate(STENCIL_OFFSETS):
        sel = np.flatnonzero(diff == a * cols + b)
        if sel.size:
            c_i = si[sel] % cols
            sel = sel[(si[sel] + a * cols + b) % cols - c_i == b]      # not a wrap to another row
        members.append(sel)
        assigned += sel.size
    del diff
    if assigned != s:
        return None
    coord = float(np.max(np.abs(x0))) if x0 is not None and x0.size else 0.0
    offs, ks, cs, ls = [], [], [], []
    for q, (a, b) in enumerate(STENCIL_OFFSETS):
        sel = members[q]
        if sel.size == 0:
            continue
        full = max(0, rows - a) * max(0, cols - abs(b))
        if sel.size != full or np.unique(si[sel]).size != full:
            return None
        kq, cq, lq = k[sel], c[sel], L0[sel]
        if np.any(kq != kq[0]) or np.any(cq != cq[0]):
            return None
        mean = float(np.mean(lq))
        scale = max(mean, coord)
        if float(lq.max() - lq.min()) > STENCIL_LENGTH_ULPS * np.finfo(float).eps * scale:
            return None
        offs.append((a, b))
        ks.append(float(kq[0]))
        cs.append(float(cq[0]))
        ls.append(mean)
    m = float(mass[0]) if np.all(mass == mass[0]) else math.nan
    return GridStencil(int(rows), int(cols), _readonly(np.array(offs, dtype=np.int64).reshape(-1, 2)),
                       _readonly(np.array(ks)), _readonly(np.array(cs)), _readonly(np.array(ls)), m)


@dataclass(frozen=True, eq=False)
class ClothModel:
    """Everything about the cloth that does not change during a simulation.

    Arrays are read-only.  ``spring_i < spring_j``; the force on node ``i`` of a
    spring is ``k (|d| - L0) u + c ((v_j - v_i).u) u`` with ``d = x_j - x_i``,
    ``u = d/|d|``; node ``j`` gets the opposite.
    """

    shape: tuple[int, int]
    rest_positions: np.ndarray
    mass: np.ndarray
    spring_i: np.ndarray
    spring_j: np.ndarray
    rest_length: np.ndarray
    stiffness: np.ndarray
    spring_damping: np.ndarray
    spring_family: np.ndarray
    family_names: tuple[str, ...]
    pins: tuple[Pin, ...]
    forces: tuple[Any, ...]
    #: the networkx graph the model was frozen from (from_graph), or None (build_cloth);
    #: :attr:`graph` builds one from the arrays on first use when there is none
    source_graph: Optional[nx.Graph] = field(default=None, repr=False)
    #: the regular-grid description the stencil kernels step (:class:`GridStencil`), or None for
    #: any other topology (the general spring list); set by __post_init__ from the arrays above
    stencil: Optional[GridStencil] = field(default=None, init=False, repr=False)

    # -- derived, cheap ------------------------------------------------------
    def __post_init__(self) -> None:
        nodes = np.array([p.node for p in self.pins], dtype=np.int64)
        release = np.array([p.release_time for p in self.pins], dtype=float)
        object.__setattr__(self, "_pin_nodes", _readonly(nodes))
        object.__setattr__(self, "_pin_release", _readonly(release))
        # detected when the model is frozen, from its own arrays (no flag is trusted)
        object.__setattr__(self, "stencil", detect_stencil(self.shape, self.mass, self.spring_i, self.spring_j,
                                                           self.rest_length, self.stiffness, self.spring_damping,
                                                           self.rest_positions))

    @property
    def n_nodes(self) -> int:
        return int(self.mass.shape[0])

    @property
    def n_springs(self) -> int:
        return int(self.spring_i.shape[0])

    @property
    def n_dofs(self) -> int:
        return 3 * self.n_nodes

    def node(self, i: int, j: int) -> int:
        rows, cols = self.shape
        if not (0 <= i < rows and 0 <= j < cols):
            raise ValueError(f"node ({i}, {j}) is outside the {rows} x {cols} grid")
        return int(i) * cols + int(j)

    def pinned_mask(self, t: float) -> np.ndarray:
        """(N,) bool: nodes held at time ``t`` (pins whose release_time > t)."""
        mask = np.zeros(self.n_nodes, dtype=bool)
        if self._pin_nodes.size:
            mask[self._pin_nodes[self._pin_release > t]] = True
        return mask

    def _pinned(self, t: float) -> np.ndarray:
        """pinned_mask(t), read-only and shared between calls when no pin is ever released
        (the steppers' fast path; pinned_mask gives a fresh array)."""
        if self._pins_forever is not None:
            return self._pins_forever
        return self.pinned_mask(t)

    @cached_property
    def _pins_forever(self):
        if np.isfinite(self._pin_release).any():
            return None
        return _readonly(self.pinned_mask(0.0))

    @property
    def release_times(self) -> tuple[float, ...]:
        """Sorted finite pin release times."""
        r = self._pin_release[np.isfinite(self._pin_release)]
        return tuple(float(x) for x in np.unique(r))

    def family_mask(self, name: str) -> np.ndarray:
        """(S,) bool: springs of family ``name`` (all False if not built)."""
        if name not in self.family_names:
            return np.zeros(self.n_springs, dtype=bool)
        return self.spring_family == self.family_names.index(name)

    def family_count(self, name: str) -> int:
        return int(np.count_nonzero(self.family_mask(name)))

    def force_terms(self, kind: type) -> tuple:
        """The declared force terms that are instances of ``kind``."""
        return tuple(f for f in self.forces if isinstance(f, kind))

    # -- derived, computed on first use only --------------------------------
    @cached_property
    def graph(self) -> nx.Graph:
        """The spring graph (networkx): the one given to from_graph, else built from the
        arrays on first use (nodes with ``index``, edges with family/stiffness/damping/
        rest_length), since nothing in a simulation needs it."""
        if self.source_graph is not None:
            return self.source_graph
        import networkx as nx
        rows, cols = self.shape
        g = nx.Graph(shape=(rows, cols), families=self.family_names)
        g.add_nodes_from((k, {"index": divmod(k, cols)}) for k in range(self.n_nodes))
        names = self.family_names
        g.add_edges_from(
            (int(a), int(b), {"family": names[f], "stiffness": float(k), "damping": float(c),
                              "rest_length": float(L)})
            for a, b, f, k, c, L in zip(self.spring_i, self.spring_j, self.spring_family,
                                        self.stiffness, self.spring_damping, self.rest_length))
        return g

    @cached_property
    def has_spring_damping(self) -> bool:
        return bool(np.any(self.spring_damping != 0.0))

    @cached_property
    def inv_mass(self) -> np.ndarray:
        return _readonly(1.0 / self.mass)

    @cached_property
    def mass_dofs(self) -> np.ndarray:
        """(3N,) mass per degree of freedom (x, y, z of node 0, then node 1, ...)."""
        return _readonly(np.repeat(self.mass, 3))

    @cached_property
    def _spring_scatter_index(self) -> np.ndarray:
        # node index for bincount-based scatter of spring forces: first the
        # i ends (force +f), then the j ends (force -f).
        return _readonly(np.concatenate([self.spring_i, self.spring_j]))

    @cached_property
    def _jacobian_pattern(self):
        """CSR sparsity pattern of the spring Jacobian and the map from the
        (S, 4, 3, 3) block entries onto it; built once, on first use."""
        i, j = self.spring_i, self.spring_j
        # blocks in the order (i,i), (i,j), (j,i), (j,j)
        br = np.stack([i, i, j, j], axis=1)  # (S, 4)
        bc = np.stack([i, j, i, j], axis=1)
        a = np.arange(3)
        shape4 = br.shape + (3, 3)
        rows = np.broadcast_to(3 * br[:, :, None, None] + a[None, None, :, None], shape4)
        cols = np.broadcast_to(3 * bc[:, :, None, None] + a[None, None, None, :], shape4)
        n = self.n_dofs
        key = rows.ravel().astype(np.int64) * n + cols.ravel().astype(np.int64)
        uniq, inverse = np.unique(key, return_inverse=True)
        r_u = uniq // n
        c_u = uniq % n
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(r_u, minlength=n), out=indptr[1:])
        return _readonly(inverse.ravel()), _readonly(c_u), _readonly(indptr), int(uniq.size)


@dataclass(frozen=True, eq=False)
class ClothState:
    """What changes each step.

    x, v:  (N, 3) positions and velocities.
    f_eff: (N, 3) the paper's "effective force" (Eq. 9, running sum of force);
           every stepper sets ``f_eff = mass * v_new / dt`` so that
           ``dx = f_eff dt^2 / m`` (Eq. 10) holds for symplectic Euler.
    t:     time; step: number of steps taken.
    """

    x: np.ndarray
    v: np.ndarray
    f_eff: np.ndarray
    t: float = 0.0
    step: int = 0
    #: implicit Euler only: the velocity change dv of the step that made this state (the
    #: next step's linear solve starts from it), else None
    dv: Optional[np.ndarray] = field(default=None, repr=False)
    #: implicit Euler only: how the step's linear system was solved (:class:`SolveStats`)
    solve: Optional["SolveStats"] = None


@dataclass(frozen=True)
class SolveStats:
    """How one implicit step's linear system was solved.

    solver:     "cg" / "bicgstab" (block-Jacobi preconditioned, warm-started), "splu",
                or "cg->splu" when the Krylov solve did not converge and LU took over;
                "diagonal" when the matrix was the mass matrix.
    iterations: Krylov iterations (0 for splu / diagonal).
    residual:   ||b - A dv|| / ||b|| of the returned dv on the free DOFs (0 when b = 0).
    """

    solver: str
    iterations: int = 0
    residual: float = 0.0

    @property
    def method(self) -> str:
        """The old spelling of `solver` ("method" names an integration method)."""
        return self.solver


# ---------------------------------------------------------------------------
# builders
# ---------------------------------------------------------------------------


MAX_DT = 1e6  # seconds: a longer step is no time step (and dt**2 would overflow past ~1e154)


def check_dt(dt) -> float:
    """Validate a step size: a real number with 0 < dt <= MAX_DT (TypeError for a non-number,
    ValueError for NaN, infinity, <= 0 or too large), named `dt` in the message."""
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real):
        raise TypeError(f"dt must be a number, got {type(dt).__name__} {dt!r:.60}")
    dt = float(dt)
    if not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be > 0 and finite, got {dt!r}")
    if dt > MAX_DT:
        raise ValueError(f"dt = {dt:g} s is larger than the largest step accepted ({MAX_DT:g} s)")
    return dt


def _check_vec3(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{what} must be a 3-vector, got {v!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {v!r}")
    return a


def _check_mass(mass, n: int) -> np.ndarray:
    m = np.asarray(mass, dtype=float)
    if m.ndim == 0:
        m = np.full(n, float(m))
    else:
        m = m.reshape(-1) if m.size == n else m
        if m.shape != (n,):
            raise ValueError(f"mass must be a scalar or have {n} entries, got shape {np.shape(mass)}")
        m = m.copy()
    if not np.all(np.isfinite(m)):
        raise ValueError("mass must be finite (got NaN or inf)")
    if np.any(m <= 0):
        raise ValueError(f"mass must be > 0, got {float(m.min())!r}")
    return m


def _check_forces(forces: Iterable[Any]) -> tuple:
    out = tuple(forces)
    for f in out:
        if not callable(getattr(f, "force", None)):
            raise ValueError(f"force term {f!r} has no force(model, x, v, t) method")
    return out


def from_graph(
    graph: nx.Graph,
    positions,
    mass,
    pins: Sequence[Any] = (),
    forces: Iterable[Any] = (),
    *,
    shape: Optional[tuple[int, int]] = None,
) -> ClothModel:
    """Freeze a spring graph into a :class:`ClothModel`.

    ``graph`` nodes must be the integers ``0..N-1``; each edge needs a
    ``stiffness`` attribute and may carry ``damping`` (default 0), ``family``
    (default ``"spring"``) and ``rest_length`` (default: distance in
    ``positions``).  ``positions`` (N, 3) are the rest positions.
    """
    n = graph.number_of_nodes()
    if n < 1:
        raise ValueError("the graph has no nodes")
    if set(graph.nodes) != set(range(n)):
        raise ValueError("graph nodes must be the integers 0..N-1")
    x0 = np.array(positions, dtype=float)
    if x0.shape != (n, 3):
        raise ValueError(f"positions must have shape ({n}, 3), got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("positions must be finite (got NaN or inf)")
    m = _check_mass(mass, n)
    if shape is None:
        shape = tuple(graph.graph.get("shape", (n, 1)))
    rows, cols = check_grid_size(*shape)
    if rows * cols != n:
        raise ValueError(f"shape {shape} does not match {n} nodes")

    edges = list(graph.edges(data=True))
    s = len(edges)
    si = np.empty(s, dtype=np.int64)
    sj = np.empty(s, dtype=np.int64)
    k = np.empty(s)
    c = np.empty(s)
    L0 = np.full(s, np.nan)
    fam_str = []
    for e, (a, b, d) in enumerate(edges):  # build time only
        si[e], sj[e] = min(a, b), max(a, b)
        if "stiffness" not in d:
            raise ValueError(f"spring ({a}, {b}) has no stiffness")
        k[e] = d["stiffness"]
        c[e] = d.get("damping", 0.0)
        if "rest_length" in d:
            L0[e] = d["rest_length"]
        fam_str.append(str(d.get("family", "spring")))
    present = set(fam_str)
    names = tuple(f for f in KNOWN_FAMILIES if f in present) + tuple(
        sorted(present - set(KNOWN_FAMILIES))
    )
    code_of = {name: q for q, name in enumerate(names)}
    fam = np.array([code_of[f] for f in fam_str], dtype=np.int8)
    return _from_arrays(x0, m, (rows, cols), si, sj, k, c, L0, fam, names, pins, forces, graph)


def _from_arrays(x0, m, shape, si, sj, k, c, L0, fam, names, pins, forces, graph=None,
                 presorted=False) -> ClothModel:
    """Validate spring arrays (``si < sj`` per spring; ``L0`` NaN = distance at rest), sort
    them by (family, i, j) (unless ``presorted``: already in that order) and freeze the model."""
    n = x0.shape[0]
    rows, cols = shape
    s = len(si)
    if s:
        if not np.all(np.isfinite(k)) or not np.all(np.isfinite(c)):
            raise ValueError("spring stiffness and damping must be finite (got NaN or inf)")
        if np.any(k < 0):
            raise ValueError(f"spring stiffness must be >= 0, got {float(k.min())!r}")
        if np.any(c < 0):
            raise ValueError(f"spring damping must be >= 0, got {float(c.min())!r}")
        if np.any(si == sj):
            raise ValueError("a spring joins a node to itself")
        missing = np.isnan(L0)
        if missing.any():
            L0 = np.array(L0, dtype=float)
            step = 1 << 16         # in chunks: a few MB of temporaries, not (S, 3) arrays
            for a in range(0, s, step):
                m_ = missing[a:a + step]
                if m_.any():
                    geo = np.linalg.norm(x0[sj[a:a + step]] - x0[si[a:a + step]], axis=1)
                    L0[a:a + step][m_] = geo[m_]
        if not np.all(np.isfinite(L0)) or np.any(L0 <= 0):
            raise ValueError("every spring needs a rest length > 0 (two nodes coincide at rest?)")

    if presorted:
        order = None
    elif not s:
        order = np.zeros(0, dtype=np.int64)
    elif (int(fam.max()) + 1) * n * n < 2**62:
        # one int64 key sorts as lexsort((sj, si, fam)) (keys differ unless a spring is repeated)
        order = np.argsort((fam.astype(np.int64) * n + si) * n + sj, kind="stable")
    else:
        order = np.lexsort((sj, si, fam))

    def take(a):
        return a if order is None else a[order]

    pin_objs = tuple(_as_pin(p) for p in pins)
    seen = set()
    for p in pin_objs:
        if p.node >= n:
            raise ValueError(f"pin node {p.node} is outside the model ({n} nodes)")
        if p.node in seen:
            raise ValueError(f"node {p.node} is pinned twice")
        seen.add(p.node)

    return ClothModel(
        shape=(rows, cols),
        rest_positions=_readonly(x0),
        mass=_readonly(m),
        spring_i=_readonly(take(si)),
        spring_j=_readonly(take(sj)),
        rest_length=_readonly(take(np.asarray(L0, dtype=float))),
        stiffness=_readonly(take(k)),
        spring_damping=_readonly(take(c)),
        spring_family=_readonly(take(fam)),
        family_names=names,
        pins=pin_objs,
        forces=_check_forces(forces),
        source_graph=graph,
    )


def build_cloth(
    rows: int,
    cols: int,
    spacing: float,
    mass,
    families: Mapping[str, FamilyLike],
    *,
    origin=(0.0, 0.0, 0.0),
    axis_i=(0.0, -1.0, 0.0),
    axis_j=(1.0, 0.0, 0.0),
    pins: Sequence[Any] = (),
    forces: Iterable[Any] = (),
) -> ClothModel:
    """Rectangular cloth: node (i, j) rests at ``origin + spacing*(i*axis_i + j*axis_j)``.

    ``axis_i``/``axis_j`` are normalised and must not be parallel.  ``mass`` is
    per node (scalar, (N,) or (rows, cols)).  A chain is a ``n x 1`` (or
    ``1 x n``) grid with only ``structural``.  ``pins``: Pin objects, node ids
    or ``(node, release_time)``.  ``forces``: force terms (Gravity, Drag, Wind...).
    """
    rows, cols = check_grid_size(rows, cols)
    if isinstance(spacing, bool) or not isinstance(spacing, numbers.Real):
        raise ValueError(f"spacing must be a number, got {spacing!r}")
    if not math.isfinite(spacing) or spacing <= 0:
        raise ValueError(f"spacing must be > 0 and finite, got {spacing!r}")
    o = _check_vec3(origin, "origin")
    ai = _check_vec3(axis_i, "axis_i")
    aj = _check_vec3(axis_j, "axis_j")
    ni, nj = np.linalg.norm(ai), np.linalg.norm(aj)
    if ni == 0 or nj == 0:
        raise ValueError("axis_i and axis_j must be non-zero vectors")
    ai, aj = ai / ni, aj / nj
    if np.linalg.norm(np.cross(ai, aj)) < 1e-12 and rows > 1 and cols > 1:
        raise ValueError("axis_i and axis_j must not be parallel")
    n = rows * cols
    _check_mass(mass, n)  # fail early, before building the graph

    specs = family_specs(families)
    ii, jj = np.divmod(np.arange(n), cols)
    x0 = o + float(spacing) * (ii[:, None] * ai + jj[:, None] * aj)
    # the same springs as grid_graph(rows, cols, families) gives, built with array operations
    # (family code, name, edges) of the families that have springs on this grid (as from_graph)
    parts = [(name, e) for name in specs if len(e := grid_edges(rows, cols, name))]
    parts = [(q, name, e) for q, (name, e) in enumerate(parts)]
    e = np.concatenate([p[2] for p in parts]) if parts else np.zeros((0, 2), dtype=np.int64)
    fam = np.concatenate([np.full(len(p[2]), p[0], dtype=np.int8) for p in parts]) if parts else np.zeros(0, np.int8)
    si, sj = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    del e
    # sorted here, by the same key as _from_arrays, before the per-spring parameters exist: the
    # build's peak memory is a few (S,) arrays, not two copies of every spring array
    if len(si):
        key = fam.astype(np.int64)
        key *= n
        key += si
        key *= n
        key += sj
        order = np.argsort(key, kind="stable")
        del key
        si, sj, fam = si[order], sj[order], fam[order]
        del order
    k = np.array([specs[p[1]].stiffness for p in parts] or [0.0])[fam]
    c = np.array([specs[p[1]].damping for p in parts] or [0.0])[fam]
    x0 = np.array(x0, dtype=float)
    if not np.all(np.isfinite(x0)):
        raise ValueError("positions must be finite (got NaN or inf)")
    return _from_arrays(x0, _check_mass(mass, n), (rows, cols), si, sj, k, c, np.full(len(si), np.nan),
                        fam, tuple(p[1] for p in parts), pins, forces, presorted=True)


def initial_state(
    model: ClothModel,
    dt_for_f_eff: Optional[float] = None,
    *,
    x=None,
    v=None,
    t: float = 0.0,
) -> ClothState:
    """State at rest positions with zero velocity and zero effective force.

    ``x``/``v`` override positions/velocities.  Pinned nodes (at ``t``) get
    v = 0.  ``f_eff`` is ``mass * v / dt_for_f_eff`` when a step size is given
    (so it matches what the steppers would have produced), otherwise zero.
    """
    n = model.n_nodes
    xs = np.array(model.rest_positions if x is None else x, dtype=float)
    vs = np.zeros((n, 3)) if v is None else np.array(v, dtype=float)
    for name, a in (("x", xs), ("v", vs)):
        if a.shape != (n, 3):
            raise ValueError(f"{name} must have shape ({n}, 3), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite (got NaN or inf)")
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t):
        raise ValueError(f"t must be a finite number, got {t!r}")
    vs[model.pinned_mask(t)] = 0.0
    if dt_for_f_eff is None:
        f_eff = np.zeros((n, 3))
    else:
        f_eff = model.mass[:, None] * vs / check_dt(dt_for_f_eff)
    if model.stencil is not None:
        # column-major (each component contiguous): the layout the stencil kernels read and write
        xs, vs, f_eff = np.asfortranarray(xs), np.asfortranarray(vs), np.asfortranarray(f_eff)
    return ClothState(x=xs, v=vs, f_eff=f_eff, t=float(t), step=0)
