"""Stability extras (asked for with want=("stability",)): the largest frequency omega_max of the
cloth at rest and at the state of the run's peak strain (whose stiffness includes the geometric
term of the stretch), from which a study predicts the explicit steppers' step limits."""
from __future__ import annotations

from ...plant import diagnostics as diag
from .base import AT_END, Monitor


class StabilityMonitor(Monitor):
    name = "stability"
    every = AT_END

    def finish(self, ctx, end):
        strain = ctx.monitor("strain")
        return {"omega_max_rest": diag.omega_max(ctx.model, None, 0.0),
                "omega_max_deformed": diag.omega_max(ctx.model, strain.peak_x, strain.peak_t)}
