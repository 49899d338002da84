"""The paper's stepper: force -> effective force -> controller -> displacement.

    F       = total force on each node at (x, v, t)       (Eq. 5/12; v is the last dx/dt)
    f_eff' = f_eff + F                                     (Eq. 9)
    dx      = controller.act(f_eff', dt)                   (the fuzzy inference of Fig. 4)
    x'      = x + dx,   v' = dx / dt                       (v' feeds the damping term next step)

Pinned nodes do not move and their effective force is kept at zero, so a released pin
starts from rest. The stepper is a pure function of (model, state, dt), like the plant's.
"""
from __future__ import annotations


from ..plant import ClothModel, ClothState
from ..plant.forces import total_force
from ..errors import RefusedInput
from ..plant.model import check_dt, check_state
from .contract import Controller, ControllerError


def controlled_stepper(controller: Controller):
    """A stepper (model, state, dt) -> state that moves the cloth by `controller`'s actions."""

    def step(model: ClothModel, state: ClothState, dt: float) -> ClothState:
        dt = check_dt(dt)
        check_state(model, state)  # harden (issue 9)
        pinned = model.pinned_mask(state.t)
        force = total_force(model, state.x, state.v, state.t)
        f_eff = state.f_eff + force
        if pinned.any():
            f_eff[pinned] = 0.0
        try:
            dx = controller.act(f_eff, dt)
        except RefusedInput as e:  # harden: a deliberate refusal only; a controller's bug propagates as itself
            raise ControllerError(f"controller {controller.name} refused the observation: {e}") from None
        if pinned.any():
            dx[pinned] = 0.0
        return ClothState(x=state.x + dx, v=dx / dt, f_eff=f_eff, t=state.t + dt, step=state.step + 1)

    step.__name__ = f"controlled_{controller.name}"
    step.controller = controller
    return step
