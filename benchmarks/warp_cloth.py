"""The same cloth step written in warp-lang (CPU, float64), for the benchmark's comparison.

Symplectic Euler on the model's springs, gravity, drag and wind, pins held: one kernel over
the springs (atomic adds into a force array), one over the nodes. Only imported when
warp-lang is installed (the `bench` extra).
"""
from __future__ import annotations

import numpy as np

try:
    import warp as wp
    HAVE_WARP = True
except ImportError:  # pragma: no cover
    wp = None
    HAVE_WARP = False

_kernels = None


def _build_kernels():
    global _kernels
    if _kernels is not None:
        return _kernels
    wp.config.quiet = True
    wp.init()

    @wp.kernel
    def spring_kernel(x: wp.array(dtype=wp.vec3d), si: wp.array(dtype=wp.int32), sj: wp.array(dtype=wp.int32),
                      L0: wp.array(dtype=wp.float64), k: wp.array(dtype=wp.float64),
                      f: wp.array(dtype=wp.vec3d)):
        s = wp.tid()
        i = si[s]
        j = sj[s]
        d = x[j] - x[i]
        length = wp.length(d)
        u = d / length
        fs = (k[s] * (length - L0[s])) * u
        wp.atomic_add(f, i, fs)
        wp.atomic_sub(f, j, fs)

    @wp.kernel
    def node_kernel(x: wp.array(dtype=wp.vec3d), v: wp.array(dtype=wp.vec3d), f: wp.array(dtype=wp.vec3d),
                    mass: wp.array(dtype=wp.float64), pinned: wp.array(dtype=wp.int32), g: wp.vec3d,
                    wind: wp.vec3d, drag: wp.float64, dt: wp.float64):
        n = wp.tid()
        if pinned[n] != 0:
            v[n] = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
            return
        m = mass[n]
        a = (f[n] + m * g + wind - drag * v[n]) / m
        vn = v[n] + a * dt
        v[n] = vn
        x[n] = x[n] + vn * dt

    _kernels = (spring_kernel, node_kernel)
    return _kernels


class WarpCloth:
    """A warp-lang copy of a ClothModel's symplectic Euler step (gravity, drag, wind, pins)."""

    def __init__(self, model, t: float = 0.0):
        from fuzzycloth.plant import kernels as K
        self.spring_kernel, self.node_kernel = _build_kernels()
        ext = K.external(model, t)
        dev = "cpu"
        self.device = dev
        self.n, self.s = model.n_nodes, model.n_springs
        self.x = wp.array(np.array(model.rest_positions), dtype=wp.vec3d, device=dev)
        self.v = wp.zeros(self.n, dtype=wp.vec3d, device=dev)
        self.f = wp.zeros(self.n, dtype=wp.vec3d, device=dev)
        self.si = wp.array(model.spring_i.astype(np.int32), dtype=wp.int32, device=dev)
        self.sj = wp.array(model.spring_j.astype(np.int32), dtype=wp.int32, device=dev)
        self.L0 = wp.array(np.array(model.rest_length), dtype=wp.float64, device=dev)
        self.k = wp.array(np.array(model.stiffness), dtype=wp.float64, device=dev)
        self.mass = wp.array(np.array(model.mass), dtype=wp.float64, device=dev)
        self.pinned = wp.array(model.pinned_mask(t).astype(np.int32), dtype=wp.int32, device=dev)
        self.g = wp.vec3d(*map(float, ext.g))
        self.wind = wp.vec3d(*map(float, ext.wind))
        self.drag = wp.float64(ext.drag)

    def step(self, dt: float) -> None:
        self.f.zero_()
        wp.launch(self.spring_kernel, dim=self.s, inputs=[self.x, self.si, self.sj, self.L0, self.k, self.f],
                  device=self.device)
        wp.launch(self.node_kernel, dim=self.n, inputs=[self.x, self.v, self.f, self.mass, self.pinned, self.g,
                                                        self.wind, self.drag, wp.float64(dt)], device=self.device)

    def positions(self) -> np.ndarray:
        return self.x.numpy()
