"""What a controller may observe of each node, and the plain numpy computation of it.

Every observation is a float array of shape (N, 3), one value per node and component, so a
rule base is applied to x, y and z separately whatever it observes:

* ``effective_force`` (N): the node's effective force f_eff + F (the paper's Eq. 9), what a
  one-input controller has always observed;
* ``neighbour_force`` (N): the mean of the effective forces of the node's structural
  neighbours (the grid's 4-neighbourhood: the nodes a structural spring joins it to);
* ``force_laplacian`` (N): the sum over those neighbours of (their effective force - the
  node's own), the discrete Laplacian of the effective force (0 where the force is uniform);
* ``velocity`` (m/s): the node's velocity, the last step's dx/dt;
* ``strain`` (1): the mean over the node's structural neighbours of |x_j - x_i| / rest - 1,
  the same value on all three components.

A pinned node's effective force is zero, as the stepper keeps it, and it counts as such in
its neighbours' observations. The force observations may be given to a rule input in units
of the scene's force scale (a rule input's ``unit: force_scale``); the others are in their
scene units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..observations import DEFAULT_OBSERVATION, OBSERVATIONS, Observation  # noqa: F401 (the registry)


def observes(controller) -> tuple:
    """The observations `controller` acts on: its ``observes`` attribute, else the effective force."""
    return tuple(getattr(controller, "observes", None) or (DEFAULT_OBSERVATION,))


def single(names) -> bool:
    """True when a controller observing `names` is called with one array (the one-input contract)."""
    return tuple(names) == (DEFAULT_OBSERVATION,)


def grid_neighbours(shape) -> tuple[np.ndarray, np.ndarray]:
    """(ptr, idx): node n's structural neighbours on a rows x cols grid are idx[ptr[n]:ptr[n+1]]
    (up, down, left, right, those inside the grid)."""
    rows, cols = (int(s) for s in shape)
    n = rows * cols
    r, c = np.divmod(np.arange(n), cols)
    cand = np.stack([np.where(r > 0, (r - 1) * cols + c, -1), np.where(r < rows - 1, (r + 1) * cols + c, -1),
                     np.where(c > 0, r * cols + c - 1, -1), np.where(c < cols - 1, r * cols + c + 1, -1)], axis=1)
    keep = cand >= 0
    ptr = np.r_[0, np.cumsum(keep.sum(axis=1))].astype(np.int64)
    return ptr, cand[keep].astype(np.int64)


def observe(names, model, x: np.ndarray, v: np.ndarray, f_eff: np.ndarray) -> dict:
    """{name: (N, 3) array} of the observations `names` of the cloth at positions x, velocities v
    and effective forces f_eff (pinned nodes' already zero)."""
    unknown = [k for k in names if k not in OBSERVATIONS]
    if unknown:
        raise ValueError(f"unknown observation {unknown[0]!r}: expected one of {', '.join(OBSERVATIONS)}")
    ptr, idx = grid_neighbours(model.shape)
    count = np.diff(ptr)
    deg = np.maximum(count, 1)     # a lone node (1 x 1 grid) has no neighbours: means of nothing are 0
    owner = np.repeat(np.arange(len(count)), count)
    out = {}
    for name in names:
        if name == "effective_force":
            out[name] = np.array(f_eff, dtype=float)
        elif name == "velocity":
            out[name] = np.array(v, dtype=float)
        elif name in ("neighbour_force", "force_laplacian"):
            total = np.zeros_like(f_eff, dtype=float)
            np.add.at(total, owner, f_eff[idx])
            out[name] = total / deg[:, None] if name == "neighbour_force" else total - count[:, None] * f_eff
        else:   # strain
            rest = np.linalg.norm(model.rest_positions[idx] - model.rest_positions[owner], axis=1)
            s = np.linalg.norm(x[idx] - x[owner], axis=1) / rest - 1.0
            mean = np.zeros(len(deg))
            np.add.at(mean, owner, s)
            out[name] = np.repeat((mean / deg)[:, None], 3, axis=1)
    return out
