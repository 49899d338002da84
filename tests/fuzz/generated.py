"""Judging generated files (tests/fuzz/grammar.py): check, then the real later commands.

`judge_rules(text, model, c)` and `judge_scene(text)` return a `Verdict`: what `check` did (the
harness's FuzzResult kinds: ok, rejected, traceback, hang, unlocated, ...), and for a file `check`
accepted, whether the later commands (`rules show`, `rules curve`; `run`) could use it, the
largest evaluator deviation from a plain skfuzzy system over the claimed bound
(`deviation.bound_rel`), whether the evaluator refused a cache entry it wrote itself, and
(scenes) whether an `ok` run gained energy it was never given. All in-process (fast), each
command under a time bound (SIGALRM), stderr inspected for tracebacks and Python warnings.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import shutil
import tempfile
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .harness import LOCATED, _cli, check_text
from .mutate import ROOT

USE_BOUND = int(os.environ.get("FUZZ_USE_BOUND", "90"))   # seconds for one later command
REFERENCE_SECONDS = 10                                     # reference budget of a generated scene's run
DEVIATION_SLACK = 1e-9                                     # of the range, on top of the claim
CACHE_REJECTED = "evaluator cache entry"                   # the note of a refused entry ("... rejected (why)")


@dataclass
class Verdict:
    check: str                      # the check FuzzResult's kind
    problems: list = field(default_factory=list)   # (kind, detail): traceback, hang, unusable, deviation, ...
    deviation_excess: float = 0.0   # worst (|ev - skfuzzy| / range) - claimed bound (of the range), when > 0
    deviation_ratio: float = 0.0    # worst |ev - skfuzzy| / claimed bound (<= 1 when the claim holds)
    outcome: str = ""               # a scene's run outcome
    energy_contradicted: bool = False
    detail: str = ""

    @property
    def kinds(self) -> set:
        return {k for k, _ in self.problems}


def call(argv: list[str], cwd: Path, bound: int = USE_BOUND) -> tuple[int | None, str, str, str]:
    """fuzzycloth.cli.main(argv) in-process: (exit code, stdout, stderr, failure kind or '')."""
    code, out, e, kind = _cli(argv, cwd, bound, show_warnings=True)   # a warning shown to the user is a finding
    if not kind:
        if "Traceback" in e:
            kind = "traceback"
        elif code not in (0, 2):
            kind = "traceback"
        elif "Warning:" in e:
            kind = "warning"
        elif code == 2:
            lines = [ln for ln in e.replace("\r", "\n").splitlines() if ln.strip() and "%|" not in ln]
            kind = "refused" if lines and all(LOCATED.match(ln) for ln in lines) else "unlocated"
    return code, out, e, kind


def judge_rules(text: str, model: dict | None, c=None, differential: bool = True, use: bool = True) -> Verdict:
    o = check_text("rules", text)
    v = Verdict(o.kind, detail=o.detail)
    if not o.good:
        v.problems.append((o.kind, f"check: {o.detail} {o.stderr[-500:]}"))
        return v
    if o.kind != "ok" or not use:
        return v
    with tempfile.TemporaryDirectory(prefix="fuzz-use-") as tmp:
        tmp = Path(tmp)
        path = tmp / "generated.yaml"
        path.write_text(text, encoding="utf-8")
        for argv in (["rules", "show", "--quiet", str(path)],
                     ["rules", "curve", "--quiet", "--points", "11", str(path)]):
            code, out, err, kind = call(argv, tmp)
            if kind or code != 0:
                v.problems.append((f"unusable-{kind or code}", f"{' '.join(argv[:2])}: {err[-800:]}"))
                return v
            if CACHE_REJECTED in err:   # the evaluator refused an entry it wrote itself (show builds it)
                v.problems.append(("cache-rejected", f"{' '.join(argv[:2])}: {err[-800:]}"))
        if differential and model is not None:
            err = io.StringIO()
            try:
                with contextlib.redirect_stderr(err):
                    v.deviation_excess, v.deviation_ratio = differential_excess(path, model, c)
            except Exception:  # noqa: BLE001
                v.problems.append(("differential-error", traceback.format_exc()[-800:]))
                return v
            if CACHE_REJECTED in err.getvalue():
                v.problems.append(("cache-rejected", f"differential: {err.getvalue()[-800:]}"))
            if v.deviation_excess > DEVIATION_SLACK:
                v.problems.append(("deviation", f"{v.deviation_excess:.3g} of the range above the claim"))
    return v


def differential_excess(path: Path, model: dict, c) -> tuple[float, float]:
    """(max over outputs and probe points of |evaluator - plain skfuzzy| / range - the claimed
    bound / range, max of |evaluator - plain skfuzzy| / the claimed bound).

    The claim is `deviation.bound` (what `rules show` prints as the claimed bound), not
    `deviation.max_rel`: that is the largest deviation the evaluator found at its own probe
    points, a sample maximum, which any point between them may exceed (a table's
    interpolation error is continuous between nodes; x0 = -35.074 in generated_breakers/
    rules/claim_excess_parked_narrow_bell.yaml exceeds it by 1.39e-8 of the range, and is 0.51
    of the bound)."""
    from skfuzzy import control as ctrl

    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules

    from .grammar import plain_skfuzzy, probe_points
    from fuzzycloth.fuzzy.inference import Prepared
    spec = load_rules(path)
    ev = Evaluator(spec)
    points = probe_points(model, c)
    prep = Prepared(spec)
    worst, ratio = -np.inf, 0.0
    for o in spec.outputs:
        system = plain_skfuzzy(model, o.name)
        lo, hi = o.universe
        claim = ev.deviation.bound_rel[o.name]
        for x in points:
            # where no rule of o fires, fuzzycloth's output is no_fire by definition, while
            # skfuzzy's mom/som/lom return a universe point of the all-zero set: not compared
            clipped = {v.name: np.clip(np.asarray([x[v.name]]), *v.universe) for v in spec.inputs}
            if not bool(prep.fired(prep.activations(clipped), o.name)[0]):
                continue
            sim = ctrl.ControlSystemSimulation(system, cache=False)
            try:
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    warnings.simplefilter("ignore")
                    for name, value in x.items():
                        if any(a.label == name for a in system.antecedents):
                            sim.input[name] = value
                    sim.compute()
                    ref = float(sim.output[o.name])
            except (ValueError, KeyError, AssertionError):
                continue   # no rule fires there: skfuzzy has no value (fuzzycloth gives no_fire)
            got = float(np.asarray(ev(**{k: np.asarray([val]) for k, val in x.items()})[o.name]).ravel()[0])
            worst = max(worst, abs(got - ref) / (hi - lo) - claim)
            ratio = max(ratio, abs(got - ref) / (hi - lo) / claim)
    return max(worst, 0.0), ratio


def _energy_gain(folder: Path) -> tuple[float, float]:
    """(final energy balance E - E0 - W, the run's energy scale) from energy.csv."""
    rows = list(csv.DictReader(open(folder / "energy.csv", encoding="utf-8")))
    if not rows:
        return 0.0, 1.0
    first, last = rows[0], rows[-1]

    def f(r, k):
        try:
            return float(r.get(k) or 0.0)
        except ValueError:
            return 0.0
    scale = abs(f(first, "kinetic") + f(first, "spring") + f(first, "gravity"))
    scale = max([scale] + [abs(f(r, "gravity")) + abs(f(r, "work_wind")) + abs(f(r, "work_drag"))
                           + abs(f(r, "work_spring_damping")) for r in rows]) + 1e-12
    return f(last, "balance"), scale


def judge_scene(text: str, use: bool = True) -> Verdict:
    o = check_text("scene", text)
    v = Verdict(o.kind, detail=o.detail)
    if not o.good:
        v.problems.append((o.kind, f"check: {o.detail} {o.stderr[-500:]}"))
        return v
    if o.kind != "ok" or not use:
        return v
    with tempfile.TemporaryDirectory(prefix="fuzz-run-") as tmp:
        tmp = Path(tmp)
        (tmp / "rules").mkdir()
        shutil.copy(ROOT / "rules" / "paper.yaml", tmp / "rules" / "paper.yaml")
        (tmp / "configs").mkdir()
        path = tmp / "configs" / "generated.yaml"
        path.write_text(text, encoding="utf-8")
        # a generated stiff scene may ask for a long reference: the budget is cut to
        # REFERENCE_SECONDS (the fallback then does the work), for this call only
        env = "FUZZYCLOTH_LIMIT_REFERENCE_SECONDS"
        old = os.environ.get(env)
        os.environ.setdefault(env, str(REFERENCE_SECONDS))
        try:
            code, out, err, kind = call(["run", str(path), "-o", str(tmp / "out"), "--quiet"], tmp)
        finally:
            if old is None:
                os.environ.pop(env, None)
        if kind or code != 0:
            v.problems.append((f"unusable-{kind or code}", f"run: {err[-800:]}"))
            return v
        try:
            summary = json.loads((tmp / "out" / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            v.problems.append(("unusable-summary", str(e)))
            return v
        v.outcome = str(summary.get("outcome"))
        if v.outcome == "ok" and (tmp / "out" / "energy.csv").exists():
            gain, scale = _energy_gain(tmp / "out")
            v.energy_contradicted = gain > scale   # gained more than all the energy it was ever given
    return v
