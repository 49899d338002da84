"""A one-input table holds the points where skfuzzy's control curve bends as nodes
(`tables.input_kinks`, `tables.cut_bends`), so that its bisection tests smooth pieces.
The five centroid files where a dense check found the table above its claim
are in tests/fuzz/test_generated.py; here, the pieces."""
import warnings
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.fuzzy import evaluator as E
from fuzzycloth.fuzzy import tables as T
from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.fuzzy.spec import Term, Variable

HERE = Path(__file__).parent


def _variable(terms, universe=(0.0, 10.0), points=101):
    return Variable(name="x", kind="input", universe=universe, points=points,
                        terms=tuple(Term(label=f"t{i}", shape=s, params=tuple(p)) for i, (s, p) in enumerate(terms)))


def test_input_kinks_are_the_grid_points_where_a_sampled_membership_bends():
    # a triangle whose corners fall between grid points (step 0.1) bends at the two grid
    # points beside each corner (the sampled slope changes at both), nowhere else
    v = _variable([("trimf", (2.05, 5.05, 8.05))])
    k = T.input_kinks(v)
    assert np.allclose(k, [2.0, 2.1, 5.0, 5.1, 8.0, 8.1], atol=1e-12), k
    # aligned corners: the grid points at the corners
    assert np.allclose(T.input_kinks(_variable([("trimf", (2.0, 5.0, 8.0))])), [2.0, 5.0, 8.0])
    # a Gaussian bends at every interior grid point; past MAX_KINKS none is returned
    assert len(T.input_kinks(_variable([("gaussmf", (5.0, 1.5))]))) == 99
    assert len(T.input_kinks(_variable([("gaussmf", (5.0, 1.5))], points=T.MAX_KINKS + 10))) == 0


def test_a_cut_level_flat_at_a_sampled_membership_value_builds_and_keeps_its_claim():
    """A weighted rule on a plateau holds its cut at 0.5, exactly a sampled value of its output
    term: the bend search counted -1 levels between two nodes there, and the build failed with
    numpy's 'repeats may not contain negative values' (found by the dense check's campaign)."""
    spec = load_rules(HERE / "table_rules" / "flat_cut_at_a_level.yaml")
    ev = E.Evaluator(spec, use_cache=False)
    assert ev.path == "table"
    x = np.linspace(0.0, 10.0, 2001)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = np.ravel(compile_spec(spec).compute({"x": x}, ["y"])["y"])
    err = np.max(np.abs(np.ravel(ev(x=x)["y"]) - ref)) / 2.0
    assert err <= ev.deviation.bound_rel["y"] + 1e-12, (err, ev.deviation.bound_rel)


def test_cut_bends_are_where_a_cut_level_meets_a_level_or_another_cut():
    """Every point the bend search returns brackets a crossing (the pair of adjacent floats it
    ends on have the cut minus the level, or minus the other cut, of opposite signs or zero), and
    the file that needs them gets some."""
    spec = load_rules(HERE.parent / "fuzz" / "generated_breakers" / "rules" / "stress1_56_centroid.yaml")
    ev = E.Evaluator(spec, use_cache=False)
    o = spec.outputs[0]
    info = {}
    nodes = np.linspace(*spec.inputs[0].universe, 1025)
    bends = T.cut_bends(ev.exact, o, nodes, info)
    assert info["cut_bends"][o.name] > 0 and len(bends) >= info["cut_bends"][o.name]
    grid, mfs, _ = ev.exact.sets[o.name]
    levels = np.unique(mfs[(mfs > 0) & (mfs < 1)])
    cuts = ev.exact.cuts({spec.inputs[0].name: bends})[0][o.name]         # (n, T)
    # each bend point is within a float step (in the cut) of a level or of another cut
    d_level = np.min(np.abs(cuts[:, :, None] - levels[None, None, :]), axis=2).min(axis=1)
    d_pair = np.min(np.abs(cuts[:, :, None] - cuts[:, None, :]) + np.eye(cuts.shape[1])[None] * 9, axis=(1, 2))
    assert np.all(np.minimum(d_level, d_pair) < 1e-9), np.max(np.minimum(d_level, d_pair))
