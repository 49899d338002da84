"""The one place where the study engine calls into the run level.

Everything a study needs from a single case goes through here: loading a case's scene,
its keys (case key, physics key), the times at which it is compared with a reference,
solving and storing that reference, and running the case to a flat, JSON-able record.

The functions follow the shared contracts (branch `run`: `run_case`, `comparison_times`,
`solve_reference`, `ReferenceTrack`; branch `scene`: `Scene.physics_key()`, `Scene.as_dict()`).
Until those land, this module implements them over the API of today (`load_scene`,
`simulate`, `reference_solution`), with the same names and result keys, so the engine above
does not change when it switches.
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

# -- thresholds of the outcome (stated in every report) ---------------------------------------
FROZEN_SHARE = 0.10      # frozen: at least this share of free components where no rule fires, at the end
SATURATED_SHARE = 0.50   # saturated: at least this share of rule inputs beyond the operating range, at the end
MAX_ERROR_FRAMES = 2000  # a run is compared with its reference at most at this many step times
STIFF_OMEGA_T = 3.0e4    # above omega_max * end time, DOP853 is too slow: the reference falls back to Radau

OUTCOME_RULES = (f"ok: ran to the end; diverged: non-finite state, strain past the scene's max_strain, or the "
                 f"controller refused its input; frozen: at least {100 * FROZEN_SHARE:g} % of the free node "
                 f"components sit where no rule fires at the end (the fuzzy step moves them by no_fire); "
                 f"saturated: at least {100 * SATURATED_SHARE:g} % of the free components' rule inputs lie beyond "
                 "the rule base's operating range (between the peaks of its outermost input terms) at the end. "
                 "frozen and saturated apply to fuzzy runs only.")


def load_case_scene(path: str, overrides):
    from ..scene.config import load_scene
    return load_scene(path, list(overrides))


# -- code version ------------------------------------------------------------------------
_NOT_RESULTS = {"study/report.py", "study/commands.py", "study/executors.py", "study/store.py", "study/spec.py",
                "study/axes.py", "scene/paper.py", "cli.py", "figures.py", "scene/plots.py", "fuzzy/plot.py"}


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """sha256 of the package's source that can change a case's result (everything but the study
    engine's own bookkeeping and the plotting code). Part of every case key, so a code change
    never reuses a stale result."""
    import fuzzycloth
    root = Path(fuzzycloth.__file__).parent
    h = hashlib.sha256(fuzzycloth.__version__.encode())
    for f in sorted(list(root.rglob("*.py")) + list(root.rglob("schemas/*.yaml"))):
        rel = f.relative_to(root).as_posix()
        if rel in _NOT_RESULTS:
            continue
        h.update(rel.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def resolved(scene) -> dict:
    """The scene's canonical resolved data (rule path absolute, rule file's content hash)."""
    if hasattr(scene, "as_dict"):
        return scene.as_dict()
    import copy
    d = copy.deepcopy(scene.data)
    d.pop("name", None)
    d.pop("description", None)
    d["steps"] = scene.steps
    ctl = d.get("stepper", {}).get("controller")
    if scene.rules_path:
        ctl["rules"] = str(Path(scene.rules_path).resolve())
        d["rules_sha256"] = hashlib.sha256(Path(scene.rules_path).read_bytes()).hexdigest()
    return d


def case_key(scene, want=()) -> str:
    d = resolved(scene)
    for k in ("outputs", "probes"):  # what is drawn or probed does not change the case's record
        d.pop(k, None)
    return hashlib.sha256(_canonical({"scene": d, "want": sorted(want), "code": code_version()}).encode()).hexdigest()


def physics_key(scene) -> str:
    """What fixes the exact ODE solution: cloth, springs, forces, pins, initial state, end time."""
    if hasattr(scene, "physics_key"):
        return scene.physics_key()
    d = scene.data
    phys = {k: d.get(k) for k in ("cloth", "springs", "forces", "pins", "initial")}
    phys["end_time"] = round(scene.steps * scene.dt, 12)
    return hashlib.sha256(_canonical(phys).encode()).hexdigest()


def reference_key(scene) -> str:
    ref = scene.data.get("reference", {"method": "none"})
    return hashlib.sha256(_canonical({"physics": physics_key(scene), "reference": ref,
                                      "code": code_version()}).encode()).hexdigest()[:24]


def wants_reference(scene) -> bool:
    return scene.data.get("reference", {}).get("method", "none") != "none"


def comparison_times(scene) -> np.ndarray:
    """Step times at which a run of this scene is compared with the reference: at most
    MAX_ERROR_FRAMES of them, evenly spread over the steps, always the final one."""
    n = scene.steps
    k = np.unique(np.linspace(1, n, min(n, MAX_ERROR_FRAMES)).round().astype(np.int64))
    return np.round(k * scene.dt, 12)


# -- reference tracks ---------------------------------------------------------------------
class ReferenceTrack:
    """A reference solution sampled at fixed times: times (T,), positions (T, N, 3)."""

    def __init__(self, times, positions, description: str, method: str):
        self.times = np.asarray(times, dtype=float)
        self.positions = positions
        self.description = description
        self.method = method

    def save(self, path) -> None:
        from ..atomic import atomic_path
        path = Path(path)
        with atomic_path(path.with_suffix(".npy")) as tmp:
            with open(tmp, "wb") as fh:
                np.save(fh, np.asarray(self.positions))
        with atomic_path(path.with_suffix(".json")) as tmp:
            Path(tmp).write_text(json.dumps({"times": self.times.tolist(), "description": self.description,
                                             "method": self.method}))

    @classmethod
    def load(cls, path) -> "ReferenceTrack":
        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        pos = np.load(path.with_suffix(".npy"), mmap_mode="r")
        return cls(meta["times"], pos, meta["description"], meta["method"])

    @staticmethod
    def exists(path) -> bool:
        path = Path(path)
        return path.with_suffix(".json").is_file() and path.with_suffix(".npy").is_file()

    def index_of(self, times) -> np.ndarray:
        """Index of each time in the track (-1 where it is not one of the track's times, to 1e-9 rel.)."""
        times = np.asarray(times, dtype=float)
        i = np.clip(np.searchsorted(self.times, times), 0, len(self.times) - 1)
        out = np.full(len(times), -1)
        for cand in (i, np.maximum(i - 1, 0)):
            ok = np.abs(self.times[cand] - times) <= 1e-9 * np.maximum(1.0, np.abs(times))
            out = np.where((out < 0) & ok, cand, out)
        return out


def reference_plan(scene) -> tuple[str, dict]:
    """(method, tolerances) of the reference of a scene; DOP853 falls back to Radau (implicit, with
    the analytic Jacobian) where the scene is stiff: omega_max * end time > STIFF_OMEGA_T."""
    ref = scene.data["reference"]
    method = ref["method"]
    tol = {"rtol": float(ref.get("rtol", 1e-10)), "atol": float(ref.get("atol", 1e-12))}
    if method in ("DOP853", "RK45"):
        from ..plant.diagnostics import stable_step_estimate
        from ..scene.build import build_model
        om = stable_step_estimate(build_model(scene))["omega_max"]
        if om * scene.steps * scene.dt > STIFF_OMEGA_T:
            return "Radau", tol
    return method, tol


def solve_reference(scene, times, method=None, tick=None) -> ReferenceTrack:
    """The exact ODE of `scene` solved at `times`, in chunks so that `tick(done_fraction)` can
    report progress. method None: the scene's own reference.method (with the fallback above)."""
    from ..plant import reference_solution
    from ..plant.model import ClothState
    from ..scene.build import build
    plan, tol = reference_plan(scene)
    method = method or plan
    b = build(_without_controller(scene))
    model, state = b.model, b.state
    times = np.unique(np.round(np.asarray(times, dtype=float), 12))
    chunks = np.array_split(np.arange(len(times)), max(1, min(20, len(times))))
    pos = np.empty((len(times), model.n_nodes, 3))
    nfev = 0
    for c, idx in enumerate(chunks):
        if not len(idx):
            continue
        sol = reference_solution(model, state, times[idx], method=method, **tol)
        nfev += sol.nfev
        pos[idx] = sol.positions
        state = ClothState(x=sol.positions[-1].copy(), v=sol.velocities[-1].copy(),
                           f_eff=np.zeros_like(state.f_eff), t=float(times[idx][-1]), step=0)
        if tick:
            tick((c + 1) / len(chunks))
    fallback = " (fallback from DOP853: the scene is stiff)" if method != scene.data["reference"]["method"] else ""
    desc = (f"scipy solve_ivp {method}{fallback} rtol={tol['rtol']:g} atol={tol['atol']:g}, {nfev} evaluations, "
            f"{len(times)} times")
    return ReferenceTrack(times, pos, desc, method)


def _without_controller(scene):
    """The same physics with a plain stepper (the reference needs only the model and initial state)."""
    if scene.method not in ("fuzzy", "linear"):
        return scene
    return load_case_scene(scene.path, list(scene.overrides) + ["stepper.method=symplectic_euler",
                                                                "stepper.controller=null"])


# -- running a case -----------------------------------------------------------------------
def _operating_range(var) -> tuple[float, float]:
    """Between the peaks of the outermost input terms (the innermost point of a plateau)."""
    grid = var.grid
    peaks = []
    for t in var.terms:
        m = t.membership(grid)
        top = grid[m >= m.max() - 1e-12]
        centre = 0.5 * (var.universe[0] + var.universe[1])
        peaks.append(top[np.argmin(np.abs(top - centre))])
    return float(min(peaks)), float(max(peaks))


class Watch:
    """Which free components of a fuzzy scene fire no rule, are clipped, or are beyond the operating range."""

    def __init__(self, scene, spec):
        from ..fuzzy.inference import Prepared
        ctl = scene.data["stepper"]["controller"]
        self.input = ctl.get("input", spec.input_names[0])
        self.output = ctl.get("output", spec.output_names[0])
        self.input_scale = float(ctl.get("input_scale", 1.0))
        var = spec.variable(self.input)
        self.universe = tuple(var.universe)
        self.operating_range = _operating_range(var)
        self.prep = Prepared(spec)

    def classify(self, obs: np.ndarray) -> dict:
        u = obs * self.input_scale
        clipped = (u < self.universe[0]) | (u > self.universe[1])
        uc = np.clip(u, *self.universe)
        fired = self.prep.fired(self.prep.activations({self.input: uc}), self.output)
        beyond = (u < self.operating_range[0]) | (u > self.operating_range[1])
        return {"no_fire": ~fired, "clipped": clipped, "beyond_operating": beyond}


def _omega_max(model, x) -> float:
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    from ..plant.forces import spring_jacobian
    idx = np.flatnonzero(np.repeat(~model.pinned_mask(0.0), 3))
    if model.n_springs == 0 or idx.size == 0:
        return 0.0
    dfdx, _ = spring_jacobian(model, np.asarray(x, float), np.zeros_like(x))
    k = (-dfdx).tocsr()[idx][:, idx]
    s = sp.diags(1.0 / np.sqrt(model.mass_dofs[idx]))
    a = (s @ k @ s).tocsr()
    a = 0.5 * (a + a.T)
    if idx.size <= 600:
        lam = float(np.linalg.eigvalsh(a.toarray())[-1])
    else:
        lam = float(spla.eigsh(a, k=1, which="LA", return_eigenvectors=False, tol=1e-8)[0])
    return math.sqrt(max(lam, 0.0))


def _rms(d) -> float:
    return float(np.sqrt(np.mean(d ** 2)))


def run_case(scene, *, reference: ReferenceTrack | None = None, progress: bool = False, want=()) -> dict:
    """Simulate one scene, write no files, return a flat JSON-able record (contract 2)."""
    from ..plant import diagnostics as diag
    from ..scene.run import simulate
    with np.errstate(over="ignore", invalid="ignore"):
        res = simulate(scene, progress=progress)
        model = res.built.model
        steps = int(len(res.step_seconds))
        sim_time = steps * scene.dt
        cpu = float(np.sum(res.step_seconds))
        free = ~model.pinned_mask(res.final_state.t)
        n_free = 3 * int(free.sum())
        rec = {"outcome": "ok", "outcome_reason": "", "failure": res.failure, "steps": steps,
               "steps_requested": scene.steps, "dt": scene.dt, "sim_time": sim_time,
               "ms_per_step": float(np.median(res.step_seconds) * 1e3) if steps else None,
               "cpu_s": cpu, "cpu_s_per_sim_s": cpu / sim_time if sim_time > 0 else None,
               "max_strain": max(float(np.max(res.max_strain)), res.peak_strain),
               "final_kinetic_energy": float(diag.kinetic_energy(model, res.final_state)),
               "free_components": n_free, "no_fire_components": None, "clipped_components": None,
               "frozen_components": None, "saturated_share": None,
               "error_rms": None, "error_final": None, "error_max": None, "reference": None,
               "energy_final": {"kinetic": float(diag.kinetic_energy(model, res.final_state)),
                                "spring": float(diag.spring_potential_energy(model, res.final_state.x)),
                                "gravity": float(diag.gravity_potential_energy(model, res.final_state.x))}}
        spec = res.built.rules
        if spec is not None:
            w = Watch(scene, spec)
            c = w.classify(res.final_state.f_eff)
            nf = int(c["no_fire"][free].sum())
            rec["no_fire_components"] = nf
            rec["clipped_components"] = int(c["clipped"][free].sum())
            rec["frozen_components"] = nf
            rec["saturated_share"] = float(c["beyond_operating"][free].mean()) if n_free else 0.0
            rec["operating_range"] = list(w.operating_range)
        if res.failure is not None:
            rec["outcome"] = "diverged"
            rec["outcome_reason"] = f"{res.failure['reason']} at step {res.failure['step']} (t = {res.failure['time']:g} s)"
        elif spec is not None and n_free and rec["frozen_components"] / n_free >= FROZEN_SHARE:
            rec["outcome"] = "frozen"
            rec["outcome_reason"] = (f"{rec['frozen_components']} of {n_free} free components fire no rule at the end "
                                     f"(threshold {100 * FROZEN_SHARE:g} %)")
        elif spec is not None and rec["saturated_share"] >= SATURATED_SHARE:
            rec["outcome"] = "saturated"
            rec["outcome_reason"] = (f"{100 * rec['saturated_share']:.0f} % of the free components' rule inputs are "
                                     f"beyond the operating range {w.operating_range[0]:g}..{w.operating_range[1]:g} "
                                     f"(threshold {100 * SATURATED_SHARE:g} %)")
        if reference is not None and len(res.times) > 1:
            idx = reference.index_of(res.times)
            # compared at this case's own comparison times only (not at others' that it happens to share)
            own = np.isin(np.round(res.times, 9), np.round(comparison_times(scene), 9))
            ok = (idx >= 0) & own
            if ok.any():
                d = np.linalg.norm(res.positions[ok] - np.asarray(reference.positions[idx[ok]]), axis=2)
                rec["error_rms"] = _rms(d)
                rec["error_final"] = _rms(d[-1])
                rec["error_max"] = float(d.max())
                rec["reference"] = f"{reference.description}; compared at {int(ok.sum())} times, all nodes"
        if "stability" in want:
            rec["omega_max_rest"] = _omega_max(model, model.rest_positions)
            k = int(np.argmax(res.max_strain))
            rec["omega_max_deformed"] = _omega_max(model, res.positions[k])
            rec["deformed_strain"] = float(res.max_strain[k])
            drags = [d.c for d in model.force_terms(__import__("fuzzycloth.plant.forces", fromlist=["Drag"]).Drag)]
            rec["drag"] = float(sum(drags))
            rec["mass_min"] = float(np.min(model.mass))
    return _json_safe(rec)


def _json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return _json_safe(v.item())
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


def execute(payload: dict) -> dict:
    """Worker entry point: load the case's scene, its reference from disk, run it. Never raises:
    an exception or refusal becomes a record with outcome 'failed' and its reason."""
    t0 = time.perf_counter()
    try:
        scene = load_case_scene(payload["scene"], payload["overrides"])
        ref = ReferenceTrack.load(payload["reference"]) if payload.get("reference") else None
        rec = run_case(scene, reference=ref, want=tuple(payload.get("want", ())))
    except Exception as e:  # noqa: BLE001 - a failing case is a result, recorded with its reason
        from ..errors import InputError
        kind = "refused" if isinstance(e, InputError) else type(e).__name__
        rec = {"outcome": "failed", "outcome_reason": f"{kind}: {e}".strip()[:2000], "failure": {"reason": str(e)}}
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def execute_reference(payload: dict) -> dict:
    """Worker entry point for a reference: solve and save it; returns its description."""
    scene = load_case_scene(payload["scene"], payload["overrides"])
    track = solve_reference(scene, np.asarray(payload["times"]))
    track.save(payload["path"])
    return {"description": track.description, "method": track.method}


def execute_warm(payload: dict) -> dict:
    """Worker entry point: build a rule file's evaluator once (it is cached on disk), so that the
    cases using it do not all build it at the same time."""
    from ..fuzzy.rulefile import load_rules
    from ..scene.build import _evaluator_class
    Evaluator = _evaluator_class()
    Evaluator(load_rules(payload["rules"]))
    return {"rules": payload["rules"]}


def rules_of(scene) -> str | None:
    return scene.rules_path if scene.method == "fuzzy" else None
