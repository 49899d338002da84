"""The one registry of membership-function shapes (`SHAPES`): each shape's parameters, the
checks on them, its values, and its facts elsewhere: whether a `family:` may use it, its name
and parameter order in a MATLAB .fis file and in fuzzylite's .fll and FCL (the readers and
writers of fuzzycloth.fuzzy.formats take their maps from here), and its tuning roles (which
parameters move with a breakpoint, which scale as widths; fuzzycloth.tune). The rule file
schema's shape enums are filled from it. A new shape is one row of SHAPES.

Each shape is evaluated by scikit-fuzzy's own function (skfuzzy.membership), so a rule
file means exactly what the same skfuzzy code would mean.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import skfuzzy as fuzz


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

    def check(self, p: Sequence[float], universe: tuple[float, float]) -> list[str]:
        """Problems with parameters p, each a sentence that says what is allowed."""
        if len(p) != len(self.params):
            return [f"{self.name} takes {len(self.params)} parameters [{', '.join(self.params)}], got {len(p)}"]
        out = []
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
          matlab=("sigmf", (1, 0)), fuzzylite=("Sigmoid", (0, 1))),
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
          matlab=("smf", (0, 1)), fuzzylite=("SShape", (0, 1)), locations=(0, 1)),
    Shape("zmf", ("a", "b"), lambda x, p: fuzz.zmf(x, p[0], p[1]), ordered=(0, 1),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)), doc="Z-shaped, 1 below a, 0 above b",
          matlab=("zmf", (0, 1)), fuzzylite=("ZShape", (0, 1)), locations=(0, 1)),
    Shape("piecemf", ("a", "b", "c"), lambda x, p: fuzz.piecemf(x, list(p)), ordered=(0, 1, 2),
          centre=lambda p: p[1], breakpoints=_pl((0, 1, 2)), doc="piecewise linear: 0 below a, rising to 1 at c",
          locations=(0, 1, 2)),
]}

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
