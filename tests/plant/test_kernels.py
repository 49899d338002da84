"""The compiled kernels (fuzzycloth.plant.kernels) against the plain numpy reference.

Every fast path is compared on random states (random positions, velocities and effective
forces) with pins, a pin released inside the run, and every force term (gravity, drag, wind
with a gust, spring damping, and a force term the kernels do not know), to rounding:
relative 1e-12 of the quantity's scale.  The implicit step's Krylov solve is compared with
the sparse LU of the reference to the stated tolerance.  The parallel kernels must equal
the serial ones bit for bit.
"""
import math
import os
import subprocess
import sys
from dataclasses import dataclass, replace

import numpy as np
import pytest

from fuzzycloth.plant import (
    STEPPERS,
    ClothState,
    Drag,
    FamilySpec,
    Gravity,
    Pin,
    Wind,
    build_cloth,
    grid_graph,
    from_graph,
    initial_state,
    spring_forces,
    total_force,
)
from fuzzycloth.plant import kernels as K

pytestmark = pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
RTOL = 1e-12
DAMPED = {"structural": FamilySpec(180.0, 0.7), "shear": FamilySpec(120.0, 0.3), "bend": FamilySpec(60.0, 0.1)}
UNDAMPED = {"structural": FamilySpec(180.0), "shear": FamilySpec(180.0), "bend": FamilySpec(60.0)}


@dataclass(frozen=True)
class Spin:
    """A force term the kernels do not know (evaluated through .force)."""
    w: float = 0.7

    def force(self, model, x, v, t):
        return self.w * np.cross(np.array([0.0, 0.0, 1.0]), x - x.mean(axis=0))


def _model(families, *, extra=False, rows=7, cols=6, release=0.004):
    forces = [Gravity((0.3, -9.81, 0.1)), Drag(2.5), Wind((2.0, 0.0, 0.1), 0.4, 3.0)]
    if extra:
        forces.append(Spin())
    return build_cloth(rows, cols, 0.1, 0.3, families, pins=[Pin(0), Pin(cols - 1, release), Pin(17)],
                       forces=forces)


def _random_state(model, seed, t=0.0):
    rng = np.random.default_rng(seed)
    x = model.rest_positions * 1.05 + 0.01 * rng.standard_normal(model.rest_positions.shape)
    v = rng.standard_normal(x.shape)
    f_eff = 3.0 * rng.standard_normal(x.shape)
    return ClothState(x=x, v=v, f_eff=f_eff, t=t, step=3)


def _close(a, b, what, rtol=RTOL):
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / scale
    assert err <= rtol, f"{what}: max relative difference {err:.3g} > {rtol:g}"


def _both(fn):
    with K.use("numba"):
        fast = fn()
    with K.use("numpy"):
        ref = fn()
    return fast, ref


def _compare_states(a, b, rtol=RTOL):
    for name in ("x", "v", "f_eff"):
        _close(getattr(a, name), getattr(b, name), name, rtol)
    assert a.t == b.t and a.step == b.step


def _torn(families, *, extra=False, rows=7, cols=6, release=0.004):
    """The grid of _model with one spring cut: not a regular grid, so the spring-list kernels."""
    full = _model(families, extra=extra, rows=rows, cols=cols, release=release)
    g = grid_graph(rows, cols, families)
    g.remove_edge(8, 9)
    m = from_graph(g, full.rest_positions, 0.3, pins=full.pins, forces=full.forces, shape=(rows, cols))
    assert m.stencil is None and full.stencil is not None
    return m


MODELS = {
    "damped": lambda: _model(DAMPED),
    "undamped": lambda: _model(UNDAMPED),
    "damped+unknown_term": lambda: _model(DAMPED, extra=True),
    # the same on the general spring list (the stencil kernels run for the three above)
    "torn damped": lambda: _torn(DAMPED),
    "torn undamped": lambda: _torn(UNDAMPED),
    "torn damped+unknown_term": lambda: _torn(DAMPED, extra=True),
}


@pytest.mark.parametrize("which", sorted(MODELS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forces_equal_reference(which, seed):
    model = MODELS[which]()
    s = _random_state(model, seed)
    fast, ref = _both(lambda: spring_forces(model, s.x, s.v))
    _close(fast, ref, "spring_forces")
    for t in (0.0, 0.123):
        fast, ref = _both(lambda: total_force(model, s.x, s.v, t))
        _close(fast, ref, "total_force")


@pytest.mark.parametrize("name", ["forward_euler", "symplectic_euler"])
@pytest.mark.parametrize("which", sorted(MODELS))
@pytest.mark.parametrize("seed", [0, 1])
def test_explicit_steps_equal_reference(name, which, seed):
    model = MODELS[which]()
    step = STEPPERS[name]
    # before and after the release time of the second pin (0.004)
    for t in (0.0, 0.002, 0.004, 0.01):
        s = _random_state(model, seed, t)
        fast, ref = _both(lambda: step(model, s, 0.002))
        _compare_states(fast, ref)
        pinned = model.pinned_mask(t)
        assert np.array_equal(fast.x[pinned], s.x[pinned]) and np.all(fast.v[pinned] == 0)


@pytest.mark.parametrize("name", ["forward_euler", "symplectic_euler"])
def test_explicit_runs_equal_reference_through_a_release(name):
    for model in (_model(DAMPED, release=20 * 2.0**-10), _torn(DAMPED, release=20 * 2.0**-10)):
        _run_through_release(model, STEPPERS[name])


def _run_through_release(model, step):
    s0 = initial_state(model)
    a = b = s0
    for _ in range(60):
        with K.use("numba"):
            a = step(model, a, 2.0**-10)
        with K.use("numpy"):
            b = step(model, b, 2.0**-10)
    _compare_states(a, b, 1e-10)


def _controllers():
    from fuzzycloth.control import FunctionController, LinearController
    return {
        "linear": LinearController(0.01**2 / 0.3),
        "function": FunctionController(np.tanh, 0.2, 0.004, name="tanh"),
    }


@pytest.mark.parametrize("kind", ["linear", "function"])
@pytest.mark.parametrize("which", sorted(MODELS))
def test_controlled_steps_equal_reference(kind, which):
    from fuzzycloth.control import controlled_stepper
    model = MODELS[which]()
    step = controlled_stepper(_controllers()[kind])
    for t in (0.0, 0.004, 0.01):
        s = _random_state(model, 5, t)
        fast, ref = _both(lambda: step(model, s, 0.01))
        _compare_states(fast, ref)


# -- the fused control curve -------------------------------------------------------------

def _evaluator(rules):
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    return Evaluator(load_rules(os.path.join(ROOT, "rules", rules)))


@pytest.fixture(scope="module", params=["paper.yaml", "tri5.yaml"])
def curve_pair(request):
    """(fused CurveController, unfused FunctionController) for a rule file: paper.yaml has
    dead intervals (no rule fires at the universe's ends, +-36), tri5.yaml none."""
    from fuzzycloth.control import CurveController, FunctionController, controller_from_evaluator
    ev = _evaluator(request.param)
    inp, out = ev.input_names[0], ev.output_names[0]
    fused = controller_from_evaluator(ev, inp, out, 1.5, 0.8, name="fused", lookup="exact")
    assert isinstance(fused, CurveController)
    plain = FunctionController(lambda x: ev.evaluate({inp: x})[out], 1.5, 0.8, name="plain")
    return request.param, ev, fused, plain


def test_curve_controller_acts_as_the_evaluator(curve_pair):
    rules, ev, fused, plain = curve_pair
    lo, hi = fused.universe
    rng = np.random.default_rng(3)
    obs = rng.uniform(2 * lo, 2 * hi, (400, 3)) / 1.5      # beyond the universe too (clipped)
    obs[0] = [lo / 1.5, hi / 1.5, 0.0]
    if fused.dead:                                          # inside and at the ends of the gaps
        a, b = fused.dead[0]
        obs[1] = [a / 1.5, b / 1.5, 0.5 * (a + b) / 1.5]
    assert (len(fused.dead) > 0) == (rules == "paper.yaml")  # tri5 has none
    np.testing.assert_array_equal(fused.act(obs, 0.01), plain.act(obs, 0.01))


@pytest.fixture(scope="module")
def curve_lookup():
    """The compiled lookup (kernels._curve_value) over an array, as the kernels call it."""
    from numba import njit
    cv = K._curve_value

    @njit(_nrt=False)
    def look(zs, tab, bucket, dead, utab, no_fire, out):
        last = tab.shape[0] - 1
        nb = bucket[0]
        x_first = tab[0, 0]
        inv_h = nb / (tab[last, 0] - tab[0, 0])
        for i in range(zs.shape[0]):
            out[i] = cv(zs[i], tab, bucket, dead, utab, no_fire, x_first, inv_h, nb, last)

    def run(ctl, z):
        c = ctl.compiled
        out = np.empty_like(z)
        look(z, c.tab, c.bucket, c.dead_bounds, c.utab, c.no_fire, out)
        return out
    return run


def _probe_points(ctl, rng):
    """Every node, the floats beside it, the lookup's bucket edges and the floats beside them,
    the universe's ends and random points (all inside the universe, as the kernels clip)."""
    nodes = np.asarray(ctl.nodes, dtype=float)
    c = ctl.compiled
    nb, sub = int(c.bucket[0]), int(c.bucket[1])
    edges = nodes[0] + (nodes[-1] - nodes[0]) * np.arange(nb * sub + 1) / (nb * sub)   # both levels' edges
    z = np.concatenate([nodes, np.nextafter(nodes, -np.inf), np.nextafter(nodes, np.inf), edges,
                        np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf),
                        rng.uniform(*ctl.universe, 20_000), list(ctl.universe)])
    return np.clip(z, *ctl.universe)


def test_compiled_lookup_is_np_interp_bit_for_bit(curve_pair, curve_lookup):
    """The bucket index is exact: the compiled lookup gives CurveController.act's values (np.interp,
    no_fire in the dead intervals) bit for bit at every node, beside it and at every bucket edge."""
    rules, ev, fused, plain = curve_pair
    unit = replace(fused, input_scale=1.0, output_scale=1.0, lookup="exact")       # the curve itself
    z = _probe_points(unit, np.random.default_rng(5))
    want = unit.act(z, 0.01)
    got = curve_lookup(unit, z)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


def _uniform_probe_points(ctl, rng):
    """_probe_points, plus the uniform resample's cell edges and the floats beside them, and
    random points crowded around the nodes."""
    c = ctl.compiled
    nodes = np.asarray(ctl.nodes, dtype=float)
    ncell = c.utab.shape[0] - K.UNIFORM_HEAD
    edges = nodes[0] + np.arange(ncell + 1) / c.utab[0, 0]
    near = np.repeat(nodes, 4) + rng.normal(0.0, 1e-3 * (nodes[-1] - nodes[0]) / len(nodes), 4 * len(nodes))
    z = np.concatenate([_probe_points(ctl, rng), edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf),
                        near, rng.uniform(*ctl.universe, 100_000)])
    return np.clip(z, *ctl.universe)


@pytest.mark.parametrize("rules", ["paper.yaml", "tri5.yaml", "paper_mom.yaml", "paper_bisector.yaml", "trap7.yaml"])
def test_uniform_lookup_against_the_exact_curve(rules, curve_lookup):
    """The uniform resample (controller_from_evaluator's default): the compiled lookup gives its
    numpy form (act) bit for bit; it never misses the exact curve (np.interp, no_fire in the dead
    intervals) by more than the deviation it claims to add, and that claim is what it measured
    (attained at a node or a cell edge, up to its rounding allowance), within its tolerance; jumps
    (mom's staircase) and the universe's ends are exact."""
    from fuzzycloth.control import controller_from_evaluator
    ev = _evaluator(rules)
    inp, out = ev.input_names[0], ev.output_names[0]
    uni = controller_from_evaluator(ev, inp, out, lookup="uniform")
    exact = replace(uni, lookup="exact")
    info = uni.compiled.uniform_info
    assert "refused" not in info, info
    assert uni.compiled.utab.shape[0] > K.UNIFORM_HEAD and 0 < uni.uniform_added <= info["tolerance"] + info["rounding"]
    z = _uniform_probe_points(uni, np.random.default_rng(13))
    got = curve_lookup(uni, z)
    np.testing.assert_array_equal(got.view(np.int64), uni.act(z, 0.01).view(np.int64))
    diff = np.abs(got - exact.act(z, 0.01))
    assert diff.max() <= uni.uniform_added
    assert diff.max() >= uni.uniform_added - info["rounding"]
    lo, hi = uni.universe
    ends = np.array([lo, hi])
    np.testing.assert_array_equal(curve_lookup(uni, ends), exact.act(ends, 0.01))
    nodes = np.asarray(uni.nodes)
    values = np.asarray(uni.values)
    # jumps: steps between nodes a few floats apart larger than twice the tolerance, which no
    # continuous cell can follow within it on both sides
    jumps = np.flatnonzero((np.diff(nodes) < 1e-9 * (nodes[-1] - nodes[0]))
                           & (np.abs(np.diff(values)) > 2 * info["tolerance"]))
    assert jumps.size > 0 or rules == "tri5.yaml"           # tri5 is continuous
    at = np.concatenate([nodes[jumps], nodes[jumps + 1]])
    np.testing.assert_array_equal(curve_lookup(uni, at), exact.act(at, 0.01))


def test_uniform_lookup_keeps_dead_gaps_and_jumps_exact(curve_lookup):
    """A curve built to trip the resample: clusters of adjacent floats (jumps), dead intervals inside
    the nodes' span (narrower than a cell, and over many cells), a universe wider than the nodes.
    Wherever the resample is used it stays within its claim; in the dead intervals it gives
    no_fire exactly; a tolerance no cell meets refuses it (the exact lookup stays)."""
    from fuzzycloth.control import CurveController
    rng = np.random.default_rng(17)
    nodes = np.unique(np.concatenate([np.linspace(-5.0, 7.0, 400), [1.25, np.nextafter(1.25, 9)],
                                      [-0.5, np.nextafter(-0.5, 9), np.nextafter(np.nextafter(-0.5, 9), 9)]]))
    values = np.sin(nodes) + np.where(nodes > 1.25, 0.5, 0.0) + np.where(nodes > -0.5, -0.25, 0.0)
    dead = ((0.3, 0.30001), (2.0005, 2.05))     # (the resample is refused when over 1 % of its cells are uncovered)
    ctl = CurveController(nodes, values, dead, 0.125, (-8.0, 9.0), lookup="uniform", lookup_tolerance=1e-6)
    info = ctl.compiled.uniform_info
    assert "refused" not in info, info
    assert 0 < info["uncovered"] and 0 < ctl.uniform_added <= 1e-6 + info["rounding"]
    exact = replace(ctl, lookup="exact")
    z = _uniform_probe_points(ctl, rng)
    z = np.concatenate([z, np.linspace(-8, 9, 50_001), [0.3, 0.30001, 2.0005, 2.05, 1.25, -0.5]])
    got = curve_lookup(ctl, z)
    np.testing.assert_array_equal(got.view(np.int64), ctl.act(z, 0.01).view(np.int64))
    assert np.abs(got - exact.act(z, 0.01)).max() <= ctl.uniform_added
    in_gap = np.zeros(z.shape, dtype=bool)
    for a, b in dead:
        in_gap |= (z >= a) & (z <= b)
    assert in_gap.sum() > 100 and (got[in_gap] == 0.125).all()
    big = np.abs(np.diff(values)) > 0.1                                      # the two jumps
    at = np.concatenate([nodes[:-1][big], nodes[1:][big]])
    np.testing.assert_array_equal(curve_lookup(ctl, at), exact.act(at, 0.01))
    refused = CurveController(nodes, values, dead, 0.125, (-8.0, 9.0), lookup="uniform", lookup_tolerance=1e-300)
    assert "refused" in refused.compiled.uniform_info and refused.compiled.utab.shape[0] == 0
    assert refused.uniform_added == 0.0
    np.testing.assert_array_equal(curve_lookup(refused, z), exact.act(z, 0.01))


def _trip_curve(**kw):
    """test_uniform_lookup_keeps_dead_gaps_and_jumps_exact's curve: jumps, dead gaps, a universe wider
    than the nodes, a resample with uncovered cells."""
    from fuzzycloth.control import CurveController
    nodes = np.unique(np.concatenate([np.linspace(-5.0, 7.0, 400), [1.25, np.nextafter(1.25, 9)],
                                      [-0.5, np.nextafter(-0.5, 9), np.nextafter(np.nextafter(-0.5, 9), 9)]]))
    values = np.sin(nodes) + np.where(nodes > 1.25, 0.5, 0.0) + np.where(nodes > -0.5, -0.25, 0.0)
    return CurveController(nodes, values, ((0.3, 0.30001), (2.0005, 2.05)), 0.125, (-8.0, 9.0), lookup="uniform",
                           lookup_tolerance=1e-6, **kw)


@pytest.mark.parametrize("block", [1, 3])
def test_stencil_curve_rows_look_up_as_the_curve_bit_for_bit(curve_lookup, block):
    """The stencil's curve step (kernels._controlled_row: the resample in a vectorised loop, the exact
    lookup afterwards for the components that need it) at every probe point of the resample: cell
    edges and the floats beside them, nodes, jumps, dead gaps, the floats between an end node and
    the universe's end, beyond the universe (clipped). A grid at its rest shape with no external
    force feels no force at all (every spring's length is its rest length, bit for bit), so
    f_eff' = f_eff and x' - x is the curve's displacement, which must be the compiled lookup's
    (kernels._curve_value, tested against np.interp and the resample above) bit for bit; the
    numpy reference step must give the same state bit for bit."""
    from fuzzycloth.control import ControllerError, controlled_stepper
    from fuzzycloth.plant.steppers import advance
    ctl = _trip_curve(input_scale=1.0, output_scale=0.01)
    assert ctl.compiled.uniform_info["uncovered"] > 0
    z = _uniform_probe_points(ctl, np.random.default_rng(29))
    z = np.concatenate([z, [0.3, 0.30001, 2.0005, 2.05, 1.25, -0.5, -5.0, 7.0, np.nextafter(7.0, 9), -7.9, 8.9,
                            -8.0, 9.0, -20.0, 30.0]])
    rows, cols = 60, 41                      # 2,460 nodes: the probe points in chunks of 7,380 components
    slack = {name: FamilySpec(0.0) for name in UNDAMPED}
    model = build_cloth(rows, cols, 1.0, 0.3, slack, pins=[Pin(0), Pin(cols - 1)], forces=[])
    assert model.stencil is not None
    free = ~model.pinned_mask(0.0)
    step = controlled_stepper(ctl)
    n_exact = 0
    for chunk in np.array_split(z, -(-z.size // (3 * model.n_nodes))):
        fe = np.zeros(3 * model.n_nodes)
        fe[:chunk.size] = chunk
        fe = fe.reshape(-1, 3)
        s = replace(initial_state(model), f_eff=np.asfortranarray(fe))
        with K.use("numba"):
            fast = advance(step, model, s, 0.02, block) if block > 1 else step(model, s, 0.02)
        np.testing.assert_array_equal(fast.f_eff[free], fe[free])
        want = ctl.output_scale * curve_lookup(ctl, np.clip(fe[free], *ctl.universe).ravel()).reshape(-1, 3)
        x_want = s.x[free]
        for _ in range(block):
            x_want = x_want + want
        np.testing.assert_array_equal(x_want.view(np.int64), fast.x[free].view(np.int64))
        np.testing.assert_array_equal((want / 0.02).view(np.int64), fast.v[free].view(np.int64))
        if block == 1:
            with K.use("numpy"):
                ref = step(model, s, 0.02)
            for q in ("x", "v", "f_eff"):
                np.testing.assert_array_equal(getattr(fast, q).view(np.int64), getattr(ref, q).view(np.int64), q)
        assert np.all(fast.v[~free] == 0) and np.all(fast.f_eff[~free] == 0)
        fc = np.clip(fe[free], *ctl.universe)
        inside = (fc > ctl.nodes[0]) & (fc < ctl.compiled.utab[0, 1])
        y, _ = K._uniform_cells(np.where(inside, fc, ctl.nodes[0]), ctl.nodes[0], ctl.compiled.utab)
        n_exact += int(np.count_nonzero(inside & np.isnan(y)) + np.count_nonzero(
            ~inside & (fc < ctl.compiled.utab[2, 0]) & (fc > ctl.compiled.utab[1, 0])))
    assert n_exact > 100              # the second (exact) loop was exercised, not only the resample
    # refusals are counted in the same loop: a strict controller refuses exactly the inputs beyond
    strict = controlled_stepper(_trip_curve(out_of_range="error"))
    s = initial_state(model)
    for inside_only, raises in ((True, False), (False, True)):
        fe = np.full((model.n_nodes, 3), 8.5 if inside_only else 9.5)
        fe[0] = 30.0                                         # a pinned node's input is not the controller's
        with K.use("numba"):
            if raises:
                with pytest.raises(ControllerError, match="outside its universe"):
                    strict(model, replace(s, f_eff=fe), 0.02)
            else:
                strict(model, replace(s, f_eff=fe), 0.02)


@pytest.mark.parametrize("rules", ["paper.yaml", "paper_mom.yaml"])
def test_uniform_lookup_within_the_claim_against_skfuzzy(rules):
    """The deviation claimed for a uniform lookup (the table's bound plus the resample's) holds
    against skfuzzy's own ControlSystemSimulation at random inputs and at the nodes."""
    import warnings
    from skfuzzy import control as ctrl
    from fuzzycloth.control import controller_from_evaluator
    from fuzzycloth.control.controllers import claimed_deviation
    from fuzzycloth.fuzzy.compile import compile_spec
    ev = _evaluator(rules)
    inp, out = ev.input_names[0], ev.output_names[0]
    uni = controller_from_evaluator(ev, inp, out, lookup="uniform")
    claim, claim_rel = claimed_deviation(ev, uni, out)
    assert claim == ev.deviation.bound[out] + uni.uniform_added > ev.deviation.bound[out]
    assert claim_rel <= 1.1 * ev.deviation.bound_rel[out] * (1 + 1e-9)
    rng = np.random.default_rng(19)
    lo, hi = uni.universe
    nodes = np.asarray(uni.nodes)
    x = np.concatenate([rng.uniform(lo, hi, 1500), rng.choice(nodes[1:-1], 500)])
    sim = ctrl.ControlSystemSimulation(compile_spec(ev.spec).control_system, cache=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.input[inp] = x
        sim.compute()
    want = np.asarray(sim.output[out], dtype=float)
    assert np.abs(uni.act(x, 0.01) - want).max() <= claim


def test_curve_lookup_option(monkeypatch):
    """controller_from_evaluator's lookup: 'uniform' by default, FUZZYCLOTH_CURVE_LOOKUP=exact or
    lookup='exact' keeps np.interp (then act is the evaluator's, bit for bit); anything else is
    refused with the allowed values."""
    from fuzzycloth.control import controller_from_evaluator
    ev = _evaluator("paper.yaml")
    inp, out = ev.input_names[0], ev.output_names[0]
    z = np.random.default_rng(23).uniform(-40, 40, 5000)
    monkeypatch.delenv("FUZZYCLOTH_CURVE_LOOKUP", raising=False)
    assert controller_from_evaluator(ev, inp, out).lookup == "uniform"
    monkeypatch.setenv("FUZZYCLOTH_CURVE_LOOKUP", "exact")
    exact = controller_from_evaluator(ev, inp, out)
    assert exact.lookup == "exact" and exact.uniform_added == 0.0 and exact.compiled.utab.shape[0] == 0
    np.testing.assert_array_equal(exact.act(z, 0.01), ev.evaluate({inp: z})[out])
    assert controller_from_evaluator(ev, inp, out, lookup="uniform").uniform_added > 0
    monkeypatch.setenv("FUZZYCLOTH_CURVE_LOOKUP", "fast")
    with pytest.raises(ValueError, match="exact, uniform"):
        controller_from_evaluator(ev, inp, out)
    monkeypatch.delenv("FUZZYCLOTH_CURVE_LOOKUP")
    with pytest.raises(ValueError, match="exact, uniform"):
        controller_from_evaluator(ev, inp, out, lookup="fast")


def test_compiled_lookup_on_clusters_dead_gaps_and_a_wider_universe(curve_lookup):
    """A curve built to stress the bucket index: clusters of adjacent floats (as the tabulated
    mom / som / lom jumps are), a long sparse stretch, dead intervals inside a bucket and across
    several, and a universe wider than the nodes (clamped to the end values)."""
    from fuzzycloth.control import CurveController
    rng = np.random.default_rng(7)
    pieces = [np.sort(rng.uniform(-5.0, -1.0, 40)), [0.0], np.sort(rng.uniform(2.0, 2.001, 30)), [7.0]]
    jump = 1.25
    pieces.insert(2, [jump, np.nextafter(jump, 9), np.nextafter(np.nextafter(jump, 9), 9)])
    cluster = [-0.5]
    for _ in range(50):
        cluster.append(np.nextafter(cluster[-1], 9))
    pieces.insert(1, cluster)
    nodes = np.unique(np.concatenate([np.asarray(p, dtype=float) for p in pieces]))
    values = rng.uniform(-1, 1, nodes.size)
    dead = ((0.3, 0.30001), (2.0005, 4.5))
    ctl = CurveController(nodes, values, dead, 0.125, (-8.0, 9.0))
    assert (ctl.compiled.bucket < 0).sum() >= 3          # the clusters and gaps are scanned buckets
    assert ctl.compiled.bucket.size > 2 + ctl.compiled.bucket[0]    # and have second-level slots
    z = _probe_points(ctl, rng)
    z = np.concatenate([z, np.linspace(-8, 9, 50_001), cluster, np.nextafter(cluster, -9)])
    want = ctl.act(z, 0.01)
    got = curve_lookup(ctl, z)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


def _flag_for_curve():
    return build_cloth(9, 8, 1.0, 0.3, UNDAMPED, pins=[Pin(0), Pin(7, 0.03)],
                       forces=[Gravity(), Drag(3.0), Wind((2.0, 0.0, 0.1), 0.3, 1.0)])


def test_fused_curve_step_equals_function_controller_step(curve_pair):
    from fuzzycloth.control import controlled_stepper
    rules, ev, fused, plain = curve_pair
    model = _flag_for_curve()
    lo, hi = fused.universe
    rng = np.random.default_rng(11)
    for t in (0.0, 0.03, 0.05):
        s = _random_state(model, 2, t)
        # effective forces spread over the whole input range, some beyond it
        s = replace(s, f_eff=rng.uniform(1.3 * lo, 1.3 * hi, s.x.shape) / 1.5)
        with K.use("numba"):
            a = controlled_stepper(fused)(model, s, 0.01)
        with K.use("numpy"):
            b = controlled_stepper(plain)(model, s, 0.01)
        _compare_states(a, b)
    # and a run of the paper's step, fused against unfused, from rest
    a = b = initial_state(model)
    for _ in range(80):
        with K.use("numba"):
            a = controlled_stepper(fused)(model, a, 0.01)
        with K.use("numpy"):
            b = controlled_stepper(plain)(model, b, 0.01)
    _compare_states(a, b, 1e-9)


def test_fused_curve_refuses_as_the_evaluator():
    from fuzzycloth.control import ControllerError, CurveController, controlled_stepper
    ev = _evaluator("paper.yaml")
    nodes, values, dead, no_fire = ev.curve("displacement")
    strict = CurveController(nodes, values, dead, no_fire, (-36.0, 36.0), out_of_range="error",
                             input_name="effective_force", name="strict")
    model = _flag_for_curve()
    s = initial_state(model)
    s = replace(s, f_eff=np.full(s.x.shape, 50.0))
    with K.use("numba"):
        with pytest.raises(ControllerError, match="outside its universe"):
            controlled_stepper(strict)(model, s, 0.01)
    s = replace(s, f_eff=np.full(s.x.shape, np.nan))
    with K.use("numba"):  # a NaN state is not stepped at all (plant.model.check_state), fused or not
        with pytest.raises(ValueError, match=r"state\.f_eff is not finite"):
            controlled_stepper(strict)(model, s, 0.01)


# -- implicit Euler: CG / BiCGSTAB against splu -------------------------------------------

@pytest.mark.parametrize("which", ["damped", "undamped"])
@pytest.mark.parametrize("dt", [0.002, 0.03])
def test_implicit_krylov_equals_splu(which, dt):
    model = MODELS[which]()
    for t, seed in ((0.0, 0), (0.01, 1)):
        s = _random_state(model, seed, t)
        fast, ref = _both(lambda: STEPPERS["implicit_euler"](model, s, dt))
        assert fast.solve.solver == ("bicgstab" if which == "damped" else "cg"), fast.solve
        assert ref.solve.solver == ref.solve.method == "splu"
        assert fast.solve.residual <= 10 * K.IMPLICIT_RTOL and fast.solve.iterations > 0
        # dv agrees to the solve's tolerance, relative to |dv| (condition number small here)
        _close(fast.dv, ref.dv, "dv", 1e-8 * max(1.0, float(np.abs(ref.dv).max())))
        _compare_states(fast, ref, 1e-8)
        pinned = model.pinned_mask(t)
        assert np.array_equal(fast.x[pinned], s.x[pinned]) and np.all(fast.dv[pinned] == 0)


def test_implicit_warm_start_is_used_and_cuts_iterations():
    model = build_cloth(16, 16, 0.1, 0.3, {"structural": 1800.0, "shear": 1800.0, "bend": 600.0},
                        pins=[0, 15], forces=[Gravity(), Drag(3.0), Wind((2.0, 0.0, 0.1))])
    s = initial_state(model)
    with K.use("numba"):
        for _ in range(10):
            s = STEPPERS["implicit_euler"](model, s, 0.01)
        warm = STEPPERS["implicit_euler"](model, s, 0.01)
        cold = STEPPERS["implicit_euler"](model, replace(s, dv=None), 0.01)
    with K.use("numpy"):
        ref = STEPPERS["implicit_euler"](model, s, 0.01)
    assert warm.solve.iterations < cold.solve.iterations, (warm.solve, cold.solve)
    _compare_states(warm, ref, 1e-8)
    _compare_states(cold, ref, 1e-8)


def test_implicit_with_unknown_force_term_uses_the_reference():
    model = _model(DAMPED, extra=True)
    with K.use("numba"):
        s = STEPPERS["implicit_euler"](model, _random_state(model, 0), 0.01)
    assert s.solve.solver == "splu"


# -- parallel = serial, bit for bit --------------------------------------------------------

@pytest.mark.parametrize("topology", ["grid", "torn"])
def test_parallel_kernels_equal_serial_bit_for_bit(monkeypatch, topology):
    model = build_cloth(40, 30, 0.1, 0.3, DAMPED, pins=[0, 29], forces=[Gravity(), Drag(1.0), Wind((1, 0, 0))])
    if topology == "torn":
        g = grid_graph(40, 30, DAMPED)
        g.remove_edge(31, 32)
        model = from_graph(g, model.rest_positions, 0.3, pins=model.pins, forces=model.forces, shape=(40, 30))
    assert (model.stencil is None) == (topology == "torn")
    s = _random_state(model, 4)
    from fuzzycloth.control import LinearController, controlled_stepper
    steps = {**{n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler")},
             "linear": controlled_stepper(LinearController(1e-4))}
    threads = K.threads()
    out = {}
    try:
        for label, par, nthreads in (("serial", 10**9, 1), ("parallel", 1, max(2, threads))):
            monkeypatch.setattr(K.switch, "PARALLEL_MIN_SPRINGS", par)
            K.set_threads(min(nthreads, K._nb.config.NUMBA_NUM_THREADS))
            with K.use("numba"):
                out[label] = {n: f(model, s, 0.001) for n, f in steps.items()}
                out[label]["force"] = total_force(model, s.x, s.v, 0.0)
    finally:
        K.set_threads(threads)
    for n in steps:
        for q in ("x", "v", "f_eff"):
            assert np.array_equal(getattr(out["serial"][n], q), getattr(out["parallel"][n], q)), (n, q)
    assert np.array_equal(out["serial"]["force"], out["parallel"]["force"])


# -- building ---------------------------------------------------------------------------

def test_build_cloth_equals_the_graph_route():
    for fam in (DAMPED, {"structural": 10.0}, {"shear": 3.0, "bend": 2.0}):
        for rows, cols in ((7, 6), (1, 5), (5, 1), (3, 3)):
            a = build_cloth(rows, cols, 0.1, 0.3, fam, pins=[0])
            x0 = a.rest_positions
            b = from_graph(grid_graph(rows, cols, fam), x0, 0.3, pins=[0], shape=(rows, cols))
            for f in ("spring_i", "spring_j", "rest_length", "stiffness", "spring_damping", "spring_family"):
                assert np.array_equal(getattr(a, f), getattr(b, f)), f
            assert a.family_names == b.family_names
            # the lazily built graph has the same springs
            assert sorted(map(tuple, map(sorted, a.graph.edges()))) == sorted(map(tuple, map(sorted, b.graph.edges())))


# -- selection --------------------------------------------------------------------------

def test_env_var_selects_the_numpy_reference(monkeypatch):
    monkeypatch.setenv(K.ENV, "numpy")
    assert K.backend() == "numpy"
    monkeypatch.setenv(K.ENV, "numba")
    assert K.backend() == "numba"
    monkeypatch.setenv(K.ENV, "fortran")
    with pytest.raises(ValueError, match="allowed values"):
        K.backend()


def test_runs_without_numba_on_the_numpy_path():
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "from fuzzycloth.plant import STEPPERS, build_cloth, initial_state, Gravity, kernels\n"
        "m = build_cloth(4, 3, 0.1, 0.3, {'structural': 180.0}, pins=[0], forces=[Gravity()])\n"
        "s = initial_state(m)\n"
        "for name in sorted(STEPPERS):\n"
        "    s = STEPPERS[name](m, s, 0.01)\n"
        "s = STEPPERS['symplectic_euler'](m, s, 0.01)\n"
        "print(kernels.HAVE_NUMBA, kernels.backend(), s.step, bool((s.v[1:, 1] < 0).all()))\n"
    )
    env = {**os.environ, "PYTHONPATH": ROOT}
    env.pop(K.ENV, None)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "numpy", "4", "True"]
    assert out.stderr.count("numba is not importable") == 1   # the note, once


@pytest.mark.parametrize("order", ["C", "F"])
def test_compiled_finiteness_scan_agrees_with_numpy(order):
    """plant.model.check_state's scan (kernels.all_finite): the compiled pass and numpy's reductions
    give the same answer for finite arrays (values whose sum overflows included), for one NaN, inf
    or -inf anywhere (first, last, inside, in each column), for non-contiguous views, and at the
    size where the compiled pass takes over."""
    rng = np.random.default_rng(31)
    for n in (K.FINITE_SCAN_MIN // 3 - 1, K.FINITE_SCAN_MIN // 3 + 1, 5000):
        a = np.array(rng.uniform(-1.0, 1.0, (n, 3)) * 1.7e308, order=order)
        cases = [a, a[::2], a[:, ::2], np.full((n, 3), 1e308, order=order)]
        for bad in (np.nan, np.inf, -np.inf):
            for at in ((0, 0), (n - 1, 2), (n // 2, 1), (int(rng.integers(n)), int(rng.integers(3)))):
                b = a.copy(order=order)
                b[at] = bad
                cases += [b, b[::2] if at[0] % 2 == 0 else b[1::2]]
        for c in cases:
            with K.use("numba"):
                got = K.all_finite(c)
            with K.use("numpy"):
                want = K.all_finite(c)
            assert got == want == bool(np.isfinite(c).all())
            assert K._count_nonfinite(c) == np.count_nonzero(~np.isfinite(c))


# -- the kernels' own view of a model: force terms by exact class, named step parameters ----------

@dataclass(frozen=True)
class _HeavierGravity(Gravity):
    """A subclass of a term the kernels know, with a force of its own: evaluated through .force."""

    def force(self, model, x, v, t):
        return 2.0 * Gravity.force(self, model, x, v, t)


def test_a_subclass_of_a_known_force_term_is_evaluated_by_its_own_force():
    """The kernels reduce Gravity, Drag and Wind (registered by plant.forces) by their exact class:
    a subclass goes with the terms they do not know, and the compiled force equals the reference."""
    m = _model(UNDAMPED)
    heavy = replace(m, forces=(_HeavierGravity((0.0, -9.81, 0.0)), Drag(1.5)))
    g, drag, winds, generic = K.static_terms(heavy)
    assert g.tolist() == [0.0, 0.0, 0.0] and drag == 1.5 and winds == () and generic == heavy.forces[:1]
    assert not K.known_terms_only(heavy) and K.known_terms_only(m)
    s = initial_state(heavy)
    x = s.x + 0.01 * np.sin(np.arange(s.x.size)).reshape(s.x.shape)
    with K.use("numba"):
        fast = total_force(heavy, x, s.v, 0.0)
    with K.use("numpy"):
        plain = total_force(heavy, x, s.v, 0.0)
    np.testing.assert_allclose(fast, plain, rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="must be one of gravity, drag, wind"):
        K.know(_HeavierGravity, "magnetism")


def test_step_parameters_are_read_back_by_their_names():
    """bundles.step_params writes each parameter at its own named index (none shared, all inside
    the array) and the kernels' reader (_step_scalars, compiled or not) returns them by name."""
    names = ("P_G", "P_WIND", "P_DRAG", "P_DT", "P_GAIN", "P_IN_SCALE", "P_OUT_SCALE", "P_U_LO", "P_U_HI",
             "P_CLIP_ERROR", "P_NO_FIRE", "P_SCAN")
    width = {"P_G": 3, "P_WIND": 3}
    slots = [getattr(K, n) + i for n in names for i in range(width.get(n, 1))]
    assert sorted(slots) == list(range(K.N_PARAMS))

    @dataclass
    class Curve:
        input_scale: float = 0.5
        output_scale: float = 2.0
        lo: float = -3.0
        hi: float = 4.0
        clip_error: bool = True
        no_fire: float = 7.0

    prm = K.step_params((1.0, 2.0, 3.0), 0.25, 0.01, (4.0, 5.0, 6.0), 1e-4, Curve())
    assert K.bundles._step_scalars(prm) == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.25, 0.01, 1e-4, 0.5, 2.0, -3.0, 4.0,
                                            True, 7.0)
    assert prm[K.P_SCAN] == 0.0
    none = K.step_params(np.zeros(3), 0.0, 1.0)
    assert none[K.P_WIND:K.P_WIND + 3].tolist() == [0.0, 0.0, 0.0]
    assert tuple(none[K.P_IN_SCALE:K.P_NO_FIRE + 1]) == K.NO_CURVE_PARAMS
