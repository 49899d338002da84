"""Membership-function shapes: their parameters, the checks on them, and their values.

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
          centre=lambda p: p[1], breakpoints=_pl((0, 1, 2)), doc="triangle with feet a, c and peak b"),
    Shape("trapmf", ("a", "b", "c", "d"), lambda x, p: fuzz.trapmf(x, list(p)), ordered=(0, 1, 2, 3),
          centre=lambda p: 0.5 * (p[1] + p[2]), breakpoints=_pl((0, 1, 2, 3)), doc="trapezoid, feet a, d, top b..c"),
    Shape("gaussmf", ("mean", "sigma"), lambda x, p: fuzz.gaussmf(x, p[0], p[1]), positive=(1,),
          centre=lambda p: p[0], breakpoints=lambda p: [p[0]], doc="Gaussian"),
    Shape("gauss2mf", ("mean1", "sigma1", "mean2", "sigma2"),
          lambda x, p: fuzz.gauss2mf(x, p[0], p[1], p[2], p[3]), ordered=(0, 2), positive=(1, 3),
          centre=lambda p: 0.5 * (p[0] + p[2]), breakpoints=lambda p: [p[0], p[2]],
          doc="two half-Gaussians, flat between mean1 and mean2"),
    Shape("gbellmf", ("a", "b", "c"), lambda x, p: fuzz.gbellmf(x, p[0], p[1], p[2]), positive=(0, 1),
          centre=lambda p: p[2], breakpoints=lambda p: [p[2]], doc="generalised bell: width a, slope b, centre c"),
    Shape("sigmf", ("b", "c"), lambda x, p: fuzz.sigmf(x, p[0], p[1]), nonzero=(1,),
          centre=lambda p: p[0], doc="sigmoid centred at b with slope c"),
    Shape("dsigmf", ("b1", "c1", "b2", "c2"), lambda x, p: fuzz.dsigmf(x, p[0], p[1], p[2], p[3]),
          nonzero=(1, 3), centre=lambda p: 0.5 * (p[0] + p[2]), doc="difference of two sigmoids"),
    Shape("psigmf", ("b1", "c1", "b2", "c2"), lambda x, p: fuzz.psigmf(x, p[0], p[1], p[2], p[3]),
          nonzero=(1, 3), centre=lambda p: 0.5 * (p[0] + p[2]), doc="product of two sigmoids"),
    Shape("pimf", ("a", "b", "c", "d"), lambda x, p: fuzz.pimf(x, p[0], p[1], p[2], p[3]), ordered=(0, 1, 2, 3),
          centre=lambda p: 0.5 * (p[1] + p[2]), breakpoints=_pl((0, 1, 2, 3)), doc="pi-shaped (spline)"),
    Shape("smf", ("a", "b"), lambda x, p: fuzz.smf(x, p[0], p[1]), ordered=(0, 1),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)), doc="S-shaped, 0 below a, 1 above b"),
    Shape("zmf", ("a", "b"), lambda x, p: fuzz.zmf(x, p[0], p[1]), ordered=(0, 1),
          centre=lambda p: 0.5 * (p[0] + p[1]), breakpoints=_pl((0, 1)), doc="Z-shaped, 1 below a, 0 above b"),
    Shape("piecemf", ("a", "b", "c"), lambda x, p: fuzz.piecemf(x, list(p)), ordered=(0, 1, 2),
          centre=lambda p: p[1], breakpoints=_pl((0, 1, 2)), doc="piecewise linear: 0 below a, rising to 1 at c"),
]}

FAMILY_SHAPES = ("trimf", "trapmf", "gaussmf", "gbellmf")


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
