"""Stillness: free node components that stop moving while a force acts on them, judged over the
whole run.

A component is still in a step when it does not move (|dx| <= STILL_REL x spacing) while the
force of the step (the change of its effective force) exceeds FROZEN_FORCE_REL x the force scale
(m|g| + |wind| per node). It is **frozen** when it stays still for a sustained window of
max(FROZEN_STILL_SECONDS / dt, FROZEN_STILL_STEPS) consecutive steps at any time of the run (not
only at its end), or when no rule of a fuzzy controller fires at its input at the end. The run is
frozen when at least FROZEN_SHARE of the free components are. Counts: `frozen_components` (over
the run), `still_components` (of those, the still ones), `frozen_at_end` (still for the window
at the last step, or no rule at the end: what the old, last-step-only measure counted).
"""
from __future__ import annotations

import numpy as np

from .. import outcome as O
from ..record import Outcome
from . import measure
from .base import EVERY_STEP, Monitor


class StillnessMonitor(Monitor):
    name = "stillness"
    every = EVERY_STEP

    def start(self, ctx, state):
        n = ctx.model.n_nodes
        self.move_tol = O.STILL_REL * float(ctx.scene.data["cloth"]["spacing"])
        self.force_tol = O.FROZEN_FORCE_REL * O.force_scale(ctx.model)
        self.still = np.zeros((n, 3), dtype=np.int32, order="F")      # column-major, as the states
        self.longest = np.zeros((n, 3), dtype=np.int32, order="F")
        self.window = O.still_steps_needed(ctx.dt)

    def observe(self, ctx, k, prev, new):
        measure.stillness(prev.x, new.x, prev.f_eff, new.f_eff, self.move_tol, self.force_tol, self.still,
                          self.longest)
        return None

    def in_blocks(self, ctx):
        return True          # the block advances the counts itself (measure.stillness, in place)

    def finish(self, ctx, end):
        free = ~ctx.model.pinned_mask(end.final.t)[:, None]
        n_free = 3 * int(free.sum())
        over_run = (self.longest >= self.window) & free
        at_end = (self.still >= self.window) & free
        no_fire = clipped = None
        watch = getattr(ctx.built, "watch", None)
        frozen_run, frozen_end = over_run, at_end
        if watch is not None and np.isfinite(end.final.f_eff).all():
            cls = (watch.classify_state(ctx.model, end.final) if hasattr(watch, "classify_state")
                   else watch.classify(end.final.f_eff))
            nf = np.asarray(cls["no_fire"]) & free
            no_fire = int(nf.sum())
            clipped = int((np.asarray(cls["clipped"]) & free).sum())
            frozen_run, frozen_end = over_run | nf, at_end | nf
        frozen = int(frozen_run.sum())
        self.frozen_nodes, self.free_nodes = frozen_run.any(axis=1), free[:, 0]   # read by the reference monitor
        if n_free and frozen / n_free >= O.FROZEN_SHARE:
            ctx.find(Outcome.FROZEN,
                     f"{frozen} of {n_free} free node components ({100 * frozen / n_free:.1f} %) were frozen "
                     f"(still for {self.window} steps under force at some time, or no rule fires at the end; "
                     f"{int(frozen_end.sum())} at the end; threshold {100 * O.FROZEN_SHARE:g} %)")
        else:
            ctx.note(f"{frozen} of {n_free} components frozen over the run")
        return {"frozen_components": frozen, "still_components": int(over_run.sum()),
                "frozen_at_end": int(frozen_end.sum()), "no_fire_components": no_fire,
                "clipped_components": clipped}
