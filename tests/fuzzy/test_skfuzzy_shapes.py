"""fuzzy.skfuzzy_shapes repeats skfuzzy.membership's functions so that reading a rule file imports
neither skfuzzy nor scipy: each is equal to skfuzzy's, bit for bit (NaN where skfuzzy gives NaN),
on hypothesis' universes and parameters, and `check`'s smoke-point stage, which evaluates with
skfuzzy's arithmetic repeated, gives what skfuzzy's compiled system computes there."""
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzycloth.fuzzy import skfuzzy_shapes
from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.inference import Prepared
from fuzzycloth.fuzzy.membership import SHAPES
from fuzzycloth.fuzzy.operators import skfuzzy_can_hold
from fuzzycloth.fuzzy.probes import outputs_of
from fuzzycloth.fuzzy.rulefile import load_rules, smoke_points

ROOT = Path(__file__).resolve().parents[2]
finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)
positive = st.floats(1e-3, 20, allow_nan=False, allow_infinity=False)
#: each function's parameters: (strategy, how skfuzzy takes them: a list or separate arguments)
ARGS = {
    "trimf": (st.lists(finite, min_size=3, max_size=3).map(sorted), True),
    "trapmf": (st.lists(finite, min_size=4, max_size=4).map(sorted), True),
    "piecemf": (st.lists(finite, min_size=3, max_size=3).map(sorted), True),
    "gaussmf": (st.tuples(finite, positive), False),
    "gauss2mf": (st.tuples(finite, positive, finite, positive).map(
        lambda p: (min(p[0], p[2]), p[1], max(p[0], p[2]), p[3])), False),
    "gbellmf": (st.tuples(positive, positive, finite), False),
    "sigmf": (st.tuples(finite, finite), False),
    "dsigmf": (st.tuples(finite, finite, finite, finite), False),
    "psigmf": (st.tuples(finite, finite, finite, finite), False),
    "pimf": (st.lists(finite, min_size=4, max_size=4).map(sorted), False),
    "smf": (st.lists(finite, min_size=2, max_size=2).map(sorted), False),
    "zmf": (st.lists(finite, min_size=2, max_size=2).map(sorted), False),
}


def test_every_function_repeated_is_skfuzzy_s_and_every_shape_uses_one():
    assert set(ARGS) == set(skfuzzy_shapes.FUNCTIONS)
    for name in skfuzzy_shapes.FUNCTIONS:
        assert name in SHAPES and hasattr(fuzz, name)


@pytest.mark.parametrize("name", sorted(ARGS))
@settings(max_examples=150, deadline=None)
@given(data=st.data(), lo=finite, width=positive, n=st.integers(2, 400))
def test_bit_for_bit_skfuzzy(name, data, lo, width, n):
    strategy, as_list = ARGS[name]
    p = data.draw(strategy)
    # a universe as a rule file samples it, and the breakpoints themselves (the edge cases)
    x = np.unique(np.r_[np.linspace(lo, lo + width, n), np.asarray(p, dtype=float)])
    ours, theirs = skfuzzy_shapes.FUNCTIONS[name], getattr(fuzz, name)
    args = (list(p),) if as_list else tuple(p)
    with np.errstate(all="ignore"):
        a, b = ours(x, *args), theirs(x, *args)
    assert a.dtype == b.dtype and a.shape == b.shape
    assert np.array_equal(a, b, equal_nan=True), (name, p)


def _shipped_and_good():
    files = sorted((ROOT / "rules").glob("*.yaml")) + sorted((ROOT / "tests" / "fuzzy" / "good_rules").glob("*.yaml"))
    return [f for f in files if skfuzzy_can_hold(load_rules(f))]


@pytest.mark.parametrize("path", _shipped_and_good(), ids=lambda p: p.name)
def test_check_s_smoke_points_are_what_skfuzzy_computes(path):
    spec = load_rules(path)
    x = smoke_points(spec)
    prep = Prepared(spec)
    act = prep.activations(x)
    with np.errstate(all="ignore"):
        ours = outputs_of(prep, x)
    for o in spec.outputs:
        fired = prep.fired(act, o.name)
        if not fired.any():
            continue
        where = {n: v[fired] for n, v in x.items()}
        theirs = compile_spec(spec, only_outputs=[o.name]).compute(where, [o.name])[o.name]
        np.testing.assert_allclose(ours[o.name][fired], np.broadcast_to(theirs, (int(fired.sum()),)),
                                   rtol=0, atol=1e-9 * (o.universe[1] - o.universe[0]))
