"""The small-signal stability check of a one-input design on a scene.

Near its operating point (an effective force of 0: the cloth at rest or at its loaded
equilibrium, where v = 0) a controlled step with a curve of slope r dt^2/m is symplectic Euler
with mass m/r. On the stiffest mode omega_max of the plant (the largest eigenvalue of M^-1 K,
scipy) it is stable while sqrt(r) omega dt <= 2 (sqrt(1 + zeta'^2) - zeta'), zeta' = sqrt(r)
c / (2 m omega): the scene's bound on r (`max_stable_ratio`). The check reads

* the design's **small-signal slope**: the slope of its curve across one step of its input
  grid either side of 0 (the rule file's `points` over the input universe: the resolution of
  the curve the step evaluates), in units of dt^2/m (each node's own mass; the median over the
  nodes), as the step sees it (the scene's scales and units applied);
* its **stated slope**: the least-squares gain over the middle half of the input range (the
  controller calibration a run reports), which can hide a steeper middle;
* the **bound** at rest and, with `loaded`, at the loaded static equilibrium (the springs
  stretched under gravity and the constant wind: stiffer, so a lower bound).

A slope above the bound is a step that amplifies small motions on the stiffest mode: it
jitters, whatever its error over a short run."""
from __future__ import annotations

import math

import numpy as np

def max_stable_ratio(omega: float, zeta: float, dt: float) -> float:
    """Largest slope ratio r (controller gain / (dt^2/m)) for which the linearised fuzzy step is
    stable on the mode omega: with gain r dt^2/m the step is symplectic Euler with mass m/r, i.e.
    omega' = omega sqrt(r), zeta' = zeta sqrt(r), stable while omega' dt <= 2 (sqrt(1 + zeta'^2) - zeta')."""
    from scipy.optimize import brentq

    def margin(q):   # q = sqrt(r)
        return 2.0 * (math.sqrt(1.0 + (zeta * q) ** 2) - zeta * q) - omega * q * dt
    if margin(4.0) >= 0:
        return 16.0
    return brentq(margin, 1e-9, 4.0) ** 2


def scene_bound(scene, built, loaded: bool = True) -> dict:
    """{omega_rest, r_max_rest, omega_loaded, r_max_loaded (None without `loaded`)} of a scene."""
    from ..plant import diagnostics as diag
    from ..plant.forces import Drag
    model = built.model
    m = float(np.mean(model.mass))
    c = float(sum(d.c for d in model.force_terms(Drag)))
    out = {}
    states = [("rest", None)]
    if loaded:
        from ..scene.statics import static_equilibrium
        states.append(("loaded", static_equilibrium(scene, built)[0]))
    for name, x in states:
        omega = diag.omega_max(model, x, 0.0)
        zeta = c / (2 * m * omega) if omega > 0 else 0.0
        out[f"omega_{name}"] = omega
        out[f"r_max_{name}"] = max_stable_ratio(omega, zeta, float(scene.dt)) if omega > 0 else math.inf
    out.setdefault("omega_loaded", None)
    out.setdefault("r_max_loaded", None)
    return out


def design_slope(scene, built) -> dict:
    """{r_small_signal, r_small_signal_min, r_small_signal_max, r_stated, window} of the scene's
    fuzzy controller: its slope at the operating point and its least-squares gain, in dt^2/m."""
    model, ctl = built.model, built.controller
    dt = float(scene.dt)
    if built.watch is None or built.rules is None or len(built.rules.input_names) != 1:
        raise ValueError("the small-signal check reads the curve of a one-input rule file")
    lo, hi = built.watch.universe
    points = built.rules.variable(built.watch.input).points
    h = (hi - lo) / max(int(points) - 1, 1) / built.watch.input_scale
    f = np.zeros((model.n_nodes, 3))
    f[:, 0] = h
    slope = (ctl.act(f, dt)[:, 0] - ctl.act(-f, dt)[:, 0]) / (2 * h)
    r = slope * np.asarray(model.mass, dtype=float) / dt ** 2
    cal = built.calibration or {}
    return {"r_small_signal": float(np.median(r)), "r_small_signal_min": float(r.min()),
            "r_small_signal_max": float(r.max()), "r_stated": cal.get("ratio"), "window": float(h)}


def check(scene, built=None, loaded: bool = True) -> dict:
    """The design's slopes, the scene's bounds and the verdict (`stable_at_rest`, `stable_loaded`)."""
    from ..scene.build import build
    built = built or build(scene)
    out = {**design_slope(scene, built), **scene_bound(scene, built, loaded)}
    r = out["r_small_signal_max"]
    out["stable_at_rest"] = r <= out["r_max_rest"]
    out["stable_loaded"] = None if out["r_max_loaded"] is None else r <= out["r_max_loaded"]
    return out


def describe(c: dict, dt: float) -> str:
    """One paragraph: the slopes against the bounds, and the verdict."""
    def verdict(ok):
        return "stable" if ok else "UNSTABLE (the step amplifies small motions on the stiffest mode)"
    loaded = "" if c["r_max_loaded"] is None else (
        f"; at the loaded equilibrium ω_max = {c['omega_loaded']:.4g} rad/s, bound r ≤ {c['r_max_loaded']:.3g}: "
        f"{verdict(c['stable_loaded'])}")
    stated = "" if c["r_stated"] is None else f" (its stated least-squares slope over the middle half of its " \
                                              f"input range: {c['r_stated']:.3g})"
    return (f"small-signal slope r = {c['r_small_signal']:.3g} dt²/m at the operating point (F = 0 ± "
            f"{c['window']:.3g}){stated}; at rest ω_max = {c['omega_rest']:.4g} rad/s (ω_max dt = "
            f"{c['omega_rest'] * dt:.3g}), bound r ≤ {c['r_max_rest']:.3g}: {verdict(c['stable_at_rest'])}{loaded}")


def check_rules_on_scene(rules_path: str, scene: str, overrides=()) -> tuple[dict, str, str]:
    """(check, what was checked, its paragraph) of a rule file as the fuzzy step of a scene (a path
    or a shipped name, with --set overrides): `rules show --scene`."""
    from ..examples import resolve
    from ..scene.config import load_scene
    path = resolve(scene, "scene")
    sc = load_scene(path, ["stepper.method=fuzzy", f"stepper.controller.rules={rules_path}", "reference.method=none",
                           "outputs.plots=[]", *overrides])
    try:
        c = check(sc)
    except ValueError as e:
        from ..errors import InputError, Location, Problem
        raise InputError(Problem(Location("--scene"), f"{e}; {rules_path} has "
                                                      f"{len(sc.controller.spec.input_names)} inputs")) from None
    return c, f"{sc.name} (dt {sc.dt:g} s, {sc.cloth.rows} x {sc.cloth.cols} nodes)", describe(c, float(sc.dt))
