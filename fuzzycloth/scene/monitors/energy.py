"""Energy and work: the kinetic, spring and gravity energies, the work of the non-conservative
forces (wind, drag, spring damping) step by step, their balance B = E - E0 - W, and the energy
criterion of numerical instability.

**unstable**: at the end of the run the balance exceeds ENERGY_GAIN_SHARE of the energy
exchanged over the run,

    X(t) = K(0) + V_spring(0) + max(0, max_{s <= t} (V_gravity(0) - V_gravity(s))) + sum |dW|,

the energy the run was given (its initial kinetic and elastic energy, the gravity energy it has
released at most, and every joule of work in or out). A stepper that conserves energy up to its
truncation error keeps B/X small (symplectic Euler: O(dt), oscillating); one that pumps energy
into the cloth (forward Euler past its stability limit) makes B grow without bound long before a
NaN. The criterion needs no strain limit: it is the same for every scene and every study. Energy
lost (B < 0: implicit Euler's numerical damping) is never unstable.

Work is summed every step (a fused pass over the nodes, shared with the divergence monitor);
the energies are state functions, so they are exact wherever they are sampled. The verdict reads
the balance at the end (`energy_gain_share`): judged at one instant of the first steps it would
call forward Euler's first step unstable (its velocity leads its position by a step, so K(dt) >
0 before any gravity energy is released: B/X is O(1) when X is still ~0), and an energy gain
that grows (the instability) is largest at the end anyway. The largest B/X seen (checked every
`sample_every` steps: the strain monitor's cadence, whose spring pass gives the spring energy of
the same step) is reported beside it (`energy_gain_peak`, with its time).
"""
from __future__ import annotations

import numpy as np

from ...plant import diagnostics as diag
from ...plant.forces import Drag, Wind
from ..record import Outcome
from . import measure
from .base import EVERY_STEP, Monitor

#: unstable when E - E0 - W exceeds this share of the energy exchanged
from ..outcome import ENERGY_GAIN_SHARE  # noqa: E402
ENERGY_COLUMNS = ("kinetic", "spring", "gravity", "work_wind", "work_drag", "work_spring_damping", "balance")


class EnergyMonitor(Monitor):
    name = "energy"
    every = EVERY_STEP
    sample_every = 1

    def start(self, ctx, state):
        m = ctx.model
        self.winds = [(w, np.asarray(w.vector, dtype=float)) for w in m.force_terms(Wind)]
        self.drag_c = float(sum(d.c for d in m.force_terms(Drag)))
        self.spring_damping = bool(m.n_springs and m.has_spring_damping)
        self.work = {"wind": 0.0, "drag": 0.0, "spring_damping": 0.0}
        self.moved = 0.0                           # sum |dW| over the steps
        e = self.energies(ctx, state)
        self.e0 = e["kinetic"] + e["spring"] + e["gravity"]
        self.start_exchange = e["kinetic"] + e["spring"]
        self.g0 = e["gravity"]
        self.g_min = e["gravity"]
        spacing = float(ctx.scene.data["cloth"]["spacing"])
        from ..outcome import force_scale
        self.floor = 1e-12 + 1e-9 * m.n_nodes * force_scale(m) * spacing
        self.worst = (0.0, state.t, self.exchanged())      # (share, time, X) at the largest share
        strain = ctx.monitor("strain")
        self.sample_every = strain.every if strain is not None else 1

    def energies(self, ctx, state) -> dict:
        m = ctx.model
        spring = ctx.springs_at(state.step, state.x)[2]       # shared with the strain monitor at that step
        ke, pe = measure.node_energies(state.x, state.v, m.mass, ctx.gravity)
        return {"kinetic": ke, "spring": spring, "gravity": pe}

    def exchanged(self) -> float:
        return self.start_exchange + max(0.0, self.g0 - self.g_min) + self.moved

    def observe(self, ctx, k, prev, new):
        _, sdx, vdx, ke, pe = ctx.nodes_at(k, prev, new)
        w_wind = 0.0
        for w, vec in self.winds:
            w_wind += w.magnitude_factor(prev.t) * float(vec @ sdx)
        w_drag = -self.drag_c * vdx
        w_sd = 0.0
        if self.spring_damping:
            w_sd = diag.step_work(ctx.model, prev.x, prev.v, prev.t, new.x - prev.x)["spring_damping"]
        self.work["wind"] += w_wind
        self.work["drag"] += w_drag
        self.work["spring_damping"] += w_sd
        self.moved += abs(w_wind) + abs(w_drag) + abs(w_sd)
        if pe < self.g_min:
            self.g_min = pe
        if k % self.sample_every == 0:
            spring = ctx.springs_at(k, new.x)[2]
            b = ke + spring + pe - self.e0 - sum(self.work.values())
            x = self.exchanged()
            share = b / max(x, self.floor)
            if share > self.worst[0]:
                self.worst = (share, new.t, x)
        return None

    def row(self, ctx, k, state) -> dict:
        """The energy row of the state at step k (this step's work included)."""
        if k == 0:
            e = self.energies(ctx, state)
        else:
            _, _, _, ke, pe = ctx.nodes_at(k, None, state)
            e = {"kinetic": ke, "spring": ctx.springs_at(k, state.x)[2], "gravity": pe}
        return self._with_work(e)

    def _with_work(self, e: dict) -> dict:
        e["work_wind"], e["work_drag"], e["work_spring_damping"] = (self.work["wind"], self.work["drag"],
                                                                    self.work["spring_damping"])
        e["balance"] = (e["kinetic"] + e["spring"] + e["gravity"]) - self.e0 - sum(self.work.values())
        return e

    def finish(self, ctx, end):
        e = self._with_work(self.energies(ctx, end.final))
        x = self.exchanged()
        share = e["balance"] / max(x, self.floor)
        if share > self.worst[0]:
            self.worst = (share, end.final.t, x)
        e["total"] = e["kinetic"] + e["spring"] + e["gravity"]
        e["initial_total"] = self.e0
        peak, t, _ = self.worst
        if share > ENERGY_GAIN_SHARE:
            ctx.find(Outcome.UNSTABLE,
                     f"the cloth gained energy it was never given: E - E0 - W = {e['balance']:.3g} at the end, "
                     f"{100 * share:.3g} % of the energy exchanged ({x:.3g}; threshold {100 * ENERGY_GAIN_SHARE:g} %)")
        else:
            ctx.note(f"energy gained {100 * max(share, 0.0):.2g} % of the energy exchanged")
        note = None
        if not np.isfinite(e["kinetic"]):
            note = f"the kinetic energy at step {end.final.step} overflows float range"
        if end.failure is not None and end.final.step < end.failure["step"]:
            note = (note + "; " if note else "") + (f"the state at the failing step {end.failure['step']} is not "
                                                   f"recorded; the values are those of step {end.final.step}")
        return {"energy_final": e, "final_kinetic_energy": e["kinetic"], "final_kinetic_energy_note": note,
                "energy_gain_share": float(share), "energy_exchanged": float(x), "energy_gain_peak": float(peak),
                "energy_gain_peak_time": float(t)}
