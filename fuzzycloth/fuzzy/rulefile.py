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
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import limits
from ..errors import InputError, Location, Problem, ProblemList, one_of, suggest
from ..schema import check_form, require_kind
from ..yamlsource import Document, load_document
from .expressions import KEYWORDS, ParseError, parse_condition, parse_consequents
from .membership import SHAPES, family_terms
from .operators import SUGENO_TERMS, default_aggregation, kind_allows, skfuzzy_can_hold
from .spec import FUNCTION, Block, FuzzySystemSpec, Is, Rule, Term, Variable, atoms, formula_names

DEFAULT_POINTS = 1001
MEMBERSHIP_SLACK = 1e-6   # skfuzzy refuses a membership array past [0, 1] by more than this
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
    from .formats import is_foreign  # .fis / .fll / .fcl rule files
    if is_foreign(path):
        return check_foreign(path, text)
    doc = load_document(path, text)
    return check_rules_document(doc)


def check_foreign(path, text: str | None = None) -> RuleFileReport:
    """`check_rules` for a .fis, .fll or .fcl file."""
    from .formats import load_document as load_foreign
    return check_foreign_document(load_foreign(path, text))


def check_foreign_document(doc: Document) -> RuleFileReport:
    """The two stages on a .fis, .fll or .fcl file's document, its problems said in the words of
    its format, with the reader's own warnings."""
    from .formats import in_own_terms
    try:
        report = check_rules_document(doc)
    except InputError as e:
        raise InputError([in_own_terms(p, doc) for p in e.problems]) from None
    report.warnings[:0] = getattr(doc, "foreign_warnings", [])
    return report


def check_rules_document(doc: Document) -> RuleFileReport:
    require_kind(doc, FORMAT)
    form = check_form(doc, "rules-1")
    if form:   # with the meaning errors of the parts the form errors leave whole: one message per mistake
        raise InputError(sorted(form + _meaning_beside(doc), key=lambda p: (p.location.line, p.location.col)))
    _budgets(doc)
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
    _skfuzzy_budget(spec)
    _build_stage(spec, problems)
    problems.raise_if_errors()
    return RuleFileReport(spec, gaps, problems.warnings)


@dataclass(frozen=True)
class _Skip:
    """The parts of a rule file with form errors, left out of a meaning check of the rest:
    variables, terms (section, variable, label) and rules (index), and the rules naming any of
    them (what they would say depends on the broken part)."""
    variables: frozenset = frozenset()
    terms: frozenset = frozenset()
    rules: frozenset = frozenset()


_INDEPENDENT_KEYS = ("name", "description", "version")   # a form error there changes no meaning check


def _form_parts(doc: Document) -> _Skip | None:
    """What to leave out of the meaning check when the form has errors; None when a form error
    is not inside one variable, term or rule (a missing section, a bad 'operators')."""
    import jsonschema

    from ..schema import load_schema, property_names
    from ..yamlsource import non_finite_values
    schema = load_schema("rules-1")
    paths = [tuple(e.absolute_path) for e in jsonschema.Draft202012Validator(schema).iter_errors(doc.data)]
    paths += [path for path, _ in non_finite_values(doc.data)]
    variables, terms, rules = set(), set(), set()
    for path in paths:
        if len(path) >= 4 and path[0] in ("inputs", "outputs") and path[2] == "terms":
            terms.add(path[:2] + (str(path[3]),))
        elif len(path) >= 2 and path[0] in ("inputs", "outputs"):
            if path[1] in property_names(schema):   # a key read as a variable's name: mis-indented, the one above is short
                return None
            variables.add(path[:2])
        elif len(path) >= 2 and path[0] == "rules" and isinstance(path[1], int):
            rules.add(path[1])
        elif not (path and path[0] in _INDEPENDENT_KEYS):
            return None
    names = {v[1] for v in variables} | {t[2] for t in terms}
    for i, r in enumerate(doc.data["rules"]):
        if i not in rules and names & set(_words(r)):
            rules.add(i)
    return _Skip(frozenset(variables), frozenset(terms), frozenset(rules))


def _words(value) -> list[str]:
    """Every name-like word in a rule (its text, or the strings of its mapping form)."""
    if isinstance(value, str):
        import re
        return re.findall(r"[A-Za-z_][A-Za-z0-9_]*", value)
    if isinstance(value, dict):
        return [w for v in value.values() for w in _words(v)]
    if isinstance(value, list):
        return [w for v in value for w in _words(v)]
    return []


def _meaning_beside(doc: Document) -> list[Problem]:
    """The meaning errors of a rule file whose form has errors, found in the parts the form
    errors do not touch (`_form_parts`); none when that cannot be told apart."""
    try:
        skip = _form_parts(doc)
        if skip is None:
            return []
        _budgets(doc, skip)
        problems = ProblemList()
        _build(doc, problems, skip)
    except Exception:  # noqa: BLE001 - what the broken form keeps from being checked is said by the form errors
        return []
    return problems.errors


# --- the later stages, run once on a few points -------------------------------------------
def smoke_points(spec: FuzzySystemSpec) -> dict[str, np.ndarray]:
    """A few input vectors where every later stage is tried: every corner and the centre of the
    input box for up to three inputs (27 points), and for more the all-low, all-centre and
    all-high vectors plus each input at its bounds with the others at their centres."""
    levels = {v.name: (v.universe[0], 0.5 * (v.universe[0] + v.universe[1]), v.universe[1]) for v in spec.inputs}
    names = list(levels)
    if len(names) <= 3:
        rows = list(itertools.product(*(levels[n] for n in names)))
    else:
        rows = [tuple(levels[n][k] for n in names) for k in range(3)]
        for i in range(len(names)):
            for k in (0, 2):
                rows.append(tuple(levels[n][k] if j == i else levels[n][1] for j, n in enumerate(names)))
    table = np.asarray(rows, dtype=float)
    return {n: table[:, j] for j, n in enumerate(names)}


def _skfuzzy_budget(spec: FuzzySystemSpec) -> None:
    """The rules of each output against limits.SKFUZZY_RULES, before skfuzzy is asked to build them."""
    for o in spec.outputs:
        mine = [r for r in spec.rules if any(c.variable == o.name for c in r.consequents)]
        if len(mine) > limits.SKFUZZY_RULES.value:
            raise InputError(Problem(mine[int(limits.SKFUZZY_RULES.value)].location, limits.SKFUZZY_RULES.exceeded(
                f"the rules concluding on '{limits.excerpt(o.name)}'", len(mine))))


def _build_stage(spec: FuzzySystemSpec, problems: ProblemList) -> None:
    """Evaluate each output as skfuzzy's system computes it (each later command builds that system:
    `rules show`, `curve`, `run`) where some rule fires at `smoke_points`: a file `check` accepts is
    one the later commands can use. skfuzzy's arithmetic is repeated, not called
    (`probes.outputs_of`: skfuzzy's sampled input memberships, its aggregation and defuzzification;
    tests hold it equal to skfuzzy's compute), so checking a file imports neither skfuzzy nor scipy.
    Anything raised here is refused, located at the output."""
    import warnings

    from .inference import Prepared
    from .probes import outputs_of
    if not skfuzzy_can_hold(spec):
        _pointwise_stage(spec, problems)
        return
    x = smoke_points(spec)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        prep = Prepared(spec)
        act = prep.activations(x)
        for o in spec.outputs:
            fired = prep.fired(act, o.name)   # every output has a rule (an unused one is refused)
            if not fired.any():
                continue
            where = {n: v[fired] for n, v in x.items()}
            try:
                y = np.broadcast_to(np.asarray(outputs_of(prep, where)[o.name], dtype=float), (int(fired.sum()),))
                bad = np.flatnonzero(~np.isfinite(y))
                if bad.size:
                    at = ", ".join(f"{n} = {v[bad[0]]:g}" for n, v in where.items())
                    problems.error(o.location, f"skfuzzy computes output '{o.name}' as {y[bad[0]]} at {at}; "
                                   "the output's terms and the rule weights must give its set a positive area "
                                   "wherever a rule fires")
            except Exception as e:  # noqa: BLE001 - whatever the arithmetic raises: refused, not a traceback later
                problems.error(o.location, f"skfuzzy cannot build or evaluate output '{o.name}' of this rule file "
                               f"({type(e).__name__}: {limits.excerpt(e, 200)}); the file passes fuzzycloth's "
                               "checks, so this is a gap in them: please report it, and change the terms of "
                               f"'{o.name}' meanwhile")


def _pointwise_stage(spec: FuzzySystemSpec, problems: ProblemList) -> None:
    """`_build_stage` for a system skfuzzy cannot hold: fuzzy.pointwise evaluates it at
    `smoke_points`; a non-finite value where some rule fires is refused, located at the output."""
    from .pointwise import evaluate, fired
    x = smoke_points(spec)
    with np.errstate(all="ignore"):
        alive = fired(spec, x)
        y = evaluate(spec, x)
    for o in spec.outputs:
        bad = np.flatnonzero(alive[o.name] & ~np.isfinite(y[o.name]))
        at = ", ".join(f"{n} = {v[bad[0]]:g}" for n, v in x.items()) if bad.size else ""
        if bad.size and spec.output_kind(o) == "tsukamoto" and np.isinf(y[o.name][bad[0]]):
            # fuzzylite gives inf there too (its .fld outputs say so): a value, not a fault of the file
            problems.warning(o.location, f"output '{o.name}' is {y[o.name][bad[0]]} at {at}, where a rule fires "
                             "with activation 1 on a term that reaches 1 only at infinity (a sigmoid), as fuzzylite "
                             "gives it; a scene refuses such an output")
        elif bad.size and any(t.shape == FUNCTION for t in o.terms):
            problems.warning(o.location, f"output '{o.name}' is {y[o.name][bad[0]]} at {at}, where a rule fires: "
                             "its Function term gives that there (as fuzzylite does); a scene refuses such an output")
        elif bad.size:
            problems.error(o.location, f"output '{o.name}' evaluates to {y[o.name][bad[0]]} at {at} where a rule "
                           "fires; its terms and the rule weights must give a finite value wherever a rule fires"
                           + (" (a Tsukamoto sigmoid reaches its activation 1 only at infinity)"
                              if spec.kind == "tsukamoto" else ""))


# --- budgets: refused before any work --------------------------------------------------------
def _budgets(doc: Document, skip: _Skip = _Skip()) -> None:
    """Terms, rules and universe points against limits.TERMS / RULES / UNIVERSE_POINTS /
    TERM_SAMPLES, estimated from the form alone (before any membership is sampled)."""
    d = doc.data
    n_terms = 0
    for section in ("inputs", "outputs"):
        for name, v in d[section].items():
            base = (section, name)
            if base in skip.variables:
                continue
            terms = len(v.get("terms", {})) + len(v.get("family", {}).get("labels", []))
            n_terms += terms
            if n_terms > limits.TERMS.value:
                raise InputError(Problem(doc.at(base, key=True), limits.TERMS.exceeded(
                    f"the terms up to '{limits.excerpt(name)}'", n_terms)))
            lo, hi = v["universe"]
            points = v.get("points", DEFAULT_POINTS)
            if "resolution" in v and v["resolution"] > 0 and hi > lo:
                points = (hi - lo) / v["resolution"] + 1
                where = doc.at(base + ("resolution",))
            else:
                where = doc.at(base + ("points",)) if "points" in v else doc.at(base, key=True)
            if points > limits.UNIVERSE_POINTS.value:
                raise InputError(Problem(where, limits.UNIVERSE_POINTS.exceeded(
                    f"the universe of '{limits.excerpt(name)}'", float(points))))
            if points * terms > limits.TERM_SAMPLES.value:
                raise InputError(Problem(doc.at(base, key=True), limits.TERM_SAMPLES.exceeded(
                    f"'{limits.excerpt(name)}' ({terms} terms on {points:.0f} points)", float(points * terms))))
    if len(d["rules"]) > limits.RULES.value:
        raise InputError(Problem(doc.at(("rules", int(limits.RULES.value))),
                                 limits.RULES.exceeded("the rule list", len(d["rules"]))))


# --- stage two: meaning --------------------------------------------------------------------
def _build(doc: Document, problems: ProblemList, skip: _Skip | None = None) -> FuzzySystemSpec:
    """The spec, its meaning errors in `problems`; with `skip`, the parts with form errors and
    what depends on them are left out (and so is the check that every term is used)."""
    d = doc.data
    left_out = skip or _Skip()
    inputs = tuple(_variable(doc, problems, name, "input", left_out) for name in d["inputs"]
                   if ("inputs", name) not in left_out.variables)
    outputs = tuple(_variable(doc, problems, name, "output", left_out) for name in d["outputs"]
                    if ("outputs", name) not in left_out.variables)
    for name in d["outputs"]:
        if name in d["inputs"]:
            problems.error(doc.at(("outputs", name), key=True),
                           f"'{name}' is already an input (line {doc.at(('inputs', name), key=True).line}); "
                           "every variable needs its own name")
    variables = {v.name: v for v in inputs + outputs}
    blocks = _blocks(doc)
    rules = tuple(r for i in range(len(d["rules"]))
                  if i not in left_out.rules and (r := _rule(doc, problems, i, variables, blocks)) is not None)
    inputs = _with_hedged_terms(inputs, rules, problems)
    _emit_name_errors(problems)
    ops = d.get("operators", {})
    kind = _system_kind(doc)
    spec = FuzzySystemSpec(
        name=d.get("name", Path(doc.path).stem), inputs=inputs, outputs=outputs, rules=rules,
        and_op=ops.get("and", "min"), or_op=ops.get("or", "max"), description=d.get("description", ""),
        kind=kind, implication=ops.get("implication", "min"),
        aggregation=ops.get("aggregation", default_aggregation(kind)),
        source=doc.path, sha256=hashlib.sha256(doc.text.encode()).hexdigest(), blocks=blocks)
    if not problems.errors and skip is None:
        _usage(doc, problems, spec)
    return spec


def _blocks(doc: Document) -> tuple[Block, ...]:
    """The rule blocks after the first, each with its operators (the first block's: the defaults)."""
    return tuple(Block(name, b.get("and", "min"), b.get("or", "max"), b.get("implication", "min"))
                 for name, b in doc.data.get("blocks", {}).items())


def _variable(doc: Document, problems: ProblemList, name: str, kind: str, skip: _Skip = _Skip()) -> Variable:
    section = "inputs" if kind == "input" else "outputs"
    base = (section, name)
    v = doc.data[section][name]
    system = _output_kind(doc, name) if kind == "output" else _system_kind(doc)
    if name in KEYWORDS:
        problems.error(doc.at(base, key=True), f"'{name}' is a keyword of the rule language; "
                       f"choose another name (not {one_of(KEYWORDS)})")
    lo, hi = v["universe"]
    universe_ok = lo < hi
    if lo == hi and kind == "output" and system == "sugeno":
        # a Takagi-Sugeno output's terms are functions of the inputs: its range is never sampled
        problems.warning(doc.at(base + ("universe",)), f"the range [{lo:g}, {hi:g}] of '{name}' is empty; a "
                         "Sugeno output's range is not used in evaluation (as in fuzzylite), and its deviations are "
                         "stated in absolute terms")
        universe_ok = True
    elif not universe_ok:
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
        else:
            points = int(round(steps)) + 1
    if "terms" not in v and "family" not in v:
        problems.error(doc.at(base, key=True), f"variable '{name}' has no terms; give 'terms' or 'family'")
    elif kind == "input" and not v.get("terms", {}) and "family" not in v:   # fuzzylite reads such an input
        problems.warning(doc.at(base, key=True), f"input '{name}' has no terms, so no rule can name it; it is "
                         "kept (as fuzzylite keeps it) for the linear output terms that take its value")
    terms: list[Term] = []
    seen: dict[str, Location] = {}
    foreign = getattr(doc, "foreign_warnings", None) is not None     # a .fis / .fll / .fcl file
    if "family" in v and kind == "output" and system != "mamdani":
        problems.error(doc.at(base + ("family",), key=True), f"a {system} output cannot have a family "
                       f"of fuzzy sets; give its terms as {one_of(list(kind_allows(system)[0]))}")
    elif "family" in v:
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
    misfit = False
    for label, t in v.get("terms", {}).items():
        if base + (label,) in skip.terms:
            continue
        key_loc = doc.at(base + ("terms", label), key=True)
        if label in seen:
            problems.error(key_loc, f"duplicate term '{label}' in '{name}' (also at line {seen[label].line}); "
                           "term labels must be unique within a variable")
        if label in KEYWORDS:
            problems.error(key_loc, f"'{label}' is a keyword of the rule language; choose another term name")
        seen[label] = key_loc
        if misfit or not _kind_allows_shape(doc, problems, base + ("terms", label), kind, t, system):
            misfit = True      # said once per variable: the kind, not each term, is what is wrong
            continue
        if t["shape"] == FUNCTION or "formula" in t:
            names = ("x",) if kind == "input" or system == "mamdani" else \
                formula_names(doc.data["inputs"], doc.data["outputs"], name)
            if not _formula_term(doc, problems, base + ("terms", label), t, names):
                continue
            terms.append(Term(label, FUNCTION, (), key_loc, t.get("title", ""), formula=t["formula"]))
            continue
        if "params" not in t:
            problems.error(key_loc, f"term '{label}' of '{name}' needs 'params' (its shape's parameters)")
            continue
        if t["shape"] in SUGENO_TERMS:
            for msg in _sugeno_params(t, len(doc.data["inputs"])):
                problems.error(doc.at(base + ("terms", label, "params")), f"term '{label}': {msg}")
        else:
            for msg in (SHAPES[t["shape"]].check(t["params"], (lo, hi)) if universe_ok else []):
                if foreign and "lies outside the universe" in msg:    # MATLAB and fuzzylite evaluate such a term
                    problems.warning(doc.at(base + ("terms", label, "params")),
                                     f"term '{label}': {msg.split(';')[0]}; kept as written, as MATLAB and fuzzylite "
                                     "keep it (its membership counts only on the universe)")
                    continue
                problems.error(doc.at(base + ("terms", label, "params")), f"term '{label}': {msg}")
        terms.append(Term(label, t["shape"], tuple(float(p) for p in t["params"]), key_loc, t.get("title", "")))
    defuzzify = _defuzzifier(doc, problems, base, kind)
    var = Variable(name=name, kind=kind, universe=(float(lo), float(hi)), points=int(points), terms=tuple(terms),
                   defuzzify=defuzzify,
                   no_fire=float(v["no_fire"]) if "no_fire" in v else None,
                   out_of_range=v.get("out_of_range", "clip"), unit=v.get("unit"), observe=v.get("observe"),
                   location=doc.at(base, key=True), title=v.get("title", ""),
                   inference=v["kind"] if v.get("kind", _system_kind(doc)) != _system_kind(doc) else None,
                   aggregation=v.get("aggregation"), lock_previous=bool(v.get("lock_previous", False)))
    # nan: NaN where no rule fires; a Sugeno output's universe samples nothing (its terms are functions
    # of the inputs), so its no_fire may lie outside it (jFuzzyLogic's DEFAULT := 0 beside singletons 10..100)
    if "no_fire" in v and v["no_fire"] != "nan" and system == "mamdani" and not lo <= v["no_fire"] <= hi:
        problems.error(doc.at(base + ("no_fire",)),
                       f"no_fire {v['no_fire']:g} lies outside the universe [{lo:g}, {hi:g}] of '{name}'")
    if not problems.errors:
        grid = var.grid
        for t in var.terms:
            if t.shape not in SHAPES and (t.shape != FUNCTION or (kind == "output" and system != "mamdani")):
                continue          # a Sugeno output function: no membership
            m = t.membership(grid)
            bad = ~np.isfinite(m) | (m < -MEMBERSHIP_SLACK) | (m > 1.0 + MEMBERSHIP_SLACK)
            if bad.any() and t.shape == FUNCTION and np.isfinite(m).all():    # fuzzylite takes it as it is
                k = int(np.argmax(np.maximum(m - 1.0, -m)))
                problems.warning(t.location, f"term '{t.label}' of '{name}' (a formula) is {m[k]:.6g} at {name} = "
                                 f"{grid[k]:g}, outside [0, 1] at {int(bad.sum())} of {var.points} points; kept as "
                                 "fuzzylite keeps it (an aggregated set starts from 0, so a max lifts it to 0 there)")
                continue
            if bad.any():
                off = np.where(np.isfinite(m), np.maximum(m - 1.0, -m), np.inf)
                k = int(np.argmax(off))   # the worst point (a non-number first)
                value = "not a number" if not np.isfinite(m[k]) else f"{m[k]:.6g}"
                hint = (" (skfuzzy's piecemf is b(x-a)/(c(b-a)) from a to b and x/c from b to c: it stays "
                        "in [0, 1] only for 0 <= a <= b <= c, c > 0)" if t.shape == "piecemf" else "")
                problems.error(t.location, f"term '{t.label}' of '{name}' = {t.shape} "
                               f"[{', '.join(f'{p:g}' for p in t.params)}] has membership {value} at "
                               f"{name} = {grid[k]:g} (and {int(bad.sum())} of the universe's {var.points} "
                               f"points lie outside [0, 1]){hint}; a membership must lie in [0, 1] on the "
                               "whole universe")
                continue
            if np.max(m) <= 0.0:
                problems.error(t.location, f"term '{t.label}' of '{name}' is zero everywhere on the universe's "
                               f"{var.points} points; widen it or refine the universe")
    return var


def _formula_term(doc: Document, problems: ProblemList, path, t: dict, names: tuple) -> bool:
    """A Function term (shape function, a formula of x): read by fuzzy.formula's whitelist, never
    evaluated as code; an error located at the offending piece of the formula otherwise."""
    from .formula import FormulaError, compiled
    if t["shape"] != FUNCTION or "formula" not in t or "params" in t:
        problems.error(doc.at(path, key=True), f"term '{path[-1]}': a formula term is {{shape: function, formula: "
                       "TEXT}} (no params); other shapes take params, not a formula")
        return False
    try:
        compiled(t["formula"], names)
    except FormulaError as e:
        problems.error(_offset_locator(doc, path + ("formula",))(e.offset),
                       f"term '{path[-1]}': {e.message} (a Function term here reads {', '.join(names)})")
        return False
    return True


def _system_kind(doc: Document) -> str:
    return doc.data.get("kind", "mamdani")


def _output_kind(doc: Document, name: str) -> str:
    """An output's kind: its own `kind` (a hybrid system's), else the system's."""
    return doc.data["outputs"][name].get("kind", _system_kind(doc))


def _kind_allows_shape(doc: Document, problems: ProblemList, path, role: str, t: dict, kind: str) -> bool:
    """Whether a term's shape fits its variable: inputs and Mamdani outputs take membership
    shapes, Sugeno outputs constant or linear functions, Tsukamoto outputs monotonic shapes."""
    allowed = tuple(SHAPES) if role == "input" else kind_allows(kind)[0]
    if t["shape"] in allowed:
        return True
    what = "an input" if role == "input" else f"an output of a {kind} system"
    hint = {"sugeno": "; a Sugeno system ('kind: sugeno') has constant or linear output terms",
            "tsukamoto": "; a Tsukamoto system's output terms are monotonic"}.get(kind, "")
    if t["shape"] in SUGENO_TERMS and kind != "sugeno":
        hint = "; constant and linear output terms belong to a Sugeno system: declare 'kind: sugeno'"
    problems.error(doc.at(path + ("shape",)), f"{what} cannot have a {t['shape']} term; "
                   f"its terms' shapes: {one_of(list(allowed))}{hint}")
    return False


def _sugeno_params(t: dict, n_inputs: int) -> list[str]:
    want = 1 if t["shape"] == "constant" else n_inputs + 1
    if len(t["params"]) == want:
        return []
    coefficients = "c1" if n_inputs == 1 else f"c1, ..., c{n_inputs}"
    form = "[c]" if want == 1 else f"[{coefficients}, c0] (one coefficient per input in input order, then the constant)"
    return [f"{t['shape']} takes {want} parameter{'s' if want > 1 else ''} {form}, got {len(t['params'])}"]


def _defuzzifier(doc: Document, problems: ProblemList, base, role: str) -> str:
    v = doc.data[base[0]][base[1]]
    if role != "output":
        return "centroid"
    kind = _output_kind(doc, base[1])
    _, allowed, default = kind_allows(kind)
    name = v.get("defuzzify", default)
    if name not in allowed:
        problems.error(doc.at(base + ("defuzzify",)), f"a {kind} output cannot be defuzzified by '{name}'; "
                       f"allowed: {one_of(list(allowed))}")
        return default
    return name


def _offset_locator(doc: Document, keypath):
    """Map an offset inside a scalar string to a file location (plain, quoted, folded or
    literal scalars, on one line or several)."""
    base = doc.at(keypath)
    value = doc.get(keypath)
    starts = doc.line_starts
    index = None
    if isinstance(value, str) and 0 < base.line <= len(starts):
        index = _align(doc.text, starts[base.line - 1] + base.col - 1, value)
    if index is None:  # could not follow the source text: count from the scalar's start
        first = doc.line(base.line)[base.col - 1: base.col]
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


def _rule(doc: Document, problems: ProblemList, i: int, variables: dict, blocks: tuple = ()) -> Rule | None:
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
    block = 0
    if isinstance(r, dict) and "block" in r:
        names = [b.name for b in blocks]
        if r["block"] not in names:
            problems.error(doc.at(("rules", i, "block")), f"rule {i + 1}: no rule block '{r['block']}'"
                           f"{suggest(r['block'], names)}; blocks: {one_of(names) if names else 'none (give blocks:)'}")
            return None
        block = names.index(r["block"]) + 1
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
        if atom.variable in outputs:      # fuzzylite's chained systems: the degree the rules so far gave the term
            ok &= _check_atom(problems, i, atom, variables, "output", outputs, condition=True)
        else:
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
    hedges = tuple(c.hedges for c in consequents) if any(c.hedges for c in consequents) else ()
    return Rule(antecedent, tuple(consequents), weight, name, doc.at(("rules", i)), hedges, block)


def _with_hedged_terms(inputs: tuple, rules: tuple, problems: ProblemList) -> tuple:
    """The inputs with a derived term for every hedged atom of the rules (`x is very cold`:
    term 'very_cold', cold's shape with the hedges applied), after the terms of the file; all
    of them within limits.TERMS."""
    derived: dict = {}
    count = sum(len(v.terms) for v in inputs)
    for r in rules:
        for a in atoms(r.antecedent):
            if a.hedges and (a.variable, a.term) not in derived:
                derived[(a.variable, a.term)] = a
                if count + len(derived) > limits.TERMS.value:
                    problems.error(a.term_location or a.location, limits.TERMS.exceeded(
                        "the terms with the hedged ones the rules derive", count + len(derived)))
                    return inputs
    out = []
    for v in inputs:
        extra = []
        for (name, label), a in derived.items():
            if name == v.name:
                base = v.term(a.base) if a.base else v.terms[0]     # `any` ignores the shape
                extra.append(Term(label, base.shape, base.params, a.term_location or a.location, hedges=a.hedges, base=a.base))
        out.append(dataclasses.replace(v, terms=v.terms + tuple(extra)) if extra else v)
    return tuple(out)


def _check_atom(problems, i, atom: Is, variables, kind, names, condition: bool = False) -> bool:
    """Whether the atom names an existing variable of the right kind and one of its terms. A
    name error is reported once, at its first use (pointing at the name itself), with the other
    rules that repeat it listed (`problems.repeats`, emitted by `_emit_name_errors`)."""
    v = variables.get(atom.variable)
    where = "condition" if kind == "input" or condition else "conclusion"
    if v is None:
        _name_error(problems, ("var", kind, atom.variable), i, atom.location,
                    f"rule {i + 1}: unknown {kind} '{atom.variable}' in the {where}"
                    f"{suggest(atom.variable, names)}; {kind}s: {one_of(names)}")
        return False
    if v.kind != kind:
        _name_error(problems, ("kind", kind, atom.variable), i, atom.location,
                    f"rule {i + 1}: '{atom.variable}' is an {v.kind}; a {where} can only name {kind}s: {one_of(names)}")
        return False
    if not v.labels:
        return False  # already reported: the variable has no (valid) terms
    if atom.hedges and kind == "output":     # hedges on the degree (a conclusion's, or an output's in a condition)
        if atom.base is None:
            return True                                   # `any`
        atom = Is(atom.variable, atom.base, location=atom.location, term_location=atom.term_location)
    elif atom.hedges:
        if atom.term in v.labels and not v.term(atom.term).hedges:
            _name_error(problems, ("hedged", atom.variable, atom.term), i, atom.term_location or atom.location,
                        f"rule {i + 1}: '{atom.words}' is the hedged term '{atom.term}', a label '{atom.variable}' "
                        "already has for a term of its own; rename that term")
            return False
        if atom.base is None:
            return True                                   # `any`: no term
        atom = Is(atom.variable, atom.base, location=atom.location, term_location=atom.term_location)
    if atom.term not in v.labels:
        _name_error(problems, ("term", atom.variable, atom.term), i, atom.term_location or atom.location,
                    f"rule {i + 1}: '{atom.variable}' has no term '{atom.term}'"
                    f"{suggest(atom.term, v.labels)}; its terms: {', '.join(v.labels)}")
        return False
    return True


def _name_error(problems, key, i, location, message) -> None:
    repeats = problems.__dict__.setdefault("name_errors", {})
    if key in repeats:
        repeats[key][2].append(i + 1)
    else:
        repeats[key] = [location, message, []]


def _emit_name_errors(problems) -> None:
    for location, message, others in problems.__dict__.pop("name_errors", {}).values():
        if others:
            shown = ", ".join(map(str, others[:10])) + (" ..." if len(others) > 10 else "")
            message += f" (the same name is used in rule{'s' if len(others) > 1 else ''} {shown})"
        problems.error(location, message)


def _usage(doc: Document, problems: ProblemList, spec: FuzzySystemSpec) -> None:
    used = set()
    for r in spec.rules:
        used.update((a.variable, a.term) for a in atoms(r.antecedent))
        used.update((a.variable, a.base) for a in atoms(r.antecedent) if a.base)
        used.update((c.variable, c.term) for c in r.consequents)
    for v in spec.inputs + spec.outputs:
        names_used = [t for t in v.terms if (v.name, t.label) in used]
        if not names_used:
            if v.kind == "input" and not v.terms:
                continue           # said where it is read: an input without terms
            if v.kind == "input":  # parked while editing: a warning (an unused output is an error)
                problems.warning(v.location, f"input '{v.name}' is not used by any rule; use it or remove it")
            else:
                problems.error(v.location, f"output '{v.name}' is not used by any rule; use it or remove it")
            continue
        for t in v.terms:
            if (v.name, t.label) not in used:
                problems.warning(t.location, f"term '{t.label}' of '{v.name}' is not used by any rule; "
                                 "use it in a rule or remove it")
    seen: dict = {}
    for r in spec.rules:
        key = (str(r.antecedent), r.consequents, r.hedges, r.block)
        if key in seen:
            problems.warning(r.location, f"this rule repeats the rule at line {seen[key].line}")
        seen[key] = r.location


# --- coverage -------------------------------------------------------------------------------
MAX_COVERAGE_POINTS = limits.COVERAGE_POINTS.default  # kept for old callers; the limit in force is limits.COVERAGE_POINTS
CHUNK_BYTES = 128 * 1024 ** 2                         # memory of one block of the coverage evaluation


def _work_per_point(spec: FuzzySystemSpec) -> int:
    """Arrays of one grid point's size the coverage evaluation holds at once: one per distinct
    atom, one per rule strength, one per consequent term."""
    distinct = {(a.variable, a.term, a.negated) for r in spec.rules for a in atoms(r.antecedent)}
    return max(1, len(distinct) + len(spec.rules) + sum(len(o.terms) for o in spec.outputs))


def coverage_budget(spec: FuzzySystemSpec) -> int:
    """Most coverage grid points for this spec: limits.COVERAGE_POINTS, and fewer when many rules
    make each point dear (points x (atoms + rules + terms) <= limits.COVERAGE_WORK)."""
    return int(max(2, min(limits.COVERAGE_POINTS.value, limits.COVERAGE_WORK.value // _work_per_point(spec))))


def coverage_grid(spec: FuzzySystemSpec) -> dict[str, np.ndarray]:
    """The points at which coverage is checked: each input's own universe samples (exact for one
    input, since skfuzzy interpolates linearly between them), thinned for several inputs so the
    product stays under the budget (`coverage_budget`), always keeping the terms' breakpoints.
    If the breakpoints alone make more points than the budget, InputError names the estimate."""
    n = len(spec.inputs)
    budget = coverage_budget(spec)
    extras = {}
    for v in spec.inputs:
        extra = [p for t in v.terms if t.shape in SHAPES
                 for p in (SHAPES[t.shape].breakpoints or (lambda _: []))(t.params)]
        extras[v.name] = np.clip(np.asarray(extra, dtype=float), *v.universe)
    per = max(2, int(budget ** (1.0 / n)))
    while True:
        grids = {}
        for v in spec.inputs:
            g = v.grid
            if len(g) > per:
                keep = np.linspace(0, len(g) - 1, per).round().astype(int)
                g = np.union1d(g[keep], extras[v.name])
            grids[v.name] = g
        total = float(np.prod([float(len(g)) for g in grids.values()]))
        if total <= budget or per <= 2:
            break
        per = max(2, int(per * 0.8))
    if total > budget:
        raise InputError(Problem(spec.inputs[0].location, limits.COVERAGE_POINTS.exceeded(
            f"the coverage check of {n} inputs (their terms' breakpoints alone: "
            + " x ".join(str(len(g)) for g in grids.values()) + ")", total)
            + (f" (with {len(spec.rules)} rules the budget here is {budget}; limit coverage_work = "
               f"{limits.COVERAGE_WORK.value}, {limits.COVERAGE_WORK.env})" if budget < limits.COVERAGE_POINTS.value
               else "")))
    return grids


def _dead_sets(spec: FuzzySystemSpec, grids: dict) -> dict:
    """For each output, a boolean array on the product grid: True where none of its rules fires.
    Evaluated in blocks of flat indices, so memory stays near CHUNK_BYTES whatever the rules."""
    from .inference import Prepared

    prep = Prepared(spec)
    names = list(grids)
    shape = tuple(len(grids[n]) for n in names)
    total = int(np.prod(shape))
    dead = {o.name: np.zeros(total, dtype=bool) for o in spec.outputs}
    block = max(1, CHUNK_BYTES // (8 * _work_per_point(spec)))
    for start in range(0, total, block):
        idx = np.unravel_index(np.arange(start, min(total, start + block)), shape)
        x = {n: grids[n][i] for n, i in zip(names, idx)}
        if spec.extended:      # blocks, chained outputs, hedged conclusions: fuzzylite's order of rules
            from .pointwise import fired
            alive = fired(spec, x)
            for o in spec.outputs:
                dead[o.name][start:start + block] = ~alive[o.name]
            continue
        act = prep.activations(x)
        for o in spec.outputs:
            dead[o.name][start:start + block] = ~prep.fired(act, o.name)
    return {k: v.reshape(shape) for k, v in dead.items()}


def coverage(spec: FuzzySystemSpec) -> list[Gap]:
    """Regions of the input space where no rule of an output fires (cut level 0 for all terms)."""
    grids = coverage_grid(spec)
    names = list(grids)
    dead_sets = _dead_sets(spec, grids)
    gaps = []
    for out in spec.outputs:
        dead = dead_sets[out.name]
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
