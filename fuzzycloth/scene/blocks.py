"""Runs in compiled blocks: many steps of a stencil grid in one compiled call that also computes
what the run's monitors measure at each step (monitors.measure._watched_steps), returned as
per-step arrays of one block (a StepBlock) that the monitors read (Monitor.observe_block).

Set up once per run (BlockRunner): the kernels' buffers, bands and constants, two state buffers
the steps alternate between, and the per-step arrays of a block of at most `cap` steps (memory
does not grow with the run: each block's arrays are read by the monitors, and the recorded rows
streamed to the sink, before the next block overwrites them).

A block stops before a step it cannot judge (a refused controller input, a non-finite value, a
strain past the limit); the engine takes that step on its own, through the stepper and the
monitors' observe, as a run stepping one by one does. `advance_numpy` is the plain twin of
BlockRunner.advance: the stepper's single steps and the measures' numpy twins.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.contract import ControllerError
from ..plant import kernels as K
from ..plant.model import ClothModel, ClothState
from .monitors import measure as M

#: steps of a block at most (its per-step arrays are this long)
MAX_BLOCK = 256
#: bytes of the recorded positions of a block at most (a memory sink keeps every position)
MAX_FULL_BYTES = 16 << 20
#: the stillness counts of a run without the stillness monitor: column-major as the monitor's (a
#: (1, 3) array would be typed row-major, and the block kernel compiled again for it)
_NO_COUNTS = np.zeros((2, 3), dtype=np.int32, order="F")


def block_mode(stepper, model):
    """(kernels.STENCIL_* mode, gain, compiled curve) of a stepper the block kernels can step on
    this model, or None (then the run steps one by one)."""
    from ..plant import steppers as S
    if not (K.fast() and isinstance(model, ClothModel) and model.n_springs and model.stencil is not None
            and not K.static_terms(model)[3] and not model.stencil.damped):
        return None
    if stepper is S.symplectic_euler:
        return K.STENCIL_SYMPLECTIC, 0.0, None
    if stepper is S.forward_euler:
        return K.STENCIL_FORWARD, 0.0, None
    controller = getattr(stepper, "controller", None)
    from ..control.controllers import CurveController, LinearController
    if type(controller) is LinearController and np.ndim(controller.gain) == 0:
        return K.STENCIL_LINEAR, float(controller.gain), None
    if type(controller) is CurveController:
        return K.STENCIL_CURVE, 0.0, controller.compiled
    return None


@dataclass
class StepBlock:
    """Steps k0 + 1 .. k0 + done of a run, measured. Per step i (step ks[i]): t_prev[i] the time
    the step started from; sdx[i] the sum of its dx (3,), vdx[i] sum v . dx, ke[i] and pe[i] the
    kinetic and gravity energy after it (monitors.measure.node_pass); strain[i], strain_nodes[i],
    spring_energy[i] the spring pass (where asked for, else NaN); beyond[i] the saturation count.
    Rows (row_steps): probes[r, q] the probe nodes' ROW_QUANTITIES[q], positions[r] every
    position (a memory sink; a fresh array of this block, which the sink may keep). `state` is the
    state after the block, `stopped` why it ended early."""
    k0: int
    done: int
    ks: np.ndarray
    t_prev: np.ndarray
    t_new: np.ndarray
    sdx: np.ndarray
    vdx: np.ndarray
    ke: np.ndarray
    pe: np.ndarray
    strain: np.ndarray
    strain_nodes: np.ndarray
    spring_energy: np.ndarray
    beyond: np.ndarray
    row_steps: np.ndarray
    probes: np.ndarray
    positions: np.ndarray | None
    state: ClothState
    stopped: int


class BlockRunner:
    """The compiled block of one run (see the module docstring). `flags_for(ks)` gathers the
    per-step measures the monitors ask for (Monitor.block_flags)."""

    def __init__(self, ctx, mode, gain, curve, cap=MAX_BLOCK):
        model = self.model = ctx.model
        st = model.stencil
        N = model.n_nodes
        self.ctx, self.mode, self.gain, self.curve = ctx, int(mode), float(gain), curve
        self.dt = ctx.dt
        sink = ctx.options.sink if ctx.monitor("recording") is not None else None
        self.nodes = np.asarray(getattr(sink, "nodes", ()) or (), dtype=np.int64)
        self.keep_positions = bool(getattr(sink, "keeps_positions", False))
        self.cap = max(1, int(cap))
        if self.keep_positions:
            self.cap = max(1, min(self.cap, MAX_FULL_BYTES // (24 * N)))
        cap = self.cap
        # the kernels' set-up, once per run
        self.nthr, self.work = K._stencil_setup(model)
        self.grid = K._grid(model)
        self.bufs = [np.empty((N, 3), order="F") for _ in range(6)]
        self.ext = M.spring_pass_buffer(st)
        self.wrow = np.zeros((1, 3))
        ext = K.external(model, 0.0)
        self.g = np.asarray(ext.g, dtype=float).copy()
        self.drag = float(ext.drag)
        self.winds = K.static_terms(model)[2]
        self.gusty = any(w.gust_amplitude != 0.0 for w in self.winds)
        self.release = np.unique(model._pin_release[np.isfinite(model._pin_release)])
        self.tables = K.curve_tables(curve)
        strain = ctx.monitor("strain")
        self.limit = float(strain.limit) if strain is not None else np.inf
        still = ctx.monitor("stillness")
        self.still = still
        self.still_arrays = ((still.still, still.longest) if still is not None
                             else (_NO_COUNTS, _NO_COUNTS))
        sat = self.sat = ctx.monitor("saturation")
        self.sat_prm = (sat.scale, sat.lo, sat.hi) if sat is not None and not sat.per_input else (1.0, 0.0, 0.0)
        # the per-step arrays of a block
        P = len(self.nodes)
        self.sums = np.empty((cap, 8))
        self.springs = np.empty((cap, 4))
        self.beyond = np.zeros(cap, dtype=np.int64)
        self.probes = np.empty((cap, len(M.ROW_QUANTITIES), max(P, 1), 3))
        self.full = np.empty((0, N, 3))      # a memory sink's positions: its rows_buffer, block by block

    def flags_for(self, ks: np.ndarray) -> np.ndarray:
        flags = np.zeros(len(ks), dtype=np.int64)
        for m in self.ctx.monitors:
            f = getattr(m, "block_flags", None)
            if f is not None:
                flags |= f(self.ctx, ks)
        return flags

    def _times(self, state, n):
        ts = np.empty(n + 1)
        ts[0] = state.t
        ts[1:] = self.dt
        np.cumsum(ts, out=ts)        # sequential sums: the t of n single steps, bit for bit
        if self.release.size:        # a block never spans a pin release (the pinned set is fixed in it)
            seg = np.searchsorted(self.release, ts[:n], side="right")
            cut = np.flatnonzero(np.diff(seg))
            if cut.size:
                n = int(cut[0]) + 1
                ts = ts[:n + 1]
        return ts, n

    def _wind(self, ts, n):
        if not self.gusty:
            return K.external(self.model, float(ts[0])).wind.reshape(1, 3)
        wind = np.zeros((n, 3))
        for w in self.winds:
            wind += np.array([w.force_vector(float(t)) for t in ts[:n]])
        return wind

    def advance(self, state: ClothState, n: int) -> StepBlock:
        """Up to n steps from `state` (step k0 = state.step), measured."""
        model, st = self.model, self.model.stencil
        n = min(int(n), self.cap)
        ts, n = self._times(state, n)
        k0 = int(state.step)
        ks = np.arange(k0 + 1, k0 + n + 1)
        flags = self.flags_for(ks)
        winds = np.ascontiguousarray(self._wind(ts, n), dtype=float)
        pinned = K._pin_flags(model, model._pinned(float(ts[0])))
        prm = K.step_params(self.g, self.drag, self.dt, None, self.gain, self.curve)
        x, v, f = K._f(state.x), K._f(state.v), K._f(state.f_eff)
        xa, va, fa, xb, vb, fb = self.bufs
        free = ~pinned
        still, longest = self.still_arrays
        self.springs[:n] = np.nan
        if self.keep_positions:      # written in place into a memory sink's kept positions
            self.full = self.ctx.options.sink.rows_buffer(int(np.count_nonzero(flags & M.STEP_ROW)), model.n_nodes)
        done, why = M._watched_steps(
            self.nthr > 1, n, self.mode, x, v, f, xa, va, fa, xb, vb, fb, K._EMPTY_F, K._EMPTY, self.grid, st.offsets,
            pinned, prm, winds, self.tables, self.work, flags,
            self.limit, self.ext, self.still is not None, float(getattr(self.still, "move_tol", 0.0)),
            float(getattr(self.still, "force_tol", 0.0)), still, longest, self.sat is not None, free,
            float(self.sat_prm[0]), float(self.sat_prm[1]), float(self.sat_prm[2]), self.nodes, self.g, self.wrow,
            self.sums, self.springs, self.beyond, self.probes, self.full)
        done = int(done)
        if done == 0:
            out = state
        else:
            src = (xa, va, fa) if (done - 1) % 2 == 0 else (xb, vb, fb)
            out = ClothState(x=np.array(src[0], order="F"), v=np.array(src[1], order="F"),
                             f_eff=np.array(src[2], order="F"), t=float(ts[done]), step=k0 + done)
        return self._block(k0, done, ks[:done], ts, flags[:done], out, int(why))

    def _block(self, k0, done, ks, ts, flags, out, why):
        s = self.sums[:done]
        g = self.g
        pe = -(s[:, 5] * float(g[0]) + s[:, 6] * float(g[1]) + s[:, 7] * float(g[2]))
        rows = int(np.count_nonzero(flags & M.STEP_ROW))
        sp = self.springs[:done]
        return StepBlock(
            k0=k0, done=done, ks=ks, t_prev=ts[:done], t_new=ts[1:done + 1], sdx=s[:, 0:3], vdx=s[:, 3],
            ke=0.5 * s[:, 4], pe=pe, strain=sp[:, 0], strain_nodes=sp[:, 1:3], spring_energy=sp[:, 3],
            beyond=self.beyond[:done], row_steps=ks[(flags & M.STEP_ROW) != 0], probes=self.probes[:rows],
            positions=self.full[:rows] if self.keep_positions else None, state=out, stopped=why)


def advance_numpy(runner: BlockRunner, stepper, state: ClothState, n: int) -> StepBlock:
    """BlockRunner.advance in plain steps: the stepper's single steps (each a kernel call of its
    own) and the numpy twins of the measures (monitors.measure), into the same StepBlock. The
    compiled block is tested against it; it updates the same stillness counts."""
    model, dt = runner.model, runner.dt
    n = min(int(n), runner.cap)
    ts, n = runner._times(state, n)
    k0 = int(state.step)
    ks = np.arange(k0 + 1, k0 + n + 1)
    flags = runner.flags_for(ks)
    free = ~model.pinned_mask(float(ts[0]))
    still = runner.still
    runner.springs[:n] = np.nan
    if runner.keep_positions:
        runner.full = np.empty((int(np.count_nonzero(flags & M.STEP_ROW)), model.n_nodes, 3))
    prev, r, why, done = state, 0, M.BLOCK_DONE, n
    for s in range(n):
        try:
            new = stepper(model, prev, dt)
        except ControllerError:      # a refused input: the caller's single step raises it
            done, why = s, M.BLOCK_STEP_FAILS
            break
        if M.first_nonfinite_numpy(new.x, new.v) >= 0:
            done, why = s, M.BLOCK_STEP_FAILS
            break
        if flags[s] & M.STEP_SPRINGS:
            ms, w, e = M.spring_pass_numpy(new.x, model.spring_i, model.spring_j, model.rest_length,
                                           model.stiffness)
            if flags[s] & M.STEP_LIMIT and ms > runner.limit:
                done, why = s, M.BLOCK_STRAIN
                break
            runner.springs[s] = (ms, model.spring_i[w], model.spring_j[w], e)
        bad, sdx, vdx, ke, pe = M.node_pass_numpy(prev.x, new.x, prev.v, new.v, model.mass, runner.g)
        runner.sums[s, :3], runner.sums[s, 3], runner.sums[s, 4] = sdx, vdx, 2.0 * ke
        runner.sums[s, 5:8] = (model.mass[:, None] * new.x).sum(axis=0)
        if still is not None:
            M.stillness_numpy(prev.x, new.x, prev.f_eff, new.f_eff, still.move_tol, still.force_tol, still.still,
                              still.longest)
        if runner.sat is not None:
            runner.beyond[s] = M.beyond_count_numpy(new.f_eff, free, *runner.sat_prm)
        if flags[s] & M.STEP_ROW:
            nodes = runner.nodes
            if len(nodes):
                runner.probes[r, 0] = new.x[nodes]
                runner.probes[r, 1] = new.v[nodes]
                runner.probes[r, 2] = new.x[nodes] - prev.x[nodes]
                runner.probes[r, 3] = new.f_eff[nodes]
                runner.probes[r, 4] = M.probe_force_numpy(model, prev.x, prev.v, prev.t, nodes)
            if runner.keep_positions:
                runner.full[r] = new.x
            r += 1
        prev = new
    out = prev if done else state
    return runner._block(k0, done, ks[:done], ts, flags[:done], out, why)
