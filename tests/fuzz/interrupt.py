"""The "interrupted tune" fuzz kind: `fuzzycloth tune` stopped at a random moment, then run again.

One input is (signal, delay): a tiny tuning (TINY_TUNING: three triangles on the hanging
cloth, 0.2 s per case, TRIALS random trials, one worker) is started as a real process in its
own session; after `delay` seconds its process group gets SIGINT (what Ctrl-C sends) or
SIGKILL; then the same command runs again to the end. Judged (`FuzzResult` kinds of
tests/fuzz/harness.py, plus `broken`):

- traceback: a Python traceback on stderr of either run, or an exit status other than 0
  and (for the interrupted run) 130 / -SIGKILL;
- hang: the interrupted run does not end within STOP_BOUND s of SIGINT, or the resume does
  not end within its time bound;
- broken: the resume does not complete (exit status not 0), repeats a trial number (in
  tune.sqlite, trials.csv or trials/), ends with another number of counted trials than the
  budget, or leaves a store that does not open (tune.sqlite through Optuna, study.sqlite
  through fuzzycloth's Store, which runs SQLite's integrity check);
- wrote: a file appeared outside the tuning folder (the working folder, beside the tuning
  file) or the source tree changed;
- ok otherwise.

Every run is a subprocess with PYTHONPATH at this source tree (so the tree is what is tested),
and every process group it started is SIGKILLed before the input ends.
"""
from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .harness import FuzzResult, _listing, _tree
from .mutate import ROOT, Chooser

TRIALS = 3
STOP_BOUND = 60              # seconds an interrupted run may take to stop after SIGINT
RESUME_BOUND = int(os.environ.get("FUZZ_RESUME_BOUND", "600"))
MAX_DELAY = 40.0             # seconds; a run of TRIALS trials takes about 30-70 s on a loaded 2-core machine

TINY_RULES = """format: fuzzycloth/rules
version: 1
name: tiny
inputs:
  effective_force:
    universe: [-36, 36]
    points: 73
    terms:
      N: {shape: trimf, params: [-36, -36, 0]}
      Z: {shape: trimf, params: [-36, 0, 36]}
      P: {shape: trimf, params: [0, 36, 36]}
outputs:
  displacement:
    universe: [-0.012, 0.012]
    points: 49
    defuzzify: centroid
    no_fire: 0.0
    terms:
      N: {shape: trimf, params: [-0.012, -0.012, 0]}
      Z: {shape: trimf, params: [-0.012, 0, 0.012]}
      P: {shape: trimf, params: [0, 0.012, 0.012]}
rules:
  - if effective_force is N then displacement is N
  - if effective_force is Z then displacement is Z
  - if effective_force is P then displacement is P
"""
TINY_TUNING = f"""format: fuzzycloth/tune
version: 1
name: tiny
rules: ../../rules/tiny.yaml
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 8]}}
training:
  scene: ../hanging_cloth.yaml
  set: {{stepper.dt: 0.02, stepper.duration: 0.2, outputs.plots: [], outputs.cloth_times: [], probes.nodes: [],
         reference.method: none}}
objective: {{metric: max_strain, aggregate: max}}
non_ok: {{penalty: 10.0}}
sampler: {{name: random, seed: 1}}
budget: {{trials: {TRIALS}, batch: 1}}
baselines: []
"""


def draw(c: Chooser) -> dict:
    """One input: which signal, and after how many milliseconds."""
    return {"signal": c.choice(["SIGINT", "SIGKILL"]), "delay_ms": c.int(200, int(MAX_DELAY * 1000))}


def _start(argv, cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "fuzzycloth", *argv], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _kill_group(p: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(p.pid, signal.SIGKILL)


def _wait(p: subprocess.Popen, bound: float) -> tuple[str, str, bool]:
    """(stdout, stderr, ended within bound)."""
    try:
        out, err = p.communicate(timeout=bound)
        return out, err, True
    except subprocess.TimeoutExpired:
        _kill_group(p)
        out, err = p.communicate()
        return out, err, False


def _store_problems(out: Path) -> list[str]:
    """Why the tuning folder's stores do not hold a completed, unrepeated tuning ([] if they do)."""
    import optuna
    from optuna.trial import TrialState

    from fuzzycloth.study.store import Store
    problems = []
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    try:
        study = optuna.load_study(study_name="tiny", storage=f"sqlite:///{out / 'tune.sqlite'}")
        trials = study.get_trials(deepcopy=False)
    except Exception as e:  # noqa: BLE001 - a store that does not open is the finding
        return [f"tune.sqlite does not open: {type(e).__name__}: {e}"[:300]]
    numbers = [t.number for t in trials]
    if len(numbers) != len(set(numbers)):
        problems.append(f"tune.sqlite repeats trial numbers: {sorted(numbers)}")
    counted = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.FAIL)
               and not t.user_attrs.get("interrupted")]
    if len(counted) != TRIALS:
        problems.append(f"{len(counted)} counted trials in tune.sqlite, the budget is {TRIALS}")
    running = [t.number for t in trials if t.state == TrialState.RUNNING]
    if running:
        problems.append(f"trials still RUNNING after the resume: {running}")
    try:
        with open(out / "trials.csv", encoding="utf-8") as f:
            rows = [r["trial"] for r in csv.DictReader(f)]
        if len(rows) != len(set(rows)):
            problems.append(f"trials.csv repeats trial numbers: {rows}")
    except (OSError, KeyError) as e:
        problems.append(f"trials.csv: {e}")
    files = sorted(p.name for p in (out / "trials").glob("trial-*.yaml"))
    if len(files) != len(set(re.sub(r"\D", "", n) for n in files)):
        problems.append(f"trials/ repeats trial numbers: {files}")
    try:
        with Store(out / "study.sqlite"):
            pass
    except Exception as e:  # noqa: BLE001
        problems.append(f"study.sqlite does not open: {type(e).__name__}: {e}"[:300])
    return problems


def run_interrupted(params: dict) -> FuzzResult:
    sig = getattr(signal, params["signal"])
    delay = params["delay_ms"] / 1000
    with tempfile.TemporaryDirectory(prefix="fuzz-tune-") as tmp:
        tmp = Path(tmp)
        for rel, text in (("rules/tiny.yaml", TINY_RULES), ("configs/tuning/tiny.yaml", TINY_TUNING)):
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            (tmp / rel).write_text(text, encoding="utf-8")
        (tmp / "configs" / "hanging_cloth.yaml").write_bytes((ROOT / "configs" / "hanging_cloth.yaml").read_bytes())
        work, out = tmp / "cwd", tmp / "tuning"
        work.mkdir()
        argv = ["tune", str(tmp / "configs" / "tuning" / "tiny.yaml"), "-o", str(out), "--workers", "1", "--quiet"]
        source_before = _tree(ROOT)
        before = _listing(tmp)
        logs = []
        first = _start(argv, work)
        try:
            try:
                first.wait(timeout=delay)
            except subprocess.TimeoutExpired:
                os.killpg(first.pid, sig)
            o1, e1, ended = _wait(first, STOP_BOUND if sig == signal.SIGINT else 30)
        finally:
            _kill_group(first)
        logs.append(f"interrupted run (exit {first.returncode}):\n{e1[-1500:]}")
        if not ended:
            return FuzzResult("hang", None, o1, e1, f"{params['signal']} after {delay:.1f} s: no exit in {STOP_BOUND} s")
        if "Traceback" in e1 or first.returncode not in (0, 130, -signal.SIGKILL):
            return FuzzResult("traceback", first.returncode, o1, e1, f"interrupted run: exit {first.returncode}")
        second = _start(argv, work)
        try:
            o2, e2, ended = _wait(second, RESUME_BOUND)
        finally:
            _kill_group(second)
        logs.append(f"resume (exit {second.returncode}):\n{e2[-1500:]}")
        err = "\n".join(logs).replace(str(tmp), "TMP")
        if not ended:
            return FuzzResult("hang", None, o2, err, f"resume: no exit in {RESUME_BOUND} s")
        if "Traceback" in e2 or second.returncode not in (0, 2):
            return FuzzResult("traceback", second.returncode, o2, err, f"resume: exit {second.returncode}")
        if second.returncode != 0:
            return FuzzResult("broken", 2, o2, err, "the resume refused to continue")
        outside = {p for p in _listing(tmp) - before if p != "tuning" and not p.startswith("tuning/")}
        if outside:
            return FuzzResult("wrote", 0, o2, err, f"outside the tuning folder: {sorted(outside)[:5]}")
        if _tree(ROOT) != source_before:
            return FuzzResult("wrote", 0, o2, err, "the source tree changed")
        problems = _store_problems(out)
        if problems:
            return FuzzResult("broken", 0, o2, err, "; ".join(problems))
        return FuzzResult("ok", 0, o2, err, json.dumps(params))
