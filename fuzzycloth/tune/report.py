"""What a tuning run writes: best.yaml (the best rule file, with a header saying where it came
from), the Pareto set (two objectives), trials.csv, convergence.png, curves.png and report.md
(training and validation tables side by side with the baselines, parameter importances)."""
from __future__ import annotations

import csv
import io
import math
import shlex
import sys
from pathlib import Path

import numpy as np

from ..atomic import write_text
from . import records as R
from .run import _base_trial, best_trials, feasible

METRICS_SHOWN = ("error_rms", "ms_per_step")


def _fmt(v, spec=".3g"):
    return "—" if v is None else format(v, spec)


def _command() -> str:
    return "fuzzycloth " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "fuzzycloth tune"


def _rel(path) -> str:
    """A path relative to the working folder when it lies below it (shipped files name no machine's paths)."""
    import os
    p = os.path.abspath(path)
    cwd = os.getcwd()
    return os.path.relpath(p, cwd) if p.startswith(cwd + os.sep) else p


def write_best(tuning, result, trial, path: Path, score_text: str) -> Path:
    header = (f"Tuned by `fuzzycloth tune` ({_rel(tuning.path)}).\n"
              f"Base design: {_rel(tuning.rules)}\n"
              f"Objective: {'; '.join(o.describe() for o in tuning.objectives)}; non-ok cases count as "
              f"{tuning.penalty:g}{' (and are a constraint)' if tuning.constraint else ''}\n"
              f"Trial: {trial.number} of {len(result.study.trials)}; score: {score_text}\n"
              f"Training cases: {len(tuning.training.cases)}; command: {_command()}")
    text = result.space.rule_text(trial.params, name=f"{tuning.name}", header=header,
                                  description=f"{Path(tuning.rules).stem} tuned by '{tuning.name}' (trial {trial.number}, "
                                              f"score {score_text})")
    write_text(path, text)
    return path


def _score_text(tuning, t) -> str:
    return ", ".join(f"{o.metric} {o.aggregate} {v:.6g}" for o, v in zip(tuning.objectives, t.values))


def _trials_csv(tuning, study) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    names = sorted({k for t in study.trials for k in t.params})
    w.writerow(["trial", "state"] + [o.metric + "_" + o.aggregate for o in tuning.objectives]
               + ["outcomes", "failure"] + names)
    for t in study.trials:
        vals = [f"{v:.{SCORE_DIGITS}g}" for v in t.values] if t.values else [""] * len(tuning.objectives)
        failure = str(t.user_attrs.get("failure", "")).splitlines()[0][:200] if t.user_attrs.get("failure") else ""
        if interrupted(t) and not failure:
            failure = "interrupted: stopped before it finished (no reason was recorded)"
        w.writerow([t.number, t.state.name] + vals + [
            " ".join(f"{k}:{n}" for k, n in t.user_attrs.get("outcomes", {}).items()), failure]
            + [t.params.get(n, "") for n in names])
    return buf.getvalue()


SCORE_DIGITS = 12   # significant digits of a score in trials.csv: 10, not 10.000000000000002


def interrupted(t) -> bool:
    """A trial cut short (a killed process, Ctrl-C): marked so, or failed with no reason given."""
    return bool(t.user_attrs.get("interrupted")) or (t.state.name == "FAIL" and not t.user_attrs.get("failure"))


def convergence_plot(tuning, study, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    o = tuning.objectives[0]
    sign = 1 if o.direction == "minimize" else -1
    xs, ys, best, bx = [], [], [], []
    cur = None
    fails = []
    for t in sorted(study.trials, key=lambda t: t.number):
        if t.state.name == "COMPLETE":
            v = t.values[0]
            xs.append(t.number)
            ys.append(v)
            if feasible(t, tuning) and (cur is None or sign * v < sign * cur):
                cur = v
        elif t.state.name == "FAIL":
            fails.append(t.number)
        if cur is not None:
            bx.append(t.number)
            best.append(cur)
    ax.plot(xs, ys, ".", color="0.6", label="trial")
    ax.step(bx, best, where="post", color="C0", label="best so far")
    if fails:
        ax.plot(fails, [min(ys) if ys else 0] * len(fails), "x", color="C3", label="failed (could not be built)")
    if ys and max(ys) - min(ys) <= 1e-9 * max(abs(min(ys)), abs(max(ys))):
        # every score the same up to float noise (10 and 10.000000000000002): a linear axis with a
        # range of its own, not one matplotlib finds singular (and warns about)
        pad = 0.1 * abs(max(ys)) or 1.0
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
    elif ys and min(ys) > 0 and o.aggregate not in ("share_ok",):
        ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"{o.aggregate} of {o.metric}")
    ax.set_title(f"{tuning.name}: best score against trials")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _input_scale(built, name: str) -> float:
    """The scale from the observation to the rule input `name` of a built fuzzy scene."""
    if getattr(built.watch, "input_scale", None) is not None:      # one input
        return built.watch.input_scale
    return float(built.controller.input_scales[built.rules.input_names.index(name)])   # several observations


def curves_plot(tuning, result, trials: dict, path: Path):
    """The control curves (displacement against effective force, in the units the first training
    case's scene gives them) of the starting and the best design, with the line dt^2/m (symplectic Euler)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..scene.build import build
    from ..study.cases import load_case_scene
    from .run import fuzzy_front
    case = tuning.training.cases[0]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    span = 0.0
    scene = None
    for label, t in trials.items():
        if t is None:
            continue
        rules = (result.out_dir / t.user_attrs["rules"]).resolve()
        scene = load_case_scene(case.scene, fuzzy_front(tuning) + tuple(case.overrides)
                                + (f"stepper.controller.rules={rules}",))
        b = build(scene)
        lo, hi = b.rules.variable(tuning.input).universe
        f_hi = 1.15 * max(abs(lo), abs(hi)) / _input_scale(b, tuning.input)
        span = max(span, f_hi)
    if scene is None:
        plt.close(fig)
        return None
    f = np.linspace(-span, span, 801)
    obs = np.c_[f, np.zeros((len(f), 2))]
    for label, t in trials.items():
        if t is None:
            continue
        rules = (result.out_dir / t.user_attrs["rules"]).resolve()
        sc = load_case_scene(case.scene, fuzzy_front(tuning) + tuple(case.overrides)
                             + (f"stepper.controller.rules={rules}",))
        b = build(sc)
        ctl = b.controller
        m0 = float(b.model.mass[0])
        if getattr(ctl, "observes", None):   # several observations: drawn in a uniform field (first node's scale)
            from dataclasses import replace
            from ..scene.build import UniformField
            first = replace(ctl, output_scale=float(np.ravel(ctl.output_scale)[0]))
            dx = UniformField(first).act(obs, sc.dt)[:, 0]
        elif np.ndim(getattr(ctl, "output_scale", 1.0)):
            dx = ctl.function(ctl.input_scale * obs)[:, 0] * float(np.ravel(ctl.output_scale)[0])
        else:
            dx = ctl.act(obs, sc.dt)[:, 0]
        ax.plot(f, dx, label=f"{label} (trial {t.number})")
    ax.plot(f, f * scene.dt ** 2 / m0, "k--", lw=0.8, label="dt²/m·F (symplectic Euler)")
    ax.set_xlabel("effective force F (N)")
    ax.set_ylabel("displacement per step")
    ax.set_title(f"control curves at dt = {scene.dt:g}, m = {m0:g} (first training case)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _case_label(row, axis_names) -> str:
    labels = row["labels"]
    parts = [f"{k}={labels[k]}" for k in axis_names if k in labels and k != "design"]
    return ", ".join(parts) or row.get("scene", "") or "case"


def side_by_side(columns: dict, axis_names) -> list[str]:
    """A markdown table: one row per case, for each design its outcome, rms error and ms per step."""
    columns = {k: v for k, v in columns.items() if v}
    if not columns:
        return ["(no cases)"]
    first = next(iter(columns.values()))
    head = "| case | " + " | ".join(f"{name}: outcome (accuracy) | rms error | ms/step" for name in columns) + " |"
    lines = [head, "|" + "---|" * (1 + 3 * len(columns))]
    for i in range(len(first)):
        cells = [_case_label(first[i], axis_names)]
        for rows in columns.values():
            r = rows[i] if i < len(rows) else {}
            acc = R.accuracy(r)
            cells += [R.outcome(r) + (f" ({acc})" if acc else ""), _fmt(R.value(r, "error_rms")),
                      _fmt(R.value(r, "ms_per_step"))]
        lines.append("| " + " | ".join(cells) + " |")
    agg = ["**gmean rms / median ms; ok**"]
    for rows in columns.values():
        errs = [R.value(r, "error_rms") for r in rows if R.is_ok(r) and R.value(r, "error_rms")]
        ms = [R.value(r, "ms_per_step") for r in rows if R.value(r, "ms_per_step") is not None]
        ok = sum(R.is_ok(r) for r in rows)
        agg += [f"{ok}/{len(rows)} ok", _fmt(float(np.exp(np.mean(np.log(errs)))) if errs else None),
                _fmt(float(np.median(ms)) if ms else None)]
    lines.append("| " + " | ".join(agg) + " |")
    return lines


def stability_lines(tuning, result, best) -> list[str]:
    """Per case: the small-signal stability check of the best design (fuzzycloth.tune.stability):
    its slope at the operating point against the scene's bound at rest and at the loaded
    equilibrium, beside its stated (least-squares) slope and its measured time scale squared."""
    from ..scene import outcome as O
    from ..study.cases import load_case_scene
    from . import stability
    from .run import fuzzy_front
    low, high = float(O.SPEED_LOW), float(O.SPEED_HIGH)
    key = f"trial {best.number}" if best is not None else None
    out = ["The fuzzy step with a curve of slope r dt²/m is symplectic Euler with mass m/r: on the stiffest "
           "mode ω_max (the largest eigenvalue of M⁻¹K, scipy) it is stable while √r ω dt ≤ 2(√(1+ζ'²) − ζ'), "
           "ζ' = √r c/(2mω) (c the drag per node); near rest or the loaded equilibrium (v = 0, an effective force "
           "of 0) the slope that counts is the curve's there, the small-signal slope, not its least-squares gain "
           f"over the middle half of its input range (the stated slope). It moves at its real speed while "
           f"{low:g} ≤ √r ≤ {high:g}. The bound is computed at rest and at the loaded static equilibrium (stretched "
           "springs are stiffer: a lower bound); a small-signal slope above it amplifies small motions: jitter. A two-input design is read by its "
           "partial slopes at the operating point (every input 0; in dt²/m for a force, in dt for the velocity) and "
           "its linearised step (own force, neighbours' force and velocity all enter the step's matrix): the bound is "
           "the largest factor on all its slopes together at which that step's spectral radius stays at most 1 (where "
           "an eigenvalue passes −1, and for a velocity input mode by mode), given as the own-force slope it allows.", "",
           "| case | ω_max at rest / loaded (rad/s) | bound r at rest / loaded | small-signal r | stated r | "
           "time scale² | small-signal check | outcome |",
           "|---|---|---|---|---|---|---|---|"]
    checks = {}
    for section, spec, rows_by in (("training", tuning.training, result.training_rows),
                                   ("validation", tuning.validation, result.validation)):
        if spec is None:
            continue
        rows = rows_by.get(key, []) if key else []
        for i, c in enumerate(spec.cases):
            row = rows[i] if i < len(rows) else None
            rules = (row or {}).get("rules")
            label = f"{section}: {c.labels.get('scene') or Path(c.scene).stem}" + "".join(
                f", {k}={v}" for k, v in c.labels.items() if k not in ("design", "scene"))
            if not rules:
                out.append(f"| {label} | — | — | — | — | — | no design to check | {R.outcome(row) if row else '—'} |")
                continue
            sc = load_case_scene(c.scene, fuzzy_front(tuning) + tuple(c.overrides)
                                 + (f"stepper.controller.rules={rules}", "reference.method=none"))
            ck = (sc.physics_key(), sc.dt, rules)
            if ck not in checks:
                try:
                    checks[ck] = stability.check(sc)
                except ValueError as e:     # a design the check cannot read (two inputs)
                    checks[ck] = str(e)
            k = checks[ck]
            if isinstance(k, str):
                out.append(f"| {label} | — | — | — | — | — | {k} | {R.outcome(row) if row else '—'} |")
                continue
            ts = R.value(row, "time_scale") if row else None
            ok = k["stable_at_rest"] and k["stable_loaded"] is not False
            slope = _fmt(k["r_small_signal"]) + "".join(f" ({n} {v:.3g})" for n, v in k.get("slopes", {}).items()
                                                       if n != "effective_force")
            out.append(f"| {label} | {k['omega_rest']:.4g} / {_fmt(k['omega_loaded'], '.4g')} | "
                       f"{_fmt(k['r_max_rest'])} / {_fmt(k['r_max_loaded'])} | {slope} | "
                       f"{_fmt(k['r_stated'])} | {_fmt(ts * ts if ts is not None else None)} | "
                       f"{'stable' if ok else '**above the bound**'} | {R.outcome(row) if row else '—'} |")
    return out


def json_key(v) -> str:
    import json
    return json.dumps(v, sort_keys=True, default=str)


#: the cost metrics: a goal on one is judged by the costs timed side by side (cost_ratio)
COST_METRICS = ("ms_per_step", "cpu_s_per_sim_s")
#: the step every case's cost is timed beside (fuzzycloth.study.cases: cost_ratio)
COST_REFERENCE = "symplectic_euler"


def _matches(labels, where) -> bool:
    """A case's labels against a goal's `where` (a value, or a list of the values it may take)."""
    for k, v in where.items():
        allowed = v if isinstance(v, list) else [v]
        if str(labels.get(k, "")) not in {str(a) for a in allowed}:
            return False
    return True


def _side_by_side(row, base_row, baseline):
    """(the design's cost over the baseline's, as timed beside the same reference steps on the same
    scene) or None: the cost pass times each case's steps in blocks, each block followed by as many
    steps of symplectic Euler on the same model (restarted should it diverge)."""
    a = R.value(row, "cost_ratio") if row else None
    if a is None:
        return None
    if baseline == COST_REFERENCE:
        return a
    b = R.value(base_row, "cost_ratio") if base_row else None
    return a / b if b else None


def check_goals(tuning, result, best) -> list[dict]:
    """Each goal of the tuning file on the best design: {text, met, detail}; a goal on the
    training cases is checked again on the held-out (validation) cases, its `where` kept where
    their labels have it."""
    out = []

    def same(a, b):   # the file already asks for this goal on the held-out cases
        return all(a.get(k) == b.get(k) for k in ("outcome", "metric", "at_most", "factor", "aggregate"))
    for g in tuning.goals:
        out.append(_check_goal(tuning, result, best, g, g["cases"]))
        asked = any(v["cases"] == "validation" and not v.get("where") and same(g, v) for v in tuning.goals)
        if g["cases"] == "training" and tuning.validation is not None and not asked:
            labels = set().union(*(c.labels for c in tuning.validation.cases)) if tuning.validation.cases else set()
            where = {k: v for k, v in (g.get("where") or {}).items() if k in labels}
            twin = _check_goal(tuning, result, best, {**g, "where": where}, "validation")
            twin["text"] = f"{twin['text']} — on the held-out cases"
            out.append(twin)
    return out


def _check_goal(tuning, result, best, g, cases) -> dict:
    key = f"trial {best.number}"
    spec = tuning.training if cases == "training" else tuning.validation
    rows_by = result.training_rows if cases == "training" else result.validation
    base_by = result.baselines.get("training", {}) if cases == "training" else result.validation
    where = dict(g.get("where") or {})
    idx = [i for i, c in enumerate(spec.cases) if _matches(c.labels, where)]
    mine = [rows_by.get(key, [])[i] for i in idx if i < len(rows_by.get(key, []))]
    scope = f"{cases} cases" + (" with " + ", ".join(f"{k}={v}" for k, v in where.items()) if where else "")
    if not mine:
        return {"text": g.get("name", scope), "met": False, "detail": "no such case was run"}
    if "outcome" in g:
        bad = [R.outcome(r) for r in mine if not R.is_ok(r)]
        return {"text": g.get("name") or f"ok on every {scope}", "met": not bad,
                "detail": f"{len(mine) - len(bad)} of {len(mine)} ok" + (f" (not ok: {', '.join(bad)})" if bad else "")}
    metric, factor, agg = g["metric"], float(g.get("factor", 1.0)), g.get("aggregate", "each")
    base = [base_by.get(g["at_most"], [])[i] if i < len(base_by.get(g["at_most"], [])) else {} for i in idx]
    text = g.get("name") or f"{metric} at most {factor:g} x {g['at_most'].replace('_', ' ')}'s on the {scope}"
    if metric in COST_METRICS:
        ratios = [_side_by_side(r, b, g["at_most"]) if R.is_ok(r) else None for r, b in zip(mine, base)]
        if any(q is not None for q in ratios):
            return _cost_goal(text, ratios, factor, agg, g["at_most"])
    mv = [R.value(r, metric) if R.is_ok(r) else None for r in mine]
    bv = [R.value(r, metric) for r in base]
    if agg == "each":
        ratios = [a / b if a is not None and b else None for a, b in zip(mv, bv)]
        met = all(q is not None and q <= factor for q in ratios)
        detail = "; ".join(f"{_fmt(a)} against {_fmt(b)} ({_ratio_text(a, b, q)})" for a, b, q in zip(mv, bv, ratios))
    else:
        fn = np.median if agg == "median" else (lambda a: float(np.exp(np.mean(np.log(a)))))
        ok = [(a, b) for a, b in zip(mv, bv) if a is not None and b]
        if len(ok) < len(mv):
            met, detail = False, f"{len(mv) - len(ok)} case(s) without a value (not ok)"
        else:
            a, b = float(fn([x for x, _ in ok])), float(fn([y for _, y in ok]))
            met, detail = a / b <= factor, f"{agg} {_fmt(a)} against {_fmt(b)} (x{a / b:.3g})"
    return {"text": text, "met": met, "detail": detail}


def _cost_goal(text, ratios, factor, agg, baseline) -> dict:
    how = (f"cost per step over {baseline.replace('_', ' ')}'s, timed side by side on the same scene (blocks of "
           f"steps, each followed by as many of {COST_REFERENCE.replace('_', ' ')}'s)")
    if agg == "each" or any(q is None for q in ratios):
        met = all(q is not None and q <= factor for q in ratios)
        detail = "; ".join(f"x{_fmt(q)}" if q is not None else "no ratio (not ok, or not timed)" for q in ratios)
    else:
        fn = np.median if agg == "median" else (lambda a: float(np.exp(np.mean(np.log(a)))))
        q = float(fn(ratios))
        met, detail = q <= factor, f"{agg} x{_fmt(q)}"
    return {"text": text, "met": met, "detail": f"{how}: {detail}"}


def _ratio_text(a, b, q) -> str:
    """'x0.8', or why there is no ratio."""
    if q is not None:
        return f"x{_fmt(q)}"
    if a is None:
        return "no ratio: the design's case is not ok, so it has no value"
    return "no ratio: the baseline's case has no value" if b is None else "no ratio: the baseline's value is 0"


IMPORTANCE_TRIALS = 20   # finished trials below which importances are not estimated (they would be noise)


def importances(tuning, study) -> list[str]:
    import optuna
    done = [t for t in study.trials if t.state.name == "COMPLETE"]
    if len(done) < IMPORTANCE_TRIALS or not done[0].params:
        return [f"(too few trials for importances: {len(done)} finished, and they are estimated from "
                f"{IMPORTANCE_TRIALS} or more)"]
    out = []
    for k, o in enumerate(tuning.objectives):
        sign = 1.0 if o.direction == "minimize" else -1.0
        try:
            import warnings
            with warnings.catch_warnings():   # PED-ANOVA says it ranks for low targets: the sign is set so
                warnings.simplefilter("ignore")
                imp = optuna.importance.get_param_importances(
                    study, evaluator=optuna.importance.PedAnovaImportanceEvaluator(),
                    target=lambda t, k=k: sign * t.values[k])
        except Exception as e:  # noqa: BLE001 - importances are a report item, not a result
            out.append(f"(importances for {o.metric} could not be computed: {type(e).__name__}: {e})")
            continue
        out.append(f"For {o.describe()} (optuna.importance.get_param_importances, PED-ANOVA: how much each parameter's distribution differs between the best trials and all trials):")
        out.append("")
        out.append("| parameter | importance |")
        out.append("|---|---|")
        out += [f"| {n} | {v:.3f} |" for n, v in imp.items()]
        out.append("")
    return out


def _lengths(tuning) -> str:
    """'; judged over: training 5 s at dt 0.03; held out 5, 10, 20 s at dt 0.025, 0.03, 0.035'."""
    from .spec import physics_scenes
    parts = []
    for name, spec in (("training", tuning.training), ("held out", tuning.validation)):
        if spec is None:
            continue
        scenes = physics_scenes(spec.cases)
        ends = sorted({round(sc.steps * sc.dt, 9) for sc in scenes})
        dts = sorted({sc.dt for sc in scenes})
        parts.append(f"{name} {', '.join(f'{e:g}' for e in ends)} s at dt {', '.join(f'{d:g}' for d in dts)}")
    return "; judged over: " + "; ".join(parts)


def write_report(tuning, result):
    out = result.out_dir
    study = result.study
    files = []
    best = best_trials(study, tuning)
    base = _base_trial(study)
    lines = [f"# Tuning {tuning.name}", ""]
    if tuning.description:
        lines += [tuning.description.strip(), ""]
    states = {}
    for t in study.trials:
        key = "interrupted" if interrupted(t) else t.state.name.lower()
        states[key] = states.get(key, 0) + 1
    lines += [f"- tuning file: `{_rel(tuning.path)}`; base design `{_rel(tuning.rules)}`",
              f"- command: `{_command()}`",
              f"- sampler {tuning.sampler} (seed {tuning.seed}); trials: "
              + ", ".join(f"{n} {s}" for s, n in sorted(states.items()))
              + f"; {result.computed} computed by this call in {result.seconds:.0f} s"
              + (f"; {result.refused} refused as best: their stored value does not match its signature"
                 if getattr(result, "refused", 0) else ""),
              f"- objective: {'; '.join(o.describe() for o in tuning.objectives)}; a case that is not ok counts "
              f"as {tuning.penalty:g}" + (" and makes the trial infeasible" if tuning.constraint else ""),
              f"- training cases: {len(tuning.training.cases)}; validation cases: "
              f"{len(tuning.validation.cases) if tuning.validation else 0} (never seen by the search"
              + ("; held out: none runs a training case, the same scene, dt and length, which is refused when "
                 "the tuning file is read; every goal on the training cases is checked on them too"
                 if tuning.validation else "") + ")" + _lengths(tuning),
              f"- every case is stored in `study.sqlite` (the study store), the search in `tune.sqlite` "
              f"(`optuna-dashboard sqlite:///{_rel(out / 'tune.sqlite')}`)", ""]
    if best:
        b = best[0]
        path = write_best(tuning, result, b, out / "best.yaml", _score_text(tuning, b))
        files.append(path)
        lines += ["## Best design", "",
                  f"Trial {b.number}: {_score_text(tuning, b)}; outcomes on the training cases: "
                  + ", ".join(f"{n} {k}" for k, n in b.user_attrs.get("outcomes", {}).items())
                  + f". Rule file: `best.yaml` (trial file `{b.user_attrs.get('rules')}`).", ""]
        if base is not None:
            lines += [f"Starting design (trial {base.number}): {_score_text(tuning, base)}.", ""]
        if b.params:
            lines += ["Its parameters (a factor on the starting increment, width or scale; or the chosen term):", "",
                      "| parameter | value |", "|---|---|"]
            lines += [f"| {n} | " + (f"x{math.exp(v):.4g}" if isinstance(v, float) else str(v)) + " |"
                      for n, v in b.params.items()]
            lines.append("")
        if len(tuning.objectives) == 2:
            pdir = out / "pareto"
            rows = ["| trial | " + " | ".join(f"{o.aggregate} {o.metric}" for o in tuning.objectives)
                    + " | outcomes | rule file |", "|---|---|---|---|---|"]
            for t in best:
                p = write_best(tuning, result, t, pdir / f"trial-{t.number:05d}.yaml", _score_text(tuning, t))
                files.append(p)
                rows.append(f"| {t.number} | " + " | ".join(f"{v:.4g}" for v in t.values) + " | "
                            + ", ".join(f"{n} {k}" for k, n in t.user_attrs.get("outcomes", {}).items())
                            + f" | `pareto/{p.name}` |")
            lines += ["## Pareto set", "", *rows, ""]
    else:
        lines += ["## Best design", "", "No trial finished; see trials.csv for the reasons.", ""]
    goals = check_goals(tuning, result, best[0]) if best and tuning.goals else []
    if goals:
        met = sum(g["met"] for g in goals)
        lines += ["## Goals", "", f"The best design (trial {best[0].number}) meets {met} of {len(goals)} goals"
                  + (" (all of them)." if met == len(goals) else "; the goal of this tuning is NOT reached."), "",
                  "| goal | met | figures |", "|---|---|---|"]
        lines += [f"| {g['text']} | {'yes' if g['met'] else '**no**'} | {g['detail']} |" for g in goals]
        lines.append("")
    files.append(write_text(out / "trials.csv", _trials_csv(tuning, study)))
    conv = convergence_plot(tuning, study, out / "convergence.png")
    files.append(conv)
    lines += ["## Convergence", "", "![convergence](convergence.png)", ""]
    if best:
        curves = curves_plot(tuning, result, {"starting design": base, "best": best[0]}, out / "curves.png")
        if curves:
            files.append(curves)
            lines += ["## Control curves before and after", "", "![control curves](curves.png)", ""]
    design_cols = {}
    if base is not None:
        design_cols[f"starting (trial {base.number})"] = f"trial {base.number}"
    for t in best[:1]:
        design_cols[f"best (trial {t.number})"] = f"trial {t.number}"
    for section, rows_by, axis_names in (
            ("Training", {**result.training_rows, **result.baselines.get("training", {})},
             tuning.training.axis_names),
            ("Validation (held out)", result.validation,
             tuning.validation.axis_names if tuning.validation else ())):
        if not rows_by:
            continue
        cols = {name: rows_by.get(key, []) for name, key in design_cols.items()}
        for m in tuning.baselines:
            cols[m.replace("_", " ")] = rows_by.get(m, [])
        lines += [f"## {section} cases", "", *side_by_side(cols, axis_names), ""]
    try:
        lines += ["## Linear stability of the step", "", *stability_lines(tuning, result, best[0] if best else None),
                  ""]
    except Exception as e:  # noqa: BLE001 - an explanation, not a result: say it could not be made
        lines += ["## Linear stability of the step", "", f"(not computed: {type(e).__name__}: {e})", ""]
    lines += ["## Parameter importances", "", *importances(tuning, study), ""]
    failed = [t for t in study.trials if t.state.name == "FAIL" and not interrupted(t)]
    if failed:
        lines += ["## Failed trials", "", "Trials whose rule file did not pass validation (or could not be "
                  "evaluated), with the first line of the reason:", ""]
        for t in failed[:20]:
            lines.append(f"- trial {t.number}: {str(t.user_attrs.get('failure', '?')).splitlines()[0][:300]}")
        lines.append("")
    files.append(write_text(out / "report.md", "\n".join(lines)))
    files += [out / "tune.sqlite", out / "study.sqlite"]
    if goals:
        summary_goals = f"; goals met: {sum(g['met'] for g in goals)} of {len(goals)}"
    else:
        summary_goals = ""
    summary = (f"{tuning.name}: {len(study.trials)} trials ("
               + ", ".join(f"{n} {s}" for s, n in sorted(states.items())) + f"), {result.computed} computed now, "
               f"{result.seconds:.0f} s; " + (f"best trial {best[0].number}: {_score_text(tuning, best[0])}"
                                              if best else "no trial finished") + summary_goals)
    return files, summary
