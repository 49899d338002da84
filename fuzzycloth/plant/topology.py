"""Grid topology of the mass-spring cloth (paper, section II, Fig. 1).

A cloth is an ``rows x cols`` grid of mass points.  Node ``(i, j)`` has the
integer id ``k = i * cols + j``.  Springs come in families; only the families
that are declared are built:

* ``structural``: ``[i,j]-[i+1,j]`` and ``[i,j]-[i,j+1]``
* ``shear``:      ``[i,j]-[i+1,j+1]`` and ``[i+1,j]-[i,j+1]``
* ``bend``:       ``[i,j]-[i+2,j]`` and ``[i,j]-[i,j+2]``

:func:`grid_edges` gives a family's springs as an array (vectorised); ``build_cloth``
freezes those straight into the model's flat arrays.  :func:`grid_graph` gives the same
topology as a :class:`networkx.Graph` (for :func:`fuzzycloth.plant.model.from_graph`, or to
inspect it); building it handles edges one by one inside networkx, so the simulation path
never does.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Union

import numpy as np

if TYPE_CHECKING:
    import networkx as nx       # imported by grid_graph only: a run never builds a graph

__all__ = [
    "FamilySpec",
    "KNOWN_FAMILIES",
    "as_family_spec",
    "grid_graph",
    "family_specs",
    "grid_edges",
    "node_id",
]

#: Spring families of the paper, in canonical order (this order fixes the
#: integer family codes of a model).
KNOWN_FAMILIES: tuple[str, ...] = ("structural", "shear", "bend")

# Each family is a list of (start offset, end offset) pairs in (di, dj):
# the spring joins node (i, j) + start to node (i, j) + end, for every (i, j)
# where both ends are inside the grid.
_FAMILY_STENCILS: dict[str, tuple[tuple[tuple[int, int], tuple[int, int]], ...]] = {
    "structural": (((0, 0), (1, 0)), ((0, 0), (0, 1))),
    "shear": (((0, 0), (1, 1)), ((1, 0), (0, 1))),
    "bend": (((0, 0), (2, 0)), ((0, 0), (0, 2))),
}


def _finite_real(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{what} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class FamilySpec:
    """Parameters shared by every spring of one family.

    stiffness: spring constant ``k`` (N/m), ``>= 0``.
    damping:   axial spring damping ``c`` (N s/m), ``>= 0``: the force on end i
               is ``c ((v_j - v_i) . u) u`` with ``u`` the unit vector i -> j.
    """

    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        k = _finite_real(self.stiffness, "spring stiffness")
        c = _finite_real(self.damping, "spring damping")
        if k < 0:
            raise ValueError(f"spring stiffness must be >= 0, got {k!r}")
        if c < 0:
            raise ValueError(f"spring damping must be >= 0, got {c!r}")
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", c)


FamilyLike = Union[FamilySpec, Mapping, numbers.Real]


def as_family_spec(spec: FamilyLike, name: str = "?") -> FamilySpec:
    """Accept a FamilySpec, a mapping ``{stiffness, damping}`` or a bare stiffness."""
    if isinstance(spec, FamilySpec):
        return spec
    if isinstance(spec, Mapping):
        unknown = set(spec) - {"stiffness", "damping"}
        if unknown:
            raise ValueError(
                f"family {name!r}: unknown keys {sorted(unknown)} (allowed: stiffness, damping)"
            )
        if "stiffness" not in spec:
            raise ValueError(f"family {name!r}: 'stiffness' is required")
        return FamilySpec(**spec)
    if isinstance(spec, numbers.Real) and not isinstance(spec, bool):
        return FamilySpec(float(spec))
    raise ValueError(f"family {name!r}: expected a FamilySpec, a mapping or a number, got {spec!r}")


def check_grid_size(rows, cols) -> tuple[int, int]:
    out = []
    for what, n in (("rows", rows), ("cols", cols)):
        if isinstance(n, bool) or not isinstance(n, numbers.Integral):
            raise ValueError(f"{what} must be an integer, got {n!r}")
        if n < 1:
            raise ValueError(f"{what} must be >= 1, got {n!r}")
        out.append(int(n))
    return out[0], out[1]


def node_id(i: int, j: int, cols: int) -> int:
    """Integer id of grid node (i, j) in a grid with ``cols`` columns."""
    return int(i) * int(cols) + int(j)


def grid_edges(rows: int, cols: int, family: str) -> np.ndarray:
    """All springs of one family as an (E, 2) int array of node ids (vectorised)."""
    if family not in _FAMILY_STENCILS:
        raise ValueError(f"unknown spring family {family!r} (known: {', '.join(KNOWN_FAMILIES)})")
    rows, cols = check_grid_size(rows, cols)
    chunks = []
    for (si, sj), (ei, ej) in _FAMILY_STENCILS[family]:
        lo_i, hi_i = -min(si, ei, 0), rows - max(si, ei, 0)
        lo_j, hi_j = -min(sj, ej, 0), cols - max(sj, ej, 0)
        if hi_i <= lo_i or hi_j <= lo_j:
            continue
        ii, jj = np.meshgrid(np.arange(lo_i, hi_i), np.arange(lo_j, hi_j), indexing="ij")
        a = (ii + si) * cols + (jj + sj)
        b = (ii + ei) * cols + (jj + ej)
        chunks.append(np.stack([a.ravel(), b.ravel()], axis=1))
    if not chunks:
        return np.zeros((0, 2), dtype=np.int64)
    return np.concatenate(chunks).astype(np.int64)


def family_specs(families: Mapping[str, FamilyLike]) -> dict[str, FamilySpec]:
    """The declared families as FamilySpecs, in canonical order (ValueError for unknown ones)."""
    if not isinstance(families, Mapping):
        raise ValueError(f"families must be a mapping name -> FamilySpec, got {families!r}")
    unknown = [f for f in families if f not in _FAMILY_STENCILS]
    if unknown:
        raise ValueError(
            f"unknown spring family {unknown[0]!r} (known: {', '.join(KNOWN_FAMILIES)})"
        )
    return {name: as_family_spec(families[name], name) for name in KNOWN_FAMILIES if name in families}


def grid_graph(rows: int, cols: int, families: Mapping[str, FamilyLike]) -> nx.Graph:
    """Build the cloth topology.

    Nodes are integer ids ``k = i*cols + j`` with attribute ``index=(i, j)``.
    Edges carry ``family`` (str), ``stiffness`` and ``damping`` (floats).
    Only the families present in ``families`` are built.  ``graph.graph`` holds
    ``shape=(rows, cols)`` and ``families`` (the names built, canonical order).
    """
    rows, cols = check_grid_size(rows, cols)
    specs = family_specs(families)
    import networkx as nx

    g = nx.Graph(shape=(rows, cols), families=tuple(specs))
    ids = np.arange(rows * cols)
    g.add_nodes_from((int(k), {"index": (int(k // cols), int(k % cols))}) for k in ids)
    for name, spec in specs.items():
        e = grid_edges(rows, cols, name)
        attrs = {"family": name, "stiffness": spec.stiffness, "damping": spec.damping}
        g.add_edges_from(e.tolist(), **attrs)
    return g
