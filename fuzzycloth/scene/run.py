"""Run a scene: a small loop steps the plant and shows each state to the monitors the scene selects
(fuzzycloth.scene.monitors: divergence, strain, energy and work, stillness, saturation, speed,
reference error, recording); the outcome is decided from what they found, into a typed
RunRecord (fuzzycloth.scene.record).

One engine (`run_monitored`) serves three callers:

* `run_case(scene, reference=None, progress=False, want=())`: simulates, writes no files and
  returns a flat JSON-able dict (contract 2 of the team brief; used by studies);
* `run_scene(scene, out_dir)`: the CLI's `run`: probes.csv and energy.csv streamed as the run goes,
  cloth frames kept only at `cloth_times`, animation frames streamed to a temporary file, plots
  drawn afterwards from the files, summary.json;
* `simulate(scene)`: the in-memory Python API (RunResult with every recorded frame; for small
  scenes, and paper.py).

Memory of run_case and run_scene does not grow with the number of steps: nothing of size
steps x nodes is kept (the reference is integrated alongside the run, or read from a track; a
compiled block's per-step arrays, fuzzycloth.scene.blocks, are of one block).

A diverging run is a result: it stops at the first non-finite state or strain past the scene's
limit, records where and why in `failure`, and still writes every output. The failing step's
state is recorded (marked `failed` in the CSVs) when it is finite; a non-finite state is not,
and then the last row is the last finite state (`final_step` in the summary).
"""
from __future__ import annotations

import csv
import math
import json
import os
import platform
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import TMP_MARK, write_text
from ..control.contract import ControllerError
from . import outcome as O
from .build import Built, build
from .config import Scene
from .monitors import EVERY_STEP, WHEN_SEEN, Monitor, RunContext, RunEnd, RunOptions, monitors_for
from .monitors import measure
from .monitors.energy import ENERGY_COLUMNS
from .monitors.strain import DEFAULT_MAX_STRAIN  # noqa: F401  (re-exported)
from .record import METRICS, Outcome, RunRecord  # noqa: F401
from .reference import MAX_ERROR_FRAMES, comparison_times, integrator_for, match_steps  # noqa: F401
ANIMATION_FRAMES = 80          # frames of cloth.gif, chosen before the run
OUTPUT_NAMES = {"summary.json", "probes.csv", "energy.csv", "probes.png", "energy.png", "strain.png", "cloth.png",
                "cloth.gif"}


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
    record: RunRecord | None = None            # the typed record of this run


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

    def __init__(self, quantities, nodes, rows: int = 0):
        self.quantities, self.nodes = quantities, nodes
        self._rows = int(rows)         # how many rows to make room for at first
        self.times, self.steps, self.strain, self.failed = [], [], [], []
        # every position in one array the compiled blocks write into (rows_buffer), grown by doubling;
        # the probe values as chunks of rows ((R, P, 3)), stacked once (`arrays`)
        self._positions, self._used = None, 0
        self._probes = {q: [] for q in quantities}
        self.energy = {k: [] for k in ENERGY_COLUMNS}
        self.ref = []

    keeps_positions = True

    def row(self, step, s, prev, force, strain, energy, failed=False):
        self.values(step, s.t, s.x, _probe_values(self.quantities, self.nodes, prev, s, force), strain, energy,
                    failed)

    def values(self, step, t, x, probes, strain, energy, failed=False):
        """A row: step, time, every position x, the probe values (one (P, 3) per quantity), ..."""
        self.times.append(t)
        self.steps.append(step)
        self.rows_buffer(1, x.shape[0])[0] = x
        self._used += 1
        self.strain.append(strain)
        self.failed.append(failed)
        for q, v in zip(self.quantities, probes):
            self._probes[q].append(np.asarray(v)[None])
        for k in ENERGY_COLUMNS:
            self.energy[k].append(energy[k])

    def values_block(self, steps, times, positions, probes, strain, energy):
        """Rows at once (as values, row by row): positions (R, N, 3) (an array this sink keeps),
        probes one (R, P, 3) per quantity, strain (R,), energy ENERGY_COLUMNS -> (R,)."""
        self.times.extend(times.tolist())
        self.steps.extend(steps.tolist())
        buf = self.rows_buffer(len(positions), positions.shape[1])
        if not np.may_share_memory(buf, positions):     # (a block writes its rows in place)
            buf[...] = positions
        self._used += len(positions)
        self.strain.extend(strain.tolist())
        self.failed.extend([False] * len(steps))
        for q, v in zip(self.quantities, probes):
            self._probes[q].append(v.copy())
        for k in ENERGY_COLUMNS:
            self.energy[k].extend(energy[k].tolist())

    def rows_buffer(self, rows: int, n_nodes: int) -> np.ndarray:
        """Where the next `rows` rows' positions go, (rows, N, 3): a view of the kept positions that a
        compiled block writes into (BlockRunner), then hands to values_block."""
        need = self._used + rows
        if self._positions is None or need > len(self._positions):
            have = 0 if self._positions is None else len(self._positions)
            grown = np.empty((max(need, self._rows, 2 * have), n_nodes, 3))
            if have:
                grown[:self._used] = self._positions[:self._used]
            self._positions = grown
        return self._positions[self._used:need]

    def arrays(self):
        """(positions (T, N, 3), {quantity: (T, P, 3)}) of every row kept (np.array([]) of none)."""
        pos = self._positions[:self._used] if self._used else np.array([])
        return pos, {q: np.concatenate(v) if v else np.array([]) for q, v in self._probes.items()}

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
        self.values(step, s.t, None, _probe_values(self.quantities, self.nodes, prev, s, force), strain, energy,
                    failed)

    def values(self, step, t, x, probes, strain, energy, failed=False):
        """A row: step, time, the probe values (one (P, 3) per quantity), ... (x: not kept)."""
        row = [int(step), f"{t:.10g}"]
        for v in probes:
            row += [f"{a:.10g}" for a in v.ravel()]
        row += [f"{strain:.10g}", int(failed)]
        self._pw.writerow(row)
        self._ew.writerow([int(step), f"{t:.10g}", *(f"{energy[k]:.10g}" for k in ENERGY_COLUMNS), int(failed)])
        self.rows += 1

    def values_block(self, steps, times, positions, probes, strain, energy):
        for r in range(len(steps)):
            self.values(int(steps[r]), float(times[r]), None, [v[r] for v in probes], float(strain[r]),
                        {k: float(energy[k][r]) for k in ENERGY_COLUMNS})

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
    k = scene.stepper.substeps
    return scene.method.replace("_", " ") + (f" x{k} substeps" if k > 1 else "")


_WARMED: set = set()     # (id(stepper), id(model)) already stepped once in this process


def _block_size(k: int, steps: int, monitors) -> int:
    """The largest number of steps every monitor lets the stepper take in one call from step k."""
    nxt = steps
    for m in monitors:
        if m._always:
            if m.every != WHEN_SEEN:
                return 1
            continue                    # sees whatever is shown, asks for nothing
        if m._next is not None and m._next < nxt:
            nxt = m._next
    return max(1, nxt - k)


def _block_end(k: int, steps: int, monitors, cap: int) -> int:
    """Steps from k to the nearest step whose state some monitor must see itself (compiled blocks)."""
    nxt = min(steps, k + cap)
    for m in monitors:
        b = m.block_next(k) if m._in_blocks else (None if m._always else m._next)
        if b is not None and b < nxt:
            nxt = b
    return max(1, nxt - k)


def _block_runner(ctx, stepper, options):
    """The run's compiled blocks (fuzzycloth.scene.blocks), or None: when the stepper and model
    have a block kernel and every monitor can watch in blocks (Monitor.in_blocks)."""
    if options.blocks == 0:
        return None
    from . import blocks as B
    kind = B.block_mode(stepper, ctx.model)
    watch = [m._in_blocks for m in ctx.monitors]
    if kind is None or None in watch or True not in watch:     # (none that watches every step: stepper.advance)
        return None
    return B.BlockRunner(ctx, *kind, cap=options.blocks or B.MAX_BLOCK)


def run_monitored(scene: Scene, built: Built, options: RunOptions | None = None, monitors: list | None = None):
    """The run loop: step the scene and show each state to the monitors that asked for it
    (fuzzycloth.scene.monitors); it knows nothing of what they watch. Returns
    (RunRecord, RunContext, RunEnd). `monitors`: these instead of the scene's selection (tests).

    Compiled blocks (fuzzycloth.scene.blocks): when the stepper has a block kernel on this model
    and every monitor can watch in blocks (Monitor.in_blocks), the run advances up to
    blocks.MAX_BLOCK steps per compiled call that also measures what the monitors read at each
    step (observe_block); a block ends where a monitor asks to see a state itself (a reference
    comparison, a cloth frame) and before a step that fails, which is taken on its own. The
    record is the same, bit for bit, whatever the blocks' lengths (options.blocks: their
    largest; 0, none). Otherwise, when the stepper offers `advance(model, state, dt, n)` and no
    monitor asks for every step, the loop advances straight to the nearest step some monitor
    asked for; else it steps one by one."""
    options = options or RunOptions()
    measure.refresh()
    model, stepper = built.model, built.stepper
    steps, dt = int(scene.steps), float(scene.dt)
    ctx = RunContext(scene, built, options)
    ctx.monitors = list(monitors) if monitors is not None else monitors_for(scene, built, options)
    ctx.finite = True
    state = built.state
    ctx.prev = state
    for m in ctx.monitors:
        m.start(ctx, state)
    for m in ctx.monitors:
        m._always = m.every == WHEN_SEEN or (m.every == EVERY_STEP and type(m).next_step is Monitor.next_step)
        m._next = None if m._always else m.next_step(0)
        m._in_blocks = m.in_blocks(ctx)
    advance = getattr(stepper, "advance", None)
    runner = _block_runner(ctx, stepper, options)
    if runner is None:
        for m in ctx.monitors:
            m._in_blocks = False
    bar = None
    if options.progress:
        from ..progress import bar as progress_bar
        ref = ctx.monitor("reference")
        extra = " + reference" if ref is not None and ref.integ is not None else ""
        bar = progress_bar(total=steps, desc=f"{scene.name} [{scene.method}, dt={scene.dt:g}{extra}]", unit="step")
    # compile (numba JIT) and warm the stepper outside the timed loop, once per (stepper, model):
    # steppers are pure, so this step's result is dropped; an error it raises is raised again, and
    # recorded, by the loop below
    if (id(stepper), id(model)) not in _WARMED:
        try:
            stepper(model, state, dt)
            _WARMED.add((id(stepper), id(model)))
        except Exception:  # noqa: BLE001 - reported by the timed loop
            pass
    step_seconds = np.empty(steps)
    failure, final, k = None, state, 0
    monitors = ctx.monitors
    single = False              # the next step on its own (a block stopped before it)
    while k < steps:
        blk = None
        if runner is not None and not single:
            n = _block_end(k, steps, monitors, runner.cap)
            t0 = time.perf_counter()
            blk = runner.advance(state, n)
            if blk.done == 0:
                single = True
                continue
            n = blk.done
            single = blk.stopped != measure.BLOCK_DONE
            new = blk.state
        else:
            n = _block_size(k, steps, monitors) if advance is not None and runner is None else 1
            single = False
            t0 = time.perf_counter()
            try:
                new = stepper(model, state, dt) if n == 1 else advance(model, state, dt, n)
            except ControllerError as e:
                failure = {"step": k + 1, "time": round(state.t + dt, 12), "reason": str(e)}
                break
        step_seconds[k:k + n] = (time.perf_counter() - t0) / n
        k += n
        ctx.prev = state
        reason = None
        for m in monitors:
            if m._in_blocks:
                r = m.observe_block(ctx, blk) if blk is not None else m.observe(ctx, k, state, new)
            elif not m._always:
                if m._next is None or m._next > k:
                    continue
                r = m.observe(ctx, k, state, new)
                m._next = m.next_step(k)
            else:
                r = m.observe(ctx, k, state, new)
            if r is not None and reason is None:
                reason = ctx.failing = r
            if not ctx.finite:
                break
        if reason is not None:
            failure = {"step": k, "time": round(new.t, 12), "reason": reason}
            kept = new if ctx.finite else state
            for m in monitors:
                m.stopped(ctx, k, kept, ctx.finite)
            final = kept
            break
        state = final = new
        if bar is not None:
            bar.update(n)
    if bar is not None:
        bar.close()
    end = RunEnd(final=final, failure=failure, done=k, step_seconds=step_seconds[:k], finite=ctx.finite)
    return _record(ctx, end), ctx, end


def _record(ctx: RunContext, end: RunEnd) -> RunRecord:
    scene, model = ctx.scene, ctx.model
    dt, done = ctx.dt, end.done
    secs = end.step_seconds
    cpu = float(np.sum(secs))
    sim_time = done * dt
    values = {
        "failure": end.failure, "steps": done, "steps_requested": ctx.steps, "final_step": int(end.final.step),
        "dt": dt, "sim_time": sim_time, "ms_per_step": float(np.median(secs) * 1e3) if done else None,
        "cpu_s": cpu, "cpu_s_per_sim_s": cpu / sim_time if sim_time else None,
        "method": scene.method, "method_label": _method_label(scene), "nodes": model.n_nodes,
        "springs": model.n_springs,
        "free_components": 3 * int((~model.pinned_mask(end.final.t)).sum()),
    }
    extras, monitored = {}, {}
    for m in ctx.monitors:
        got = dict(m.finish(ctx, end))
        extras.update(got.pop("extras", {}))
        monitored.update({k: got.pop(k) for k in list(got) if k in METRICS and METRICS[k].monitor})
        values.update(got)
    values["extras"] = extras
    values["monitored"] = monitored
    values["thresholds"] = {**O.thresholds(dt, O.force_scale(model)), **ctx.thresholds_extra}
    outcome, values["outcome_reason"] = O.verdict(end.failure, ctx.findings, ctx.notes)
    values["outcome"] = Outcome(outcome)
    return RunRecord.from_fields(values)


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
        built = built or build(scene, progress=progress)
        record, *_ = run_monitored(scene, built, RunOptions(track=reference, progress=progress, want=tuple(want)))
    return _json_safe(record.as_dict())


def run_record(scene: Scene, *, reference=None, progress: bool = False, want=(), built: Built | None = None) -> RunRecord:
    """As run_case, the typed RunRecord (fuzzycloth.scene.record) instead of its dict."""
    with np.errstate(over="ignore", invalid="ignore"):
        built = built or build(scene, progress=progress)
        record, *_ = run_monitored(scene, built, RunOptions(track=reference, progress=progress, want=tuple(want)))
    return record


def simulate(scene: Scene, *, progress: bool = True, built: Built | None = None, reference=None,
             want=()) -> RunResult:
    """Run in memory: every recorded frame is kept (RunResult.positions), for Python use on small
    scenes. run_case and run_scene do not keep frames. No reference unless a track is passed."""
    with np.errstate(over="ignore", invalid="ignore"):
        built = built or build(scene, progress=progress)
        cols = built.model.shape[1]
        nodes = [i * cols + j for i, j in scene.data["probes"]["nodes"]]
        quantities = list(scene.data["probes"]["quantities"]) if nodes else []
        rows = scene.steps // max(1, int(scene.data["outputs"].get("record_every", 1))) + 2
        sink = _MemorySink(quantities, nodes, rows)
        record, ctx, end = run_monitored(scene, built, RunOptions(track=reference, progress=progress, sink=sink,
                                                                  want=tuple(want)))
        info = _json_safe(record.as_dict())
        positions, probes = sink.arrays()
        final, failure, secs = end.final, end.failure, end.step_seconds
    err = None
    if info["error_rms"] is not None:
        err = {"reference": info["reference"], "rms_position": info["error_rms"], "max_position": info["error_max"],
               "final_position": info["error_final"]}
    return RunResult(
        scene=scene, built=built, times=np.array(sink.times), steps=np.array(sink.steps),
        positions=positions, probes=probes,
        max_strain=np.array(sink.strain), energy={k: np.array(v) for k, v in sink.energy.items()},
        step_seconds=secs, failure=failure, final_state=final, peak_strain=float(info["max_strain"]), error=err,
        info=info, record=record)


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
    if out["fuzzycloth"] is None:       # run from a checkout (PYTHONPATH), not installed
        import fuzzycloth
        out["fuzzycloth"] = getattr(fuzzycloth, "__version__", None)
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
        built = build(scene, progress=progress)
        cols = built.model.shape[1]
        labels = [tuple(p) for p in scene.data["probes"]["nodes"]]
        nodes = [i * cols + j for i, j in labels]
        quantities = list(scene.data["probes"]["quantities"]) if nodes else []
        anim_steps = (np.unique(np.linspace(0, scene.steps, ANIMATION_FRAMES).round().astype(int))
                      if animate else ())
        sink = _StreamSink(out, built.model, quantities, nodes, labels, anim_steps)
        ok = False
        try:
            record, ctx, _ = run_monitored(scene, built, RunOptions(
                track=reference, progress=progress, sink=sink,
                cloth_steps=tuple(_cloth_steps(scene)) if "cloth" in plots else ()))
            info, frames = record.as_dict(), ctx.frames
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
    # only the thresholds that apply: a run without a rule base has no no-fire or saturated
    # inputs, and one without a controller has no speed of its own to judge
    rules = s["no_fire_components"] is not None
    still = (f"still for {th['frozen_still_steps']} steps in a row under |F| > {th['frozen_force_rel']:g} x "
             f"{th['force_scale']:.3g}")
    parts = [f"frozen >= {100 * th['frozen_share']:g} % ({'no rule fires, or ' if rules else ''}{still})"]
    if rules:
        parts.append(f"saturated >= {100 * th['saturated_share']:g} % of inputs")
    if s.get("controller_calibration") or s.get("speed_factor") is not None:
        parts.append(f"speed outside {th['speed_range'][0]:g}-{th['speed_range'][1]:g}x")
    parts.append(f"unstable when E - E0 - W > {100 * th['energy_gain_share']:g} % of the energy exchanged")
    rows.append(("thresholds", ", ".join(parts)))
    if s.get("speed_factor") is not None:
        rows.append(("speed", f"{s['time_scale']:.3g}x real speed (median over free nodes; {s['speed_factor_min']:.3g}"
                              f"-{s['speed_factor_max']:.3g}x per node, {s['wrong_speed_nodes']} outside the range)"))
    rows.append(("ms per step", f"{s['ms_per_step']:.4g} (median), {s['cpu_s']:.3g} s in all"
                 if s["ms_per_step"] is not None else "-"))
    rows.append(("max strain", f"{_num(s['max_strain'])} (t = {s['max_strain_time']:g} s)"))
    ke = s["final_kinetic_energy"]
    rows.append(("final kinetic energy", (_num(ke) if ke is not None else "inf") +
                 (f" ({s['final_kinetic_energy_note']})" if s.get("final_kinetic_energy_note") else "")))
    e = s["energy_final"]
    rows.append(("energy", f"E - E0 = {_num(None if e['total'] is None or e['initial_total'] is None else e['total'] - e['initial_total'])}; "
                           f"work by wind {_num(e['work_wind'])}, drag {_num(e['work_drag'])}, spring damping "
                           f"{_num(e['work_spring_damping'])}; balance (E - E0 - W) {_num(e['balance'])}"
                           + (f" = {100 * s['energy_gain_share']:.3g} % of the {_num(s['energy_exchanged'])} exchanged"
                              if s.get("energy_gain_share") is not None else "")
                           + (f"; drag and damping put in {_num(e['gain_drag'] + e['gain_spring_damping'])} (the step's "
                              f"own gain, {100 * s['energy_dissipative_gain_share']:.3g} % of the exchanged)"
                              if e.get("gain_drag") or e.get("gain_spring_damping") else "")))
    if s["error"]:
        rows.append(("error vs reference", f"rms {s['error_rms']:.3g}, max {s['error_max']:.3g}, at the end "
                                          f"{s['error_final']:.3g} (position, the config's length unit)"))
        if s.get("accuracy"):
            rows.append(("accuracy", f"{s['accuracy']} (rms error {_num(s['error_relative'], '.3g')} of the reference's "
                                     f"own motion, rms {_num(s['reference_motion_rms'], '.3g')})"))
        if s.get("jitter_ratio") is not None:
            rows.append(("jitter", f"frame-to-frame acceleration rms {_num(s['jitter_rms'], '.3g')}, "
                                   f"{_num(s['jitter_ratio'], '.3g')}x the reference's; kinetic energy at the end "
                                   f"{_num(s['final_kinetic_energy'])} against the reference's "
                                   f"{_num(s['final_kinetic_energy_reference'])}"))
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
        per_node = ""
        if "ratio_min" in cal and not math.isclose(cal["ratio_min"], cal["ratio_max"], rel_tol=1e-9):
            per_node = f" of the mean mass; {cal['ratio_min']:.3g}-{cal['ratio_max']:.3g} x dt^2/m of each node's own"
        rows.append(("controller gain", f"{cal['gain']:.4g} = {cal['ratio']:.3g} x dt^2/m{per_node}{note}"))
    if s.get("stale_files"):
        rows.append(("note", "the output folder also holds files this run did not write: "
                     + ", ".join(s["stale_files"])))
    width = max(len(k) for k, _ in rows)
    lines = [f"{s['scene']} ({s['config']})"] + [f"  {k:<{width}}  {v}" for k, v in rows]
    lines.append("  files:")
    lines += [f"    {f}" for f in s["files"]]
    return "\n".join(lines)
