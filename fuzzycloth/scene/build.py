"""Turn a validated Scene into plant objects: the model, the initial state, the stepper.

Only what the scene declares is built: spring families, force terms, the Jacobian-using
stepper, the fuzzy evaluator (and with it skfuzzy).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..plant import (STEPPERS, ClothModel, ClothState, Drag, FamilySpec, Gravity, Pin, Wind, build_cloth,
                     initial_state)
from .config import Scene


@dataclass(frozen=True)
class Built:
    model: ClothModel
    state: ClothState
    stepper: object
    controller: object | None
    description: str
    calibration: dict | None = None
    rules: object | None = None        # the FuzzySystemSpec of a fuzzy controller, as loaded once


def calibration(controller, scene: Scene, model: ClothModel, universe: tuple[float, float] | None) -> dict:
    """The controller's gain (displacement per unit effective force, least squares over the middle
    half of its input range) against dt^2/m, the gain with which the step is symplectic Euler.
    A ratio r far from 1 makes the cloth move r times too fast (or slow) for this dt and mass."""
    import numpy as np
    half = 0.5 * (max(abs(universe[0]), abs(universe[1])) if universe else 1.0)
    scale = float(scene.data["stepper"].get("controller", {}).get("input_scale", 1.0))
    f = np.linspace(-half, half, 201) / scale
    f = f[f != 0]
    dx = controller.act(np.c_[f, np.zeros((len(f), 2))], scene.dt)[:, 0]
    gain = float(np.dot(f, dx) / np.dot(f, f))
    target = scene.dt ** 2 / float(np.mean(model.mass))
    return {"gain": gain, "dt2_over_m": target, "ratio": gain / target,
            "over": [float(f.min()), float(f.max())]}


def build_model(scene: Scene) -> ClothModel:
    c = scene.data["cloth"]
    rows, cols = c["grid"]
    families = {name: FamilySpec(float(f["stiffness"]), float(f.get("damping", 0.0)))
                for name, f in scene.data["springs"].items()}
    forces = []
    f = scene.data.get("forces", {})
    if "gravity" in f:
        forces.append(Gravity(tuple(f["gravity"])))
    if f.get("damping"):
        forces.append(Drag(float(f["damping"])))
    if "wind" in f:
        gust = f["wind"].get("gust", {})
        forces.append(Wind(tuple(f["wind"]["force"]), float(gust.get("amplitude", 0.0)),
                           float(gust.get("frequency", 0.0))))
    pins = [Pin(i * cols + j, release) for (i, j), release in scene.pins]
    return build_cloth(rows, cols, float(c["spacing"]), float(c["mass"]), families,
                       origin=tuple(c.get("origin", (0, 0, 0))), axis_i=tuple(c.get("axis_i", (0, -1, 0))),
                       axis_j=tuple(c.get("axis_j", (1, 0, 0))), pins=pins, forces=forces)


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


def build_controller(scene: Scene, model: ClothModel):
    """(controller, description, rule spec) of a fuzzy or linear scene; (None, "", None) otherwise."""
    from ..control import FunctionController, LinearController
    ctl = scene.data["stepper"].get("controller", {}) or {}
    method = scene.method
    if method == "linear":
        mass = float(model.mass[0])
        gain = float(ctl.get("gain", scene.dt ** 2 / mass))
        inner = LinearController(gain)
        if ctl.get("input_scale", 1.0) == 1.0 and ctl.get("output_scale", 1.0) == 1.0:
            return inner, f"linear controller, gain {gain:.6g}" + (" (dt^2/m)" if "gain" not in ctl else ""), None
        return (FunctionController(lambda o: inner.act(o, scene.dt), ctl.get("input_scale", 1.0),
                                   ctl.get("output_scale", 1.0), name="linear"),
                f"linear controller, gain {gain:.6g}, scales {ctl.get('input_scale', 1.0)}/{ctl.get('output_scale', 1.0)}",
                None)
    if method == "fuzzy":
        Evaluator = _evaluator_class()
        from ..fuzzy.rulefile import load_rules
        spec = load_rules(scene.rules_path)
        ev = Evaluator(spec)
        inp = ctl.get("input", spec.input_names[0])
        out = ctl.get("output", spec.output_names[0])

        def rule_base(x, _ev=ev, _inp=inp, _out=out):
            return _ev.evaluate({_inp: x})[_out]

        controller = FunctionController(rule_base, float(ctl.get("input_scale", 1.0)),
                                        float(ctl.get("output_scale", 1.0)), name=f"fuzzy:{spec.name}")
        return controller, (f"fuzzy controller {scene.rules_path} ({spec.name}; evaluator {ev.method}, "
                            f"max deviation from skfuzzy {ev.deviation.worst_rel:.2g} of range)"), spec
    return None, "", None


def build(scene: Scene) -> Built:
    model = build_model(scene)
    state = initial_state(model)
    controller, desc, spec = build_controller(scene, model)
    if controller is None:
        return Built(model, state, STEPPERS[scene.method], None, scene.method.replace("_", " "))
    from ..control import controlled_stepper
    universe = None
    if spec is not None:
        universe = spec.variable(scene.data["stepper"]["controller"].get("input", spec.input_names[0])).universe
    return Built(model, state, controlled_stepper(controller), controller, desc,
                 calibration(controller, scene, model, universe), spec)
