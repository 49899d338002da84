"""The static shape of a scene's cloth and its strain: where the strain limits come from.

`static_equilibrium(scene)` minimises the potential energy of the cloth held by its pins,

    V(x) = sum_springs 1/2 k (|x_j - x_i| - L0)^2 - sum_nodes m_i (g + w) . x_i

(g the gravity, w a constant wind force per node, as a potential; drag and spring damping do no
work at rest) over the free nodes with scipy's L-BFGS-B and the analytic gradient, starting from
the scene's initial positions. `static_strain(scene)` is the largest |strain| of that shape: the
strain the cloth settles at, which a strain limit (stepper.max_strain, where a run counts as
diverged) must leave room above. The limits the shipped studies set are
STRAIN_LIMIT_FACTOR x the static strain of their softest cloth (configs/studies/*.yaml, checked by
tests/outcomes/test_static_strain.py).
"""
from __future__ import annotations

import numpy as np

#: a strain limit is this many times the static strain: room for the swing of a cloth released
#: from its rest shape (a dropped load overshoots to twice its static extension; a third more for
#: the bend of a swinging cloth), and no more
STRAIN_LIMIT_FACTOR = 3.0


def _potential(model, load, free, x_fixed):
    from ..plant.diagnostics import spring_potential_energy
    from ..plant.forces import spring_forces
    zero = np.zeros_like(x_fixed)

    def f(z):
        x = x_fixed.copy()
        x[free] = z.reshape(-1, 3)
        v = spring_potential_energy(model, x) - float(np.sum(load * x))
        g = -(spring_forces(model, x, zero) + load)      # the elastic force is -dV/dx (no damping at v = 0)
        return v, g[free].ravel()

    return f


def static_equilibrium(scene, built=None, *, gtol: float = 1e-10, maxiter: int = 20000):
    """(positions (N, 3) at rest under gravity and the constant wind, scipy OptimizeResult)."""
    from scipy.optimize import minimize

    from ..plant.forces import Gravity, Wind
    from .build import build
    built = built or build(scene)
    model, x0 = built.model, np.asarray(built.state.x, dtype=float)
    m = np.asarray(model.mass, dtype=float)
    load = np.zeros_like(x0)
    for g in model.force_terms(Gravity):
        load += m[:, None] * np.asarray(g.g, dtype=float)
    for w in model.force_terms(Wind):
        load += np.asarray(w.vector, dtype=float)
    free = ~model.pinned_mask(0.0)
    f = _potential(model, load, free, x0)
    res = minimize(f, x0[free].ravel(), jac=True, method="L-BFGS-B",
                   options={"gtol": gtol, "ftol": 1e-15, "maxiter": maxiter, "maxcor": 30})
    x = x0.copy()
    x[free] = res.x.reshape(-1, 3)
    return x, res


def static_strain(scene, built=None) -> float:
    """The largest |strain| of the scene's cloth at rest (static_equilibrium)."""
    from ..plant.diagnostics import max_strain
    from .build import build
    built = built or build(scene)
    x, _ = static_equilibrium(scene, built)
    return max_strain(built.model, x)
