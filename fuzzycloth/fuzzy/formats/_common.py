"""What the three foreign readers share: a located document under construction, bounded
number parsing, and the mapping of MATLAB and fuzzylite membership functions (and hedges)
onto the scikit-fuzzy shapes of `fuzzycloth.fuzzy.membership`.

A reader never builds a FuzzySystemSpec itself: it fills the same data a YAML rule file
gives (`format: fuzzycloth/rules`, inputs, outputs, rules) and remembers the line and column
of every piece in the user's file, so the rule loader's two stages (form, then meaning) run
unchanged and point into the .fis/.fll/.fcl file. What scikit-fuzzy cannot represent
faithfully is refused here, with one located message naming the construct and the nearest
supported alternative.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np

from ... import limits
from ...errors import InputError, Location, Problem
from ...yamlsource import Document
from ..membership import SHAPES

FORMAT = "fuzzycloth/rules"
EXTRAS_MARK = "fuzzycloth:"          # header comment carrying what the format itself cannot say
DEFAULT_POINTS = 1001
EXTRAS_CHARS = 200_000               # longest extras comment read


class Builder:
    """The rule-file data of a foreign file and the location of every piece of it."""

    def __init__(self, path: str, text: str, kind: str):
        self.path, self.text, self.kind = path, text, kind
        self.data: dict = {"format": FORMAT, "version": 1, "inputs": {}, "outputs": {}, "rules": []}
        self.value_marks: dict = {}
        self.key_marks: dict = {}
        self.warnings: list[Problem] = []
        self.terms = 0
        self.derived: list = []      # (section, variable, new label, hedge, label) of hedged terms

    # -- locations -------------------------------------------------------------------------
    def loc(self, line: int, col: int = 1) -> Location:
        return Location(self.path, line, col)

    def mark(self, keypath: tuple, line: int, col: int, *, key: bool = False) -> None:
        (self.key_marks if key else self.value_marks)[tuple(keypath)] = (line, col)
        if key and tuple(keypath) not in self.value_marks:
            self.value_marks[tuple(keypath)] = (line, col)

    def refuse(self, line: int, col: int, message: str):
        raise InputError(Problem(self.loc(line, col), message))

    def warn(self, line: int, col: int, message: str) -> None:
        self.warnings.append(Problem(self.loc(line, col), message, "warning"))

    # -- budgets, counted while reading (before any membership is sampled) -----------------
    def count_term(self, line: int, col: int) -> None:
        self.terms += 1
        if self.terms > limits.TERMS.value:
            self.refuse(line, col, limits.TERMS.exceeded("the terms up to here", self.terms))

    def count_rule(self, line: int, col: int) -> None:
        if len(self.data["rules"]) >= limits.RULES.value:
            self.refuse(line, col, limits.RULES.exceeded("the rule list", len(self.data["rules"]) + 1))

    def document(self) -> Document:
        clamp_shoulders(self)
        doc = Document(self.path, self.data, self.value_marks, self.key_marks, self.text)
        doc.foreign_warnings = list(self.warnings)
        doc.foreign_hedged = {(var, label) for _, var, _, _, label in self.derived}
        return doc


def number(b: Builder, text: str, line: int, col: int, what: str, *, allow_nan: bool = False) -> float:
    """A finite number within the loader's magnitude limits, or a located refusal."""
    t = text.strip()
    if len(t) > 64:
        b.refuse(line, col, f"{what}: '{limits.excerpt(t)}' is not a number")
    try:
        v = float(t)
    except ValueError:
        b.refuse(line, col, f"{what}: '{limits.excerpt(t)}' is not a number")
    if v != v and allow_nan:
        return v
    if not math.isfinite(v):
        b.refuse(line, col, f"{what}: {t} is not allowed; numbers must be finite")
    if abs(v) > limits.NUMBER_MAGNITUDE.value:
        b.refuse(line, col, f"{what}: {limits.NUMBER_MAGNITUDE.exceeded('the magnitude of ' + t, abs(v))}")
    if v != 0 and abs(v) < limits.NUMBER_TINY.value:
        b.refuse(line, col, f"{what}: {t} is smaller in magnitude than the limit number_tiny = "
                            f"{limits.NUMBER_TINY.value:g}; write 0 or a larger number")
    return v


NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf)", re.I)


def numbers(b: Builder, text: str, line: int, col: int, what: str) -> list[tuple[float, int]]:
    """Every whitespace/comma separated number of `text` with its column."""
    out = []
    for m in re.finditer(r"[^\s,;]+", text):
        if len(out) > 2 * limits.RULE_ATOMS.value:
            b.refuse(line, col + m.start(), f"{what}: more than {2 * limits.RULE_ATOMS.value} numbers; no "
                                            "membership function takes so many")
        out.append((number(b, m.group(0), line, col + m.start(), what), col + m.start()))
    return out


# --- extras: a header comment with what the format cannot say ----------------------------------
def read_extras(b: Builder, lines: list[str], prefixes: tuple[str, ...]) -> dict:
    """The JSON object of a `<comment> fuzzycloth: {...}` header line written by fuzzycloth,
    or {}. Only settings the format has no place for are read from it (points per variable,
    no_fire, out_of_range, unit, descriptions, rule names); names it gives that the file does not
    have are ignored."""
    for i, raw in enumerate(lines[:40], 1):
        s = raw.strip()
        for p in prefixes:
            if s.startswith(p) and s[len(p):].strip().startswith(EXTRAS_MARK):
                body = s[len(p):].strip()[len(EXTRAS_MARK):].strip()
                if len(body) > EXTRAS_CHARS:
                    b.refuse(i, 1, f"the fuzzycloth settings comment is longer than {EXTRAS_CHARS} characters")
                try:
                    extras = json.loads(body)
                except ValueError as e:
                    b.refuse(i, 1, f"the '{EXTRAS_MARK}' comment is not valid JSON ({e.msg}); "
                                   "delete the line or restore it as fuzzycloth wrote it")
                if not isinstance(extras, dict):
                    b.refuse(i, 1, f"the '{EXTRAS_MARK}' comment must hold a JSON object")
                extras["_line"] = i
                return extras
    return {}


def apply_extras(b: Builder, extras: dict) -> None:
    """Put the extras' settings into the data (only for variables the file has)."""
    if not extras:
        return
    line = extras.get("_line", 1)
    d = b.data
    if isinstance(extras.get("description"), str):
        d["description"] = extras["description"]
        b.mark(("description",), line, 1)
    for section in ("inputs", "outputs"):
        given = extras.get(section)
        if not isinstance(given, dict):
            continue
        for name, settings in given.items():
            if name not in d[section] or not isinstance(settings, dict):
                continue
            v = d[section][name]
            for key in ("points", "no_fire", "out_of_range", "description", "unit", "observe"):
                if key in settings:
                    if settings[key] is None:
                        v.pop(key, None)
                    else:
                        v[key] = settings[key]
                        b.mark((section, name, key), line, 1)
            if "points" in settings:
                v.pop("resolution", None)
    names = extras.get("rule_names")
    if isinstance(names, list) and len(names) == len(d["rules"]):
        for r, n in zip(d["rules"], names):
            if isinstance(n, str) and n:
                r["name"] = n


def extras_of(spec, *, points_in_file: bool = False, no_fire_in_file: bool = False,
              out_of_range_in_file: bool = False) -> dict:
    """The settings of `spec` a format cannot hold, for the header comment."""
    out: dict = {}
    if spec.description:
        out["description"] = spec.description
    for section, vs in (("inputs", spec.inputs), ("outputs", spec.outputs)):
        sec = {}
        for v in vs:
            s = {}
            if not (points_in_file and v.kind == "output"):
                s["points"] = v.points
            if v.kind == "output" and not no_fire_in_file:
                s["no_fire"] = "nan" if v.no_fire is not None and v.no_fire != v.no_fire else v.no_fire
            elif v.kind == "output" and v.no_fire is None:   # the file says nan: not given, rather than NaN
                s["no_fire"] = None
            if v.kind == "input" and not out_of_range_in_file:
                s["out_of_range"] = v.out_of_range
            if getattr(v, "unit", None):      # a scale the host supplies (a scene-relative design)
                s["unit"] = v.unit
            if getattr(v, "observe", None):   # what a cloth controller feeds the input
                s["observe"] = v.observe
            if s:
                sec[v.name] = s
        if sec:
            out[section] = sec
    if any(r.name for r in spec.rules):
        out["rule_names"] = [r.name for r in spec.rules]
    return out


def header_lines(spec, comment: str, kind: str, extras: dict) -> list[str]:
    from ... import __version__
    src = spec.source
    lines = [f"{comment} {kind} written by fuzzycloth {__version__} from {src}"
             + (f" (sha256 {spec.sha256[:16]})" if spec.sha256 else ""),
             f"{comment} convert it back with: fuzzycloth rules convert THIS_FILE -o rules.yaml"]
    if extras:
        lines.append(f"{comment} {EXTRAS_MARK} " + json.dumps(extras, separators=(",", ":"), allow_nan=False))
    return lines


def num(x: float) -> str:
    """A number as text that reads back to the same float (one below the loaders' number_tiny,
    such as the -8.7e-19 a family's arithmetic leaves for 0, is written as 0)."""
    x = float(x)
    if abs(x) < limits.NUMBER_TINY.value:
        return "0"
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


# --- membership functions ------------------------------------------------------------------
class Unsupported(Exception):
    """A construct with no faithful scikit-fuzzy equivalent (message names the alternative)."""


def _take(order: tuple):
    return lambda p: [p[i] for i in order]


def _inverse(order: tuple) -> tuple:
    inv = [0] * len(order)
    for k, i in enumerate(order):
        inv[i] = k
    return tuple(inv)


# the maps of the shapes registry (fuzzy.membership.SHAPES: each shape's .fis name and fuzzylite class)
# MATLAB name -> (parameter count, our shape, reorder: our params from MATLAB's)
MATLAB_MFS = {s.matlab[0]: (len(s.params), s.name, _take(_inverse(s.matlab[1]))) for s in SHAPES.values() if s.matlab}
# our shape -> MATLAB (name, params from ours)
TO_MATLAB = {s.name: (s.matlab[0], _take(s.matlab[1])) for s in SHAPES.values() if s.matlab}
MATLAB_OTHER = {
    "constant": "a Takagi-Sugeno constant output; use a Mamdani output with membership functions",
    "linear": "a Takagi-Sugeno linear output; use a Mamdani output with membership functions",
}

FL_REFUSED = {
    "Concave": "SShape or ZShape", "Cosine": "Gaussian or Bell", "Spike": "Triangle",
    "Binary": "Rectangle", "Arc": "Gaussian or PiShape", "SemiEllipse": "Gaussian or PiShape",
    "Constant": "a Mamdani term (Takagi-Sugeno outputs are not supported)",
    "Linear": "a Mamdani term (Takagi-Sugeno outputs are not supported)",
    "Function": "a Triangle, Trapezoid, Gaussian, Bell, Sigmoid, SShape, ZShape or PiShape term",
}
FL_COUNTS = {"Triangle": 3, "Trapezoid": 4, "Gaussian": 2, "GaussianProduct": 4, "Bell": 3, "Sigmoid": 2,
             "SigmoidDifference": 4, "SigmoidProduct": 4, "SShape": 2, "ZShape": 2, "PiShape": 4,
             "Rectangle": 2, "Ramp": 2}
# our shape -> fuzzylite (class, params from ours)
TO_FUZZYLITE = {s.name: (s.fuzzylite[0], _take(s.fuzzylite[1])) for s in SHAPES.values() if s.fuzzylite}


def _sig(x, centre, slope):
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-slope * (x - centre)))


def fuzzylite_term(kind: str, p: list[float], universe: tuple[float, float]) -> tuple[str, list[float]]:
    """Our (shape, params) for a fuzzylite term class, or Unsupported."""
    lo, hi = universe
    if kind in FL_REFUSED:
        raise Unsupported(f"the term {kind} has no scikit-fuzzy equivalent; the nearest supported is "
                          f"{FL_REFUSED[kind]}")
    if kind == "Discrete":
        return discrete_term(p, universe)
    if kind not in FL_COUNTS:
        raise Unsupported(f"unknown term class '{limits.excerpt(kind)}'; supported: {', '.join(sorted(FL_COUNTS))} "
                          "and Discrete points forming a triangle, trapezoid or shoulder")
    if len(p) != FL_COUNTS[kind]:
        raise Unsupported(f"{kind} takes {FL_COUNTS[kind]} parameters, got {len(p)}")
    if kind == "Triangle":
        return "trimf", p
    if kind == "Trapezoid":
        return "trapmf", p
    if kind == "Gaussian":
        return "gaussmf", p
    if kind == "GaussianProduct":
        if p[0] > p[2]:
            raise Unsupported("GaussianProduct with meanA > meanB (overlapping halves, a peak below 1) has no "
                              "scikit-fuzzy equivalent: gauss2mf needs meanA <= meanB; swap to meanA <= meanB "
                              "or use a Gaussian")
        return "gauss2mf", p
    if kind == "Bell":
        return "gbellmf", [p[1], p[2], p[0]]
    if kind == "Sigmoid":
        return "sigmf", p
    if kind in ("SigmoidDifference", "SigmoidProduct"):
        left, rising, falling, right = p
        if kind == "SigmoidProduct":
            return "psigmf", [left, rising, right, falling]
        x = np.linspace(lo, hi, 20001)
        diff = _sig(x, left, rising) - _sig(x, right, falling)
        if diff.min() < -1e-12:
            raise Unsupported(f"SigmoidDifference is |s1 - s2| in fuzzylite but scikit-fuzzy's dsigmf is s1 - s2; "
                              f"here s2 exceeds s1 by up to {-diff.min():.3g} on the universe, where the two would "
                              "differ; use a SigmoidProduct or a PiShape")
        return "dsigmf", [left, rising, right, falling]
    if kind == "SShape":
        return "smf", p
    if kind == "ZShape":
        return "zmf", p
    if kind == "PiShape":
        return "pimf", p
    if kind == "Rectangle":
        return "trapmf", [p[0], p[0], p[1], p[1]]
    if kind == "Ramp":
        start, end = p
        if start == end:
            raise Unsupported("a Ramp with start = end is zero everywhere; remove the term")
        if start < end:
            top = max(hi, end)
            return "trapmf", [start, end, top, top]
        bottom = min(lo, end)
        return "trapmf", [bottom, bottom, end, start]
    raise Unsupported(kind)  # pragma: no cover


def discrete_term(p: list[float], universe) -> tuple[str, list[float]]:
    """Points (x, y) that are a triangle, a trapezoid or a shoulder: the same shape as trimf or
    trapmf on the universe (fuzzylite holds the end values beyond the first and last point)."""
    lo, hi = universe
    if len(p) % 2:
        raise Unsupported("Discrete takes pairs x y; got an odd number of values")
    if not p:
        raise Unsupported("Discrete takes pairs x y, at least two of them; got none")
    xs, ys = p[0::2], p[1::2]
    if any(b < a for a, b in zip(xs, xs[1:])):
        raise Unsupported("Discrete points must have increasing x")
    ys_t = tuple(float(y) for y in ys)
    first, last = min(lo, xs[0]), max(hi, xs[-1])
    shapes = {
        (0.0, 1.0, 0.0): lambda: ("trimf", list(xs)),
        (0.0, 1.0, 1.0, 0.0): lambda: ("trapmf", list(xs)),
        (1.0, 0.0): lambda: ("trapmf", [first, first, xs[0], xs[1]]),
        (1.0, 1.0, 0.0): lambda: ("trapmf", [first, first, xs[1], xs[2]]),
        (0.0, 1.0): lambda: ("trapmf", [xs[0], xs[1], last, last]),
        (0.0, 1.0, 1.0): lambda: ("trapmf", [xs[0], xs[1], last, last]),
    }
    if ys_t in shapes:
        return shapes[ys_t]()
    raise Unsupported(f"these {len(xs)} points are not a triangle, trapezoid or shoulder; scikit-fuzzy has no "
                      "general piecewise-linear term; the nearest supported are Triangle and Trapezoid "
                      "(points (a,0) (b,1) (c,0) or (a,0) (b,1) (c,1) (d,0))")


HEDGES_REFUSED = {
    "any": "remove the condition (any is always true)",
    "extremely": "a narrower Gaussian term",
    "seldom": "a wider Gaussian term",
}


def hedged_term(hedge: str, shape: str, params: list[float]) -> list[float]:
    """Parameters of the term `hedge label` when it is exactly a term of the same shape:
    very = membership squared, somewhat = its square root, which for a Gaussian (and each
    half of a two-sided Gaussian) is the same Gaussian with sigma / sqrt(2) or * sqrt(2)."""
    if hedge in HEDGES_REFUSED:
        raise Unsupported(f"the hedge '{hedge}' has no scikit-fuzzy equivalent; use {HEDGES_REFUSED[hedge]}")
    if hedge not in ("very", "somewhat"):
        raise Unsupported(f"unknown hedge '{limits.excerpt(hedge)}'; supported: not, and very / somewhat on "
                          "Gaussian terms")
    factor = 1 / math.sqrt(2) if hedge == "very" else math.sqrt(2)
    if shape == "gaussmf":
        return [params[0], params[1] * factor]
    if shape == "gauss2mf":
        return [params[0], params[1] * factor, params[2], params[3] * factor]
    raise Unsupported(f"'{hedge}' on a {shape} term is no term scikit-fuzzy can hold (it is exact only on Gaussian "
                      f"terms); write the hedged shape as its own term instead")


# --- fuzzylite rule text (FLL and FCL) ----------------------------------------------------------
_RULE_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
                         r"|(?P<punct>[()])|(?P<bad>\S))")
RULE_KEYWORDS = {"if", "then", "and", "or", "is", "with"}
HEDGES = {"not", "very", "somewhat", "extremely", "seldom", "any"}


def fuzzylite_rule(b: Builder, text: str, line: int, col: int, what: str = "rule") -> None:
    """Add the rule `if ... then ... [with W]` (fuzzylite's grammar; keywords in any case) to the
    data, with hedges mapped (`not`; `very` / `somewhat` on Gaussian terms become their own
    exact terms) and everything else refused with its location."""
    index = len(b.data["rules"])
    b.count_rule(line, col)
    if len(text) > limits.SCALAR_CHARS.value:
        b.refuse(line, col, limits.SCALAR_CHARS.exceeded(f"{what} {index + 1}", len(text)))
    tokens = []
    pos = 0
    while pos < len(text):
        m = _RULE_TOKEN.match(text, pos)
        if not m or m.end() == pos:
            break
        if m.group("bad") is not None:
            b.refuse(line, col + m.start("bad"), f"{what} {index + 1}: unexpected character '{m.group('bad')}'; "
                     "a rule reads 'if VAR is TERM [and|or ...] then VAR is TERM [with WEIGHT]'")
        kind = "name" if m.group("name") else "num" if m.group("num") else "punct"
        tokens.append([m.group(kind), m.start(kind), kind])
        pos = m.end()
        if len(tokens) > 4 * limits.RULE_ATOMS.value + 8:
            b.refuse(line, col, limits.RULE_ATOMS.exceeded(f"{what} {index + 1}", len(tokens) // 4))
    low = [t[0].lower() if t[2] == "name" else t[0] for t in tokens]
    if not low or low[0] != "if" or "then" not in low:
        b.refuse(line, col, f"{what} {index + 1} must read 'if CONDITION then CONCLUSION [with WEIGHT]'")
    then_at = low.index("then")
    weight = None
    end = len(tokens)
    if "with" in low:
        w_at = low.index("with")
        if w_at < then_at or w_at != len(tokens) - 2 or tokens[-1][2] != "num":
            b.refuse(line, col + tokens[w_at][1], f"{what} {index + 1}: 'with' takes the rule's weight and ends the "
                     "rule ('... then z is T with 0.5'); a weight per conclusion has no scikit-fuzzy equivalent")
        weight = number(b, tokens[-1][0], line, col + tokens[-1][1], f"{what} {index + 1} weight")
        end = w_at
    parts = []
    for lo_i, hi_i, key in ((1, then_at, "if"), (then_at + 1, end, "then")):
        toks = tokens[lo_i:hi_i]
        if not toks:
            b.refuse(line, col + (tokens[then_at][1] if key == "if" else len(text)),
                     f"{what} {index + 1}: empty {'condition' if key == 'if' else 'conclusion'}")
        section = "inputs" if key == "if" else "outputs"
        pieces, k = [], 0
        start = toks[0][1]
        cursor = start
        while k < len(toks):
            tok, off, kind = toks[k]
            if kind == "name" and tok.lower() == "is":
                hedges = []
                j = k + 1
                while j < len(toks) and toks[j][2] == "name" and toks[j][0].lower() in HEDGES and \
                        not (j + 1 < len(toks) and toks[j + 1][0].lower() in ("and", "or", ")")) and j + 1 < len(toks):
                    hedges.append((toks[j][0].lower(), toks[j][1]))
                    j += 1
                if any(h == "any" for h, _ in hedges):
                    off_any = next(o for h, o in hedges if h == "any")
                    b.refuse(line, col + off_any, f"{what} {index + 1}: the hedge 'any' has no scikit-fuzzy "
                             f"equivalent; {HEDGES_REFUSED['any']}")
                nots = [o for h, o in hedges if h == "not"]
                others = [(h, o) for h, o in hedges if h != "not"]
                if len(nots) > 1 or (nots and hedges[0][0] != "not"):
                    b.refuse(line, col + (nots[1] if len(nots) > 1 else nots[0]),
                             f"{what} {index + 1}: 'not' may appear once, first ('x is not T'); other orders "
                             "of hedges have no scikit-fuzzy equivalent")
                if len(others) > 1:
                    b.refuse(line, col + others[1][1], f"{what} {index + 1}: more than one hedge on a term has no "
                             "scikit-fuzzy equivalent; write the shape you mean as its own term")
                # text so far, keyword 'is' in lower case
                pieces.append(text[cursor:off]), pieces.append("is")
                cursor = off + 2
                if others and j < len(toks):
                    hedge, h_off = others[0]
                    term_tok, term_off = toks[j][0], toks[j][1]
                    var = toks[k - 1][0] if k > 0 else ""
                    new_label = _hedged(b, section, var, term_tok, hedge, line, col + h_off, f"{what} {index + 1}")
                    pieces.append(text[cursor:h_off] if not nots else text[cursor:nots[0]] + "not ")
                    pieces.append(new_label)
                    cursor = term_off + len(term_tok)
                    k = j + 1
                    continue
                if nots:
                    pieces.append(text[cursor:nots[0]] + "not")
                    cursor = nots[0] + 3
                k = j
                continue
            if kind == "name" and tok.lower() in ("and", "or") and tok != tok.lower():
                pieces.append(text[cursor:off]), pieces.append(tok.lower())
                cursor = off + len(tok)
            k += 1
        pieces.append(text[cursor:toks[-1][1] + len(toks[-1][0])])
        parts.append(("".join(pieces)[0:], start))
    rule = {"if": parts[0][0].strip(), "then": parts[1][0].strip()}
    if weight is not None:
        rule["weight"] = weight
        b.mark(("rules", index, "weight"), line, col + tokens[-1][1])
    b.data["rules"].append(rule)
    b.mark(("rules", index), line, col)
    b.mark(("rules", index, "if"), line, col + parts[0][1])
    b.mark(("rules", index, "then"), line, col + parts[1][1])


def _hedged(b: Builder, section: str, var: str, label: str, hedge: str, line: int, col: int, what: str) -> str:
    """The label of the exact term `hedge label` of variable `var`, added when first used."""
    variables = b.data[section]
    if var not in variables or label not in variables[var].get("terms", {}):
        return label  # unknown names: the loader's second stage says so, with suggestions
    t = variables[var]["terms"][label]
    new = f"{hedge}_{label}"
    try:
        params = hedged_term(hedge, t["shape"], list(t["params"]))
    except Unsupported as e:
        b.refuse(line, col, f"{what}: {e}")
    terms = variables[var]["terms"]
    if new in terms and (section, var, new, hedge, label) not in b.derived:
        b.refuse(line, col, f"{what}: '{hedge} {label}' would become the term '{new}', which '{var}' already has; "
                            "rename that term")
    if new not in terms:
        b.count_term(line, col)
        terms[new] = {"shape": t["shape"], "params": params}
        b.mark((section, var, "terms", new), line, col, key=True)
        b.mark((section, var, "terms", new, "params"), line, col)
        b.derived.append((section, var, new, hedge, label))
    return new


def clamp_shoulders(b: Builder) -> None:
    """A trapezoid whose flat top runs past an end of the universe (a shoulder, as MATLAB and
    fuzzylite files write them: [-30 -30 -15 0] on [-20, 20]) becomes the trapezoid with that
    side at the universe's end ([-20 -20 -15 0]): the same membership at every point of the
    universe, where all evaluation happens. Only when the file's centre lies outside the
    universe (which the rule loader refuses); other terms are kept as written."""
    for section in ("inputs", "outputs"):
        for v in b.data[section].values():
            lo, hi = v["universe"]
            for t in v.get("terms", {}).values():
                if t["shape"] != "trapmf" or len(t["params"]) != 4:
                    continue
                a, p, c, d = t["params"]
                if lo <= 0.5 * (p + c) <= hi or not a <= p <= c <= d:
                    continue
                if p <= lo <= c:
                    a, p = lo, lo
                if p <= hi <= c:
                    c, d = hi, hi
                t["params"] = [a, p, c, d]
