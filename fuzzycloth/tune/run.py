"""Run a tuning: an Optuna study in DIR/tune.sqlite whose trials are evaluated on the study engine.

    run_tuning(tuning, out_dir, trials=None, workers=None, scheduler=None, progress=True) -> TuneResult

Each trial's parameters become a rule file (DIR/trials/trial-NNNNN.yaml) that must pass the
same validation as a file a user writes (coverage included); one that does not is told to Optuna
as failed, with the reason in its user attribute `failure`. The valid trials of a batch are run
together as one study into DIR/study.sqlite (the store a study uses: every case recorded, a
case already stored is not run again, one reference per physical scene in DIR/references),
in worker processes or on a dask cluster. The starting design is the first trial.

The Optuna study is created with load_if_exists=True, so a tuning stopped at any moment (even
SIGKILL) resumes: the finished trials are kept, trials left running by a killed process are
marked failed ("interrupted") and their parameters queued again, and the budget counts only
the trials that finished. optuna-dashboard opens DIR/tune.sqlite.

A resumed or extended tuning seeds its sampler from the file's seed and the number of trials
already stored, so it draws new parameters instead of repeating the first trials'. Each finished
trial's value(s) and parameters are signed (user attribute `signature`, `fuzzycloth.signing`:
an HMAC with this install's key); a trial whose signature is missing or does not verify (its
value edited in tune.sqlite, say) can never be the best trial: it is refused, and the number
refused is said on stderr and in the report.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..atomic import write_text
from ..errors import InputError, Location, Problem
from ..methods import baseline_overrides
from . import records as R
from .space import Space

DB = "tune.sqlite"
TRIALS_DIR = "trials"


def _output_entries() -> dict:
    from ..study.executors import OUTPUT_ENTRIES as STUDY_ENTRIES
    from ..study.store import store_entries
    return {**STUDY_ENTRIES, **store_entries(DB), TRIALS_DIR: "folder"}


#: what a tuning writes in its folder besides report files (checked before any work: `outdir.check_entries`)
OUTPUT_ENTRIES = _output_entries()
INTERRUPTED = ("interrupted: the process running this trial stopped before it finished; its parameters (if all "
               "were drawn) were queued again")


@dataclass
class TuneResult:
    out_dir: Path
    study: object                       # optuna.Study
    space: Space
    computed: int                       # trials finished by this call
    seconds: float
    baselines: dict = field(default_factory=dict)   # (set, design) -> rows
    validation: dict = field(default_factory=dict)  # design -> rows
    training_rows: dict = field(default_factory=dict)  # design -> rows (base, best)
    resumed_from: int = 0               # trials found finished in the store
    refused: int = 0                    # finished trials whose signature did not verify (never best)


def storage_url(out: Path) -> str:
    return f"sqlite:///{(Path(out).resolve() / DB).as_posix()}"


def space_fingerprint(tuning, space: Space) -> str:
    desc = {"rules": hashlib.sha256(Path(tuning.rules).read_bytes()).hexdigest(),
            "params": [[p.name, p.kind, p.low, p.high, list(p.choices)] for p in space.params],
            "objectives": [[o.metric, o.aggregate, o.direction] for o in tuning.objectives],
            "penalty": tuning.penalty, "constraint": tuning.constraint,
            "training": [[c.scene, list(c.overrides)] for c in tuning.training.cases]}
    return hashlib.sha256(json.dumps(desc, sort_keys=True).encode()).hexdigest()[:16]


def make_sampler(tuning, space: Space, drawn: int = 0):
    """The tuning's sampler. `drawn`: the trials the store already holds; a resumed or extended
    tuning seeds its sampler from the file's seed and that count, so it continues with new draws
    instead of restarting the seeded sequence (which repeated the first trials' parameters)."""
    import numpy as np
    import optuna
    seed = tuning.seed if not drawn else int(np.random.SeedSequence([tuning.seed, drawn]).generate_state(1)[0])
    cons = (lambda t: t.user_attrs.get("constraint", [1.0])) if tuning.constraint else None
    startup = tuning.startup_trials if tuning.startup_trials is not None else max(5, min(20, tuning.trials // 5))
    if tuning.sampler == "tpe":
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, multivariate=True,
                                          constant_liar=True, constraints_func=cons)
    if tuning.sampler == "cmaes":
        x0 = {p.name: 0.0 for p in space.params if p.kind == "log"}
        sigma = max(0.1, min((p.high - p.low) / 4 for p in space.params if p.kind == "log")) if x0 else None
        return optuna.samplers.CmaEsSampler(x0=x0 or None, sigma0=sigma, seed=seed,
                                            n_startup_trials=0, warn_independent_sampling=False)
    if tuning.sampler == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed, constraints_func=cons,
                                             population_size=max(4, min(20, tuning.trials // 4)))
    return optuna.samplers.RandomSampler(seed=seed)


def _damaged(out: Path, why: str) -> InputError:
    from ..limits import excerpt
    return InputError(Problem(Location(str(Path(out) / DB)), f"the tuning store is damaged ({excerpt(why, 160)}); its "
                              f"trials cannot be used: move it aside (mv {DB} {DB}.damaged in the folder) and run the "
                              "same command again to start the search over (the cases already run, in study.sqlite, "
                              "are reused)"))


def _check_store(out: Path) -> None:
    """Refuse a tune.sqlite that is not a regular file, not SQLite, or fails SQLite's integrity check,
    before Optuna opens it (Optuna's own errors on such a file are tracebacks)."""
    import sqlite3
    from ..study.store import check_sqlite_file
    path = Path(out) / DB
    check_sqlite_file(path, lambda why: _damaged(out, why))
    if not path.exists():
        return
    try:
        con = sqlite3.connect(f"file:{path.resolve().as_posix()}?mode=ro", uri=True, timeout=60)
        try:
            rows = [r[0] for r in con.execute("PRAGMA integrity_check").fetchall()]
        finally:
            con.close()
    except sqlite3.DatabaseError as e:
        raise _damaged(out, f"SQLite: {e}") from None
    if rows != ["ok"]:
        raise _damaged(out, "SQLite's integrity check reports " + "; ".join(map(str, rows[:3])))


def open_study(tuning, out: Path, space: Space):
    import optuna
    import sqlalchemy.exc
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    _check_store(out)
    try:
        storage = optuna.storages.RDBStorage(storage_url(out), engine_kwargs={"connect_args": {"timeout": 60}})
        study = optuna.create_study(storage=storage, study_name=tuning.name, sampler=make_sampler(tuning, space),
                                    directions=[o.direction for o in tuning.objectives], load_if_exists=True)
        drawn = len(study.get_trials(deepcopy=False))
    except (sqlalchemy.exc.SQLAlchemyError, ValueError, KeyError, RuntimeError) as e:
        raise _damaged(out, f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}") from None
    if drawn:
        study.sampler = make_sampler(tuning, space, drawn)
    fp = space_fingerprint(tuning, space)
    have = study.user_attrs.get("fingerprint")
    if have is None:
        study.set_user_attr("fingerprint", fp)
        study.set_user_attr("tuning", {"path": tuning.path, "rules": tuning.rules,
                                       "objectives": [o.describe() for o in tuning.objectives]})
    elif have != fp:
        raise InputError(Problem(Location(tuning.path), f"the folder '{out}' holds a tuning named '{tuning.name}' with "
                                 "other free parameters, objectives or training cases; choose another folder with -o "
                                 "(or remove tune.sqlite to start again)"))
    return study


def recover(study, space: Space) -> int:
    """Trials a killed process left running: told failed (reason: interrupted); those whose
    parameters were all drawn (the kill did not fall inside `ask`) are queued again with them."""
    from optuna.trial import TrialState
    n = 0
    names = {p.name for p in space.params}
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study._storage.set_trial_user_attr(t._trial_id, "failure", INTERRUPTED)
        study._storage.set_trial_user_attr(t._trial_id, "interrupted", True)
        study.tell(t.number, state=TrialState.FAIL)
        if set(t.params) == names:
            study.enqueue_trial(t.params, user_attrs={k: v for k, v in t.user_attrs.items()
                                                      if k == "role"}, skip_if_exists=False)
        n += 1
    return n


def trial_signature(number: int, values, params: dict) -> str:
    """The signature of a finished trial's value(s) and parameters, with this install's key."""
    from .. import signing
    return signing.sign(signing.install_key(), number, json.dumps([float(v) for v in values]),
                        json.dumps(params, sort_keys=True))


def signed(t) -> bool:
    """Whether a finished trial's stored value(s) and parameters are the ones it was told."""
    from .. import signing
    if t.values is None:
        return False
    return signing.verify(signing.install_key(), t.user_attrs.get("signature"), t.number,
                          json.dumps([float(v) for v in t.values]), json.dumps(t.params, sort_keys=True))


def refused_trials(study) -> list:
    """The finished trials whose value cannot be trusted (their signature is missing or wrong)."""
    from optuna.trial import TrialState
    return [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if not signed(t)]


def finished(study) -> int:
    from optuna.trial import TrialState
    return sum(1 for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.FAIL))
               if not t.user_attrs.get("interrupted"))


def trial_file(out: Path, number: int) -> Path:
    return Path(out) / TRIALS_DIR / f"trial-{number:05d}.yaml"


def trial_header(tuning, number, role="") -> str:
    return (f"Trial {number} of the tuning '{tuning.name}' ({tuning.path}){' - ' + role if role else ''}.\n"
            f"Base design: {tuning.rules}\n"
            f"Objective: {'; '.join(o.describe() for o in tuning.objectives)}")


def write_trial_rules(tuning, space: Space, out: Path, trial) -> Path:
    path = trial_file(out, trial.number)
    text = space.rule_text(trial.params, name=f"{tuning.name}_trial{trial.number}",
                           description=f"trial {trial.number} of the tuning {tuning.name}, from "
                                       f"{Path(tuning.rules).name}",
                           header=trial_header(tuning, trial.number, trial.user_attrs.get("role", "")))
    write_text(path, text)
    return path


def cases_for(study_spec, design: str, extra_front=(), extra_back=()):
    from ..study.spec import Case
    return [Case(c.scene, tuple(extra_front) + tuple(c.overrides) + tuple(extra_back),
                 {"design": design, **c.labels}, c.group) for c in study_spec.cases]


def evaluate(cases, tuning, out: Path, ex, name: str, axis_names, progress=False) -> dict:
    """Run `cases` on the study engine (store DIR/study.sqlite); rows grouped by their design label."""
    from ..study.executors import run_study
    from ..study.spec import Study
    st = tuning.training
    study = Study(path=tuning.path, name=name, description="", cases=tuple(cases),
                  axis_names=("design",) + tuple(axis_names), metrics=st.metrics, want=st.want,
                  report={"kind": "table"})
    res = run_study(study, out, executor=ex, progress=progress)
    rows: dict = {}
    for row in res.rows:
        rows.setdefault(row["labels"]["design"], []).append(row)
    return rows


def fuzzy_front(tuning):
    return ("stepper.method=fuzzy", f"stepper.controller.input={tuning.input}",
            f"stepper.controller.output={tuning.output}")


def run_tuning(tuning, out_dir, *, trials=None, workers=None, scheduler=None, progress=True) -> TuneResult:
    from optuna.trial import TrialState
    from ..fuzzy.rulefile import load_rules
    from ..progress import bar as progress_bar
    from ..study.executors import make_executor
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    space = Space(tuning)
    study = open_study(tuning, out, space)
    recovered = recover(study, space)
    if recovered and progress:
        print(f"note: {recovered} trial(s) left running by a stopped tuning were marked failed (interrupted) and "
              "queued again", file=sys.stderr)
    if not study.trials:
        study.enqueue_trial(space.params_of_base(), user_attrs={"role": "starting design"})
    target = int(trials or tuning.trials)
    resumed_from = finished(study)
    ex = make_executor(workers, scheduler)
    n_workers = getattr(ex, "workers", None) or 2
    batch = int(tuning.batch or n_workers)
    result = TuneResult(out, study, space, 0, 0.0, resumed_from=resumed_from)
    axis_names = tuning.training.axis_names
    bar = None
    try:
        # the baselines on the training cases (stored: computed once per folder)
        base_cases = []
        for m in tuning.baselines:
            base_cases += cases_for(tuning.training, m, baseline_overrides(m))
        if base_cases:
            result.baselines["training"] = evaluate(base_cases, tuning, out, ex, f"{tuning.name}-baselines",
                                                    axis_names, progress=progress)
        bar = progress_bar(total=target, initial=min(resumed_from, target), desc=f"tune {tuning.name} ({ex.description})",
                           unit="trial", enabled=progress, leave=True, dynamic_ncols=True)
        while (done := finished(study)) < target:
            asked = [study.ask(space.distributions()) for _ in range(min(batch, target - done))]
            ready, cases = [], []
            for trial in asked:
                path = write_trial_rules(tuning, space, out, trial)
                trial.set_user_attr("rules", str(path.relative_to(out)))
                try:
                    load_rules(path)
                except InputError as e:   # the same validation as a user's file, coverage included
                    trial.set_user_attr("failure", str(e)[:4000])
                    study.tell(trial, state=TrialState.FAIL)
                    result.computed += 1
                    bar.update(1)
                    continue
                ready.append(trial)
                cases += cases_for(tuning.training, f"trial {trial.number}", fuzzy_front(tuning),
                                   (f"stepper.controller.rules={path.resolve()}",))
            if ready:
                rows = evaluate(cases, tuning, out, ex, f"{tuning.name}-trials", axis_names)
                for trial in ready:
                    recs = rows.get(f"trial {trial.number}", [])
                    values = [R.aggregate(recs, o, tuning.penalty) for o in tuning.objectives]
                    trial.set_user_attr("outcomes", R.counts(recs))
                    trial.set_user_attr("non_ok", R.penalised(recs))
                    trial.set_user_attr("constraint", [float(R.penalised(recs))])
                    reasons = sorted({str(r.get("outcome_reason", ""))[:300] for r in recs
                                      if R.outcome(r) == "failed"})
                    if reasons:
                        trial.set_user_attr("failed_cases", reasons[:5])
                    if not all(math.isfinite(v) for v in values):
                        trial.set_user_attr("failure", f"objective not finite: {values}")
                        study.tell(trial, state=TrialState.FAIL)
                    else:
                        trial.set_user_attr("signature", trial_signature(trial.number, values, trial.params))
                        study.tell(trial, values if len(values) > 1 else values[0])
                    result.computed += 1
                    bar.update(1)
            bar.set_postfix_str(_best_text(study, tuning), refresh=True)
        bar.close()
        result.refused = len(refused_trials(study))
        if result.refused:
            print(f"note: {out / DB}: the stored value of {result.refused} trial(s) does not match its signature "
                  "(changed since it was told, or written by another install); they cannot be the best trial",
                  file=sys.stderr)
        # the starting design and the best one(s) on the validation cases, with the baselines
        best = best_trials(study, tuning)
        designs = {t.number: t for t in [_base_trial(study)] + best if t is not None}
        train_cases, val_cases = [], []
        for t in designs.values():
            path = (out / t.user_attrs["rules"]).resolve()
            back = (f"stepper.controller.rules={path}",)
            train_cases += cases_for(tuning.training, f"trial {t.number}", fuzzy_front(tuning), back)
            if tuning.validation is not None:
                val_cases += cases_for(tuning.validation, f"trial {t.number}", fuzzy_front(tuning), back)
        if train_cases:
            result.training_rows = evaluate(train_cases, tuning, out, ex, f"{tuning.name}-trials", axis_names,
                                            progress=progress)
        if tuning.validation is not None:
            for m in tuning.baselines:
                val_cases += cases_for(tuning.validation, m, baseline_overrides(m))
            result.validation = evaluate(val_cases, tuning, out, ex, f"{tuning.name}-validation",
                                         tuning.validation.axis_names, progress=progress)
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()   # before the caller says 'interrupted', so no redrawn bar runs through the message
        ex.stop(hard=True)
        raise
    else:
        ex.stop(hard=False)
    result.seconds = time.perf_counter() - t0
    return result


def _base_trial(study):
    for t in study.trials:
        if t.user_attrs.get("role") == "starting design" and t.state.name == "COMPLETE":
            return t
    return None


def feasible(t, tuning) -> bool:
    return not tuning.constraint or t.user_attrs.get("non_ok", 1) == 0


def best_trials(study, tuning) -> list:
    """The best trial (one objective) or the Pareto set (two), feasible trials first; only trials
    whose signature verifies (`signed`)."""
    from optuna.trial import TrialState
    done = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if signed(t)]
    pool = [t for t in done if feasible(t, tuning)] or done
    if not pool:
        return []
    if len(tuning.objectives) == 1:
        sign = 1 if tuning.objectives[0].direction == "minimize" else -1
        return [min(pool, key=lambda t: (sign * t.values[0], t.number))]
    signs = [1 if o.direction == "minimize" else -1 for o in tuning.objectives]

    def dominates(a, b):
        va = [s * v for s, v in zip(signs, a.values)]
        vb = [s * v for s, v in zip(signs, b.values)]
        return all(x <= y for x, y in zip(va, vb)) and any(x < y for x, y in zip(va, vb))
    front = [t for t in pool if not any(dominates(o, t) for o in pool if o is not t)]
    return sorted(front, key=lambda t: [s * v for s, v in zip(signs, t.values)])


def _best_text(study, tuning) -> str:
    from optuna.trial import TrialState
    b = best_trials(study, tuning)
    nfail = sum(1 for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)))
    if not b:
        return f"no trial finished yet, {nfail} failed"
    if len(tuning.objectives) == 1:
        return f"best {b[0].values[0]:.4g} (trial {b[0].number}), {nfail} failed"
    return f"Pareto set of {len(b)}, {nfail} failed"
