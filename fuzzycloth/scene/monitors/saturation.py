"""Saturation of a fuzzy controller's rule base: the share of (free component, step) inputs, over
the whole run, beyond the operating range (between the peaks of the outermost input terms, where
the output no longer grows with the input). **saturated** at SATURATED_SHARE or more.

A rule base of several inputs (each observing its own quantity: scene.build.ObservingWatch) is
counted per input, each on its own observation at every step; it is saturated when one of its
inputs is, and the share reported is the largest (the reason names each input's)."""
from __future__ import annotations

import numpy as np

from .. import outcome as O
from ..record import Outcome
from . import measure
from .base import EVERY_STEP, Monitor


class SaturationMonitor(Monitor):
    name = "saturation"
    every = EVERY_STEP

    def start(self, ctx, state):
        w = ctx.built.watch
        self.per_input = getattr(w, "beyond_counts", None) is not None
        if self.per_input:
            self.counts = {name: 0 for name, *_ in w.inputs}
            self.total = 0
            return
        self.lo, self.hi = (float(v) for v in w.operating_range)
        self.scale = float(w.input_scale)
        self.count = self.total = 0

    def observe(self, ctx, k, prev, new):
        self._free_at(ctx, prev.t)
        if self.per_input:      # the inputs the controller saw at step k: its observations of the state before it
            for name, c in ctx.built.watch.beyond_counts(ctx.model, prev, self._free).items():
                self.counts[name] += c
            self.total += self._n_free
            return None
        self.count += measure.beyond_count(new.f_eff, self._free, self.scale, self.lo, self.hi)
        self.total += self._n_free
        return None

    def in_blocks(self, ctx):
        return None if self.per_input else True     # several observations: every state, one by one

    def observe_block(self, ctx, blk):
        self._free_at(ctx, float(blk.t_prev[0]))       # a block never spans a pin release
        self.count += int(blk.beyond.sum())           # counted in the block (measure.beyond_count)
        self.total += self._n_free * blk.done
        return None

    def beyond_nodes(self, ctx, state) -> np.ndarray:
        """(N,) bool: the nodes with a rule input beyond its operating range at `state` (any
        component; any input of a rule base of several), as the counts above see them."""
        if self.per_input:
            return np.logical_or.reduce(list(ctx.built.watch.beyond_each(ctx.model, state).values())).any(axis=1)
        u = np.asarray(state.f_eff, dtype=float) * self.scale
        with np.errstate(invalid="ignore"):
            return ((u < self.lo) | (u > self.hi)).any(axis=1)

    def _free_at(self, ctx, t):
        pinned = ctx.model._pinned(t)
        if pinned is not getattr(self, "_pinned", None):     # the same array while no pin is released
            self._pinned, self._free = pinned, ~pinned
            self._n_free = 3 * int(self._free.sum())

    def finish(self, ctx, end):
        threshold = f"threshold {100 * O.SATURATED_SHARE:g} %"
        if self.per_input:
            shares = {n: (c / self.total if self.total else 0.0) for n, c in self.counts.items()}
            share = max(shares.values())
            each = ", ".join(f"{n} {100 * v:.1f} %" for n, v in shares.items())
            found = (f"of the rule base's inputs over the run, these shares were beyond their operating ranges: "
                     f"{each} ({threshold} for any)")
            note = f"inputs beyond the operating range: {each}"
        else:
            share = self.count / self.total if self.total else 0.0
            found = f"{100 * share:.1f} % of the rule base's inputs over the run were beyond its operating range ({threshold})"
            note = f"{100 * share:.2f} % of inputs beyond the operating range"
        if share >= O.SATURATED_SHARE:
            ctx.find(Outcome.SATURATED, found)
        else:
            ctx.note(note)
        return {"saturated_share": share}
