"""A plain evaluator of the real-file corpus, written apart from fuzzycloth's code: MATLAB's
semantics, in numpy, straight from the file for .fis (its own small reader) and from the
loaded spec's structure for .fcl (the terms' numbers and the rules' trees; every membership
and every operator is computed here).

    memberships exact at the input (MATLAB's formulas); AND min / prod, OR max / probor,
    NOT 1 - mu, a rule's strength times its weight; implication min on the output universe
    sampled on N points; aggregation max; centroid, mom, som, lom on those N points; where
    no rule fires, the file's value (MATLAB: the middle of the range; FCL: DEFAULT).
"""
from __future__ import annotations

import math
import re

import numpy as np


# --- membership functions, in MATLAB's parameter order ----------------------------------------
def trimf(x, a, b, c):
    x = np.asarray(x, dtype=float)
    y = np.zeros_like(x)
    if a != b:
        up = (a < x) & (x < b)
        y[up] = (x[up] - a) / (b - a)
    if b != c:
        down = (b < x) & (x < c)
        y[down] = (c - x[down]) / (c - b)
    y[x == b] = 1.0
    return y


def trapmf(x, a, b, c, d):
    x = np.asarray(x, dtype=float)
    y = np.zeros_like(x)
    if a != b:
        up = (a < x) & (x < b)
        y[up] = (x[up] - a) / (b - a)
    y[(b <= x) & (x <= c)] = 1.0
    if c != d:
        down = (c < x) & (x < d)
        y[down] = (d - x[down]) / (d - c)
    return y


def gaussmf(x, sigma, c):
    return np.exp(-((np.asarray(x, dtype=float) - c) ** 2) / (2 * sigma ** 2))


def gbellmf(x, a, b, c):
    return 1.0 / (1.0 + np.abs((np.asarray(x, dtype=float) - c) / a) ** (2 * b))


def gauss2mf(x, s1, c1, s2, c2):
    """MATLAB's gauss2mf [sigma1 c1 sigma2 c2]: the left Gaussian below c1, the right one above c2, 1 between."""
    x = np.asarray(x, dtype=float)
    left = np.where(x < c1, np.exp(-((x - c1) ** 2) / (2 * s1 ** 2)), 1.0)
    right = np.where(x > c2, np.exp(-((x - c2) ** 2) / (2 * s2 ** 2)), 1.0)
    return left * right


def sigmf(x, a, c):
    return 1.0 / (1.0 + np.exp(-a * (np.asarray(x, dtype=float) - c)))


def points(x, *p):
    """FCL's (x, y) points: straight lines between them, the end values held."""
    xs, ys = np.asarray(p[0::2], dtype=float), np.asarray(p[1::2], dtype=float)
    return np.interp(np.asarray(x, dtype=float), xs, ys)


MATLAB = {"trimf": (trimf, 3), "trapmf": (trapmf, 4), "gaussmf": (gaussmf, 2), "gbellmf": (gbellmf, 3),
          "sigmf": (sigmf, 2), "gauss2mf": (gauss2mf, 4)}
# fuzzycloth's spec parameters -> these functions (the .fcl side)
FROM_SPEC = {"trimf": lambda p: (trimf, p), "trapmf": lambda p: (trapmf, p),
             "gaussmf": lambda p: (gaussmf, (p[1], p[0])), "gbellmf": lambda p: (gbellmf, p),
             "sigmf": lambda p: (sigmf, (p[1], p[0])), "discrete": lambda p: (points, p)}


class Unreadable(Exception):
    """A file this plain reader does not evaluate (it says what)."""


# --- a system: what the evaluator needs -----------------------------------------------------------
class System:
    def __init__(self, inputs, outputs, rules, and_op, or_op, defuzz, *, sugeno=False, imp="min", agg="max"):
        self.inputs = inputs      # [(lo, hi, [(f, params)])]
        self.outputs = outputs    # [(lo, hi, [(f, params)], no_fire)]; Sugeno: [(lo, hi, [coefficients], no_fire)]
        self.rules = rules        # [(condition, {output index: term index}, weight)]
        self.and_op, self.or_op, self.defuzz = and_op, or_op, defuzz
        self.sugeno, self.imp, self.agg = sugeno, imp, agg

    def breakpoints(self, k):
        """Parameters of input k's terms that are kinks (feet, peaks, corners, points' x)."""
        out = []
        for f, p in self.inputs[k][2]:
            if f in (trimf, trapmf):
                out += list(p)
            elif f is points:
                out += list(p[0::2])
        return sorted(set(out))

    def evaluate(self, x: np.ndarray, n_points: list[int]) -> np.ndarray:
        """Outputs (rows x outputs) at input rows x (rows x inputs), inputs clipped to their range."""
        x = np.asarray(x, dtype=float)
        x = np.clip(x, [lo for lo, _, _ in self.inputs], [hi for _, hi, _ in self.inputs])
        mu = [[f(x[:, k], *p) for f, p in terms] for k, (_, _, terms) in enumerate(self.inputs)]
        strength = [np.asarray(self._cond(c, mu, len(x))) * w for c, _, w in self.rules]
        out = np.empty((len(x), len(self.outputs)))
        if self.sugeno:
            return self._sugeno(x, strength, out)
        for j, (lo, hi, terms, no_fire) in enumerate(self.outputs):
            grid = np.linspace(lo, hi, n_points[j])
            sets = [f(grid, *p) for f, p in terms]
            agg = np.zeros((len(x), grid.size))
            for (c, then, w), s in zip(self.rules, strength):
                if j in then:
                    cut = (np.minimum(s[:, None], sets[then[j]][None, :]) if self.imp == "min"
                           else s[:, None] * sets[then[j]][None, :])
                    agg = (np.maximum(agg, cut) if self.agg == "max" else agg + cut if self.agg == "sum"
                           else agg + cut - agg * cut)
            out[:, j] = [self._defuzz(grid, row, no_fire) for row in agg]
        return out

    def _sugeno(self, x, strength, out):
        """Each output term's firing (its rules' strengths joined by the aggregation: MATLAB's 'sum'
        is every rule on its own), times its value at x (a constant, or c1 x1 + ... + cn xn + c0),
        weighted-averaged ('wtaver') or summed ('wtsum')."""
        for j, (_, _, terms, no_fire) in enumerate(self.outputs):
            w = np.zeros((len(x), len(terms)))
            for (c, then, _), s in zip(self.rules, strength):
                if j in then:
                    t = then[j]
                    w[:, t] = (np.maximum(w[:, t], s) if self.agg == "max" else w[:, t] + s if self.agg == "sum"
                               else w[:, t] + s - w[:, t] * s)
            z = np.stack([np.full(len(x), c[0]) if len(c) == 1 else x @ np.asarray(c[:-1]) + c[-1] for c in terms], axis=1)
            total = w.sum(axis=1)
            num = (w * z).sum(axis=1)
            if self.defuzz == "wtsum":
                out[:, j] = np.where(total > 0, num, no_fire)
            else:
                out[:, j] = np.where(total > 0, num / np.where(total > 0, total, 1.0), no_fire)
        return out

    def _cond(self, c, mu, n):
        kind = c[0]
        if kind == "is":
            _, k, t, neg = c
            m = mu[k][t]
            return 1.0 - m if neg else m
        if kind == "not":
            return 1.0 - self._cond(c[1], mu, n)
        a, b = self._cond(c[1], mu, n), self._cond(c[2], mu, n)
        if kind == "and":
            return np.minimum(a, b) if self.and_op == "min" else a * b
        return np.maximum(a, b) if self.or_op == "max" else a + b - a * b

    def _defuzz(self, grid, mu, no_fire):
        total = mu.sum()
        if total <= 0:
            return no_fire
        if self.defuzz == "centroid":
            return float((grid * mu).sum() / total)
        top = grid[mu >= mu.max()]
        if self.defuzz == "mom":
            return float(top.mean())
        if self.defuzz == "som":
            return float(top.min())
        if self.defuzz == "lom":
            return float(top.max())
        raise Unreadable(f"defuzzification {self.defuzz}")


# --- a plain .fis reader (index-based, as MATLAB's own) --------------------------------------------
def read_fis(text: str) -> System:
    sections: list = []
    for raw in text.replace("\r", "").split("\n"):
        s = raw.strip()
        if not s or s.startswith("%"):
            continue
        m = re.fullmatch(r"\[(\w+)\]", s)
        if m:
            sections.append((m.group(1).lower(), {}, []))
        elif sections[-1][0] == "rules":
            sections[-1][2].append(s)
        else:
            k, _, v = s.partition("=")
            sections[-1][1][k.strip().lower()] = v.strip()
    system = next(d for n, d, _ in sections if n == "system")
    unq = lambda v: v.strip().strip("'").lower()
    sugeno = unq(system.get("type", "'mamdani'")) == "sugeno"
    imp, agg = unq(system.get("impmethod", "'min'")), unq(system.get("aggmethod", "'max'"))
    if imp not in ("min", "prod") or agg not in ("max", "sum", "probor"):
        raise Unreadable(f"implication {imp} or aggregation {agg}")

    def variable(d):
        lo, hi = (float(v) for v in d["range"].strip("[]").split())
        terms = []
        for k in range(1, 1000):
            mf = d.get(f"mf{k}")
            if mf is None:
                break
            m = re.fullmatch(r"'?(.*?)'?\s*:\s*'(\w+)'\s*,\s*\[(.*)\]", mf)
            if m.group(2) in ("constant", "linear"):      # a Sugeno output: its coefficients
                terms.append(tuple(float(v) for v in m.group(3).split()))
                continue
            f, count = MATLAB[m.group(2)]
            terms.append((f, tuple(float(v) for v in m.group(3).split()[:count])))
        return lo, hi, terms

    ins = [variable(d) for n, d, _ in sections if re.fullmatch(r"input\d+", n)]
    outs = [variable(d) + (0.5 * sum(variable(d)[:2]),) for n, d, _ in sections if re.fullmatch(r"output\d+", n)]
    rows = next((r for n, _, r in sections if n == "rules"), [])
    rules = []
    for row in rows:
        body, _, conn = row.partition(":")
        codes, weight = re.match(r"(.*)\(([^)]*)\)\s*$", body).groups()
        nums = [float(v) for v in codes.replace(",", " ").split()]
        cond = None
        for k, code in enumerate(nums[:len(ins)]):
            if code == 0:
                continue
            atom = ("is", k, int(abs(code)) - 1, code < 0)
            cond = atom if cond is None else ("and" if conn.strip() == "1" else "or", cond, atom)
        then = {j: int(c) - 1 for j, c in enumerate(nums[len(ins):]) if c > 0}
        rules.append((cond, then, float(weight)))
    defuzz = unq(system.get("defuzzmethod", "'centroid'"))
    return System(ins, outs, rules, unq(system.get("andmethod", "'min'")), unq(system.get("ormethod", "'max'")),
                  defuzz, sugeno=sugeno, imp="prod" if sugeno else imp, agg="sum" if sugeno else agg)


# --- an .fcl file's structure, from the loaded spec --------------------------------------------------
def from_spec(spec) -> System:
    from fuzzycloth.fuzzy.spec import And, Is, Not, Or

    def terms(v):
        out = []
        for t in v.terms:
            if t.shape in ("constant", "linear"):      # a Sugeno output: its coefficients
                out.append(tuple(t.params))
                continue
            if t.shape not in FROM_SPEC:
                raise Unreadable(f"term shape {t.shape}")
            out.append(FROM_SPEC[t.shape](tuple(t.params)))
        return out
    index = {v.name: (k, {t.label: j for j, t in enumerate(v.terms)}) for k, v in enumerate(spec.inputs)}
    out_index = {v.name: (k, {t.label: j for j, t in enumerate(v.terms)}) for k, v in enumerate(spec.outputs)}

    def tree(e):
        if isinstance(e, Is):
            k, ts = index[e.variable]
            return ("is", k, ts[e.term], e.negated)
        if isinstance(e, Not):
            return ("not", tree(e.operand))
        return ("and" if isinstance(e, And) else "or", tree(e.left), tree(e.right))
    rules = [(tree(r.antecedent), {out_index[c.variable][0]: out_index[c.variable][1][c.term] for c in r.consequents},
              r.weight) for r in spec.rules]
    if len({o.defuzzify for o in spec.outputs}) > 1:
        raise Unreadable("outputs defuzzified differently")
    ins = [(v.universe[0], v.universe[1], terms(v)) for v in spec.inputs]
    outs = [(v.universe[0], v.universe[1], terms(v), v.no_fire if v.no_fire is not None else math.nan)
            for v in spec.outputs]
    if spec.implication not in ("min", "product") or spec.aggregation not in ("max", "sum", "probsum"):
        raise Unreadable(f"implication {spec.implication} or aggregation {spec.aggregation}")
    return System(ins, outs, rules, "min" if spec.and_op == "min" else "prod",
                  "max" if spec.or_op == "max" else "probor", spec.outputs[0].defuzzify,
                  sugeno=spec.kind == "sugeno", imp="min" if spec.implication == "min" else "prod",
                  agg={"max": "max", "sum": "sum", "probsum": "probor"}[spec.aggregation])
