"""Run a scene: step the plant, watch for divergence, measure the error against the reference as
the run goes, decide the outcome, and (for `fuzzycloth run`) stream the outputs to files.

One engine (`_execute`) serves three callers:

* `run_case(scene, reference=None, progress=False, want=())`: simulates, writes no files and
  returns a flat JSON-able dict (contract 2 of the team brief; used by studies);
* `run_scene(scene, out_dir)`: the CLI's `run`: probes.csv and energy.csv streamed as the run goes,
  cloth frames kept only at `cloth_times`, animation frames streamed to a temporary file, plots
  drawn afterwards from the files, summary.json;
* `simulate(scene)`: the in-memory Python API (RunResult with every recorded frame; for small
  scenes, and paper.py).

Memory of run_case and run_scene does not grow with the number of steps: nothing of size
steps x nodes is kept (the reference is integrated alongside the run, or read from a track).

A diverging run is a result: it stops at the first non-finite state or strain past the scene's
limit, records where and why in `failure`, and still writes every output. The failing step's
state is recorded (marked `failed` in the CSVs) when it is finite; a non-finite state is not,
and then the last row is the last finite state (`final_step` in the summary).
"""
from __future__ import annotations

import csv
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import TMP_MARK, write_text
from ..control.contract import ControllerError
from ..plant import diagnostics as diag
from ..plant.forces import total_force
from . import outcome as O
from .build import Built, build
from .config import Scene
from .reference import MAX_ERROR_FRAMES, comparison_times, integrator_for, match_steps  # noqa: F401

DEFAULT_MAX_STRAIN = 10.0      # 1000 %: far past anything a cloth survives
ANIMATION_FRAMES = 80          # frames of cloth.gif, chosen before the run
OUTPUT_NAMES = {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png", "strain.png", "cloth.png",
                "cloth.gif"}
ENERGY_COLUMNS = ("kinetic", "spring", "gravity", "work_wind", "work_drag", "work_spring_damping", "balance")


@dataclass
class RunResult:
    scene: Scene
    built: Built
    times: np.ndarray                       # recorded times
    steps: np.ndarray                       # recorded step numbers
    positions: np.ndarray                   # (T, N, 3) recorded positions
    probes: dict                            # quantity -> (T, P, 3)
    max_strain: np.ndarray                  # (T,)
    energy: dict                            # name -> (T,)
    step_seconds: np.ndarray                # wall time of each step
    failure: dict | None
    final_state: object
    peak_strain: float = 0.0                # largest |strain| seen, the failing step's included
    error: dict | None = None
    files: list = field(default_factory=list)
    info: dict = field(default_factory=dict)   # the run_case dict of this run


def _node_label(model, k: int) -> str:
    rows, cols = model.shape
    return f"({k // cols},{k % cols})"


# ---------------------------------------------------------------------------------------------
# sinks: where the recorded rows go
# ---------------------------------------------------------------------------------------------

def _probe_values(quantities, nodes, prev, s, force):
    out = []
    for q in quantities:
        if q == "position":
            out.append(s.x[nodes])
        elif q == "velocity":
            out.append(s.v[nodes])
        elif q == "displacement":
            out.append(s.x[nodes] - (prev.x[nodes] if prev is not None else s.x[nodes]))
        elif q == "effective_force":
            out.append(s.f_eff[nodes])
        elif q == "force":
            out.append(force[nodes] if force is not None else np.zeros((len(nodes), 3)))
    return out


class _MemorySink:
    """Keeps every recorded row in memory (simulate())."""

    def __init__(self, quantities, nodes):
        self.quantities, self.nodes = quantities, nodes
        self.times, self.steps, self.positions, self.strain, self.failed = [], [], [], [], []
        self.probes = {q: [] for q in quantities}
        self.energy = {k: [] for k in ENERGY_COLUMNS}
        self.ref = []

    def row(self, step, s, prev, force, strain, energy, failed=False):
        self.times.append(s.t)
        self.steps.append(step)
        self.positions.append(s.x.copy())
        self.strain.append(strain)
        self.failed.append(failed)
        for q, v in zip(self.quantities, _probe_values(self.quantities, self.nodes, prev, s, force)):
            self.probes[q].append(v)
        for k in ENERGY_COLUMNS:
            self.energy[k].append(energy[k])

    def reference(self, t, x):
        self.ref.append((t, x[self.nodes].copy()))

    def animation_frame(self, step, s):
        pass

    def close(self, ok=True):
        pass


class _StreamSink:
    """Streams probes.csv and energy.csv to temporary files in the output folder (renamed into
    place when the run ends) and animation frames to a temporary file; keeps only the reference
    at the probe nodes (at most MAX_ERROR_FRAMES rows) in memory."""

    def __init__(self, out: Path, model, quantities, nodes, labels, animate_steps=()):
        self.out, self.quantities, self.nodes = out, quantities, nodes
        self.ref = []
        self._tmp = {}
        header = ["step", "time"]
        for q in quantities:
            for (i, j) in labels:
                header += [f"{q}_{i}_{j}_{c}" for c in "xyz"]
        header += ["max_strain", "failed"]
        self._probes = self._open("probes.csv")
        self._pw = csv.writer(self._probes)
        self._pw.writerow(header)
        self._energy = self._open("energy.csv")
        self._ew = csv.writer(self._energy)
        self._ew.writerow(["step", "time", *ENERGY_COLUMNS, "failed"])
        self.rows = 0
        self.anim_steps = set(int(k) for k in animate_steps)
        self.anim_index = []                 # (step, time) of each frame in the file
        self.anim_lo = np.full(3, np.inf)
        self.anim_hi = np.full(3, -np.inf)
        self._anim = None
        if self.anim_steps:
            fd, self.anim_path = tempfile.mkstemp(prefix="fuzzycloth-frames-", suffix=".f64")
            self._anim = os.fdopen(fd, "wb")
        self.n_nodes = model.n_nodes

    def _open(self, name):
        # named as atomic.py names its temporaries, so a killed run's are recognised and cleaned (outdir.py)
        fd, tmp = tempfile.mkstemp(dir=self.out, prefix=f".{Path(name).stem}{TMP_MARK}", suffix=".csv")
        self._tmp[name] = tmp
        return os.fdopen(fd, "w", newline="", encoding="utf-8")

    def row(self, step, s, prev, force, strain, energy, failed=False):
        row = [int(step), f"{s.t:.10g}"]
        for v in _probe_values(self.quantities, self.nodes, prev, s, force):
            row += [f"{a:.10g}" for a in v.ravel()]
        row += [f"{strain:.10g}", int(failed)]
        self._pw.writerow(row)
        self._ew.writerow([int(step), f"{s.t:.10g}", *(f"{energy[k]:.10g}" for k in ENERGY_COLUMNS), int(failed)])
        self.rows += 1

    def reference(self, t, x):
        self.ref.append((t, x[self.nodes].copy()))

    def animation_frame(self, step, s):
        if self._anim is not None and np.isfinite(s.x).all():
            self._anim.write(np.ascontiguousarray(s.x, dtype=np.float64).tobytes())
            self.anim_index.append((int(step), float(s.t)))
            self.anim_lo = np.minimum(self.anim_lo, s.x.min(axis=0))
            self.anim_hi = np.maximum(self.anim_hi, s.x.max(axis=0))

    def read_frame(self, n):
        size = self.n_nodes * 3 * 8
        with open(self.anim_path, "rb") as fh:
            fh.seek(n * size)
            return np.frombuffer(fh.read(size), dtype=np.float64).reshape(self.n_nodes, 3)

    def close(self, ok=True):
        for fh in (self._probes, self._energy):
            fh.close()
        if self._anim is not None:
            self._anim.close()
        for name, tmp in self._tmp.items():
            if ok:
                os.chmod(tmp, 0o644)
                os.replace(tmp, self.out / name)
            elif os.path.exists(tmp):
                os.unlink(tmp)
        self._tmp = {}

    def discard_frames(self):
        if self._anim is not None and os.path.exists(self.anim_path):
            os.unlink(self.anim_path)


# ---------------------------------------------------------------------------------------------
# the engine
# ---------------------------------------------------------------------------------------------

def _method_label(scene) -> str:
    if scene.method == "fuzzy" and scene.rules_path:
        return f"fuzzy ({Path(scene.rules_path).name})"
    return scene.method.replace("_", " ")


def _execute(scene: Scene, built: Built, *, track=None, progress=False, sink=None, want=(), cloth_steps=()):
    model, state, stepper = built.model, built.state, built.stepper
    steps, dt = int(scene.steps), float(scene.dt)
    rows_, cols_ = model.shape
    limit = float(scene.data["stepper"].get("max_strain", DEFAULT_MAX_STRAIN))
    probe_nodes = [i * cols_ + j for i, j in scene.data["probes"]["nodes"]]
    quantities = list(scene.data["probes"]["quantities"]) if probe_nodes else []
    want_force = sink is not None and "force" in quantities
    every = int(scene.data["outputs"].get("record_every", 1))
    want_stability = "stability" in want
    n = model.n_nodes

    # outcome watchers (O(N) memory)
    watch = O.watch_for(scene, built)
    spacing = float(scene.data["cloth"]["spacing"])
    move_tol = O.STILL_REL * spacing
    fscale = O.force_scale(model)
    force_tol = O.FROZEN_FORCE_REL * fscale
    still = np.zeros((n, 3), dtype=np.int32)
    sat_count, sat_total = 0, 0
    if watch is not None:
        olo, ohi = watch.operating_range
        iscale = float(watch.input_scale)

    # the reference: a passed track, or integrated alongside the run
    ref_method = scene.data["reference"]["method"]
    integ = None
    ref_desc = None
    ref_failure = None
    cmp_k = np.zeros(0, dtype=np.int64)
    if track is not None:
        cmp_k, cmp_row = match_steps(track.times, dt, steps)
        cmp_t = None
        ref_desc = track.description
    elif ref_method != "none":
        cmp_t = comparison_times(scene)
        cmp_k = np.rint(cmp_t / dt).astype(np.int64)
        integ, ref_desc, _, _ = integrator_for(scene, model, state, steps * dt)
    ci = 0
    err_sq, err_n, err_max, err_final, err_final_t, n_cmp = 0.0, 0, 0.0, None, None, 0

    def compare(k, x):
        nonlocal ci, err_sq, err_n, err_max, err_final, err_final_t, n_cmp, ref_failure, integ
        while ci < len(cmp_k) and cmp_k[ci] < k:
            ci += 1
        if ci >= len(cmp_k) or cmp_k[ci] != k or ref_failure is not None:
            return
        if track is not None:
            ref = np.asarray(track.positions[cmp_row[ci]])
        else:
            try:
                ref = integ.positions_at(cmp_t[ci])
            except Exception as e:      # the integrator gave up: the error is measured up to here
                ref_failure = str(e)
                return
        d = np.linalg.norm(x - ref, axis=1)
        sq = float(np.dot(d, d))
        err_sq += sq
        err_n += n
        err_max = max(err_max, float(d.max()) if n else 0.0)
        err_final = float(np.sqrt(sq / n)) if n else 0.0
        err_final_t = k * dt
        n_cmp += 1
        if sink is not None and probe_nodes:
            sink.reference(k * dt, ref)
        ci += 1

    # energy
    def lengths(x):
        if model.n_springs == 0:
            return np.zeros(0)
        d = x[model.spring_j] - x[model.spring_i]
        return np.sqrt(np.einsum("sa,sa->s", d, d))

    def energies(s, ln):
        ext = ln - model.rest_length
        return {"kinetic": diag.kinetic_energy(model, s),
                "spring": float(0.5 * np.sum(model.stiffness * ext * ext)) if model.n_springs else 0.0,
                "gravity": diag.gravity_potential_energy(model, s.x)}

    work = {"wind": 0.0, "drag": 0.0, "spring_damping": 0.0}

    def energy_row(s, ln):
        e = energies(s, ln)
        e["work_wind"], e["work_drag"], e["work_spring_damping"] = work["wind"], work["drag"], work["spring_damping"]
        e["balance"] = (e["kinetic"] + e["spring"] + e["gravity"]) - e0 - sum(work.values())
        return e

    def strain_of(ln):
        if model.n_springs == 0:
            return np.zeros(0)
        return (ln - model.rest_length) / model.rest_length

    ln0 = lengths(state.x)
    e_start = energies(state, ln0)
    e0 = e_start["kinetic"] + e_start["spring"] + e_start["gravity"]
    s0 = strain_of(ln0)
    peak = float(np.abs(s0).max()) if s0.size else 0.0
    peak_x = state.x.copy() if want_stability else None
    peak_t = state.t
    cloth_steps = {int(k) for k in cloth_steps}
    frames = {}
    if 0 in cloth_steps:
        frames[0] = (state.t, state.x.copy())
    if sink is not None:
        sink.row(0, state, None, None, peak, energy_row(state, ln0))
        sink.animation_frame(0, state)
    compare(0, state.x)

    step_seconds = np.empty(steps)
    failure = None
    bar = None
    if progress:
        from tqdm import tqdm
        extra = " + reference" if integ is not None else ""
        bar = tqdm(total=steps, desc=f"{scene.name} [{scene.method}, dt={scene.dt:g}{extra}]", unit="step",
                   file=sys.stderr, leave=False, mininterval=0.5)
    # compile (numba JIT) and warm the stepper outside the timed loop: steppers are pure, so this
    # step's result is dropped; an error it raises is raised again, and recorded, by the loop below
    try:
        stepper(model, state, dt)
    except Exception:  # noqa: BLE001 - reported by the timed loop
        pass
    done = 0
    final = state
    final_ln = ln0
    final_strain = peak
    for k in range(steps):
        force = total_force(model, state.x, state.v, state.t) if want_force else None
        t0 = time.perf_counter()
        try:
            new = stepper(model, state, dt)
        except ControllerError as e:
            failure = {"step": k + 1, "time": round(state.t + dt, 12), "reason": str(e)}
            break
        step_seconds[k] = time.perf_counter() - t0
        done = k + 1
        reason = None
        finite = bool(np.isfinite(new.x).all() and np.isfinite(new.v).all())
        if not finite:
            bad = int(np.flatnonzero(~np.isfinite(new.x).all(axis=1) | ~np.isfinite(new.v).all(axis=1))[0])
            reason = f"non-finite position or velocity at node {_node_label(model, bad)}"
        else:
            ln = lengths(new.x)
            s = strain_of(ln)
            worst = int(np.argmax(np.abs(s))) if len(s) else 0
            ms = float(np.abs(s[worst])) if len(s) else 0.0
            if ms > peak:
                peak = ms
                peak_t = new.t
                if want_stability:
                    peak_x = new.x.copy()
            if ms > limit:
                reason = (f"strain {ms:.3g} of the spring {_node_label(model, int(model.spring_i[worst]))}-"
                          f"{_node_label(model, int(model.spring_j[worst]))} is past the limit {limit:g}")
            dx = new.x - state.x
            w = diag.step_work(model, state.x, state.v, state.t, dx)
            for key in work:
                work[key] += w[key]
            pinned = model.pinned_mask(state.t)
            free = ~pinned
            # frozen: not moving while the force on it is not zero
            still += 1
            still[(np.abs(dx) > move_tol) | (np.abs(new.f_eff - state.f_eff) <= force_tol)] = 0
            if watch is not None:
                u = new.f_eff[free] * iscale
                sat_count += int(np.count_nonzero((u < olo) | (u > ohi)))
                sat_total += u.size
        if reason is not None:
            failure = {"step": k + 1, "time": round(new.t, 12), "reason": reason}
            if finite:          # the failing state is recorded, marked as the failing one
                if sink is not None:
                    sink.row(k + 1, new, state, force, ms, energy_row(new, ln), failed=True)
                    sink.animation_frame(k + 1, new)
                compare(k + 1, new.x)
                frames[k + 1] = (new.t, new.x.copy())
                final, final_ln, final_strain = new, ln, ms
            else:
                frames[k] = (state.t, state.x.copy())
            if len(frames) < 2 and cloth_steps and 0 not in frames:   # none of cloth_times reached: show the start too
                frames[0] = (built.state.t, built.state.x.copy())
            break
        if sink is not None:
            if (k + 1) % every == 0 or k + 1 == steps:
                sink.row(k + 1, new, state, force, ms, energy_row(new, ln))
            if k + 1 in getattr(sink, "anim_steps", ()):
                sink.animation_frame(k + 1, new)
        if k + 1 in cloth_steps:
            frames[k + 1] = (new.t, new.x.copy())
        compare(k + 1, new.x)
        state = new
        final, final_ln, final_strain = new, ln, ms
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    # at the end
    end_free = ~model.pinned_mask(final.t)
    free_components = 3 * int(end_free.sum())
    still_frozen = (still >= O.still_steps_needed(dt)) & end_free[:, None]
    no_fire = clipped = None
    frozen_mask = still_frozen
    if watch is not None and np.isfinite(final.f_eff).all():
        cls = watch.classify(final.f_eff)
        nf = np.asarray(cls["no_fire"]) & end_free[:, None]
        no_fire = int(nf.sum())
        clipped = int((np.asarray(cls["clipped"]) & end_free[:, None]).sum())
        frozen_mask = still_frozen | nf
    frozen = int(frozen_mask.sum())
    sat_share = (sat_count / sat_total if sat_total else 0.0) if watch is not None else None
    speed = O.time_scale(built.calibration)
    outcome, outcome_reason = O.decide(failure is not None, free_components, frozen, sat_share, speed)
    if failure is not None:
        outcome_reason = f"diverged at step {failure['step']} (t = {failure['time']:g} s): {failure['reason']}"
    sim_time = done * dt
    cpu = float(np.sum(step_seconds[:done]))
    e_final = energy_row(final, final_ln)
    e_final["total"] = e_final["kinetic"] + e_final["spring"] + e_final["gravity"]
    e_final["initial_total"] = e0
    ke_note = None
    if not np.isfinite(e_final["kinetic"]):
        ke_note = f"the kinetic energy at step {final.step} overflows float range"
    if failure is not None and final.step < failure["step"]:
        ke_note = (ke_note or "") + (f"; " if ke_note else "") + \
            f"the state at the failing step {failure['step']} is not recorded; the values are those of step {final.step}"
    reference = None
    if ref_desc is not None:
        extra = f" ({integ.evaluations()} evaluations)" if integ is not None else ""
        upto = f" up to t = {err_final_t:.6g} s" if err_final_t is not None else ""
        reference = f"{ref_desc}{extra}, compared at {n_cmp} times{upto}, all nodes"
        if ref_failure:
            reference += f"; {ref_failure}"
    info = {
        "outcome": outcome, "outcome_reason": outcome_reason, "failure": failure,
        "steps": done, "steps_requested": steps, "final_step": int(final.step), "dt": dt, "sim_time": sim_time,
        "ms_per_step": float(np.median(step_seconds[:done]) * 1e3) if done else None,
        "cpu_s": cpu, "cpu_s_per_sim_s": cpu / sim_time if sim_time else None,
        "max_strain": peak, "max_strain_time": peak_t, "final_max_strain": final_strain,
        "final_kinetic_energy": e_final["kinetic"], "final_kinetic_energy_note": ke_note,
        "free_components": free_components, "no_fire_components": no_fire, "clipped_components": clipped,
        "frozen_components": frozen, "still_components": int(still_frozen.sum()), "saturated_share": sat_share,
        "time_scale": speed,
        "error_rms": float(np.sqrt(err_sq / err_n)) if err_n else None,
        "error_final": err_final, "error_final_time": err_final_t, "error_max": err_max if err_n else None,
        "error_compared_times": n_cmp, "reference": reference, "reference_failure": ref_failure,
        "energy_final": e_final, "thresholds": O.thresholds(dt, fscale),
        "cloth_panels": [float(frames[k][0]) for k in sorted(frames)] if cloth_steps else None,
        "method": scene.method, "method_label": _method_label(scene), "nodes": n, "springs": model.n_springs,
    }
    if want_stability:
        info["omega_max_rest"] = diag.omega_max(model, None, 0.0)
        info["omega_max_deformed"] = diag.omega_max(model, peak_x, peak_t)
    return info, final, failure, frames, step_seconds[:done]


# ---------------------------------------------------------------------------------------------
# callers
# ---------------------------------------------------------------------------------------------

def _json_safe(value):
    """Standard JSON has no NaN or Infinity (a diverged run's energy can overflow): write null."""
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def run_case(scene: Scene, *, reference=None, progress: bool = False, want=(), built: Built | None = None) -> dict:
    """Simulate `scene` and return its flat, JSON-able result dict; writes no files.

    reference: a ReferenceTrack (compared at its times that are step times of this run) or None
    (the scene's own reference.method, integrated alongside the run; none if 'none').
    want: ("stability",) adds omega_max_rest and omega_max_deformed."""
    with np.errstate(over="ignore", invalid="ignore"):
        built = built or build(scene)
        info, *_ = _execute(scene, built, track=reference, progress=progress, want=tuple(want))
    return _json_safe(info)


def simulate(scene: Scene, *, progress: bool = True, built: Built | None = None, reference=None,
             want=()) -> RunResult:
    """Run in memory: every recorded frame is kept (RunResult.positions), for Python use on small
    scenes. run_case and run_scene do not keep frames. No reference unless a track is passed."""
    with np.errstate(over="ignore", invalid="ignore"):
        built = built or build(scene)
        cols = built.model.shape[1]
        nodes = [i * cols + j for i, j in scene.data["probes"]["nodes"]]
        quantities = list(scene.data["probes"]["quantities"]) if nodes else []
        sink = _MemorySink(quantities, nodes)
        info, final, failure, _, secs = _execute(scene, built, track=reference, progress=progress, sink=sink,
                                                 want=tuple(want))
    err = None
    if info["error_rms"] is not None:
        err = {"reference": info["reference"], "rms_position": info["error_rms"], "max_position": info["error_max"],
               "final_position": info["error_final"]}
    return RunResult(
        scene=scene, built=built, times=np.array(sink.times), steps=np.array(sink.steps),
        positions=np.array(sink.positions), probes={q: np.array(v) for q, v in sink.probes.items()},
        max_strain=np.array(sink.strain), energy={k: np.array(v) for k, v in sink.energy.items()},
        step_seconds=secs, failure=failure, final_state=final, peak_strain=float(info["max_strain"]), error=err,
        info=info)


def position_error(positions: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(rms, max) over times and nodes of the distance |x - x_ref| between (T, N, 3) arrays."""
    with np.errstate(over="ignore", invalid="ignore"):
        d = np.linalg.norm(positions - reference, axis=2)
    return float(np.sqrt(np.mean(d ** 2))), float(d.max())


def _versions() -> dict:
    import importlib.metadata as md
    out = {"python": platform.python_version()}
    for name in ("fuzzycloth", "numpy", "scipy", "networkx", "scikit-fuzzy", "matplotlib", "PyYAML", "tqdm"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def _cloth_steps(scene) -> list:
    ts = list(scene.data["outputs"]["cloth_times"])
    if not ts:
        return [scene.steps]
    return sorted({min(scene.steps, max(0, int(round(t / scene.dt)))) for t in ts})


def run_scene(scene: Scene, out_dir: str | Path, *, progress: bool = True, animate: bool = False,
              reference=None) -> dict:
    """`fuzzycloth run`: simulate, stream the CSVs, draw the plots from them, write summary.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    animate = animate or bool(scene.data["outputs"].get("animate"))
    plots = list(scene.data["outputs"]["plots"])
    with np.errstate(over="ignore", invalid="ignore"):
        built = build(scene)
        cols = built.model.shape[1]
        labels = [tuple(p) for p in scene.data["probes"]["nodes"]]
        nodes = [i * cols + j for i, j in labels]
        quantities = list(scene.data["probes"]["quantities"]) if nodes else []
        anim_steps = (np.unique(np.linspace(0, scene.steps, ANIMATION_FRAMES).round().astype(int))
                      if animate else ())
        sink = _StreamSink(out, built.model, quantities, nodes, labels, anim_steps)
        ok = False
        try:
            info, final, failure, frames, _ = _execute(scene, built, track=reference, progress=progress, sink=sink,
                                                       cloth_steps=_cloth_steps(scene) if "cloth" in plots else ())
            ok = True
        finally:
            sink.close(ok)
        files = [out / "probes.csv", out / "energy.csv"]
        try:
            if plots or animate:
                from . import plots as P  # matplotlib only when a picture is asked for
                view = P.RunView.from_files(scene, built, info, out, sink.ref, frames)
                files += P.write_plots(view, out, plots)
                if animate:
                    files.append(P.animate_cloth(view, sink, out / "cloth.gif", progress=progress))
        finally:
            sink.discard_frames()
    s = summary_dict(scene, built, info, [str(f) for f in files] + [str(out / "summary.json")])
    ours = {Path(f).name for f in s["files"]}
    s["stale_files"] = sorted(p.name for p in out.iterdir() if p.name in OUTPUT_NAMES and p.name not in ours)
    write_text(out / "summary.json", json.dumps(s, indent=2, allow_nan=False) + "\n")
    return s


def summary_dict(scene, built, info, files) -> dict:
    s = {"scene": scene.name, "config": scene.path, "config_sha256": scene.sha256, "overrides": list(scene.overrides),
         "stepper": scene.method, "stepper_description": built.description}
    s.update(info)
    s["error"] = None if info["error_rms"] is None else {
        "reference": info["reference"], "rms_position": info["error_rms"], "max_position": info["error_max"],
        "final_position": info["error_final"], "final_time": info["error_final_time"]}
    s["controller_calibration"] = built.calibration
    s["files"] = files
    s["versions"] = _versions()
    return _json_safe(s)


def _num(v, fmt=".4g"):
    return "null" if v is None else format(v, fmt)


def format_summary(s: dict) -> str:
    f = s["failure"]
    rows = [("stepper", s["stepper_description"]), ("dt", f"{s['dt']:g} s"),
            ("steps", f"{s['steps']} of {s['steps_requested']} ({s['sim_time']:.4g} s simulated)")]
    if f:
        rows.append(("outcome", f"DIVERGED - {f['reason']} at step {f['step']} (t = {f['time']:g} s)"))
    else:
        rows.append(("outcome", f"{s['outcome']} - {s['outcome_reason']}"))
    th = s["thresholds"]
    counts = f"{s['frozen_components']} frozen of {s['free_components']} free"
    if s["no_fire_components"] is not None:
        counts += (f" ({s['no_fire_components']} where no rule fires, {s['still_components']} still under force); "
                   f"{s['clipped_components']} clipped; {100 * s['saturated_share']:.2f} % of inputs beyond the "
                   "operating range")
    rows.append(("components", counts))
    # newuser (issue 16 item 7): only the thresholds that apply: a run without a rule base has no
    # no-fire or saturated inputs, and one without a controller is never slowed
    rules = s["no_fire_components"] is not None
    still = f"still for {th['frozen_still_steps']} steps under |F| > {th['frozen_force_rel']:g} x {th['force_scale']:.3g}"
    parts = [f"frozen >= {100 * th['frozen_share']:g} % ({'no rule fires, or ' if rules else ''}{still})"]
    if rules:
        parts.append(f"saturated >= {100 * th['saturated_share']:g} % of inputs")
    if s.get("controller_calibration"):
        parts.append(f"slowed below {th.get('slowed_time_scale', 0.5):g}x real speed")
    rows.append(("thresholds", ", ".join(parts)))
    rows.append(("ms per step", f"{s['ms_per_step']:.4g} (median), {s['cpu_s']:.3g} s in all"
                 if s["ms_per_step"] is not None else "-"))
    rows.append(("max strain", f"{_num(s['max_strain'])} (t = {s['max_strain_time']:g} s)"))
    ke = s["final_kinetic_energy"]
    rows.append(("final kinetic energy", (_num(ke) if ke is not None else "inf") +
                 (f" ({s['final_kinetic_energy_note']})" if s.get("final_kinetic_energy_note") else "")))
    e = s["energy_final"]
    rows.append(("energy", f"E - E0 = {_num(None if e['total'] is None or e['initial_total'] is None else e['total'] - e['initial_total'])}; "
                           f"work by wind {_num(e['work_wind'])}, drag {_num(e['work_drag'])}, spring damping "
                           f"{_num(e['work_spring_damping'])}; balance (E - E0 - W) {_num(e['balance'])}"))
    if s["error"]:
        rows.append(("error vs reference", f"rms {s['error_rms']:.3g}, max {s['error_max']:.3g}, at the end "
                                          f"{s['error_final']:.3g} (position, the config's length unit)"))
        rows.append(("reference", s["reference"]))
    elif s["reference"]:
        rows.append(("error vs reference", f"not measured: {s['reference']}"))
    else:
        rows.append(("error vs reference", "not measured (reference: none)"))
    cal = s.get("controller_calibration")
    if cal:
        note = ""
        if not 0.8 <= cal["ratio"] <= 1.25:
            note = (f"  WARNING: the cloth moves about {cal['ratio']:.3g}x as far per step as symplectic Euler would "
                    "at this dt and mass; scale the controller (input_scale/output_scale) or choose dt and m it "
                    "was designed for")
        rows.append(("controller gain", f"{cal['gain']:.4g} = {cal['ratio']:.3g} x dt^2/m{note}"))
    if s.get("stale_files"):
        rows.append(("note", "the output folder also holds files this run did not write: "
                     + ", ".join(s["stale_files"])))
    width = max(len(k) for k, _ in rows)
    lines = [f"{s['scene']} ({s['config']})"] + [f"  {k:<{width}}  {v}" for k, v in rows]
    lines.append("  files:")
    lines += [f"    {f}" for f in s["files"]]
    return "\n".join(lines)
