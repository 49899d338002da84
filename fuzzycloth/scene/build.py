"""Turn a validated Scene into plant objects: the model, the initial state, the stepper.

Only what the scene declares is built: spring families, force terms, the Jacobian-using
stepper, the fuzzy evaluator (and with it skfuzzy). Everything is read from the Scene's
typed fields.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..plant import (ClothModel, ClothState, Drag, FamilySpec, Gravity, Pin, Wind, build_cloth,
                     initial_state)
from .config import Scene, initial_positions


@dataclass(frozen=True)
class Built:
    model: ClothModel
    state: ClothState                  # the scene's initial state (its `initial` section applied)
    stepper: object
    controller: object | None
    description: str
    calibration: dict | None = None
    rules: object | None = None        # the FuzzySystemSpec of a fuzzy controller, as loaded once
    watch: "Watch | None" = None       # fuzzy scenes: where the rule base does not apply
    node_gain: "np.ndarray | None" = None   # a linear controller's gain per node (N,), when not uniform


class Watch:
    """Where a fuzzy controller's rule base stops describing the step, per component.

    `classify(obs)` takes the effective force (N, 3) (the controller's observation) and
    returns three boolean (N, 3) arrays:

    * `clipped`: the rule input (obs * input_scale) lies outside the input universe; the
      evaluator clips it to the universe's end;
    * `no_fire`: no rule fires at the (clipped) rule input (the file's other inputs, if any, in a
      uniform field: `uniform_field_inputs`), so the output is the rule file's
      `no_fire` value (the component does not move with `no_fire: 0`);
    * `beyond_operating`: the rule input lies outside the operating range, between the
      peaks (centres) of the outermost input terms, where the output saturates (+-27 for
      rules/paper.yaml).
    """

    def __init__(self, spec, input_name: str, output_name: str, input_scale: float = 1.0):
        from ..fuzzy.inference import Prepared
        from ..fuzzy.membership import SHAPES
        self.input = input_name
        self.output = output_name
        self.input_scale = float(input_scale)
        var = spec.variable(input_name)
        self.universe = (float(var.universe[0]), float(var.universe[1]))
        centres = [float(SHAPES[t.shape].centre(t.params)) for t in var.terms]
        self.operating_range = (min(centres), max(centres))
        self._prep = Prepared(spec)
        self._spec = spec

    def rule_input(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, dtype=float) * self.input_scale

    def classify(self, obs: np.ndarray) -> dict:
        x = self.rule_input(obs)
        lo, hi = self.universe
        olo, ohi = self.operating_range
        with np.errstate(invalid="ignore"):
            clipped = (x < lo) | (x > hi)
            beyond = (x < olo) | (x > ohi)
        xc = np.clip(x, lo, hi)
        fired = self._prep.fired(self._prep.activations(uniform_field_inputs(self._spec, self.input, xc)),
                                 self.output)
        no_fire = ~np.asarray(fired, dtype=bool).reshape(x.shape)
        return {"no_fire": no_fire, "clipped": clipped, "beyond_operating": beyond}

    def __repr__(self) -> str:
        return (f"Watch({self.input} -> {self.output}, universe {self.universe}, operating range "
                f"{self.operating_range}, input_scale {self.input_scale:g})")


class ObservingWatch:
    """`Watch` of a rule base of several inputs, each observing its own quantity of the node
    (`observe:` in the rule file; fuzzycloth.control.observations): per rule input its
    observation, scale, universe and operating range (between the peaks of its outermost terms;
    the universe for an input whose terms share one peak).

    `beyond_counts(model, state, free)` counts, per rule input, the free (node, component) inputs
    beyond its operating range at that state (what the saturation monitor sums over the run);
    `classify_state(model, state)` gives `classify`'s three arrays at a state: `clipped` and
    `beyond_operating` where any input is, `no_fire` where no rule fires at the (clipped) inputs.
    """

    def __init__(self, spec, output_name: str, input_scales: dict):
        from ..fuzzy.inference import Prepared
        from ..fuzzy.membership import SHAPES
        from ..observations import DEFAULT_OBSERVATION
        self.output = output_name
        self.inputs = []
        for var in spec.inputs:
            centres = [float(SHAPES[t.shape].centre(t.params)) for t in var.terms]
            universe = (float(var.universe[0]), float(var.universe[1]))
            # an input whose terms share one peak (one term: the output does not grow with it
            # anywhere) has no range to saturate: only its clipping at the universe's ends counts
            operating = (min(centres), max(centres)) if min(centres) < max(centres) else universe
            self.inputs.append((var.name, var.observe or DEFAULT_OBSERVATION, float(input_scales[var.name]),
                                universe, operating))
        self.observes = tuple(dict.fromkeys(obs for _, obs, _, _, _ in self.inputs))
        self._prep = Prepared(spec)

    def rule_inputs(self, model, state) -> dict:
        """{rule input: (N, 3) values} at `state`, before clipping."""
        from ..control.observations import observe
        seen = observe(self.observes, model, state.x, state.v, state.f_eff)
        return {name: np.asarray(seen[obs], dtype=float) * scale for name, obs, scale, _, _ in self.inputs}

    def beyond_each(self, model, state) -> dict:
        """{rule input: (N, 3) bool}: where that input lies beyond its operating range at `state`."""
        x = self.rule_inputs(model, state)
        with np.errstate(invalid="ignore"):
            return {name: (x[name] < olo) | (x[name] > ohi) for name, _, _, _, (olo, ohi) in self.inputs}

    def beyond_counts(self, model, state, free) -> dict:
        """free: the free nodes (N,) or free components (N, 3)."""
        free = np.asarray(free, dtype=bool)
        free = free[:, None] if free.ndim == 1 else free
        return {name: int((b & free).sum()) for name, b in self.beyond_each(model, state).items()}

    def classify_state(self, model, state) -> dict:
        x = self.rule_inputs(model, state)
        shape = next(iter(x.values())).shape
        clipped = np.zeros(shape, dtype=bool)
        beyond = np.logical_or.reduce(list(self.beyond_each(model, state).values()))
        xc = {}
        with np.errstate(invalid="ignore"):
            for name, _, _, (lo, hi), _ in self.inputs:
                clipped |= (x[name] < lo) | (x[name] > hi)
                xc[name] = np.clip(x[name], lo, hi).ravel()
        fired = self._prep.fired(self._prep.activations(xc), self.output)
        no_fire = ~np.asarray(fired, dtype=bool).reshape(shape)
        return {"no_fire": no_fire, "clipped": clipped, "beyond_operating": beyond}

    def __repr__(self) -> str:
        parts = ", ".join(f"{n} ({obs}, operating range {r})" for n, obs, _, _, r in self.inputs)
        return f"ObservingWatch({parts} -> {self.output})"


def uniform_field_inputs(spec, name: str, x) -> dict:
    """{input: values} of a rule file whose input `name` is x, in a uniform field: the other inputs
    that observe a force (own, neighbours' mean) are x too, the rest 0, each clipped to its universe.
    A one-input file: {name: x}."""
    x = np.asarray(x, dtype=float)
    out = {name: x}
    for v in spec.inputs:
        if v.name != name:
            same = v.observe in ("effective_force", "neighbour_force")
            out[v.name] = np.clip(x if same else np.zeros_like(x), v.universe[0], v.universe[1])
    return out


def relative_scales(spec, ctl, scene: Scene, model: ClothModel):
    """(input_scale, output_scale, note) of a fuzzy controller whose rule file states its variables
    relative to the scene's natural scales (`unit` in the rule file; none: the scene's scales as given):

    * input `unit: force_scale`: the rule input is the effective force in units of the force
      scale m|g| + |wind| per node (fuzzycloth.scene.outcome.force_scale);
    * output `unit: dt2_over_m`: the rule output is the displacement in units of dt^2/m per node
      (each node's own mass) times the input's unit, so a curve output = input is symplectic Euler
      at every dt and mass.

    output_scale is a float for equal masses and an (N, 1) array otherwise. The scene's own
    input_scale / output_scale multiply these."""
    from .outcome import force_scale
    unit_in = spec.variable(ctl.input).unit
    unit_out = spec.variable(ctl.output).unit
    fs = force_scale(model) if unit_in == "force_scale" else 1.0
    input_scale = ctl.input_scale / fs
    output_scale = ctl.output_scale
    notes = []
    if unit_in == "force_scale":
        notes.append(f"input in units of the force scale {fs:.4g} N")
    if unit_out == "dt2_over_m":
        output_scale, note = _dt2_over_m_scale(ctl, scene, model, fs, bool(unit_in))
        notes.append(note)
    return input_scale, output_scale, "; ".join(notes)


def _dt2_over_m_scale(ctl, scene: Scene, model: ClothModel, fs: float, in_force_scales: bool):
    """(output_scale, note) of an output `unit: dt2_over_m`: dt^2/m of each node times fs (a float
    for equal masses, else (N, 1)), times the scene's output_scale."""
    mass = np.asarray(model.mass, dtype=float)
    per = scene.dt ** 2 / mass * fs
    output_scale = ctl.output_scale * (float(per[0]) if np.all(mass == mass[0]) else per.reshape(-1, 1))
    return output_scale, (f"output in units of dt^2/m{' x force scale' if in_force_scales else ''} "
                          f"({float(np.mean(per)):.4g} per unit)")


def observing_scales(spec, ctl, scene: Scene, model: ClothModel):
    """({input: input_scale}, output_scale, note) of a fuzzy controller whose inputs observe more
    than the effective force (`Controller.observes`): as `relative_scales`, each input with
    `unit: force_scale` in units of the force scale (the scene's input_scale multiplies every
    input), and an output `unit: dt2_over_m` in dt^2/m per node times the force scale when any
    input is in force scales."""
    from .outcome import force_scale
    scaled = [v.name for v in spec.inputs if v.unit == "force_scale"]
    fs = force_scale(model) if scaled else 1.0
    scales = {v.name: ctl.input_scale / (fs if v.name in scaled else 1.0) for v in spec.inputs}
    output_scale = ctl.output_scale
    notes = [f"{', '.join(scaled)} in units of the force scale {fs:.4g} N"] if scaled else []
    if spec.variable(ctl.output).unit == "dt2_over_m":
        output_scale, note = _dt2_over_m_scale(ctl, scene, model, fs, bool(scaled))
        notes.append(note)
    return scales, output_scale, "; ".join(notes)


class UniformField:
    """A controller of several observations seen through one array: the effective force f of a
    uniform field (own and neighbours' force f, Laplacian, velocity and strain 0), so that its
    gain can be calibrated as a one-input controller's is."""

    def __init__(self, controller):
        from ..control.observations import observes
        self.controller = controller
        self.observes_names = observes(controller)
        self.name = controller.name

    def act(self, observation, dt):
        f = np.asarray(observation, dtype=float)
        seen = {"effective_force": f, "neighbour_force": f}
        return self.controller.act({k: seen.get(k, np.zeros_like(f)) for k in self.observes_names}, dt)


def _observing_controller(scene: Scene, model: ClothModel, spec, ev):
    """(controller, description) of a fuzzy controller whose rule inputs observe what
    `scene.controller.observes` binds them to (fuzzycloth.control.observations)."""
    from ..control import ObservingController, observing_controller
    ctl = scene.controller
    scales, out_scale, note = observing_scales(spec, ctl, scene, model)
    bound = dict(ctl.observes)
    name = f"fuzzy:{spec.name}"
    if np.ndim(out_scale):   # per-node output scale (unequal masses): the plain controller path
        inner = observing_controller(ev, bound, ctl.output, scales, 1.0, name=name)
        controller = ObservingController(lambda z, _c=inner: _c.act(dict(zip(_c.observes, z)), scene.dt),
                                         inner.observes, (1.0,) * len(inner.observes), out_scale, name=name)
    else:
        controller = observing_controller(ev, bound, ctl.output, scales, out_scale, name=name)
    seen = ", ".join(f"{k} <- {o}" for k, o in ctl.observes)
    grid = ev.build_info.get("grid", {}).get("lines")
    how = (f"grid {grid[0]} x {grid[1]}, bilinear" if ev.path == "grid" else
           f"evaluator {ev.path}" + (f"; grid refused: {ev.build_info['grid_refused']}"
                                       if "grid_refused" in ev.build_info else ""))
    return controller, (f"fuzzy controller {ctl.rules} ({spec.name}; inputs {seen}; {how}, max deviation from "
                        f"skfuzzy {ev.deviation.worst_rel:.2g} of range" + (f"; {note}" if note else "") + ")")


def calibration(controller, scene: Scene, model: ClothModel, universe: tuple[float, float] | None,
                input_scale: float | None = None) -> dict:
    """The controller's gain (displacement per unit effective force, least squares over the middle
    half of its input range) against dt^2/m, the gain with which the step is symplectic Euler.
    A ratio r far from 1 makes the cloth move r times too fast (or slow) for this dt and mass."""
    half = 0.5 * (max(abs(universe[0]), abs(universe[1])) if universe else 1.0)
    f = np.linspace(-half, half, 201) / (scene.controller.input_scale if input_scale is None else input_scale)
    f = f[f != 0]
    gain_nodes = _linear_gain(scene, model)
    if scene.method == "linear" and np.ndim(gain_nodes) > 0:    # per node: the nodes' own gains
        g = np.asarray(gain_nodes, dtype=float).ravel() * scene.controller.input_scale * scene.controller.output_scale
        gain = float(np.median(g))
    else:
        dx = controller.act(np.c_[f, np.zeros((len(f), 2))], scene.dt)[:, 0]
        gain = float(np.dot(f, dx) / np.dot(f, f))
        g = np.full(model.n_nodes, gain)
    target = scene.dt ** 2 / float(np.mean(model.mass))
    ratios = g * np.asarray(model.mass, dtype=float) / scene.dt ** 2     # each node with its own mass
    return {"gain": gain, "dt2_over_m": target, "ratio": gain / target,
            "ratio_min": float(ratios.min()), "ratio_max": float(ratios.max()),
            "over": [float(f.min()), float(f.max())]}


def _linear_gain(scene: Scene, model: ClothModel):
    """A linear controller's gain: the scene's `controller.gain`, else dt^2/m of each node's own
    mass (a scalar when the masses are uniform, else an (N, 1) array), with which the controlled
    step is exactly symplectic Euler whatever the masses."""
    if scene.controller.gain is not None:
        return float(scene.controller.gain)
    m = np.asarray(model.mass, dtype=float)
    if np.all(m == m[0]):
        return scene.dt ** 2 / float(m[0])
    return (scene.dt ** 2 / m)[:, None]


def build_model(scene: Scene) -> ClothModel:
    """The static model: the rest shape is the unstretched grid (rest lengths from it)."""
    c = scene.cloth
    families = {name: FamilySpec(f.stiffness, f.damping) for name, f in scene.springs.families().items()}
    forces = []
    fs = scene.forces
    if fs.gravity is not None:
        forces.append(Gravity(fs.gravity))
    if fs.damping:
        forces.append(Drag(fs.damping))
    if fs.wind is not None:
        gust = fs.wind.gust
        forces.append(Wind(fs.wind.force, gust.amplitude if gust else 0.0, gust.frequency if gust else 0.0))
    pins = [Pin(c.node_id(pin.node), pin.release_at) for pin in scene.pins]
    mass = c.mass
    if c.heavy_nodes:  # per-node masses (cloth.heavy_nodes)
        mass = np.full(c.rows * c.cols, c.mass)
        for node, m in c.heavy_nodes:
            mass[c.node_id(node)] = m
    return build_cloth(c.rows, c.cols, c.spacing, mass, families, origin=c.origin, axis_i=c.axis_i,
                       axis_j=c.axis_j, pins=pins, forces=forces)


def build_state(scene: Scene, model: ClothModel) -> ClothState:
    """The initial state the scene declares (`initial`): stretched and displaced positions, the
    initial velocity on free nodes, f_eff = m v / dt (what a step would have left behind)."""
    ini = scene.initial
    if ini.at_rest:
        return initial_state(model, scene.dt)
    x = initial_positions(ini, scene.cloth, scene.pins, model.rest_positions)
    v = np.broadcast_to(np.asarray(ini.velocity, dtype=float), x.shape)
    return initial_state(model, scene.dt, x=x, v=v)


def _evaluator_class():
    """fuzzycloth.fuzzy.evaluator, imported without matplotlib.

    It imports skfuzzy.control, whose visualization module imports matplotlib.pyplot at
    import time (for skfuzzy's own `.view()`, which fuzzycloth never calls). A run that asks
    for no plots must not import matplotlib, so while skfuzzy.control is first imported
    matplotlib is made unavailable (skfuzzy then sets its `matplotlib_present = False`).
    """
    import sys
    if "skfuzzy.control" in sys.modules or "matplotlib" in sys.modules:
        from ..fuzzy.evaluator import Evaluator
        return Evaluator
    sys.modules["matplotlib"] = None  # type: ignore[assignment]  # "import matplotlib" -> ImportError
    try:
        from ..fuzzy.evaluator import Evaluator
    finally:
        if "matplotlib" in sys.modules and sys.modules["matplotlib"] is None:
            del sys.modules["matplotlib"]
    return Evaluator


def build_controller(scene: Scene, model: ClothModel, progress: bool = False):
    """(controller, description, rule spec) of a fuzzy or linear scene; (None, "", None) otherwise."""
    from ..control import FunctionController, LinearController
    ctl = scene.controller
    method = scene.method
    if method == "linear":
        gain = _linear_gain(scene, model)
        inner = LinearController(gain)
        shown = f"{gain:.6g}" if np.ndim(gain) == 0 else f"dt^2/m per node ({float(np.min(gain)):.6g} to {float(np.max(gain)):.6g})"
        if ctl.input_scale == 1.0 and ctl.output_scale == 1.0:
            return inner, f"linear controller, gain {shown}" + (" (dt^2/m)" if ctl.gain is None and np.ndim(gain) == 0 else ""), None
        return (FunctionController(lambda o: inner.act(o, scene.dt), ctl.input_scale, ctl.output_scale,
                                   name="linear"),
                f"linear controller, gain {shown}, scales {ctl.input_scale:g}/{ctl.output_scale:g}", None)
    if method == "fuzzy":
        Evaluator = _evaluator_class()
        spec = ctl.spec   # parsed when the scene was loaded (once per scene)
        if spec is None:
            from ..fuzzy.rulefile import load_rules
            spec = load_rules(ctl.rules)
        if ctl.observes:     # inputs bound to observations: a two-input file's grid table where it holds
            ev = Evaluator(spec, path="grid" if len(spec.inputs) == 2 else "auto", progress=progress)
            controller, desc = _observing_controller(scene, model, spec, ev)
            return controller, desc, spec
        ev = Evaluator(spec, progress=progress)
        from ..control import controller_from_evaluator   # the control curve fused into the compiled step
        in_scale, out_scale, note = relative_scales(spec, ctl, scene, model)
        if np.ndim(out_scale):   # per-node output scale (unequal masses): the plain controller path
            curve = controller_from_evaluator(ev, ctl.input, ctl.output, 1.0, 1.0, name=f"fuzzy:{spec.name}")
            controller = FunctionController(lambda x, _c=curve: _c.act(x, scene.dt), in_scale, out_scale,
                                            name=f"fuzzy:{spec.name}")
        else:
            controller = controller_from_evaluator(ev, ctl.input, ctl.output, in_scale, out_scale,
                                                   name=f"fuzzy:{spec.name}")
        from ..control.controllers import CurveController, claimed_deviation
        lookup = ""
        fused = curve if np.ndim(out_scale) else controller
        if isinstance(fused, CurveController) and fused.uniform_added > 0:
            info = fused.compiled.uniform_info
            lookup = (f"; looked up in a uniform resample of {info['cells']} cells ({info['uncovered']} exact), "
                      f"claimed bound {claimed_deviation(ev, fused, ctl.output)[1]:.2g} of range with its "
                      f"deviation added")
        return controller, (f"fuzzy controller {ctl.rules} ({spec.name}; evaluator {ev.path}, "
                            f"max deviation from skfuzzy {ev.deviation.worst_rel:.2g} of range" + lookup
                            + (f"; {note}" if note else "") + ")"), spec
    return None, "", None


def build(scene: Scene, progress: bool = False) -> Built:
    """The scene's model, state, stepper and controller (`progress`: a bar on stderr while a rule
    file's evaluator is built, the first time for that file; a cache hit shows nothing)."""
    model = build_model(scene)
    state = build_state(scene, model)
    controller, desc, spec = build_controller(scene, model, progress)
    if controller is None:
        from ..methods import get
        from ..plant import STEPPERS     # an uncontrolled method's plant stepper (methods.PLANT)
        from ..plant.steppers import substepped
        k = scene.stepper.substeps
        label = get(scene.method).label + (f", {k} substeps of dt/{k}" if k > 1 else "")
        return Built(model, state, substepped(STEPPERS[scene.method], k), None, label)
    from ..control import controlled_stepper
    universe, watch = None, None
    in_scale, calibrated = None, controller
    if spec is not None and scene.controller.observes:   # calibrated in a uniform field; a watch of every input
        ctl = scene.controller
        universe = spec.variable(ctl.input).universe
        scales = observing_scales(spec, ctl, scene, model)[0]
        in_scale = scales[ctl.input]
        calibrated = UniformField(controller)
        watch = ObservingWatch(spec, ctl.output, scales)
        if np.ndim(controller.output_scale):   # at the mean mass, as the target dt^2/m is
            from dataclasses import replace
            at_mean = float(controller.output_scale[0, 0] * model.mass[0] / np.mean(model.mass))
            calibrated = UniformField(replace(controller, output_scale=at_mean))
    elif spec is not None:
        ctl = scene.controller
        universe = spec.variable(ctl.input).universe
        in_scale, out_scale, _ = relative_scales(spec, ctl, scene, model)
        watch = Watch(spec, ctl.input, ctl.output, in_scale)
        if np.ndim(out_scale):  # calibrated at the mean mass, as the target dt^2/m is
            from ..control import FunctionController
            at_mean_mass = float(out_scale[0, 0] * model.mass[0] / np.mean(model.mass))  # out_scale * m is constant
            calibrated = FunctionController(controller.function, in_scale, at_mean_mass, name=controller.name)
    node_gain = None
    if scene.method == "linear":
        g = _linear_gain(scene, model)
        if np.ndim(g):
            node_gain = np.asarray(g, dtype=float).ravel() * scene.controller.input_scale * scene.controller.output_scale
    cal = calibration(calibrated, scene, model, universe, in_scale)
    if calibrated is not controller:   # output in dt^2/m per node: every node has the same ratio
        cal = dict(cal, ratio_min=cal["ratio"], ratio_max=cal["ratio"])
    return Built(model, state, controlled_stepper(controller), controller, desc, cal, spec, watch, node_gain)
