"""The sweep engine: resolve a study's cases, solve one reference per physical scene, run the cases
in worker processes (default) or on a dask.distributed cluster, store each as it arrives, then
time each case's stepper alone (the quiet cost pass).

    run_study(study, out_dir, workers=None, scheduler=None, progress=True, fresh=False) -> StudyResult

The parent resolves every case once into its typed scene (the rule file parsed into it); a
worker receives that scene and its reference, runs the case and returns the record. Workers
read no study file and write nothing: on a Dask cluster (a scheduler address `tcp://HOST:PORT`)
the reference of each physical scene is scattered to the cluster once and shared by its cases,
so the workers need no file system in common with the client; the local process pool loads the
same references from the study folder, which it shares. Only the client writes the study folder:
each record in its own transaction as it arrives, so resume and kill-safety are the same on both.

A failing case is a record with its reason; it never stops the study. A worker lost mid-case is
replaced by Dask (the case reruns elsewhere) or, past Dask's allowed failures, recorded as failed
with the reason; a worker without a nanny that dies takes the references scattered to it along,
and the cases Dask then cancels are sent again (their reference scattered anew from the study
folder, at most CASE_RESUBMITS times each), so the study finishes on the workers left; a cluster
left with no worker, or a lost scheduler, stops the study with a message and keeps every stored
case. Ctrl-C (SIGINT) stops the workers and keeps every stored case; rerunning the study
resumes.

Cost: a case's `cpu_s_per_sim_s` is measured while the other cases run, so equal work can read
differently. After the cases, each one's stepper is timed alone, one case at a time
(`cases.time_case`: the fastest of repeated timings and their spread), stored in the store's
`costs` table and reported as `cost_s_per_sim_s` and `cost_spread`.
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

from ..errors import InputError, Location, Problem
from . import cases as C
from .store import Store, store_entries

STORE_NAME = "study.sqlite"
REFS_DIR = "references"
#: what a study writes in its folder besides report files (checked before any work: `outdir.check_entries`)
OUTPUT_ENTRIES = {**store_entries(STORE_NAME), REFS_DIR: "folder"}
POLL_S = 0.2
CONNECT_TIMEOUT_S = 4.0     # an unreachable scheduler is reported after this long
WORKER_WAIT_S = 4.0         # ... a scheduler with no worker
PROBE_TIMEOUT_S = 20.0      # ... workers that do not answer a probe task
NO_WORKERS_S = 30.0         # a running study whose cluster has had no worker this long stops
CASE_RESUBMITS = 3          # a case the cluster cancelled (its reference lost with a worker) is sent again this often
STOP_JOIN_S = 1.0           # Ctrl-C: how long to wait for the local pool to wind down after killing its workers


class StudyStopped(Exception):
    """The study cannot go on (its cluster is gone); the stored cases are kept."""


@dataclass(frozen=True)
class ResolvedCase:
    """A study case after the parent resolved it: its typed scene (None if refused), its keys."""
    case: object                     # spec.Case: labels, group, the overrides as given
    key: str
    scene: object = None             # config.Scene; None when the case was refused
    error: str | None = None         # why it was refused
    ref: str | None = None           # the key of its physical scene's reference, if it wants one

    @property
    def rules(self) -> str | None:
        return C.rules_of(self.scene) if self.scene is not None else None


@dataclass
class SharedReference:
    """One physical scene's reference, shared by its cases."""
    key: str
    scene: object                    # the first case's scene (its physics is the reference's)
    times: set
    path: str
    error: str | None = None


@dataclass
class PreparedStudy:
    cases: list                      # of ResolvedCase, one per study case
    refs: dict = field(default_factory=dict)  # reference key -> SharedReference


@dataclass
class StudyResult:
    out_dir: Path
    rows: list                 # per study case: labels + record
    ran: int                   # cases computed in this call
    skipped: int               # cases found in the store
    failed: int
    seconds: float
    references: dict           # reference key -> description
    files: list = field(default_factory=list)
    runs: list = field(default_factory=list)   # every run of this study folder that computed cases
    cost_seconds: float = 0.0  # the quiet cost pass of this call


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# -- executors: where the cases run -------------------------------------------------------------
class _Pool:
    """Local worker processes. They share the client's disk: a reference travels as its path."""
    lost = ()

    def __init__(self, workers: int):
        self.workers = workers
        self.ex = cf.ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
        self.description = f"{workers} worker process{'es' if workers != 1 else ''}"
        self._preloaded = False

    def submit(self, fn, *args):
        if not self._preloaded:     # the pool starts its processes at the first task
            C.preload()
            self._preloaded = True
        return self.ex.submit(fn, *args)

    def share_track(self, path: str, data=None):
        return C.StoredTrack(path)

    def reshare_track(self, handle, path: str):
        return handle   # on the shared disk: never lost

    def wait(self, futures, timeout):
        done, _ = cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return done

    def result(self, fut):
        return fut.result()

    def stop(self, hard: bool):
        if not hard:
            self.ex.shutdown(wait=True, cancel_futures=True)
            return
        # Ctrl-C: kill the workers, then wait (briefly) for the pool's manager thread to see them
        # gone and close its wake-up pipe. Leaving it running lets the interpreter's exit hook
        # (concurrent.futures.process._python_exit) write to that pipe while the thread closes it:
        # "OSError: [Errno 9] Bad file descriptor" and a traceback after our message, about once in
        # 60 interrupts here (one CI run failed on it).
        # A worker killed while it wrote a result leaves the manager thread waiting for the rest of
        # that message for ever (this process holds the pipe's write end too, so no end of file
        # comes, and the exit hook then waits for the thread): closing our write end once the
        # workers are gone gives it the end of file, and it winds down as for any lost worker.
        manager = getattr(self.ex, "_executor_manager_thread", None)
        results = getattr(self.ex, "_result_queue", None)
        workers = list((getattr(self.ex, "_processes", None) or {}).values())
        for p in workers:
            p.kill()
        for p in workers:
            p.join(timeout=STOP_JOIN_S)
        writer = getattr(results, "_writer", None)
        if writer is not None and not any(p.is_alive() for p in workers):
            writer.close()
        self.ex.shutdown(wait=False, cancel_futures=True)
        if manager is not None:
            manager.join(timeout=STOP_JOIN_S)


def _scheduler_problem(address, text: str) -> InputError:
    return InputError(Problem(Location(f"--scheduler {address}"), text))


class _Dask:
    """A dask.distributed cluster. Nothing is shared but what Dask moves: the cases' scenes go with
    their tasks, each reference is scattered once."""

    def __init__(self, address):
        try:
            from distributed import Client
        except ImportError:
            raise _scheduler_problem(address, "running on a scheduler needs dask.distributed: pip install "
                                              "'fuzzycloth[dask]'") from None
        self.own = isinstance(address, str)
        if self.own:
            self.client = _connect(Client, address)
        else:
            self.client = address
        self.address = self.client.scheduler.address
        try:
            self._check_workers()
        except BaseException:
            self.stop(hard=True)
            raise
        n = len(self.client.scheduler_info().get("workers", {}))
        self.description = f"dask scheduler {self.address} ({n} worker{'s' if n != 1 else ''})"
        self._no_workers_since = None
        from concurrent.futures import CancelledError
        self.lost = (CancelledError,)

    def _check_workers(self):
        """A scheduler with no worker, or whose workers cannot run a case (fuzzycloth missing or of
        another version there), is refused before the study starts: one message, the remedy."""
        addr = self.address
        try:
            self.client.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except Exception:  # noqa: BLE001 - distributed raises TimeoutError (of asyncio or builtins)
            raise _scheduler_problem(addr, f"the scheduler has no worker (waited {WORKER_WAIT_S:g} s); start "
                                           f"workers with `dask worker {addr}`, each in a Python environment "
                                           "with fuzzycloth installed") from None
        # every worker runs the probe (client.run: no task graph, so a worker that cannot even load
        # fuzzycloth answers with the ImportError at once); bounded, in case a worker hangs
        th = cf.ThreadPoolExecutor(1)
        job = th.submit(self.client.run, C.probe, on_error="return")
        try:
            answers = job.result(timeout=PROBE_TIMEOUT_S)
        except cf.TimeoutError:
            answers = None
        except Exception as e:  # noqa: BLE001 - whatever stops the probe reaching the workers
            answers = {"?": e}
        finally:
            th.shutdown(wait=False)
        if answers is None:
            raise _scheduler_problem(addr, f"the scheduler's workers did not answer a probe in {PROBE_TIMEOUT_S:g} s; "
                                           "check that they are running and reachable from the scheduler")
        mine = C.code_version()
        for worker, got in sorted(answers.items()):
            if isinstance(got, BaseException):
                text = (str(got).strip().splitlines() or [""])[0][:200]   # dask wraps it: Exception('KindError("...")')
                why = text if type(got) is Exception else f"{type(got).__name__}: {text}"
                raise _scheduler_problem(addr, f"the scheduler's workers cannot run a fuzzycloth case (worker {worker}: "
                                               f"{why}); install fuzzycloth {_version()} in the workers' Python "
                                               "environment (pip install fuzzycloth[dask]) and restart them")
            if got.get("code_version") != mine:
                raise _scheduler_problem(addr, f"worker {worker} runs fuzzycloth {got.get('version')} (code "
                                               f"{got.get('code_version')}), this machine {_version()} (code {mine}); "
                                               "install the same fuzzycloth on the workers and restart them")

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def share_track(self, path: str, data=None):
        if data is None:
            from ..scene.reference import ReferenceTrack
            data = C.TrackData.of(ReferenceTrack.load(path))
        return self.client.scatter(data, hash=False)

    def reshare_track(self, handle, path: str):
        """The handle again, or, when the cluster lost it (scattered data lives on the worker it was
        sent to: a worker without a nanny that dies takes it along), the stored track scattered anew."""
        if getattr(handle, "status", "finished") == "finished":
            return handle
        try:   # scattering needs a worker: wait for one as long as a running study waits for any
            self.client.wait_for_workers(1, timeout=NO_WORKERS_S)
        except Exception:  # noqa: BLE001 - distributed raises TimeoutError (of asyncio or builtins)
            raise StudyStopped(f"the dask scheduler at {self.address} has had no worker for {NO_WORKERS_S:g} s") from None
        return self.share_track(path)

    def wait(self, futures, timeout):
        from concurrent.futures import CancelledError
        from distributed import wait
        futures = list(futures)
        gone = {f for f in futures if f.cancelled()}
        if gone:   # each is lost to its caller (result raises CancelledError), who may send it again
            return gone
        try:
            done, _ = wait(futures, timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:  # nothing finished
            self._watch()
            return set()
        except CancelledError:   # cancelled while waited for (FuturesCancelledError: its data was lost)
            done = {f for f in futures if f.status != "pending"}
        self._no_workers_since = None
        return set(done)

    def _watch(self):
        """Never wait for workers that are gone: a cluster without a worker for NO_WORKERS_S, or a
        closed connection, stops the study (its stored cases are kept)."""
        if self.client.status not in ("running", "connecting"):
            raise StudyStopped(f"lost the connection to the dask scheduler at {self.address}")
        try:
            n = len(self.client.scheduler_info().get("workers", {}))
        except Exception as e:  # noqa: BLE001
            raise StudyStopped(f"lost the connection to the dask scheduler at {self.address} ({e})") from None
        if n:
            self._no_workers_since = None
            return
        now = time.monotonic()
        self._no_workers_since = self._no_workers_since or now
        if now - self._no_workers_since > NO_WORKERS_S:
            raise StudyStopped(f"the dask scheduler at {self.address} has had no worker for {NO_WORKERS_S:g} s")

    def result(self, fut):
        # a future that `wait` saw finish can go back to pending (its worker died and the scheduler
        # queued it again): never block on it for ever, keep watching the cluster meanwhile
        while True:
            try:
                return fut.result(timeout=POLL_S)
            except TimeoutError:
                self._watch()

    def stop(self, hard: bool):
        if self.own:
            try:
                self.client.close(timeout=2 if hard else 10)
            except Exception:  # noqa: BLE001 - closing a client whose scheduler is gone
                pass


def _version() -> str:
    import fuzzycloth
    return fuzzycloth.__version__


def _connect(Client, address):
    """A client of the scheduler at `address`, or one message naming it and the remedy."""
    import logging
    quiet = [logging.getLogger(n) for n in ("distributed", "distributed.client", "distributed.comm")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:   # the connection attempts' own log lines: the message below says it all
        lg.setLevel(logging.CRITICAL)
    try:
        return Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as e:
        why = f"{e}".split("\n")[0][:200]
        raise _scheduler_problem(address, f"cannot reach a dask scheduler at {address} within "
                                          f"{CONNECT_TIMEOUT_S:g} s ({why}); start one there (`dask scheduler`, "
                                          f"then `dask worker {address}`), check the address and port, or leave "
                                          "out --scheduler to run on this machine's cores") from None
    finally:
        for lg, lv in zip(quiet, levels):
            lg.setLevel(lv)


def make_executor(workers=None, scheduler=None):
    if scheduler is not None:
        return _Dask(scheduler)
    if workers is not None and int(workers) < 1:   # None is all cores; 0 is not a second way to say it
        raise ValueError(f"workers must be a whole number >= 1 (or None for all cores), got {workers!r}")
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


def prepare(study, out_dir: Path, progress: bool = True, refuse: bool = False) -> PreparedStudy:
    """Resolve every case once into its typed scene, and group the cases that need a reference by
    physical scene: one reference each, at the union of their comparison times. Writes nothing.
    A case whose scene is refused becomes a failed case, or, with `refuse` (the command line's
    policy), every such problem is raised together, located where the study wrote the value."""
    from ..progress import bar as progress_bar
    resolved, refs, problems = [], {}, []
    bar = progress_bar(study.cases, desc=f"{study.name}: preparing cases", unit="case", enabled=progress)
    for case in bar:
        try:
            scene = C.load_case_scene(case.scene, case.overrides, study.origins)
        except InputError as e:
            problems.extend(e.problems)
            resolved.append(ResolvedCase(case, _failed_key(case), error=f"refused: {e}"))
            continue
        rk = None
        if C.wants_reference(scene):
            rk = C.reference_key(scene)
            r = refs.setdefault(rk, SharedReference(rk, scene, set(), str(Path(out_dir) / REFS_DIR / rk)))
            r.times.update(np.round(C.comparison_times(scene), 9).tolist())
        resolved.append(ResolvedCase(case, C.case_key(scene, study.want), scene, ref=rk))
    bar.close()
    if refuse and problems:
        raise InputError(problems)
    return PreparedStudy(resolved, refs)


def run_study(study, out_dir, *, workers=None, scheduler=None, progress=True, fresh=False,
              executor=None, cost_pass=True, refuse_bad_cases=False) -> StudyResult:
    """Run (or resume) `study` into `out_dir`. A case whose scene is refused is a failed case, or,
    with `refuse_bad_cases`, refuses the study (InputError) before anything runs or is written."""
    t_start = time.perf_counter()
    out = Path(out_dir)
    prep = prepare(study, out, progress, refuse=refuse_bad_cases)
    ex = executor or make_executor(workers, scheduler)  # refused before anything is written
    out.mkdir(parents=True, exist_ok=True)
    if fresh:  # forget the stored cases and the references
        import shutil
        for suffix in ("", "-wal", "-shm"):
            p = out / (STORE_NAME + suffix)
            if p.exists():
                p.unlink()
        if (out / REFS_DIR).is_dir():
            shutil.rmtree(out / REFS_DIR)
    store = Store(out / STORE_NAME)
    store.set_meta("study", {"name": study.name, "path": study.path, "code_version": C.code_version()})
    have = store.keys()
    todo, seen = [], set()
    for rc in prep.cases:
        if rc.key in have or rc.key in seen:
            continue
        seen.add(rc.key)
        if rc.error is not None:  # refused before it ran: recorded at once
            store.put(rc.key, C.failed_record(rc.error), rc.case.scene, rc.case.overrides)
            continue
        todo.append(rc)
    skipped = len({rc.key for rc in prep.cases if rc.key in have})
    failed = 0
    cost_seconds = 0.0
    previous = _stop_on_sigterm()
    try:
        handles = _references(ex, prep, todo, fresh, progress)
        failed = _run_cases(ex, study, todo, handles, store, skipped, progress, prep.refs)
        if cost_pass:
            t_cost = time.perf_counter()
            _cost_pass(ex, prep, store, progress)
            cost_seconds = time.perf_counter() - t_cost
    except KeyboardInterrupt:
        ex.stop(hard=True)
        store.close()
        raise
    except StudyStopped as e:
        ex.stop(hard=True)
        store.close()
        where = f"--scheduler {getattr(ex, 'address', '')}".strip()
        raise InputError(Problem(Location(where), f"{e}; the finished cases are stored in {out / STORE_NAME}: "
                                                  "start workers (or another scheduler) and run the same command "
                                                  "again to resume")) from None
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
    results, costs = store.results(), store.costs()
    store.close()
    refs_desc = {}
    for k, r in prep.refs.items():
        desc = C.reference_description(r.path)
        if desc:
            refs_desc[k] = desc
        elif r.error:
            refs_desc[k] = f"not solved: {r.error} (its cases ran without a reference)"
    rows = []
    for rc in prep.cases:
        rec = results.get(rc.key, {"outcome": "failed", "outcome_reason": "not run"})
        rows.append({"labels": rc.case.labels, "key": rc.key, "scene": rc.scene.name if rc.scene else "",
                     "group": rc.case.group, "overrides": list(rc.case.overrides),
                     "method": rc.scene.method if rc.scene else None, "rules": rc.rules,
                     **rec, **costs.get(rc.key, {})})
    return StudyResult(out, rows, len(todo), skipped, failed, seconds, refs_desc, runs=runs, cost_seconds=cost_seconds)


def _drain(ex, futs: dict, bar, on_done):
    """Wait for every future in `futs`, calling on_done(value of futs[f], f) as each finishes; a
    future on_done returns (the same work sent again) is waited for in its place."""
    pending = set(futs)
    while pending:
        for fut in ex.wait(pending, POLL_S):
            pending.discard(fut)
            again = on_done(futs[fut], fut)
            if again is not None:
                futs[again] = futs[fut]
                pending.add(again)
            elif bar is not None:
                bar.update(1)
        if bar is not None:
            bar.refresh()


def _references(ex, prep: PreparedStudy, todo, fresh: bool, progress: bool) -> dict:
    """Solve the missing references in the workers (each returns its track; the client stores it in
    the study folder), build each rule base's evaluator once, and share every reference the cases
    need with the workers: {reference key: handle for `cases.execute`}."""
    from ..progress import bar as progress_bar
    needed = sorted({rc.ref for rc in todo if rc.ref})
    missing = [k for k in needed if fresh or not C.reference_exists(prep.refs[k].path)]
    specs = {}
    for rc in todo:
        ctl = rc.scene.controller
        if rc.rules and ctl is not None and ctl.spec is not None:
            specs.setdefault(ctl.rules_sha256, ctl.spec)
    futs = {ex.submit(C.execute_warm, spec): None for spec in specs.values()}
    for k in missing:
        r = prep.refs[k]
        futs[ex.submit(C.execute_reference, r.scene, sorted(r.times))] = k
    solved = {}

    def done(k, fut):
        try:
            value = ex.result(fut)
        except ex.lost:
            raise StudyStopped("the cluster cancelled the reference solutions") from None
        except Exception as e:  # noqa: BLE001 - its cases run without a reference and say why
            if k is not None:   # (a rule base that fails to build fails its cases, with the reason)
                prep.refs[k].error = f"{type(e).__name__}: {e}"
            return
        if k is not None:
            value.save(prep.refs[k].path)
            solved[k] = value

    bar = progress_bar(total=len(futs), desc=f"{len(missing)} reference solution(s) (one per physical scene), "
                                             f"{len(specs)} rule base(s)", unit="task",
                       enabled=progress and bool(futs), leave=True)
    _drain(ex, futs, bar, done)
    bar.close()
    return {k: ex.share_track(prep.refs[k].path, solved.get(k)) for k in needed if prep.refs[k].error is None}


def _run_cases(ex, study, todo, handles, store, skipped, progress, refs=None) -> int:
    """Run the cases, storing each record as it arrives. A case whose task the cluster lost (a
    worker without a nanny died holding its reference) is sent again, its reference shared anew,
    up to CASE_RESUBMITS times: a worker lost for good does not end the study while others remain."""
    from ..progress import bar as progress_bar

    def submit(rc):
        if rc.ref in handles:
            handles[rc.ref] = ex.reshare_track(handles[rc.ref], refs[rc.ref].path)
        return ex.submit(C.execute, C.CaseJob(rc.scene, tuple(study.want)), handles.get(rc.ref))

    futures = {submit(rc): rc for rc in todo}
    sent = {rc.key: 1 for rc in todo}
    bar = progress_bar(total=len(futures), desc=f"{study.name} ({ex.description})", unit="case", enabled=progress,
                       leave=True, dynamic_ncols=True)
    state = {"done": 0, "failed": 0, "diverged": 0}
    bar.set_postfix_str(f"done 0, failed 0, diverged 0, left {len(todo)}, skipped {skipped}")

    def done(rc, fut):
        try:
            rec = ex.result(fut)
        except ex.lost:
            if sent[rc.key] > CASE_RESUBMITS:
                raise StudyStopped(f"the cluster lost case {rc.case.labels} {sent[rc.key]} times") from None
            sent[rc.key] += 1
            return submit(rc)
        except Exception as e:  # noqa: BLE001 - a worker that died (past Dask's retries) is a failed case
            rec = C.failed_record(f"{type(e).__name__}: {e}")
        store.put(rc.key, rec, rc.case.scene, rc.case.overrides)   # one transaction, as it arrives
        state["done"] += 1
        # the bar tells a case that could not run (failed) from a run that diverged (a result)
        state["failed"] += rec.get("outcome") == "failed"
        state["diverged"] += rec.get("outcome") == "diverged"
        bar.set_postfix_str(f"done {state['done']}, failed {state['failed']}, diverged {state['diverged']}, "
                            f"left {len(todo) - state['done']}, skipped {skipped}", refresh=False)

    _drain(ex, futures, bar, done)
    bar.close()
    return state["failed"] + state["diverged"]


def _cost_pass(ex, prep: PreparedStudy, store, progress: bool) -> None:
    """Time each stored case's stepper alone, one case at a time (nothing else of the study runs),
    for every case that has no cost yet: the cost is comparable between cases, its spread says how
    far to trust a difference."""
    from ..progress import bar as progress_bar
    results, costs = store.results(), store.costs()
    todo, seen = [], set()
    for rc in prep.cases:
        if rc.scene is None or rc.key in seen or rc.key in costs or rc.key not in results:
            continue
        seen.add(rc.key)
        n = C.timed_steps(results[rc.key])
        if n > 0:
            todo.append((rc, n))
    bar = progress_bar(todo, desc="timing each case's steps alone (quiet pass)", unit="case",
                       enabled=progress and bool(todo), leave=True)
    for rc, n in bar:
        fut = ex.submit(C.time_case, C.CaseJob(rc.scene), n)
        while not ex.wait({fut}, POLL_S):
            pass
        try:
            cost = ex.result(fut)
        except ex.lost:
            raise StudyStopped("the cluster cancelled the cost pass") from None
        except Exception as e:  # noqa: BLE001 - a case whose stepper cannot be timed keeps no cost
            print(f"note: could not time case {rc.case.labels}: {type(e).__name__}: {e}", file=sys.stderr)
            continue
        store.put_cost(rc.key, cost)
    bar.close()
