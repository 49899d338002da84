"""Reference tracks: the exact ODE solution of a scene at the times its runs are compared with it.

`comparison_times(scene)` are the step times at which a run of the scene is compared with the
reference (at most MAX_ERROR_FRAMES, always the final time). `solve_reference(scene, times)`
integrates the exact ODE (plant/reference.py) and returns a `ReferenceTrack`, which a study can
save once (`track.save(folder)`, `ReferenceTrack.load(folder)`) and pass to every case of the
same `scene.physics_key()`.

Method and fallback. The scene's `reference.method` is used (DOP853 in the shipped scenes).
For an explicit method (DOP853, RK45) the cost is estimated before starting:
    evaluations = DOP853_EVALS_PER_RAD * duration * omega_bound + EVALS_TO_START
with omega_bound the Gershgorin bound on sqrt(eig M^-1 K) at rest (an explicit method's step is
limited by the fastest mode; nfev / (duration * omega_bound) measured 9-20 on the paper flag, a small
shear-only cloth and their variants), times the seconds per evaluation measured on the solver's first ESTIMATE_STEPS
steps. Where that exceeds REFERENCE_BUDGET_S, the fallback is DOP853 at rtol FALLBACK_RTOL, atol
FALLBACK_ATOL: about 0.35x the evaluations, still within 1e-8 of the 1e-10 solution on the paper
flag at k = 1e4 and 1e5 (far below any stepper's error). Radau with the analytic sparse Jacobian,
the other candidate, was measured 15-40x SLOWER than DOP853 on those scenes (at rtol 1e-10 and
1e-6: the cloth's fast modes are undamped oscillations, which an implicit method must resolve
too, at the price of sparse LU factorisations), so it is not the fallback; it stays available
as `reference.method: Radau`. The description and summary name the fallback and the estimates.

Radau has the same budget: its cost is estimated before the work starts from its first
IMPLICIT_PROBE_STEPS steps (seconds and evaluations per simulated second, extrapolated), and
past the budget DOP853 is used instead (with DOP853's own estimate and tolerance fallback). The
budget is REFERENCE_BUDGET_S, or the limit reference_seconds (FUZZYCLOTH_LIMIT_REFERENCE_SECONDS).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAX_ERROR_FRAMES = 2000
DOP853_EVALS_PER_RAD = 24.0
REFERENCE_BUDGET_S = 120.0
MEMMAP_BYTES = 64 * 2 ** 20          # tracks larger than this live in .npy files mapped from disk
EXPLICIT = ("DOP853", "RK45", "RK23")
ESTIMATE_STEPS = 8                   # solver steps timed to measure the cost of one evaluation
EVALS_TO_START = 300                 # evaluations a short run needs whatever its omega (measured: 644 for 0.4 s at omega 90)
FALLBACK_RTOL, FALLBACK_ATOL = 1e-7, 1e-9
IMPLICIT_PROBE_STEPS = 20           # steps of an implicit solver timed to estimate its cost
IMPLICIT_PROBE_S = 3.0               # ... for at most this many seconds
FALLBACK_EVALS_RATIO = 0.4           # evaluations at the fallback tolerance / at 1e-10 (measured 0.34-0.37)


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


def estimate_explicit_seconds(model, state, duration: float, method: str = "DOP853", rtol: float = 1e-10,
                              atol: float = 1e-12) -> dict:
    """Estimated cost of an explicit reference (see the module docstring): the number of
    evaluations from the Gershgorin bound on omega, the time per evaluation measured on the
    solver's first steps (its own overhead included)."""
    import scipy.integrate as si
    import scipy.sparse as sp
    from ..plant import forces as F
    from ..plant.reference import _rhs_factory
    pinned = model.pinned_mask(state.t)
    idx = np.flatnonzero(np.repeat(~pinned, 3))
    if model.n_springs and idx.size:
        dfdx, _ = F.spring_jacobian(model, np.asarray(model.rest_positions), np.zeros((model.n_nodes, 3)))
        k = (-dfdx).tocsr()[idx][:, idx]
        s = sp.diags(1.0 / np.sqrt(model.mass_dofs[idx]))
        omega = math.sqrt(max(float(np.max(np.asarray(abs(s @ k @ s).sum(axis=1)).ravel())), 0.0))
    else:
        omega = 0.0
    rhs, _ = _rhs_factory(model, pinned)
    y0 = np.concatenate([np.asarray(state.x, float).ravel(), np.asarray(state.v, float).ravel()])
    solver = getattr(si, method)(rhs, float(state.t), y0, float(state.t) + max(duration, 1e-9), rtol=rtol, atol=atol)
    t0 = time.perf_counter()
    for _ in range(ESTIMATE_STEPS):
        if solver.status != "running":
            break
        solver.step()
    per_eval = (time.perf_counter() - t0) / max(1, solver.nfev)
    nfev = DOP853_EVALS_PER_RAD * duration * omega + EVALS_TO_START
    if rtol >= FALLBACK_RTOL:
        nfev *= FALLBACK_EVALS_RATIO
    return {"omega_bound": omega, "seconds_per_evaluation": per_eval, "evaluations": nfev,
            "seconds": nfev * per_eval}


def reference_budget() -> float:
    """Seconds a reference may be estimated to take: REFERENCE_BUDGET_S, or the limit
    reference_seconds when its environment variable is set."""
    from .. import limits
    if os.environ.get(limits.REFERENCE_SECONDS.env):
        return float(limits.REFERENCE_SECONDS.value)
    return REFERENCE_BUDGET_S


def estimate_implicit_seconds(model, state, duration: float, method: str = "Radau", rtol: float = 1e-10,
                              atol: float = 1e-12) -> dict:
    """Estimated cost of an implicit reference (Radau, BDF, LSODA): its step count cannot be
    told from omega (Newton iterations, Jacobians and LU factorisations vary with the scene), so
    the solver is run for IMPLICIT_PROBE_STEPS steps (at most IMPLICIT_PROBE_S seconds) and the
    seconds and evaluations per simulated second measured there are extrapolated to `duration`.
    A solver that fails in the probe is estimated as infinitely dear (so the fallback is used)."""
    import scipy.integrate as si
    from ..plant.reference import _rhs_factory
    pinned = model.pinned_mask(state.t)
    rhs, jac = _rhs_factory(model, pinned)
    y0 = np.concatenate([np.asarray(state.x, float).ravel(), np.asarray(state.v, float).ravel()])
    t_start = float(state.t)
    t_stop = t_start + max(duration, 1e-9)
    kw = {"jac": jac} if method in ("Radau", "BDF", "LSODA") else {}
    solver = getattr(si, method)(rhs, t_start, y0, t_stop, rtol=rtol, atol=atol, **kw)
    t0 = time.perf_counter()
    steps = 0
    while solver.status == "running" and steps < IMPLICIT_PROBE_STEPS and time.perf_counter() - t0 < IMPLICIT_PROBE_S:
        solver.step()
        steps += 1
    seconds = time.perf_counter() - t0
    reached = float(solver.t) - t_start
    nfev = int(getattr(solver, "nfev", 0))
    if solver.status == "failed" or reached <= 0:
        return {"probe_steps": steps, "probe_seconds": seconds, "probe_reached": reached, "evaluations": math.inf,
                "seconds": math.inf}
    scale = max(duration, 1e-9) / reached if solver.status == "running" else 1.0
    return {"probe_steps": steps, "probe_seconds": seconds, "probe_reached": reached,
            "evaluations": nfev * scale, "seconds": seconds * scale}


def choose_method(scene, model, state, method=None, *, t_end=None) -> dict:
    """How a reference of `scene` is solved: {method, rtol, atol, note, estimate}."""
    ref = scene.data["reference"]
    asked = method or ref["method"]
    if asked == "none":
        raise ValueError(f"scene {scene.name} declares no reference (reference.method: none)")
    rtol, atol = float(ref.get("rtol", 1e-10)), float(ref.get("atol", 1e-12))
    out = {"method": asked, "rtol": rtol, "atol": atol, "note": "", "estimate": None}
    duration = float(t_end if t_end is not None else scene.steps * scene.dt)
    if asked not in EXPLICIT:
        # the same budget as DOP853's: estimated before the work starts; past it, the explicit
        # reference (with its own estimate and tolerance fallback) is used instead
        est = estimate_implicit_seconds(model, state, duration, asked, rtol, atol)
        out["estimate"] = est
        if est["seconds"] <= reference_budget():
            return out
        explicit = choose_method(scene, model, state, "DOP853", t_end=t_end)
        shown = "inf" if not math.isfinite(est["seconds"]) else f"{est['seconds']:.0f}"
        why = (f"{asked} failed in its first {est['probe_steps']} step(s)" if not math.isfinite(est["seconds"]) else
               f"{asked} at rtol={rtol:g} estimated {shown} s and {est['evaluations']:.3g} evaluations from its first "
               f"{est['probe_steps']} steps ({est['probe_reached']:.3g} of {duration:.3g} sim s in "
               f"{est['probe_seconds']:.2g} s)")
        explicit["note"] = (f"; fallback: {why} (> budget {reference_budget():g} s), so DOP853"
                            + (f" at rtol={rtol:g}" if explicit["method"] == "DOP853" and explicit["rtol"] == rtol else "")
                            + explicit["note"].replace("; fallback: ", "; then: "))
        explicit["implicit_estimate"] = est
        return explicit
    est = estimate_explicit_seconds(model, state, duration, asked, rtol, atol)
    out["estimate"] = est
    if est["seconds"] > reference_budget() and rtol < FALLBACK_RTOL:
        loose = dict(est, evaluations=est["evaluations"] * FALLBACK_EVALS_RATIO,
                     seconds=est["seconds"] * FALLBACK_EVALS_RATIO)
        out.update(method="DOP853", rtol=FALLBACK_RTOL, atol=FALLBACK_ATOL, estimate=loose,
                   note=(f"; fallback: {asked} at rtol={rtol:g} estimated {est['seconds']:.0f} s (> budget "
                         f"{reference_budget():g} s; omega_bound {est['omega_bound']:.3g} rad/s), so DOP853 at "
                         f"rtol={FALLBACK_RTOL:g} atol={FALLBACK_ATOL:g}, estimated {loose['seconds']:.0f} s"))
        if loose["seconds"] > reference_budget():
            out["note"] += " (still over budget: no cheaper reference of this accuracy)"
    return out


class ReferenceBar:
    """tqdm bar in simulated seconds, driven by the integrator's time."""

    def __init__(self, total: float, desc: str, enabled: bool):
        self.bar = None
        if enabled and total > 0:
            from ..progress import bar
            self.bar = bar(total=float(total), desc=desc, unit="sim s", amount="{n:.3g}/{total:.3g} sim s",
                           measured_after=0)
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
    c = choose_method(scene, model, state, method, t_end=t_end)
    integ = ReferenceIntegrator(model, state, t_end, method=c["method"], rtol=c["rtol"], atol=c["atol"],
                                on_time=on_time)
    return integ, f"scipy {c['method']} rtol={c['rtol']:g} atol={c['atol']:g}{c['note']}", c["method"], c["estimate"]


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
