"""MATLAB Fuzzy Logic Toolbox `.fis` files: read into a rule-file document, write from a spec.

Read: `[System]` (Name, Type, And/Or/Imp/Agg/DefuzzMethod; counts are checked), `[InputN]` /
`[OutputN]` (Name, Range, `MFk='label':'type',[params]` in MATLAB's parameter order), `[Rules]`
rows `i1 i2 ..., o1 ... (weight) : connection` (also without the comma): a negative index is
NOT, 0 is "don't care" (an output 0: the rule does not conclude on it), connection 1 is AND,
2 is OR; fractional codes are fuzzylite's hedges (.05 somewhat, .2 very, .3 extremely, .4 very very).

AndMethod min / prod, OrMethod max / probor, ImpMethod min / prod, AggMethod max / sum /
probor, DefuzzMethod centroid / bisector / mom / som / lom; Type='sugeno' with output MFs
constant [c] / linear [c1 .. cn c0] and DefuzzMethod wtaver / wtsum (MATLAB's Sugeno output weighs
each rule once: aggregation sum, whatever ImpMethod and AggMethod say). Min implication with max
aggregation maps onto scikit-fuzzy exactly; the rest is evaluated by fuzzy.pointwise. An output
is no_fire = the middle of its range, which is what MATLAB's evalfis returns where no rule
fires. Outputs are sampled on 1001 points (MATLAB's evalfis uses 101 by default: a
discretisation difference, not a meaning one). NOT on a conclusion and custom membership
functions are refused.
"""
from __future__ import annotations

import re

from ... import limits
from ...errors import suggest
from ...yamlsource import Document
from ._common import (DEFAULT_POINTS, MATLAB_MFS, MATLAB_OTHER, TO_MATLAB, Builder, Unsupported, apply_extras,
                      extras_of, header_lines, named, num, number, numbers, read_extras)
from ._write import push_not, refuse_at, refuse_operators, refuse_term, system_location
from ..operators import AGGREGATIONS, IMPLICATIONS, S_NORMS, SUGENO_TERMS, T_NORMS
from ..operators import WEIGHTED as WEIGHTED_DEFUZZ
from ..spec import And, Is, Or, atoms

AND = {T_NORMS[k].fis: k for k in T_NORMS if T_NORMS[k].fis}
IMP = {T_NORMS[k].fis: k for k in IMPLICATIONS if T_NORMS[k].fis}
AGG = {S_NORMS[k].fis: k for k in AGGREGATIONS if S_NORMS[k].fis}
WEIGHTED = {m: k for k, (m, _) in WEIGHTED_DEFUZZ.items()}
SUGENO_MFS = {f.fis: k for k, f in SUGENO_TERMS.items()}
OR = {S_NORMS[k].fis: k for k in S_NORMS if S_NORMS[k].fis}
DEFUZZ = {"centroid": "centroid", "bisector": "bisector", "mom": "mom", "som": "som", "lom": "lom"}
_SECTION = re.compile(r"^\[(System|Input(\d+)|Output(\d+)|Rules)\]\s*$", re.I)   # MATLAB reads any case
# the keys MATLAB's writefis and fuzzylite's FisExporter write; any other key (a typo such as
# DefuzMethod) is refused rather than silently ignored
SYSTEM_KEYS = ("Name", "Type", "Version", "NumInputs", "NumOutputs", "NumRules", "AndMethod", "OrMethod",
               "ImpMethod", "AggMethod", "DefuzzMethod")
VARIABLE_KEYS = ("Name", "Range", "NumMFs", "Enabled", "LockRange")      # and MF1, MF2, ...
OUTPUT_KEYS = VARIABLE_KEYS + ("Default", "LockValid")
SECTIONS = "[System], [Input1], [Input2], ..., [Output1], ..., [Rules]"
_MF = re.compile(r"^'([^']*)'\s*:\s*'?([A-Za-z0-9_]+)'?\s*,\s*\[(.*)\]\s*$|^([^':]*)\s*:\s*'?([A-Za-z0-9_]+)'?\s*,"
                 r"\s*\[(.*)\]\s*$")
# MATLAB's readfis ignores the parameters past those a function takes (smf [a b c] is smf [a b])
_CANONICAL = {k.lower(): k for k in SYSTEM_KEYS + OUTPUT_KEYS}
FRACTION_HEDGES = {0.05: "somewhat", 0.2: "very", 0.3: "extremely", 0.4: "very very"}


def _unquote(s: str) -> str:
    s = s.strip()
    return s[1:-1] if len(s) >= 2 and s[0] == s[-1] == "'" else s


def read(path: str, text: str) -> Document:
    b = Builder(path, text, "fis")
    lines = text.split("\n")
    extras = read_extras(b, lines, ("%", "#"))
    system: dict = {}
    variables: list = []          # [kind, number, dict of key -> (value, line, col)]
    rules: list = []              # (line, text)
    current = None
    saw_rules = False
    where = None                  # what _check_key needs of the section being read
    for n, raw in enumerate(lines, 1):
        s = raw.strip()
        if not s or s[0] in "%#":
            continue
        m = _SECTION.match(s)
        if m:
            if m.group(1).lower() == "system":
                current = where = system
            elif m.group(1).lower() == "rules":
                current = rules
                saw_rules = True
            else:
                kind = "inputs" if m.group(2) else "outputs"
                current = {"_line": n}
                if len(variables) > 1000:
                    b.refuse(n, 1, "more than 1000 variables")
                where = (kind, int(m.group(2) or m.group(3)), current)
                variables.append(where)
            continue
        if s.startswith("[") and current is not rules:
            b.refuse(n, 1, f"unknown section {s[:60]!r}; a .fis file has the sections {SECTIONS}")
        if current is None:
            b.refuse(n, 1, "a line before the first section; a .fis file starts with [System]")
        if current is rules:
            rules.append((n, raw))
            continue
        key, sep, value = raw.partition("=")
        if not sep:
            b.refuse(n, 1, "expected Key=Value in this section")
        key = key.strip()
        key = _CANONICAL.get(key.lower(), "MF" + key[2:] if re.fullmatch(r"mf\d+", key, re.I) else key)
        vcol = len(key) + 1 + (len(raw) - len(raw.lstrip())) + 1 + (len(value) - len(value.lstrip()))
        _check_key(b, key, n, raw, where)
        if key in current:
            b.refuse(n, 1, f"'{key}' is given twice in this section")
        current[key] = (value.strip(), n, vcol)
    if not system:
        b.refuse(1, 1, "no [System] section; a .fis file starts with [System] (Name, Type, methods)")
    _system(b, system)
    names: dict = {"inputs": [], "outputs": []}
    for kind, k, props in sorted(variables, key=lambda x: (x[0] != "inputs", x[1])):
        names[kind].append(_variable(b, kind, k, props))
    for kind, count_key in (("inputs", "NumInputs"), ("outputs", "NumOutputs")):
        if count_key in system:
            value, n, col = system[count_key]
            if number(b, value, n, col, count_key) != len(names[kind]):
                b.warn(n, col, f"{count_key}={value} but the file has {len(names[kind])} [{kind[:-1].title()}N] "
                               "section(s); the sections are read (as MATLAB's readfis counts them)")
    if not saw_rules:
        b.refuse(len(lines), 1, "no [Rules] section; a .fis file ends with [Rules] and one row per rule")
    for n, raw in rules:
        _rule(b, raw, n, names)
    if "NumRules" in system:
        value, n, col = system["NumRules"]
        if number(b, value, n, col, "NumRules") != len(b.data["rules"]):
            b.warn(n, col, f"NumRules={value} but [Rules] has {len(b.data['rules'])} row(s); the rows are read "
                           "(as MATLAB's readfis counts them)")
    apply_extras(b, extras)
    return finish(b.document())


def _check_key(b: Builder, key: str, n: int, raw: str, where) -> None:
    """Refuse a key this section does not have, naming the section's keys."""
    if isinstance(where, dict):
        allowed, section = SYSTEM_KEYS, "[System]"
    else:
        kind, k, _ = where
        allowed = OUTPUT_KEYS if kind == "outputs" else VARIABLE_KEYS
        section = f"[{'Output' if kind == 'outputs' else 'Input'}{k}]"
        if re.fullmatch(r"MF\d+", key):
            return
    if key not in allowed:
        col = len(raw) - len(raw.lstrip()) + 1
        extra = ", MF1, MF2, ..." if section != "[System]" else ""
        b.refuse(n, col, f"unknown key {key[:60]!r} in {section}{suggest(key, allowed)}; its keys: "
                         f"{', '.join(allowed)}{extra}")


def _system(b: Builder, system: dict) -> None:
    if "Name" in system:
        value, n, col = system["Name"]
        b.data["name"] = _unquote(value)
        b.mark(("name",), n, col + (1 if value.startswith("'") else 0))
    typ = _unquote(system.get("Type", ("'mamdani'", 1, 1))[0]).lower()
    if typ not in ("mamdani", "sugeno"):
        value, n, col = system["Type"]
        b.refuse(n, col, f"Type={value}: a .fis system is Type='mamdani' or Type='sugeno'")
    b.sugeno = typ == "sugeno"
    ops = {}
    if b.sugeno:
        # MATLAB's Sugeno output is the weighted average (or sum) over the rules, each rule once,
        # whatever ImpMethod and AggMethod say (sugfis has only prod and sum): fuzzycloth's
        # default aggregation of a Sugeno system, sum, says the same
        b.data["kind"] = "sugeno"
        b.mark(("kind",), *system["Type"][1:])
    for key, table, op, default in (("ImpMethod", IMP, "implication", "min"), ("AggMethod", AGG, "aggregation", "max")):
        if key not in system or b.sugeno:
            continue
        value, n, col = system[key]
        v = _unquote(value)
        if v not in table:
            b.refuse(n, col, f"{key}={value}: supported: {', '.join(table)}")
        if table[v] != default:
            ops[op] = table[v]
            b.mark(("operators", op), n, col)
    for key, table, op, nearest in (("AndMethod", AND, "and", "min"), ("OrMethod", OR, "or", "max")):
        if key in system and _unquote(system[key][0]):        # '' (as fuzzylite writes): the default
            value, n, col = system[key]
            v = _unquote(value)
            if v not in table:
                b.refuse(n, col, f"{key}={value} is not one fuzzycloth evaluates; supported: "
                                 f"{', '.join(table)} (nearest: {nearest})")
            ops[op] = table[v]
            b.mark(("operators", op), n, col)
    if ops:
        b.data["operators"] = ops
    b.defuzz = None
    if "DefuzzMethod" in system:
        value, n, col = system["DefuzzMethod"]
        v = _unquote(value)
        allowed = WEIGHTED if b.sugeno else DEFUZZ
        if v not in allowed:
            what = "Sugeno" if b.sugeno else "Mamdani"
            b.refuse(n, col, f"DefuzzMethod={value} is not a {what} defuzzification; supported: {', '.join(allowed)}")
        b.defuzz = (v, n, col)


def _variable(b: Builder, kind: str, k: int, props: dict) -> str:
    line0 = props["_line"]
    if "Name" not in props:
        b.refuse(line0, 1, f"[{'Input' if kind == 'inputs' else 'Output'}{k}] has no Name=")
    value, n, col = props["Name"]
    written = _unquote(value)
    if written in b.titles:
        b.refuse(n, col, f"a second variable named '{limits.excerpt(written)}'; every variable needs its own name")
    ncol = col + (1 if value.startswith("'") else 0)
    name, title = named(b, written, set(b.data["inputs"]) | set(b.data["outputs"]), n, ncol,
                        "the input" if kind == "inputs" else "the output")
    b.titles.add(written)
    v: dict = {"universe": [0.0, 1.0], "terms": {}, "points": DEFAULT_POINTS}
    if title:
        v["title"] = title
    b.data[kind][name] = v
    b.mark((kind, name), n, col + (1 if value.startswith("'") else 0), key=True)
    if "Range" in props:
        value, n, col = props["Range"]
        inner = value.strip().lstrip("[").rstrip("]")
        nums = numbers(b, inner, n, col + 1, "Range")
        if len(nums) != 2:
            b.refuse(n, col, f"Range takes two numbers [low high]; got {len(nums)}")
        v["universe"] = [nums[0][0], nums[1][0]]
        b.mark((kind, name, "universe"), n, col)
    else:
        b.refuse(line0, 1, f"'{name}' has no Range=[low high]")
    if "Enabled" in props and _unquote(props["Enabled"][0]) not in ("1", "true"):
        value, n, col = props["Enabled"]
        b.refuse(n, col, f"Enabled={value}: a disabled variable has no scikit-fuzzy equivalent; remove it, or enable it")
    if kind == "outputs":
        lo, hi = v["universe"]
        v["no_fire"] = 0.5 * (lo + hi)     # MATLAB evalfis: the middle of the range where no rule fires
        b.mark((kind, name, "no_fire"), line0, 1)
        if "Default" in props:             # fuzzylite's extension of .fis: the value where no rule fires
            value, n, col = props["Default"]
            d = number(b, value, n, col, "Default", allow_nan=True)
            if d == d:
                v["no_fire"] = d
                b.mark((kind, name, "no_fire"), n, col)
            else:
                v.pop("no_fire")
        if "LockValid" in props and _unquote(props["LockValid"][0]) not in ("0", "false"):
            value, n, col = props["LockValid"]
            b.refuse(n, col, f"LockValid={value} keeps the previous output where no rule fires, a state scikit-fuzzy "
                             "does not keep; use LockValid=0 and Default=VALUE")
        if b.defuzz:
            v["defuzzify"] = b.defuzz[0]
            b.mark((kind, name, "defuzzify"), b.defuzz[1], b.defuzz[2])
    else:
        v["out_of_range"] = "clip"
    mfs = sorted(((int(key[2:]), val) for key, val in props.items() if re.fullmatch(r"MF\d+", key)),
                 key=lambda x: x[0])
    labels = []
    written_terms: set = set()
    for i, (value, n, col) in mfs:
        m = _MF.match(value)
        if not m:
            b.refuse(n, col, "a membership function reads MFk='label':'type',[parameters]")
        written, typ, ptext = (m.group(1), m.group(2), m.group(3)) if m.group(2) else \
            (m.group(4).strip(), m.group(5), m.group(6))
        b.count_term(n, col)
        lcol = col + (1 if value.startswith("'") else 0)
        taken = set(v["terms"]) | (written_terms & {written})
        label, title = named(b, written, taken, n, lcol, "the term", f" of '{limits.excerpt(v.get('title', name))}'")
        written_terms.add(written)
        pcol = col + value.find("[") + 1
        params = [p for p, _ in numbers(b, ptext, n, pcol, f"MF{i} '{label}'")]
        tcol = col + value.find(typ)
        if kind == "outputs" and getattr(b, "sugeno", False):
            if typ not in SUGENO_MFS:
                b.refuse(n, tcol, f"'{typ}' on an output of a Sugeno system; its output functions are "
                                  f"{', '.join(SUGENO_MFS)}")
            v["terms"][label] = {"shape": SUGENO_MFS[typ], "params": [float(p) for p in params]}
            b.mark((kind, name, "terms", label), n, col + (1 if value.startswith("'") else 0), key=True)
            b.mark((kind, name, "terms", label, "params"), n, pcol)
            labels.append(label)
            continue
        if typ in SUGENO_MFS:
            b.refuse(n, tcol, f"'{typ}' is a Sugeno output function; it needs Type='sugeno'")
        if typ in MATLAB_OTHER:
            b.refuse(n, tcol, f"'{typ}' is {MATLAB_OTHER[typ]}")
        if typ not in MATLAB_MFS:
            b.refuse(n, tcol, f"membership function '{typ}' has no scikit-fuzzy equivalent; supported: "
                              f"{', '.join(MATLAB_MFS)} (nearest for a custom one: trimf or trapmf)")
        count, shape, reorder = MATLAB_MFS[typ]
        if len(params) < count:
            b.refuse(n, pcol, f"{typ} takes {count} parameters, got {len(params)}")
        if len(params) > count:
            b.warn(n, pcol, f"{typ} takes {count} parameters; the {len(params) - count} after them "
                            f"({' '.join(f'{p:g}' for p in params[count:])}) are ignored, as MATLAB ignores them")
            params = params[:count]
        v["terms"][label] = {"shape": shape, "params": [float(p) for p in reorder(params)]}
        if title:
            v["terms"][label]["title"] = title
        b.mark((kind, name, "terms", label), n, col + (1 if value.startswith("'") else 0), key=True)
        b.mark((kind, name, "terms", label, "params"), n, pcol)
        labels.append(label)
    if "NumMFs" in props:
        value, n, col = props["NumMFs"]
        if number(b, value, n, col, "NumMFs") != len(labels):
            b.warn(n, col, f"NumMFs={value} but '{v.get('title', name)}' has {len(labels)} MF line(s); the lines "
                           "are read (as MATLAB's readfis counts them)")
    v["_labels"] = labels
    return name


def _code(b: Builder, text: str, n: int, col: int, kind: str, name: str, what: str):
    """(the term as a rule names it, or None; negated) of one rule code: fuzzylite's fractional
    codes are hedges (`very cold`: the rule loader derives that term)."""
    code = number(b, text, n, col, what)
    v = b.data[kind][name]
    whole = int(abs(code))
    frac = round(abs(code) - whole, 6)
    if whole == 0:
        if frac:
            b.refuse(n, col, f"{what} {text}: a hedge needs a term index")
        return None, False
    labels = v["_labels"]
    if whole > len(labels):
        b.refuse(n, col, f"{what} {text}: '{name}' has {len(labels)} membership functions (1..{len(labels)}, "
                         "negative for NOT, 0 for don't care)")
    label = labels[whole - 1]
    if frac:
        hedge = FRACTION_HEDGES.get(frac)
        if hedge is None:
            b.refuse(n, col, f"{what} {text}: the fraction .{str(frac)[2:]} is no FIS hedge (fuzzylite's: "
                             + ", ".join(f"{k:g} {h}" for k, h in FRACTION_HEDGES.items()) + "); use a whole index")
        label = f"{hedge} {label}"
    return label, code < 0


def _rule(b: Builder, raw: str, n: int, names: dict) -> None:
    i = len(b.data["rules"])
    b.count_rule(n, 1)
    what = f"rule {i + 1}"
    body, sep, conn = raw.partition(":")
    if not sep:
        b.refuse(n, 1, f"{what}: a rule row reads 'i1 i2 ..., o1 ... (weight) : 1|2'")
    m = re.search(r"\(([^)]*)\)\s*$", body)
    if not m:
        b.refuse(n, 1, f"{what}: the weight in parentheses is missing, as in '1 2, 1 (1) : 1'")
    weight = number(b, m.group(1), n, m.start(1) + 1, f"{what} weight")
    codes = [(t.group(0), t.start() + 1) for t in re.finditer(r"[^\s,]+", body[:m.start()])]
    n_in, n_out = len(names["inputs"]), len(names["outputs"])
    if "," in body[:m.start()]:
        left = body[:body.index(",")]
        n_left = len(left.split())
        if n_left != n_in or len(codes) - n_left != n_out:
            b.refuse(n, 1, f"{what}: {n_left} input code(s) and {len(codes) - n_left} output code(s); the file has "
                           f"{n_in} input(s) and {n_out} output(s)")
    elif len(codes) != n_in + n_out:
        b.refuse(n, 1, f"{what}: {len(codes)} codes; the file has {n_in} input(s) and {n_out} output(s)")
    c = conn.strip()
    ccol = len(body) + 2 + (len(conn) - len(conn.lstrip()))
    if c not in ("1", "2"):
        b.refuse(n, ccol, f"{what}: connection '{c}' must be 1 (AND) or 2 (OR)")
    atoms_text = []
    for (text, col), name in zip(codes[:n_in], names["inputs"]):
        label, neg = _code(b, text, n, col, "inputs", name, f"{what} input code")
        if label is not None:
            atoms_text.append(f"{name} is {'not ' if neg else ''}{label}")
    then = []
    for (text, col), name in zip(codes[n_in:], names["outputs"]):
        label, neg = _code(b, text, n, col, "outputs", name, f"{what} output code")
        if neg:
            b.refuse(n, col, f"{what}: output code {text} is NOT on a conclusion (the complement of the output's "
                             "term), which scikit-fuzzy has no equivalent for; conclude on a term whose shape is "
                             "that complement")
        if label is not None:
            then.append(f"{name} is {label}")
    if not atoms_text:
        b.refuse(n, 1, f"{what}: every input code is 0, a rule that always fires, which a fuzzycloth rule cannot "
                       "say; give it a condition")
    if not then:
        b.refuse(n, 1, f"{what}: every output code is 0; the rule concludes nothing")
    rule = {"if": (" and " if c == "1" else " or ").join(atoms_text), "then": " and ".join(then)}
    if weight != 1.0:
        rule["weight"] = weight
        b.mark(("rules", i, "weight"), n, m.start(1) + 1)
    b.data["rules"].append(rule)
    b.mark(("rules", i), n, 1)
    b.mark(("rules", i, "if"), n, 1)
    b.mark(("rules", i, "then"), n, 1)


def finish(doc: Document) -> Document:
    for kind in ("inputs", "outputs"):
        for v in doc.data[kind].values():
            v.pop("_labels", None)
    return doc


# --- writing ---------------------------------------------------------------------------------
AND_OUT = {k: f for f, k in AND.items()}
OR_OUT = {k: f for f, k in OR.items()}


def _flat(e, rule, spec):
    """The atoms of a condition a .fis row can hold (all joined by one of and / or, one
    term per input) and the connection, or a located refusal."""
    e = push_not(e, False, rule, spec)
    if isinstance(e, Is):
        return [e], 1
    op = And if isinstance(e, And) else Or
    out, stack = [], [e]
    while stack:
        x = stack.pop()
        if isinstance(x, op):
            stack += [x.right, x.left]
        elif isinstance(x, Is):
            out.append(x)
        else:
            refuse_at(rule.location, "this rule mixes 'and' and 'or'; a .fis rule row joins its terms by one of "
                                     "them: split it into several rules, or write .fll or .fcl, which keep it")
    return out, 1 if op is And else 2


def write(spec) -> str:
    defuzz = {o.defuzzify for o in spec.outputs}
    from ._write import refuse_extended
    refuse_extended(spec, "a .fis file")
    if len(defuzz) > 1:
        refuse_at(spec.outputs[1].location, "the outputs are defuzzified differently; a .fis file has one "
                                            "DefuzzMethod for all outputs: write .fll or .fcl instead")
    if spec.kind == "tsukamoto":
        refuse_at(system_location(spec), "a .fis file holds Mamdani and Sugeno systems, not Tsukamoto: write .fll")
    if spec.kind == "sugeno" and spec.aggregation != "sum":
        refuse_at(system_location(spec), f"MATLAB's Sugeno output weighs each rule once (aggregation sum); this file "
                                         f"joins rules on one term with {spec.aggregation}: write .fll")
    refuse_operators(spec, AND_OUT, OR_OUT, ".fis method")
    imp = T_NORMS[spec.implication].fis if spec.kind == "mamdani" else "prod"
    agg = S_NORMS[spec.aggregation].fis
    if agg is None:
        refuse_at(system_location(spec), f"aggregation {spec.aggregation} has no .fis AggMethod (max, sum, probor): "
                                         "write .fll or .fcl")
    extras = extras_of(spec)
    out = header_lines(spec, "%", "MATLAB FIS", extras)
    out += ["[System]", f"Name='{spec.name}'", f"Type='{spec.kind}'", "Version=2.0", f"NumInputs={len(spec.inputs)}",
            f"NumOutputs={len(spec.outputs)}", f"NumRules={len(spec.rules)}", f"AndMethod='{AND_OUT[spec.and_op]}'",
            f"OrMethod='{OR_OUT[spec.or_op]}'", f"ImpMethod='{imp}'", f"AggMethod='{agg}'",
            f"DefuzzMethod='{defuzz.pop()}'"]
    for kind, vs in (("Input", spec.inputs), ("Output", spec.outputs)):
        for k, v in enumerate(vs, 1):
            out += ["", f"[{kind}{k}]", f"Name='{v.shown}'", f"Range=[{num(v.universe[0])} {num(v.universe[1])}]",
                    f"NumMFs={len(v.own_terms)}"]
            for j, t in enumerate(v.own_terms, 1):
                if t.shape in SUGENO_TERMS:
                    out.append(f"MF{j}='{t.shown}':'{SUGENO_TERMS[t.shape].fis}',[{' '.join(num(p) for p in t.params)}]")
                    continue
                if t.shape not in TO_MATLAB:
                    refuse_term(spec, v, t, "MATLAB")
                mf, f = TO_MATLAB[t.shape]
                out.append(f"MF{j}='{t.shown}':'{mf}',[{' '.join(num(p) for p in f(list(t.params)))}]")
    out += ["", "[Rules]"]
    index = {v.name: {t.label: j for j, t in enumerate(v.own_terms, 1)} for v in spec.inputs + spec.outputs}
    fraction = {h: k for k, h in FRACTION_HEDGES.items()}
    for r in spec.rules:
        found, conn = _flat(r.antecedent, r, spec)
        codes = {}
        for a in found:
            if a.variable in codes:
                refuse_at(r.location, f"this rule names '{a.variable}' twice; a .fis row has one code per input: "
                                      "split it into several rules, or write .fll or .fcl")
            code = index[a.variable][a.base if a.hedges else a.term] if a.base or not a.hedges else None
            if a.hedges and (code is None or " ".join(a.hedges) not in fraction):
                refuse_at(r.location, f"this rule says '{a}'; a .fis rule code holds the hedges "
                                      f"{', '.join(fraction)} of a term only (fuzzylite's fractional codes): "
                                      "write .fll, .fcl or fuzzycloth YAML, which hold it")
            if a.hedges:
                code = round(code + fraction[" ".join(a.hedges)], 6)
            codes[a.variable] = -code if a.negated else code
        outs = {c.variable: index[c.variable][c.term] for c in r.consequents}
        row = " ".join(num(codes.get(v.name, 0)) for v in spec.inputs) + ", " + \
            " ".join(str(outs.get(v.name, 0)) for v in spec.outputs)
        out.append(f"{row} ({num(r.weight)}) : {conn}")
    return "\n".join(out) + "\n"
