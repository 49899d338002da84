"""fuzzylite's FLL text format (`.fll`): read into a rule-file document, write from a spec.

Read: `Engine:`, `InputVariable:` / `OutputVariable:` (enabled, range, lock-range, term,
aggregation (or fuzzylite 6's accumulation), defuzzifier with its resolution, default,
lock-previous), one `RuleBlock:` (enabled, conjunction, disjunction, implication,
activation, rule). Mapped onto scikit-fuzzy exactly:

* conjunction Minimum / AlgebraicProduct -> and min / product; disjunction Maximum /
  AlgebraicSum -> or max / probsum; implication and aggregation: the norms of
  fuzzy.operators (Minimum / AlgebraicProduct; Maximum, AlgebraicSum, UnboundedSum,
  BoundedSum, NormalizedSum, ...; one aggregation for all outputs); activation General only;
* Constant / Linear output terms with WeightedAverage / WeightedSum: a Takagi-Sugeno system;
  monotonic terms with a weighted defuzzifier: Tsukamoto (as fuzzylite infers the type);
* defuzzifier Centroid, Bisector, MeanOfMaximum, SmallestOfMaximum, LargestOfMaximum with
  resolution R -> the output universe sampled on R + 1 points (pyfuzzylite's default R is 1000);
* default V -> no_fire V (nan: NaN where no rule fires, as fuzzylite gives);
* input lock-range true -> out_of_range clip (fuzzylite clamps the input, as skfuzzy does);
  false -> out_of_range error (fuzzylite would evaluate the terms beyond the range, which a
  sampled universe cannot);
* terms: every class of fuzzylite's (membership.SHAPES holds the map; infinite Triangle /
  Trapezoid feet and Binary directions read; a height of 1 only); Function: a formula
  (fuzzy.formula's whitelist, never evaluated as code); a repeated label binds the last term;
* hedges: `not`, `very`, `somewhat`, `extremely`, `seldom`, `any`, in any number and order, on
  the terms of conditions (the rule loader derives the hedged term, exactly fuzzylite's formula)
  and of conclusions (on the rule's degree, carried on to its later conclusions, as fuzzylite);
* several RuleBlocks (YAML `blocks:`), outputs of several kinds and aggregations, outputs named
  in conditions, lock-previous (YAML `lock_previous`).

The Custom weighted defuzzifiers, other norms and disabled parts are refused.
"""
from __future__ import annotations

import re

from ... import limits
from ...errors import InputError, suggest
from ...yamlsource import Document
from ..operators import S_NORMS, SUGENO_TERMS, T_NORMS, WEIGHTED, default_aggregation
from ._common import (FL_REFUSED, DEFAULT_POINTS, Builder, Unsupported, apply_extras, extras_of, fuzzylite_rule,
                      fuzzylite_params, fuzzylite_term, header_lines, identifier, num, number, numbers, read_extras,
                      TO_FUZZYLITE)

CONJUNCTIONS = {T_NORMS[k].fll: k for k in T_NORMS}
DISJUNCTIONS = {S_NORMS[k].fll: k for k in S_NORMS}
DEFUZZIFIERS = {"Centroid": "centroid", "Bisector": "bisector", "MeanOfMaximum": "mom",
                "SmallestOfMaximum": "som", "LargestOfMaximum": "lom"}
WEIGHTED_CLASSES = {fll: name for name, (_, fll) in WEIGHTED.items()}
WEIGHTED_TYPES = ("Automatic", "TakagiSugeno", "Tsukamoto")
IMPLICATIONS = {T_NORMS[k].fll: k for k in T_NORMS}
AGGREGATIONS = {S_NORMS[k].fll: k for k in S_NORMS}
SUGENO_CLASSES = {f.fll: k for k, f in SUGENO_TERMS.items()}
NONE = {"", "none"}
_KEY = re.compile(r"^(\s*)([A-Za-z][A-Za-z-]*)\s*:(.*)$")
SECTION_NAMES = ("Engine", "InputVariable", "OutputVariable", "RuleBlock")


def _near(key: str, allowed: str) -> str:
    """' (did you mean ...?)' for a misspelled property or section name (a section header such as
    `RuleBlok:` reads as a property of the section above it)."""
    return suggest(key, [a.strip() for a in allowed.split(",")] + list(SECTION_NAMES))


def _norm(b, value, col, line, allowed: dict, what: str, nearest: str):
    v = value.strip()
    if v in NONE:
        return None
    if v not in allowed:
        b.refuse(line, col, f"{what} {v} is not one fuzzycloth evaluates; supported: {', '.join(allowed)} "
                            f"(nearest: {nearest})")
    return allowed[v]


def read(path: str, text: str) -> Document:
    b = Builder(path, text, "fll")
    lines = text.split("\n")
    extras = read_extras(b, lines, ("#",))
    section = None          # ("engine"|"input"|"output"|"rules", name)
    blocks = 0
    ops = first_ops = {}
    ops_path = ("operators",)
    engine_seen = False
    for n, raw in enumerate(lines, 1):
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        m = _KEY.match(line)
        if not m:
            b.refuse(n, 1, "expected 'key: value' (FLL: Engine:, InputVariable:, OutputVariable:, RuleBlock: "
                           "and their indented properties)")
        key, value = m.group(2), m.group(3)
        vcol = m.start(3) + 1 + (len(value) - len(value.lstrip()))
        value = value.strip()
        if key == "Engine":
            if engine_seen:
                b.refuse(n, 1, "a second Engine; one file holds one fuzzy system")
            engine_seen = True
            section = ("engine", value)
            if value:
                b.data["name"] = value
                b.mark(("name",), n, vcol)
            continue
        if key in ("InputVariable", "OutputVariable"):
            kind = "inputs" if key == "InputVariable" else "outputs"
            if not value:
                b.refuse(n, m.start(2) + 1, f"{key} needs a name")
            if value in b.data["inputs"] or value in b.data["outputs"]:
                b.refuse(n, vcol, f"a second variable named '{value}'; every variable needs its own name")
            b.data[kind][value] = {"universe": [0.0, 1.0], "terms": {}}
            if kind == "outputs":
                b.data[kind][value]["points"] = DEFAULT_POINTS
            else:
                b.data[kind][value]["out_of_range"] = "error"
            b.mark((kind, value), n, vcol, key=True)
            section = (kind, value)
            continue
        if key == "RuleBlock":
            blocks += 1
            if blocks > 1:        # fuzzylite activates the blocks in order, each with its own operators
                bname = identifier(value or f"block_{blocks}", set(b.data.setdefault("blocks", {})) | {"rules"})
                b.data["blocks"][bname] = {}
                b.mark(("blocks", bname), n, 1, key=True)
                ops, ops_path = b.data["blocks"][bname], ("blocks", bname)
            section = ("rules", value if blocks == 1 else bname)
            continue
        if section is None:
            b.refuse(n, 1, "a line before the first section (not quoted: the file is not known to be FLL yet); an "
                           ".fll file starts with Engine:, then InputVariable:, OutputVariable: and RuleBlock:")
        where = section[0]
        if key == "description":
            if where == "engine":
                b.data["description"] = value
                b.mark(("description",), n, vcol)
            elif where in ("inputs", "outputs"):
                b.data[where][section[1]]["description"] = value
                b.mark((where, section[1], "description"), n, vcol)
            continue
        if key == "enabled":
            if value.lower() not in ("true", "false"):
                b.refuse(n, vcol, f"enabled takes true or false, got '{value[:60]}'")
            if value.lower() != "true":
                b.refuse(n, vcol, f"enabled: {value}: a disabled {'rule block' if where == 'rules' else 'variable'} "
                                  "has no scikit-fuzzy equivalent; remove it, or enable it")
            continue
        if where in ("inputs", "outputs"):
            _variable_property(b, where, section[1], key, value, n, vcol, m.start(2) + 1)
            continue
        if where == "rules":
            if key == "rule":
                fuzzylite_rule(b, value, n, vcol)
                if blocks > 1:
                    b.data["rules"][-1]["block"] = section[1]
                    b.mark(("rules", len(b.data["rules"]) - 1, "block"), n, vcol)
            elif key == "conjunction":
                ops["and"] = _norm(b, value, vcol, n, CONJUNCTIONS, "conjunction", "Minimum")
                if ops["and"] is None:
                    ops.pop("and")
                else:
                    b.mark(ops_path + ("and",), n, vcol)
            elif key == "disjunction":
                ops["or"] = _norm(b, value, vcol, n, DISJUNCTIONS, "disjunction", "Maximum")
                if ops["or"] is None:
                    ops.pop("or")
                else:
                    b.mark(ops_path + ("or",), n, vcol)
            elif key == "implication":
                if value not in NONE:
                    if value not in IMPLICATIONS:
                        b.refuse(n, vcol, f"implication {value[:60]} is not one fuzzycloth evaluates; supported: "
                                          f"{', '.join(IMPLICATIONS)}")
                    if IMPLICATIONS[value] != "min":
                        ops["implication"] = IMPLICATIONS[value]
                        b.mark(ops_path + ("implication",), n, vcol)
            elif key == "activation":
                act = value.split()[0] if value else ""
                if act not in ("", "none", "General"):
                    b.refuse(n, vcol, f"activation {act} has no scikit-fuzzy equivalent (every rule fires with its "
                                      "strength); use activation: General")
            else:
                allowed = "enabled, conjunction, disjunction, implication, activation, rule"
                b.refuse(n, m.start(2) + 1, f"unknown RuleBlock property '{key}'{_near(key, allowed)}; FLL rule "
                                            f"blocks have {allowed}")
            continue
        b.refuse(n, m.start(2) + 1, f"unknown Engine property '{key}'{_near(key, 'name, description')}; an Engine "
                                    "has a name and a description")
    _kind(b, first_ops)
    if first_ops:
        b.data["operators"] = first_ops
    apply_extras(b, extras)
    return b.document()


def _kind(b: Builder, ops: dict) -> None:
    """The system's kind from its outputs (fuzzylite's, inferred as its weighted defuzzifiers
    infer it: Constant and Linear terms make a Takagi-Sugeno output, monotonic ones a Tsukamoto
    output) and its aggregation (one for all outputs)."""
    kinds, aggs = {}, {}
    for name, v in b.data["outputs"].items():
        weighted = v.get("defuzzify") in WEIGHTED
        shapes = {t["shape"] for t in v["terms"].values()}
        # Constant, Linear and (with a weighted defuzzifier) Function terms: Takagi-Sugeno, as fuzzylite infers it
        sugeno = bool(shapes) and shapes <= set(SUGENO_TERMS) | ({"function"} if weighted else set())
        if sugeno and not weighted or (shapes & set(SUGENO_TERMS) and not sugeno):
            line, col = _where(b, ("outputs", name))
            b.refuse(line, col, f"output '{name}' mixes Constant/Linear terms with fuzzy sets or has a defuzzifier "
                                "other than WeightedAverage / WeightedSum; a Takagi-Sugeno output has only "
                                "Constant and Linear terms and a weighted defuzzifier")
        kinds[name] = "sugeno" if sugeno else ("tsukamoto" if weighted else "mamdani")
        if "_aggregation" in v:
            aggs[name] = v.pop("_aggregation")
    kind = next(iter(kinds.values()), "mamdani")
    if kind != "mamdani":
        b.data["kind"] = kind
    for name, k in kinds.items():          # a hybrid system (fuzzylite's): an output of another kind says so
        if k != kind:
            b.data["outputs"][name]["kind"] = k
            b.mark(("outputs", name, "kind"), *_where(b, ("outputs", name)))
    # each output's aggregation ('none': fuzzylite's UnboundedSum for weighted outputs); the system
    # takes the first output's, an output with another says so
    mine = {name: (aggs.get(name, (None, None))[0] or default_aggregation(kinds[name])) for name in kinds}
    agg = next(iter(mine.values()), default_aggregation(kind))
    if agg != default_aggregation(kind):
        ops["aggregation"] = agg
        b.mark(("operators", "aggregation"), *(aggs.get(next(iter(mine)), (None, None))[1] or (1, 1)))
    else:
        ops.pop("aggregation", None)
    for name, a in mine.items():
        if a != agg:
            b.data["outputs"][name]["aggregation"] = a
            b.mark(("outputs", name, "aggregation"), *(aggs.get(name, (None, None))[1] or _where(b, ("outputs", name))))


def _where(b: Builder, keypath) -> tuple[int, int]:
    return b.key_marks.get(tuple(keypath), (1, 1))


def _variable_property(b: Builder, kind: str, name: str, key: str, value: str, n: int, vcol: int,
                       kcol: int) -> None:
    v = b.data[kind][name]
    base = (kind, name)
    if key == "range":
        nums = numbers(b, value, n, vcol, "range")
        if len(nums) != 2:
            b.refuse(n, vcol, f"range takes two numbers, minimum and maximum; got {len(nums)}")
        v["universe"] = [nums[0][0], nums[1][0]]
        b.mark(base + ("universe",), n, vcol)
    elif key == "lock-range":
        lock = value.lower() == "true"
        if kind == "inputs":
            v["out_of_range"] = "clip" if lock else "error"
            b.mark(base + ("out_of_range",), n, vcol)
    elif key == "term":
        parts = value.split(None, 2)
        if len(parts) < 2:
            b.refuse(n, vcol, "a term reads 'term: NAME CLASS PARAMETERS...'")
        label, cls = parts[0], parts[1]
        rest = parts[2] if len(parts) > 2 else ""
        pcol = vcol + (value.find(rest, value.find(cls) + len(cls)) if rest else len(value))
        b.count_term(n, vcol)
        if label in v["terms"]:
            _rename_earlier(b, kind, name, label, n, vcol)
        if cls in SUGENO_CLASSES and kind == "outputs":
            params = [p for p, _ in numbers(b, rest, n, pcol, f"term '{label}'")]
            v["terms"][label] = {"shape": SUGENO_CLASSES[cls], "params": [float(p) for p in params]}
            b.mark(base + ("terms", label), n, vcol, key=True)
            b.mark(base + ("terms", label, "params"), n, pcol)
            return
        if cls == "Function":       # a formula of x: read by fuzzy.formula's whitelist, never evaluated as code
            v["terms"][label] = {"shape": "function", "formula": rest}
            b.mark(base + ("terms", label), n, vcol, key=True)
            b.mark(base + ("terms", label, "formula"), n, pcol)
            return
        if cls in FL_REFUSED:
            b.refuse(n, vcol + value.find(cls), f"term '{label}' of '{name}': the term {cls} has no scikit-fuzzy "
                                                f"equivalent; the nearest supported is {FL_REFUSED[cls]}")
        params = [p for p, _ in numbers(b, rest, n, pcol, f"term '{label}'", allow_inf=True)]
        try:
            shape, ours = fuzzylite_term(cls, params, tuple(v["universe"]))
        except Unsupported as e:
            b.refuse(n, vcol + value.find(cls), f"term '{label}' of '{name}': {e}")
        v["terms"][label] = {"shape": shape, "params": [float(p) for p in ours]}
        b.mark(base + ("terms", label), n, vcol, key=True)
        b.mark(base + ("terms", label, "params"), n, pcol)
    elif kind == "inputs":
        allowed = "enabled, range, lock-range, term"
        b.refuse(n, kcol, f"unknown InputVariable property '{key}'{_near(key, allowed)}; inputs have {allowed}")
    elif key in ("aggregation", "accumulation"):
        if value not in NONE and value not in AGGREGATIONS:
            b.refuse(n, vcol, f"{key} {value[:60]} is not one fuzzycloth evaluates; supported: "
                              f"{', '.join(AGGREGATIONS)} (or none)")
        v["_aggregation"] = (AGGREGATIONS.get(value), (n, vcol))
    elif key == "defuzzifier":
        parts = value.split()
        cls = parts[0] if parts else ""
        if cls in WEIGHTED_CLASSES:
            if len(parts) > 2 or (len(parts) == 2 and parts[1] not in WEIGHTED_TYPES):
                b.refuse(n, vcol, f"defuzzifier {cls} takes at most its type ({', '.join(WEIGHTED_TYPES)})")
            v["defuzzify"] = WEIGHTED_CLASSES[cls]
            b.mark(base + ("defuzzify",), n, vcol)
            return
        if cls in ("WeightedAverageCustom", "WeightedSumCustom"):
            b.refuse(n, vcol, f"defuzzifier {cls} (fuzzylite 6's, with the rule block's implication) is not "
                              "read; use WeightedAverage or WeightedSum")
        if cls not in DEFUZZIFIERS:
            b.refuse(n, vcol, f"defuzzifier '{cls}' is not one scikit-fuzzy has; supported: {', '.join(DEFUZZIFIERS)}")
        v["defuzzify"] = DEFUZZIFIERS[cls]
        b.mark(base + ("defuzzify",), n, vcol)
        if len(parts) > 2:
            b.refuse(n, vcol, f"defuzzifier {cls} takes one number, its resolution")
        if len(parts) == 2:
            r = number(b, parts[1], n, vcol + value.find(parts[1]), "resolution")
            if r != int(r) or r < 1:
                b.refuse(n, vcol + value.find(parts[1]), f"resolution {parts[1]} must be a whole number >= 1")
            v["points"] = int(r) + 1
        else:
            v["points"] = 1001   # pyfuzzylite's default resolution is 1000
        b.mark(base + ("points",), n, vcol + len(cls) + 1)
    elif key == "default":
        d = number(b, value, n, vcol, "default", allow_nan=True)
        v["no_fire"] = d if d == d else "nan"       # nan: NaN where no rule fires, as fuzzylite gives
        b.mark(base + ("no_fire",), n, vcol)
    elif key in ("lock-previous", "lock-valid"):
        if value.lower() not in ("true", "false"):
            b.refuse(n, vcol, f"{key} takes true or false, got '{limits.excerpt(value)}'")
        if value.lower() == "true":     # the previous row's value where the output is NaN (rows in order)
            v["lock_previous"] = True
            b.mark(base + ("lock_previous",), n, vcol)
    elif key == "lock-range":
        pass
    else:
        allowed = "enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous, term"
        b.refuse(n, kcol, f"unknown OutputVariable property '{key}'{_near(key, allowed)}; outputs have {allowed}")


def _rename_earlier(b: Builder, kind: str, name: str, label: str, line: int, col: int) -> None:
    """A term label given again: fuzzylite's rules bind the last term of that name (its rule
    loader keeps {name: term} over the terms in order, and the published outputs follow it), so
    the new term takes the label and the earlier one is kept under a fresh identifier, with a note."""
    terms = b.data[kind][name]["terms"]
    fresh = identifier(label, set(terms))
    first = b.key_marks.get((kind, name, "terms", label), (line, col))
    b.data[kind][name]["terms"] = {(fresh if k == label else k): t for k, t in terms.items()}
    for marks in (b.key_marks, b.value_marks):
        for sub in ((), ("params",)):
            old = (kind, name, "terms", label) + sub
            if old in marks:
                marks[(kind, name, "terms", fresh) + sub] = marks.pop(old)
    said = b.__dict__.setdefault("repeated_labels", set())
    if (kind, name, label) not in said:      # once per label: a MATLAB export may repeat it nine times
        said.add((kind, name, label))
        b.warn(line, col, f"term '{label}' of '{name}' is given again (also at line {first[0]}): rules name the "
                          f"last one, as fuzzylite binds them; the earlier ones are kept as '{fresh}', ...")


# --- writing ---------------------------------------------------------------------------------
AND_NAMES = {v: k for k, v in CONJUNCTIONS.items()}
OR_NAMES = {v: k for k, v in DISJUNCTIONS.items()}
DEFUZZ_NAMES = {v: k for k, v in DEFUZZIFIERS.items()}


def term_text(spec, v, t) -> str:
    from ._write import refuse_term
    if t.shape == "function":
        return f"Function {t.formula}"
    if t.shape in SUGENO_TERMS:
        return f"{SUGENO_TERMS[t.shape].fll} " + " ".join(num(p) for p in t.params)
    if t.shape not in TO_FUZZYLITE:
        refuse_term(spec, v, t, "fuzzylite")
    cls, f = TO_FUZZYLITE[t.shape]
    if t.shape == "dsigmf":
        from ..membership import dsigmf_dips
        if dsigmf_dips(t.params, v.universe) > 1e-12:
            from ._write import refuse_at
            refuse_at(t.location, f"term '{t.label}' of '{v.name}': dsigmf goes below 0 on the universe, where "
                                  "fuzzylite's SigmoidDifference (|s1 - s2|) would differ; use psigmf or pimf")
    return f"{cls} " + " ".join(fuzzylite_params(t.shape, t.params))


def write(spec, *, what: str = "FLL") -> str:
    from ._write import rule_texts
    rules = rule_texts(spec)
    extras = extras_of(spec, points_in_file=True, no_fire_in_file=True, out_of_range_in_file=True)
    out = header_lines(spec, "#", "fuzzylite FLL", extras)
    out.append(f"Engine: {spec.name}")
    for v in spec.inputs:
        out += [f"InputVariable: {v.name}", "  enabled: true", f"  range: {num(v.universe[0])} {num(v.universe[1])}",
                f"  lock-range: {'true' if v.out_of_range == 'clip' else 'false'}"]
        out += [f"  term: {t.label} {term_text(spec, v, t)}" for t in v.own_terms]
    for v in spec.outputs:
        defuzz = (WEIGHTED[v.defuzzify][1] if v.defuzzify in WEIGHTED else f"{DEFUZZ_NAMES[v.defuzzify]} {v.points - 1}")
        no_fire = "nan" if v.no_fire is None or v.no_fire != v.no_fire else num(v.no_fire)
        out += [f"OutputVariable: {v.name}", "  enabled: true", f"  range: {num(v.universe[0])} {num(v.universe[1])}",
                "  lock-range: false", f"  aggregation: {S_NORMS[spec.output_aggregation(v)].fll}",
                f"  defuzzifier: {defuzz}", f"  default: {no_fire}",
                f"  lock-previous: {'true' if v.lock_previous else 'false'}"]
        out += [f"  term: {t.label} {term_text(spec, v, t)}" for t in v.own_terms]
    blocks = [("rules", spec.and_op, spec.or_op, spec.implication)] + \
        [(b.name, b.and_op, b.or_op, b.implication) for b in spec.blocks]
    for k, (name, and_op, or_op, imp) in enumerate(blocks):      # fuzzylite activates them in this order
        out += [f"RuleBlock: {name}", "  enabled: true", f"  conjunction: {AND_NAMES[and_op]}",
                f"  disjunction: {OR_NAMES[or_op]}", f"  implication: {T_NORMS[imp].fll}", "  activation: General"]
        out += [f"  rule: {t}" for t, r in zip(rules, spec.rules) if r.block == k]
    return "\n".join(out) + "\n"
