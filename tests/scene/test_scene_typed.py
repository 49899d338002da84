"""The validated Scene is a typed, immutable object; its plain views and its physics key;
`Built.watch`, which says where a fuzzy controller's rule base stops applying."""
import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.scene.config import (Cloth, ControllerConfig, Initial, PinSpec, Scene, SpringFamily, StepperConfig,
                                     load_scene)

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
RULES = ROOT / "rules"

SMALL = """\
format: fuzzycloth/scene
version: 1
name: small
cloth: {grid: [4, 3], spacing: 0.1, mass: 0.3}
springs: {structural: {stiffness: 180}, shear: {stiffness: 90, damping: 0.5}}
forces: {gravity: [0, -9.81, 0], damping: 1.0}
pins: [{corner: top_left}, {node: [0, 2], release_at: 0.02}]
stepper: {method: symplectic_euler, dt: 0.01, duration: 0.1}
probes: {nodes: [[3, 0]], quantities: [position]}
"""


@pytest.fixture
def small(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL)
    return p


def _frozen_all_the_way(value, path="scene"):
    """Every dataclass in the tree is frozen and every sequence is a tuple."""
    if dataclasses.is_dataclass(value):
        assert value.__dataclass_params__.frozen, path
        for f in dataclasses.fields(value):
            _frozen_all_the_way(getattr(value, f.name), f"{path}.{f.name}")
    elif isinstance(value, (list, dict, set)):
        raise AssertionError(f"{path} is a mutable {type(value).__name__}")
    elif isinstance(value, tuple):
        for k, v in enumerate(value):
            _frozen_all_the_way(v, f"{path}[{k}]")


def test_scene_is_typed_and_immutable(small):
    s = load_scene(small)
    assert isinstance(s, Scene) and isinstance(s.cloth, Cloth) and isinstance(s.stepper, StepperConfig)
    assert isinstance(s.initial, Initial) and s.initial.at_rest
    _frozen_all_the_way(s)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.cloth.mass = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.stepper = None
    assert s.cloth.grid == (4, 3) and s.cloth.mass == 0.3 and s.cloth.axis_i == (0.0, -1.0, 0.0)
    assert s.springs.families() == {"structural": SpringFamily(180.0, 0.0), "shear": SpringFamily(90.0, 0.5)}
    assert s.springs.bend is None
    assert s.forces.gravity == (0.0, -9.81, 0.0) and s.forces.damping == 1.0 and s.forces.wind is None
    assert s.pins == (PinSpec((0, 0), float("inf")), PinSpec((0, 2), 0.02))
    assert s.stepper.controller is None and s.stepper.steps == 10 and s.stepper.max_strain == 10.0
    assert s.probes.nodes == ((3, 0),) and s.probes.quantities == ("position",)
    assert s.reference.method == "none" and s.outputs.plots == () and s.outputs.record_every == 1
    hash(s)                                      # immutable all the way down, so hashable


def test_old_accessors_keep_working(small):
    s = load_scene(small, ["stepper.dt=0.005"])
    assert (s.path, s.name, s.steps, s.dt, s.method) == (str(small), "small", 20, 0.005, "symplectic_euler")
    assert [((i, j), r) for (i, j), r in s.pins] == [((0, 0), float("inf")), ((0, 2), 0.02)]
    assert s.rules_path is None and s.overrides == ("stepper.dt=0.005",)
    assert s.sha256 == hashlib.sha256(small.read_text().encode() + repr(("stepper.dt=0.005",)).encode()).hexdigest()
    assert s.get("cloth.grid") == [4, 3] and s.get("stepper.dt") == 0.005 and s.get("probes.nodes.0") == [3, 0]
    assert s.get("nope.x", 7) == 7 and s.get("stepper.controller.rules") is None
    # the data view: plain data, defaults filled, as old callers read it
    assert s.data["probes"]["quantities"] == ["position"] and s.data["outputs"]["cloth_times"] == []
    assert s.data["stepper"].get("max_strain") == 10.0 and s.data["reference"] == {
        "method": "none", "rtol": 1e-10, "atol": 1e-12}
    assert "wind" not in s.data["forces"] and "bend" not in s.data["springs"]
    assert s.data == s.as_dict()
    json.dumps(s.data, allow_nan=False)


def test_as_dict_is_canonical_and_fresh(tmp_path):
    s = load_scene(FLAG)
    assert isinstance(s.controller, ControllerConfig) and s.controller is s.stepper.controller
    assert s.rules_path == s.controller.rules == str(RULES / "paper.yaml")
    d = s.as_dict()
    c = d["stepper"]["controller"]
    assert c["rules"] == str(RULES / "paper.yaml") and Path(c["rules"]).is_absolute()
    assert d["rules_sha256"] == hashlib.sha256((RULES / "paper.yaml").read_bytes()).hexdigest()
    assert (c["input"], c["output"], c["input_scale"], c["output_scale"]) == ("effective_force", "displacement", 1.0, 1.0)
    assert d["stepper"]["steps"] == 500 and "duration" not in d["stepper"]
    d["cloth"]["mass"] = 99.0                     # a copy: the scene does not change
    assert s.as_dict()["cloth"]["mass"] == 0.3 and s.cloth.mass == 0.3
    # the same scene written differently (ints for floats, steps for duration, the rule file by another path)
    text = FLAG.read_text().replace("../rules/paper.yaml", str(RULES / "paper.yaml"))
    other = tmp_path / "flag.yaml"
    other.write_text(text.replace("stiffness: 180}", "stiffness: 180.0}").replace("duration: 5.0", "steps: 500"))
    assert load_scene(other).as_dict() == s.as_dict()
    assert load_scene(FLAG, [f"stepper.controller.rules={RULES / 'tri5.yaml'}"]).as_dict()["rules_sha256"] != d["rules_sha256"]
    assert load_scene(FLAG, ["stepper.method=implicit_euler"]).as_dict()["rules_sha256"] is None


@pytest.mark.parametrize("override", [
    "stepper.method=implicit_euler", "stepper.dt=0.005", "stepper.controller.rules=../rules/tri5.yaml",
    "stepper.controller.input_scale=2", "probes.nodes=[[1, 1]]", "reference.method=none", "outputs.plots=[]",
    "stepper.max_strain=3", "name=other", "stepper.dt=0.02",
])
def test_physics_key_ignores_how_the_ode_is_solved(override):
    base = load_scene(FLAG, ["outputs.cloth_times=[]"])
    changed = load_scene(FLAG, ["outputs.cloth_times=[]", override.replace("../rules", str(RULES))])
    assert changed.physics_key() == base.physics_key()
    assert len(base.physics_key()) == 64 and int(base.physics_key(), 16) >= 0


@pytest.mark.parametrize("override", [
    "cloth.mass=0.31", "cloth.grid=[19, 16]", "cloth.spacing=1.1", "cloth.origin=[0, 1, 0]",
    "springs.bend.stiffness=100", "springs.shear=null", "forces.gravity=[0, -9.8, 0]", "forces.damping=2",
    "forces.wind.force=[2, 0, 0]", "pins.1.release_at=1", "pins=[{node: [0, 0]}]", "initial.stretch=1.5",
    "initial.velocity=[0, 0, 1]", "initial.displace=[{node: [5, 5], by: [0, 0, 0.1]}]",
    "stepper.duration=4", "stepper.steps=499",
])
def test_physics_key_follows_what_fixes_the_solution(override):
    base = load_scene(FLAG, ["outputs.cloth_times=[]", "probes.nodes=[]"])
    changed = load_scene(FLAG, ["outputs.cloth_times=[]", "probes.nodes=[]", override])
    assert changed.physics_key() != base.physics_key()


def test_physics_key_end_time_and_pin_order():
    # 500 x 0.01 and 250 x 0.02 end at the same time
    a = load_scene(FLAG, ["outputs.cloth_times=[]", "stepper.dt=0.02"])
    b = load_scene(FLAG, ["outputs.cloth_times=[]", "stepper.duration=null", "stepper.steps=500"])
    assert a.stepper.end_time == pytest.approx(b.stepper.end_time) and a.physics_key() == b.physics_key()
    swapped = load_scene(FLAG, ["outputs.cloth_times=[]", "pins=[{node: [0, 15]}, {node: [0, 0]}]"])
    assert swapped.physics_key() == load_scene(FLAG, ["outputs.cloth_times=[]"]).physics_key()


# ---------------------------------------------------------------------------
# Built.watch
# ---------------------------------------------------------------------------

def _watch(rules="paper.yaml", *extra):
    from fuzzycloth.scene.build import build
    built = build(load_scene(FLAG, [f"stepper.controller.rules={RULES / rules}", "outputs.cloth_times=[]", *extra]))
    return built, built.watch


def test_watch_is_none_without_a_rule_base():
    from fuzzycloth.scene.build import build
    for method in ("symplectic_euler", "linear"):
        assert build(load_scene(FLAG, [f"stepper.method={method}"])).watch is None


def test_watch_attributes_on_the_paper_rules():
    _, w = _watch()
    assert w.universe == (-36.0, 36.0) and w.operating_range == (-27.0, 27.0) and w.input_scale == 1.0


# Hand-worked on rules/paper.yaml (triangles peaking at -27, -18, ..., 27, outer feet at +-36):
# 10 fires ZE and PS; 30 fires PB only (beyond its peak); at 36 PB is 0 and nothing fires;
# above 36 the input is clipped to 36.
PAPER_CASES = [
    (10.0, False, False, False), (-10.0, False, False, False), (0.0, False, False, False),
    (27.0, False, False, False), (-27.0, False, False, False),
    (27.001, False, False, True), (30.0, False, False, True), (-30.0, False, False, True),
    (35.9, False, False, True), (36.0, True, False, True), (-36.0, True, False, True),
    (36.5, True, True, True), (-1e5, True, True, True), (1e5, True, True, True),
]


def test_watch_classify_by_hand_on_the_paper_rules():
    built, w = _watch()
    obs = np.array([[f, 0.0, 0.0] for f, *_ in PAPER_CASES])
    c = w.classify(obs)
    assert set(c) == {"no_fire", "clipped", "beyond_operating"}
    for k in c:
        assert c[k].shape == obs.shape and c[k].dtype == bool
    for n, (f, no_fire, clipped, beyond) in enumerate(PAPER_CASES):
        assert (c["no_fire"][n, 0], c["clipped"][n, 0], c["beyond_operating"][n, 0]) == (no_fire, clipped, beyond), f
    assert not c["no_fire"][:, 1:].any()          # 0 fires ZE
    # where no rule fires the controller gives the rule file's no_fire value (0) exactly;
    # where one fires at +-30 it moves (saturated, but not frozen)
    dx = built.controller.act(obs, 0.01)
    assert np.all(dx[c["no_fire"]] == 0.0)
    assert np.all(np.abs(dx[np.abs(obs) == 30.0]) > 0.005)


def test_watch_accounts_for_input_scale():
    _, w = _watch("paper.yaml", "stepper.controller.input_scale=2")
    assert w.input_scale == 2.0
    c = w.classify(np.array([[5.0, 15.0, 18.0], [18.5, -13.4, -20.0]]))   # rule inputs 10, 30, 36 / 37, -26.8, -40
    assert c["no_fire"].tolist() == [[False, False, True], [True, False, True]]
    assert c["clipped"].tolist() == [[False, False, False], [True, False, True]]
    assert c["beyond_operating"].tolist() == [[False, True, True], [True, False, True]]


@pytest.mark.parametrize("rules", ["tri5.yaml", "gauss7.yaml"])
def test_outer_terms_firing_at_the_universe_edge_never_freeze(rules):
    """tri5's outer triangles have feet at +-40.5 and gauss7's Gaussians never reach 0: at +-36
    and beyond (clipped to +-36) a rule still fires."""
    _, w = _watch(rules)
    assert w.operating_range == (-27.0, 27.0)
    obs = np.array([[36.0, -36.0, 1e6], [-1e6, 40.0, 30.0]])
    c = w.classify(obs)
    assert not c["no_fire"].any()
    assert c["clipped"].tolist() == [[False, False, True], [True, True, False]]
    assert c["beyond_operating"].all()


def test_watch_agrees_with_the_paper_frozen_count():
    """The paper's own count of no-fire components (fuzzycloth/paper.py) on a state where the wind
    has driven the effective force past the universe."""
    from fuzzycloth.paper import _NoFire
    built, w = _watch("paper.yaml", "forces.wind.force=[200, 0, 10]")
    scene = load_scene(FLAG, ["forces.wind.force=[200, 0, 10]", "outputs.cloth_times=[]"])
    state = built.state
    for _ in range(3):
        state = built.stepper(built.model, state, scene.dt)
    free = ~built.model.pinned_mask(state.t)
    n = int(w.classify(state.f_eff)["no_fire"][free].sum())
    assert n == _NoFire(scene, built.rules).count(built.model, state)
    assert 0 < n < 3 * int(free.sum())             # the x components froze; not every component did
