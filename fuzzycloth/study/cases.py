"""The one place where the study engine calls into the run level.

Everything a study needs from a single case goes through here: loading a case's scene,
its keys (case key, physics key), the times at which it is compared with a reference,
solving and storing that reference, and running the case to a flat, JSON-able record.

It is written against the shared contracts: `run_case`, `comparison_times`, `solve_reference`
and `ReferenceTrack` of the run level (fuzzycloth.scene.run, fuzzycloth.scene.reference) and the
typed Scene's `physics_key()` and `as_dict()` (fuzzycloth.scene.config). Workers receive only the
case's scene path, its overrides and the path of its reference on disk, and call `execute`.
"""
from __future__ import annotations

import functools
import hashlib
import json
import time
from pathlib import Path

import numpy as np

def outcome_rules() -> str:
    """The outcome thresholds, as the run level states them (fuzzycloth.scene.outcome)."""
    from ..scene import outcome as O
    return O.rules_text()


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


def execute(payload: dict) -> dict:
    """Worker entry point: load the case's scene, its reference from disk, run it. Never raises:
    an exception or refusal becomes a record with outcome 'failed' and its reason."""
    t0 = time.perf_counter()
    try:
        scene = load_case_scene(payload["scene"], payload["overrides"])
        ref = None
        if payload.get("reference"):
            from ..scene.reference import ReferenceTrack
            ref = _own_times(ReferenceTrack.load(payload["reference"]), scene)
        rec = run_case(scene, reference=ref, want=tuple(payload.get("want", ())))
    except Exception as e:  # noqa: BLE001 - a failing case is a result, recorded with its reason
        from ..errors import InputError
        kind = "refused" if isinstance(e, InputError) else type(e).__name__
        rec = {"outcome": "failed", "outcome_reason": f"{kind}: {e}".strip()[:2000], "failure": {"reason": str(e)}}
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def execute_reference(payload: dict) -> dict:
    """Worker entry point for a reference: solve and save it; returns its description."""
    from ..scene.reference import solve_reference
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
