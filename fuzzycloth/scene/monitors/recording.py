"""Recording: the rows of probes and energy (every `outputs.record_every` steps and the last),
animation frames and the cloth frames of `outputs.cloth_times`, written to the run's sink
(streamed to files by `fuzzycloth run`, kept in memory by `simulate`). A failing step's state is
recorded too, marked failed, when it is finite. In compiled blocks (fuzzycloth.scene.blocks) the
rows come from the block: its probe values, and the force at the probe nodes as the step
computed it (no total_force of every node per row)."""
from __future__ import annotations

import bisect

import numpy as np

from ...plant.forces import total_force
from . import measure
from .base import Monitor


class RecordingMonitor(Monitor):
    name = "recording"

    def start(self, ctx, state):
        self.sink = ctx.options.sink
        self.every_row = int(ctx.scene.data["outputs"].get("record_every", 1))
        self.quantities = getattr(self.sink, "quantities", ())
        self.want_force = "force" in self.quantities
        # a probe of force or displacement needs the state one step back
        self.every = 1 if (self.want_force or "displacement" in self.quantities) else self.every_row
        self.anim = sorted(getattr(self.sink, "anim_steps", ()))
        self.cloth = sorted(int(k) for k in ctx.options.cloth_steps)
        self.anim_set, self.cloth_set = set(self.anim), set(self.cloth)
        self._steps = ctx.steps
        self.energy = ctx.monitor("energy")
        ms = ctx.springs_at(0, state.x)[0]
        self.sink.row(0, state, None, None, ms, self.energy.row(ctx, 0, state))
        self.sink.animation_frame(0, state)
        if 0 in self.cloth:
            ctx.frames[0] = (state.t, state.x.copy())

    def next_step(self, k):
        steps = self._steps
        cand = [min((k // self.every + 1) * self.every, steps) if k < steps else steps + 1]
        for seq in (self.anim, self.cloth):
            i = bisect.bisect_right(seq, k)
            if i < len(seq):
                cand.append(seq[i])
        return min(cand)

    def in_blocks(self, ctx):
        return True

    def row_steps(self, ks):
        return (ks % self.every_row == 0) | (ks == self._steps)

    def block_flags(self, ctx, ks):
        return np.where(self.row_steps(ks), measure.STEP_ROW | measure.STEP_SPRINGS, 0)

    def block_next(self, k):
        cand = []
        for seq in (self.anim, self.cloth):
            i = bisect.bisect_right(seq, k)
            if i < len(seq):
                cand.append(seq[i])
        return min(cand) if cand else None

    def observe_block(self, ctx, blk):
        """The block's rows, from its probe values and the forces of its steps (measure._probe_force:
        the total force at the probe nodes as the step computed it; no total_force per row)."""
        idx = np.flatnonzero(self.row_steps(blk.ks))
        if idx.size:
            qi = [measure.ROW_QUANTITIES.index(q) for q in self.quantities]
            self.sink.values_block(blk.ks[idx], blk.t_new[idx], blk.positions, [blk.probes[:, q] for q in qi],
                                   blk.strain[idx], self.energy.block_rows(blk, idx))
        k, new = blk.k0 + blk.done, blk.state
        if k in self.anim_set:
            self.sink.animation_frame(k, new)
        if k in self.cloth_set:
            ctx.frames[k] = (new.t, new.x.copy())
        return None

    def _row(self, ctx, k, prev, new, failed=False):
        force = total_force(ctx.model, prev.x, prev.v, prev.t) if self.want_force else None
        self.sink.row(k, new, prev, force, ctx.springs_at(k, new.x)[0], self.energy.row(ctx, k, new),
                      failed=failed)

    def observe(self, ctx, k, prev, new):
        if ctx.failing is not None:      # the failing step is recorded by stopped(), marked
            return None
        if k % self.every_row == 0 or k == ctx.steps:
            self._row(ctx, k, prev, new)
        if k in self.anim_set:
            self.sink.animation_frame(k, new)
        if k in self.cloth_set:
            ctx.frames[k] = (new.t, new.x.copy())
        return None

    def stopped(self, ctx, k, state, finite):
        if finite:
            self._row(ctx, k, ctx.prev, state, failed=True)
            self.sink.animation_frame(k, state)
            ctx.frames[k] = (state.t, state.x.copy())
        else:
            ctx.frames[ctx.prev.step] = (ctx.prev.t, ctx.prev.x.copy())
        if len(ctx.frames) < 2 and self.cloth and 0 not in ctx.frames:   # no cloth time reached: the start too
            ctx.frames[0] = (ctx.built.state.t, ctx.built.state.x.copy())

    def finish(self, ctx, end):
        return {"cloth_panels": [float(ctx.frames[k][0]) for k in sorted(ctx.frames)] if self.cloth else None}
