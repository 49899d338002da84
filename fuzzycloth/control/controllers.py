"""Controllers that satisfy `contract.Controller`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

from ..errors import BadSetting, RefusedInput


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
        from ..plant.kernels import _NO_UTAB, curve_index, curve_slopes, curve_uniform
        nodes = np.ascontiguousarray(c.nodes, dtype=float)
        values = np.ascontiguousarray(c.values, dtype=float)
        if len(nodes) < 2 or np.any(np.diff(nodes) <= 0):
            raise ValueError("a control curve needs at least two strictly increasing nodes")
        _checked_lookup(c.lookup)
        # the uniform resample (kernels.curve_uniform) or, when refused or not asked for, none: the
        # exact lookup. uniform_info says which, and what the resample adds to the curve's deviation.
        self.utab, self.uniform_info = _NO_UTAB, {"refused": "lookup 'exact' asked for"}
        if c.lookup == "uniform":
            utab, self.uniform_info = curve_uniform(nodes, values, tuple(c.dead), float(c.no_fire), c.universe,
                                                     float(c.lookup_tolerance))
            if utab is not None:
                self.utab = utab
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

    ``lookup``: 'exact' (the default) evaluates the curve as np.interp, bit for bit, in ``act`` and
    in the compiled step. 'uniform' asks for the uniform resample of
    `fuzzycloth.plant.kernels.curve_uniform` (one multiply, one truncation and one multiply-add
    per lookup instead of a bucket search), whose cells stay within ``lookup_tolerance``
    (absolute, in the curve's output units) of the curve and take the exact curve where they do
    not (jumps, dead intervals); ``act`` then computes the same resample with numpy, so the
    compiled and the plain step agree bit for bit, and ``uniform_added`` is the measured
    deviation it adds to the curve's (0 when the resample was refused and the exact lookup kept).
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
    lookup: str = "exact"
    lookup_tolerance: float = 0.0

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
        from ..plant.kernels import exact_curve, uniform_curve
        if self.lookup == "uniform" and self.compiled.utab.shape[0] > 0:
            y = uniform_curve(z, self.nodes, self.values, self.dead, self.no_fire, self.compiled.utab)
        else:
            y = exact_curve(z, self.nodes, self.values, self.dead, self.no_fire)
        return self.output_scale * y

    @cached_property
    def compiled(self) -> _CompiledCurve:
        return _CompiledCurve(self)

    @property
    def uniform_added(self) -> float:
        """The deviation the uniform resample adds to the curve's (absolute, before output_scale);
        0.0 when the curve is looked up exactly."""
        return float(self.compiled.uniform_info.get("added", 0.0)) if self.compiled.utab.shape[0] > 0 else 0.0


#: how a CurveController looks its curve up (see CurveController)
LOOKUPS = ("exact", "uniform")
#: controller_from_evaluator's 'uniform' tolerance: this share of the table's claimed bound, and at
#: most UNIFORM_MAX_REL of the output range; so the claim with the resample's deviation added is
#: at most 1.1 times the table's
UNIFORM_SHARE = 0.1
UNIFORM_MAX_REL = 1e-5
#: the environment variable that sets controller_from_evaluator's default lookup ('exact' or 'uniform')
LOOKUP_ENV = "FUZZYCLOTH_CURVE_LOOKUP"
_LOOKUPS_ALLOWED = f"expected one of {', '.join(LOOKUPS)}"


def _checked_lookup(value: str) -> str:
    """value, if it is one of LOOKUPS; else ValueError with the value and what is allowed."""
    if value not in LOOKUPS:
        raise ValueError(f"lookup {value!r}: {_LOOKUPS_ALLOWED}")
    return value


def default_lookup() -> str:
    """controller_from_evaluator's lookup when none is given: $FUZZYCLOTH_CURVE_LOOKUP, else
    'uniform'. A value that is neither is a bad setting (errors.BadSetting: exit 2 from the CLI)."""
    import os
    value = os.environ.get(LOOKUP_ENV, "").strip() or "uniform"
    if value not in LOOKUPS:
        raise BadSetting(LOOKUP_ENV, f"{value!r}: {_LOOKUPS_ALLOWED}")
    return value


def controller_from_evaluator(ev, input: str | None = None, output: str | None = None,
                              input_scale: float = 1.0, output_scale: float = 1.0, name: str | None = None,
                              lookup: str | None = None):
    """The controller for a fuzzy evaluator ``ev`` (fuzzycloth.fuzzy.evaluator.Evaluator) mapping
    ``input`` to ``output``: a `CurveController` (fused into the compiled step) when ``ev`` is a
    one-input table evaluator, otherwise a `FunctionController` around ``ev.evaluate``. With
    ``lookup='exact'`` either gives the same actions as ``FunctionController(lambda x:
    ev.evaluate({input: x})[output], input_scale, output_scale)``, bit for bit. With 'uniform'
    (the default, unless $FUZZYCLOTH_CURVE_LOOKUP says 'exact') a curve is looked up in its
    uniform resample where that stays within UNIFORM_SHARE of the table's claimed bound (and
    UNIFORM_MAX_REL of the output range) of it, exactly elsewhere; its ``uniform_added`` is then
    part of the deviation claimed for it (`claimed_deviation`)."""
    input = input or ev.input_names[0]
    output = output or ev.output_names[0]
    name = name or f"fuzzy:{ev.spec.name}"
    lookup = default_lookup() if lookup is None else _checked_lookup(lookup)
    if getattr(ev, "path", None) == "table" and len(ev.input_names) == 1:
        nodes, values, dead, no_fire = ev.curve(output)
        universe = tuple(float(u) for u in ev.spec.variable(input).universe)
        tolerance = 0.0
        if lookup == "uniform":
            claim, claim_rel = ev.deviation.bound.get(output), ev.deviation.bound_rel.get(output)
            if claim and claim_rel and np.isfinite(claim) and claim_rel > 0:
                tolerance = min(UNIFORM_SHARE * claim, UNIFORM_MAX_REL * claim / claim_rel)
        return CurveController(nodes, values, tuple(tuple(map(float, d)) for d in dead), no_fire, universe,
                               float(input_scale), float(output_scale), ev.out_of_range(input), input, name,
                               lookup, tolerance)

    def rule_base(x, _ev=ev, _inp=input, _out=output):
        return _ev.evaluate({_inp: x})[_out]

    return FunctionController(rule_base, float(input_scale), float(output_scale), name=name)


def claimed_deviation(ev, controller, output: str | None = None) -> tuple[float, float]:
    """(absolute, fraction of the output range) of the deviation from skfuzzy claimed for
    ``controller`` (built from ``ev`` by controller_from_evaluator, before its output scale): the
    evaluator's claimed bound, plus what a uniform curve lookup adds to it."""
    output = output or ev.output_names[0]
    claim, claim_rel = ev.deviation.bound.get(output), ev.deviation.bound_rel.get(output)
    if claim is None or claim_rel is None:
        claim, claim_rel = ev.deviation.max_abs[output], ev.deviation.max_rel[output]
    added = controller.uniform_added if isinstance(controller, CurveController) else 0.0
    span = claim / claim_rel if claim_rel else float("inf")
    return claim + added, claim_rel + (added / span if added else 0.0)


@dataclass(frozen=True, eq=False)
class ObservingController:
    """A controller of several observations (`observations.OBSERVATIONS`) acting in Python:
    action = output_scale * function([input_scales[k] * observation[observes[k]] for k]), for
    example a fuzzy evaluator of two inputs whose grid table was refused."""
    function: Callable
    observes: tuple
    input_scales: tuple
    output_scale: float = 1.0
    name: str = "observing"

    def act(self, observation, dt: float) -> np.ndarray:
        first = np.asarray(observation[self.observes[0]], dtype=float)
        z = [s * np.asarray(observation[k], dtype=float) for k, s in zip(self.observes, self.input_scales)]
        out = np.asarray(self.function(z), dtype=float)
        return self.output_scale * out.reshape(first.shape)


class _CompiledGrid:
    """The arrays the compiled two-input step reads (fuzzycloth.control.grid_step)."""

    def __init__(self, c: "GridController"):
        from .observations import OBSERVATIONS
        self.xs = np.ascontiguousarray(c.xs, dtype=float)
        self.ys = np.ascontiguousarray(c.ys, dtype=float)
        self.values = np.ascontiguousarray(c.values, dtype=float)
        if len(self.xs) < 2 or len(self.ys) < 2 or self.values.shape != (len(self.xs), len(self.ys)) or \
                np.any(np.diff(self.xs) <= 0) or np.any(np.diff(self.ys) <= 0):
            raise ValueError("a grid table needs at least two strictly increasing lines per input and "
                             "values of shape (lines of the first input, lines of the second)")
        self.codes = np.array([OBSERVATIONS[k].code for k in c.observes], dtype=np.int64)
        # per input: scale, universe low, universe high, refuse outside (1.0) or clip (0.0)
        self.prm = np.array([[float(s), float(u[0]), float(u[1]), float(r == "error")]
                             for s, u, r in zip(c.input_scales, c.universes, c.out_of_range)], dtype=float)
        self.output_scale = float(c.output_scale)
        self.strain = bool(np.any(self.codes == OBSERVATIONS["strain"].code))


@dataclass(frozen=True, eq=False)
class GridController:
    """A two-input rule base as its grid table (`fuzzy.grid.GridTable`: bilinear lookup, with the
    deviation bound measured against skfuzzy), each input bound to an observation:

        action = output_scale * bilinear(xs, ys, values, clip(input_scales[0] * obs[observes[0]]),
                                                         clip(input_scales[1] * obs[observes[1]]))

    each input clipped to its universe (``out_of_range`` 'error' refuses inputs outside it; NaN
    inputs are always refused). The controlled stepper evaluates it in one compiled pass over
    the nodes after the force pass (fuzzycloth.control.grid_step); ``act`` is the plain numpy
    version (`fuzzy.grid.bilinear_numpy`), which the compiled step is tested against."""
    xs: np.ndarray
    ys: np.ndarray
    values: np.ndarray
    observes: tuple
    universes: tuple
    input_scales: tuple = (1.0, 1.0)
    output_scale: float = 1.0
    out_of_range: tuple = ("clip", "clip")
    input_names: tuple = ("x", "y")
    name: str = "grid"

    def act(self, observation, dt: float) -> np.ndarray:
        from ..fuzzy.grid import bilinear_numpy
        first = np.asarray(observation[self.observes[0]], dtype=float)
        z = []
        for k, s, (lo, hi), policy, inp in zip(self.observes, self.input_scales, self.universes,
                                               self.out_of_range, self.input_names):
            zk = s * np.asarray(observation[k], dtype=float)
            if np.isnan(zk).any():
                raise ValueError(f"input '{inp}' contains NaN ({int(np.isnan(zk).sum())} of {zk.size} values); "
                                 "a fuzzy system cannot evaluate NaN")
            if policy == "error" and ((zk < lo) | (zk > hi)).any():
                bad = zk[(zk < lo) | (zk > hi)].ravel()[0]
                raise RefusedInput(f"input '{inp}' = {bad:g} is outside its universe [{lo:g}, {hi:g}] "
                                   "(out_of_range: error)")
            z.append(np.clip(zk, lo, hi).ravel())
        y = bilinear_numpy(self.compiled.xs, self.compiled.ys, self.compiled.values, z[0], z[1])
        return self.output_scale * y.reshape(first.shape)

    @cached_property
    def compiled(self) -> _CompiledGrid:
        return _CompiledGrid(self)


def observing_controller(ev, observes: dict, output: str | None = None, input_scales: dict | None = None,
                         output_scale: float = 1.0, name: str | None = None):
    """The controller for a fuzzy evaluator ``ev`` of two or more inputs, input ``k`` fed the
    observation ``observes[k]`` times ``input_scales[k]``: a `GridController` (fused into the
    compiled step) when ``ev`` has its grid table (path 'grid'), else an `ObservingController`
    around ``ev.evaluate``. Either gives ``ev.evaluate``'s values at the scaled observations."""
    output = output or ev.output_names[0]
    name = name or f"fuzzy:{ev.spec.name}"
    inputs = list(ev.input_names)
    scales = tuple(float((input_scales or {}).get(k, 1.0)) for k in inputs)
    bound = tuple(observes[k] for k in inputs)
    if getattr(ev, "path", None) == "grid" and len(inputs) == 2:
        table = ev.grid_table
        universes = tuple(tuple(float(u) for u in ev.spec.variable(k).universe) for k in inputs)
        return GridController(table.xs, table.ys, table.values[output], bound, universes, scales,
                              float(output_scale), tuple(ev.out_of_range(k) for k in inputs), tuple(inputs), name)

    def rule_base(z, _ev=ev, _inputs=tuple(inputs), _out=output):
        return _ev.evaluate(dict(zip(_inputs, z)))[_out]

    return ObservingController(rule_base, bound, scales, float(output_scale), name=name)
