"""Real rule files from the field: which import, which are refused (and for what), and how far
fuzzycloth's outputs are from the ones their own engine published.

    PYTHONPATH=. python tests/interop/survey.py          # prints the table and the counts

Files: the .fis / .fcl files in tests/interop/data/ and every .fll that ships with pyfuzzylite
(fuzzylite/examples/), compared with the .fld outputs shipped beside them.
"""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from fuzzycloth.errors import InputError  # noqa: E402

# the committed files and the published outputs of the same system (pyfuzzylite's examples)
PUBLISHED = {"tipper": "mamdani/matlab/tipper.fld", "mam21": "mamdani/matlab/mam21.fld",
             "shower": "mamdani/matlab/shower.fld", "tipper1": "mamdani/matlab/tipper1.fld",
             "SimpleDimmer": "mamdani/simple_dimmer.fld", "tank": "mamdani/matlab/tank.fld"}
# Both engines sample the output universe in steps of range / 1000 (fuzzylite: resolution 1000,
# midpoint rule; fuzzycloth: 1001 points, skfuzzy's centroid of the piecewise-linear set): we
# state one such step as the bound of their difference, relative to the output's range.
BOUND_REL = 1e-3


@dataclass
class Outcome:
    fmt: str
    name: str
    status: str            # imported | refused
    detail: str = ""       # the refusal message, or the comparison
    max_rel: float | None = None
    nan_mismatch: int = 0
    with_default: str = ""      # for a file refused for NaN where no rule fires: the same with a default
    with_default_rel: float | None = None
    exact_rel: float | None = None   # max_rel with the input terms' exact memberships (not skfuzzy's sampled)
    sampling_rel: float | None = None   # what the evaluator states sampling the input terms costs (of range)


def examples_root():
    try:
        import fuzzylite
    except ImportError:
        return None
    p = Path(fuzzylite.__file__).parent / "examples"
    return p if p.is_dir() else None


def files():
    """(format, path, published .fld or None) of every real file tried."""
    root = examples_root()
    out = []
    for p in sorted((HERE / "data").rglob("*")):
        if p.suffix in (".fis", ".fcl") and p.parent.name != "real":   # data/real: test_real_corpus.py
            fld = root / PUBLISHED[p.stem] if root and p.stem in PUBLISHED and p.parent.name == "fuzzylite" else None
            out.append((p.suffix[1:], p, fld))
    if root:
        for p in sorted(root.rglob("*.fll")):
            fld = p.with_suffix(".fld")
            out.append(("fll", p, fld if fld.exists() else None))
    return out


def construct(message: str) -> str:
    """The refused construct, for the counts."""
    for pattern, name in [(r"Takagi-Sugeno|Tsukamoto|singleton", "Takagi-Sugeno/Tsukamoto output"),
                          (r"product (implication|activation)", "product implication"),
                          (r"aggregation|AggMethod|ACCU", "aggregation other than max"),
                          (r"no rule for output", "default NaN where no rule fires"),
                          (r"the term (\w+) has no", None), (r"points are not a triangle", "general Discrete term"),
                          (r"OrMethod|disjunction|AndMethod|conjunction", "norm without skfuzzy equivalent"),
                          (r"is an output; a condition can only name inputs", "an output in a condition (chained)"),
                          (r"RuleBlock", "several rule blocks"), (r"lock-previous", "lock-previous"),
                          (r"lies outside the universe", "term centre outside the range"),
                          (r"duplicate term", "duplicate term names"), (r"must not be empty", "input without terms"),
                          (r"the hedge", "hedge"), (r"Function", "Function term")]:
        m = re.search(pattern, message)
        if m:
            return name or f"{m.group(1)} term"
    return message.split(": ", 1)[-1][:60]


def survey() -> list[Outcome]:
    from fuzzycloth.fuzzy.formats.evaldata import evaluate_file
    from fuzzycloth.fuzzy.rulefile import check_rules
    root = examples_root()
    results = []
    for fmt, path, fld in files():
        name = str(path.relative_to(root)) if root and root in path.parents else str(path.relative_to(HERE))
        try:
            report = check_rules(path)
        except InputError as e:
            out = Outcome(fmt, name, "refused", str(e.problems[0]))
            if "no rule for output" in out.detail and fld is not None and fmt == "fll":
                out.with_default, out.with_default_rel = _with_default(path, fld)
            results.append(out)
            continue
        if fld is None:
            results.append(Outcome(fmt, name, "imported", "no published outputs"))
            continue
        from fuzzycloth.fuzzy.evaluator import Evaluator
        ev = Evaluator(report.spec)
        locked = any(o.lock_previous for o in report.spec.outputs)     # rows in order: rules eval's own evaluator
        cmp = evaluate_file(report.spec, fld, outside="clip", evaluator=None if locked else ev)
        if ev.pointwise:     # Sugeno, Tsukamoto, other operators: already the exact memberships
            exact = cmp
        else:
            exact = evaluate_file(report.spec, fld, outside="clip", evaluator=ExactInputsEvaluator(report.spec))
        results.append(Outcome(fmt, name, "imported", cmp.describe(), max(cmp.max_rel.values()),
                               sum(cmp.nan_mismatch.values()), exact_rel=max(exact.max_rel.values()),
                               sampling_rel=max(ev.deviation.sampling_rel.values(), default=0.0)))
    return results


class ExactInputsEvaluator:
    """The rule file evaluated with its input terms' exact memberships at the input (the output
    side as skfuzzy's): what fuzzycloth's evaluator gives less the cost of sampling the input
    terms on the universe, which its deviation states (Deviation.sampling_rel)."""

    def __init__(self, spec):
        from fuzzycloth.fuzzy.probes import ExactInputs
        self.spec, self.prep = spec, ExactInputs(spec)

    def out_of_range(self, name):
        return "clip"

    def evaluate(self, x):
        import numpy as np
        from fuzzycloth.fuzzy.probes import outputs_of
        flat = {v.name: np.clip(np.asarray(x[v.name], dtype=float).ravel(), *v.universe) for v in self.spec.inputs}
        return outputs_of(self.prep, flat)


def _with_default(path: Path, fld: Path):
    """The file with each output's `default: nan` replaced by the middle of its range, compared
    with the published outputs where fuzzylite gives a number (it gives NaN where no rule fires):
    this checks the term mapping of files refused only for that NaN."""
    from fuzzycloth.fuzzy.rulefile import check_foreign
    from fuzzycloth.fuzzy.formats.evaldata import evaluate_file
    text = path.read_text()
    out, lo_hi = [], None
    for line in text.split("\n"):
        m = re.match(r"\s*range:\s*(\S+)\s+(\S+)", line)
        if m:
            lo_hi = (float(m.group(1)), float(m.group(2)))
        if re.match(r"\s*default:\s*nan", line) and lo_hi:
            line = f"  default: {0.5 * sum(lo_hi)!r}"
        out.append(line)
    try:
        report = check_foreign(path, "\n".join(out))
    except InputError as e:
        return f"still refused: {e.problems[0].message[:80]}", None
    cmp = evaluate_file(report.spec, fld, outside="clip")
    return cmp.describe(), max(cmp.max_rel.values())


def matching(results) -> list:
    """The files that import and match their published outputs within BOUND_REL of the range (with
    the input terms' exact memberships, as fuzzylite evaluates them), NaN on the same rows."""
    return [r for r in results if r.status == "imported" and r.exact_rel is not None and r.exact_rel <= BOUND_REL
            and r.nan_mismatch == 0]


def summary(results) -> str:
    imported = [r for r in results if r.status == "imported"]
    published = [r for r in imported if r.max_rel is not None]
    lines = [f"{len(imported)} of {len(results)} files import; {len(matching(results))} of the {len(published)} of "
             f"those with published outputs match them within {BOUND_REL:g} of the range (exact memberships)"]
    for fmt in ("fis", "fll", "fcl"):
        mine = [r for r in results if r.fmt == fmt]
        imported = [r for r in mine if r.status == "imported"]
        refused = [r for r in mine if r.status == "refused"]
        devs = [r.max_rel for r in imported if r.max_rel is not None]
        exact = [r.exact_rel for r in imported if r.exact_rel is not None]
        why: dict = {}
        for r in refused:
            c = construct(r.detail)
            why[c] = why.get(c, 0) + 1
        lines.append(f"{fmt}: {len(mine)} tried, {len(imported)} imported ({len(devs)} with published outputs, "
                     f"largest deviation {max(devs):.3g} of the output range)" if devs else
                     f"{fmt}: {len(mine)} tried, {len(imported)} imported")
        if exact:
            lines.append(f"     with the input terms' exact memberships (not skfuzzy's sampled ones): largest deviation "
                         f"{max(exact):.3g}")
        lines.append(f"     {len(refused)} refused" + (": " if refused else "")
                     + ", ".join(f"{k} ({v})" for k, v in sorted(why.items())))
        retried = [r for r in refused if r.with_default_rel is not None]
        if retried:
            lines.append(f"     of those refused for NaN where no rule fires, {len(retried)} imported once given a "
                         f"default; largest deviation there {max(r.with_default_rel for r in retried):.3g} of the "
                         "range (rows where fuzzylite gives a number)")
    return "\n".join(lines)


if __name__ == "__main__":
    res = survey()
    for r in res:
        print(f"{r.fmt:4} {r.status:9} {r.name:50} {r.detail[:160]}")
        if r.with_default:
            print(f"{'':15}with a default: {r.with_default[:160]}")
    print()
    print(summary(res))
