"""The one ranking rule: how compare, a study's designs ranking, the work-precision front and
tables, tune's default objective and `paper` order runs, and what each reader is told about it.

* **Out**: a run whose dynamics cannot be used (diverged, unstable, failed) is not ranked.
* **With a solved reference** (the runs have an rms error against it): the rest are ordered by
  their error (the geometric mean over the scenes of `error_rms`), then by cost. Errors equal to
  ERROR_SAME_REL and costs within their measured spread are a tie, named as one. A degraded
  outcome (frozen, saturated, wrong_speed) does not rank a run below a less accurate one: it is
  shown as a flag with its measured share beside the error, judged by its effect where the run
  measured it (the error of the saturated or frozen nodes against the rest's). A run is on the
  Pareto front when no other ranked run is both cheaper and more accurate beyond that noise.
* **With no reference**: the order is by outcome only (ok, then wrong_speed, saturated, frozen),
  runs of the same outcome tied, and the order says nothing of accuracy.

`passes` is the strictness a user sets (`run --strict`, `--min-accuracy` of study, compare and
sweep): the outcome is ok and, where a reference is solved, the accuracy class is at least the
given one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..scene import outcome as O
from ..scene.outcome import ACCURACY_NAMES, DEFAULT_MIN_ACCURACY, accuracy_at_least, accuracy_bound, passes  # noqa: F401

UNUSABLE = ("diverged", "unstable", "failed")
DEGRADED = ("frozen", "saturated", "wrong_speed")
#: the order of the usable outcomes where no reference is solved (and the order of the flags)
OUTCOME_ORDER = ("ok", "wrong_speed", "saturated", "frozen")
ERROR_SAME_REL = 1e-6    # errors equal to 6 digits: the same arithmetic (linear vs symplectic Euler: 3e-9)
#: a degraded share "cost accuracy" when its nodes' rms error is more than this many times the rest's
EFFECT_RATIO = 2.0


def pass_count(rows, min_accuracy=None) -> tuple[int, str]:
    """How many rows pass (outcome ok and, where a reference is solved, accuracy at least
    `min_accuracy`, default fair), and the class that was asked for."""
    least = min_accuracy or DEFAULT_MIN_ACCURACY
    return sum(passes(r, least)[0] for r in rows), least


def rule_text() -> str:
    """The rule in one paragraph, for reports and the README."""
    return ("Diverged, unstable and failed runs are not ranked. With a solved reference, the rest are ordered by "
            "their rms error against it (the geometric mean over the scenes), then by cost; errors equal to 6 "
            "digits with costs within their measured spread are a tie. A frozen, saturated or wrong-speed outcome "
            "is a flag with its measured share beside the error, not a rank above it. With no reference the "
            "order is by outcome only (ok, wrong_speed, saturated, frozen) and says nothing of accuracy.")


# -- one run -------------------------------------------------------------------------------------
def outcome_of(r) -> str:
    o = (r or {}).get("outcome") or "failed"
    return getattr(o, "value", o)


def usable(r) -> bool:
    return outcome_of(r) not in UNUSABLE


def finite_value(r, key: str):
    """A record's value as a finite float, or None (missing, null, not a number, NaN or infinite)."""
    v = (r or {}).get(key)
    if isinstance(v, bool) or v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def error_of(r):
    """The run's rms error against the reference as a finite float >= 0, else None."""
    v = finite_value(r, "error_rms")
    return v if v is not None and v >= 0 else None


def cost_of(r):
    """A run's cost per simulated second: timed alone in the study's quiet pass when it was (the
    fastest of repeated timings), else as measured during the run; None when not finite."""
    for key in ("cost_s_per_sim_s", "cpu_s_per_sim_s"):
        v = (r or {}).get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0:
            return float(v)
    return None


def counts_by_value(r) -> bool:
    """Whether an objective counts this run by its measured value (else by the penalty): a usable
    run with an error against a solved reference, or an ok one. A degraded run with no reference
    has nothing that speaks for its accuracy."""
    return usable(r) and (outcome_of(r) == "ok" or error_of(r) is not None)


def _effect(r, part: str) -> str:
    """What a degraded share cost in accuracy, from the error of its nodes against the rest's."""
    e_in, e_out = (r or {}).get(f"error_rms_{part}"), (r or {}).get(f"error_rms_not_{part}")
    if not isinstance(e_in, (int, float)) or not isinstance(e_out, (int, float)):
        return ""
    if e_out <= 0:
        ratio = math.inf if e_in > 0 else 1.0
    else:
        ratio = e_in / e_out
    verdict = (f"cost accuracy (over {EFFECT_RATIO:g}x the rest's)" if ratio > EFFECT_RATIO
               else f"no clear accuracy cost (within {EFFECT_RATIO:g}x of the rest's)")
    return f"; its nodes' rms error {e_in:.2g} against {e_out:.2g} for the rest: {verdict}"


def flags(r) -> list:
    """The degraded shares of a usable run, each with its measured share (and its effect on the
    error where measured): the outcome found, and a frozen share below the threshold."""
    out = []
    o = outcome_of(r)
    reason = (r or {}).get("outcome_reason") or ""
    also = reason.split("; also ", 1)[1] if "; also " in reason else ""
    found = {o} | {w.strip() for w in also.split(",") if w.strip()}
    sat = (r or {}).get("saturated_share")
    if "saturated" in found or (isinstance(sat, (int, float)) and sat >= O.SATURATED_SHARE):
        out.append(f"saturated {100 * (sat or 0):.0f} %" + _effect(r, "saturated"))
    n, f = (r or {}).get("frozen_components"), (r or {}).get("free_components")
    if n and f:
        share = n / f
        below = "" if ("frozen" in found or share >= O.FROZEN_SHARE) else \
            f" (below the {100 * O.FROZEN_SHARE:g} % threshold)"
        out.append(f"frozen {100 * share:.1f} %{below}" + _effect(r, "frozen"))
    if "wrong_speed" in found:
        s = (r or {}).get("speed_factor") or (r or {}).get("time_scale")
        out.append(f"wrong speed {s:.2g}x" if isinstance(s, (int, float)) else "wrong speed")
    return out


# -- a candidate: a design (or a stepper) judged on its runs -------------------------------------------
@dataclass
class Candidate:
    name: str
    rows: list                      # the runs it is judged on (one per scene)
    outcome: str = "ok"             # the worst outcome over them
    error: float | None = None      # geometric mean of the runs' rms errors (None: not measured)
    cost: float | None = None       # median cost per simulated second
    cost_spread: float = 0.0        # the largest measured relative spread of that cost
    flags: list = field(default_factory=list)
    front: bool = False             # on the Pareto front of the ranked candidates

    @property
    def accuracy(self):
        accs = [getattr(r.get("accuracy"), "value", r.get("accuracy")) for r in self.rows if r.get("accuracy")]
        accs = [a for a in accs if a in ACCURACY_NAMES]
        return max(accs, key=ACCURACY_NAMES.index) if accs else None


_WORST = {o: i for i, o in enumerate(OUTCOME_ORDER + UNUSABLE)}


def candidate(name, rows) -> Candidate:
    """A candidate from its runs: worst outcome, geo-mean error (None unless every usable run has
    one), median cost, and the flags of every run."""
    rows = [r for r in rows if r is not None]
    if not rows:
        return Candidate(name, [], "failed")
    worst = max((outcome_of(r) for r in rows), key=lambda o: _WORST.get(o, len(_WORST)))
    errs = [error_of(r) for r in rows]
    err = None
    if all(e is not None for e in errs):
        err = float(math.exp(sum(math.log(max(e, 1e-300)) for e in errs) / len(errs)))
    costs = sorted(c for c in (cost_of(r) for r in rows) if c is not None)
    cost = None
    if len(costs) == len(rows):
        m = len(costs) // 2
        cost = costs[m] if len(costs) % 2 else 0.5 * (costs[m - 1] + costs[m])
    spreads = [s for s in ((r.get("cost_spread")) for r in rows) if isinstance(s, (int, float)) and math.isfinite(s)]
    fl = []
    for r in rows:
        fl += [f for f in flags(r) if f not in fl]
    return Candidate(name, rows, worst, err, cost, max(spreads) if spreads else 0.0, fl)


def same_cost(a: float, b: float, noise: float) -> bool:
    """Costs within the measured relative noise of each other count as equal."""
    return abs(a - b) <= noise * min(a, b)


def same_error(a: float, b: float) -> bool:
    return abs(a - b) <= ERROR_SAME_REL * min(a, b)


def pareto(points, noise=None):
    """Indices of the points (cost, error) no other point dominates. `noise`: per point, the relative
    spread of its measured cost; two costs within the larger of their spreads are equal, as are
    errors within ERROR_SAME_REL. A point dominates another when it is no costlier and no less
    accurate, and better in one of the two beyond that noise: points equal within the noise all
    stay on the front, so the front never chooses between them on timing noise."""
    noise = list(noise) if noise is not None else [0.0] * len(points)
    front = []
    for i, (ci, ei) in enumerate(points):
        dominated = False
        for j, (cj, ej) in enumerate(points):
            if j == i:
                continue
            tol = max(noise[i], noise[j])
            cost_eq, err_eq = same_cost(ci, cj, tol), same_error(ei, ej)
            no_worse = (cost_eq or cj < ci) and (err_eq or ej < ei)
            if no_worse and not (cost_eq and err_eq):
                dominated = True
                break
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: (points[i][0], points[i][1]))


@dataclass
class Ranking:
    by_error: bool                  # ordered by error against a solved reference (else by outcome only)
    tiers: list                     # [[Candidate, ...], ...]: best first; a tier of several is a tie
    out: list                       # unusable candidates, not ranked
    unmeasured: list = field(default_factory=list)   # usable, but no error where the others have one

    @property
    def order(self) -> list:
        return [c.name for t in self.tiers for c in t]

    def place(self) -> dict:
        """name -> rank (tied candidates share one)."""
        out, k = {}, 1
        for t in self.tiers:
            for c in t:
                out[c.name] = k
            k += len(t)
        return out

    def basis(self) -> str:
        """What the order is by, in a sentence a report prints beside the ranking."""
        if self.by_error:
            return ("Ordered by rms error against the reference, then by cost; a degraded outcome is a flag beside "
                    "the error, not a rank.")
        return ("No reference was solved: the order is by outcome only (ok, wrong_speed, saturated, frozen) and "
                "cannot speak for accuracy.")


def rank(candidates) -> Ranking:
    """The ranking rule (module docstring) over candidates, in the order given (which breaks no tie:
    tied candidates are listed in it)."""
    cands = list(candidates)
    out = [c for c in cands if c.outcome in UNUSABLE or c.outcome not in _WORST]
    rest = [c for c in cands if c not in out]
    measured = [c for c in rest if c.error is not None]
    if measured:
        unmeasured = [c for c in rest if c.error is None]
        with_cost = all(c.cost is not None for c in measured)
        if with_cost:
            pts = [(c.cost, c.error) for c in measured]
            for i in pareto(pts, [c.cost_spread for c in measured]):
                measured[i].front = True
        key = (lambda c: (c.error, c.cost)) if with_cost else (lambda c: (c.error, 0.0))
        ordered = sorted(measured, key=key)
        tiers = []
        for c in ordered:
            if tiers:
                p = tiers[-1][0]
                tied = same_error(c.error, p.error) and (
                    not with_cost or same_cost(c.cost, p.cost, max(c.cost_spread, p.cost_spread)))
                if tied:
                    tiers[-1].append(c)
                    continue
            tiers.append([c])
        tiers += _by_outcome(unmeasured)
        return Ranking(True, tiers, out, unmeasured)
    return Ranking(False, _by_outcome(rest), out)


def _by_outcome(cands) -> list:
    tiers = []
    for o in OUTCOME_ORDER:
        t = [c for c in cands if c.outcome == o]
        if t:
            tiers.append(t)
    return tiers


def describe(c: Candidate) -> str:
    """'rms error 0.044 (fair); saturated 13 % ...' for a sentence."""
    parts = []
    if c.error is not None:
        acc = c.accuracy
        parts.append(f"rms error {c.error:.3g}" + (f" ({acc})" if acc else ""))
    parts.append(f"outcome {c.outcome}")
    if c.flags:
        parts.append("; ".join(c.flags))
    return ", ".join(parts)


def why_first(ranking: Ranking) -> str:
    """Why the first ranks first, by the same rule."""
    if not ranking.tiers:
        if ranking.out:
            return ("**No design is ranked**: every one " + ", ".join(f"`{c.name}` ({c.outcome})" for c in ranking.out)
                    + " has dynamics that cannot be used.")
        return ""
    top = ranking.tiers[0]
    first = top[0]
    if len(top) > 1:
        names = " = ".join(f"`{c.name}`" for c in top)
        if ranking.by_error:
            text = [f"**{names} tie for first.** Their rms errors are the same to 6 digits ({first.error:.6g})"
                    + (" and their costs lie within their measured spread" if first.cost is not None else "")
                    + "; tied designs are listed in the order given."]
        else:
            text = [f"**{names} tie for first.** {ranking.basis()} All are {first.outcome}."]
        return " ".join(text + _flag_sentences(top))
    text = [f"**Why `{first.name}` ranks first.**"]
    nxt = ranking.tiers[1][0] if len(ranking.tiers) > 1 else None
    if ranking.by_error:
        if nxt is None:
            text.append(f"It is the only ranked design ({describe(first)}).")
        elif nxt.error is None:
            text.append(f"It has an rms error against the reference ({describe(first)}); `{nxt.name}` has none.")
        elif same_error(first.error, nxt.error):
            text.append(f"Its rms error equals that of the next, `{nxt.name}`, to 6 digits ({first.error:.6g}), and it "
                        f"is cheaper beyond the measured spread ({first.cost:.3g} against {nxt.cost:.3g} s per "
                        "simulated second).")
        else:
            ratio = nxt.error / first.error if first.error > 0 else math.inf
            text.append(f"Its rms error against the reference is the smallest: {first.error:.3g}, against "
                        f"{nxt.error:.3g} for the next, `{nxt.name}` ({ratio:.2g}x).")
        text += _flag_sentences([first] + ([nxt] if nxt is not None else []))
        worse_outcome = [c for t in ranking.tiers[1:] for c in t
                         if c.error is not None and _WORST[c.outcome] < _WORST[first.outcome]]
        if worse_outcome:
            text.append("It ranks above " + ", ".join(f"`{c.name}` ({c.outcome})" for c in worse_outcome)
                        + f" although its own outcome is {first.outcome}: the error, not the outcome, sets the order.")
    else:
        text.append(ranking.basis())
        text.append(f"Its outcome is {first.outcome}" + (f", better than the next, `{nxt.name}`, which is "
                                                          f"{nxt.outcome}" if nxt is not None else "") + ".")
        text += _flag_sentences([c for c in (first, nxt) if c is not None])
    if ranking.out:
        text.append("Not ranked (dynamics that cannot be used): "
                    + ", ".join(f"`{c.name}` ({c.outcome})" for c in ranking.out) + ".")
    return " ".join(text)


def _flag_sentences(cands) -> list:
    return [f"`{c.name}` is flagged: " + "; ".join(c.flags) + "." for c in cands if c.flags]
