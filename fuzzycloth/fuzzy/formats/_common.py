"""What the three foreign readers share: a located document under construction, bounded
number parsing, and the mapping of MATLAB and fuzzylite membership functions onto the shapes
of `fuzzycloth.fuzzy.membership` (hedges stay in the rule text; the rule loader derives them).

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
import unicodedata

import numpy as np

from ... import limits
from ...errors import InputError, Location, Problem
from ...yamlsource import Document
from ..membership import HEDGES, SHAPES, dsigmf_dips

FORMAT = "fuzzycloth/rules"
EXTRAS_MARK = "fuzzycloth:"          # header comment carrying what the format itself cannot say
DEFAULT_POINTS = 1001
NOISE_FLOOR = 1e-30     # below limits.NUMBER_TINY down to this: rounding noise, read as 0 with a note ...
NOISE_SPAN = 1e-6       # ... where every universe spans at least this (the change is < 1e-9 of the range)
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
        self.titles: set = set()     # variable names as the file writes them
        self.noise: list = []        # (line, col, text) of numbers read as 0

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
        spans = [v["universe"][1] - v["universe"][0] for sec in ("inputs", "outputs") for v in self.data[sec].values()]
        if self.noise and spans and min(spans) < NOISE_SPAN:
            line, col, t = self.noise[0]
            self.refuse(line, col, f"{t} would be read as 0 (rounding noise), but a universe here spans only "
                                   f"{min(spans):g}, where it may mean something; write 0 or a number of "
                                   f"magnitude at least {limits.NUMBER_TINY.value:g}")
        clamp_shoulders(self)
        doc = Document(self.path, self.data, self.value_marks, self.key_marks, self.text)
        doc.foreign_warnings = list(self.warnings)
        return doc


def number(b: Builder, text: str, line: int, col: int, what: str, *, allow_nan: bool = False,
           allow_inf: bool = False) -> float:
    """A finite number within the loader's magnitude limits (or, where allowed, NaN or an
    infinity: fuzzylite's `inf` feet), or a located refusal."""
    t = text.strip()
    if len(t) > 64:
        b.refuse(line, col, f"{what}: '{limits.excerpt(t)}' is not a number")
    try:
        v = float(t)
    except ValueError:
        b.refuse(line, col, f"{what}: '{limits.excerpt(t)}' is not a number")
    if (v != v and allow_nan) or (allow_inf and math.isinf(v)):
        return v
    if not math.isfinite(v):
        b.refuse(line, col, f"{what}: {t} is not allowed; numbers must be finite")
    if abs(v) > limits.NUMBER_MAGNITUDE.value:
        b.refuse(line, col, f"{what}: {limits.NUMBER_MAGNITUDE.exceeded('the magnitude of ' + t, abs(v))}")
    if v != 0 and abs(v) < limits.NUMBER_TINY.value:
        if abs(v) >= NOISE_FLOOR:       # what MATLAB's arithmetic leaves for 0 (6.939e-18, -1.388e-16)
            b.noise.append((line, col, t))
            b.warn(line, col, f"{what}: {t} is read as 0 (below number_tiny = {limits.NUMBER_TINY.value:g}, "
                              "the rounding noise MATLAB writes for 0)")
            return 0.0
        b.refuse(line, col, f"{what}: {t} is smaller in magnitude than {NOISE_FLOOR:g}, which no file means "
                            f"(floating-point rounding leaves at least that); write 0 or a larger number")
    return v


NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf)", re.I)


def numbers(b: Builder, text: str, line: int, col: int, what: str, *,
            allow_inf: bool = False) -> list[tuple[float, int]]:
    """Every whitespace/comma separated number of `text` with its column."""
    out = []
    for m in re.finditer(r"[^\s,;]+", text):
        if len(out) > 2 * limits.RULE_ATOMS.value:
            b.refuse(line, col + m.start(), f"{what}: more than {2 * limits.RULE_ATOMS.value} numbers; no "
                                            "membership function takes so many")
        out.append((number(b, m.group(0), line, col + m.start(), what, allow_inf=allow_inf), col + m.start()))
    return out


# --- names: any text a foreign file gives, and the identifier rules use ---------------------------
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
RESERVED = {"is", "not", "and", "or", "if", "then", "with"}      # words of the rule languages
_TRANSLIT = str.maketrans({"ł": "l", "Ł": "L", "ı": "i", "İ": "I", "ß": "ss", "ø": "o", "Ø": "O", "đ": "d",
                           "Đ": "D", "æ": "ae", "Æ": "AE", "œ": "oe", "Œ": "OE", "*": " star ", "+": " plus ",
                           "%": " pct ", "&": " and "})


def identifier(text: str, taken) -> str:
    """A rule-file identifier for `text` (a name as MATLAB allows it: spaces, hyphens, '*', non-ASCII
    letters): letters transliterated to ASCII, anything else '_', a digit first prefixed, a word of
    the rule language suffixed, and made unique against `taken` with _2, _3, ..."""
    s = unicodedata.normalize("NFKD", text.translate(_TRANSLIT))
    s = "".join(c for c in s if not unicodedata.combining(c))
    s = re.sub(r"[^A-Za-z0-9_]+", "_", s).strip("_") or "name"
    if s[0].isdigit():
        s = "_" + s
    if s.lower() in RESERVED:
        s += "_"
    out, k = s, 2
    while out in taken:
        out, k = f"{s}_{k}", k + 1
    return out


def named(b: "Builder", text: str, taken, line: int, col: int, what: str, of: str = "") -> tuple[str, str]:
    """(identifier, title) of a name as a foreign file gives it: the title is "" where the name is
    already a free identifier; otherwise it is kept as the title (shown and written back out) and a
    note says which identifier rules and the command line use."""
    if IDENTIFIER.fullmatch(text) and text.lower() not in RESERVED and text not in taken:
        return text, ""
    ident = identifier(text, taken)
    why = ("is given twice (rules refer to terms by index)" if text in taken else
           "is a word of the rule language" if text.lower() in RESERVED else "is no identifier")
    who = "rules call" if what == "the term" else "rules and --input call"
    b.warn(line, col, f"{what} '{limits.excerpt(text)}'{of} {why}: {who} it '{ident}'; its name "
                      "as written is kept and written back out")
    return ident, ("" if text == ident else text)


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
            for label, title in (settings.get("term_titles") or {}).items():
                if label in v.get("terms", {}) and isinstance(title, str) and title:
                    v["terms"][label]["title"] = title
            for key in ("points", "no_fire", "out_of_range", "description", "unit", "observe", "title"):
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
            if v.title:                       # a name as another tool's file spelt it
                s["title"] = v.title
            if any(t.title for t in v.terms):
                s["term_titles"] = {t.label: t.title for t in v.terms if t.title}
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
    "Constant": "a Mamdani term (Takagi-Sugeno outputs are not supported)",
    "Linear": "a Mamdani term (Takagi-Sugeno outputs are not supported)",
    "Function": "a Triangle, Trapezoid, Gaussian, Bell, Sigmoid, SShape, ZShape or PiShape term",
}
# fuzzylite class -> (our shape, parameter count, reorder: our params from fuzzylite's)
# (the first shape of a class: GaussianProduct is gauss2mf, gaussproduct only where meanA > meanB;
# SigmoidDifference is dsigmf, absdsigmf only where dsigmf would go below 0)
FROM_FUZZYLITE: dict = {}
for _s in SHAPES.values():
    if _s.fuzzylite and not _s.pairs:
        FROM_FUZZYLITE.setdefault(_s.fuzzylite[0], (_s.name, len(_s.params), _take(_inverse(_s.fuzzylite[1]))))
PAIRS_FUZZYLITE = {s.fuzzylite[0]: s.name for s in SHAPES.values() if s.fuzzylite and s.pairs}
FL_COUNTS = {cls: count for cls, (_, count, _) in FROM_FUZZYLITE.items()}
# our shape -> fuzzylite (class, params from ours)
TO_FUZZYLITE = {s.name: (s.fuzzylite[0], list if s.pairs else _take(s.fuzzylite[1]))
                for s in SHAPES.values() if s.fuzzylite}


def fuzzylite_params(shape: str, params) -> list[str]:
    """The parameters of our term as fuzzylite writes them (a binary's side as its inf direction)."""
    if shape == "binary":
        return [num(params[0]), "inf" if params[1] > 0 else "-inf"]
    return [num(p) for p in TO_FUZZYLITE[shape][1](list(params))]


def _height(kind: str, p: list[float], count: int) -> list[float]:
    """fuzzylite's optional trailing height: 1 is dropped, any other is refused."""
    if len(p) == count + 1:
        if p[-1] != 1.0:
            raise Unsupported(f"{kind} with height {p[-1]:g} (the last of {count + 1} parameters) scales the "
                              "membership, which no fuzzycloth shape does; give height 1 or leave it out")
        return p[:-1]
    return p


def fuzzylite_term(kind: str, p: list[float], universe: tuple[float, float]) -> tuple[str, list[float]]:
    """Our (shape, params) for a fuzzylite term class, or Unsupported. Infinite feet of a
    Triangle or Trapezoid (1 on that side) become the trapezoid that is 1 from the universe's end,
    the same membership on the universe; a Binary's direction (inf, -inf or any number beyond
    its start) becomes its side (1 or -1)."""
    lo, hi = universe
    if kind in FL_REFUSED:
        raise Unsupported(f"the term {kind} has no scikit-fuzzy equivalent; the nearest supported is "
                          f"{FL_REFUSED[kind]}")
    if kind in PAIRS_FUZZYLITE:
        p = p[:-1] if len(p) % 2 and p[-1] == 1.0 else p
        if len(p) % 2:
            raise Unsupported(f"{kind} takes pairs x y (and fuzzylite's optional height 1); got {len(p)} values")
        if any(math.isinf(v) for v in p):
            raise Unsupported(f"{kind} points must be finite")
        return PAIRS_FUZZYLITE[kind], list(p)
    if kind not in FROM_FUZZYLITE:
        raise Unsupported(f"unknown term class '{limits.excerpt(kind)}'; supported: "
                          f"{', '.join(sorted(list(FROM_FUZZYLITE) + list(PAIRS_FUZZYLITE)))}")
    shape, count, order = FROM_FUZZYLITE[kind]
    p = _height(kind, list(p), count)
    if len(p) != count:
        raise Unsupported(f"{kind} takes {count} parameters, got {len(p)}")
    if kind == "Binary":
        start, direction = p
        if math.isinf(start) or direction == start:
            raise Unsupported("a Binary needs a finite start and a direction other than it (inf: 1 from start up, "
                              "-inf: 1 from start down)")
        return "binary", [start, 1.0 if direction > start else -1.0]
    if kind in ("Triangle", "Trapezoid") and any(math.isinf(v) for v in p):
        inner = p[1:-1]
        if any(math.isinf(v) for v in inner) or p[0] == math.inf or p[-1] == -math.inf:
            raise Unsupported(f"{kind} may have an infinite foot only on the outside (-inf first, inf last); "
                              f"got {' '.join(num(v) if math.isfinite(v) else str(v) for v in p)}")
        a = min(lo, inner[0]) if p[0] == -math.inf else p[0]
        d = max(hi, inner[-1]) if p[-1] == math.inf else p[-1]
        left = a if p[0] == -math.inf else inner[0]
        right = d if p[-1] == math.inf else inner[-1]
        return "trapmf", [a, left, right, d]
    if any(math.isinf(v) for v in p):
        raise Unsupported(f"{kind} parameters must be finite (infinite feet: Triangle, Trapezoid; directions: "
                          "Binary)")
    if kind == "GaussianProduct" and p[0] > p[2]:
        return "gaussproduct", p          # overlapping halves, a peak below 1: not skfuzzy's gauss2mf
    if kind == "SigmoidDifference" and dsigmf_dips(order(p), universe) > 1e-12:
        return "absdsigmf", order(p)      # |s1 - s2| where skfuzzy's dsigmf s1 - s2 would go below 0
    return shape, order(p)


def discrete_term(p: list[float], universe) -> tuple[str, list[float]]:
    """Points (x, y): the same shape as trimf or trapmf on the universe when they are a triangle,
    a trapezoid or a shoulder (fuzzylite holds the end values beyond the first and last point),
    else the general `discrete` shape."""
    lo, hi = universe
    if len(p) % 2:
        raise Unsupported("Discrete takes pairs x y; got an odd number of values")
    if not p:
        raise Unsupported("Discrete takes pairs x y, at least two of them; got none")
    xs, ys = p[0::2], p[1::2]
    if any(b < a for a, b in zip(xs, xs[1:])):
        raise Unsupported("Discrete points must have increasing x")
    xs, ys = simplify_points(list(xs), list(ys))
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
    return "discrete", list(p)      # a general piecewise-linear term: the file's own points, unsimplified


def simplify_points(xs: list, ys: list) -> tuple[list, list]:
    """The same piecewise-linear function (ends held, as fuzzylite and jFuzzyLogic hold them) through
    fewest points: repeated points, the flat runs at either end and points on a straight line
    between their neighbours dropped."""
    pts = [(float(x), float(y)) for x, y in zip(xs, ys)]
    pts = [q for k, q in enumerate(pts) if k == 0 or q != pts[k - 1]]
    while len(pts) > 2 and pts[0][1] == pts[1][1]:
        pts.pop(0)
    while len(pts) > 2 and pts[-1][1] == pts[-2][1]:
        pts.pop()
    k = 1
    while k < len(pts) - 1:
        (x0, y0), (x1, y1), (x2, y2) = pts[k - 1], pts[k], pts[k + 1]
        if x0 < x1 < x2 and abs((y1 - y0) * (x2 - x0) - (y2 - y0) * (x1 - x0)) <= 1e-12 * (x2 - x0):
            pts.pop(k)
        else:
            k += 1
    return [x for x, _ in pts], [y for _, y in pts]


# --- fuzzylite rule text (FLL and FCL) ----------------------------------------------------------
_RULE_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
                         r"|(?P<punct>[()])|(?P<bad>\S))")
RULE_KEYWORDS = {"if", "then", "and", "or", "is", "with"}


def fuzzylite_rule(b: Builder, text: str, line: int, col: int, what: str = "rule") -> None:
    """Add the rule `if ... then ... [with W]` (fuzzylite's grammar; keywords in any case) to the
    data, its hedges kept (`x is very cold`: the rule loader derives the term `very_cold`) and
    everything else refused with its location."""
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
                # keyword 'is' and the hedges after it in lower case; a hedge word is a hedge when a
                # term follows (fuzzylite's `any` needs none)
                pieces.append(text[cursor:off]), pieces.append("is")
                cursor = off + 2
                j = k + 1
                while j < len(toks) and toks[j][2] == "name" and toks[j][0].lower() in HEDGES:
                    low = toks[j][0].lower()
                    follows = j + 1 < len(toks) and toks[j + 1][2] == "name" and \
                        toks[j + 1][0].lower() not in ("and", "or")
                    if low != "any" and not follows:
                        break
                    pieces.append(text[cursor:toks[j][1]]), pieces.append(low)
                    cursor = toks[j][1] + len(toks[j][0])
                    j += 1
                    if low == "any":
                        break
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
