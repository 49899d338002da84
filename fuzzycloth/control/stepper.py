"""The paper's stepper: force -> effective force -> controller -> displacement.

    F       = total force on each node at (x, v, t)       (Eq. 5/12; v is the last dx/dt)
    f_eff' = f_eff + F                                     (Eq. 9)
    dx      = controller.act(f_eff', dt)                   (the fuzzy inference of Fig. 4)
    x'      = x + dx,   v' = dx / dt                       (v' feeds the damping term next step)

Pinned nodes do not move and their effective force is kept at zero, so a released pin
starts from rest. The stepper is a pure function of (model, state, dt), like the plant's.

A controller that observes more than the effective force (its ``observes``; see
control.observations) is given {name: array} of each, computed from the state and f_eff'.

With the compiled kernels (fuzzycloth.plant.kernels) the whole step is one compiled pass
for a `LinearController` and for a `CurveController` (a one-input rule base's control curve,
looked up inside the step); a `GridController` (a two-input rule base's grid table) gets the
compiled force pass, then one compiled pass over the nodes that observes, looks up and moves
(control.grid_step); any other controller gets the compiled force and effective force, then
its own `act`. `controlled_step_plain` is the plain numpy step the fused ones are tested
against.
"""
from __future__ import annotations

import numpy as np

from ..plant import ClothModel, ClothState
from ..plant import kernels as _kernels
from ..plant.forces import total_force
from ..errors import RefusedInput
from ..plant.checks import check_state
from ..plant.model import check_dt
from .contract import Controller, ControllerError
from .controllers import CurveController, GridController, LinearController
from .observations import observe, observes, single


def controlled_step_plain(controller: Controller, model: ClothModel, state: ClothState,
                          dt: float) -> ClothState:
    dt = check_dt(dt)
    check_state(model, state)
    pinned = model.pinned_mask(state.t)
    force = total_force(model, state.x, state.v, state.t)
    f_eff = state.f_eff + force
    if pinned.any():
        f_eff[pinned] = 0.0
    dx = _act(controller, f_eff, dt, pinned, model, state)
    return ClothState(x=state.x + dx, v=dx / dt, f_eff=f_eff, t=state.t + dt, step=state.step + 1)


def _act(controller, f_eff, dt, pinned, model, state):
    """The controller's displacement for `f_eff` (and the other observations it names, of
    `state`); pinned nodes do not move. A deliberate refusal (RefusedInput) becomes a
    ControllerError, which a run records as its failure; any other error of a controller
    propagates as itself."""
    names = observes(controller)
    try:
        dx = controller.act(f_eff if single(names) else observe(names, model, state.x, state.v, f_eff), dt)
    except RefusedInput as e:
        raise ControllerError(f"controller {controller.name} refused the observation: {e}") from None
    if pinned.any():
        dx[pinned] = 0.0
    return dx


def _fast_step(controller, model: ClothModel, state: ClothState, dt: float) -> ClothState:
    dt = check_dt(dt)
    check_state(model, state, scan=model.stencil is None)   # a stencil kernel scans for NaN / inf itself
    pinned = model._pinned(state.t)
    if type(controller) is LinearController and np.ndim(controller.gain) == 0:   # per-node gains: kind 0
        kind, gain, curve = 1, controller.gain, None
    elif type(controller) is CurveController:
        kind, gain, curve = 2, 0.0, controller.compiled
    else:
        kind, gain, curve = 0, 0.0, None
    x_new, v_new, f_eff, refused = _kernels.controlled_step(model, state.x, state.v, state.f_eff, state.t,
                                                            dt, pinned, kind, gain, curve)
    if type(controller) is GridController:   # one more compiled pass: observe, look up, move
        from .grid_step import grid_move
        x_new, v_new, refused = grid_move(controller.compiled, model, state.x, state.v, f_eff, pinned, dt)
    elif kind == 0:
        dx = _act(controller, f_eff, dt, pinned, model, state)
        x_new, v_new = state.x + dx, dx / dt
    if refused:   # the plain path raises the controller's own message
        with _kernels.use("numpy"):
            return controlled_step_plain(controller, model, state, dt)
    return ClothState(x=x_new, v=v_new, f_eff=f_eff, t=state.t + dt, step=state.step + 1)


def controlled_stepper(controller: Controller):
    """A stepper (model, state, dt) -> state that moves the cloth by `controller`'s actions."""

    def step(model: ClothModel, state: ClothState, dt: float) -> ClothState:
        if _kernels.fast() and isinstance(model, ClothModel) and model.n_springs:
            return _fast_step(controller, model, state, dt)
        return controlled_step_plain(controller, model, state, dt)

    step.__name__ = f"controlled_{controller.name}"
    step.controller = controller
    step.advance = lambda model, state, dt, n: _advance(controller, step, model, state, dt, n)
    return step


def _advance(controller, step, model, state, dt, n):
    """n controlled steps: in compiled blocks (plant.steppers.block_advance) for a linear or curve
    controller, else n calls of `step`."""
    from ..plant.steppers import _check_n, block_advance
    if type(controller) is LinearController and np.ndim(controller.gain) == 0:   # per-node gains: one by one
        return block_advance(model, state, dt, n, _kernels.STENCIL_LINEAR, step, gain=float(controller.gain))
    if type(controller) is CurveController:
        return block_advance(model, state, dt, n, _kernels.STENCIL_CURVE, step, curve=controller.compiled)
    for _ in range(_check_n(n)):     # a controller acting in Python: one step per call
        state = step(model, state, dt)
    return state
