"""IEC 61131-7 Fuzzy Control Language (`.fcl`, also jFuzzyLogic's and fuzzylite's): read into
a rule-file document, write from a spec (in the dialect fuzzylite writes and reads).

Read: one FUNCTION_BLOCK with VAR_INPUT / VAR_OUTPUT, FUZZIFY (RANGE, TERM), DEFUZZIFY
(RANGE, TERM, METHOD, ACCU, DEFAULT, LOCK) and one RULEBLOCK (AND, OR, ACT, ACCU,
`RULE n : IF ... THEN ... [WITH w]`, with fuzzylite's hedges). Terms: point lists `(x, y) ...`
(a triangle, trapezoid or shoulder as trimf / trapmf, any other as a discrete term); fuzzylite's
term classes (`Triangle 0 5 10`, `Cosine 0.5 0.2`, ...); jFuzzyLogic's
`trian`, `trape`, `gauss`, `gbell`, `sigm`. METHOD COG / COA / MM (MOM) / LM (SOM) /
RM (LOM), COGS (singletons `TERM t := 3.2;`: a Sugeno system, weighted average); AND MIN / PROD;
OR MAX / ASUM; ACT MIN / PROD; ACCU MAX / ASUM / SUM / BSUM / NSUM; DEFAULT v -> no_fire v (nan:
NaN where no rule fires). Other norms and several rule blocks are refused.
"""
from __future__ import annotations

import math
import re

from ...errors import suggest
from ...yamlsource import Document
from ..operators import S_NORMS, T_NORMS, default_aggregation
from ._common import (DEFAULT_POINTS, Builder, Unsupported, apply_extras, discrete_term, extras_of,
                      fuzzylite_rule, fuzzylite_term, header_lines, num, number, numbers, read_extras)

FCL_DEFUZZIFIERS = {"COG": "centroid", "COA": "bisector", "MM": "mom", "MOM": "mom", "LM": "som", "SOM": "som",
           "RM": "lom", "LOM": "lom"}
AND = {T_NORMS[k].fcl: k for k in T_NORMS if T_NORMS[k].fcl}
OR = {S_NORMS[k].fcl: k for k in S_NORMS if S_NORMS[k].fcl}
ACT = {T_NORMS[k].fcl: k for k in T_NORMS if T_NORMS[k].fcl}
ACCU = {S_NORMS[k].fcl: k for k in S_NORMS if S_NORMS[k].fcl}
SINGLETONS = "COGS"        # centre of gravity of singletons: the weighted average of constant terms
_COLON_WORDS = {"ACCU", "METHOD", "AND", "OR", "ACT", "LOCK", "ENABLED"}
JFUZZY = {"TRIAN": ("Triangle", 3), "TRAPE": ("Trapezoid", 4), "GAUSS": ("Gaussian", 2)}


def _strip_comments(text: str) -> str:
    """Comments (* ... *), // ... and # ... replaced by spaces (lines and columns kept)."""
    text = re.sub(r"\(\*.*?\*\)|/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.S)
    return re.sub(r"(//|#)[^\n]*", lambda m: " " * len(m.group(0)), text)


def read(path: str, text: str) -> Document:
    b = Builder(path, text, "fcl")
    raw_lines = text.split("\n")
    extras = read_extras(b, raw_lines, ("//", "#"))
    lines = _strip_comments(text).split("\n")
    block = None          # (kind, name, first line)
    pending: dict = {}
    blocks_seen = {"FUNCTION_BLOCK": 0, "RULEBLOCK": 0}
    declared = {"inputs": [], "outputs": []}
    ops: dict = {}
    for n, line in enumerate(lines, 1):
        s = line.strip()
        if not s:
            continue
        col = len(line) - len(line.lstrip()) + 1
        body = s[:-1].rstrip() if s.endswith(";") else s
        if not body:            # an empty statement ';'
            continue
        head = body.split(None, 1)
        m = re.match(r"([A-Za-z_][A-Za-z0-9_]*)\s*(:(?!=).*)$", body)
        if m and m.group(1).upper() in _COLON_WORDS:     # 'ACCU:MAX' as jFuzzyLogic files write it
            head = [m.group(1), m.group(2)]
        word = head[0].upper()
        rest = head[1] if len(head) > 1 else ""
        rcol = col + (s.find(rest) if rest else len(s))
        opening = {"VAR_INPUT": "END_VAR", "VAR_OUTPUT": "END_VAR", "FUZZIFY": "END_FUZZIFY",
                   "DEFUZZIFY": "END_DEFUZZIFY", "RULEBLOCK": "END_RULEBLOCK"}
        if word in opening and block is not None:
            b.refuse(n, col, f"{word} inside the block opened at line {block[2]}; close that one first "
                             f"({block[3]})")
        if word in opening.values() and (block is None or block[3] != word):
            b.refuse(n, col, f"{word} closes no open block" + (f"; the block opened at line {block[2]} ends with "
                                                               f"{block[3]}" if block else ""))
        if word in ("FUNCTION_BLOCK", "END_FUNCTION_BLOCK"):
            if word == "FUNCTION_BLOCK":
                blocks_seen[word] += 1
                if blocks_seen[word] > 1:
                    b.refuse(n, col, "a second FUNCTION_BLOCK; one file holds one fuzzy system")
                if rest:
                    b.data["name"] = rest.strip()
                    b.mark(("name",), n, rcol)
            continue
        if word in ("VAR_INPUT", "VAR_OUTPUT"):
            block = ("inputs" if word == "VAR_INPUT" else "outputs", None, n, "END_VAR")
            continue
        if word == "END_VAR":
            block = None
            continue
        if word in ("FUZZIFY", "DEFUZZIFY"):
            kind = "inputs" if word == "FUZZIFY" else "outputs"
            name = rest.strip()
            if name not in declared[kind]:
                b.refuse(n, rcol, f"{word} {name}: '{name}' is not declared in "
                                  f"{'VAR_INPUT' if kind == 'inputs' else 'VAR_OUTPUT'}"
                                  + (f"; declared: {', '.join(declared[kind])}" if declared[kind] else ""))
            if name in b.data[kind]:
                b.refuse(n, rcol, f"a second {word} {name}")
            block = (kind, name, n, "END_" + word)
            pending = {"terms": [], "range": None}
            v = {"universe": [0.0, 1.0], "terms": {}}
            if kind == "outputs":
                v["points"] = DEFAULT_POINTS
            else:
                v["out_of_range"] = "clip"
            b.data[kind][name] = v
            b.mark((kind, name), n, rcol, key=True)
            continue
        if word in ("END_FUZZIFY", "END_DEFUZZIFY"):
            if block is None or block[1] is None:
                b.refuse(n, col, f"{word} without its block")
            _finish_variable(b, block, pending)
            block = None
            continue
        if word == "RULEBLOCK":
            blocks_seen[word] += 1
            if blocks_seen[word] > 1:
                b.refuse(n, col, "a second RULEBLOCK: several rule blocks have no scikit-fuzzy equivalent (one "
                                 "system, one rule base); merge them into one RULEBLOCK")
            block = ("rules", rest, n, "END_RULEBLOCK")
            continue
        if word == "END_RULEBLOCK":
            block = None
            continue
        if word == "ENABLED" and block is not None:
            value = (_value_after(body, ":") or "").upper()
            if value != "TRUE":
                b.refuse(n, col, f"ENABLED : {value}: a disabled block has no scikit-fuzzy equivalent; remove it, "
                                 "or enable it")
            continue
        if block is None:   # before any FUNCTION_BLOCK the file is not known to be FCL: nothing of it is quoted
            what = f"'{head[0]}'" if blocks_seen["FUNCTION_BLOCK"] else "a statement (not quoted: no FUNCTION_BLOCK yet)"
            b.refuse(n, col, f"{what} outside any block; FCL has FUNCTION_BLOCK, VAR_INPUT, VAR_OUTPUT, "
                             "FUZZIFY, DEFUZZIFY and RULEBLOCK")
        kind = block[0]
        if block[1] is None and kind in ("inputs", "outputs"):      # VAR_INPUT / VAR_OUTPUT declarations
            name, sep, typ = body.partition(":")
            if not sep:
                b.refuse(n, col, "a declaration reads 'name : REAL;'")
            declared[kind].append(name.strip())
            continue
        if kind == "rules":
            _ruleblock_line(b, word, body, s, n, col, ops)
            continue
        _variable_line(b, block, pending, word, body, s, n, col, rest, rcol)
    if block is not None:
        b.refuse(block[2], 1, f"this block is never closed; end it with {block[3]}")
    accu = getattr(b, "fcl_accu", None)
    if accu is not None and accu[0] != default_aggregation(b.data.get("kind", "mamdani")):
        ops["aggregation"] = accu[0]
        b.mark(("operators", "aggregation"), accu[1], accu[2])
    if ops:
        b.data["operators"] = ops
    for kind in ("inputs", "outputs"):
        missing = [x for x in declared[kind] if x not in b.data[kind]]
        if missing:
            b.refuse(1, 1, f"{', '.join(missing)} declared but with no "
                           f"{'FUZZIFY' if kind == 'inputs' else 'DEFUZZIFY'} block")
    apply_extras(b, extras)
    return b.document()


def _value_after(body: str, sep: str):
    key, found, value = body.partition(sep)
    return value.strip() if found else None


def _ruleblock_line(b, word, body, s, n, col, ops) -> None:
    if word == "RULE":
        m = re.match(r"\s*RULE\s+[^:]*:\s*", s, re.I)
        if not m:
            b.refuse(n, col, "a rule reads 'RULE n : IF ... THEN ...;'")
        text = s[m.end():]
        text = text[:-1].rstrip() if text.endswith(";") else text
        then = re.search(r"\bTHEN\b", text, re.I)
        if then and "," in text[then.end():]:     # jFuzzyLogic: 'THEN a IS x, b IS y' concludes on both
            text = text[:then.end()] + re.sub(r"\s*,\s*", " and ", text[then.end():])
        if then:                                  # jFuzzyLogic: 'THEN (a IS x)': a conclusion in parentheses
            paren = re.fullmatch(r"(\s*)\(([^()]*)\)(\s*(?:WITH\s+\S+)?\s*)", text[then.end():], re.I)
            if paren:                             # (blanked, not removed: the columns stay the file's)
                text = text[:then.end()] + paren.group(1) + " " + paren.group(2) + " " + paren.group(3)
        fuzzylite_rule(b, text, n, col + m.end())
        return
    value = _value_after(body, ":")
    vcol = col + s.find(":") + 1 + (len(s[s.find(":") + 1:]) - len(s[s.find(":") + 1:].lstrip()))
    v = (value or "").upper()
    if word == "AND":
        if v not in AND:
            b.refuse(n, vcol, f"AND : {value} is not one fuzzycloth evaluates; supported: {', '.join(AND)}")
        ops["and"] = AND[v]
        b.mark(("operators", "and"), n, vcol)
    elif word == "OR":
        if v not in OR:
            b.refuse(n, vcol, f"OR : {value} is not one fuzzycloth evaluates; supported: {', '.join(OR)}")
        ops["or"] = OR[v]
        b.mark(("operators", "or"), n, vcol)
    elif word == "ACT":
        if v not in ACT:
            b.refuse(n, vcol, f"ACT : {value} is not one fuzzycloth evaluates; supported: {', '.join(ACT)}")
        if ACT[v] != "min":
            ops["implication"] = ACT[v]
            b.mark(("operators", "implication"), n, vcol)
    elif word == "ACCU":
        _accu(b, v, value, n, vcol)
    else:
        b.refuse(n, col, f"unknown RULEBLOCK statement '{word}'; a rule block has AND, OR, ACT, ACCU and RULE")


def _accu(b, v, value, n, vcol):
    """An ACCU (of the rule block or of an output): one aggregation for the whole system."""
    if v not in ACCU:
        b.refuse(n, vcol, f"ACCU : {value} is not one fuzzycloth evaluates; supported: {', '.join(ACCU)}")
    seen = getattr(b, "fcl_accu", None)
    if seen is not None and seen[0] != ACCU[v]:
        b.refuse(n, vcol, f"ACCU : {value} where line {seen[1]} has another; fuzzycloth has one aggregation per system")
    b.fcl_accu = (ACCU[v], n, vcol)


def _variable_line(b, block, pending, word, body, s, n, col, rest, rcol) -> None:
    kind, name, _, _ = block
    v = b.data[kind][name]
    base = (kind, name)
    if word == "RANGE":
        value = _value_after(body, ":=")
        if value is None:
            b.refuse(n, col, "RANGE reads 'RANGE := (low .. high);'")
        vcol = col + s.find(":=") + 2
        inner = value.strip().lstrip("(").rstrip(")").replace("..", " ")
        nums = numbers(b, inner, n, vcol, "RANGE")
        if len(nums) != 2:
            b.refuse(n, vcol, "RANGE takes two numbers: (low .. high)")
        v["universe"] = [nums[0][0], nums[1][0]]
        pending["range"] = (n, vcol)
        b.mark(base + ("universe",), n, vcol)
    elif word == "TERM":
        m = re.match(r"\s*TERM\s+([A-Za-z_][A-Za-z0-9_]*)\s*:=\s*", s, re.I)
        if not m:
            b.refuse(n, col, "a term reads 'TERM name := definition;'")
        definition = s[m.end():].rstrip().rstrip(";").rstrip()
        b.count_term(n, col)
        pending["terms"].append((m.group(1), definition, n, col + m.start(1) - (len(s) - len(s.lstrip())) ,
                                 col + m.end() - (len(s) - len(s.lstrip()))))
    elif kind == "outputs" and word == "METHOD":
        value = (_value_after(body, ":") or "").upper()
        vcol = col + s.find(":") + 1
        if value == SINGLETONS:
            b.data["kind"] = "sugeno"
            b.mark(("kind",), n, vcol)
            v["defuzzify"] = "wtaver"
            b.mark(base + ("defuzzify",), n, vcol)
            return
        if value not in FCL_DEFUZZIFIERS:
            b.refuse(n, vcol, f"METHOD : {value} is not one scikit-fuzzy has; supported: COG, COA, MM, LM, RM")
        v["defuzzify"] = FCL_DEFUZZIFIERS[value]
        b.mark(base + ("defuzzify",), n, vcol)
    elif kind == "outputs" and word == "ACCU":
        value = _value_after(body, ":") or ""
        _accu(b, value.upper(), value, n, col + s.find(":") + 1)
    elif kind == "outputs" and word == "DEFAULT":
        value = _value_after(body, ":=")
        if value is None:
            b.refuse(n, col, "DEFAULT reads 'DEFAULT := value;'")
        vcol = col + s.find(":=") + 2
        first = value.split("|")[0].strip()
        d = number(b, first, n, vcol, "DEFAULT", allow_nan=True)
        v["no_fire"] = d if d == d else "nan"        # nan: NaN where no rule fires
        b.mark(base + ("no_fire",), n, vcol)
    elif kind == "outputs" and word == "LOCK":
        value = (_value_after(body, ":") or "").upper()
        if "PREVIOUS" in value or "VALID" in value:
            b.refuse(n, col, "LOCK : PREVIOUS keeps the previous output where no rule fires, a state scikit-fuzzy "
                             "does not keep; remove it and give DEFAULT := value")
    else:
        allowed = ["RANGE", "TERM", "END_FUZZIFY"] if kind == "inputs" else \
            ["RANGE", "TERM", "METHOD", "ACCU", "DEFAULT", "LOCK", "END_DEFUZZIFY"]
        b.refuse(n, col, f"unknown statement '{word[:60]}'{suggest(word, allowed)} in "
                         f"{'FUZZIFY' if kind == 'inputs' else 'DEFUZZIFY'} {name}; it has {', '.join(allowed)}")


def _extent(definition: str) -> list[float]:
    """The x values a term spans, as jFuzzyLogic estimates a universe without RANGE: the points'
    x, a triangle's or trapezoid's feet, mean -/+ 4 sigma of a Gaussian; [] for other terms."""
    try:
        if definition.startswith("("):
            return [float(x) for x in re.findall(r"\(\s*([-+0-9.eE]+)\s*,", definition)]
        parts = definition.split()
        cls, nums = parts[0].upper(), [float(x) for x in parts[1:]]
    except (ValueError, IndexError):
        return []
    if cls in ("TRIAN", "TRAPE", "TRIANGLE", "TRAPEZOID") and nums:
        return [min(nums), max(nums)]
    if cls in ("GAUSS", "GAUSSIAN") and len(nums) == 2:
        return [nums[0] - 4 * abs(nums[1]), nums[0] + 4 * abs(nums[1])]
    return []


def _singleton(definition: str):
    """The value of a singleton term (`TERM t := 3.2;`), else None."""
    try:
        return float(definition)
    except ValueError:
        return None


def _finish_variable(b: Builder, block, pending) -> None:
    kind, name, line0, _ = block
    v = b.data[kind][name]
    base = (kind, name)
    if pending["range"] is None:
        xs = []
        singletons = [_singleton(d) for _, d, _, _, _ in pending["terms"]]
        for label, definition, n, lcol, dcol in pending["terms"]:
            xs += _extent(definition)
        how = "as jFuzzyLogic does"
        if kind == "outputs" and singletons and all(x is not None and math.isfinite(x) for x in singletons):
            xs = singletons        # a singleton output: its values (one value: that value +- 0.5)
            if min(xs) == max(xs):
                xs = [xs[0] - 0.5, xs[0] + 0.5]
                how = "its one singleton value +- 0.5"
        if not xs or len(xs) < 2 or min(xs) == max(xs):
            b.refuse(line0, 1, f"'{name}' has no RANGE; give 'RANGE := (low .. high);'")
        v["universe"] = [min(xs), max(xs)]
        b.warn(line0, 1, f"'{name}' has no RANGE; its universe is taken from its terms, {how}: "
                         f"[{min(xs):g}, {max(xs):g}]")
    universe = tuple(v["universe"])
    for label, definition, n, lcol, dcol in pending["terms"]:
        if label in v["terms"]:
            b.refuse(n, lcol, f"duplicate term '{label}' in '{name}'; term labels must be unique within a variable")
        try:
            if definition.startswith("("):
                pts = re.findall(r"\(\s*([^,()]+?)\s*,\s*([^,()]+?)\s*\)", definition)
                if not pts or "".join(f"({x},{y})" for x, y in pts).replace(" ", "") != definition.replace(" ", ""):
                    b.refuse(n, dcol, f"term '{label}': points read '(x, y) (x, y) ...'")
                flat = []
                for x, y in pts:
                    flat += [number(b, x, n, dcol, f"term '{label}'"), number(b, y, n, dcol, f"term '{label}'")]
                if not any(flat[1::2]):         # jFuzzyLogic reads a term that is 0 everywhere; it never fires
                    b.warn(n, dcol, f"term '{label}' of '{name}' is 0 at every point, so no rule can use it; it is "
                                    "left out (a rule that names it is refused)")
                    continue
                shape, params = discrete_term(flat, universe)
            else:
                parts = definition.split(None, 1)
                if not parts:
                    b.refuse(n, dcol, f"term '{label}' of '{name}' has no definition; a term reads 'TERM name := "
                                      "Class p1 p2 ...;' (e.g. Triangle 0 5 10) or 'TERM name := (x, y) (x, y) ...;'")
                cls = parts[0]
                params = [p for p, _ in numbers(b, parts[1] if len(parts) > 1 else "", n, dcol, f"term '{label}'",
                                                allow_inf=True)]
                if cls.upper() in JFUZZY:
                    cls = JFUZZY[cls.upper()][0]
                elif cls.upper() == "GBELL":       # jFuzzyLogic: gbell a b mean
                    cls, params = "Bell", ([params[2], params[0], params[1]] if len(params) == 3 else params)
                elif cls.upper() == "SIGM":        # jFuzzyLogic: sigm gain center
                    cls, params = "Sigmoid", ([params[1], params[0]] if len(params) == 2 else params)
                elif cls.upper() == "SINGLETON" or re.fullmatch(r"[-+0-9.eE]+", cls):
                    value = params[0] if cls.upper() == "SINGLETON" and len(params) == 1 else \
                        (number(b, cls, n, dcol, f"term '{label}'") if len(parts) == 1 else None)
                    if kind != "outputs" or value is None:
                        b.refuse(n, dcol, f"term '{label}' is a singleton, which only a Takagi-Sugeno output "
                                          "(METHOD : COGS) has: 'TERM name := value;'")
                    v["terms"][label] = {"shape": "constant", "params": [float(value)]}
                    b.mark(base + ("terms", label), n, lcol, key=True)
                    b.mark(base + ("terms", label, "params"), n, dcol)
                    continue
                shape, params = fuzzylite_term(cls, params, universe)
        except Unsupported as e:
            b.refuse(n, dcol, f"term '{label}' of '{name}': {e}")
        v["terms"][label] = {"shape": shape, "params": [float(p) for p in params]}
        b.mark(base + ("terms", label), n, lcol, key=True)
        b.mark(base + ("terms", label, "params"), n, dcol)


# --- writing ---------------------------------------------------------------------------------
METHOD_OUT = {"centroid": "COG", "bisector": "COA", "mom": "MM", "som": "LM", "lom": "RM"}
AND_OUT = {k: f for f, k in AND.items()}
OR_OUT = {k: f for f, k in OR.items()}


def write(spec) -> str:
    from ._write import rule_texts
    from ._write import refuse_extended
    refuse_extended(spec, "an FCL file")
    from .fll import term_text
    rules = rule_texts(spec)
    extras = extras_of(spec, no_fire_in_file=True)
    out = header_lines(spec, "//", "IEC 61131-7 FCL", extras)
    out += ["", f"FUNCTION_BLOCK {spec.name}", "", "VAR_INPUT"]
    out += [f"  {v.name}: REAL;" for v in spec.inputs]
    out += ["END_VAR", "", "VAR_OUTPUT"]
    out += [f"  {v.name}: REAL;" for v in spec.outputs]
    out += ["END_VAR", ""]
    for v in spec.inputs:
        out += [f"FUZZIFY {v.name}", f"  RANGE := ({num(v.universe[0])} .. {num(v.universe[1])});"]
        out += [f"  TERM {t.label} := {term_text(spec, v, t)};" for t in v.own_terms]
        out += ["END_FUZZIFY", ""]
    from ._write import refuse_at, refuse_operators, system_location
    if spec.kind == "tsukamoto" or (spec.kind == "sugeno" and any(o.defuzzify != "wtaver" for o in spec.outputs)):
        refuse_at(system_location(spec), f"FCL holds Mamdani systems and Sugeno ones with constant terms and a "
                                         f"weighted average (METHOD : COGS), not this {spec.kind} one: write .fll")
    refuse_operators(spec, AND_OUT, OR_OUT, "FCL operator")
    accu = S_NORMS[spec.aggregation].fcl
    if accu is None:
        refuse_at(system_location(spec), f"aggregation {spec.aggregation} has no FCL ACCU ({', '.join(ACCU)}): "
                                         "write .fll")
    for v in spec.outputs:
        out += [f"DEFUZZIFY {v.name}", f"  RANGE := ({num(v.universe[0])} .. {num(v.universe[1])});"]
        for t in v.own_terms:
            if t.shape == "linear":
                refuse_at(t.location, f"term '{t.label}' of '{v.name}' is linear, which FCL has no term for: "
                                      "write .fll or .fis")
            text = num(t.params[0]) if t.shape == "constant" else term_text(spec, v, t)
            out.append(f"  TERM {t.label} := {text};")
        method = SINGLETONS if spec.kind == "sugeno" else METHOD_OUT[v.defuzzify]
        no_fire = "nan" if v.no_fire is None or v.no_fire != v.no_fire else num(v.no_fire)
        out += [f"  METHOD : {method};", f"  ACCU : {accu};", f"  DEFAULT := {no_fire};", "END_DEFUZZIFY", ""]
    out += ["RULEBLOCK rules", f"  AND : {AND_OUT[spec.and_op]};", f"  OR : {OR_OUT[spec.or_op]};",
            f"  ACT : {T_NORMS[spec.implication].fcl};"]
    out += [f"  RULE {i} : {r}" for i, r in enumerate(rules, 1)]   # as fuzzylite writes it (no ";")
    out += ["END_RULEBLOCK", "", "END_FUNCTION_BLOCK"]
    return "\n".join(out) + "\n"
