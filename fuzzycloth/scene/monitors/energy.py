"""Energy and work: the kinetic, spring and gravity energies, the work of the non-conservative
forces (wind, drag, spring damping) step by step, their balance B = E - E0 - W, and the energy
criterion of numerical instability.

Drag and spring damping can only take energy out. A step in which their work (summed over the
nodes) is positive moved the cloth against its own velocity: energy the step made, not energy
the forces gave. That work is the step's own gain: it is left out of W (so the balance counts
it) and out of the energy exchanged, and summed on its own (`gain_drag`, `gain_spring_damping`
in `energy_final`); **unstable** also when that gain passes DISSIPATIVE_GAIN_SHARE of the
energy exchanged. `work_drag` and `work_spring_damping` stay the net work, as measured.

**unstable**: at the end of the run the balance exceeds ENERGY_GAIN_SHARE of the energy
exchanged over the run,

    X(t) = K(0) + V_spring(0) + max(0, max_{s <= t} (V_gravity(0) - V_gravity(s))) + sum |dW|,

the energy the run was given (its initial kinetic and elastic energy, the gravity energy it has
released at most, and every joule of work in or out, the step's own gain from drag and damping
left out). A stepper that conserves energy up to its
truncation error keeps B/X small (symplectic Euler: O(dt), oscillating); one that pumps energy
into the cloth (forward Euler past its stability limit) makes B grow without bound long before a
NaN. The criterion needs no strain limit: it is the same for every scene and every study. Energy
lost (B < 0: implicit Euler's numerical damping) is never unstable.

Work is summed every step (a fused pass over the nodes, shared with the divergence monitor);
the energies are state functions, so they are exact wherever they are sampled. Without wind,
drag or spring damping there is no work to sum, and the monitor does not hold a block stepper
back (WHEN_SEEN). In compiled blocks (fuzzycloth.scene.blocks) the block's per-step sums give
the same work, step by step (observe_block); spring damping's work is not among them, and keeps
such a run stepping one by one. The verdict reads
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
from .base import EVERY_STEP, WHEN_SEEN, Monitor

#: unstable when E - E0 - W exceeds this share of the energy exchanged
from ..outcome import DISSIPATIVE_GAIN_SHARE, ENERGY_GAIN_SHARE  # noqa: E402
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
        self.every = EVERY_STEP if (self.winds or self.drag_c or self.spring_damping) else WHEN_SEEN
        self.work = {"wind": 0.0, "drag": 0.0, "spring_damping": 0.0}
        self.gain = {"drag": 0.0, "spring_damping": 0.0}   # positive work of a dissipative force: the step's own
        self.moved = 0.0                           # sum |dW| over the steps (the step's own gain left out)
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
        self.sample_every = max(strain.every, 1) if strain is not None else 1

    def energies(self, ctx, state) -> dict:
        m = ctx.model
        spring = ctx.springs_at(state.step, state.x)[2]       # shared with the strain monitor at that step
        ke, pe = measure.node_energies(state.x, state.v, m.mass, ctx.gravity)
        return {"kinetic": ke, "spring": spring, "gravity": pe}

    def given(self) -> float:
        """The work the forces did on the cloth: W without the step's own gain from drag and damping."""
        return sum(self.work.values()) - sum(self.gain.values())

    def exchanged(self) -> float:
        return self.start_exchange + max(0.0, self.g0 - self.g_min) + self.moved

    def observe(self, ctx, k, prev, new):
        _, sdx, vdx, ke, pe = ctx.nodes_at(k, prev, new)
        w_wind = 0.0
        for w, vec in self.winds:      # (the dot product written out: the same sums as observe_block's)
            w_wind += w.magnitude_factor(prev.t) * ((vec[0] * sdx[0] + vec[1] * sdx[1]) + vec[2] * sdx[2])
        w_drag = -self.drag_c * vdx
        w_sd = 0.0
        if self.spring_damping:
            w_sd = diag.step_work(ctx.model, prev.x, prev.v, prev.t, new.x - prev.x)["spring_damping"]
        self.work["wind"] += w_wind
        self.work["drag"] += w_drag
        self.work["spring_damping"] += w_sd
        moved = abs(w_wind)
        for name, w in (("drag", w_drag), ("spring_damping", w_sd)):
            if w > 0.0:
                self.gain[name] += w
            else:
                moved -= w
        self.moved += moved
        if pe < self.g_min:
            self.g_min = pe
        if k % self.sample_every == 0:
            spring = ctx.springs_at(k, new.x)[2]
            b = ke + spring + pe - self.e0 - self.given()
            x = self.exchanged()
            share = b / max(x, self.floor)
            if share > self.worst[0]:
                self.worst = (share, new.t, x)
        return None

    def in_blocks(self, ctx):
        return None if self.spring_damping else True      # spring damping's work: diag.step_work, per step

    def block_flags(self, ctx, ks):
        return np.where(ks % self.sample_every == 0, measure.STEP_SPRINGS, 0)

    def observe_block(self, ctx, blk):
        """observe over a block's steps, from its per-step measures, with observe's arithmetic
        element by element (running sums as sequential cumulative sums, the largest share the
        first of the largest, as step by step); the work after each step is kept for the block's
        energy rows (block_rows)."""
        done = blk.done
        sdx, pe = blk.sdx, blk.pe
        w_wind = np.zeros(done)
        for w, vec in self.winds:
            factor = np.array([w.magnitude_factor(t) for t in blk.t_prev.tolist()])
            w_wind += factor * ((vec[0] * sdx[:, 0] + vec[1] * sdx[:, 1]) + vec[2] * sdx[:, 2])
        w_drag = -self.drag_c * blk.vdx
        w_sd = np.zeros(done)
        work = self.work
        cum = {name: np.cumsum(np.concatenate(([work[name]], w)))[1:]
               for name, w in (("wind", w_wind), ("drag", w_drag), ("spring_damping", w_sd))}
        # as observe: a dissipative force's positive work is the step's own gain, its negative work is moved
        gains = {name: np.where(w > 0.0, w, 0.0) for name, w in (("drag", w_drag), ("spring_damping", w_sd))}
        gain = {name: np.cumsum(np.concatenate(([self.gain[name]], g)))[1:] for name, g in gains.items()}
        step_moved = (np.abs(w_wind) - np.where(w_drag > 0.0, 0.0, w_drag)) - np.where(w_sd > 0.0, 0.0, w_sd)
        moved = np.cumsum(np.concatenate(([self.moved], step_moved)))[1:]
        g_min = np.fmin.accumulate(np.concatenate(([self.g_min], pe)))[1:]      # NaN passed over, as pe < g_min
        self.block_work = cum
        self.block_gain = gain
        sel = blk.ks % self.sample_every == 0
        if sel.any():
            b = ((blk.ke[sel] + blk.spring_energy[sel]) + pe[sel]) - self.e0 - \
                ((((0.0 + cum["wind"][sel]) + cum["drag"][sel]) + cum["spring_damping"][sel])
                 - ((0.0 + gain["drag"][sel]) + gain["spring_damping"][sel]))
            x = (self.start_exchange + np.fmax(0.0, self.g0 - g_min[sel])) + moved[sel]
            share = b / np.where(self.floor > x, self.floor, x)
            seen = np.where(np.isnan(share), -np.inf, share)
            j = int(np.argmax(seen))
            if seen[j] > self.worst[0]:
                self.worst = (float(share[j]), float(blk.t_new[sel][j]), float(x[j]))
        for name in work:
            work[name] = float(cum[name][-1])
        for name in self.gain:
            self.gain[name] = float(gain[name][-1])
        self.moved = float(moved[-1])
        self.g_min = float(g_min[-1])
        return None

    def block_rows(self, blk, idx) -> dict:
        """The energy rows (ENERGY_COLUMNS -> values) of steps idx of the last block (as row)."""
        ke, sp, pe = blk.ke[idx], blk.spring_energy[idx], blk.pe[idx]
        w, g = self.block_work, self.block_gain
        ww, wd, ws = w["wind"][idx], w["drag"][idx], w["spring_damping"][idx]
        given = (((0.0 + ww) + wd) + ws) - ((0.0 + g["drag"][idx]) + g["spring_damping"][idx])
        return {"kinetic": ke, "spring": sp, "gravity": pe, "work_wind": ww, "work_drag": wd,
                "work_spring_damping": ws, "balance": ((ke + sp) + pe) - self.e0 - given}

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
        e["balance"] = (e["kinetic"] + e["spring"] + e["gravity"]) - self.e0 - self.given()
        return e

    def finish(self, ctx, end):
        e = self._with_work(self.energies(ctx, end.final))
        x = self.exchanged()
        share = e["balance"] / max(x, self.floor)
        if share > self.worst[0]:
            self.worst = (share, end.final.t, x)
        e["total"] = e["kinetic"] + e["spring"] + e["gravity"]
        e["initial_total"] = self.e0
        e["gain_drag"], e["gain_spring_damping"] = self.gain["drag"], self.gain["spring_damping"]
        gain = sum(self.gain.values())
        gain_share = gain / max(x, self.floor)
        peak, t, _ = self.worst
        if share > ENERGY_GAIN_SHARE:
            ctx.find(Outcome.UNSTABLE,
                     f"the cloth gained energy it was never given: E - E0 - W = {e['balance']:.3g} at the end, "
                     f"{100 * share:.3g} % of the energy exchanged ({x:.3g}; threshold {100 * ENERGY_GAIN_SHARE:g} %)")
        elif gain_share > DISSIPATIVE_GAIN_SHARE:
            ctx.find(Outcome.UNSTABLE,
                     f"drag and damping put energy in: {gain:.3g} of positive work in the steps where they pushed "
                     f"the cloth along its velocity (drag {self.gain['drag']:.3g}, spring damping "
                     f"{self.gain['spring_damping']:.3g}), {100 * gain_share:.3g} % of the energy exchanged ({x:.3g}; "
                     f"threshold {100 * DISSIPATIVE_GAIN_SHARE:g} %)")
        else:
            ctx.note(f"energy gained {100 * max(share, 0.0):.2g} % of the energy exchanged"
                     + (f", {100 * gain_share:.2g} % by drag or damping" if gain else ""))
        note = None
        if not np.isfinite(e["kinetic"]):
            note = f"the kinetic energy at step {end.final.step} overflows float range"
        if end.failure is not None and end.final.step < end.failure["step"]:
            note = (note + "; " if note else "") + (f"the state at the failing step {end.failure['step']} is not "
                                                   f"recorded; the values are those of step {end.final.step}")
        return {"energy_final": e, "final_kinetic_energy": e["kinetic"], "final_kinetic_energy_note": note,
                "energy_gain_share": float(share), "energy_exchanged": float(x), "energy_gain_peak": float(peak),
                "energy_dissipative_gain_share": float(gain_share),
                "energy_gain_peak_time": float(t)}
