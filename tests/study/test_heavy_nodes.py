"""cloth.heavy_nodes (added for the stability study's heavy-node case): per-node masses in the
built model, in the physics key, located errors."""
import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.scene.build import build_model
from fuzzycloth.scene.config import load_scene

from study_helpers import DATA


def test_heavy_node_mass_reaches_the_model_and_the_physics_key():
    plain = load_scene(DATA / "tiny.yaml")
    heavy = load_scene(DATA / "tiny.yaml", ["cloth.heavy_nodes=[{node: [2, 2], mass: 300}]"])
    m = build_model(heavy).mass
    assert m[2 * 3 + 2] == 300 and np.all(np.delete(m, 8) == 0.3) and m.max() / m.min() == pytest.approx(1000)
    assert np.all(build_model(plain).mass == 0.3)
    assert plain.physics_key() != heavy.physics_key()


def test_heavy_node_outside_the_grid_is_located():
    with pytest.raises(InputError) as e:
        load_scene(DATA / "tiny.yaml", ["cloth.heavy_nodes=[{node: [5, 0], mass: 3}]"])
    assert len(e.value.problems) == 1 and "heavy node [5, 0] is outside the 3 x 3 grid" in str(e.value)
