"""Saturation of a fuzzy controller's rule base: the share of (free component, step) inputs, over
the whole run, beyond the operating range (between the peaks of the outermost input terms, where
the output no longer grows with the input). **saturated** at SATURATED_SHARE or more."""
from __future__ import annotations

from .. import outcome as O
from ..record import Outcome
from . import measure
from .base import EVERY_STEP, Monitor


class SaturationMonitor(Monitor):
    name = "saturation"
    every = EVERY_STEP

    def start(self, ctx, state):
        w = ctx.built.watch
        self.lo, self.hi = (float(v) for v in w.operating_range)
        self.scale = float(w.input_scale)
        self.count = self.total = 0

    def observe(self, ctx, k, prev, new):
        self._free_at(ctx, prev.t)
        self.count += measure.beyond_count(new.f_eff, self._free, self.scale, self.lo, self.hi)
        self.total += self._n_free
        return None

    def in_blocks(self, ctx):
        return True

    def observe_block(self, ctx, blk):
        self._free_at(ctx, float(blk.t_prev[0]))       # a block never spans a pin release
        self.count += int(blk.beyond.sum())           # counted in the block (measure.beyond_count)
        self.total += self._n_free * blk.done
        return None

    def _free_at(self, ctx, t):
        pinned = ctx.model._pinned(t)
        if pinned is not getattr(self, "_pinned", None):     # the same array while no pin is released
            self._pinned, self._free = pinned, ~pinned
            self._n_free = 3 * int(self._free.sum())

    def finish(self, ctx, end):
        share = self.count / self.total if self.total else 0.0
        if share >= O.SATURATED_SHARE:
            ctx.find(Outcome.SATURATED, f"{100 * share:.1f} % of the rule base's inputs over the run were beyond "
                                        f"its operating range (threshold {100 * O.SATURATED_SHARE:g} %)")
        else:
            ctx.note(f"{100 * share:.2f} % of inputs beyond the operating range")
        return {"saturated_share": share}
