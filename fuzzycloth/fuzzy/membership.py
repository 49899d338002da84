"""The one registry of membership-function shapes (`SHAPES`): each shape's parameters, the
checks on them, its values, and its facts elsewhere: whether a `family:` may use it, its name
and parameter order in a MATLAB .fis file and in fuzzylite's .fll and FCL (the readers and
writers of fuzzycloth.fuzzy.formats take their maps from here), and its tuning roles (which
parameters move with a breakpoint, which scale as widths; fuzzycloth.tune). The rule file
schema's shape enums are filled from it. A new shape is one row of SHAPES.

Each shape skfuzzy has a function for is evaluated by skfuzzy's arithmetic (skfuzzy.membership,
repeated in fuzzy.skfuzzy_shapes and tested equal bit for bit, so that reading a rule file does not
import skfuzzy and scipy), so a rule file means exactly what the same skfuzzy code would mean. The shapes of fuzzylite that skfuzzy
lacks (cosine, concave, spike, semiellipse, arc, binary, rectangle, ramp, gaussproduct with
mean1 > mean2, discrete) have their
own numpy formula, fuzzylite's (term.py) with its edge cases; skfuzzy's memberships are arrays,
so compiled to skfuzzy such a term is sampled on the universe like any other.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from . import skfuzzy_shapes as fuzz   # skfuzzy.membership's functions, repeated


@dataclass(frozen=True)
class Shape:
    name: str
    params: tuple[str, ...]           # parameter names, in file order
    evaluate: Callable[[np.ndarray, Sequence[float]], np.ndarray]
    ordered: tuple[int, ...] = ()      # indices that must be non-decreasing
    positive: tuple[int, ...] = ()     # indices that must be > 0
    nonzero: tuple[int, ...] = ()      # indices that must be != 0
    centre: Callable[[Sequence[float]], float] | None = None  # a point that must lie in the universe
    breakpoints: Callable[[Sequence[float]], Sequence[float]] | None = None  # kinks of the shape
    doc: str = ""
    family: bool = False               # a `family:` of evenly spaced terms may have this shape (family_terms)
    matlab: tuple | None = None        # (its name in a .fis file, MATLAB's parameters as indices of ours)
    fuzzylite: tuple | None = None     # (its term class in .fll and FCL, fuzzylite's parameters as indices of ours)
    locations: tuple[int, ...] | None = None   # tuning: the parameters that are breakpoints (None: not tunable)
    widths: tuple[int, ...] = ()       # tuning: the parameters that scale as widths
    pairs: bool = False                # params are (x, y) pairs, as many as limits.TERM_POINTS allows
    more: Callable[[Sequence[float], tuple], list[str]] | None = None   # further checks (params, universe)
    inverse: Callable[[np.ndarray, Sequence[float]], np.ndarray] | None = None   # monotonic: x of membership y

    def check(self, p: Sequence[float], universe: tuple[float, float]) -> list[str]:
        """Problems with parameters p, each a sentence that says what is allowed."""
        if self.pairs:
            from .. import limits
            if len(p) % 2 or len(p) < 4:
                return [f"{self.name} takes pairs x1 y1 x2 y2 ... (at least two points), got {len(p)} numbers"]
            if len(p) // 2 > limits.TERM_POINTS.value:
                return [limits.TERM_POINTS.exceeded(f"the {self.name} term", len(p) // 2)]
        elif len(p) != len(self.params):
            return [f"{self.name} takes {len(self.params)} parameters [{', '.join(self.params)}], got {len(p)}"]
        out = list(self.more(p, universe)) if self.more is not None else []
        ordered = [p[i] for i in self.ordered]
        if any(b < a for a, b in zip(ordered, ordered[1:])):
            names = " <= ".join(self.params[i] for i in self.ordered)
            out.append(f"{self.name} parameters must satisfy {names}, got {list(p)}")
        for i in self.positive:
            if not p[i] > 0:
                out.append(f"{self.name} parameter {self.params[i]} must be > 0, got {p[i]}")
        for i in self.nonzero:
            if p[i] == 0:
                out.append(f"{self.name} parameter {self.params[i]} must not be 0")
        if not out and self.centre is not None:
            c = self.centre(p)
            lo, hi = universe
            if not lo <= c <= hi:
                out.append(f"{self.name} centre {c:g} lies outside the universe [{lo:g}, {hi:g}]; "
                           "the peak (or centre) of a term must be inside it (outer feet may lie beyond)")
        return out


def _pl(points):
    return lambda p: [p[i] for i in points]


# --- fuzzylite's shapes skfuzzy has no function for (formulas and edge cases of fuzzylite's term.py:
# NaN at a NaN input, the same comparisons at the ends) -----------------------------------------
def _nan_where_nan(x, y):
    return np.where(np.isnan(x), np.nan, y)


def cosine(x, p):
    x = np.asarray(x, dtype=float)
    c, w = p
    within = (x >= c - 0.5 * w) & (x <= c + 0.5 * w)
    return _nan_where_nan(x, np.where(np.isfinite(x) & within, 0.5 * (1.0 + np.cos(2.0 / w * np.pi * (x - c))), 0.0))


def concave(x, p):
    x = np.asarray(x, dtype=float)
    i, e = p
    return _nan_where_nan(x, np.where((i <= e) & (x < e), (e - i) / (2.0 * e - i - x),
                                      np.where((i >= e) & (x > e), (i - e) / (i - 2.0 * e + x), 1.0)))


def spike(x, p):
    x = np.asarray(x, dtype=float)
    c, w = p
    return _nan_where_nan(x, np.exp(-np.abs(10.0 / w * (x - c))))


def semiellipse(x, p):
    x = np.asarray(x, dtype=float)
    s, e = min(p), max(p)
    r = (e - s) / 2
    c = s + r
    # fuzzylite's formula, the square root's argument held at 0: rounding makes it negative beside
    # an end (fuzzylite gives NaN there, e.g. at x = start of SemiEllipse 0.333 1)
    return _nan_where_nan(x, np.where((x >= s) & (x <= e), np.sqrt(np.maximum(r ** 2 - np.square(x - c), 0.0)) / r,
                                      0.0))


def arc(x, p):
    x = np.asarray(x, dtype=float)
    s, e = p
    r = e - s
    c = s + r
    left, right = s > e, s < e
    return _nan_where_nan(x, np.where((left & (c <= x) & (x <= s)) | (right & (s <= x) & (x <= c)),
                                      np.sqrt(np.maximum(r ** 2 - np.square(x - c), 0.0)) / abs(r),
                                      ((left & (x < e)) | (right & (x > e))).astype(float)))


def binary(x, p):
    x = np.asarray(x, dtype=float)
    s, side = p
    return _nan_where_nan(x, np.where(((side > 0) & (x >= s)) | ((side < 0) & (x <= s)), 1.0, 0.0))


def rectangle(x, p):
    x = np.asarray(x, dtype=float)
    s, e = min(p), max(p)
    return _nan_where_nan(x, ((s <= x) & (x <= e)).astype(float))


def ramp(x, p):
    x = np.asarray(x, dtype=float)
    s, e = p
    up, down = s < e, s > e
    y = np.where(up & (e > x) & (x > s), (x - s) / (e - s),
                 np.where(down & (e < x) & (x < s), (s - x) / (s - e),
                          ((up & (x >= e)) | (down & (x <= e))).astype(float)))
    return np.where(np.isnan(x) | (up == down), np.nan, y)


def gaussproduct(x, p):
    x = np.asarray(x, dtype=float)
    m1, s1, m2, s2 = p
    a = np.where(x < m1, np.exp(-np.square(x - m1) / (2.0 * s1 ** 2)), 1.0)
    b = np.where(x > m2, np.exp(-np.square(x - m2) / (2.0 * s2 ** 2)), 1.0)
    return _nan_where_nan(x, a * b)


def _sigmoid(x, centre, slope):
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-slope * (x - centre)))


def absdsigmf(x, p):
    x = np.asarray(x, dtype=float)
    return _nan_where_nan(x, np.abs(_sigmoid(x, p[0], p[1]) - _sigmoid(x, p[2], p[3])))


def dsigmf_dips(p, universe) -> float:
    """How far below 0 skfuzzy's dsigmf s1 - s2 goes on the universe (20001 points; 0: never)."""
    x = np.linspace(universe[0], universe[1], 20001)
    with np.errstate(over="ignore"):
        return max(0.0, -float(np.min(_sigmoid(x, p[0], p[1]) - _sigmoid(x, p[2], p[3]))))


def discrete(x, p):
    return np.interp(np.asarray(x, dtype=float), np.asarray(p[0::2], dtype=float), np.asarray(p[1::2], dtype=float))


# the inverse of a monotonic shape at membership y in (0, 1] (fuzzylite's `tsukamoto`)
def _ramp_inverse(y, p):
    return p[0] + (p[1] - p[0]) * np.asarray(y, dtype=float)


def _concave_inverse(y, p):
    i, e = p
    return (i - e) / np.asarray(y, dtype=float) + 2 * e - i


def _arc_inverse(y, p):
    s, e = p
    r = e - s
    return e + (-1 if s < e else 1) * np.sqrt(r ** 2 - np.square(np.asarray(y, dtype=float) * r))


def _sig_inverse(y, p):
    return p[0] + np.log(1.0 / np.asarray(y, dtype=float) - 1.0) / -p[1]


def _s_inverse(y, p):
    s, e = p
    y = np.asarray(y, dtype=float)
    return np.where(y <= 0.5, s + (e - s) * np.sqrt(y / 2), e - (e - s) * np.sqrt((1 - y) / 2))


def _z_inverse(y, p):
    s, e = p
    y = np.asarray(y, dtype=float)
    return np.where(y <= 0.5, e - (e - s) * np.sqrt(y / 2), s + (e - s) * np.sqrt((1 - y) / 2))


def _distinct(name: str, what: str):
    return lambda p, universe: [] if p[0] != p[1] else [f"{name} needs {what}, got {list(p)}"]


def _discrete_checks(p, universe) -> list[str]:
    xs, ys = p[0::2], p[1::2]
    out = []
    if any(b < a for a, b in zip(xs, xs[1:])):
        k = next(k for k in range(1, len(xs)) if xs[k] < xs[k - 1])
        out.append(f"discrete points must have non-decreasing x; point {k + 1} has x = {xs[k]:g} after "
                   f"{xs[k - 1]:g}")
    bad = [y for y in ys if not 0.0 <= y <= 1.0]
    if bad:
        out.append(f"discrete memberships y must lie in [0, 1], got {bad[0]:g}")
    if not out and max(ys) <= 0:
        out.append("discrete memberships are all 0; a term must reach above 0")
    return out


def _discrete_centre(p) -> float:
    ys = list(p[1::2])
    return p[2 * ys.index(max(ys))]


SHAPES: dict[str, Shape] = {s.name: s for s in [
    Shape("trimf", ("a", "b", "c"), lambda x, p: fuzz.trimf(x, list(p)), ordered=(0, 1, 2),
          centre=lambda p: p[1], breakpoints=_pl((0, 1, 2)), doc="triangle with feet a, c and peak b",
          family=True, matlab=("trimf", (0, 1, 2)), fuzzylite=("Triangle", (0, 1, 2)), locations=(0, 1, 2)),
    Shape("trapmf", ("a", "b", "c", "d"), lambda x, p: fuzz.trapmf(x, list(p)), ordered=(0, 1, 2, 3),
          centre=lambda p: 0.5 * (p[1] + p[2]), breakpoints=_pl((0, 1, 2, 3)), doc="trapezoid, feet a, d, top b..c",
          family=True, matlab=("trapmf", (0, 1, 2, 3)), fuzzylite=("Trapezoid", (0, 1, 2, 3)), locations=(0, 1, 2, 3)),
    Shape("gaussmf", ("mean", "sigma"), lambda x, p: fuzz.gaussmf(x, p[0], p[1]), positive=(1,),
          centre=lambda p: p[0], breakpoints=lambda p: [p[0]], doc="Gaussian",
          family=True, matlab=("gaussmf", (1, 0)), fuzzylite=("Gaussian", (0, 1)), locations=(0,), widths=(1,)),
    Shape("gauss2mf", ("mean1", "sigma1", "mean2", "sigma2"),
          lambda x, p: fuzz.gauss2mf(x, p[0], p[1], p[2], p[3]), ordered=(0, 2), positive=(1, 3),
          centre=lambda p: 0.5 * (p[0] + p[2]), breakpoints=lambda p: [p[0], p[2]],
          doc="two half-Gaussians, flat between mean1 and mean2",
          matlab=("gauss2mf", (1, 0, 3, 2)), fuzzylite=("GaussianProduct", (0, 1, 2, 3)), locations=(0, 2), widths=(1, 3)),
    Shape("gbellmf", ("a", "b", "c"), lambda x, p: fuzz.gbellmf(x, p[0], p[1], p[2]), positive=(0, 1),
          centre=lambda p: p[2], breakpoints=lambda p: [p[2]], doc="generalised bell: width a, slope b, centre c",
          family=True, matlab=("gbellmf", (0, 1, 2)), fuzzylite=("Bell", (2, 0, 1)), locations=(2,), widths=(0,)),
    Shape("sigmf", ("b", "c"), lambda x, p: fuzz.sigmf(x, p[0], p[1]), nonzero=(1,),
          centre=lambda p: p[0], doc="sigmoid centred at b with slope c",
          matlab=("sigmf", (1, 0)), fuzzylite=("Sigmoid", (0, 1)), inverse=_sig_inverse),
    Shape("dsigmf", ("b1", "c1", "b2", "c2"), lambda x, p: fuzz.dsigmf(x, p[0], p[1], p[2], p[3]),
          nonzero=(1, 3), centre=lambda p: 0.5 * (p[0] + p[2]), doc="difference of two sigmoids",
          matlab=("dsigmf", (1, 0, 3, 2)), fuzzylite=("SigmoidDifference", (0, 1, 3, 2))),
    Shape("psigmf", ("b1", "c1", "b2", "c2"), lambda x, p: fuzz.psigmf(x, p[0], p[1], p[2], p[3]),
          nonzero=(1, 3), centre=lambda p: 0.5 * (p[0] + p[2]), doc="product of two sigmoids",
          matlab=("psigmf", (1, 0, 3, 2)), fuzzylite=("SigmoidProduct", (0, 1, 3, 2))),
    Shape("pimf", ("a", "b", "c", "d"), lambda x, p: fuzz.pimf(x, p[0], p[1], p[2], p[3]), ordered=(0, 1, 2, 3),
          centre=lambda p: 0.5 * (p[1] + p[2]), breakpoints=_pl((0, 1, 2, 3)), doc="pi-shaped (spline)",
          matlab=("pimf", (0, 1, 2, 3)), fuzzylite=("PiShape", (0, 1, 2, 3)), locations=(0, 1, 2, 3)),
    Shape("smf", ("a", "b"), lambda x, p: fuzz.smf(x, p[0], p[1]), ordered=(0, 1),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)), doc="S-shaped, 0 below a, 1 above b",
          matlab=("smf", (0, 1)), fuzzylite=("SShape", (0, 1)), locations=(0, 1), inverse=_s_inverse),
    Shape("zmf", ("a", "b"), lambda x, p: fuzz.zmf(x, p[0], p[1]), ordered=(0, 1),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)), doc="Z-shaped, 1 below a, 0 above b",
          matlab=("zmf", (0, 1)), fuzzylite=("ZShape", (0, 1)), locations=(0, 1), inverse=_z_inverse),
    Shape("piecemf", ("a", "b", "c"), lambda x, p: fuzz.piecemf(x, list(p)), ordered=(0, 1, 2),
          centre=lambda p: p[1], breakpoints=_pl((0, 1, 2)), doc="piecewise linear: 0 below a, rising to 1 at c",
          locations=(0, 1, 2)),
    Shape("cosine", ("centre", "width"), cosine, positive=(1,), centre=lambda p: p[0],
          breakpoints=lambda p: [p[0] - 0.5 * p[1], p[0], p[0] + 0.5 * p[1]],
          doc="raised cosine of the given width, 0 beyond centre -/+ width/2",
          fuzzylite=("Cosine", (0, 1)), locations=(0,), widths=(1,)),
    Shape("concave", ("inflection", "end"), concave, more=_distinct("concave", "inflection != end"),
          centre=lambda p: p[0], breakpoints=_pl((0, 1)),
          doc="concave edge: 1 from end on (away from the inflection), 0.5 at the inflection",
          fuzzylite=("Concave", (0, 1)), locations=(0, 1), inverse=_concave_inverse),
    Shape("spike", ("centre", "width"), spike, positive=(1,), centre=lambda p: p[0], breakpoints=lambda p: [p[0]],
          doc="exp(-|10 (x - centre) / width|)", fuzzylite=("Spike", (0, 1)), locations=(0,), widths=(1,)),
    Shape("semiellipse", ("start", "end"), semiellipse, more=_distinct("semiellipse", "start != end"),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=lambda p: [p[0], 0.5 * (p[0] + p[1]), p[1]],
          doc="upper half of an ellipse over start..end", fuzzylite=("SemiEllipse", (0, 1)), locations=(0, 1)),
    Shape("arc", ("start", "end"), arc, more=_distinct("arc", "start != end"),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)),
          doc="quarter circle from 0 at start to 1 at end, 1 beyond end", fuzzylite=("Arc", (0, 1)),
          locations=(0, 1), inverse=_arc_inverse),
    Shape("binary", ("start", "side"), binary,
          more=lambda p, u: [] if p[1] in (-1.0, 1.0) else [f"binary side must be 1 (membership 1 from start up) "
                                                          f"or -1 (from start down), got {p[1]:g}"],
          centre=lambda p: p[0], breakpoints=lambda p: [p[0]], doc="1 at x >= start (side 1) or x <= start (side -1)",
          fuzzylite=("Binary", (0, 1)), locations=(0,)),
    Shape("rectangle", ("start", "end"), rectangle, centre=lambda p: 0.5 * (p[0] + p[1]),
          breakpoints=_pl((0, 1)), doc="1 between start and end (either order), else 0", fuzzylite=("Rectangle", (0, 1)), locations=(0, 1)),
    Shape("ramp", ("start", "end"), ramp, more=_distinct("ramp", "start != end (it is NaN everywhere otherwise)"),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)),
          doc="0 at start, rising linearly to 1 at end and 1 beyond (either direction)",
          fuzzylite=("Ramp", (0, 1)), locations=(0, 1), inverse=_ramp_inverse),
    Shape("gaussproduct", ("mean1", "sigma1", "mean2", "sigma2"), gaussproduct, positive=(1, 3),
          more=lambda p, u: [] if p[0] > p[2] else [f"gaussproduct with mean1 <= mean2 is gauss2mf {list(p)}; use "
                                                 "gauss2mf (the same membership, in every format)"],
          centre=lambda p: 0.5 * (p[0] + p[2]), breakpoints=lambda p: [p[0], p[2]],
          doc="product of a rising half-Gaussian below mean1 and a falling one above mean2 < mean1: "
              "overlapping halves, a peak below 1 (for mean1 <= mean2 it is gauss2mf)",
          fuzzylite=("GaussianProduct", (0, 1, 2, 3)), locations=(0, 2), widths=(1, 3)),
    Shape("absdsigmf", ("b1", "c1", "b2", "c2"), absdsigmf, nonzero=(1, 3),
          more=lambda p, u: [] if dsigmf_dips(p, u) > 1e-12 else [
              f"absdsigmf {list(p)} never differs from dsigmf on the universe; use dsigmf (the same membership)"],
          centre=lambda p: 0.5 * (p[0] + p[2]), breakpoints=lambda p: [p[0], p[2]] + (
              [(p[1] * p[0] - p[3] * p[2]) / (p[1] - p[3])] if p[1] != p[3] else []),   # and the kink s1 = s2
          doc="|s1 - s2| of two sigmoids (fuzzylite's SigmoidDifference where s2 exceeds s1 on the universe)",
          fuzzylite=("SigmoidDifference", (0, 1, 3, 2))),
    Shape("discrete", ("x", "y"), discrete, pairs=True, more=_discrete_checks, centre=_discrete_centre,
          breakpoints=lambda p: list(p[0::2]), doc="piecewise linear through points (x, y), holding the end values",
          fuzzylite=("Discrete", ())),
]}


# fuzzylite's hedges (hedge.py): each maps a membership m to the hedged membership. `any` is 1
# whatever m (it needs no term); several apply right to left ('very extremely T' = very(extremely(T))).
HEDGES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "not": lambda m: 1 - m,
    "very": lambda m: m ** 2,
    "somewhat": lambda m: np.sqrt(m),
    "extremely": lambda m: np.where(m <= 0.5, 2 * m ** 2, 1 - 2 * (1 - m) ** 2),
    "seldom": lambda m: np.where(m <= 0.5, np.sqrt(0.5 * m), 1 - np.sqrt(0.5 * (1 - m))),
    "any": lambda m: np.full_like(m, 1.0),
}


def hedged(m: np.ndarray, hedges: Sequence[str]) -> np.ndarray:
    """The membership `hedges... T` from T's membership m (fuzzylite's order: the last hedge first)."""
    for h in reversed(hedges):
        m = HEDGES[h](m)
    return m


FAMILY_SHAPES = tuple(n for n, s in SHAPES.items() if s.family)
TUNABLE_SHAPES = tuple(n for n, s in SHAPES.items() if s.locations is not None)


def family_terms(labels: Sequence[str], shape: str, span: tuple[float, float], *,
                 plateau: float = 0.5, width: float = 0.5, slope: float = 2.0) -> list[tuple[str, list[float]]]:
    """An evenly spaced family of terms: centres spread over `span`, spacing h.

    trimf:   [c-h, c, c+h] (neighbours cross at 0.5; outer feet lie h beyond the span)
    trapmf:  top of width plateau*h, feet at c -/+ (h - plateau*h/2) (memberships sum to 1)
    gaussmf: sigma = width*h
    gbellmf: a = h/2 (membership 0.5 half-way to the neighbour), b = slope
    """
    n = len(labels)
    lo, hi = span
    h = (hi - lo) / (n - 1)
    out = []
    for k, label in enumerate(labels):
        c = lo + k * h
        if shape == "trimf":
            p = [c - h, c, c + h]
        elif shape == "trapmf":
            w = plateau * h / 2
            p = [c - (h - w), c - w, c + w, c + (h - w)]
        elif shape == "gaussmf":
            p = [c, width * h]
        elif shape == "gbellmf":
            p = [h / 2, slope, c]
        else:  # pragma: no cover - the schema admits only FAMILY_SHAPES
            raise ValueError(shape)
        out.append((label, [float(v) for v in p]))
    return out
