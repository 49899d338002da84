"""The model's declared force terms as the kernels read them: gravity, drag and wind reduced to a
few numbers per step (:class:`ExternalForces`), every other term evaluated by its own ``force()``.
"""
from __future__ import annotations

import numpy as np

from .scratch import _model_constant

class ExternalForces:
    """The declared force terms reduced to what the kernels need:
    per node ``m g + wind - c v + extra``."""

    __slots__ = ("g", "wind", "drag", "extra", "generic")

    def __init__(self, g, wind, drag, generic):
        self.g = g
        self.wind = wind
        self.drag = drag
        self.generic = generic     # terms the kernels do not know: evaluated by their .force()


#: the force term classes the kernels reduce to numbers, each with its role: "gravity" (its ``g``
#: times the node's mass), "drag" (``-c v``) or "wind" (its ``force_vector(t)``, the same on every
#: node). Filled by the module that defines them (plant.forces, through :func:`know`); the exact
#: class counts (a subclass is evaluated by its own ``force()``, as any other term).
KNOWN_TERMS: dict = {}
ROLES = ("gravity", "drag", "wind")


def know(cls, role: str):
    """Register ``cls`` as a force term the kernels reduce to numbers by ``role`` (one of ROLES)."""
    if role not in ROLES:
        raise ValueError(f"a kernel force role must be one of {', '.join(ROLES)}, got {role!r}")
    KNOWN_TERMS[cls] = role
    return cls


def static_terms(model):
    """(g, drag, wind terms, generic terms) of the model's force terms, computed once per model."""
    return _model_constant(model, "static_terms", lambda: _static_terms(model.forces))


def _static_terms(forces):
    g = np.zeros(3)
    drag = 0.0
    winds, generic = [], []
    for term in forces:
        role = KNOWN_TERMS.get(type(term))
        if role == "gravity":
            g += term.g
        elif role == "drag":
            drag += term.c
        elif role == "wind":
            winds.append(term)
        else:
            generic.append(term)
    return g, float(drag), tuple(winds), tuple(generic)


def external(model, t: float) -> ExternalForces:
    g, drag, winds, generic = static_terms(model)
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

def known_terms_only(model) -> bool:
    """Whether every force term is one the compiled implicit step knows (its Jacobian)."""
    return all(type(f) in KNOWN_TERMS for f in model.forces)

