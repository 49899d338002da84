"""Synthetic studies: the records a study report reads, built without simulating anything, for
every report kind, and the cuts of them a report must survive (no reference, every case failed,
one case, NaN costs, a single Δt)."""
from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(Path(__file__).parent / "data" / "tiny.yaml")
RULES = {d: str(ROOT / "rules" / f"{d}.yaml") for d in ("paper", "tri5", "gauss7", "paper_scaled")}
DTS = (0.005, 0.01, 0.02)

FIELDS = ("outcome", "outcome_reason", "dt", "steps", "ms_per_step", "cpu_s_per_sim_s", "max_strain",
          "frozen_components", "saturated_share", "error_rms", "error_final", "error_max")


def record(outcome="ok", error=0.01, cost=1e-3, *, dt=0.01, spread=0.05, saturated=0.0, frozen=0, free=100,
           accuracy="fair", reason=None, **extra):
    """One case's record as the study store returns it (with its quiet-pass cost)."""
    r = {"outcome": outcome, "outcome_reason": reason or outcome, "dt": dt, "steps": 100,
         "ms_per_step": 1e3 * cost * dt if cost is not None else None, "cpu_s_per_sim_s": cost,
         "cost_s_per_step": cost * dt if cost is not None else None, "cost_s_per_sim_s": cost,
         "cost_spread": spread, "max_strain": 0.1, "frozen_components": frozen, "free_components": free,
         "saturated_share": saturated, "error_rms": error, "error_final": error, "error_max": error,
         "accuracy": accuracy if error is not None else None, "time_scale": 1.0, "speed_factor": 1.0,
         "failure": {"step": 3, "time": 0.03, "reason": "non-finite"} if outcome == "diverged" else None,
         "omega_max_rest": 30.0, "omega_max_deformed": 40.0, "drag": 0.1, "mass_min": 0.3}
    if outcome == "failed":
        r = {"outcome": "failed", "outcome_reason": reason or "an exception"}
    r.update(extra)
    return r


def row(labels, rec, scene="tiny", group="", rules=None, key=None):
    return {"labels": dict(labels), "key": key or f"{abs(hash((tuple(sorted(map(str, labels.items()))), scene))):016x}",
            "scene": scene, "group": group, "overrides": [], "method": labels.get("method"), "rules": rules, **rec}


def study(kind, axis_names, metrics=FIELDS, name="synthetic"):
    case = SimpleNamespace(scene=SCENE, overrides=(), labels={}, group="")
    return SimpleNamespace(path=str(Path(SCENE).parent / f"{name}.yaml"), name=name, description="", cases=(case,),
                           axis_names=tuple(axis_names), metrics=tuple(metrics), want=(),
                           report={"kind": kind} if kind else {}, scheduler=None, workers=None, data={})


def outcome_of(rows, out_dir):
    return SimpleNamespace(out_dir=Path(out_dir), rows=rows, ran=len(rows), skipped=0, failed=0, seconds=1.0,
                           references={"abc": "DOP853"}, runs=[], cost_seconds=0.0)


# -- the report kinds, each with a full set of cases ------------------------------------------------
def designs_rows(designs, dts=DTS, scenes=("tiny",)):
    """designs: {name: {dt: record}} (a record per Δt; every scene gets the same). A design named
    symplectic_euler has no rules (the unranked baseline)."""
    out = []
    for d, per_dt in designs.items():
        for sc in scenes:
            for dt in dts:
                rec = per_dt.get(dt) if isinstance(per_dt, dict) and dt in per_dt else per_dt.get("any")
                out.append(row({"design": d}, dict(rec, dt=dt), scene=sc, rules=RULES.get(d)))
    return out


def full(kind):
    """(study, rows) of a kind with every kind of case in it."""
    if kind == "designs":
        rows = designs_rows({"paper": {"any": record("ok", 0.55, accuracy="poor", frozen=3)},
                             "gauss7": {"any": record("saturated", 0.044, saturated=0.13)},
                             "tri5": {"any": record("diverged", 0.01)},
                             "symplectic_euler": {"any": record("ok", 0.002, accuracy="accurate")}})
        return study("designs", ["design"]), rows
    if kind == "work_precision":
        rows = []
        for m, base in (("symplectic_euler", 1e-3), ("implicit_euler", 3e-3), ("forward_euler", 5e-4)):
            for dt in DTS:
                o = "diverged" if m == "forward_euler" and dt > 0.005 else "ok"
                rows.append(row({"method": m, "stepper.dt": dt},
                                record(o, error=dt * 10 * (2 if m == "implicit_euler" else 1), cost=base / dt, dt=dt)))
        return study("work_precision", ["method", "stepper.dt"]), rows
    if kind == "stability":
        rows = []
        for m in ("symplectic_euler", "implicit_euler"):
            for k in (100, 10000):
                for dt in DTS:
                    o = "diverged" if (m == "symplectic_euler" and k == 10000 and dt > 0.005) else "ok"
                    rows.append(row({"method": m, "k": k, "stepper.dt": dt}, record(o, dt=dt), group="map"))
            for c in ("baseline", "heavy"):
                for dt in DTS:
                    rows.append(row({"method": m, "case": c, "stepper.dt": dt},
                                    record("frozen" if c == "heavy" else "ok", dt=dt, frozen=9), group="extremes"))
        return study("stability", ["method", "k", "case", "stepper.dt"]), rows
    if kind == "dt_sweep":
        rows = [row({"stepper.method": m, "stepper.dt": dt}, record("ok", error=dt, cost=1e-3 / dt, dt=dt))
                for m in ("linear", "symplectic_euler") for dt in DTS]
        return study("table", ["stepper.method", "stepper.dt"]), rows
    if kind == "table":
        rows = [row({"forces.damping": d}, record("ok", error=0.01 * d)) for d in (1, 2, 3)]
        return study("table", ["forces.damping"]), rows
    raise KeyError(kind)


KINDS = ("designs", "work_precision", "stability", "dt_sweep", "table")


def _no_reference(r):
    return dict(r, error_rms=None, error_final=None, error_max=None, accuracy=None)


def _failed(r):
    keep = {k: r[k] for k in ("labels", "key", "scene", "group", "overrides", "method", "rules")}
    return dict(keep, outcome="failed", outcome_reason="an exception")


def _nan_costs(r):
    return dict(r, ms_per_step=math.nan, cpu_s_per_sim_s=math.nan, cost_s_per_sim_s=math.nan,
                cost_s_per_step=math.nan, cost_spread=math.nan)


SUBSETS = {
    "full": lambda rows: rows,
    "no_reference": lambda rows: [_no_reference(r) for r in rows],
    "all_failed": lambda rows: [_failed(r) for r in rows],
    "one_case": lambda rows: rows[:1],
    "nan_costs": lambda rows: [_nan_costs(r) for r in rows],
    "single_dt": lambda rows: [r for r in rows if r.get("dt", r["labels"].get("stepper.dt")) in (0.01, None)
                               and r["labels"].get("stepper.dt", 0.01) == 0.01],
    "no_reference_nan_costs": lambda rows: [_nan_costs(_no_reference(r)) for r in rows],
}


def render(kind, subset, out_dir):
    """Write the report of `kind` cut to `subset` into out_dir: (report.md text, files written)."""
    from fuzzycloth.study.report import write_report
    st, rows = full(kind)
    rows = SUBSETS[subset](rows)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    files = write_report(st, outcome_of(rows, out_dir), command=f"synthetic {kind} {subset}")
    return (Path(out_dir) / "report.md").read_text(encoding="utf-8"), files


def ranking_table(report: str) -> list:
    """[(rank, design)] of a designs report's ranking table (its first two columns)."""
    part = report.split("**Ranking rule**", 1)[1].split("\n|", 1)[1]
    lines = ("|" + part.split("\n\n", 1)[0]).splitlines()
    out = []
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if cells[0] in ("for scale",):
            continue
        out.append((cells[0], cells[1].strip("`")))
    return out


def images(report: str) -> list:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
