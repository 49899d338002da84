"""The grouped Mamdani path (only active terms, only their support) equals the plain one
(every term over the whole universe) for every defuzzifier, shape and input count."""
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.rulefile import load_rules

ROOT = Path(__file__).resolve().parents[2]
FILES = ["rules/paper.yaml", "rules/paper_mom.yaml", "rules/paper_bisector.yaml", "rules/gauss7.yaml",
         "rules/trap7.yaml", "tests/fuzzy/good_rules/two_inputs.yaml"]


@pytest.mark.parametrize("name", FILES)
def test_grouped_equals_plain(name):
    spec = load_rules(ROOT / name)
    ev = Evaluator(spec, path="exact", use_cache=False, held_out=50)
    rng = np.random.default_rng(7)
    x = {v.name: rng.uniform(*v.universe, 600) for v in spec.inputs}
    # include exact no-fire points and term peaks, where several groups meet
    for v in spec.inputs:
        x[v.name][:4] = [v.universe[0], v.universe[1], 0.5 * sum(v.universe), v.universe[0]]
    fast, plain = ev.evaluate(x), ev.exact.plain(x)
    for o in spec.output_names:
        np.testing.assert_allclose(fast[o], plain[o], rtol=0, atol=1e-15)
        assert np.isnan(fast[o]).sum() == np.isnan(plain[o]).sum()
