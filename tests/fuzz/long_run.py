"""The long fuzz run (issue 9): N mutated inputs per format, counted, every breaker kept.

    PYTHONPATH=. python -m tests.fuzz.long_run --inputs 10000 [--seed 1] [--memory-gb 3]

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

from .harness import check_overrides, check_text
from .mutate import Chooser, mutant, set_items

CORPUS = Path(__file__).resolve().parent / "corpus"


def save(kind: str, payload: str, outcome) -> Path:
    d = CORPUS / kind
    d.mkdir(parents=True, exist_ok=True)
    h = hashlib.sha256(payload.encode("utf-8", "surrogatepass")).hexdigest()[:16]
    p = d / (f"{h}.yaml" if kind != "set" else f"{h}.json")
    p.write_bytes(payload.encode("utf-8", "surrogatepass"))
    (d / f"{h}.why").write_text(f"{outcome.kind}: {outcome.detail}\n{outcome.stderr[-2000:]}", encoding="utf-8")
    return p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--inputs", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kinds", default="rules,scene,set")
    ap.add_argument("--memory-gb", type=float, default=3.0)
    ap.add_argument("--no-save", action="store_true")
    args = ap.parse_args(argv)
    limit = int(args.memory_gb * 1024 ** 3)
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    total = {}
    for kind in args.kinds.split(","):
        rng = random.Random(f"{args.seed}-{kind}")
        counts = collections.Counter()
        t0 = time.time()
        for n in range(args.inputs):
            c = Chooser(rng)
            if kind == "set":
                items = set_items(c)
                outcome = check_overrides(items)
                payload = json.dumps(items)
            else:
                payload = mutant(kind, c)
                outcome = check_text(kind, payload)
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
    bad = sum(v for t in total.values() for k, v in t.items() if k not in ("inputs", "ok", "rejected", "seconds"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
