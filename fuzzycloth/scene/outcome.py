"""What a run's outcome is: ok, diverged, frozen, saturated or slowed, with the thresholds that decide it.

* **diverged**: the run stopped at a non-finite state or a strain past the scene's limit (or a
  controller refused its observation). It wins over the others.
* **frozen**: at least FROZEN_SHARE of the free node components are frozen at the end, where
  a component is frozen if no rule of the controller's rule file fires at its (clipped) input,
  or if it has not moved (|dx| <= STILL_REL x spacing) for the last
  max(FROZEN_STILL_SECONDS / dt, FROZEN_STILL_STEPS) steps while the force on it is not zero
  (|F| > FROZEN_FORCE_REL x the force scale, m|g| + |wind| per node, 1 if both are 0).
* **saturated**: at least SATURATED_SHARE of the (free component, step) inputs of the rule base,
  over the whole run, lie beyond its operating range (between the peaks of the outermost
  input terms: there the output no longer grows with the input; a speed limit).
* **slowed**: a controlled step whose controller moves the cloth at less than SLOWED_TIME_SCALE
  of its real speed at this dt. The controller's gain g (displacement per unit effective force,
  the run's `controller_calibration`) against dt^2/m makes the step symplectic Euler at an
  effective step sqrt(g m), so the motion runs at time scale sqrt(g m)/dt = sqrt(g / (dt^2/m)):
  the paper's rule base is calibrated for dt = 0.01 and moves the cloth at about 0.1x its real
  speed at dt = 0.1. Such a run neither diverges nor freezes within a short run, and is not ok.
* **ok**: none of these.

Why these numbers. 5 % frozen is one component in twenty: a visible patch of a cloth that has
stopped, where a few stuck components (the paper flag at dt = 0.01 has 28 of 858, 3.3 %) are a
local defect the count reports without calling the whole run frozen. 0.5 s (or 20 steps on
coarse steps) is longer than any rest of a swinging component under a non-zero force in a
stepper that moves with its force, and short enough to catch a stop within a 5 s run. 10 % of
all inputs on the speed limit means the rule base's answer, not the physics, sets the motion
of a tenth of the cloth-time. The counts are always reported, whatever the outcome.
"""
from __future__ import annotations

import math

import numpy as np

FROZEN_SHARE = 0.05
FROZEN_STILL_SECONDS = 0.5
FROZEN_STILL_STEPS = 20
FROZEN_FORCE_REL = 1e-3
STILL_REL = 1e-12
SATURATED_SHARE = 0.10
SLOWED_TIME_SCALE = 0.5
# Every outcome `decide` gives, "ok" first; `run --help` reads its --strict text from here.
OUTCOMES = ("ok", "diverged", "frozen", "saturated", "slowed")


def still_steps_needed(dt: float) -> int:
    return max(int(math.ceil(FROZEN_STILL_SECONDS / dt - 1e-9)), FROZEN_STILL_STEPS)


def thresholds(dt: float, force_scale: float) -> dict:
    """The thresholds as summary.json states them."""
    return {
        "frozen_share": FROZEN_SHARE,
        "frozen_still_seconds": FROZEN_STILL_SECONDS, "frozen_still_steps_min": FROZEN_STILL_STEPS,
        "frozen_still_steps": still_steps_needed(dt),
        "frozen_force_rel": FROZEN_FORCE_REL, "force_scale": force_scale, "still_rel_spacing": STILL_REL,
        "saturated_share": SATURATED_SHARE,
        "slowed_time_scale": SLOWED_TIME_SCALE,
        "slowed_measured": "time scale sqrt(controller gain / (dt^2/m)) of a controlled step",
        "saturated_measured": "over the run: (free component, step) inputs beyond the operating range",
        "frozen_measured": "at the end: free components where no rule fires, or still for frozen_still_steps "
                           "steps while |F| > frozen_force_rel x force_scale",
    }


def force_scale(model) -> float:
    """m|g| + |wind| per node (the external force a node feels at rest); 1 when both are zero."""
    from ..plant.forces import Gravity, Wind
    m = float(np.mean(model.mass)) if model.n_nodes else 0.0
    s = sum(m * float(np.linalg.norm(g.g)) for g in model.force_terms(Gravity))
    s += sum(float(np.linalg.norm(w.vector)) * (1.0 + abs(w.gust_amplitude)) for w in model.force_terms(Wind))
    return s if s > 0 else 1.0


def time_scale(calibration) -> float | None:
    """How fast a controlled step moves the cloth against real time, from its calibration
    (gain / (dt^2/m) = ratio): sqrt(ratio); None without a controller."""
    if not calibration or not (calibration.get("ratio") or 0) > 0:
        return None
    return math.sqrt(float(calibration["ratio"]))


def decide(diverged: bool, free: int, frozen: int, saturated_share, speed=None) -> tuple[str, str]:
    """(outcome, reason) from the counts; the thresholds are the module's constants."""
    if diverged:
        return "diverged", "the run diverged (see failure)"
    if free and frozen / free >= FROZEN_SHARE:
        return "frozen", (f"{frozen} of {free} free node components ({100 * frozen / free:.1f} %) are frozen "
                          f"at the end (threshold {100 * FROZEN_SHARE:g} %)")
    if saturated_share is not None and saturated_share >= SATURATED_SHARE:
        return "saturated", (f"{100 * saturated_share:.1f} % of the rule base's inputs over the run were beyond "
                             f"its operating range (threshold {100 * SATURATED_SHARE:g} %)")
    if speed is not None and speed < SLOWED_TIME_SCALE:
        return "slowed", (f"the controller moves the cloth at about {speed:.2g}x its real speed at this dt "
                          f"(gain = {speed * speed:.3g} x dt^2/m; threshold {SLOWED_TIME_SCALE:g}x)")
    parts = [f"{frozen} of {free} components frozen at the end"]
    if saturated_share is not None:
        parts.append(f"{100 * saturated_share:.2f} % of inputs beyond the operating range")
    if speed is not None:
        parts.append(f"moves at {speed:.2g}x real speed")
    return "ok", "; ".join(parts) + " (below the thresholds)"


def watch_for(scene, built):
    """The scene's `Built.watch` (None for scenes without a fuzzy controller)."""
    return getattr(built, "watch", None)
