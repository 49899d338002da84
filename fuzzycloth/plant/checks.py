"""The checks a stepper makes of its input state before it steps (:func:`check_state`).

Apart from the model (:mod:`.model`) because the NaN / inf scan is the compiled one when the
kernels run (:func:`.kernels.finite.all_finite`), and the model does not import the kernels.
"""
from __future__ import annotations

import math
import numbers

import numpy as np

from .kernels.finite import all_finite as _all_finite
from .model import ClothModel, ClothState

__all__ = ["check_finite", "check_state"]


def check_finite(name: str, a: np.ndarray) -> None:
    """ValueError naming ``state.<name>`` and its first node with a NaN or inf, if ``a`` has one."""
    if not _all_finite(a):
        bad = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
        raise ValueError(f"state.{name} is not finite at node {bad} ({a[bad].tolist()}); "
                         "a stepper steps finite states only")


def check_state(model: "ClothModel", state: "ClothState", scan: bool = True) -> None:
    """Validate a state against its model before a stepper uses it: a ClothState whose x, v
    and f_eff are float arrays of shape (model.n_nodes, 3), all finite, and whose t is a finite
    number. TypeError for a wrong type, ValueError for a wrong shape or a NaN/inf, each naming
    the argument (`state.x`, ...). Steppers call it at their start. ``scan=False`` leaves the
    NaN/inf scan to the caller: the stencil kernels count them in the step's own pass over the
    state and raise the same error (kernels.stencil_steps)."""
    if not isinstance(model, ClothModel):
        raise TypeError(f"model must be a ClothModel, got {type(model).__name__}")
    if not isinstance(state, ClothState):
        raise TypeError(f"state must be a ClothState, got {type(state).__name__}")
    n = model.n_nodes
    for name in ("x", "v", "f_eff"):
        a = getattr(state, name)
        if not isinstance(a, np.ndarray):
            raise TypeError(f"state.{name} must be a numpy array of shape ({n}, 3), got {type(a).__name__}")
        if a.dtype.kind != "f":
            raise TypeError(f"state.{name} must hold floats, got dtype {a.dtype}")
        if a.shape != (n, 3):
            raise ValueError(f"state.{name} must have shape ({n}, 3) for this model, got {a.shape}")
        if scan:
            check_finite(name, a)
    t = state.t
    if isinstance(t, bool) or not isinstance(t, numbers.Real):
        raise TypeError(f"state.t must be a number, got {type(t).__name__}")
    if not math.isfinite(t):
        raise ValueError(f"state.t must be finite, got {t!r}")
