"""The stencil kernels (regular grid, uniform springs per offset) and the block advance.

* detection: a model is stepped as a stencil only when its own arrays say it is a full grid of
  the known offsets with one stiffness / damping / rest length per offset (no label trusted);
* every stencil path against the plain numpy reference to rounding (forces, the explicit steps,
  the controlled steps) on grids with pins, a release, damping, a gust, unequal masses, skewed
  axes and a force term the kernels do not know;
* advance(stepper, ...) equals n single steps bit for bit on the compiled kernels, through a pin
  release and a gust, stops at the first non-finite state, and raises a controller's refusal at
  the step a single step raises it;
* any number of threads gives the serial result bit for bit.
"""
import math
import os
import subprocess
import sys
from dataclasses import dataclass, replace

import networkx as nx
import numpy as np
import pytest

from fuzzycloth.plant import (STEPPERS, ClothState, Drag, FamilySpec, Gravity, Pin, Wind, build_cloth, from_graph,
                              grid_graph, initial_state, spring_forces, total_force)
from fuzzycloth.plant import kernels as K
from fuzzycloth.plant.steppers import advance

pytestmark = pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")

DAMPED = {"structural": FamilySpec(180.0, 0.7), "shear": FamilySpec(120.0, 0.3), "bend": FamilySpec(60.0, 0.1)}
UNDAMPED = {"structural": FamilySpec(180.0), "shear": FamilySpec(180.0), "bend": FamilySpec(60.0)}


@dataclass(frozen=True)
class Spin:
    """A force term the kernels do not know (evaluated through .force)."""
    w: float = 0.7

    def force(self, model, x, v, t):
        return self.w * np.cross(np.array([0.0, 0.0, 1.0]), x - x.mean(axis=0))


def _forces(extra=False):
    f = [Gravity((0.3, -9.81, 0.1)), Drag(2.5), Wind((2.0, 0.0, 0.1), 0.4, 3.0)]
    return f + [Spin()] if extra else f


def _grid(families=DAMPED, rows=7, cols=6, **kw):
    kw.setdefault("pins", [Pin(0), Pin(cols - 1, 0.004), Pin(17)])
    kw.setdefault("forces", _forces())
    return build_cloth(rows, cols, 0.1, 0.3, families, **kw)


# -- detection --------------------------------------------------------------------------

def test_full_grids_are_stencils_with_their_offsets():
    m = _grid()
    st = m.stencil
    assert st is not None and (st.rows, st.cols) == (7, 6)
    assert sorted(map(tuple, st.offsets.tolist())) == [(0, 1), (0, 2), (1, -1), (1, 0), (1, 1), (2, 0)]
    assert st.damped and st.mass == 0.3
    by = dict(zip(map(tuple, st.offsets.tolist()), st.stiffness))
    assert by[(0, 1)] == by[(1, 0)] == 180.0 and by[(1, 1)] == by[(1, -1)] == 120.0 and by[(2, 0)] == 60.0
    assert build_cloth(5, 1, 0.1, 0.3, {"structural": 1.0}).stencil is not None      # a chain
    assert build_cloth(4, 4, 0.1, 0.3, {"shear": 2.0}).stencil is not None


def _graph_model(g, rows, cols, **kw):
    x0 = np.array([[0.1 * (k // cols), -0.1 * (k % cols), 0.0] for k in range(rows * cols)])
    return from_graph(g, x0, 0.3, shape=(rows, cols), **kw)


def test_detection_reads_the_springs_not_their_labels():
    rows, cols = 6, 5
    g = grid_graph(rows, cols, UNDAMPED)
    assert _graph_model(g, rows, cols).stencil is not None
    relabelled = g.copy()
    for _, _, d in relabelled.edges(data=True):
        d["family"] = "structural"          # labels say nothing; the offsets decide
    assert _graph_model(relabelled, rows, cols).stencil is not None
    torn = g.copy()
    torn.remove_edge(7, 8)                  # one spring missing: not a full grid
    assert _graph_model(torn, rows, cols).stencil is None
    stiff = g.copy()
    stiff.edges[7, 8]["stiffness"] = 181.0  # one spring of an offset differs
    assert _graph_model(stiff, rows, cols).stencil is None
    wrapped = g.copy()
    wrapped.add_edge(4, 5, stiffness=180.0, family="structural")   # end of row 0 to start of row 1
    assert _graph_model(wrapped, rows, cols).stencil is None
    far = g.copy()
    far.add_edge(0, 3 * cols, stiffness=1.0)                       # an offset the stencil does not know
    assert _graph_model(far, rows, cols).stencil is None
    longer = g.copy()
    longer.edges[7, 8]["rest_length"] = 0.2                        # one rest length differs
    assert _graph_model(longer, rows, cols).stencil is None


def test_unequal_masses_are_read_per_node():
    m = build_cloth(7, 6, 0.1, 0.3 + 0.01 * np.arange(42), DAMPED, pins=[0], forces=_forces())
    assert m.stencil is not None and math.isnan(m.stencil.mass)
    s = _random_state(m, 0)
    for name in ("forward_euler", "symplectic_euler"):
        fast, ref = _both(lambda: STEPPERS[name](m, s, 0.002))
        _compare(fast, ref)


# -- against the reference ---------------------------------------------------------------

def _random_state(model, seed, t=0.0, order="C"):
    rng = np.random.default_rng(seed)
    x = model.rest_positions * 1.05 + 0.01 * rng.standard_normal(model.rest_positions.shape)
    v = rng.standard_normal(x.shape)
    f_eff = 3.0 * rng.standard_normal(x.shape)
    return ClothState(x=np.array(x, order=order), v=np.array(v, order=order), f_eff=np.array(f_eff, order=order),
                      t=t, step=3)


def _close(a, b, what, rtol=1e-12):
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / scale
    assert err <= rtol, f"{what}: max relative difference {err:.3g} > {rtol:g}"


def _compare(a, b, rtol=1e-12):
    for q in ("x", "v", "f_eff"):
        _close(getattr(a, q), getattr(b, q), q, rtol)
    assert a.t == b.t and a.step == b.step


def _both(fn):
    with K.use("numba"):
        fast = fn()
    with K.use("numpy"):
        ref = fn()
    return fast, ref


GRIDS = {
    "damped": lambda: _grid(DAMPED),
    "undamped": lambda: _grid(UNDAMPED),
    "damped+unknown_term": lambda: _grid(DAMPED, forces=_forces(extra=True)),
    "skewed axes, structural+shear": lambda: build_cloth(6, 7, 0.1, 0.3, {"structural": 50.0, "shear": (
        FamilySpec(20.0, 0.2))}, axis_i=(0.3, -1.0, 0.2), axis_j=(1.0, 0.1, 0.0), pins=[3], forces=_forces()),
    "one row": lambda: build_cloth(1, 9, 0.1, 0.3, DAMPED, pins=[0], forces=_forces()),
}


@pytest.mark.parametrize("which", sorted(GRIDS))
@pytest.mark.parametrize("order", ["C", "F"])
def test_stencil_forces_and_steps_equal_reference(which, order):
    from fuzzycloth.control import FunctionController, LinearController, controlled_stepper
    model = GRIDS[which]()
    assert model.stencil is not None
    steps = {**{n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler")},
             "linear": controlled_stepper(LinearController(1e-4 / 0.3)),
             "function": controlled_stepper(FunctionController(np.tanh, 0.2, 0.004, name="tanh"))}
    for t in (0.0, 0.004, 0.01):
        s = _random_state(model, 1, t, order)
        fast, ref = _both(lambda: spring_forces(model, s.x, s.v))
        _close(fast, ref, "spring_forces")
        fast, ref = _both(lambda: total_force(model, s.x, s.v, t))
        _close(fast, ref, "total_force")
        for name, step in steps.items():
            fast, ref = _both(lambda: step(model, s, 0.002))
            _compare(fast, ref)
            pinned = model.pinned_mask(t)
            assert np.array_equal(fast.x[pinned], s.x[pinned]) and np.all(fast.v[pinned] == 0), name


def test_stencil_state_is_column_major_and_a_row_major_one_steps_alike():
    model = _grid()
    s = initial_state(model)
    assert s.x.flags.f_contiguous and s.v.flags.f_contiguous and s.f_eff.flags.f_contiguous
    with K.use("numba"):
        a = STEPPERS["symplectic_euler"](model, s, 0.002)
        c = STEPPERS["symplectic_euler"](model, replace(s, x=np.ascontiguousarray(s.x),
                                                         v=np.ascontiguousarray(s.v)), 0.002)
    assert a.x.flags.f_contiguous
    assert np.array_equal(a.x, c.x) and np.array_equal(a.v, c.v)


# -- many steps per call -----------------------------------------------------------------

def _steppers():
    from fuzzycloth.control import LinearController, controlled_stepper
    out = {n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler", "implicit_euler")}
    out["linear"] = controlled_stepper(LinearController(1e-4 / 0.3))
    return out


def _curve_stepper(name="paper.yaml", **kw):
    import os
    from fuzzycloth.control import controlled_stepper, controller_from_evaluator
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
    ev = Evaluator(load_rules(os.path.join(root, "rules", name)))
    return controlled_stepper(controller_from_evaluator(ev, ev.input_names[0], ev.output_names[0], **kw)), ev


def _same(a, b):
    for q in ("x", "v", "f_eff"):
        assert np.array_equal(getattr(a, q), getattr(b, q), equal_nan=True), q
    assert a.t == b.t and a.step == b.step


def _singles(step, model, s, dt, n):
    for _ in range(n):
        s = step(model, s, dt)
    return s


@pytest.mark.parametrize("which", ["damped", "undamped", "damped+unknown_term"])
@pytest.mark.parametrize("name", ["forward_euler", "symplectic_euler", "implicit_euler", "linear", "curve"])
def test_advance_equals_single_steps(which, name):
    model = GRIDS[which]()
    step = _curve_stepper()[0] if name == "curve" else _steppers()[name]
    n = 23 if name == "implicit_euler" else 61                  # through the release at t = 0.004
    dt = 2.0 ** -12 if name != "curve" else 1e-3
    s0 = _random_state(model, 2)
    s0 = replace(s0, v=0.1 * s0.v, f_eff=0.1 * s0.f_eff)
    with K.use("numba"):
        a = advance(step, model, s0, dt, n)
        b = _singles(step, model, s0, dt, n)
        _same(a, b)
        for k in (0, 1, 2):
            _same(advance(step, model, s0, dt, k), _singles(step, model, s0, dt, k))
    with K.use("numpy"):
        c = advance(step, model, s0, dt, n)
    _compare(a, c, 1e-9)


def test_advance_spans_a_run_and_blocks_compose():
    step, _ = _curve_stepper()
    model = build_cloth(18, 16, 1.0, 0.3, UNDAMPED, pins=[0, Pin(15, 0.35)], axis_i=(1, 0, 0), axis_j=(0, -1, 0),
                        forces=[Gravity(), Drag(3.0), Wind((2.0, 0.0, 0.1), 0.5, 1.0)])
    s0 = initial_state(model)
    with K.use("numba"):
        whole = advance(step, model, s0, 0.01, 100)
        parts = advance(step, model, advance(step, model, s0, 0.01, 37), 0.01, 63)
        single = _singles(step, model, s0, 0.01, 100)
    _same(whole, single)
    _same(parts, single)


def test_advance_stops_at_the_first_non_finite_state():
    model = build_cloth(6, 5, 0.1, 0.3, UNDAMPED, pins=[0], forces=[Gravity()])
    step = STEPPERS["forward_euler"]
    s0 = _random_state(model, 3)
    with K.use("numba"):
        out = advance(step, model, s0, 0.05, 10_000)          # forward Euler blows up at this step
        assert 0 < out.step - s0.step < 10_000
        assert not (np.isfinite(out.x).all() and np.isfinite(out.v).all())
        _same(out, _singles(step, model, s0, 0.05, out.step - s0.step))
        with pytest.raises(ValueError, match="not finite"):
            step(model, out, 0.05)


def test_advance_raises_a_refusal_at_the_step_a_single_step_does():
    from fuzzycloth.control import ControllerError, CurveController, controlled_stepper
    _, ev = _curve_stepper()
    nodes, values, dead, no_fire = ev.curve("displacement")
    strict = controlled_stepper(CurveController(nodes, values, dead, no_fire, (-36.0, 36.0), out_of_range="error",
                                                input_name="effective_force", name="strict"))
    model = build_cloth(9, 8, 1.0, 0.3, UNDAMPED, pins=[0, 7], forces=[Gravity(), Wind((6.0, 0.0, 0.0))])
    s0 = initial_state(model)
    with K.use("numba"):
        s, k = s0, 0
        with pytest.raises(ControllerError):
            while k < 500:
                s = strict(model, s, 0.01)
                k += 1
        assert k > 2, "the refusal should come some steps into the run"
        _same(advance(strict, model, s0, 0.01, k), s)
        with pytest.raises(ControllerError, match="outside its universe"):
            advance(strict, model, s0, 0.01, k + 1)


def test_advance_checks_its_arguments():
    model = _grid()
    s0 = initial_state(model)
    step = STEPPERS["symplectic_euler"]
    with pytest.raises(ValueError, match="n must be"):
        advance(step, model, s0, 0.01, -1)
    with pytest.raises(ValueError, match="dt must be"):
        advance(step, model, s0, -0.01, 3)
    with pytest.raises(ValueError, match=r"state\.x is not finite"):
        advance(step, model, replace(s0, x=np.full(s0.x.shape, np.nan)), 0.01, 3)


@pytest.mark.parametrize("threads", [1, 2])
def test_the_kernels_scan_refuses_a_non_finite_state_as_check_state(monkeypatch, threads):
    """On a stencil model the steppers leave the NaN / inf scan of check_state to the kernel, which
    counts them in the step's own pass: every stepper that takes that path, one call or a block,
    one thread or two (each band counts its own rows), refuses a NaN, inf or -inf in x, v or
    f_eff, at a free node, a pinned node (whose v the explicit steps do not read) or the last
    node, with check_state's message, as the numpy path does; nothing finite is refused."""
    from fuzzycloth.control import CurveController, FunctionController, LinearController, controlled_stepper
    _, ev = _curve_stepper()
    nodes, values, dead, no_fire = ev.curve("displacement")
    steppers = {"forward_euler": STEPPERS["forward_euler"], "symplectic_euler": STEPPERS["symplectic_euler"],
                "linear": controlled_stepper(LinearController(1e-4)),
                "function (acts in Python)": controlled_stepper(FunctionController(np.tanh, 0.2, 0.004, name="tanh")),
                "curve": controlled_stepper(CurveController(nodes, values, dead, no_fire, (-36.0, 36.0)))}
    monkeypatch.setattr(K.switch, "PARALLEL_MIN_SPRINGS", 1)
    K.set_threads(threads)
    # the damped grid with drag, and one with neither damping nor drag, where a free node's v
    # reaches the step's outputs only as 0 * v (the kernels count x and v in the outputs, and look at
    # the whole input only when a step makes a non-finite value: see kernels._stencil_block)
    models = (_grid(rows=12, cols=9), _grid(UNDAMPED, rows=12, cols=9, forces=[Gravity((0.0, -9.81, 0.0))]))
    try:
        for model in models:
            assert model.stencil is not None
            s0 = _random_state(model, 8)
            pin = int(np.flatnonzero(model.pinned_mask(s0.t))[0])
            last = model.n_nodes - 1
            for name, step in steppers.items():
                with K.use("numba"):
                    step(model, s0, 0.001)                      # a finite state is stepped
                    advance(step, model, s0, 0.001, 3)
                free = 30
                assert not model.pinned_mask(s0.t)[[free, 40, last]].any()
                for q, node, a, bad in (("x", 17, 1, np.nan), ("v", pin, 0, np.inf), ("f_eff", last, 2, -np.inf),
                                        ("x", pin, 2, np.inf), ("v", 40, 1, np.nan), ("f_eff", 0, 0, np.nan),
                                        ("x", free, 0, np.nan), ("x", free, 1, -np.inf), ("v", free, 2, np.inf)):
                    arr = getattr(s0, q).copy()
                    arr[node, a] = bad
                    s = replace(s0, **{q: arr})
                    with K.use("numpy"):
                        with pytest.raises(ValueError) as want:
                            step(model, s, 0.001)
                    assert f"state.{q} is not finite at node {node} " in str(want.value)
                    for call in (lambda: step(model, s, 0.001), lambda: advance(step, model, s, 0.001, 4)):
                        with K.use("numba"):
                            with pytest.raises(ValueError) as got:
                                call()
                        assert str(got.value) == str(want.value), (name, q, node)
    finally:
        K.set_threads(1)


# -- threads ---------------------------------------------------------------------------

def test_threads_give_the_serial_result_bit_for_bit(monkeypatch):
    step, _ = _curve_stepper()
    model = build_cloth(41, 30, 0.1, 0.3, DAMPED, pins=[0, Pin(29, 0.003)], forces=_forces())
    s = _random_state(model, 4)
    s = replace(s, f_eff=0.1 * s.f_eff)
    steps = {n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler")}
    steps["curve"] = step
    threads = K.threads()
    out = {}
    try:
        for label, par, nthreads in (("serial", 10**9, 1), ("parallel", 1, K._nb.config.NUMBA_NUM_THREADS)):
            monkeypatch.setattr(K.switch, "PARALLEL_MIN_SPRINGS", par)
            K.set_threads(nthreads)
            with K.use("numba"):
                out[label] = {n: advance(f, model, s, 0.001, 7) for n, f in steps.items()}
                out[label]["one"] = steps["symplectic_euler"](model, s, 0.001)
                out[label]["force"] = total_force(model, s.x, s.v, 0.0)
    finally:
        K.set_threads(threads)
    for n in (*steps, "one"):
        for q in ("x", "v", "f_eff"):
            assert np.array_equal(getattr(out["serial"][n], q), getattr(out["parallel"][n], q)), (n, q)
    assert np.array_equal(out["serial"]["force"], out["parallel"]["force"])
    # the bands split the rows: with 41 rows and 2+ threads no band is the whole grid
    assert len(K._bands(model, 2)) == 3


@pytest.mark.parametrize("bands", [3, 7, 9])
@pytest.mark.parametrize("families", ["damped", "structural+shear"])
def test_any_banding_gives_the_one_band_result_bit_for_bit(monkeypatch, bands, families):
    """Bands down to one row each (7 rows in 7 bands; 9 asks for more bands than rows): each band
    replays the two rows above it into its own spring-force ring, so every node's forces are
    summed in the same order as by one band, with or without the bend offsets (missing offsets
    leave their ring slots zero)."""
    fam = DAMPED if families == "damped" else {"structural": FamilySpec(50.0, 0.4), "shear": FamilySpec(20.0, 0.2)}
    model = build_cloth(7, 6, 0.1, 0.3, fam, pins=[0, Pin(5, 0.003)], forces=_forces())
    step, _ = _curve_stepper()
    s = _random_state(model, 11)
    s = replace(s, f_eff=0.1 * s.f_eff)
    steps = {n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler")}
    steps["curve"] = step
    out = {}
    with K.use("numba"):
        for nb in (1, bands):
            monkeypatch.setattr(K.stencil, "_stencil_threads", lambda m, nb=nb: nb)
            out[nb] = {n: advance(f, model, s, 0.001, 5) for n, f in steps.items()}
            out[nb]["force"] = total_force(model, s.x, s.v, 0.0)
    assert len(K._bands(model, bands)) - 1 == min(bands, 7)
    for n in steps:
        for q in ("x", "v", "f_eff"):
            assert np.array_equal(getattr(out[1][n], q), getattr(out[bands][n], q)), (n, q)
    assert np.array_equal(out[1]["force"], out[bands]["force"])
    # and the one-band result is the numpy reference's
    with K.use("numpy"):
        ref = advance(STEPPERS["symplectic_euler"], model, s, 0.001, 5)
    np.testing.assert_allclose(out[1]["symplectic_euler"].x, ref.x, rtol=0, atol=1e-12)


SHAPES = {   # (rows, cols, families): small grids the serial sweep steps whole, with rows of every length
    "7x6 damped": (7, 6, DAMPED), "18x16 undamped": (18, 16, UNDAMPED), "one row": (1, 9, DAMPED),
    "two columns": (6, 2, DAMPED), "one column": (5, 1, DAMPED), "2x2": (2, 2, UNDAMPED),
    "structural+shear": (9, 5, {"structural": FamilySpec(50.0, 0.4), "shear": FamilySpec(20.0, 0.2)}),
}


@pytest.mark.parametrize("which", sorted(SHAPES))
def test_the_whole_grid_pass_and_row_chunks_give_the_row_by_row_result_bit_for_bit(monkeypatch, which):
    """A small grid in one band has its spring forces computed for the whole grid at once
    (stencil_rows._grid_forces: one call per offset, the pairs that wrap from a row's end to the
    next row's start zeroed), and a larger one gathers chunks of rows before integrating them: each
    gives the row-by-row pass's state bit for bit (single steps, blocks, every mode, pins, a pin
    release, damping, a gust), and the row-by-row pass the numpy reference's to rounding."""
    from fuzzycloth.plant.kernels import stencil_rows as SR
    rows, cols, fam = SHAPES[which]
    pins = [0] if rows * cols < 4 else [Pin(0), Pin(cols * rows - 1, 0.004)]
    step, _ = _curve_stepper()
    out = {}
    for label, whole, chunk in (("row by row", 0, 1), ("chunks", 0, SR.STENCIL_CHUNK), ("whole", 10**9, 1)):
        monkeypatch.setattr(SR, "STENCIL_CHUNK", chunk)
        monkeypatch.setattr(K.stencil, "STENCIL_WHOLE_NODES", whole)
        model = build_cloth(rows, cols, 0.1, 0.3, fam, pins=pins, forces=_forces())   # fresh buffers per label
        assert model.stencil is not None
        monkeypatch.setattr(K.stencil, "_stencil_threads", lambda m: 1)
        s = _random_state(model, 5)
        s = replace(s, f_eff=0.1 * s.f_eff)
        steps = {n: STEPPERS[n] for n in ("forward_euler", "symplectic_euler")}
        steps["curve"] = step
        with K.use("numba"):
            res = {n: advance(f, model, s, 0.001, 6) for n, f in steps.items()}
            res["one"] = steps["symplectic_euler"](model, s, 0.001)
            res["force"] = total_force(model, s.x, s.v, 0.0)
        flat = K._stencil_setup(model)[1][3]
        assert (flat.shape[-1] > 0) == (label == "whole")
        out[label] = res
    for label in ("chunks", "whole"):
        for n in ("forward_euler", "symplectic_euler", "curve", "one"):
            _same(out[label][n], out["row by row"][n])
        assert np.array_equal(out[label]["force"], out["row by row"]["force"])
    with K.use("numpy"):
        ref = advance(STEPPERS["symplectic_euler"], model, s, 0.001, 6)
    np.testing.assert_allclose(out["whole"]["symplectic_euler"].x, ref.x, rtol=0, atol=1e-12)


def test_bands_cover_the_rows():
    model = _grid(rows=7)
    for t in (1, 2, 3, 7, 16):
        b = K._bands(model, t)
        assert b[0] == 0 and b[-1] == 7 and np.all(np.diff(b) >= 1)


def test_spring_lengths_equal_reference():
    from fuzzycloth.plant import spring_lengths
    for model in (GRIDS["damped"](), GRIDS["skewed axes, structural+shear"]()):
        s = _random_state(model, 5, order="F")
        fast, ref = _both(lambda: spring_lengths(model, s.x))
        assert fast.shape == (model.n_springs,)
        _close(fast, ref, "spring_lengths", 1e-15)


# -- the sweep's serial / parallel twins, made by a factory -------------------------------------

def test_the_factory_made_sweeps_load_from_numbas_cache_in_a_new_process():
    """stencil._make_sweep's two functions (closures) are loaded from numba's on-disk cache by a
    new process, as module-level functions are: the second of two runs compiles neither."""
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
    code = (
        "import numpy as np\n"
        "from fuzzycloth.plant import FamilySpec, Gravity, build_cloth, initial_state, kernels as K\n"
        "from fuzzycloth.plant.kernels import stencil as S\n"
        "m = build_cloth(5, 4, 0.1, 0.3, {'structural': FamilySpec(180.0)}, pins=[0], forces=[Gravity()])\n"
        "x = K._f(initial_state(m).x); v = np.zeros((m.n_nodes, 3), order='F'); out = np.empty_like(v)\n"
        "prm = K.step_params(np.array([0.0, -9.81, 0.0]), 0.0, 1.0, np.zeros(3))\n"
        "_, work = S._stencil_setup(m)\n"
        "for fn in (S._stencil_sweep_serial, S._stencil_sweep_parallel):\n"
        "    fn(K.STENCIL_GATHER, (x, v, K._EMPTY_F), (K._EMPTY_F, K._EMPTY_F, out), True, True, S._grid(m),\n"
        "       K._pin_flags(m, K._NO_PINS), K._EMPTY, prm, K.NO_CURVE, work)\n"
        "    print(sum(fn.stats.cache_hits.values()), sum(fn.stats.cache_misses.values()))\n"
    )
    env = {**os.environ, "PYTHONPATH": root}
    runs = [subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, env=env)
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    assert runs[1].stdout.split() == ["1", "0", "1", "0"], runs[1].stdout
