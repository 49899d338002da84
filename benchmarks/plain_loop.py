"""The plainest compiled cloth step, for the benchmark's comparison (the performance targets'
"60-line numba loop"): symplectic Euler on the model's spring list: the springs scattered into
a force array, then one loop over the nodes (gravity, drag, wind, pins). Same interface as warp_cloth.WarpCloth
(``step(dt)``, ``positions()``)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _step(x, v, f, si, sj, L0, k, mass, pinned, g, wind, drag, dt):
    n = x.shape[0]
    for i in range(n):
        m = mass[i]
        for a in range(3):
            f[i, a] = m * g[a] + wind[a] - drag * v[i, a]
    for s in range(si.shape[0]):
        i = si[s]
        j = sj[s]
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        mag = k[s] * (length - L0[s]) / length
        f[i, 0] += mag * dx
        f[i, 1] += mag * dy
        f[i, 2] += mag * dz
        f[j, 0] -= mag * dx
        f[j, 1] -= mag * dy
        f[j, 2] -= mag * dz
    for i in range(n):
        if pinned[i]:
            for a in range(3):
                v[i, a] = 0.0
            continue
        inv_m = 1.0 / mass[i]
        for a in range(3):
            vn = v[i, a] + f[i, a] * inv_m * dt
            v[i, a] = vn
            x[i, a] += vn * dt


class PlainCloth:
    """A ClothModel's symplectic Euler step as the plain loop above (gravity, drag, wind, pins)."""

    def __init__(self, model, t: float = 0.0):
        from fuzzycloth.plant import kernels as K
        ext = K.external(model, t)
        self.x = np.array(model.rest_positions, dtype=float)
        self.v = np.zeros_like(self.x)
        self.f = np.zeros_like(self.x)
        self.si, self.sj = np.array(model.spring_i), np.array(model.spring_j)
        self.L0, self.k = np.array(model.rest_length), np.array(model.stiffness)
        self.mass = np.array(model.mass)
        self.pinned = model.pinned_mask(t).copy()
        self.g, self.wind, self.drag = np.array(ext.g), np.array(ext.wind), float(ext.drag)

    def step(self, dt: float) -> None:
        _step(self.x, self.v, self.f, self.si, self.sj, self.L0, self.k, self.mass, self.pinned, self.g, self.wind,
              self.drag, float(dt))

    def positions(self) -> np.ndarray:
        return self.x.copy()
