"""Error against the reference: the rms, largest and last distance |x - x_ref| over all nodes at
the comparison times (a passed ReferenceTrack's step times, or the scene's own reference
integrated alongside the run), and the accuracy class: the rms error relative to the
reference's own motion (the rms distance of x_ref(t) from the initial state over the same times
and nodes; fuzzycloth.scene.record.Accuracy). Sees only the comparison steps."""
from __future__ import annotations

import numpy as np

from ..record import accuracy_class
from ..reference import comparison_times, integrator_for, match_steps
from .base import Monitor


class ReferenceErrorMonitor(Monitor):
    name = "reference"

    def __init__(self):
        self.track = self.integ = self.desc = self.failure = None
        self.cmp_k = np.zeros(0, dtype=np.int64)
        self.ci = 0
        self.sq = self.motion_sq = 0.0
        self.count = self.n_cmp = 0
        self.err_max, self.err_final, self.err_final_t = 0.0, None, None
        self.split = {"saturated": [0.0, 0], "not_saturated": [0.0, 0]}   # sum of d^2, count

    def start(self, ctx, state):
        scene, model = ctx.scene, ctx.model
        self.x0 = state.x.copy()
        self.node_sq = np.zeros(ctx.model.n_nodes)
        self.sink = ctx.options.sink
        self.track = ctx.options.track
        if self.track is not None:
            self.cmp_k, self.cmp_row = match_steps(self.track.times, ctx.dt, ctx.steps)
            self.desc = self.track.description
        else:
            self.cmp_t = comparison_times(scene)
            self.cmp_k = np.rint(self.cmp_t / ctx.dt).astype(np.int64)
            self.integ, self.desc, _, _ = integrator_for(scene, model, state, ctx.steps * ctx.dt)
        self.compare(ctx, 0, state.x, state)

    def next_step(self, k):
        i = int(np.searchsorted(self.cmp_k, k, side="right"))
        return int(self.cmp_k[i]) if i < len(self.cmp_k) and self.failure is None else None

    def compare(self, ctx, k, x, state=None):
        cmp_k = self.cmp_k
        while self.ci < len(cmp_k) and cmp_k[self.ci] < k:
            self.ci += 1
        if self.ci >= len(cmp_k) or cmp_k[self.ci] != k or self.failure is not None:
            return
        if self.track is not None:
            ref = np.asarray(self.track.positions[self.cmp_row[self.ci]])
        else:
            try:
                ref = self.integ.positions_at(self.cmp_t[self.ci])
            except Exception as e:      # the integrator gave up: the error is measured up to here
                self.failure = str(e)
                return
        n = ctx.model.n_nodes
        d = np.linalg.norm(x - ref, axis=1)
        sq = float(np.dot(d, d))
        mv = np.linalg.norm(ref - self.x0, axis=1)
        self.sq += sq
        self.motion_sq += float(np.dot(mv, mv))
        self.count += n
        self.node_sq += d * d
        self._split_saturated(ctx, d, state)
        self.err_max = max(self.err_max, float(d.max()) if n else 0.0)
        self.err_final = float(np.sqrt(sq / n)) if n else 0.0
        self.err_final_t = k * ctx.dt
        self.n_cmp += 1
        if self.sink is not None:
            self.sink.reference(k * ctx.dt, ref)
        self.ci += 1

    def _split_saturated(self, ctx, d, state):
        sat = ctx.monitor("saturation")
        if sat is None or state is None or getattr(state, "f_eff", None) is None:
            return
        free = ~ctx.model.pinned_mask(state.t)
        u = np.asarray(state.f_eff, dtype=float) * sat.scale
        beyond = ((u < sat.lo) | (u > sat.hi)).any(axis=1)
        for name, sel in (("saturated", beyond & free), ("not_saturated", ~beyond & free)):
            self.split[name][0] += float(np.dot(d[sel], d[sel]))
            self.split[name][1] += int(sel.sum())

    def _effects(self, ctx) -> dict:
        out = {}
        (s_sq, s_n), (r_sq, r_n) = self.split["saturated"], self.split["not_saturated"]
        if s_n and r_n:
            out.update(error_rms_saturated=float(np.sqrt(s_sq / s_n)), error_rms_not_saturated=float(np.sqrt(r_sq / r_n)))
        frozen = getattr(ctx.monitor("stillness"), "frozen_nodes", None)
        free = getattr(ctx.monitor("stillness"), "free_nodes", None)
        if frozen is not None and self.n_cmp and frozen.any() and (free & ~frozen).any():
            rest = free & ~frozen
            out.update(error_rms_frozen=float(np.sqrt(self.node_sq[frozen].sum() / (frozen.sum() * self.n_cmp))),
                       error_rms_not_frozen=float(np.sqrt(self.node_sq[rest].sum() / (rest.sum() * self.n_cmp))))
        return out

    def observe(self, ctx, k, prev, new):
        self.compare(ctx, k, new.x, new)
        return None

    def stopped(self, ctx, k, state, finite):
        if finite:
            self.compare(ctx, k, state.x, state)

    def finish(self, ctx, end):
        extra = f" ({self.integ.evaluations()} evaluations)" if self.integ is not None else ""
        upto = f" up to t = {self.err_final_t:.6g} s" if self.err_final_t is not None else ""
        reference = f"{self.desc}{extra}, compared at {self.n_cmp} times{upto}, all nodes"
        if self.failure:
            reference += f"; {self.failure}"
        rms = float(np.sqrt(self.sq / self.count)) if self.count else None
        motion = float(np.sqrt(self.motion_sq / self.count)) if self.count else None
        rel = (rms / motion if motion else (0.0 if rms == 0 else float("inf"))) if rms is not None else None
        cls = accuracy_class(rel)
        if cls is not None:
            ctx.note(f"accuracy {cls.value} (rms error {rel:.2g} of the reference's motion)")
        return {"error_rms": rms, "error_final": self.err_final, "error_final_time": self.err_final_t,
                "error_max": self.err_max if self.count else None, "error_compared_times": self.n_cmp,
                "reference": reference, "reference_failure": self.failure, "reference_motion_rms": motion,
                "error_relative": rel, "accuracy": cls, **self._effects(ctx)}
