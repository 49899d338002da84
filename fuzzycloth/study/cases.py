"""The one place where the study engine calls into the run level.

Everything a study needs from a single case goes through here: loading a case's scene,
its keys (case key, physics key), the times at which it is compared with a reference,
solving and storing that reference, and running the case to a flat, JSON-able record.

It is written against the shared contracts: `run_case`, `comparison_times`, `solve_reference`
and `ReferenceTrack` of the run level (fuzzycloth.scene.run, fuzzycloth.scene.reference) and the
typed Scene's `physics_key()` and `as_dict()` (fuzzycloth.scene.config). The parent resolves each
case's scene once; a worker receives a `CaseJob` (the typed scene, its rule file parsed into it)
and the case's reference (`TrackData` through Dask, or `StoredTrack` on a shared disk), calls
`execute` and returns the record: it reads no study file and writes nothing.
"""
from __future__ import annotations

import functools
import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

def outcome_rules() -> str:
    """The outcome thresholds, as the run level states them (fuzzycloth.scene.outcome)."""
    from ..scene import outcome as O
    return O.rules_text()


def load_case_scene(path: str, overrides, origins: dict | None = None):
    """A case's scene; `origins` locates each override where the study wrote it (see Study.origins)."""
    from ..scene.config import load_scene
    return load_scene(path, list(overrides), origins=origins)


# -- code version ------------------------------------------------------------------------
_NOT_RESULTS = {"study/report.py", "study/ranking.py", "study/executors.py", "study/store.py", "study/spec.py",
                "study/axes.py", "paper.py", "cli.py", "figures.py", "scene/plots.py", "fuzzy/plot.py"}
_NOT_RESULTS_FOLDERS = ("commands/",)   # the CLI's command families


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
        if rel in _NOT_RESULTS or rel.startswith(_NOT_RESULTS_FOLDERS):
            continue
        h.update(rel.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def resolved(scene) -> dict:
    """The scene's canonical resolved data (rule path absolute, rule file's content hash)."""
    return scene.as_dict()


def case_key(scene, want=()) -> str:
    d = resolved(scene)
    for k in ("outputs", "probes", "name", "description"):  # what is drawn, probed or named does not change the record
        d.pop(k, None)
    return hashlib.sha256(_canonical({"scene": d, "want": sorted(want), "code": code_version()}).encode()).hexdigest()


def physics_key(scene) -> str:
    """What fixes the exact ODE solution: cloth, springs, forces, pins, initial state, end time."""
    return scene.physics_key()


def reference_key(scene) -> str:
    ref = scene.data.get("reference", {"method": "none"})
    return hashlib.sha256(_canonical({"physics": physics_key(scene), "reference": ref,
                                      "code": code_version()}).encode()).hexdigest()[:24]


def wants_reference(scene) -> bool:
    return scene.data.get("reference", {}).get("method", "none") != "none"


def comparison_times(scene) -> np.ndarray:
    from ..scene.reference import comparison_times as ct
    return ct(scene)


def reference_path(folder, key: str) -> Path:
    return Path(folder) / key


def reference_exists(path) -> bool:
    return (Path(path) / "track.json").is_file() and (Path(path) / "positions.npy").is_file()


def reference_description(path) -> str | None:
    meta = Path(path) / "track.json"
    return json.loads(meta.read_text())["description"] if meta.is_file() else None


def _own_times(track, scene):
    """The part of a shared track at this case's own comparison times, so that a case's error does
    not depend on which other cases share its reference."""
    from ..scene.reference import ReferenceTrack
    want = np.round(comparison_times(scene), 9)
    idx = np.flatnonzero(np.isin(np.round(track.times, 9), want))
    return ReferenceTrack(times=np.asarray(track.times)[idx], positions=np.asarray(track.positions[idx]),
                          description=track.description, method=track.method, info=track.info)


# -- running a case -----------------------------------------------------------------------
def run_case(scene, *, reference=None, want=()) -> dict:
    """The run level's run_case, plus what the stability report needs to predict the step limit:
    the total drag coefficient and the smallest node mass."""
    from ..scene.build import build_model
    from ..scene.run import run_case as _run_case
    rec = _run_case(scene, reference=reference, progress=False, want=tuple(want))
    if "stability" in want:
        from ..plant.forces import Drag
        model = build_model(scene)
        rec["drag"] = float(sum(d.c for d in model.force_terms(Drag)))
        rec["mass_min"] = float(np.min(model.mass))
    return rec


# -- what travels to a worker ----------------------------------------------------------------
@dataclass(frozen=True)
class TrackData:
    """A reference track as plain data (what is shipped to a worker or returned by one)."""
    times: np.ndarray
    positions: np.ndarray
    description: str
    method: str
    info: dict

    @classmethod
    def of(cls, track) -> "TrackData":
        return cls(np.asarray(track.times, dtype=float), np.array(track.positions, dtype=float),
                   track.description, track.method, dict(track.info))

    def track(self):
        from ..scene.reference import ReferenceTrack
        return ReferenceTrack(times=self.times, positions=self.positions, description=self.description,
                              method=self.method, info=self.info)

    def save(self, path) -> None:
        self.track().save(path)


@dataclass(frozen=True)
class StoredTrack:
    """A reference track saved in the study folder, for workers that share the client's file
    system (the local process pool): loaded, memory-mapped, where the case runs."""
    path: str

    def track(self):
        from ..scene.reference import ReferenceTrack
        return ReferenceTrack.load(self.path)


@dataclass(frozen=True)
class CaseJob:
    """Everything a worker needs to run one case: its resolved, typed scene (the rule file parsed
    into it) and what the study wants measured. No path is read where the case runs."""
    scene: object
    want: tuple = ()


def failed_record(reason: str, failure=None) -> dict:
    return {"outcome": "failed", "outcome_reason": reason, "failure": failure}


def execute(job: CaseJob, reference=None) -> dict:
    """Worker entry point: run the case against its reference (a TrackData or StoredTrack, or
    None). Writes nothing, never raises: an exception becomes a record with outcome 'failed'
    and its reason."""
    t0 = time.perf_counter()
    try:
        ref = _own_times(reference.track(), job.scene) if reference is not None else None
        rec = run_case(job.scene, reference=ref, want=tuple(job.want))
    except Exception as e:  # noqa: BLE001 - a failing case is a result, recorded with its reason
        from ..errors import InputError
        kind = "refused" if isinstance(e, InputError) else type(e).__name__
        rec = failed_record(f"{kind}: {e}".strip()[:2000], {"reason": str(e)})
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def execute_reference(scene, times) -> TrackData:
    """Worker entry point for a reference: solve it and return it (the client stores it)."""
    from ..scene.reference import solve_reference
    return TrackData.of(solve_reference(scene, np.asarray(times, dtype=float)))


def execute_warm(spec) -> str:
    """Worker entry point: build a rule base's evaluator once (it is cached in the worker's own
    evaluator cache), so that the cases using it do not all build it at the same time."""
    from ..scene.build import _evaluator_class
    _evaluator_class()(spec)
    return spec.name


def preload() -> None:
    """Import what the worker entry points above import (the run level: the plant, numba,
    scipy.integrate, the evaluator). The local pool calls it before it starts its processes:
    forked workers inherit the modules instead of each importing them again."""
    from ..scene import blocks, reference, run  # noqa: F401
    from ..scene.build import _evaluator_class
    _evaluator_class()


def probe() -> dict:
    """Worker entry point: what a scheduler's workers run (checked before a study starts)."""
    import fuzzycloth
    return {"version": fuzzycloth.__version__, "code_version": code_version()}


# -- the cost of a case, timed in a quiet pass ------------------------------------------------
COST_REPEATS = 7          # timed repetitions of the same steps
COST_BUDGET_S = 0.03      # about this long per repetition (whole run if shorter)
COST_BLOCK_S = 0.002      # each repetition timed in blocks of about this long
COST_MIN_STEPS = 5


def time_case(job: CaseJob, steps: int, repeats: int = COST_REPEATS, budget_s: float = COST_BUDGET_S) -> dict:
    """The stepper's cost per step of a case, timed alone: the first `n` steps of its run from its
    initial state (n = all `steps` it ran, or as many as fit `budget_s`), repeated `repeats` times,
    each repetition timed in short blocks of steps (about COST_BLOCK_S each). Time is CPU seconds of
    this process (time.process_time: time spent waiting for a core another process holds is not
    counted). Interference only ever adds time, and a short block often escapes it: the cost is the
    sum over the blocks of each block's fastest repetition, per step; the spread the relative gap
    from that to the sum of the blocks' median repetitions. No monitor, no reference: the same work
    for every stepper, timed the same way.

    Each block is followed at once by as many steps of a fixed reference step, symplectic Euler on
    the same model (from the same initial state, restarted there should it diverge), timed the same
    way: `cost_ratio` is the case's cost over the reference step's (`cost_ref_s_per_step`). A busy
    machine slows both alike, so the ratio moves less than the seconds do."""
    from ..scene.build import build
    scene = job.scene
    clock = time.process_time
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        built = build(scene)
        model, stepper, dt = built.model, built.stepper, float(scene.dt)
        steps = max(1, int(steps))

        from ..plant.steppers import symplectic_euler as reference_step

        def run(n, block):
            s = r = built.state
            out, ref = [], []
            for a in range(0, n, block):
                m = min(block, n - a)
                t0 = clock()
                for _ in range(m):
                    s = stepper(model, s, dt)
                t1 = clock()
                for _ in range(m):
                    try:
                        r = reference_step(model, r, dt)
                    except ValueError:       # the reference step diverged at this dt: start it again
                        r = built.state
                out.append(t1 - t0)
                ref.append(clock() - t1)
            return out, ref

        run(min(steps, 2), 2)                               # warm-up: compiles the kernels once per process
        m = min(steps, 4 * COST_MIN_STEPS)
        per = max(sum(run(m, m)[0]) / m, 1e-9)
        n = int(min(steps, max(COST_MIN_STEPS, budget_s / per)))
        block = int(max(1, min(n, COST_BLOCK_S / per)))
        both = [run(n, block) for _ in range(max(1, int(repeats)))]
        times = np.array([t for t, _ in both])              # (repeats, blocks)
        ref_times = np.array([r for _, r in both])
    best = max(float(times.min(axis=0).sum()) / n, 1e-12)
    median = float(np.median(times, axis=0).sum()) / n
    ref_best = max(float(ref_times.min(axis=0).sum()) / n, 1e-12)
    return {"cost_s_per_step": best, "cost_s_per_sim_s": best / dt, "cost_spread": (median - best) / best,
            "cost_ref_s_per_step": ref_best, "cost_ratio": best / ref_best,
            "cost_steps": n, "cost_repeats": int(times.shape[0])}


def timed_steps(rec: dict) -> int:
    """How many steps of a stored case the cost pass times: the steps it ran (0: nothing to time)."""
    if rec.get("outcome") == "failed":
        return 0
    return int(rec.get("steps") or 0)


def rules_of(scene) -> str | None:
    return scene.rules_path if scene.method == "fuzzy" else None
