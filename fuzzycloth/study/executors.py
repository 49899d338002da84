"""The sweep engine: resolve a study's cases, solve one reference per physical scene, run the cases
in worker processes (default) or on a dask.distributed cluster, store each as it finishes.

    run_study(study, out_dir, workers=None, scheduler=None, progress=True, fresh=False) -> Outcome

Cases run in a `concurrent.futures.ProcessPoolExecutor` with all cores by default; with a
scheduler address (`tcp://HOST:PORT`) they run on that dask cluster instead (its workers must
see the study folder at the same path: they load the references from it). A failing case is a
record with its reason; it never stops the study. Ctrl-C (SIGINT) stops the workers and keeps
every stored case; rerunning the study resumes.
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cases as C
from .store import Store

STORE_NAME = "study.sqlite"
REFS_DIR = "references"
POLL_S = 0.5


@dataclass
class Prepared:
    """A study's cases after their scenes were loaded: keys and what each one needs."""
    rows: list                              # per study case: dict(case=, key=, physics=, ref=, error=)
    refs: dict = field(default_factory=dict)  # reference key -> dict(scene case, times set, path)


@dataclass
class Outcome:
    out_dir: Path
    rows: list                 # per study case: labels + record
    ran: int                   # cases computed in this call
    skipped: int               # cases found in the store
    failed: int
    seconds: float
    references: dict           # reference key -> description
    files: list = field(default_factory=list)
    runs: list = field(default_factory=list)   # every run of this study folder that computed cases


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Pool:
    def __init__(self, workers: int):
        self.workers = workers
        self.ex = cf.ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
        self.description = f"{workers} worker process{'es' if workers != 1 else ''}"

    def submit(self, fn, payload):
        return self.ex.submit(fn, payload)

    def wait(self, futures, timeout):
        done, _ = cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return done

    def result(self, fut):
        return fut.result()

    def stop(self, hard: bool):
        if hard:
            for p in list(getattr(self.ex, "_processes", {}).values()):
                p.terminate()
        self.ex.shutdown(wait=not hard, cancel_futures=True)


class _Dask:
    def __init__(self, address):
        try:
            from distributed import Client
        except ImportError:
            from ..errors import InputError, Location, Problem
            raise InputError(Problem(Location(f"--scheduler {address}"), "running on a scheduler needs "
                                     "dask.distributed: pip install 'fuzzycloth[dask]'")) from None
        self.client = address if not isinstance(address, str) else Client(address, timeout="20s")
        self.own = isinstance(address, str)
        n = len(self.client.scheduler_info().get("workers", {}))
        self.description = f"dask scheduler {self.client.scheduler.address} ({n} workers)"

    def submit(self, fn, payload):
        return self.client.submit(fn, payload, pure=False)

    def wait(self, futures, timeout):
        from distributed import wait
        try:
            done, _ = wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except Exception:  # noqa: BLE001 - dask raises a TimeoutError when nothing finished
            return set()
        return set(done)

    def result(self, fut):
        return fut.result()

    def stop(self, hard: bool):
        if self.own:
            self.client.close()


def make_executor(workers=None, scheduler=None):
    if scheduler is not None:
        return _Dask(scheduler)
    return _Pool(int(workers or os.cpu_count() or 1))


def _stop_on_sigterm():
    """SIGTERM (a batch system's stop) stops the study as Ctrl-C does: workers stopped, stored cases kept."""
    def handler(signum, frame):
        raise KeyboardInterrupt
    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (e.g. called from a Dask worker or a notebook thread)
        return None


def _failed_key(case) -> str:
    return hashlib.sha256(json.dumps([case.scene, list(case.overrides), C.code_version()]).encode()).hexdigest()


def prepare(study, out_dir: Path, progress: bool = True) -> Prepared:
    """Load every case's scene (a refusal becomes a failed case), and group the cases that need a
    reference by physical scene: one reference each, at the union of their comparison times."""
    from tqdm import tqdm
    from ..errors import InputError
    rows, refs = [], {}
    bar = tqdm(study.cases, desc=f"{study.name}: preparing cases", unit="case", file=sys.stderr,
               disable=not progress, leave=False, mininterval=0.5)
    for case in bar:
        row = {"case": case}
        try:
            scene = C.load_case_scene(case.scene, case.overrides)
        except InputError as e:
            row.update(key=_failed_key(case), error=f"refused: {e}")
            rows.append(row)
            continue
        row["key"] = C.case_key(scene, study.want)
        row["scene_name"] = scene.name
        row["rules"] = C.rules_of(scene)
        if C.wants_reference(scene):
            rk = C.reference_key(scene)
            r = refs.setdefault(rk, {"case": case, "times": set(), "physics": C.physics_key(scene),
                                     "path": str(out_dir / REFS_DIR / rk)})
            r["times"].update(np.round(C.comparison_times(scene), 9).tolist())
            row["ref"] = rk
        rows.append(row)
    return Prepared(rows, refs)


def run_study(study, out_dir, *, workers=None, scheduler=None, progress=True, fresh=False,
              executor=None) -> Outcome:
    from tqdm import tqdm
    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if fresh:  # forget the stored cases and the references
        import shutil
        for suffix in ("", "-wal", "-shm"):
            p = out / (STORE_NAME + suffix)
            if p.exists():
                p.unlink()
        if (out / REFS_DIR).is_dir():
            shutil.rmtree(out / REFS_DIR)
    prep = prepare(study, out, progress)
    store = Store(out / STORE_NAME)
    store.set_meta("study", {"name": study.name, "path": study.path, "code_version": C.code_version()})
    have = store.keys()
    todo, seen = [], set()
    for row in prep.rows:
        if row["key"] in have or row["key"] in seen:
            continue
        seen.add(row["key"])
        if "error" in row:  # refused before it ran: recorded at once
            store.put(row["key"], {"outcome": "failed", "outcome_reason": row["error"], "failure": None},
                      row["case"].scene, row["case"].overrides)
            continue
        todo.append(row)
    skipped = len({r["key"] for r in prep.rows if r["key"] in have})
    needed = {r["ref"] for r in todo if r.get("ref")}
    missing = [k for k in sorted(needed) if fresh or not C.reference_exists(prep.refs[k]["path"])]
    ex = executor or make_executor(workers, scheduler or study.scheduler)
    failed = 0
    previous = _stop_on_sigterm()
    try:
        rules = sorted({r["rules"] for r in todo if r.get("rules")})
        if missing or rules:
            _solve_references(ex, prep, missing, rules, progress)
        payloads = []
        for row in todo:
            case = row["case"]
            payloads.append((row, {"scene": case.scene, "overrides": list(case.overrides), "want": list(study.want),
                                   "reference": prep.refs[row["ref"]]["path"]
                                   if row.get("ref") and "error" not in prep.refs[row["ref"]] else None}))
        futures = {ex.submit(C.execute, p): row for row, p in payloads}
        bar = tqdm(total=len(futures), desc=f"{study.name} ({ex.description})", unit="case", file=sys.stderr,
                   disable=not progress, mininterval=0.5, dynamic_ncols=True)
        bar.set_postfix_str(f"done 0, failed 0, left {len(futures)}, skipped {skipped}")
        pending = set(futures)
        done_n = 0
        while pending:
            for fut in ex.wait(pending, POLL_S):
                pending.discard(fut)
                row = futures[fut]
                try:
                    rec = ex.result(fut)
                except Exception as e:  # noqa: BLE001 - a worker that died is a failed case
                    rec = {"outcome": "failed", "outcome_reason": f"{type(e).__name__}: {e}", "failure": None}
                store.put(row["key"], rec, row["case"].scene, row["case"].overrides)
                done_n += 1
                failed += rec.get("outcome") in ("failed", "diverged")
                bar.update(1)
                bar.set_postfix_str(f"done {done_n}, failed {failed}, left {len(pending)}, skipped {skipped}",
                                    refresh=False)
            bar.refresh()
        bar.close()
    except KeyboardInterrupt:
        ex.stop(hard=True)
        store.close()
        raise
    else:
        if executor is None:
            ex.stop(hard=False)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    seconds = time.perf_counter() - t_start
    runs = store.meta("runs", [])
    if todo:
        runs.append({"computed": len(todo), "seconds": round(seconds, 1), "executor": ex.description,
                     "finished": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())})
        store.set_meta("runs", runs)
    results = store.results()
    store.close()
    rows = []
    refs_desc = {}
    for k, r in prep.refs.items():
        desc = C.reference_description(r["path"])
        if desc:
            refs_desc[k] = desc
        elif r.get("error"):
            refs_desc[k] = f"not solved: {r['error']} (its cases ran without a reference)"
    for row in prep.rows:
        rec = results.get(row["key"], {"outcome": "failed", "outcome_reason": "not run"})
        rows.append({"labels": row["case"].labels, "key": row["key"], "scene": row.get("scene_name", ""),
                     "group": row["case"].group, "overrides": list(row["case"].overrides), **rec})
    return Outcome(out, rows, len(todo), skipped, failed, seconds, refs_desc, runs=runs)


def _solve_references(ex, prep: Prepared, keys, rules, progress: bool) -> None:
    """Solve the missing references and build the rule files' evaluators (cached on disk) in the
    workers, with a progress bar that keeps ticking."""
    from tqdm import tqdm
    futs = {}
    for r in rules:
        futs[ex.submit(C.execute_warm, {"rules": r})] = None
    for k in keys:
        r = prep.refs[k]
        payload = {"scene": r["case"].scene, "overrides": list(r["case"].overrides),
                   "times": sorted(r["times"]), "path": r["path"]}
        Path(r["path"]).parent.mkdir(parents=True, exist_ok=True)
        futs[ex.submit(C.execute_reference, payload)] = k
    bar = tqdm(total=len(futs), desc=f"{len(keys)} reference solution(s) (one per physical scene), "
                                     f"{len(rules)} rule base(s)", unit="task", file=sys.stderr,
               disable=not progress, mininterval=0.5)
    pending = set(futs)
    while pending:
        for fut in ex.wait(pending, POLL_S):
            pending.discard(fut)
            try:
                ex.result(fut)
            except Exception as e:  # noqa: BLE001 - its cases run without a reference and say why
                if futs[fut] is not None:  # (a rule base that fails to build fails its cases, with the reason)
                    prep.refs[futs[fut]]["error"] = f"{type(e).__name__}: {e}"
            bar.update(1)
        bar.refresh()
    bar.close()
