"""Strain: the largest |strain| of any spring over the run (and when), the last step's, and the
divergence on a strain past the scene's limit (stepper.max_strain): the run stops there, naming
the spring.

It watches every step (the peak is exact) on models of up to EVERY_STEP_MAX_SPRINGS springs,
computing lengths in one compiled pass over the springs that also yields the spring energy, which
the energy monitor reads at the same step. On larger models that pass would cost a fifth of a
step, so it runs every LARGE_MODEL_EVERY steps (and at the end): the peak is then the largest
of the sampled steps (the record says so in `thresholds.strain_sampled_every`), and a strain past
the limit stops the run at the first sampled step past it, at most LARGE_MODEL_EVERY - 1 steps
late. On small models it watches every step (EVERY_STEP), so that the peak is exact and a strain
past the limit stops the run at the step it happens; in compiled blocks (fuzzycloth.scene.blocks)
the block measures the strain of each of its steps and stops before one past the limit.
"""
from __future__ import annotations

import numpy as np

from . import measure
from .base import EVERY_STEP, WHEN_SEEN, Monitor
from .divergence import node_label

DEFAULT_MAX_STRAIN = 10.0
EVERY_STEP_MAX_SPRINGS = 250_000
LARGE_MODEL_EVERY = 10


class StrainMonitor(Monitor):
    name = "strain"
    every = WHEN_SEEN

    def next_step(self, k):
        nxt = super().next_step(k)
        return min(nxt, self._steps) if nxt is not None and k < self._steps else None

    def start(self, ctx, state):
        self.every = EVERY_STEP if ctx.model.n_springs <= EVERY_STEP_MAX_SPRINGS else LARGE_MODEL_EVERY
        self._steps = ctx.steps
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
            return (f"strain {ms:.3g} of the spring {node_label(m, worst[0])}-{node_label(m, worst[1])} is past "
                    f"the limit {self.limit:g}")
        return None

    def in_blocks(self, ctx):
        return None if self.keep_peak_state else True

    def sampled(self, ks):
        return (ks % max(self.every, 1) == 0) | (ks == self._steps)

    def block_flags(self, ctx, ks):
        return np.where(self.sampled(ks), measure.STEP_SPRINGS | measure.STEP_LIMIT, 0)

    def observe_block(self, ctx, blk):
        # a strain past the limit ends the block before its step (the engine's single step stops the run)
        seen = blk.strain[self.sampled(blk.ks)]
        if seen.size:
            self.last = float(seen[-1])
            i = int(np.argmax(seen))               # the first of the largest: as ms > peak step by step
            if seen[i] > self.peak:
                self.peak, self.peak_t = float(seen[i]), float(blk.t_new[self.sampled(blk.ks)][i])
        return None

    def finish(self, ctx, end):
        ctx.thresholds_extra["strain_sampled_every"] = max(self.every, 1)
        return {"max_strain": self.peak, "max_strain_time": self.peak_t, "final_max_strain": self.last,
                "max_strain_limit": self.limit}
