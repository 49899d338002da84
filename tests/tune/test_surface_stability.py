"""The small-signal check of two-input designs: the linearised controlled step (own force and
neighbours' force, or own force and velocity) against finite differences of the plain step, its
measured spectral radius against the flip bound the check reports, and the cases with a known
answer (a second input that is ignored gives the one-input bound; the Laplacian smoothing's
0.725 on the loaded flag)."""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
DT = 0.03
SMALL = ("cloth.grid=[6, 6]", "pins=[{node: [0, 0]}, {node: [0, 5]}]")


def _built(*sets):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    sc = load_scene(FLAG, ["reference.method=none", "outputs.plots=[]", "probes.nodes=[]",
                           f"stepper.dt={DT}", *sets])
    return sc, build(sc)


@pytest.fixture(scope="module")
def small():
    return _built(*SMALL)


class Linear:
    """A plain two-input linear controller: dx = sum_k slope_k * observation_k."""
    name = "linear2"

    def __init__(self, slopes):
        self.slopes = slopes
        self.observes = tuple(slopes)

    def act(self, obs, dt):
        return sum(s * obs[k] for k, s in self.slopes.items())


def _flat(model, st, free):
    return np.concatenate([st.x.ravel()[free], st.v.ravel()[free], st.f_eff.ravel()[free]])


def _slopes(model, own, second=None, value=0.0):
    g = DT ** 2 / float(np.mean(model.mass))
    out = {"effective_force": own * g}
    if second == "velocity":
        out["velocity"] = value * DT
    elif second:
        out[second] = value * g
    return out


@pytest.mark.parametrize("second,value", [("neighbour_force", 0.3), ("force_laplacian", 0.04), ("velocity", -0.2)])
def test_the_step_matrix_is_the_plain_steps_jacobian(small, second, value):
    from fuzzycloth.control.stepper import controlled_step_plain
    from fuzzycloth.plant import ClothState
    from fuzzycloth.tune.stability import step_matrix
    sc, built = small
    model = built.model
    slopes = _slopes(model, 0.5, second, value)
    x0 = np.asarray(model.rest_positions, dtype=float)
    free = np.flatnonzero(np.repeat(~model.pinned_mask(0.0), 3))
    n = free.size
    jac = step_matrix(model, x0, DT, slopes).toarray()
    ctl = Linear(slopes)
    z0 = ClothState(x=x0.copy(), v=np.zeros_like(x0), f_eff=np.zeros_like(x0), t=0.0, step=0)
    eps = 1e-6
    fd = np.zeros((3 * n, 3 * n))
    for col in range(3 * n):
        block, k = divmod(col, n)
        states = []
        for sign in (1, -1):
            arrs = [z0.x.copy(), z0.v.copy(), z0.f_eff.copy()]
            arrs[block].ravel()[free[k]] += sign * eps
            states.append(_flat(model, controlled_step_plain(
                ctl, model, ClothState(x=arrs[0], v=arrs[1], f_eff=arrs[2], t=0.0, step=0), DT), free))
        fd[:, col] = (states[0] - states[1]) / (2 * eps)
    assert np.max(np.abs(jac - fd)) <= 1e-6 * max(1.0, np.max(np.abs(fd)))


def test_a_design_that_ignores_its_second_input_has_the_one_input_bound(small):
    from fuzzycloth.plant import diagnostics as diag
    from fuzzycloth.plant.forces import Drag
    from fuzzycloth.tune.stability import flip_bound, max_stable_ratio
    sc, built = small
    model = built.model
    x0 = np.asarray(model.rest_positions, dtype=float)
    omega = diag.omega_max(model, x0, 0.0)
    m = float(np.mean(model.mass))
    c = float(sum(d.c for d in model.force_terms(Drag)))
    want = max_stable_ratio(omega, c / (2 * m * omega), DT)
    for second in ("neighbour_force", "velocity"):
        assert flip_bound(model, x0, DT, _slopes(model, 1.0, second, 0.0)) == pytest.approx(want, rel=1e-6)


@pytest.mark.parametrize("own,second,value", [(1.0, None, 0.0), (1.0, "force_laplacian", 0.04),
                                              (0.84, "neighbour_force", 0.16), (1.0, "velocity", -0.2),
                                              (1.0, "velocity", 0.02)])
def test_the_flip_bound_is_where_the_measured_spectral_radius_passes_one(small, own, second, value):
    """The dense spectral radius of the linearised step: at most 1 just below the bound, above 1
    just above it."""
    from fuzzycloth.tune.stability import flip_bound, spectral_radius, step_matrix
    sc, built = small
    model = built.model
    x0 = np.asarray(model.rest_positions, dtype=float)
    base = _slopes(model, own, second, value)
    s = flip_bound(model, x0, DT, base)
    assert 0.05 < s < 10
    scaled = lambda f: {k: f * v for k, v in base.items()}   # noqa: E731
    assert spectral_radius(step_matrix(model, x0, DT, scaled(0.99 * s))) <= 1.0 + 1e-9
    assert spectral_radius(step_matrix(model, x0, DT, scaled(1.01 * s))) > 1.0 + 1e-6


def test_the_neighbour_force_surface_reads_as_its_plane(small):
    """rules/neighbour_force.yaml is the plane 0.59 p + 0.11 q (both inputs in force scales): the
    partial slopes at the operating point stand in that ratio."""
    from fuzzycloth.tune.stability import check
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    sc = load_scene(FLAG, ["reference.method=none", "outputs.plots=[]", "probes.nodes=[]", f"stepper.dt={DT}",
                           *SMALL, "stepper.method=fuzzy",
                           f"stepper.controller.rules={ROOT / 'rules' / 'neighbour_force.yaml'}"])
    c = check(sc, build(sc), loaded=False)
    sl = c["slopes"]
    assert set(sl) == {"effective_force", "neighbour_force"}
    assert sl["effective_force"] / sl["neighbour_force"] == pytest.approx(0.59 / 0.11, rel=0.03)
    assert c["r_max_rest"] == pytest.approx(c["factor_rest"] * sl["effective_force"])
    assert c["stable_at_rest"] == (c["factor_rest"] >= 1.0) and c["stable_loaded"] is None


def test_the_laplacian_smoothing_bound_on_the_loaded_flag():
    """The independent check's figures on the flag at dt 0.03, loaded: a one-input curve is stable
    up to r = 0.614 (reproduced); dx = r dt^2/m (p + 0.04 L p) up to r = 0.738 here, where the
    check quotes 0.725: the quoted figure is stable here and lies within 0.025 below the bound
    (its scan's resolution is not stated)."""
    from fuzzycloth.scene.statics import static_equilibrium
    from fuzzycloth.tune.stability import flip_bound
    sc, built = _built()
    x = static_equilibrium(sc, built)[0]
    model = built.model
    assert flip_bound(model, x, DT, _slopes(model, 1.0)) == pytest.approx(0.614, abs=0.001)
    lap = flip_bound(model, x, DT, _slopes(model, 1.0, "force_laplacian", 0.04))
    assert lap == pytest.approx(0.738, abs=0.001) and 0.725 < lap < 0.725 + 0.025


def test_rules_show_scene_checks_a_two_input_design():
    """`rules show --scene` gives a two-input design's slopes and the factor its linearised step
    allows, at rest and loaded (it used to refuse: 'reads the curve of a one-input rule file')."""
    import json
    import os
    import subprocess
    import sys
    small = ["--set", "cloth.grid=[6, 6]", "--set", "probes.nodes=[]", "--set", "stepper.dt=0.03"]
    run = lambda *extra: subprocess.run(  # noqa: E731
        [sys.executable, "-m", "fuzzycloth", "rules", "show", "neighbour_force", "--scene", "hanging_cloth", *small,
         "--quiet", *extra], cwd=ROOT, capture_output=True, text=True, timeout=600,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    r = run()
    assert r.returncode == 0, r.stderr
    assert "small-signal slopes at the operating point (every input 0): effective_force " in r.stdout
    assert "at the loaded equilibrium (ω_max = " in r.stdout and "its linearised step stays stable up to " in r.stdout
    r = run("--json")
    assert r.returncode == 0, r.stderr
    st = json.loads(r.stdout)["stability"]
    assert set(st["slopes"]) == {"effective_force", "neighbour_force"}
    assert st["factor_loaded"] <= st["factor_rest"] and st["stable_at_rest"] == (st["factor_rest"] >= 1.0)
