"""Error against the reference: the rms, largest and last distance |x - x_ref| over all nodes at
the comparison times (a passed ReferenceTrack's step times, or the scene's own reference
integrated alongside the run), and the accuracy class: the rms error relative to the
reference's own motion (the rms distance of x_ref(t) from the initial state over the same times
and nodes; fuzzycloth.scene.record.Accuracy). Sees only the comparison steps.

Beside the error, two measures of motion the reference says should not be there:

* **jitter**: the frame-to-frame acceleration (the second difference of positions over three
  consecutive comparison times), rms over nodes and frames, of the run and of the reference;
  `jitter_ratio` is the run's over the reference's (about 1 for a step that follows the motion,
  large for one that shakes from frame to frame).
* **kinetic energy at the end against the reference's**: the run's kinetic energy at the last
  comparison time (the end of a run that finished) against the reference's at that time (its
  exact velocity when the reference is integrated alongside, the backward difference of its last
  two frames for a passed track). **unstable** when it exceeds KINETIC_EXCESS_FACTOR times the
  reference's, the reference's own being at least KINETIC_FLOOR_SHARE of the largest kinetic
  energy it had over the compared times: a reference that happens to be at rest at the end is
  no cause to call a moving cloth unstable."""
from __future__ import annotations

import numpy as np

from ..outcome import KINETIC_EXCESS_FACTOR, KINETIC_FLOOR_SHARE
from ..record import Outcome, accuracy_class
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
        self.frames = []                          # the last two compared (t, x, x_ref), for the jitter
        self.jitter_sq = self.jitter_ref_sq = 0.0
        self.jitter_count = 0
        self.ke = None                            # (t, the run's, the reference's) kinetic energy at the last compared time
        self.ke_ref_peak = 0.0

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
        n = ctx.model.n_nodes
        v_ref = None
        if self.track is not None:
            ref = np.asarray(self.track.positions[self.cmp_row[self.ci]])
        else:
            try:
                y = self.integ.state_at(self.cmp_t[self.ci])
            except Exception as e:      # the integrator gave up: the error is measured up to here
                self.failure = str(e)
                return
            ref, v_ref = y[: 3 * n].reshape(n, 3), y[3 * n:].reshape(n, 3)
        self._motion(ctx, k * ctx.dt, x, ref, v_ref, state)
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

    def _motion(self, ctx, t, x, ref, v_ref, state):
        """Jitter (second differences over the last three compared frames) and kinetic energies."""
        m = ctx.model.mass
        frames = self.frames
        if v_ref is None and frames:      # a track: the backward difference of its last two frames
            t1, _, r1 = frames[-1]
            v_ref = (ref - r1) / (t - t1) if t > t1 else None
        if v_ref is not None:
            ke_ref = 0.5 * float(np.sum(m * np.einsum("na,na->n", v_ref, v_ref)))
            self.ke_ref_peak = max(self.ke_ref_peak, ke_ref)
            if state is not None:
                ke = 0.5 * float(np.sum(m * np.einsum("na,na->n", state.v, state.v)))
                self.ke = (t, ke, ke_ref)
        if len(frames) == 2:
            (t0, x0, r0), (t1, x1, r1) = frames
            if t1 > t0 and t > t1:
                c = 2.0 / (t - t0)
                a = c * ((x - x1) / (t - t1) - (x1 - x0) / (t1 - t0))
                a_ref = c * ((ref - r1) / (t - t1) - (r1 - r0) / (t1 - t0))
                self.jitter_sq += float(np.einsum("na,na->", a, a))
                self.jitter_ref_sq += float(np.einsum("na,na->", a_ref, a_ref))
                self.jitter_count += x.shape[0]
            frames.pop(0)
        frames.append((t, np.array(x, dtype=float), np.array(ref, dtype=float)))

    def _kinetic_verdict(self, ctx, end) -> dict:
        out = {"jitter_rms": None, "jitter_reference_rms": None, "jitter_ratio": None,
               "final_kinetic_energy_reference": None}
        if self.jitter_count:
            j, jr = np.sqrt(self.jitter_sq / self.jitter_count), np.sqrt(self.jitter_ref_sq / self.jitter_count)
            out.update(jitter_rms=float(j), jitter_reference_rms=float(jr),
                       jitter_ratio=float(j / jr) if jr > 0 else None)
        if self.ke is None:
            return out
        t, ke, ke_ref = self.ke
        out["final_kinetic_energy_reference"] = ke_ref
        at_end = end.failure is None and abs(t - end.final.t) <= 1e-9 * max(1.0, abs(t))
        if not at_end or self.failure or not np.isfinite(ke):
            return out
        scale = max(ke_ref, KINETIC_FLOOR_SHARE * self.ke_ref_peak)
        if scale > 0.0 and ke > KINETIC_EXCESS_FACTOR * scale:   # a reference that never moves gives no scale
            ctx.find(Outcome.UNSTABLE,
                     f"the cloth moves faster than the reference says: kinetic energy {ke:.3g} at the end, the "
                     f"reference's {ke_ref:.3g} (x{ke / scale:.3g}"
                     + (f" of {100 * KINETIC_FLOOR_SHARE:g} % of its peak {self.ke_ref_peak:.3g}" if scale > ke_ref else "")
                     + f"; threshold x{KINETIC_EXCESS_FACTOR:g})")
        return out

    def _split_saturated(self, ctx, d, state):
        sat = ctx.monitor("saturation")
        if sat is None or state is None or getattr(state, "f_eff", None) is None:
            return
        free = ~ctx.model.pinned_mask(state.t)
        beyond = sat.beyond_nodes(ctx, state)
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
                "error_relative": rel, "accuracy": cls, **self._effects(ctx), **self._kinetic_verdict(ctx, end)}
