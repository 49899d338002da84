"""The long fuzz run: N mutated inputs per format, counted, every breaker kept.

    PYTHONPATH=. python -m tests.fuzz.long_run --inputs 10000 [--seed 1] [--memory-gb 3]

The kinds (--kinds, a comma list; default rules,scene,set): rules, scene (YAML trees and
texts, tests/fuzz/mutate.py), set (`--set` items), study and tune (the shipped study and
tuning files, with hostile values at their keys), fis, fll and fcl (tests/fuzz/foreign.py:
sections, statements and bytes of real files; `check`, then `rules convert` when accepted),
interrupted_tune (tests/fuzz/interrupt.py: a tiny `tune` stopped by SIGINT or SIGKILL at a
random moment, then resumed; about 45 s an input). --count is --inputs; --minutes stops each
kind after that long (the table says how many inputs were done). The last lines are a table
of counts per kind and class (ok, located = refused with located messages only, traceback,
hang, unlocated, wrote = a file written outside the output folder, memory, broken = an
interrupted tuning that did not resume into a complete, unrepeated, openable store):

    PYTHONPATH=. python -m tests.fuzz.long_run --kinds study,tune,fis,fll,fcl --minutes 5 --count 100000

Generated inputs (tests/fuzz/grammar.py writes rule files and scenes from scratch):

    PYTHONPATH=. python -m tests.fuzz.long_run --generated --rules 5000 --scenes 1000 \
        [--use-every 1] [--minutes 40]

counts, per generated format: inputs, accepted, rejected, tracebacks, hangs, unlocated
messages, accepted files a later command could not use (`rules show` / `rules curve`; `run`),
deviations of the evaluator above its claim (against a plain skfuzzy system from the same
numbers, at the universe bounds, breakpoints and random points; the claim is the evaluator's
claimed bound, `deviation.bound_rel`, and the worst ratio deviation / bound is printed too),
cache entries the evaluator wrote and then refused to load (`cache-rejected`), and `ok` run outcomes that
an energy criterion contradicts (the run ended with more energy than all it was ever given:
E - E0 - W > max(|E0|, |gravity|, |work|)). --use-every N uses only every Nth accepted rule
file in the later commands (they cost seconds each); --minutes stops a format early (the
counts say how many inputs were done). Breakers go to --save-to (default tests/fuzz/generated_breakers/<format>/).

Runs in-process (fast), with a per-input time bound (SIGALRM, FUZZ_TIME_BOUND seconds,
default 20) and this process's address space bounded by --memory-gb (resource.setrlimit),
so an input that would exhaust memory ends as a counted MemoryError. Prints, per format:
inputs, accepted, rejected, tracebacks, hangs, memory, unlocated messages, wrote-files.
Every input that broke the property is saved to tests/fuzz/corpus/<format>/ (replayed by
tests/fuzz/test_corpus.py).
"""
from __future__ import annotations

import argparse
import collections
import hashlib
import json
import random
import resource
import sys
import time
from pathlib import Path

from . import foreign
from .harness import check_overrides, check_text
from .mutate import Chooser, mutant, set_items

CORPUS = Path(__file__).resolve().parent / "corpus"
SUFFIX = {"set": ".json", "interrupted_tune": ".json", "fis": ".fis", "fll": ".fll", "fcl": ".fcl"}
CLASSES = ["ok", "located", "traceback", "hang", "unlocated", "wrote", "memory", "broken"]


def one_input(kind: str, c: Chooser):
    """(payload as saved, FuzzResult) of one input of `kind`."""
    if kind == "set":
        items = set_items(c)
        return json.dumps(items), check_overrides(items)
    if kind == "interrupted_tune":
        from .interrupt import draw, run_interrupted
        params = draw(c)
        return json.dumps(params), run_interrupted(params)
    if kind in ("fis", "fll", "fcl"):
        text = foreign.mutant("." + kind, c)
        return text, check_text("." + kind, text)
    text = mutant(kind, c)
    return text, check_text(kind, text)


def table(total: dict) -> str:
    """Counts per kind and class, as a Markdown table (`located`: the harness's `rejected`)."""
    rows = ["| kind | inputs | " + " | ".join(CLASSES) + " | seconds |", "|---" * (len(CLASSES) + 3) + "|"]
    for kind, t in total.items():
        t = dict(t, located=t.get("rejected", 0))
        rows.append(f"| {kind} | {t.get('inputs', 0)} | " + " | ".join(str(t.get(k, 0)) for k in CLASSES)
                    + f" | {t.get('seconds', 0)} |")
    return "\n".join(rows)


def save(kind: str, payload: str, outcome, root: Path | None = None) -> Path:
    d = (root or CORPUS) / kind
    d.mkdir(parents=True, exist_ok=True)
    h = hashlib.sha256(payload.encode("utf-8", "surrogatepass")).hexdigest()[:16]
    p = d / f"{h}{SUFFIX.get(kind, '.yaml')}"
    p.write_bytes(payload.encode("utf-8", "surrogatepass"))
    (d / f"{h}.why").write_text(f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-2000:]}", encoding="utf-8")
    return p


def generated(args) -> int:
    import os
    from .generated import judge_rules, judge_scene
    from .grammar import rule_file, scene
    os.environ.setdefault("FUZZYCLOTH_LIMIT_REFERENCE_SECONDS", "10")
    total = {}
    for kind, n in (("rules", args.rules), ("scenes", args.scenes)):
        rng = random.Random(f"{args.seed}-generated-{kind}")
        counts = collections.Counter()
        worst, worst_ratio = 0.0, 0.0
        t0 = time.time()
        accepted = 0
        for i in range(n):
            if args.minutes and time.time() - t0 > args.minutes * 60:
                counts["stopped_early"] = 1
                break
            c = Chooser(rng)
            if kind == "rules":
                text, model = rule_file(c)
                v = judge_rules(text, model, c, use=False)
                if v.check == "ok":
                    accepted += 1
                    if accepted % max(1, args.use_every) == 0:
                        v = judge_rules(text, model, c, differential=True)
                        counts["used"] += 1
                        worst = max(worst, v.deviation_excess)
                        worst_ratio = max(worst_ratio, v.deviation_ratio)
            else:
                text = scene(c)
                v = judge_scene(text)
                if v.outcome:
                    counts[f"outcome_{v.outcome}"] += 1
                    counts["ran"] += 1
                if v.energy_contradicted:
                    counts["ok_contradicted_by_energy"] += 1
            counts["inputs"] += 1
            counts[v.check] += 1
            for k, detail in v.problems:
                counts[k] += 1
                print(f"[{kind} #{i}] {k}: {detail[-400:]}", file=sys.stderr, flush=True)
            if v.problems and not args.no_save:
                from .harness import FuzzResult
                save(kind, text, root=Path(args.save_to), outcome=FuzzResult(",".join(sorted(v.kinds)), None, "",
                                                         "\n".join(d for _, d in v.problems)))
            if (i + 1) % 250 == 0:
                print(f"{kind}: {i + 1} inputs, {dict(counts)}, {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
        counts["seconds"] = round(time.time() - t0)
        if kind == "rules":
            counts["worst_deviation_above_claim"] = float(f"{worst:.3g}")
            counts["worst_deviation_over_claim_ratio"] = float(f"{worst_ratio:.3g}")   # <= 1: within the claim
        total[kind] = dict(counts)
        print(json.dumps({kind: total[kind]}), flush=True)
    print(json.dumps(total, indent=1))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generated", action="store_true", help="the grammar's rule files and scenes")
    ap.add_argument("--rules", type=int, default=5000)
    ap.add_argument("--scenes", type=int, default=1000)
    ap.add_argument("--use-every", type=int, default=1)
    ap.add_argument("--minutes", type=float, default=0.0, help="stop each kind after this long")
    ap.add_argument("--save-to", default=str(CORPUS.parent / "generated_breakers"),
                    help="folder for the generated inputs that broke a property (not replayed by test_corpus)")
    ap.add_argument("--inputs", "--count", type=int, default=10_000, help="inputs per kind")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kinds", default="rules,scene,set",
                    help="comma list of rules, scene, set, study, tune, fis, fll, fcl, interrupted_tune")
    ap.add_argument("--memory-gb", type=float, default=3.0)
    ap.add_argument("--no-save", action="store_true")
    args = ap.parse_args(argv)
    limit = int(args.memory_gb * 1024 ** 3)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    if args.generated:
        return generated(args)
    total = {}
    for kind in args.kinds.split(","):
        rng = random.Random(f"{args.seed}-{kind}")
        counts = collections.Counter()
        t0 = time.time()
        for n in range(args.inputs):
            if args.minutes and time.time() - t0 > args.minutes * 60:
                counts["stopped_early"] = 1
                break
            payload, outcome = one_input(kind, Chooser(rng))
            counts["inputs"] += 1
            counts[outcome.kind] += 1
            if not outcome.good:
                print(f"[{kind} #{n}] {outcome.kind}: {outcome.detail} {outcome.stderr.strip()[-300:]}",
                      file=sys.stderr, flush=True)
                if not args.no_save:
                    save(kind, payload, outcome)
            if (n + 1) % 500 == 0:
                print(f"{kind}: {n + 1} inputs, {dict(counts)}, {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
        counts["seconds"] = round(time.time() - t0)
        total[kind] = dict(counts)
        print(json.dumps({kind: total[kind]}), flush=True)
    print(json.dumps(total, indent=1))
    print(table(total))
    bad = sum(v for t in total.values() for k, v in t.items()
              if k not in ("inputs", "ok", "rejected", "seconds", "stopped_early"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
