"""The controller contract, the linear controller's equivalence with symplectic Euler,
and the paper's fuzzy step on the paper's flag.

Facts these tests rest on (derived, then checked):

* With f_eff' = f_eff + F and f_eff = m v / dt, the controlled step with gain dt^2/m
  moves x by dt^2/m (m v/dt + F) = dt (v + F dt/m) = v' dt: symplectic Euler exactly,
  up to rounding.
* The paper's rule base (rules/paper.yaml) outputs a centroid of triangles that all lie in
  [-0.012, 0.012], so no step can move a node by more than 0.012 per component; the
  linear controller has no such bound.
* At the input term peaks f = +-9, +-18, +-27 exactly one rule fires, fully, so the
  displacement is that output term's centroid (0.003001, 0.005999, ~0.009003): the ratio
  displacement / f_eff equals 0.009/27 = dt^2/m to Table 4's rounding (3.4e-4).
* Near f = 0 it does not.  With u = f/9 small, ZE fires at 1 - u and PS at u; the clipped
  PS adds an area u (b - a) centred at (a + b)/2 (a = 0.003001, b = 0.005999) to ZE's
  area a, whose own moment is zero.  So dx/f -> (b^2 - a^2) / (2 a 9) = 4.995e-4, which is
  1.4985 dt^2/m: the fuzzy step is 50 % "faster" than Eq. 10 for small effective forces,
  such as the ones in the paper's own Table 1.
"""
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.control import (
    ContractViolation,
    FunctionController,
    LinearController,
    check_controller,
    controlled_stepper,
)
from fuzzycloth.plant import (
    Drag,
    FamilySpec,
    Gravity,
    Pin,
    Wind,
    build_cloth,
    initial_state,
    symplectic_euler,
    total_force,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER_RULES = ROOT / "rules" / "paper.yaml"
PAPER_FLAG = ROOT / "configs" / "paper_flag.yaml"
DT, MASS = 0.01, 0.3
SLOPE = 0.009 / 27          # the rule base's operating slope = DT**2 / MASS
OUTPUT_BOUND = 0.012        # the output universe of rules/paper.yaml
A_ZE, B_PS = 0.003001, 0.005999   # Table 4: ZE's half-width and PS's right foot


@pytest.fixture(scope="module")
def evaluator():
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    return Evaluator(load_rules(PAPER_RULES))


@pytest.fixture(scope="module")
def fuzzy_controller(evaluator):
    return FunctionController(lambda x: evaluator.evaluate({"effective_force": x})["displacement"],
                              name="fuzzy:paper")


# ---------------------------------------------------------------------------
# the contract
# ---------------------------------------------------------------------------


def test_linear_controller_meets_contract():
    check_controller(LinearController(DT ** 2 / MASS), scale=27.0)
    check_controller(LinearController(-2.5), scale=1e-3)


def test_function_controller_meets_contract():
    check_controller(FunctionController(np.tanh, input_scale=0.1, output_scale=0.01), scale=27.0)


def test_fuzzy_evaluator_controller_meets_contract(fuzzy_controller):
    # probes -54..54: past the universe (+-36) too, where the evaluator clips / no_fire applies
    check_controller(fuzzy_controller, scale=27.0)


class _Stateful:
    name = "stateful"

    def __init__(self):
        self.calls = 0

    def act(self, observation, dt):
        self.calls += 1
        return (1.0 + 1e-3 * self.calls) * observation


class _Mutates:
    name = "mutates"

    def act(self, observation, dt):
        observation *= 0.5          # in place: the caller's array changes
        return observation.copy()


class _WrongShape:
    name = "wrong-shape"

    def act(self, observation, dt):
        return 0.5 * observation[:, :2]


class _ReturnsView:
    name = "view"

    def act(self, observation, dt):
        return observation.reshape(observation.shape)   # a view of the argument


class _NonFinite:
    name = "non-finite"

    def act(self, observation, dt):
        out = 0.5 * observation
        out[np.abs(observation) > 1.0] = np.nan     # "undefined" outside +-1
        return out


class _PositionDependent:
    name = "position-dependent"

    def act(self, observation, dt):
        rows = np.arange(observation.shape[0])[:, None]
        return observation * (1.0 + 1e-3 * rows)   # a different gain per node


class _ComponentDependent:
    name = "component-dependent"

    def act(self, observation, dt):
        return observation * np.array([1.0, 1.0, 0.5])   # z treated differently


class _IntegerAction:
    name = "integer"

    def act(self, observation, dt):
        return np.round(observation).astype(int)


class _NoName:
    def act(self, observation, dt):
        return observation.copy()


@pytest.mark.parametrize("controller, reason", [
    (_Stateful(), "hidden state"),
    (_Mutates(), "modified its observation"),
    (_WrongShape(), "must return an array of shape"),
    (_ReturnsView(), "not a view of its argument"),
    (_NonFinite(), "non-finite"),
    (_PositionDependent(), "same rule"),
    (_ComponentDependent(), "same rule"),
    (_IntegerAction(), "must return floats"),
    (_NoName(), "no 'name' attribute"),
], ids=lambda p: p.name if hasattr(p, "name") else (p if isinstance(p, str) else type(p).__name__))
def test_broken_controllers_are_caught(controller, reason):
    with pytest.raises(ContractViolation, match=reason):
        check_controller(controller, scale=27.0)


# ---------------------------------------------------------------------------
# linear controller, gain dt^2/m == symplectic Euler
# ---------------------------------------------------------------------------


def test_linear_controller_reproduces_symplectic_euler():
    families = {"structural": FamilySpec(180.0), "shear": FamilySpec(180.0), "bend": FamilySpec(180.0)}
    rows, cols = 6, 5
    # one pin for ever, one released at t = 1 s (so a node starts from rest mid-run)
    model = build_cloth(rows, cols, 0.1, MASS, families, pins=[0, Pin(cols - 1, 1.0)],
                        forces=[Gravity(), Drag(3.0), Wind((2.0, 0.0, 0.1))])
    controlled = controlled_stepper(LinearController(DT ** 2 / MASS))
    a = b = initial_state(model)
    worst, motion = 0.0, 0.0
    for _ in range(300):
        a = symplectic_euler(model, a, DT)
        b = controlled(model, b, DT)
        assert a.t == b.t and a.step == b.step
        worst = max(worst, float(np.max(np.abs(a.x - b.x))))
        motion = max(motion, float(np.max(np.abs(a.x - model.rest_positions))))
    assert np.isfinite(a.x).all()
    assert motion > 0.1                          # the cloth really moved (and the pin was released)
    assert np.linalg.norm(a.x[cols - 1] - model.rest_positions[cols - 1]) > 1e-3
    assert worst <= 1e-12 * motion, (worst, motion)
    np.testing.assert_allclose(b.v, a.v, rtol=0, atol=1e-12 * np.max(np.abs(a.v)))
    np.testing.assert_allclose(b.f_eff, a.f_eff, rtol=0, atol=1e-12 * np.max(np.abs(a.f_eff)))


def test_controlled_step_accumulates_force_eq9_and_acts_on_it():
    """f_eff' = f_eff + F (Eq. 9) on free nodes, and dx is the controller's action on f_eff'."""
    model = build_cloth(4, 4, 0.1, MASS, {"structural": FamilySpec(180.0)}, pins=[0],
                        forces=[Gravity(), Wind((2.0, 0.0, 0.1))])
    seen = []

    class Recording:
        name = "recording"

        def act(self, observation, dt):
            seen.append(observation.copy())
            return 1e-4 * np.tanh(observation)

    step = controlled_stepper(Recording())
    s = initial_state(model)
    free = ~model.pinned_mask(0.0)
    for _ in range(5):
        force = total_force(model, s.x, s.v, s.t)
        new = step(model, s, DT)
        np.testing.assert_array_equal(new.f_eff[free], (s.f_eff + force)[free])
        np.testing.assert_array_equal(seen[-1], new.f_eff)
        action = 1e-4 * np.tanh(new.f_eff)
        np.testing.assert_array_equal(new.x[free], (s.x + action)[free])
        np.testing.assert_array_equal(new.v[free], (action / DT)[free])
        np.testing.assert_array_equal(new.x[~free], s.x[~free])
        assert np.all(new.v[~free] == 0.0) and np.all(new.f_eff[~free] == 0.0)
        s = new


# ---------------------------------------------------------------------------
# the fuzzy step on the paper's flag
# ---------------------------------------------------------------------------


def _paper_flag(method="fuzzy", dt=DT):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    overrides = ["outputs.cloth_times=null", f"stepper.dt={dt}"]
    if method != "fuzzy":
        overrides += [f"stepper.method={method}", "stepper.controller=null"]
    return build(load_scene(PAPER_FLAG, overrides))


def _run_flag(built, dt, steps):
    model, s = built.model, built.state
    pinned = model.pinned_mask(0.0)
    x_pin = s.x[pinned].copy()
    f_eff, dx = [], []
    for _ in range(steps):
        new = built.stepper(model, s, dt)
        assert np.array_equal(new.x[pinned], x_pin)          # bit for bit
        f_eff.append(new.f_eff[~pinned])
        dx.append((new.x - s.x)[~pinned])
        s = new
    return np.array(f_eff), np.array(dx), s


@pytest.fixture(scope="module")
def fuzzy_flag_run():
    return _run_flag(_paper_flag(), DT, 300)


def test_fuzzy_flag_pins_hold_and_state_finite(fuzzy_flag_run):
    f_eff, dx, final = fuzzy_flag_run      # the pin check runs inside _run_flag, every step
    assert np.isfinite(final.x).all() and np.isfinite(final.v).all()
    assert np.abs(dx).max() > 0


@pytest.mark.parametrize("dt, steps", [(0.01, None), (0.03, 100)])
def test_fuzzy_displacement_per_step_within_output_universe(fuzzy_flag_run, dt, steps):
    if steps is None:
        _, dx, _ = fuzzy_flag_run
    else:
        _, dx, _ = _run_flag(_paper_flag(dt=dt), dt, steps)
    worst = float(np.abs(dx).max())
    assert worst <= OUTPUT_BOUND
    # not vacuous: the flag drives the rule base into saturation (|f_eff| > 27)
    assert worst > 0.9 * 0.009


def test_linear_controller_on_flag_is_not_bounded_by_the_universe():
    """The bound above comes from the rule base: the linear step on the same flag exceeds it."""
    _, dx, _ = _run_flag(_paper_flag("linear"), DT, 300)
    assert np.abs(dx).max() > OUTPUT_BOUND


@pytest.mark.parametrize("f", [9.0, 18.0, 27.0, -9.0, -18.0, -27.0])
def test_table1_ratio_at_term_peaks(evaluator, f):
    dx = float(evaluator.evaluate({"effective_force": np.array([f])})["displacement"][0])
    assert dx / f == pytest.approx(SLOPE, rel=1e-3)   # Table 4 rounds 0.003 to 0.003001: 3.4e-4


def test_table1_ratio_in_linear_regime_on_flag(fuzzy_flag_run):
    """Measured on the flag: components with 9 <= |f_eff| < 27 (the PS..PB / NS..NB span,
    away from ZE) move by f_eff * dt^2/m within a few %."""
    f_eff, dx, _ = fuzzy_flag_run
    sel = (np.abs(f_eff) >= 9.0) & (np.abs(f_eff) < 27.0)
    assert sel.sum() > 1000
    ratio = dx[sel] / f_eff[sel] / SLOPE
    assert np.all(np.abs(ratio - 1.0) < 0.05), (ratio.min(), ratio.max())


# The effective forces of the paper's Table 1 (x component, m = 0.3, dt = 0.01).
TABLE1_F_EFF = [-0.0002413, -0.0003859, -0.0005839, -0.0008430, -0.0011707,
                -0.0015748, -0.0020640, -0.0026478, -0.0033359, -0.0041378]


def test_fuzzy_slope_near_zero_is_one_and_a_half_times_eq10(evaluator):
    """At Table 1's own (tiny) effective forces the paper's rule base does NOT give
    Table 1's displacements (f_eff dt^2/m); it gives 1.4985 times them (see module doc)."""
    f = np.array(TABLE1_F_EFF)
    dx = evaluator.evaluate({"effective_force": f})["displacement"]
    expected = (B_PS ** 2 - A_ZE ** 2) / (2 * A_ZE * 9.0)
    # first-order in u = |f|/9 <= 5e-4; the evaluator's own deviation from skfuzzy is
    # ~1e-7 of the output range (2.4e-9), 0.2 % of the smallest dx here
    np.testing.assert_allclose(dx / f, expected, rtol=1e-2)
    assert expected / SLOPE == pytest.approx(1.4985, abs=1e-4)


def test_table1_ratio_departs_from_eq10_near_zero_on_flag(fuzzy_flag_run):
    """Eq. 10 (dx = f_eff dt^2/m) does NOT hold within a few % for every |f_eff| < 27: near
    f_eff = 0 the centroid map is up to 50 % steeper (1.4985x as f -> 0, see module doc).
    Measured on the flag, the ratio for 0 < |f_eff| < 9 reaches well past +5 %."""
    f_eff, dx, _ = fuzzy_flag_run
    sel = (np.abs(f_eff) > 1e-9) & (np.abs(f_eff) < 9.0)
    assert sel.sum() > 1000
    ratio = dx[sel] / f_eff[sel] / SLOPE
    assert ratio.max() > 1.3, ratio.max()            # steeper than Eq. 10 near zero
    assert ratio.max() < 1.4985 + 1e-3, ratio.max()   # but never beyond the f -> 0 limit

