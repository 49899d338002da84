"""A grammar that writes fuzzycloth rule files and scenes from scratch.

Unlike tests/fuzz/mutate.py, which damages the shipped files, this writes new, mostly
well-formed files: 1-3 inputs, 1-2 outputs, every membership shape with ordinary and
degenerate parameters (equal breakpoints, zero or huge widths, steep slopes, peaks at or past
the bounds), every defuzzifier, both and/or operators, negations, weights, parked terms,
`no_fire`, coarse and fine universes; scenes with every stepper, 1 x N to 6 x 6 grids, pins
(corners, nodes, releases), initial states (stretch, velocity, displacements), wind, heavy
nodes, probes and every reference method. Every choice is drawn from a `Chooser`
(tests/fuzz/mutate.py), so hypothesis (CI, shrinking) and a seeded random.Random (the long
run) share this code.

`rule_file(c)` returns (text, model): `model` holds the same numbers as plain data (variables,
terms, rules as trees) so that tests can build a plain skfuzzy system from them without
fuzzycloth's loader (`plain_skfuzzy`), the differential check of the evaluator.
"""
from __future__ import annotations

import math

import numpy as np
import yaml

from .mutate import Chooser

SHAPES = ("trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "pimf", "smf", "zmf",
          "piecemf", "cosine", "concave", "spike", "semiellipse", "arc", "binary", "rectangle", "ramp", "discrete",
          "gaussproduct", "absdsigmf")
# the shapes skfuzzy has no function for: the plain reference evaluates them with pyfuzzylite's terms
FUZZYLITE = {"cosine": "Cosine", "concave": "Concave", "spike": "Spike", "semiellipse": "SemiEllipse", "arc": "Arc",
             "binary": "Binary", "rectangle": "Rectangle", "ramp": "Ramp", "discrete": "Discrete",
             "gaussproduct": "GaussianProduct", "absdsigmf": "SigmoidDifference"}
DEFUZZIFIERS = ("centroid", "bisector", "mom", "som", "lom")
STEPPERS = ("forward_euler", "symplectic_euler", "implicit_euler", "fuzzy", "linear")
REFERENCES = ("none", "DOP853", "RK45", "Radau")


def _g(v: float) -> float:
    """A number as it would be written in a file (12 significant digits)."""
    return float(f"{v:.12g}")


def _universe(c: Chooser) -> tuple[float, float]:
    lo = c.choice([0.0, -1.0, -10.0, -36.0, 5.0, -0.012, -1000.0, 1e-3])
    width = c.choice([1.0, 2.0, 0.024, 72.0, 10.0, 1e-3, 1e4, 0.5])
    if c.int(0, 150) == 0:
        width = c.choice([0.0, -1.0])      # degenerate: an empty or reversed universe (refused)
    return _g(lo), _g(lo + width)


def _point(c: Chooser, lo: float, hi: float) -> float:
    """A point in (or just past) the universe: a bound, the centre, a grid fraction, or beyond."""
    k = c.int(0, 16)
    if k == 0:
        return lo
    if k == 1:
        return hi
    if k == 2:
        return _g(0.5 * (lo + hi))
    if k == 3 and c.int(0, 2) == 0:
        return _g(lo - 0.25 * (hi - lo))
    if k == 4 and c.int(0, 2) == 0:
        return _g(hi + 0.25 * (hi - lo))
    return _g(lo + (hi - lo) * c.int(0, 16) / 16)


def _width(c: Chooser, w: float) -> float:
    return _g(w * c.choice([0.25, 0.1, 0.5, 1.0, 0.02, 1e-6, 100.0, 0.33]))


def _ordered(c: Chooser, lo, hi, n) -> list[float]:
    pts = sorted(_point(c, lo, hi) for _ in range(n))
    k = c.int(0, 5)
    if k == 0:                       # all equal: a spike or a step
        pts = [pts[0]] * n
    elif k == 1 and n >= 2:          # two equal
        i = c.int(0, n - 2)
        pts[i + 1] = pts[i]
    elif k == 2 and c.int(0, 5) == 0:  # out of order (refused)
        pts = pts[::-1]
    return pts


def term_params(c: Chooser, shape: str, lo: float, hi: float) -> list[float]:
    w = hi - lo if hi > lo else 1.0
    if shape in ("trimf", "piecemf"):
        return _ordered(c, lo, hi, 3)
    if shape in ("trapmf", "pimf"):
        return _ordered(c, lo, hi, 4)
    if shape in ("smf", "zmf"):
        return _ordered(c, lo, hi, 2)
    if shape == "gaussmf":
        return [_point(c, lo, hi), _width(c, w) * (c.choice([0, -1]) if c.int(0, 30) == 0 else 1)]
    if shape == "gauss2mf":
        m = sorted([_point(c, lo, hi), _point(c, lo, hi)])
        return [m[0], _width(c, w), m[1], _width(c, w)]
    if shape == "gaussproduct":      # mean1 > mean2 (else it is gauss2mf: refused)
        m = sorted([_point(c, lo, hi), _point(c, lo, hi)], reverse=c.int(0, 8) > 0)
        return [m[0], _width(c, w), m[1], _width(c, w)]
    if shape == "gbellmf":
        return [_width(c, w), c.choice([0.5, 1.0, 2.0, 4.0, 50.0, 0.01]), _point(c, lo, hi)]
    slope = lambda: _g(c.choice([1, -1]) * c.choice([10.0, 2.0, 100.0, 1e4, 0.1]) / w  # noqa: E731
                       * (0.0 if c.int(0, 30) == 0 else 1.0))
    if shape == "sigmf":
        return [_point(c, lo, hi), slope()]
    if shape == "psigmf":
        return [_point(c, lo, hi), slope(), _point(c, lo, hi), slope()]
    if shape in ("cosine", "spike"):
        return [_point(c, lo, hi), _width(c, w) * (c.choice([0, -1]) if c.int(0, 30) == 0 else 1)]
    if shape in ("concave", "semiellipse", "arc", "ramp", "rectangle"):
        a_, b_ = _point(c, lo, hi), _point(c, lo, hi)
        return [a_, b_]                     # either order; equal ones refused (rectangle: a point)
    if shape == "binary":
        return [_point(c, lo, hi), c.choice([1.0, -1.0, 1.0, -1.0, 0.5])]
    if shape == "discrete":
        xs = sorted(_point(c, lo, hi) for _ in range(c.int(2, 6)))
        ys = [c.choice([0.0, 1.0, 0.5, 0.25, 1.0]) for _ in xs]
        if c.int(0, 20) == 0:
            xs = xs[::-1]                   # out of order (refused unless all equal)
        return [v for xy in zip(xs, ys) for v in xy]
    if shape == "absdsigmf":         # where dsigmf would go below 0 (else refused)
        return [_point(c, lo, hi), slope(), _point(c, lo, hi), slope()]
    if shape == "dsigmf":   # a bump: rising at b1, falling at b2 (else memberships below 0: refused)
        b = sorted([_point(c, lo, hi), _point(c, lo, hi)])
        s1 = abs(slope())
        return ([b[0], s1, b[1], s1] if c.int(0, 5) else [b[1], slope(), b[0], slope()])
    raise ValueError(shape)


def _variable(c: Chooser, name: str, kind: str, term_prefix: str) -> dict:
    lo, hi = _universe(c)
    v = {"universe": [lo, hi]}
    k = c.int(0, 6)
    if k == 0:
        v["points"] = c.choice([2, 3, 5])
    elif k == 1:
        v["points"] = c.choice([11, 101, 201])
    elif k == 2 and hi > lo:
        v["resolution"] = _g((hi - lo) / c.choice([4, 10, 50, 100]))
    n_terms = c.int(1, 5)
    labels = [f"{term_prefix}{i}" for i in range(n_terms)]
    if c.int(0, 3) == 0 and n_terms >= 2:
        shape = c.choice(["trimf", "trapmf", "gaussmf", "gbellmf"])
        span = [lo, hi] if c.int(0, 4) else sorted([_point(c, lo, hi), _point(c, lo, hi)])
        fam = {"labels": labels, "shape": shape, "span": span}
        if shape == "trapmf" and c.int(0, 1):
            fam["plateau"] = c.choice([0.0, 0.5, 1.0])
        v["family"] = fam
        terms = _family(labels, shape, span, fam)
    else:
        v["terms"] = {}
        terms = []
        for label in labels:
            shape = c.choice(SHAPES)
            p = term_params(c, shape, lo, hi)
            v["terms"][label] = {"shape": shape, "params": p}
            terms.append((label, shape, p))
    if kind == "output":
        v["defuzzify"] = c.choice(DEFUZZIFIERS)
        if c.int(0, 1):
            v["no_fire"] = _g(c.choice([lo, hi, 0.5 * (lo + hi)]))
    elif c.int(0, 4) == 0:
        v["out_of_range"] = c.choice(["clip", "error"])
    return {"name": name, "kind": kind, "data": v, "terms": terms}


def _family(labels, shape, span, fam) -> list:
    from fuzzycloth.fuzzy.membership import family_terms
    s0, s1 = span
    if not s0 < s1:
        return [(label, shape, [0.0]) for label in labels]  # refused: never built
    extra = {k: fam[k] for k in ("plateau",) if k in fam}
    return [(label, shape, p) for label, p in family_terms(labels, shape, (s0, s1), **extra)]


def _condition(c: Chooser, inputs: list, depth: int = 0):
    k = c.int(0, 9) if depth < 2 else 0
    if k <= 5:
        v = c.choice(inputs)
        return ("is", v["name"], c.choice([t[0] for t in v["terms"]]), c.int(0, 6) == 0)
    if k == 6:
        return ("not", _condition(c, inputs, depth + 1))
    return ("and" if k <= 8 else "or", _condition(c, inputs, depth + 1), _condition(c, inputs, depth + 1))


def render(e) -> str:
    if e[0] == "is":
        return f"{e[1]} is {'not ' if e[3] else ''}{e[2]}"
    if e[0] == "not":
        return f"not ({render(e[1])})"
    return f"({render(e[1])}) {e[0]} ({render(e[2])})"


def rule_file(c: Chooser) -> tuple[str, dict]:
    inputs = [_variable(c, f"x{i}", "input", "a") for i in range(c.int(1, 3))]
    outputs = [_variable(c, f"y{i}", "output", "b") for i in range(c.int(1, 2))]
    rules = []
    for o in outputs:
        labels = [t[0] for t in o["terms"]]
        named = labels if c.int(0, 3) else labels[:-1] or labels   # sometimes one term parked
        if c.int(0, 3):   # one rule per term of the first input: covers where its terms do
            first = inputs[0]
            for t in first["terms"]:
                rules.append({"if": ("is", first["name"], t[0], False), "then": [(o["name"], c.choice(named))],
                              "weight": 1.0})
        for _ in range(c.int(0 if rules else 1, 4)):
            w = c.choice([1.0] * 6 + [0.5, 0.01, 1e-12] + ([0.0] if c.int(0, 9) == 0 else []))
            rules.append({"if": _condition(c, inputs), "then": [(o["name"], c.choice(named))], "weight": w})
    if len(outputs) > 1 and c.int(0, 2) == 0:   # one rule concluding on both outputs
        rules.append({"if": _condition(c, inputs), "then": [(o["name"], c.choice([t[0] for t in o["terms"]]))
                                                           for o in outputs], "weight": 1.0})
    ops = {"and": c.choice(["min", "product"]), "or": c.choice(["max", "probsum"])}
    doc = {"format": "fuzzycloth/rules", "version": 1, "name": "generated"}
    if ops != {"and": "min", "or": "max"}:
        doc["operators"] = ops
    doc["inputs"] = {v["name"]: v["data"] for v in inputs}
    doc["outputs"] = {v["name"]: v["data"] for v in outputs}
    doc["rules"] = []
    for r in rules:
        then = " and ".join(f"{o} is {t}" for o, t in r["then"])
        if r["weight"] == 1.0 and c.int(0, 1):
            doc["rules"].append(f"if {render(r['if'])} then {then}")
        else:
            entry = {"if": render(r["if"]), "then": then}
            if r["weight"] != 1.0:
                entry["weight"] = r["weight"]
            doc["rules"].append(entry)
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=1000, allow_unicode=True)
    model = {"inputs": inputs, "outputs": outputs, "rules": rules, "ops": ops}
    return text, model


# --- the plain skfuzzy system, built from the model's numbers ------------------------------
def _points(v) -> int:
    d = v["data"]
    lo, hi = d["universe"]
    if "resolution" in d:
        return int(round((hi - lo) / d["resolution"])) + 1
    return int(d.get("points", 1001))


def _mf(x, shape, p):
    import skfuzzy as fuzz
    if shape in FUZZYLITE:
        import fuzzylite as fl
        if shape == "discrete":
            t = fl.Discrete.create("t", list(p))
        elif shape == "binary":
            t = fl.Binary("t", p[0], math.inf if p[1] > 0 else -math.inf)
        elif shape == "absdsigmf":
            t = fl.SigmoidDifference("t", p[0], p[1], p[3], p[2])
        else:
            t = getattr(fl, FUZZYLITE[shape])("t", *p)
        with np.errstate(all="ignore"):
            m = np.asarray(t.membership(x), dtype=float)
        # fuzzylite's rounding gives NaN beside an end of a semiellipse or arc (square root of a
        # number just below 0): the value there is 0
        return np.where(np.isnan(m) & np.isfinite(x), 0.0, m) if shape in ("semiellipse", "arc") else m
    with np.errstate(all="ignore"):
        if shape in ("trimf", "trapmf", "piecemf"):
            return getattr(fuzz, shape)(x, list(p))
        return getattr(fuzz, shape)(x, *p)


def plain_skfuzzy(model: dict, output: str):
    """A skfuzzy ControlSystem for one output, from the model's numbers, by skfuzzy's own API
    only (no fuzzycloth code). Output terms no rule names are left out (skfuzzy cannot
    defuzzify them; they add nothing to the output set)."""
    from skfuzzy import control as ctrl
    ant = {}
    for v in model["inputs"]:
        lo, hi = v["data"]["universe"]
        a = ctrl.Antecedent(np.linspace(lo, hi, _points(v)), v["name"])
        for label, shape, p in v["terms"]:
            a[label] = _mf(a.universe, shape, p)
        ant[v["name"]] = a
    o = next(v for v in model["outputs"] if v["name"] == output)
    lo, hi = o["data"]["universe"]
    con = ctrl.Consequent(np.linspace(lo, hi, _points(o)), output, defuzzify_method=o["data"]["defuzzify"])
    named = {t for r in model["rules"] for out, t in r["then"] if out == output}
    for label, shape, p in o["terms"]:
        if label in named:
            con[label] = _mf(con.universe, shape, p)
    and_f = {"min": np.fmin, "product": np.multiply}[model["ops"]["and"]]
    or_f = {"max": np.fmax, "probsum": lambda a, b: a + b - a * b}[model["ops"]["or"]]

    def expr(e):
        if e[0] == "is":
            t = ant[e[1]][e[2]]
            return ~t if e[3] else t
        if e[0] == "not":
            return ~expr(e[1])
        return expr(e[1]) & expr(e[2]) if e[0] == "and" else expr(e[1]) | expr(e[2])

    rules = []
    for i, r in enumerate(model["rules"]):
        cons = [con[t] for out, t in r["then"] if out == output]
        if not cons:
            continue
        if r["weight"] != 1.0:
            cons = [t % r["weight"] for t in cons]
        rules.append(ctrl.Rule(expr(r["if"]), cons, label=f"r{i}", and_func=and_f, or_func=or_f))
    return ctrl.ControlSystem(rules)


def probe_points(model: dict, c: Chooser, n_random: int = 12) -> list[dict]:
    """Where the differential check compares: every corner of the input box, each input's
    term breakpoints (with the others at their bounds and centres), and random points."""
    names = [v["name"] for v in model["inputs"]]
    levels = {}
    for v in model["inputs"]:
        lo, hi = v["data"]["universe"]
        bps = {lo, hi, 0.5 * (lo + hi)}
        for _, shape, p in v["terms"]:
            if shape in ("trimf", "trapmf", "pimf", "piecemf", "smf", "zmf"):
                bps.update(p)
            elif shape in ("gaussmf", "sigmf"):
                bps.add(p[0])
            elif shape in ("gauss2mf", "dsigmf", "psigmf", "gaussproduct", "absdsigmf"):
                bps.update((p[0], p[2]))
            elif shape == "gbellmf":
                bps.add(p[2])
            elif shape in ("cosine", "spike"):
                bps.update((p[0], p[0] - 0.5 * p[1], p[0] + 0.5 * p[1]))
            elif shape == "discrete":
                bps.update(p[0::2])
            elif shape in FUZZYLITE:
                bps.update((p[0],) if shape == "binary" else p)
        levels[v["name"]] = sorted(min(max(b, lo), hi) for b in bps if math.isfinite(b))
    out = []
    import itertools
    for corner in itertools.product(*[(levels[n][0], levels[n][-1]) for n in names]):
        out.append(dict(zip(names, corner)))
    for n in names:
        for b in levels[n]:
            base = {m: levels[m][c.int(0, len(levels[m]) - 1)] for m in names}
            base[n] = b
            out.append(base)
    for _ in range(n_random):
        out.append({v["name"]: _g(v["data"]["universe"][0] + (v["data"]["universe"][1] - v["data"]["universe"][0])
                                  * c.int(0, 1000) / 1000) for v in model["inputs"]})
    return out[:80]


# --- scenes ------------------------------------------------------------------------------------
def scene(c: Chooser, rules_name: str = "../rules/paper.yaml") -> str:
    """A scene config (beside ../rules/paper.yaml), small enough to run in seconds."""
    rows, cols = c.choice([(1, 1), (1, 4), (2, 2), (3, 3), (4, 4), (6, 6), (5, 3), (2, 6)])
    spacing = c.choice([1.0, 0.1, 0.5, 2.0])
    mass = c.choice([0.3, 0.01, 1.0, 1e-3, 10.0])
    d = {"format": "fuzzycloth/scene", "version": 1, "name": "generated",
         "cloth": {"grid": [rows, cols], "spacing": spacing, "mass": mass}}
    if c.int(0, 2) == 0:
        d["cloth"].update(axis_i=[0, 0, 1], axis_j=[1, 0, 0])
    if c.int(0, 5) == 0:
        d["cloth"]["heavy_nodes"] = [{"node": [c.int(0, rows - 1), c.int(0, cols - 1)], "mass": mass * 10}]
    springs = {}
    for fam in ("structural", "shear", "bend"):
        if c.int(0, 2) or not springs and fam == "bend":
            s = {"stiffness": c.choice([180.0, 10.0, 1e4, 0.0, 1e5, 1.0])}
            if c.int(0, 3) == 0:
                s["damping"] = c.choice([0.0, 0.5, 5.0])
            springs[fam] = s
    d["springs"] = springs
    forces = {}
    if c.int(0, 2):
        forces["gravity"] = c.choice([[0, -9.81, 0], [0, 0, 0], [0, -100.0, 0]])
    if c.int(0, 2) == 0:
        forces["damping"] = c.choice([0.0, 3.0, 0.1, 50.0])
    if c.int(0, 3) == 0:
        wind = {"force": c.choice([[0, 0, 1.0], [2.0, 0, 0.5], [0, 0, 100.0]])}
        if c.int(0, 1):
            wind["gust"] = {"amplitude": c.choice([0.0, 0.5, 2.0]), "frequency": c.choice([0.0, 1.0, 50.0])}
        forces["wind"] = wind
    if forces:
        d["forces"] = forces
    k = c.int(0, 4)
    if k:
        pins = []
        for corner in ("top_left", "top_right", "bottom_left", "bottom_right")[:k]:
            pin = {"corner": corner}
            if c.int(0, 4) == 0:
                pin["release_at"] = c.choice([0.0, 0.01, 0.05, 10.0])
            pins.append(pin)
        if c.int(0, 4) == 0 and rows >= 3 and cols >= 3:
            pins.append({"node": [c.int(1, rows - 2), c.int(1, cols - 2)]})
        d["pins"] = pins
    ini = {}
    if c.int(0, 3) == 0:
        ini["stretch"] = c.choice([1.0, 1.1, 0.9, [1.2, 1.0], 2.0])
    if c.int(0, 3) == 0:
        ini["velocity"] = c.choice([[0, 0, 0], [0, 0, 1.0], [5.0, 0, 0]])
    if c.int(0, 2) == 0:
        ini["displace"] = [{"node": [c.int(0, rows - 1), c.int(0, cols - 1)],
                            "by": [c.choice([0.0, 0.05, 0.3]) * spacing, 0, c.choice([0.0, 0.1]) * spacing]}]
    if ini:
        d["initial"] = ini
    method = c.choice(STEPPERS)
    dt = c.choice([0.01, 0.001, 0.03, 2e-4, 0.1])
    st = {"method": method, "dt": dt}
    if c.int(0, 1):
        st["steps"] = c.choice([1, 5, 20, 60])
    else:
        st["duration"] = _g(dt * c.choice([1, 10, 40, 100]))
    if c.int(0, 3) == 0:
        st["max_strain"] = c.choice([0.5, 5.0, 100.0])
    if method == "fuzzy":
        ctl = {"rules": rules_name, "input": "effective_force", "output": "displacement"}
        if c.int(0, 2) == 0:
            ctl["input_scale"] = c.choice([0.1, 1.0, 10.0])
        if c.int(0, 2) == 0:
            ctl["output_scale"] = c.choice([0.1, 1.0, 3.0])
        st["controller"] = ctl
    elif method == "linear":
        ctl = {}
        if c.int(0, 1):
            ctl["gain"] = c.choice([dt * dt / mass, 1e-6, 1.0])
        if c.int(0, 3) == 0:
            ctl["input_scale"] = 2.0
        if ctl:
            st["controller"] = ctl
    d["stepper"] = st
    if c.int(0, 2):
        d["probes"] = {"nodes": [[c.int(0, rows - 1), c.int(0, cols - 1)]],
                       "quantities": c.choice([["position"], ["position", "displacement"], ["velocity", "force"],
                                               ["effective_force"]])}
    ref = c.choice(REFERENCES + ("none", "DOP853"))
    r = {"method": ref}
    if ref != "none" and c.int(0, 2) == 0:
        r.update(rtol=c.choice([1e-6, 1e-8, 1e-3]), atol=c.choice([1e-8, 1e-12]))
    d["reference"] = r
    if c.int(0, 3) == 0:
        d["outputs"] = {"record_every": c.choice([1, 3, 1000])}
    return yaml.safe_dump(d, sort_keys=False, default_flow_style=None, width=1000)
