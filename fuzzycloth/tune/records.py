"""The one place where tuning reads a case's record (what the study store holds for a case).

A stored record is the flat dict of `fuzzycloth.scene.record.RunRecord.as_dict()`: an outcome
string and metric keys (error_rms, ms_per_step, ...); only this module changes if they do.
"""
from __future__ import annotations

import numpy as np

OK = "ok"


def as_dict(rec) -> dict:
    return rec.as_dict() if hasattr(rec, "as_dict") else dict(rec)


def outcome(rec) -> str:
    o = as_dict(rec).get("outcome", "failed")
    return getattr(o, "value", o)       # an enum member or its string


def accuracy(rec) -> str | None:
    """The accuracy class beside the outcome (accurate / fair / poor / wrong), when a reference was solved."""
    a = as_dict(rec).get("accuracy")
    return getattr(a, "value", a) if a else None


def is_ok(rec) -> bool:
    return outcome(rec) == OK


def value(rec, metric: str) -> float | None:
    """The metric of a case as a finite float, or None (missing, null, NaN or infinite)."""
    from ..study.ranking import finite_value
    return finite_value(as_dict(rec), metric)


def by_value(rec) -> bool:
    """Whether an objective counts the case by its value, by the ranking rule
    (fuzzycloth.study.ranking): a usable case (not diverged, unstable or failed) that is ok or has
    an error against a solved reference; a frozen, saturated or wrong-speed case with a reference
    counts by its value, as the rankings order it."""
    from ..study.ranking import counts_by_value
    return counts_by_value(as_dict(rec))


def penalised(recs) -> int:
    """The cases an objective counts as the penalty (and a constraint counts against a trial)."""
    return sum(not by_value(r) for r in recs)


def aggregate(recs, objective, penalty: float) -> float:
    """One number for a trial's cases. For gmean/mean/median/max/min a case the ranking rule does
    not count by its value (`by_value`), or with no finite value, counts as `penalty`; max_ok is
    the largest value among ok cases (0 if none is ok); share_ok the share of ok cases."""
    agg, metric = objective.aggregate, objective.metric
    if agg == "share_ok":
        return float(np.mean([is_ok(r) for r in recs])) if recs else 0.0
    if agg == "max_ok":
        ok = [value(r, metric) for r in recs if is_ok(r) and value(r, metric) is not None]
        return float(max(ok)) if ok else 0.0
    vals = []
    for r in recs:
        v = value(r, metric)
        vals.append(v if by_value(r) and v is not None else penalty)
    if not vals:
        return penalty
    a = np.asarray(vals, dtype=float)
    if agg == "gmean":
        return float(np.exp(np.mean(np.log(np.maximum(a, 1e-300)))))
    return float({"mean": np.mean, "median": np.median, "max": np.max, "min": np.min}[agg](a))


def counts(recs) -> dict:
    out = {}
    for r in recs:
        out[outcome(r)] = out.get(outcome(r), 0) + 1
    return dict(sorted(out.items()))
