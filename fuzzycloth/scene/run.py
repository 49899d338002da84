"""Run a scene: step the plant, watch for divergence, record what the scene declares,
measure the error against a reference solution, and write the outputs.

A diverging run is a result: it stops at the first non-finite state or strain past the
scene's limit, records where and why in `failure`, and still writes every output.
"""
from __future__ import annotations

import csv
import io
import json
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_text
from ..control.contract import ControllerError
from ..plant import diagnostics as diag
from ..plant.forces import total_force
from .build import Built, build
from .config import Scene

DEFAULT_MAX_STRAIN = 10.0      # 1000 %: far past anything a cloth survives
MAX_ERROR_FRAMES = 2000        # recorded frames kept for the error against the reference
OUTPUT_NAMES = {"summary.json", "probes.csv", "probes.png", "energy.png", "strain.png", "cloth.png", "cloth.gif"}


@dataclass
class RunResult:
    scene: Scene
    built: Built
    times: np.ndarray                       # recorded times
    steps: np.ndarray                       # recorded step numbers
    positions: np.ndarray                   # (T, N, 3) recorded positions (for error, plots)
    probes: dict                            # quantity -> (T, P, 3)
    max_strain: np.ndarray                  # (T,)
    energy: dict                            # name -> (T,) (only if declared)
    step_seconds: np.ndarray                # wall time of each step
    failure: dict | None
    final_state: object
    peak_strain: float = 0.0               # largest |strain| seen, the failing step's included
    error: dict | None = None
    files: list = field(default_factory=list)


def _node_label(model, k: int) -> str:
    rows, cols = model.shape
    return f"({k // cols},{k % cols})"


def simulate(scene: Scene, *, progress: bool = True, built: Built | None = None) -> RunResult:
    # a diverging run is a result: its overflows are recorded as its failure, not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        return _simulate(scene, progress, built or build(scene))


def _simulate(scene: Scene, progress: bool, built: Built) -> RunResult:
    model, state, stepper = built.model, built.state, built.stepper
    rows, cols = model.shape
    limit = float(scene.data["stepper"].get("max_strain", DEFAULT_MAX_STRAIN))
    probe_nodes = [i * cols + j for i, j in scene.data["probes"]["nodes"]]
    quantities = list(scene.data["probes"]["quantities"]) if probe_nodes else []
    want_energy = "energy" in scene.data["outputs"]["plots"]
    want_force = "force" in quantities
    every = int(scene.data["outputs"].get("record_every", 1))
    times, stepnos, positions, strains = [state.t], [0], [state.x.copy()], [diag.max_strain(model, state.x)]
    probes = {q: [] for q in quantities}
    energy = {"kinetic": [], "spring": [], "gravity": []} if want_energy else {}

    def record_energy(s):
        energy["kinetic"].append(diag.kinetic_energy(model, s))
        energy["spring"].append(diag.spring_potential_energy(model, s.x))
        energy["gravity"].append(diag.gravity_potential_energy(model, s.x))

    def record_probes(prev, s, force):
        for q in quantities:
            if q == "position":
                probes[q].append(s.x[probe_nodes])
            elif q == "velocity":
                probes[q].append(s.v[probe_nodes])
            elif q == "displacement":
                probes[q].append(s.x[probe_nodes] - (prev.x[probe_nodes] if prev is not None else s.x[probe_nodes]))
            elif q == "effective_force":
                probes[q].append(s.f_eff[probe_nodes])
            elif q == "force":
                probes[q].append(force[probe_nodes] if force is not None else np.zeros((len(probe_nodes), 3)))

    record_probes(None, state, None)
    if want_energy:
        record_energy(state)
    step_seconds = np.empty(scene.steps)
    failure = None
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=scene.steps, desc=f"{scene.name} [{scene.method}, dt={scene.dt:g}]", unit="step",
                   file=sys.stderr, leave=False, mininterval=0.5)
    done = 0
    peak = strains[0]
    for k in range(scene.steps):
        force = total_force(model, state.x, state.v, state.t) if want_force else None
        t0 = time.perf_counter()
        try:
            new = stepper(model, state, scene.dt)
        except ControllerError as e:
            failure = {"step": k + 1, "time": round(state.t + scene.dt, 12), "reason": str(e)}
            break
        step_seconds[k] = time.perf_counter() - t0
        done = k + 1
        reason = None
        if not (np.isfinite(new.x).all() and np.isfinite(new.v).all()):
            bad = int(np.flatnonzero(~np.isfinite(new.x).all(axis=1) | ~np.isfinite(new.v).all(axis=1))[0])
            reason = f"non-finite position or velocity at node {_node_label(model, bad)}"
        else:
            s = diag.strain(model, new.x)
            worst = int(np.argmax(np.abs(s))) if len(s) else 0
            ms = float(np.abs(s[worst])) if len(s) else 0.0
            peak = max(peak, ms)
            if ms > limit:
                reason = (f"strain {ms:.3g} of the spring {_node_label(model, int(model.spring_i[worst]))}-"
                          f"{_node_label(model, int(model.spring_j[worst]))} is past the limit {limit:g}")
        if reason is not None:
            failure = {"step": k + 1, "time": round(new.t, 12), "reason": reason}
            break
        if (k + 1) % every == 0 or k + 1 == scene.steps:
            times.append(new.t)
            stepnos.append(k + 1)
            positions.append(new.x.copy())
            strains.append(ms)
            record_probes(state, new, force)
            if want_energy:
                record_energy(new)
        state = new
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    result = RunResult(
        scene=scene, built=built, times=np.array(times), steps=np.array(stepnos), positions=np.array(positions),
        probes={q: np.array(v) for q, v in probes.items()}, max_strain=np.array(strains),
        energy={k: np.array(v) for k, v in energy.items()}, step_seconds=step_seconds[:done],
        failure=failure, final_state=state, peak_strain=float(peak))
    return result


def position_error(positions: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(rms, max) over times and nodes of the distance |x - x_ref| between (T, N, 3) arrays."""
    with np.errstate(over="ignore", invalid="ignore"):
        d = np.linalg.norm(positions - reference, axis=2)
    return float(np.sqrt(np.mean(d ** 2))), float(d.max())


def measure_error(result: RunResult) -> None:
    """Error of the recorded positions against the scene's reference solution (in the config's length unit)."""
    ref = result.scene.data["reference"]
    if ref["method"] == "none" or len(result.times) < 2:
        return
    from ..plant import reference_solution
    pick = np.unique(np.linspace(0, len(result.times) - 1, min(len(result.times), MAX_ERROR_FRAMES)).round().astype(int))
    t_eval = result.times[pick]
    rtol, atol = float(ref.get("rtol", 1e-10)), float(ref.get("atol", 1e-12))
    sol = reference_solution(result.built.model, result.built.state, t_eval, method=ref["method"], rtol=rtol, atol=atol)
    rms, worst = position_error(result.positions[pick], sol.positions)
    result.error = {"reference": f"scipy solve_ivp {ref['method']} rtol={rtol:g} atol={atol:g} "
                                 f"({sol.nfev} evaluations), compared at {len(pick)} times, all nodes",
                    "rms_position": rms, "max_position": worst}


def _versions() -> dict:
    import importlib.metadata as md
    out = {"python": platform.python_version()}
    for name in ("fuzzycloth", "numpy", "scipy", "networkx", "scikit-fuzzy", "matplotlib", "PyYAML"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def summary(result: RunResult) -> dict:
    with np.errstate(over="ignore", invalid="ignore"):
        return _summary(result)


def _summary(result: RunResult) -> dict:
    s = result.scene
    model = result.built.model
    return {
        "scene": s.name, "config": s.path, "config_sha256": s.sha256, "overrides": list(s.overrides),
        "stepper": s.method, "stepper_description": result.built.description, "dt": s.dt,
        "steps": int(len(result.step_seconds)), "steps_requested": s.steps,
        "sim_time": float(len(result.step_seconds) * s.dt), "nodes": model.n_nodes, "springs": model.n_springs,
        "stable": result.failure is None, "failure": result.failure,
        "ms_per_step": float(np.median(result.step_seconds) * 1e3) if len(result.step_seconds) else None,
        "max_strain": max(float(np.max(result.max_strain)), result.peak_strain),
        "final_kinetic_energy": float(diag.kinetic_energy(model, result.final_state)),
        "error": result.error, "controller_calibration": result.built.calibration,
        "files": result.files, "versions": _versions(),
    }


def write_probes_csv(result: RunResult, path: Path) -> Path:
    cols = result.built.model.shape[1]
    nodes = [(k // cols, k % cols) for k in [i * cols + j for i, j in result.scene.data["probes"]["nodes"]]]
    buf = io.StringIO()
    w = csv.writer(buf)
    header = ["step", "time"]
    for q in result.probes:
        for (i, j) in nodes:
            header += [f"{q}_{i}_{j}_{c}" for c in "xyz"]
    header.append("max_strain")
    w.writerow(header)
    for r in range(len(result.times)):
        row = [int(result.steps[r]), f"{result.times[r]:.10g}"]
        for q, arr in result.probes.items():
            for p in range(len(nodes)):
                row += [f"{v:.10g}" for v in arr[r, p]]
        row.append(f"{result.max_strain[r]:.10g}")
        w.writerow(row)
    return write_text(path, buf.getvalue())


def _json_safe(value):
    """Standard JSON has no NaN or Infinity (a diverged run's energy can overflow): write null."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def run_scene(scene: Scene, out_dir: str | Path, *, progress: bool = True, animate: bool = False) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = simulate(scene, progress=progress)
    measure_error(result)
    files = [write_probes_csv(result, out / "probes.csv")]
    plots = list(scene.data["outputs"]["plots"])
    if plots or animate or scene.data["outputs"].get("animate"):
        from . import plots as P  # matplotlib only when a picture is asked for
        files += P.write_plots(result, out, plots, animate=animate or bool(scene.data["outputs"].get("animate")))
    result.files = [str(f) for f in files] + [str(out / "summary.json")]
    s = summary(result)
    ours = {Path(f).name for f in result.files}
    s["stale_files"] = sorted(p.name for p in out.iterdir() if p.name in OUTPUT_NAMES and p.name not in ours)
    write_text(out / "summary.json", json.dumps(_json_safe(s), indent=2, allow_nan=False) + "\n")
    return s


def format_summary(s: dict) -> str:
    rows = [("stepper", s["stepper_description"]), ("dt", f"{s['dt']:g} s"),
            ("steps", f"{s['steps']} of {s['steps_requested']} ({s['sim_time']:.4g} s simulated)"),
            ("stable", "yes" if s["stable"] else f"NO - {s['failure']['reason']} at step {s['failure']['step']} "
                                               f"(t = {s['failure']['time']:g} s)"),
            ("ms per step", f"{s['ms_per_step']:.4g} (median)" if s["ms_per_step"] is not None else "-"),
            ("max strain", f"{s['max_strain']:.4g}"), ("final kinetic energy", f"{s['final_kinetic_energy']:.4g}")]
    if s["error"]:
        rows.append(("error vs reference", f"rms {s['error']['rms_position']:.3g}, max {s['error']['max_position']:.3g} "
                                          "(position, the config's length unit)"))
        rows.append(("reference", s["error"]["reference"]))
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
