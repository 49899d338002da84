"""Rule files: load, check the form (schema), then the meaning, and build a FuzzySystemSpec.

Stage one is `schema.check_form(doc, "rules-1")`. Stage two, here: universes and
resolutions, membership parameters (count, order, centre in the universe, visible on the
grid), duplicate labels, rule conditions that parse and name existing inputs and terms,
conclusions that name outputs, unused terms and inputs, and coverage: where in the input
space no rule fires. A gap is an error unless the output declares `no_fire`.
"""
from __future__ import annotations

import bisect
import hashlib
import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, Location, Problem, ProblemList, one_of, suggest
from ..schema import check_form, require_kind
from ..yamlsource import Document, load_document
from .expressions import KEYWORDS, ParseError, parse_condition, parse_consequents
from .membership import SHAPES, family_terms
from .spec import FuzzySystemSpec, Is, Rule, Term, Variable, atoms

DEFAULT_POINTS = 1001
FORMAT = "fuzzycloth/rules"


@dataclass(frozen=True)
class Gap:
    """A region of the input space where no rule of `output` fires."""
    output: str
    intervals: dict        # input name -> (low, high) bounding the gap region
    points: int            # grid points inside it
    example: dict          # one input vector inside it

    def describe(self) -> str:
        parts = []
        for name, (lo, hi) in self.intervals.items():
            parts.append(f"{name} = {lo:g}" if lo == hi else f"{name} in [{lo:g}, {hi:g}]")
        return " and ".join(parts)


@dataclass
class RuleFileReport:
    spec: FuzzySystemSpec
    gaps: list[Gap] = field(default_factory=list)
    warnings: list[Problem] = field(default_factory=list)


def load_rules(path: str | Path, text: str | None = None) -> FuzzySystemSpec:
    """Load and fully validate a rule file; raise InputError with every problem found."""
    return check_rules(path, text).spec


def check_rules(path: str | Path, text: str | None = None) -> RuleFileReport:
    doc = load_document(path, text)
    return check_rules_document(doc)


def check_rules_document(doc: Document) -> RuleFileReport:
    require_kind(doc, FORMAT)
    form = check_form(doc, "rules-1")
    if form:
        raise InputError(form)
    problems = ProblemList()
    spec = _build(doc, problems)
    problems.raise_if_errors()
    gaps = coverage(spec)
    for output in spec.outputs:
        mine = [g for g in gaps if g.output == output.name]
        if mine and output.no_fire is None:
            where = "; ".join(g.describe() for g in mine[:4]) + (" ..." if len(mine) > 4 else "")
            problems.error(output.location,
                           f"no rule for output '{output.name}' fires where {where}; add rules or terms that "
                           f"cover it, or declare 'no_fire: VALUE' under outputs/{output.name} to say what "
                           "the output is then")
    problems.raise_if_errors()
    return RuleFileReport(spec, gaps, problems.warnings)


# --- stage two: meaning --------------------------------------------------------------------
def _build(doc: Document, problems: ProblemList) -> FuzzySystemSpec:
    d = doc.data
    inputs = tuple(_variable(doc, problems, name, "input") for name in d["inputs"])
    outputs = tuple(_variable(doc, problems, name, "output") for name in d["outputs"])
    for name in d["outputs"]:
        if name in d["inputs"]:
            problems.error(doc.at(("outputs", name), key=True),
                           f"'{name}' is already an input (line {doc.at(('inputs', name), key=True).line}); "
                           "every variable needs its own name")
    variables = {v.name: v for v in inputs + outputs}
    rules = tuple(r for i in range(len(d["rules"])) if (r := _rule(doc, problems, i, variables)) is not None)
    ops = d.get("operators", {})
    spec = FuzzySystemSpec(
        name=d.get("name", Path(doc.path).stem), inputs=inputs, outputs=outputs, rules=rules,
        and_op=ops.get("and", "min"), or_op=ops.get("or", "max"), description=d.get("description", ""),
        source=doc.path, sha256=hashlib.sha256(doc.text.encode()).hexdigest())
    if not problems.errors:
        _usage(doc, problems, spec)
    return spec


def _variable(doc: Document, problems: ProblemList, name: str, kind: str) -> Variable:
    section = "inputs" if kind == "input" else "outputs"
    base = (section, name)
    v = doc.data[section][name]
    if name in KEYWORDS:
        problems.error(doc.at(base, key=True), f"'{name}' is a keyword of the rule language; "
                       f"choose another name (not {one_of(KEYWORDS)})")
    lo, hi = v["universe"]
    universe_ok = lo < hi
    if not universe_ok:
        problems.error(doc.at(base + ("universe",)), f"universe [{lo:g}, {hi:g}] of '{name}' must have low < high")
        hi = lo + 1.0  # go on checking the rest of the file, but not the terms against this universe
    if "points" in v and "resolution" in v:
        problems.error(doc.at(base + ("resolution",), key=True),
                       f"give either 'points' or 'resolution' for '{name}', not both")
    points = v.get("points", DEFAULT_POINTS)
    if "resolution" in v:
        steps = (hi - lo) / v["resolution"]
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps) or round(steps) < 1:
            problems.error(doc.at(base + ("resolution",)),
                           f"resolution {v['resolution']:g} does not divide the universe [{lo:g}, {hi:g}] "
                           f"into whole steps ({steps:.6g}); choose a divisor of {hi - lo:g} or give 'points'")
        elif round(steps) + 1 > 1_000_001:
            problems.error(doc.at(base + ("resolution",)),
                           f"resolution {v['resolution']:g} gives {round(steps) + 1} points; at most 1000001 are allowed")
        else:
            points = int(round(steps)) + 1
    if "terms" not in v and "family" not in v:
        problems.error(doc.at(base, key=True), f"variable '{name}' has no terms; give 'terms' or 'family'")
    terms: list[Term] = []
    seen: dict[str, Location] = {}
    if "family" in v:
        f = v["family"]
        s0, s1 = f["span"]
        if not s0 < s1:
            problems.error(doc.at(base + ("family", "span")), f"family span [{s0:g}, {s1:g}] must have low < high")
        else:
            extra = {k: f[k] for k in ("plateau", "width", "slope") if k in f}
            allowed_extra = {"trapmf": {"plateau"}, "gaussmf": {"width"}, "gbellmf": {"slope"}}.get(f["shape"], set())
            for k in extra:
                if k not in allowed_extra:
                    problems.error(doc.at(base + ("family", k), key=True),
                                   f"'{k}' does not apply to a {f['shape']} family"
                                   + (f"; it takes {one_of(allowed_extra)}" if allowed_extra else ""))
            for i, (label, params) in enumerate(family_terms(f["labels"], f["shape"], (s0, s1), **extra)):
                loc = doc.at(base + ("family", "labels", i))
                if label in seen:
                    problems.error(loc, f"duplicate term '{label}' in '{name}' (also at line {seen[label].line}); "
                                   "term labels must be unique within a variable")
                if label in KEYWORDS:
                    problems.error(loc, f"'{label}' is a keyword of the rule language; choose another term name")
                seen[label] = loc
                if universe_ok:
                    for msg in SHAPES[f["shape"]].check(params, (lo, hi)):
                        problems.error(loc, f"family term '{label}' = {f['shape']} "
                                            f"[{', '.join(f'{p:g}' for p in params)}]: {msg}; narrow the family's span")
                terms.append(Term(label, f["shape"], tuple(params), loc))
    for label, t in v.get("terms", {}).items():
        key_loc = doc.at(base + ("terms", label), key=True)
        if label in seen:
            problems.error(key_loc, f"duplicate term '{label}' in '{name}' (also at line {seen[label].line}); "
                           "term labels must be unique within a variable")
        if label in KEYWORDS:
            problems.error(key_loc, f"'{label}' is a keyword of the rule language; choose another term name")
        seen[label] = key_loc
        shape = SHAPES[t["shape"]]
        for msg in (shape.check(t["params"], (lo, hi)) if universe_ok else []):
            problems.error(doc.at(base + ("terms", label, "params")), f"term '{label}': {msg}")
        terms.append(Term(label, t["shape"], tuple(float(p) for p in t["params"]), key_loc))
    var = Variable(name=name, kind=kind, universe=(float(lo), float(hi)), points=int(points), terms=tuple(terms),
                   defuzzify=v.get("defuzzify", "centroid"),
                   no_fire=float(v["no_fire"]) if "no_fire" in v else None,
                   out_of_range=v.get("out_of_range", "clip"), location=doc.at(base, key=True))
    if "no_fire" in v and not lo <= v["no_fire"] <= hi:
        problems.error(doc.at(base + ("no_fire",)),
                       f"no_fire {v['no_fire']:g} lies outside the universe [{lo:g}, {hi:g}] of '{name}'")
    if not problems.errors:
        grid = var.grid
        for t in var.terms:
            if np.max(t.membership(grid)) <= 0.0:
                problems.error(t.location, f"term '{t.label}' of '{name}' is zero everywhere on the universe's "
                               f"{var.points} points; widen it or refine the universe")
    return var


def _offset_locator(doc: Document, keypath):
    """Map an offset inside a scalar string to a file location (plain, quoted, folded or
    literal scalars, on one line or several)."""
    base = doc.at(keypath)
    value = doc.get(keypath)
    starts = [0] + [i + 1 for i, ch in enumerate(doc.text) if ch == "\n"]
    index = None
    if isinstance(value, str) and 0 < base.line <= len(starts):
        index = _align(doc.text, starts[base.line - 1] + base.col - 1, value)
    if index is None:  # could not follow the source text: count from the scalar's start
        lines = doc.text.splitlines()
        shift = 0
        if 0 < base.line <= len(lines):
            first = lines[base.line - 1][base.col - 1: base.col]
            shift = 1 if first in ("'", '"') else 0

        def located(offset: int) -> Location:
            return Location(base.path, base.line, base.col + shift + offset)
        return located

    def located(offset: int) -> Location:
        i = index[min(max(offset, 0), len(index) - 1)]
        line = bisect.bisect_right(starts, i) - 1
        return Location(base.path, line + 1, i - starts[line] + 1)
    return located


def _align(text: str, start: int, value: str) -> list[int] | None:
    """Source index of every character of the scalar `value` whose node starts at
    text[start] (plus one entry for the end), or None when the source cannot be followed
    (escape sequences, ...). YAML folding only turns line breaks and indentation into
    (fewer) spaces, so the value's other characters appear in the source in order."""
    j = start
    if j < len(text) and text[j] in "'\"":
        j += 1
    elif j < len(text) and text[j] in "|>":
        j = text.find("\n", j)
        if j < 0:
            return None
        j += 1
    out = []
    for ch in value:
        if ch.isspace():
            out.append(j)
            if j < len(text) and text[j].isspace():
                j += 1
            continue
        while j < len(text) and text[j] != ch and (text[j].isspace() or text[j] == "\\"):
            j += 1
        if j >= len(text) or text[j] != ch:
            return None
        out.append(j)
        j += 1
    out.append(j)
    return out


def _rule(doc: Document, problems: ProblemList, i: int, variables: dict) -> Rule | None:
    r = doc.data["rules"][i]
    if isinstance(r, str):
        text = r
        low = text.lstrip().lower()
        if not text.lstrip().startswith("if ") or " then " not in text:
            case = " (keywords are lowercase)" if low.startswith("if ") and " then " in text.lower() else ""
            problems.error(doc.at(("rules", i)), "a rule written as text must read 'if CONDITION then CONCLUSION'"
                           f"{case}; or use the mapping form {{if: ..., then: ..., weight: ...}}")
            return None
        lead = len(text) - len(text.lstrip()) + 3
        cond_text, _, then_text = text[lead:].partition(" then ")
        cond_loc = _offset_locator(doc, ("rules", i))
        located_cond = lambda off: cond_loc(lead + off)  # noqa: E731
        then_off = lead + len(cond_text) + len(" then ")
        located_then = [(then_text, lambda off: cond_loc(then_off + off))]
        weight, name = 1.0, ""
    else:
        cond_text = r["if"]
        located_cond = _offset_locator(doc, ("rules", i, "if"))
        thens = r["then"] if isinstance(r["then"], list) else [r["then"]]
        path = ("rules", i, "then")
        located_then = [(t, _offset_locator(doc, path + ((k,) if isinstance(r["then"], list) else ())))
                        for k, t in enumerate(thens)]
        weight, name = float(r.get("weight", 1.0)), r.get("name", "")
    ok = True
    try:
        antecedent = parse_condition(cond_text, located_cond)
    except ParseError as e:
        problems.error(located_cond(e.offset), f"rule {i + 1}: {e.message}")
        return None
    consequents: list[Is] = []
    for text, located in located_then:
        try:
            consequents.extend(parse_consequents(text, located))
        except ParseError as e:
            hint = ("; a weight goes in the mapping form: {if: ..., then: ..., weight: 0.5}"
                    if "weight" in text.split() else "")
            problems.error(located(e.offset), f"rule {i + 1}: {e.message}{hint}")
            ok = False
    inputs = [n for n, v in variables.items() if v.kind == "input"]
    outputs = [n for n, v in variables.items() if v.kind == "output"]
    for atom in atoms(antecedent):
        ok &= _check_atom(problems, i, atom, variables, "input", inputs)
    seen = set()
    for atom in consequents:
        ok &= _check_atom(problems, i, atom, variables, "output", outputs)
        if atom.variable in seen:
            problems.error(atom.location, f"rule {i + 1} concludes on '{atom.variable}' twice; "
                           "one conclusion per output")
            ok = False
        seen.add(atom.variable)
    if not ok:
        return None
    return Rule(antecedent, tuple(consequents), weight, name, doc.at(("rules", i)))


def _check_atom(problems, i, atom: Is, variables, kind, names) -> bool:
    v = variables.get(atom.variable)
    where = "condition" if kind == "input" else "conclusion"
    if v is None:
        problems.error(atom.location, f"rule {i + 1}: unknown {kind} '{atom.variable}' in the {where}"
                       f"{suggest(atom.variable, names)}; {kind}s: {one_of(names)}")
        return False
    if v.kind != kind:
        problems.error(atom.location, f"rule {i + 1}: '{atom.variable}' is an {v.kind}; a {where} can only "
                       f"name {kind}s: {one_of(names)}")
        return False
    if not v.labels:
        return False  # already reported: the variable has no (valid) terms
    if atom.term not in v.labels:
        problems.error(atom.location, f"rule {i + 1}: '{atom.variable}' has no term '{atom.term}'"
                       f"{suggest(atom.term, v.labels)}; its terms: {', '.join(v.labels)}")
        return False
    return True


def _usage(doc: Document, problems: ProblemList, spec: FuzzySystemSpec) -> None:
    used = set()
    for r in spec.rules:
        used.update((a.variable, a.term) for a in atoms(r.antecedent))
        used.update((c.variable, c.term) for c in r.consequents)
    for v in spec.inputs + spec.outputs:
        names_used = [t for t in v.terms if (v.name, t.label) in used]
        if not names_used:
            problems.error(v.location, f"{v.kind} '{v.name}' is not used by any rule; use it or remove it")
            continue
        for t in v.terms:
            if (v.name, t.label) not in used:
                problems.error(t.location, f"term '{t.label}' of '{v.name}' is not used by any rule; "
                               "use it in a rule or remove it")
    seen: dict = {}
    for r in spec.rules:
        key = (str(r.antecedent), r.consequents)
        if key in seen:
            problems.warning(r.location, f"this rule repeats the rule at line {seen[key].line}")
        seen[key] = r.location


# --- coverage -------------------------------------------------------------------------------
MAX_COVERAGE_POINTS = 400_000


def coverage_grid(spec: FuzzySystemSpec) -> dict[str, np.ndarray]:
    """The points at which coverage is checked: each input's own universe samples (exact for one
    input, since skfuzzy interpolates linearly between them), thinned for several inputs so the
    product stays under MAX_COVERAGE_POINTS, always keeping the terms' breakpoints."""
    n = len(spec.inputs)
    per = int(MAX_COVERAGE_POINTS ** (1.0 / n))
    grids = {}
    for v in spec.inputs:
        g = v.grid
        if len(g) > per:
            keep = np.linspace(0, len(g) - 1, per).round().astype(int)
            extra = [p for t in v.terms for p in (SHAPES[t.shape].breakpoints or (lambda _: []))(t.params)]
            g = np.union1d(g[keep], np.clip(extra, *v.universe))
        grids[v.name] = g
    return grids


def coverage(spec: FuzzySystemSpec) -> list[Gap]:
    """Regions of the input space where no rule of an output fires (cut level 0 for all terms)."""
    from .inference import Prepared

    prep = Prepared(spec)
    grids = coverage_grid(spec)
    names = list(grids)
    mesh = np.meshgrid(*(grids[n] for n in names), indexing="ij")
    x = dict(zip(names, mesh))
    act = prep.activations(x)
    gaps = []
    for out in spec.outputs:
        dead = ~prep.fired(act, out.name)
        if not dead.any():
            continue
        if len(names) == 1:
            g = grids[names[0]]
            d = dead.astype(np.int8)
            edges = np.flatnonzero(np.diff(np.r_[0, d, 0]))
            for start, stop in zip(edges[::2], edges[1::2]):
                lo, hi = float(g[start]), float(g[stop - 1])
                gaps.append(Gap(out.name, {names[0]: (lo, hi)}, int(stop - start), {names[0]: lo}))
        else:
            # connected components of the dead set on the grid, described by their bounding boxes
            from scipy import ndimage
            labels, count = ndimage.label(dead)
            for k, box in itertools.islice(enumerate(ndimage.find_objects(labels), 1), 20):
                comp = labels[box] == k
                idx = np.argwhere(comp)[0]
                intervals = {n: (float(grids[n][box[a].start]), float(grids[n][box[a].stop - 1]))
                             for a, n in enumerate(names)}
                example = {n: float(grids[n][box[a].start + idx[a]]) for a, n in enumerate(names)}
                gaps.append(Gap(out.name, intervals, int(comp.sum()), example))
    return gaps
