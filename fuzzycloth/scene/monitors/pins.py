"""Pins: nodes pinned for the whole run are where the initial shape put them at the end, bit for
bit (the steppers' contract). Reports the largest drift under extras.pin_drift; a drift is a
stepper bug, named in the reason of the run (it is not an outcome of the physics)."""
from __future__ import annotations

import numpy as np

from .base import AT_END, Monitor


class PinMonitor(Monitor):
    name = "pins"
    every = AT_END

    def start(self, ctx, state):
        self.held = ctx.model.pinned_mask(ctx.steps * ctx.dt)     # pinned at the end: for the whole run
        self.x0 = state.x[self.held].copy()

    def finish(self, ctx, end):
        if not self.held.any() or not end.finite:
            return {}
        drift = float(np.abs(end.final.x[self.held] - self.x0).max())
        if drift > 0:
            ctx.note(f"STEPPER BUG: a pinned node drifted by {drift:.3g}")
        return {"extras": {"pin_drift": drift}}
