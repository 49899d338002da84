"""Topology, model building and validation."""

import math

import networkx as nx
import numpy as np
import pytest

from fuzzycloth.plant import (
    ClothModel,
    FamilySpec,
    Gravity,
    Pin,
    build_cloth,
    from_graph,
    grid_graph,
    initial_state,
)

FAM = {"structural": FamilySpec(180.0), "shear": FamilySpec(90.0, 0.1), "bend": FamilySpec(30.0)}


def _expected_counts(r, c):
    return {
        "structural": r * (c - 1) + (r - 1) * c,
        "shear": 2 * max(r - 1, 0) * max(c - 1, 0),
        "bend": r * max(c - 2, 0) + max(r - 2, 0) * c,
    }


@pytest.mark.parametrize("rows,cols", [(1, 1), (1, 5), (5, 1), (2, 2), (3, 4), (18, 16)])
def test_grid_graph_families_and_ids(rows, cols):
    g = grid_graph(rows, cols, FAM)
    assert sorted(g.nodes) == list(range(rows * cols))
    for k, d in g.nodes(data=True):
        assert d["index"] == divmod(k, cols)
    counts = {f: 0 for f in FAM}
    for a, b, d in g.edges(data=True):
        (ia, ja), (ib, jb) = divmod(a, cols), divmod(b, cols)
        di, dj = abs(ia - ib), abs(ja - jb)
        kind = {(1, 0): "structural", (0, 1): "structural", (1, 1): "shear",
                (2, 0): "bend", (0, 2): "bend"}[(di, dj)]
        assert d["family"] == kind
        assert d["stiffness"] == FAM[kind].stiffness and d["damping"] == FAM[kind].damping
        counts[kind] += 1
    assert counts == _expected_counts(rows, cols)


def test_only_declared_families_are_built():
    model = build_cloth(6, 5, 0.1, 0.3, {"structural": FamilySpec(180.0), "shear": FamilySpec(60.0)})
    assert model.family_names == ("structural", "shear")
    assert model.family_count("bend") == 0
    assert not any(d["family"] == "bend" for *_, d in model.graph.edges(data=True))
    lengths = model.rest_length
    # no spring spans two grid spacings (bend springs would)
    assert np.all(lengths < 0.2 - 1e-12)
    assert model.n_springs == _expected_counts(6, 5)["structural"] + _expected_counts(6, 5)["shear"]
    empty = build_cloth(3, 3, 0.1, 0.3, {})
    assert empty.n_springs == 0 and empty.family_names == ()


def test_build_cloth_geometry_and_arrays():
    model = build_cloth(
        4, 3, 0.25, 0.3, FAM, origin=(1.0, 2.0, 3.0), axis_i=(0, 0, -2), axis_j=(3, 0, 0),
        pins=[0, Pin(2, 1.5)], forces=[Gravity()],
    )
    assert isinstance(model, ClothModel) and model.shape == (4, 3)
    assert model.n_nodes == 12 and model.node(2, 1) == 7
    np.testing.assert_allclose(model.rest_positions[model.node(2, 1)], [1.0 + 0.25, 2.0, 3.0 - 0.5])
    d = model.rest_positions[model.spring_j] - model.rest_positions[model.spring_i]
    np.testing.assert_allclose(model.rest_length, np.linalg.norm(d, axis=1))
    fam = np.array(model.family_names)[model.spring_family]
    np.testing.assert_allclose(model.rest_length[fam == "shear"], 0.25 * math.sqrt(2))
    np.testing.assert_allclose(model.rest_length[fam == "bend"], 0.5)
    np.testing.assert_allclose(model.stiffness[fam == "shear"], 90.0)
    np.testing.assert_allclose(model.spring_damping[fam == "shear"], 0.1)
    assert np.all(model.spring_i < model.spring_j)
    assert model.mass.shape == (12,) and np.all(model.mass == 0.3)
    with pytest.raises(ValueError):
        model.mass[0] = 1.0  # read-only
    # pins: 0 forever, 2 until t = 1.5
    assert model.pinned_mask(0.0)[[0, 2]].all() and model.pinned_mask(0.0).sum() == 2
    assert model.pinned_mask(1.4999)[2] and not model.pinned_mask(1.5)[2]
    assert model.pinned_mask(1e9)[0]
    assert model.release_times == (1.5,)
    with pytest.raises(ValueError):
        model.node(4, 0)


def test_chain_and_single_spring_from_graph():
    g = nx.Graph()
    g.add_nodes_from(range(3))
    g.add_edge(0, 1, stiffness=10.0)
    g.add_edge(1, 2, stiffness=20.0, damping=0.5, family="rope", rest_length=0.8)
    x = np.array([[0, 0, 0], [0, -1.0, 0], [0, -2.0, 0]])
    model = from_graph(g, x, [1.0, 2.0, 3.0], pins=[0])
    assert model.shape == (3, 1) and model.family_names == ("rope", "spring")
    assert model.n_springs == 2
    by_pair = {(int(i), int(j)): q for q, (i, j) in enumerate(zip(model.spring_i, model.spring_j))}
    assert model.rest_length[by_pair[(0, 1)]] == 1.0 and model.rest_length[by_pair[(1, 2)]] == 0.8
    assert model.stiffness[by_pair[(1, 2)]] == 20.0


def test_initial_state():
    model = build_cloth(3, 3, 0.1, 0.3, FAM, pins=[4])
    s = initial_state(model)
    assert np.array_equal(s.x, model.rest_positions) and s.x is not model.rest_positions
    assert np.all(s.v == 0) and np.all(s.f_eff == 0) and s.t == 0.0 and s.step == 0
    v = np.ones((9, 3))
    s2 = initial_state(model, 0.01, v=v)
    assert np.all(s2.v[4] == 0)  # pinned node has no velocity
    np.testing.assert_allclose(s2.f_eff[0], 0.3 * 1.0 / 0.01)
    with pytest.raises(ValueError):
        initial_state(model, 0.0, v=v)
    with pytest.raises(ValueError):
        initial_state(model, x=np.full((9, 3), np.nan))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(rows=0), "rows"),
        (dict(cols=-2), "cols"),
        (dict(rows=2.5), "rows"),
        (dict(mass=0.0), "mass"),
        (dict(mass=-0.3), "mass"),
        (dict(mass=float("nan")), "mass"),
        (dict(mass=np.array([0.3, 0.3])), "mass"),
        (dict(spacing=0.0), "spacing"),
        (dict(spacing=float("nan")), "spacing"),
        (dict(families={"structural": FamilySpec(180.0), "bend": -1.0}), "stiffness"),
        (dict(families={"diagonal": FamilySpec(1.0)}), "family"),
        (dict(pins=[99]), "pin"),
        (dict(pins=[1, 1]), "pinned twice"),
        (dict(pins=[(1, float("nan"))]), "release_time"),
        (dict(pins=[(1, -1.0)]), "release_time"),
        (dict(axis_i=(1, 0, 0), axis_j=(2, 0, 0)), "parallel"),
        (dict(origin=(0, float("nan"), 0)), "origin"),
        (dict(forces=[object()]), "force"),
    ],
)
def test_invalid_input_raises_value_error(kwargs, match):
    args = dict(rows=3, cols=3, spacing=0.1, mass=0.3, families=FAM)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        build_cloth(**args)


def test_check_state_names_the_first_non_finite_node_and_accepts_huge_finite_values():
    """check_state's fast test (a min and a max) must not refuse a finite state whose sum
    overflows, and must still find a NaN or inf, naming the array and node."""
    import math
    from fuzzycloth.plant import ClothState, build_cloth
    from fuzzycloth.plant.checks import check_state
    m = build_cloth(3, 3, 1.0, 0.3, {"structural": 10.0})
    n = m.n_nodes
    huge = np.full((n, 3), 1e308)                      # every entry finite, the sum is inf
    with np.errstate(over="ignore"):
        assert not math.isfinite(huge.sum())
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # and says nothing about it
        check_state(m, ClothState(x=huge, v=-huge, f_eff=huge.copy()))
    for name, bad in (("x", np.nan), ("v", np.inf), ("f_eff", -np.inf)):
        arrays = {"x": np.zeros((n, 3)), "v": np.zeros((n, 3)), "f_eff": np.zeros((n, 3))}
        arrays[name][5, 1] = bad
        with pytest.raises(ValueError, match=rf"state\.{name} is not finite at node 5"):
            check_state(m, ClothState(**arrays))
    mixed = {"x": np.full((n, 3), 1e308), "v": np.zeros((n, 3)), "f_eff": np.zeros((n, 3))}
    mixed["x"][7, 0] = np.nan                          # NaN among values whose sum overflows
    with pytest.raises(ValueError, match=r"state\.x is not finite at node 7"):
        check_state(m, ClothState(**mixed))
