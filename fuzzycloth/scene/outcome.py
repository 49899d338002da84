"""What a run's outcome is, with the thresholds that decide it (the monitors of
fuzzycloth.scene.monitors measure; `verdict` decides). The outcomes, in their precedence (the
first that applies wins; the others found are named in the reason):

* **diverged**: the run stopped at a non-finite state or a strain past the scene's limit (or a
  controller refused its observation).
* **unstable**: (before the others: a run that gained energy it was never given is unstable
  whatever else it did) the energy balance E - E0 - W (energy minus its start minus the work of wind,
  drag and spring damping) at the end of the run exceeds ENERGY_GAIN_SHARE of the energy exchanged (the initial
  kinetic and elastic energy, the gravity energy released, and all work in or out): the
  stepper gave the cloth energy it was never given, NaN or not. Independent of any strain limit.
  Drag and spring damping can only take energy out: the positive work they do in a step (the
  step pushed the cloth along its own velocity) is the step's own gain, counted in the balance,
  not in W; also **unstable** when that gain exceeds DISSIPATIVE_GAIN_SHARE of the energy
  exchanged, or, where a reference is solved, when the kinetic energy at the end exceeds
  KINETIC_EXCESS_FACTOR times the reference's (the reference's taken as at least
  KINETIC_FLOOR_SHARE of its own peak, so that a reference at rest at the end is no cause).
* **frozen**: at least FROZEN_SHARE of the free node components were frozen over the run: no
  rule of the controller's rule file fires at the component's (clipped) input at the end, or it
  did not move (|dx| <= STILL_REL x spacing) for a sustained window of
  max(FROZEN_STILL_SECONDS / dt, FROZEN_STILL_STEPS) consecutive steps at any time of the run
  while the force on it was not zero (|F| > FROZEN_FORCE_REL x the force scale, m|g| + |wind|
  per node with the mean mass, 1 if both are 0).
* **saturated**: at least SATURATED_SHARE of the (free component, step) inputs of the rule base,
  over the whole run, lie beyond its operating range (between the peaks of the outermost
  input terms: there the output no longer grows with the input; a speed limit).
* **wrong_speed**: a controlled step moving some free node at a time scale outside
  [SPEED_LOW, SPEED_HIGH] of its real speed at this dt, each node with its own mass: the
  controller's gain g against dt^2/m_i makes the step symplectic Euler at an effective step
  sqrt(g m_i), time scale sqrt(g / (dt^2/m_i)). Too slow (the paper's rule base at dt = 0.1:
  0.1x) and too fast (the same rule base at dt = 0.001: about 10x) alike.
* **ok**: none of these.

Why these numbers. 5 % frozen is one component in twenty: a visible patch of a cloth that has
stopped, where a few stuck components (the paper flag at dt = 0.01 has 28 of 858, 3.3 %) are a
local defect the count reports without calling the whole run frozen. 0.5 s (or 20 steps on
coarse steps) is longer than any rest of a swinging component under a non-zero force in a
stepper that moves with its force. 10 % of all inputs on the speed limit means the rule base's
answer, not the physics, sets the motion of a tenth of the cloth-time. [0.5, 2] is a factor of
two either way: a motion twice too fast or slow is visibly wrong in an animation. Half the
energy exchanged: symplectic Euler's balance stays within a few % of it at every stable step,
forward Euler past its limit passes it by orders of magnitude. 5 % of the energy exchanged by
drag and damping working the wrong way: no run of the labelled set that is stable shows any (0 in
every ok case, summed per step over the nodes), a fuzzy step that shakes the flag from frame to
frame shows 900 % (the across-dt tuning at dt 0.03). Four times the reference's kinetic energy at
the end is a cloth visibly moving where the exact solution has settled. The counts are always reported,
whatever the outcome.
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
SPEED_LOW, SPEED_HIGH = 0.5, 2.0          # read by monitors/speed.py
ENERGY_GAIN_SHARE = 0.5                   # read by monitors/energy.py
DISSIPATIVE_GAIN_SHARE = 0.05             # read by monitors/energy.py
KINETIC_EXCESS_FACTOR = 4.0               # read by monitors/reference_error.py
KINETIC_FLOOR_SHARE = 0.01
# Every outcome a run can end with, "ok" first; `run --help` reads its --strict text from here.
from .record import RUN_OUTCOMES as OUTCOMES  # noqa: E402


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
        "speed_range": [SPEED_LOW, SPEED_HIGH],
        "speed_measured": "per free node: time scale sqrt(controller gain / (dt^2/m_i)) of a controlled step",
        "energy_gain_share": ENERGY_GAIN_SHARE,
        "energy_measured": "at the end: (E - E0 - W) / (K0 + V_spring0 + gravity energy released + sum |dW|), "
                           "W and sum |dW| without the positive work of drag and damping (the step's own gain)",
        "dissipative_gain_share": DISSIPATIVE_GAIN_SHARE,
        "dissipative_gain_measured": "over the run: the positive work of drag and spring damping (per step, summed "
                                     "over the nodes) / the energy exchanged",
        "kinetic_excess_factor": KINETIC_EXCESS_FACTOR, "kinetic_floor_share": KINETIC_FLOOR_SHARE,
        "kinetic_measured": "where a reference is solved: the kinetic energy at the end / max(the reference's, "
                            "kinetic_floor_share x the reference's peak)",
        "saturated_measured": "over the run: (free component, step) inputs beyond the operating range",
        "frozen_measured": "over the run: free components still for frozen_still_steps consecutive steps while "
                           "|F| > frozen_force_rel x force_scale, or where no rule fires at the end",
    }


def force_scale(model) -> float:
    """m|g| + |wind| per node (the external force a node feels at rest); 1 when both are zero."""
    from ..plant.forces import Gravity, Wind
    m = float(np.mean(model.mass)) if model.n_nodes else 0.0
    s = sum(m * float(np.linalg.norm(g.g)) for g in model.force_terms(Gravity))
    s += sum(float(np.linalg.norm(w.vector)) * (1.0 + abs(w.gust_amplitude)) for w in model.force_terms(Wind))
    return s if s > 0 else 1.0


def rules_text() -> str:
    """The outcome rules in one paragraph, for reports (study/report.py)."""
    return (f"ok: none of the below. diverged: a non-finite state, a strain past the scene's max_strain, or a "
            f"controller that refused its input. frozen: at least {100 * FROZEN_SHARE:g} % of the free node "
            "components frozen over the run (still for a sustained window of "
            f"max({FROZEN_STILL_SECONDS:g} s, {FROZEN_STILL_STEPS} steps) at any time while the force on it is above "
            f"{FROZEN_FORCE_REL:g} of m|g| + |wind|, or no rule fires at its input at the end). saturated: at least "
            f"{100 * SATURATED_SHARE:g} % of the rule base's inputs over the run beyond its operating range (between "
            f"the peaks of its outermost input terms). wrong_speed: a controlled step moving some free node outside "
            f"[{SPEED_LOW:g}, {SPEED_HIGH:g}]x its real speed (time scale sqrt(controller gain / (dt^2/m)) with each "
            f"node's own mass), slow or fast. unstable: energy gained beyond what was given: at the end, E - E0 - W "
            f"above {100 * ENERGY_GAIN_SHARE:g} % of the energy exchanged (initial kinetic and elastic energy, gravity "
            "energy released, all work in or out), NaN or not; or drag and damping putting energy in (positive work, the "
            f"step's own gain) beyond {100 * DISSIPATIVE_GAIN_SHARE:g} % of the energy exchanged; or, against a "
            f"reference, a kinetic energy at the end above {KINETIC_EXCESS_FACTOR:g}x the reference's (at least "
            f"{100 * KINETIC_FLOOR_SHARE:g} % of its peak). Precedence in that order (diverged first); the "
            "accuracy class (accurate <= 1 %, fair <= 10 %, poor <= 100 %, wrong: the rms error against the "
            "reference relative to the reference's own motion) is given beside the outcome. "
            "failed: the case could not run (refused input or an exception); its reason is stored.")


def verdict(failure, findings, notes) -> tuple[str, str]:
    """(outcome value, reason) from a run's failure (or None), the monitors' findings
    [(Outcome, reason)] and their notes (what an ok run's reason lists)."""
    from .record import PRECEDENCE, Outcome
    if failure is not None:
        return (Outcome.DIVERGED.value,
                f"diverged at step {failure['step']} (t = {failure['time']:g} s): {failure['reason']}")
    rank = {o: i for i, o in enumerate(PRECEDENCE)}
    found = sorted(findings, key=lambda f: rank[f[0]])
    if found:
        first = found[0][0]
        why = "; and ".join(w for o, w in found if o == first)          # every reason for the outcome given
        rest = list(dict.fromkeys(o.value for o, _ in found if o != first))   # the others, once each
        also = "; also " + ", ".join(rest) if rest else ""
        return first.value, f"{why}{also}"
    return Outcome.OK.value, "; ".join(notes) + " (below the thresholds)" if notes else "ok"


# -- strictness: what `run --strict` and the --min-accuracy of study, compare and sweep pass ----------
from .record import ACCURACY_BOUNDS, ACCURACY_NAMES, DEFAULT_MIN_ACCURACY, Accuracy  # noqa: E402,F401


def accuracy_at_least(accuracy, minimum: str) -> bool:
    if accuracy is None:
        return False
    a = getattr(accuracy, "value", accuracy)
    return a in ACCURACY_NAMES and ACCURACY_NAMES.index(a) <= ACCURACY_NAMES.index(minimum)


def passes(r, min_accuracy: str = DEFAULT_MIN_ACCURACY) -> tuple[bool, str]:
    """(passes, why not): the outcome is ok and, where a reference is solved, the accuracy class is
    at least `min_accuracy`."""
    o = (r or {}).get("outcome") or "failed"
    o = getattr(o, "value", o)
    if o != "ok":
        return False, f"the outcome is {o}, not ok"
    acc = (r or {}).get("accuracy")
    acc = getattr(acc, "value", acc)
    if acc is None:
        return True, ""
    if not accuracy_at_least(acc, min_accuracy):
        rel = (r or {}).get("error_relative")
        how = f" (rms error {rel:.2g} of the reference's motion)" if isinstance(rel, (int, float)) else ""
        return False, f"the accuracy is {acc}{how}, below {min_accuracy}"
    return True, ""


def accuracy_bound(name: str) -> str:
    """'fair' -> 'rms error at most 10 % of the reference's motion'."""
    for bound, cls in ACCURACY_BOUNDS:
        if cls.value == name:
            return f"rms error at most {100 * bound:g} % of the reference's motion"
    return "any error"


def watch_for(scene, built):
    """The scene's `Built.watch` (None for scenes without a fuzzy controller)."""
    return getattr(built, "watch", None)
