"""Controllers that observe more than the node's own effective force.

* The observations (control.observations) against a hand loop over each node's grid
  neighbours, and a uniformly stretched grid's strain.
* The contract checker accepts a two-input grid controller and catches one that breaks the
  rules across its observations.
* The compiled two-input step (control.grid_step) against the plain numpy step, for every
  observation, with pins, wind and drag; a refusal by the compiled pass raises the
  controller's own message.
* Physics sanity: a two-input rule file whose second input has no weight (its one term is 1
  everywhere) moves the flag as the one-input file does.
* Rule files bind their inputs with `observe`, a bad value is refused at its line, and a
  scene runs a two-input file through the real command line.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.control import (ContractViolation, ControllerError, GridController, check_controller,
                                controlled_stepper)
from fuzzycloth.control.observations import OBSERVATIONS, observe
from fuzzycloth.plant import Drag, FamilySpec, Gravity, Pin, Wind, build_cloth, initial_state
from fuzzycloth.plant import kernels

ROOT = Path(__file__).resolve().parents[2]


def _cloth(rows=5, cols=4):
    return build_cloth(rows, cols, 0.1, 0.3, {"structural": FamilySpec(180.0, 0.5), "shear": FamilySpec(60.0)},
                       pins=[Pin(0), Pin(cols - 1)], forces=[Gravity((0, -9.81, 0)), Drag(0.2),
                                                            Wind((1.5, 0.0, 0.4), 0.3, 1.0)])


def _by_hand(model, x, v, f):
    """The observations by a loop over each node's up/down/left/right neighbours."""
    rows, cols = model.shape
    out = {k: np.zeros((rows * cols, 3)) for k in OBSERVATIONS}
    for i in range(rows):
        for j in range(cols):
            n = i * cols + j
            nb = [a * cols + b for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1))
                  if 0 <= a < rows and 0 <= b < cols]
            out["effective_force"][n] = f[n]
            out["velocity"][n] = v[n]
            out["neighbour_force"][n] = np.mean([f[k] for k in nb], axis=0)
            out["force_laplacian"][n] = np.sum([f[k] - f[n] for k in nb], axis=0)
            rest = [np.linalg.norm(model.rest_positions[k] - model.rest_positions[n]) for k in nb]
            out["strain"][n] = np.mean([np.linalg.norm(x[k] - x[n]) / r - 1 for k, r in zip(nb, rest)])
    return out


def test_observations_match_a_loop_over_the_grid_neighbours():
    model = _cloth()
    rng = np.random.default_rng(1)
    x = model.rest_positions + rng.normal(0, 0.01, (model.n_nodes, 3))
    v, f = rng.normal(size=(2, model.n_nodes, 3))
    got = observe(list(OBSERVATIONS), model, x, v, f)
    want = _by_hand(model, x, v, f)
    for k in OBSERVATIONS:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-12, atol=1e-12, err_msg=k)


def test_strain_of_a_uniformly_stretched_grid_is_the_stretch():
    model = _cloth()
    x = 1.25 * model.rest_positions
    got = observe(["strain", "force_laplacian"], model, x, np.zeros_like(x), np.ones_like(x))
    np.testing.assert_allclose(got["strain"], 0.25, rtol=1e-12)
    np.testing.assert_allclose(got["force_laplacian"], 0.0, atol=1e-12)   # a uniform force has none


def _table(observes, scales=(1.0, 1.0), out_of_range=("clip", "clip"), output_scale=1e-4, seed=3):
    rng = np.random.default_rng(seed)
    xs = np.sort(np.r_[-3.0, 3.0, rng.uniform(-3, 3, 9)])
    ys = np.sort(np.r_[-2.0, 2.0, rng.uniform(-2, 2, 7)])
    values = rng.normal(size=(len(xs), len(ys))) + xs[:, None]    # increasing in the first input, on average
    return GridController(xs, ys, values, tuple(observes), ((-3.0, 3.0), (-2.0, 2.0)), scales, output_scale,
                          out_of_range, ("a", "b"), "table")


def test_grid_controller_meets_the_contract():
    check_controller(_table(("effective_force", "neighbour_force")), scale=2.0)
    check_controller(_table(("velocity", "strain")), scale={"velocity": 1.0, "strain": 0.1})


class _MixesObservations:
    """Acts on the permutation of one observation only: not the same rule for every node."""
    observes = ("effective_force", "velocity")
    name = "mixer"

    def act(self, observation, dt):
        return observation["effective_force"] + observation["velocity"][::-1]


class _UnknownObservation:
    observes = ("effective_force", "acceleration")
    name = "unknown"

    def act(self, observation, dt):
        return np.array(observation["effective_force"], dtype=float)


@pytest.mark.parametrize("controller, reason", [(_MixesObservations(), "same rule"),
                                                (_UnknownObservation(), "expected distinct names")])
def test_contract_catches_controllers_of_several_observations(controller, reason):
    with pytest.raises(ContractViolation, match=reason):
        check_controller(controller)


PAIRS = [("effective_force", "neighbour_force"), ("effective_force", "force_laplacian"),
         ("neighbour_force", "velocity"), ("strain", "effective_force")]


@pytest.mark.parametrize("observes", PAIRS, ids="-".join)
def test_compiled_two_input_step_matches_the_numpy_step(observes):
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    model = _cloth()
    scales = tuple(10.0 if o == "strain" else (0.5 if o == "velocity" else 1.0) for o in observes)
    ctl = _table(observes, scales)
    step = controlled_stepper(ctl)
    dt = 0.01
    fast = slow = initial_state(model, dt)
    for _ in range(40):
        with kernels.use("numba"):
            fast = step(model, fast, dt)
        with kernels.use("numpy"):
            slow = step(model, slow, dt)
        # (the compiled force pass adds in another order than numpy: agreement to rounding)
        np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-11)
        np.testing.assert_allclose(fast.v, slow.v, rtol=0, atol=1e-8)
        np.testing.assert_allclose(fast.f_eff, slow.f_eff, rtol=1e-10, atol=1e-10)
    assert np.abs(fast.x - model.rest_positions).max() > 1e-3      # the cloth moved
    pinned = model.pinned_mask(0.0)
    assert np.array_equal(fast.x[pinned], model.rest_positions[pinned])


def test_compiled_step_refusal_raises_the_controllers_message():
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    model = _cloth()
    ctl = _table(("effective_force", "neighbour_force"), scales=(1e3, 1.0), out_of_range=("error", "clip"))
    with kernels.use("numba"), pytest.raises(ControllerError, match="input 'a' = .* is outside its universe"):
        controlled_stepper(ctl)(model, initial_state(model, 0.01), 0.01)


# --- rule files and scenes ----------------------------------------------------------------
ONE_INPUT = """\
format: fuzzycloth/rules
version: 1
name: {name}
operators: {{and: product, or: max}}
inputs:
  effective_force:
    unit: force_scale
    universe: [-6, 6]
    points: 241
    terms:
      N: {{shape: trimf, params: [-12, -6, 0]}}
      Z: {{shape: trimf, params: [-6, 0, 6]}}
      P: {{shape: trimf, params: [0, 6, 12]}}
{second}outputs:
  displacement:
    unit: dt2_over_m
    universe: [-4, 4]
    points: 161
    terms:
      N: {{shape: trapmf, params: [-3.35, -3.3, -2.7, -2.65]}}
      Z: {{shape: trapmf, params: [-0.35, -0.3, 0.3, 0.35]}}
      P: {{shape: trapmf, params: [2.65, 2.7, 3.3, 3.35]}}
rules:
{rules}"""
SECOND = """\
  neighbour_force:
    unit: force_scale
    observe: neighbour_force
    universe: [-6, 6]
    points: 241
    terms:
      ANY: {shape: trapmf, params: [-7, -6, 6, 7]}
"""


def _rule_files(folder: Path):
    one = folder / "one.yaml"
    two = folder / "two.yaml"
    one.write_text(ONE_INPUT.format(name="one", second="", rules="".join(
        f"- if effective_force is {t} then displacement is {t}\n" for t in "NZP")))
    two.write_text(ONE_INPUT.format(name="two", second=SECOND, rules="".join(
        f"- if effective_force is {t} and neighbour_force is ANY then displacement is {t}\n" for t in "NZP"))
        .replace("  effective_force:\n    unit: force_scale\n",
                 "  effective_force:\n    unit: force_scale\n    observe: effective_force\n"))
    return one, two


def _flag(rules: Path, steps: int):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    return build(load_scene(ROOT / "configs" / "paper_flag.yaml",
                            ["outputs.cloth_times=null", "stepper.dt=0.03", f"stepper.steps={steps}",
                             "stepper.duration=null", "reference.method=none",
                             f"stepper.controller.rules={rules}"]))


def test_neighbour_input_of_no_weight_reproduces_the_one_input_run(tmp_path):
    from fuzzycloth.control.controllers import claimed_deviation
    from fuzzycloth.fuzzy.evaluator import Evaluator
    one, two = _rule_files(tmp_path)
    a, b = _flag(one, 60), _flag(two, 60)
    assert type(b.controller) is GridController and b.controller.observes == ("effective_force", "neighbour_force")
    # both tables stand for the same curve, each within its claimed bound of skfuzzy
    bound = claimed_deviation(Evaluator(a.rules), a.controller)[0] + \
        Evaluator(b.rules, path="grid").deviation.bound["displacement"]
    step_bound = bound * a.controller.output_scale
    assert b.calibration["ratio"] == pytest.approx(a.calibration["ratio"], rel=1e-3)
    sa, sb = a.state, b.state
    for _ in range(60):
        na, nb = a.stepper(a.model, sa, 0.03), b.stepper(b.model, sa, 0.03)   # from the same state
        assert np.abs(nb.x - na.x).max() <= step_bound * (1 + 1e-9) + 1e-15
        sa, sb = na, b.stepper(b.model, sb, 0.03)
    moved = np.abs(sa.x - a.state.x).max()
    assert moved > 0.1
    # and the two runs stay together (a neighbour weight, or another scale, would part them at once)
    assert np.abs(sb.x - sa.x).max() < 1e-3 * moved


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_bad_observation_name_is_refused_at_its_line(tmp_path):
    _, two = _rule_files(tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text(two.read_text().replace("observe: neighbour_force", "observe: neighbour_forces"))
    line = bad.read_text().splitlines().index("    observe: neighbour_forces") + 1
    proc = _cli("run", "paper_flag", "-o", tmp_path / "out", "--quiet", "--set", f"stepper.controller.rules={bad}",
                cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    (msg,) = proc.stderr.strip().splitlines()
    assert msg.startswith(f"{bad}:{line}:14: ") and "neighbour_force" in msg and "velocity" in msg, msg
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_scene_runs_a_two_input_rule_file_through_the_cli(tmp_path):
    _, two = _rule_files(tmp_path)
    proc = _cli("run", "paper_flag", "-o", tmp_path / "out", "--quiet", "--set", "stepper.dt=0.03",
                "--set", "stepper.duration=1", "--set", "reference.method=none", "--set", "outputs.plots=[]",
                "--set", "outputs.cloth_times=[]", "--set", f"stepper.controller.rules={two}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    text = json.dumps(summary)
    assert "neighbour_force" in text and "grid" in text


def test_compiled_cell_search_finds_the_numpy_lookups_cells():
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    from numba import njit
    from fuzzycloth.control.grid_step import _cell, axis_index
    from fuzzycloth.fuzzy.grid import _cells

    @njit
    def cells(lines, q, starts, inv_h):
        out = np.empty(q.shape[0], dtype=np.int64)
        for k in range(q.shape[0]):
            out[k] = _cell(lines, q[k], starts, inv_h)
        return out

    rng = np.random.default_rng(5)
    lines = np.unique(np.r_[-1.0, 1.0, rng.uniform(-1, 1, 40), np.linspace(-1, 1, 7), -1 + 1e-9 * np.arange(5)])
    edges = lines[0] + np.arange(4 * len(lines)) * (lines[-1] - lines[0]) / (4 * len(lines))
    q = np.r_[lines, np.nextafter(lines, -2), np.nextafter(lines, 2), edges, np.nextafter(edges, -2),
              rng.uniform(-1, 1, 2000)]
    q = np.clip(q, -1.0, 1.0)                      # the step clips to the universe first
    np.testing.assert_array_equal(cells(lines, q, *axis_index(lines)), _cells(lines, q))


def test_a_tuned_two_input_design_keeps_what_its_inputs_observe(tmp_path):
    from fuzzycloth.fuzzy.rulefile import load_rules
    from fuzzycloth.tune.space import Space
    from fuzzycloth.tune.spec import load_tuning
    p = tmp_path / "t.yaml"
    p.write_text(f"""format: fuzzycloth/tune
version: 1
name: t
rules: {ROOT}/rules/neighbour_force.yaml
free:
  scales:
    - {{variable: neighbour_force, range: [0.5, 2]}}
    - {{variable: displacement, range: [0.5, 2]}}
training:
  scene: {ROOT}/configs/paper_flag.yaml
  set: {{stepper.dt: 0.03, stepper.duration: 0.5}}
objective: {{metric: error_rms}}
non_ok: {{penalty: 10.0}}
""")
    space = Space(load_tuning(p))
    params = {k: 0.3 for k in space.params_of_base()}
    out = tmp_path / "x.yaml"
    out.write_text(space.rule_text(params, name="x", description="d"))
    spec = load_rules(out)
    assert [(v.name, v.observe, v.unit) for v in spec.inputs] == [
        ("effective_force", "effective_force", "force_scale"), ("neighbour_force", "neighbour_force", "force_scale")]
    assert spec.variable("neighbour_force").universe[1] == pytest.approx(12.0 * np.exp(0.3))


def test_compare_reports_a_two_input_design_beside_a_one_input_one(tmp_path):
    one, two = _rule_files(tmp_path)
    proc = _cli("compare", "paper_flag", one, two, "-o", tmp_path / "cmp", "--quiet", "--workers", "1",
                "--set", "stepper.dt=0.03", "--set", "stepper.duration=0.3", "--set", "reference.method=none",
                "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    report = (tmp_path / "cmp" / "report.md").read_text()
    rows = [r for r in report.splitlines() if r.startswith("| one | paper_flag") or r.startswith("| two | paper_flag")]
    assert len(rows) == 2 and all("| ok |" in r for r in rows), rows


# -- the outcome monitors see every input of a several-observation rule base -----------------------

def _neighbour_scene(extra=(), steps=40):
    from fuzzycloth.scene.config import load_scene
    return load_scene(ROOT / "configs" / "paper_flag.yaml",
                      ["outputs.cloth_times=null", "stepper.dt=0.03", f"stepper.steps={steps}",
                       "stepper.duration=null", "reference.method=none",
                       "stepper.controller.rules=neighbour_force", *extra])


def test_watch_of_two_inputs_counts_each_input_beyond_its_operating_range():
    """A known field: one interior node with a rule input of 20 in x (both inputs' operating ranges
    are +-12 force scales) and 0 elsewhere. Its own-force input is beyond (1 component); the
    neighbour-mean input of each of its 4 neighbours is 20/4 = 5, inside; at 80 the neighbours'
    mean (20) is beyond too (4 components), and nothing else is."""
    from dataclasses import replace

    from fuzzycloth.scene.build import ObservingWatch, build
    built = build(_neighbour_scene(), progress=False)
    w, model = built.watch, built.model
    assert isinstance(w, ObservingWatch) and [n for n, *_ in w.inputs] == ["effective_force", "neighbour_force"]
    scale = {n: sc for n, _, sc, _, _ in w.inputs}
    assert scale["effective_force"] == scale["neighbour_force"] > 0
    rows, cols = model.shape
    node = 5 * cols + 7
    free = ~model.pinned_mask(0.0)[:, None] & np.ones((1, 3), dtype=bool)
    for rule_input, own, neigh in ((20.0, 1, 0), (80.0, 1, 4)):
        f = np.zeros((rows * cols, 3))
        f[node, 0] = rule_input / scale["effective_force"]
        state = replace(built.state, f_eff=f)
        assert w.beyond_counts(model, state, free) == {"effective_force": own, "neighbour_force": neigh}
        cls = w.classify_state(model, state)
        assert int(cls["beyond_operating"].sum()) == own + neigh == int(cls["clipped"].sum())
        assert not cls["no_fire"].any()       # trimf terms that cover the universe: a rule fires everywhere


def test_a_two_input_design_driven_past_its_inputs_is_counted_saturated():
    """input_scale 14 puts the flag's inputs (about 1 force scale at rest under gravity) past +-12
    most of the time: the share counted must be far above the 10 % threshold and the run flagged
    saturated (here it also gains energy, which outranks it: the scale raises the gain too); at
    the shipped scale the inputs stay inside, and the note gives each input's share."""
    from fuzzycloth.scene.run import simulate
    hot = simulate(_neighbour_scene(["stepper.controller.input_scale=14"], steps=30), progress=False).info
    assert hot["saturated_share"] >= 0.5, hot["outcome_reason"]
    assert hot["outcome"] == "saturated" or "also saturated" in hot["outcome_reason"], hot["outcome_reason"]
    cold = simulate(_neighbour_scene(steps=30), progress=False).info
    assert cold["saturated_share"] < 0.10 and cold["outcome"] == "ok", cold["outcome_reason"]
    assert "inputs beyond the operating range: effective_force 0.0 %, neighbour_force 0.0 %" in cold["outcome_reason"]


def test_a_two_input_design_runs_against_a_reference(tmp_path):
    """With a solved reference the error is split between the nodes beyond the operating range and
    the rest, which reads the saturation monitor of every input (it raised AttributeError for a rule
    base of several inputs: every neighbour_force case of the shipped designs study failed)."""
    proc = _cli("run", "paper_flag", "-o", tmp_path / "out", "--quiet", "--set", "stepper.dt=0.03",
                "--set", "stepper.duration=null", "--set", "stepper.steps=12",
                "--set", "stepper.controller.rules=neighbour_force", "--set", "stepper.controller.input_scale=14",
                "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]", cwd=tmp_path)
    assert proc.returncode in (0, 1), proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    text = json.dumps(summary)
    assert summary["outcome"] != "failed" and "error_rms" in text and "saturated_share" in text
    assert "error_rms_saturated" in text, sorted(summary)
