"""Strain: the largest |strain| of any spring over the run (and when), the last step's, and the
divergence on a strain past the scene's limit (stepper.max_strain): the run stops there, naming
the spring.

It watches every step (the peak is exact), computing lengths in one compiled pass over the
springs that also yields the spring energy, which the energy monitor reads at the same step.
"""
from __future__ import annotations

from .base import EVERY_STEP, Monitor
from .divergence import node_label

DEFAULT_MAX_STRAIN = 10.0


class StrainMonitor(Monitor):
    name = "strain"
    every = EVERY_STEP

    def start(self, ctx, state):
        self.limit = float(ctx.scene.data["stepper"].get("max_strain") or DEFAULT_MAX_STRAIN)
        ms, _, _ = ctx.springs_at(0, state.x)
        self.peak, self.peak_t, self.last = ms, state.t, ms
        self.keep_peak_state = "stability" in ctx.options.want
        self.peak_x = state.x.copy() if self.keep_peak_state else None

    def observe(self, ctx, k, prev, new):
        ms, worst, _ = ctx.springs_at(k, new.x)
        self.last = ms
        if ms > self.peak:
            self.peak, self.peak_t = ms, new.t
            if self.keep_peak_state:
                self.peak_x = new.x.copy()
        if ms > self.limit:
            m = ctx.model
            return (f"strain {ms:.3g} of the spring {node_label(m, int(m.spring_i[worst]))}-"
                    f"{node_label(m, int(m.spring_j[worst]))} is past the limit {self.limit:g}")
        return None

    def finish(self, ctx, end):
        return {"max_strain": self.peak, "max_strain_time": self.peak_t, "final_max_strain": self.last,
                "max_strain_limit": self.limit}
