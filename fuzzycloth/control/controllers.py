"""Controllers that satisfy `contract.Controller`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

from ..errors import RefusedInput


@dataclass(frozen=True)
class LinearController:
    """action = gain * observation. With gain dt^2/m the controlled step is symplectic Euler.
    `gain` is a number, or an (N, 1) array of one gain per node (dt^2/m_i: symplectic Euler with
    any masses)."""
    gain: "float | np.ndarray"
    name: str = "linear"

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:
        return self.gain * np.asarray(observation, dtype=float)


@dataclass(frozen=True)
class FunctionController:
    """Wraps an elementwise map f (for example a fuzzy evaluator of one input and one
    output): action = output_scale * f(input_scale * observation)."""
    function: Callable[[np.ndarray], np.ndarray]
    input_scale: float = 1.0
    output_scale: float = 1.0
    name: str = "function"

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:
        obs = np.asarray(observation, dtype=float)
        out = np.asarray(self.function(self.input_scale * obs), dtype=float)
        return self.output_scale * out.reshape(obs.shape)


class _CompiledCurve:
    """The arrays the compiled controlled step reads (fuzzycloth.plant.kernels)."""

    def __init__(self, c: "CurveController"):
        from ..plant.kernels import curve_index, curve_slopes
        nodes = np.ascontiguousarray(c.nodes, dtype=float)
        values = np.ascontiguousarray(c.values, dtype=float)
        if len(nodes) < 2 or np.any(np.diff(nodes) <= 0):
            raise ValueError("a control curve needs at least two strictly increasing nodes")
        self.tab = np.ascontiguousarray(np.stack([nodes, values, curve_slopes(nodes, values)], axis=1))  # (L, 3)
        self.bucket = curve_index(nodes, tuple(c.dead))
        self.dead_bounds = np.array([[d[0] for d in c.dead], [d[1] for d in c.dead]], dtype=float).reshape(2, -1)
        self.no_fire = float(c.no_fire)
        self.lo, self.hi = float(c.universe[0]), float(c.universe[1])
        self.input_scale = float(c.input_scale)
        self.output_scale = float(c.output_scale)
        self.clip_error = c.out_of_range == "error"


@dataclass(frozen=True, eq=False)
class CurveController:
    """A one-input rule base as its control curve, which the controlled stepper looks up
    inside its compiled step (fuzzycloth.control.stepper):

        action = output_scale * curve(clip(input_scale * observation, universe))

    ``curve`` is the piecewise-linear table (``nodes``, ``values``) of a table evaluator
    (``Evaluator.curve``), ``no_fire`` inside the closed ``dead`` intervals (where no rule
    fires). ``out_of_range`` 'error' refuses inputs outside the universe (ValueError, as the
    evaluator); NaN inputs are always refused. Build one with `controller_from_evaluator`.
    """
    nodes: np.ndarray
    values: np.ndarray
    dead: tuple
    no_fire: float
    universe: tuple
    input_scale: float = 1.0
    output_scale: float = 1.0
    out_of_range: str = "clip"
    input_name: str = "input"
    name: str = "curve"

    def act(self, observation: np.ndarray, dt: float) -> np.ndarray:
        obs = np.asarray(observation, dtype=float)
        z = self.input_scale * obs
        if np.isnan(z).any():
            raise ValueError(f"input '{self.input_name}' contains NaN ({int(np.isnan(z).sum())} of {z.size} "
                             "values); a fuzzy system cannot evaluate NaN")
        lo, hi = self.universe
        if self.out_of_range == "error" and ((z < lo) | (z > hi)).any():
            bad = z[(z < lo) | (z > hi)].ravel()[0]
            raise RefusedInput(f"input '{self.input_name}' = {bad:g} is outside its universe [{lo:g}, {hi:g}] "
                               "(out_of_range: error)")
        z = np.clip(z, lo, hi)
        y = np.interp(z, self.nodes, self.values)
        if len(self.dead):
            gap = np.zeros(z.shape, dtype=bool)
            for a, b in self.dead:
                gap |= (z >= a) & (z <= b)
            y = np.where(gap, self.no_fire, y)
        return self.output_scale * y

    @cached_property
    def compiled(self) -> _CompiledCurve:
        return _CompiledCurve(self)


def controller_from_evaluator(ev, input: str | None = None, output: str | None = None,
                              input_scale: float = 1.0, output_scale: float = 1.0, name: str | None = None):
    """The controller for a fuzzy evaluator ``ev`` (fuzzycloth.fuzzy.evaluator.Evaluator) mapping
    ``input`` to ``output``: a `CurveController` (fused into the compiled step) when ``ev`` is a
    one-input table evaluator, otherwise a `FunctionController` around ``ev.evaluate``. Either
    gives the same actions as ``FunctionController(lambda x: ev.evaluate({input: x})[output],
    input_scale, output_scale)``."""
    input = input or ev.input_names[0]
    output = output or ev.output_names[0]
    name = name or f"fuzzy:{ev.spec.name}"
    if getattr(ev, "method", None) == "table" and len(ev.input_names) == 1:
        nodes, values, dead, no_fire = ev.curve(output)
        universe = tuple(float(u) for u in ev.spec.variable(input).universe)
        return CurveController(nodes, values, tuple(tuple(map(float, d)) for d in dead), no_fire, universe,
                               float(input_scale), float(output_scale), ev.out_of_range(input), input, name)

    def rule_base(x, _ev=ev, _inp=input, _out=output):
        return _ev.evaluate({_inp: x})[_out]

    return FunctionController(rule_base, float(input_scale), float(output_scale), name=name)
