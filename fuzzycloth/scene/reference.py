"""Reference tracks: the exact ODE solution of a scene at the times its runs are compared with it.

`comparison_times(scene)` are the step times at which a run of the scene is compared with the
reference (at most MAX_ERROR_FRAMES, always the final time). `solve_reference(scene, times)`
integrates the exact ODE (plant/reference.py) and returns a `ReferenceTrack`, which a study can
save once (`track.save(folder)`, `ReferenceTrack.load(folder)`) and pass to every case of the
same `scene.physics_key()`.

Method and fallback. The scene's `reference.method` is used (DOP853 by default in the shipped
scenes), except where an explicit method (DOP853, RK45) would take longer than
REFERENCE_BUDGET_S: its cost is estimated before starting as
    DOP853_EVALS_PER_RAD * duration * omega_bound * (seconds per force evaluation, measured),
with omega_bound the Gershgorin bound on sqrt(eig M^-1 K) at rest (an explicit method's step is
limited by the fastest mode; the constant was measured on the paper flag and variants,
nfev / (duration * omega_bound) = 9-15). Then Radau (implicit, L-stable, with the analytic sparse
Jacobian), whose steps follow the smooth motion instead of the fastest spring, is used, at the
same tolerances; the description and summary name the fallback and the estimate.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAX_ERROR_FRAMES = 2000
DOP853_EVALS_PER_RAD = 16.0
REFERENCE_BUDGET_S = 120.0
MEMMAP_BYTES = 64 * 2 ** 20          # tracks larger than this live in .npy files mapped from disk
EXPLICIT = ("DOP853", "RK45", "RK23")
FALLBACK = "Radau"


def comparison_times(scene) -> np.ndarray:
    """Step times k*dt at which a run of `scene` is compared with the reference: all steps up to
    MAX_ERROR_FRAMES of them, else MAX_ERROR_FRAMES evenly spread; t = 0 and the end included."""
    n = int(scene.steps)
    k = np.unique(np.linspace(0, n, min(n + 1, MAX_ERROR_FRAMES)).round().astype(np.int64))
    return k * float(scene.dt)


def match_steps(times: np.ndarray, dt: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(step numbers, row indices) of the track times that are step times k*dt, 0 <= k <= steps,
    to 1e-9 relative."""
    times = np.asarray(times, dtype=float)
    k = np.rint(times / dt).astype(np.int64)
    ok = (k >= 0) & (k <= steps) & (np.abs(k * dt - times) <= 1e-9 * np.maximum(np.abs(times), dt))
    rows = np.flatnonzero(ok)
    ks, first = np.unique(k[rows], return_index=True)
    return ks, rows[first]


@dataclass
class ReferenceTrack:
    """Positions (T, N, 3) of the exact solution at `times` (T,), and how they were obtained."""
    times: np.ndarray
    positions: np.ndarray
    description: str
    method: str
    info: dict = field(default_factory=dict)
    _tmpdir: str | None = field(default=None, repr=False)

    def save(self, path) -> Path:
        """Write the folder `path` (times.npy, positions.npy, track.json), atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
        try:
            np.save(tmp / "times.npy", np.asarray(self.times, dtype=float))
            out = np.lib.format.open_memmap(tmp / "positions.npy", mode="w+", dtype=np.float64,
                                            shape=tuple(self.positions.shape))
            step = max(1, MEMMAP_BYTES // max(1, self.positions[0].nbytes if len(self.positions) else 1))
            for a in range(0, len(self.positions), step):
                out[a:a + step] = self.positions[a:a + step]
            out.flush()
            del out
            (tmp / "track.json").write_text(json.dumps({"description": self.description, "method": self.method,
                                                        "info": self.info}, indent=2) + "\n", encoding="utf-8")
            if path.exists():
                old = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.old."))
                os.replace(path, old / "x")
                os.replace(tmp, path)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, path)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
        return path

    @classmethod
    def load(cls, path) -> "ReferenceTrack":
        path = Path(path)
        meta = json.loads((path / "track.json").read_text(encoding="utf-8"))
        times = np.load(path / "times.npy")
        pos = np.load(path / "positions.npy", mmap_mode="r")
        if pos.nbytes <= MEMMAP_BYTES:
            pos = np.array(pos)
        return cls(times=times, positions=pos, description=meta["description"], method=meta["method"],
                   info=meta.get("info", {}))

    def __del__(self):
        if self._tmpdir:
            shutil.rmtree(self._tmpdir, ignore_errors=True)


def _model_and_state(scene, built=None):
    if built is not None:
        return built.model, built.state
    from .build import build_model, build_state
    model = build_model(scene)
    return model, build_state(scene, model)


def estimate_explicit_seconds(model, state, duration: float) -> dict:
    """Estimated cost of an explicit reference (see the module docstring)."""
    from ..plant.diagnostics import stable_step_estimate  # noqa: F401  (same module as omega_max)
    from ..plant.forces import total_force
    import scipy.sparse as sp
    from ..plant import forces as F
    free = np.repeat(~model.pinned_mask(state.t), 3)
    idx = np.flatnonzero(free)
    if model.n_springs and idx.size:
        dfdx, _ = F.spring_jacobian(model, np.asarray(model.rest_positions), np.zeros((model.n_nodes, 3)))
        k = (-dfdx).tocsr()[idx][:, idx]
        s = sp.diags(1.0 / np.sqrt(model.mass_dofs[idx]))
        omega = math.sqrt(max(float(np.max(np.asarray(abs(s @ k @ s).sum(axis=1)).ravel())), 0.0))
    else:
        omega = 0.0
    reps = []
    for _ in range(3):
        t0 = time.perf_counter()
        total_force(model, state.x, state.v, state.t)
        reps.append(time.perf_counter() - t0)
    per_eval = float(np.median(reps))
    nfev = DOP853_EVALS_PER_RAD * duration * omega + 100
    return {"omega_bound": omega, "seconds_per_evaluation": per_eval, "evaluations": nfev,
            "seconds": nfev * per_eval}


def choose_method(scene, model, state, method=None, *, t_end=None) -> tuple[str, str, dict | None]:
    """(method to use, note for the description, estimate) for a reference of `scene`."""
    ref = scene.data["reference"]
    asked = method or ref["method"]
    if asked == "none":
        raise ValueError(f"scene {scene.name} declares no reference (reference.method: none)")
    duration = float(t_end if t_end is not None else scene.steps * scene.dt)
    if asked not in EXPLICIT:
        return asked, "", None
    est = estimate_explicit_seconds(model, state, duration)
    if est["seconds"] > REFERENCE_BUDGET_S:
        return FALLBACK, (f"; fallback: {asked} estimated {est['seconds']:.0f} s (> budget {REFERENCE_BUDGET_S:g} s, "
                          f"omega_bound {est['omega_bound']:.3g} rad/s), so {FALLBACK} with the analytic Jacobian"), est
    return asked, "", est


class ReferenceBar:
    """tqdm bar in simulated seconds, driven by the integrator's time."""

    def __init__(self, total: float, desc: str, enabled: bool):
        self.bar = None
        if enabled and total > 0:
            from tqdm import tqdm
            self.bar = tqdm(total=float(total), desc=desc, unit="sim s", file=sys.stderr, leave=False,
                            mininterval=0.5, bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} sim s [{elapsed}<{remaining}]")
        self.total = float(total)

    def __call__(self, t: float) -> None:
        if self.bar is not None:
            t = min(t, self.total)
            if t > self.bar.n:
                self.bar.update(t - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def integrator_for(scene, model, state, t_end: float, method=None, on_time=None):
    """(ReferenceIntegrator, description prefix, method used, estimate)."""
    from ..plant.reference import ReferenceIntegrator
    ref = scene.data["reference"]
    used, note, est = choose_method(scene, model, state, method, t_end=t_end)
    rtol, atol = float(ref.get("rtol", 1e-10)), float(ref.get("atol", 1e-12))
    integ = ReferenceIntegrator(model, state, t_end, method=used, rtol=rtol, atol=atol, on_time=on_time)
    return integ, f"scipy {used} rtol={rtol:g} atol={atol:g}{note}", used, est


def solve_reference(scene, times, method=None, *, progress: bool = False, built=None) -> ReferenceTrack:
    """The exact solution of `scene` at `times` (sorted, from 0 to at most the end time).

    method None: the scene's reference.method, with the documented fallback."""
    times = np.asarray(times, dtype=float).ravel()
    if times.size == 0 or np.any(np.diff(times) < 0) or times[0] < 0 or not np.all(np.isfinite(times)):
        raise ValueError("times must be a non-empty sorted array of finite times >= 0")
    model, state = _model_and_state(scene, built)
    t_end = float(times[-1])
    bar = ReferenceBar(t_end, f"reference {scene.name}", progress)
    integ, desc, used, est = integrator_for(scene, model, state, t_end, method, on_time=bar)
    shape = (times.size, model.n_nodes, 3)
    tmpdir = None
    if times.size * model.n_nodes * 3 * 8 > MEMMAP_BYTES:
        tmpdir = tempfile.mkdtemp(prefix="fuzzycloth-ref-")
        pos = np.lib.format.open_memmap(os.path.join(tmpdir, "positions.npy"), mode="w+", dtype=np.float64,
                                        shape=shape)
    else:
        pos = np.empty(shape)
    t0 = time.perf_counter()
    try:
        for i, t in enumerate(times):
            pos[i] = integ.positions_at(t)
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    info = {"evaluations": integ.evaluations(), "seconds": seconds, "method_asked": method or scene.data["reference"]["method"],
            "method": used, "estimate": est, "nodes": model.n_nodes}
    description = f"{desc} ({integ.evaluations()} evaluations, {seconds:.3g} s), at {times.size} times"
    return ReferenceTrack(times=times, positions=pos, description=description, method=used, info=info,
                          _tmpdir=tmpdir)
