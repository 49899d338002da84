"""The strain limits rest on a computed static strain (fuzzycloth.scene.statics), not a guess:
each study's stepper.max_strain is STRAIN_LIMIT_FACTOR x the static strain of the cloth it covers
(to 5 %), and never below it for any case it covers."""
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
HANG = ROOT / "configs" / "hanging_cloth.yaml"
STABILITY = ROOT / "configs" / "studies" / "stability.yaml"
BASE = ["cloth.grid=[8, 8]", "stepper.max_strain=1e9", "probes.nodes=[]", "reference.method=none"]
K = lambda k: [f"springs.{f}.stiffness={k}" for f in ("structural", "shear", "bend")]  # noqa: E731


def _static(overrides):
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.statics import static_strain
    return static_strain(load_scene(HANG, BASE + overrides))


def test_static_strain_of_a_single_spring_is_mg_over_k():
    """One free node hanging from a pinned one by one spring: strain = m g / (k L0)."""
    from fuzzycloth.plant import FamilySpec, Gravity, build_cloth
    from fuzzycloth.plant.diagnostics import max_strain
    from fuzzycloth.scene.statics import _potential
    from scipy.optimize import minimize
    model = build_cloth(2, 1, 0.5, 0.3, {"structural": FamilySpec(40.0)}, axis_i=(0, -1, 0), axis_j=(1, 0, 0),
                        pins=[0], forces=[Gravity((0, -9.81, 0))])
    x0 = np.asarray(model.rest_positions, dtype=float)
    load = 0.3 * np.array([[0, -9.81, 0]] * 2)
    free = ~model.pinned_mask(0.0)
    res = minimize(_potential(model, load, free, x0), x0[free].ravel(), jac=True, method="L-BFGS-B",
                   options={"gtol": 1e-12, "ftol": 1e-16})
    x = x0.copy()
    x[free] = res.x.reshape(-1, 3)
    assert max_strain(model, x) == pytest.approx(0.3 * 9.81 / (40.0 * 0.5), rel=1e-6)


def _stability_limits():
    doc = yaml.safe_load(STABILITY.read_text())
    default = float(doc["set"]["stepper.max_strain"])
    extremes = {v["label"]: v.get("set", {}) for g in doc["groups"] if g["name"] == "extremes"
                for a in g["axes"] if "variants" in a for v in a["variants"]}
    return doc, default, extremes


def test_stability_study_limit_is_three_times_the_softest_static_strain():
    from fuzzycloth.scene.statics import STRAIN_LIMIT_FACTOR
    doc, default, _ = _stability_limits()
    ks = [a["values"] for g in doc["groups"] if g["name"] == "map" for a in g["axes"] if a.get("name") == "k"][0]
    soft = _static(K(min(ks)))
    assert soft == pytest.approx(2.055, rel=0.01)             # the energy minimisation gives 2.06
    assert default == pytest.approx(STRAIN_LIMIT_FACTOR * soft, rel=0.05)
    assert default >= STRAIN_LIMIT_FACTOR * _static(K(180))   # the extremes' cloth is stiffer


@pytest.mark.parametrize("label, overrides", [
    ("wind x100", ["forces.wind={force: [200.0, 0.0, 10.0]}"]),
    ("heavy node x1000", ["cloth.heavy_nodes=[{node: [7, 7], mass: 300.0}]"]),
    ("wind x10", ["forces.wind={force: [20.0, 0.0, 1.0]}"]),
])
def test_stability_extremes_limits_rest_on_their_static_strain(label, overrides):
    from fuzzycloth.scene.statics import STRAIN_LIMIT_FACTOR
    _, default, extremes = _stability_limits()
    limit = float(extremes[label].get("stepper.max_strain", default))
    static = _static(overrides)
    assert limit >= STRAIN_LIMIT_FACTOR * static * 0.999, (label, static)
    if "stepper.max_strain" in extremes[label]:                # its own limit: derived from its static strain
        assert limit == pytest.approx(STRAIN_LIMIT_FACTOR * static, rel=0.05)


def test_shipped_scene_limit_leaves_room_above_the_static_strain():
    """configs/hanging_cloth.yaml's max_strain (5) is above 3 x its static strain (0.25), and the
    default (10, for scenes that state none) too. (configs/paper_flag.yaml, 5, hangs in its wind
    at a static strain of 1.073: 3 x that is 3.2; its minimisation takes ~45 s, so it is not
    repeated here.)"""
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.monitors.strain import DEFAULT_MAX_STRAIN
    from fuzzycloth.scene.statics import STRAIN_LIMIT_FACTOR, static_strain
    scene = load_scene(HANG, ["probes.nodes=[]"])
    assert float(scene.data["stepper"]["max_strain"]) >= STRAIN_LIMIT_FACTOR * static_strain(scene)
    assert DEFAULT_MAX_STRAIN >= STRAIN_LIMIT_FACTOR * static_strain(scene)
