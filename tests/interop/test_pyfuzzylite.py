"""Every exported .fll loads in pyfuzzylite (an independent engine) and evaluates, on a grid, to
fuzzycloth's outputs within the stated bound.

The bound: one step of the output universe, h = range / (points - 1). fuzzycloth defuzzifies
skfuzzy's sampled set on `points` grid points; fuzzylite integrates its analytic set by the
midpoint rule on `points - 1` cells (the exported resolution); both locate the centroid,
bisector or maximum to within one such step (inputs: skfuzzy interpolates the terms between
the input grid points, fuzzylite evaluates them exactly; on these systems that is far below h).
pyfuzzylite 8 has no .fis or FCL importer, so exported .fis/.fcl are checked by reading them
back (test_formats.py) and only the .fll goes through pyfuzzylite.
"""
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.formats import render
from fuzzycloth.fuzzy.rulefile import load_rules

from .conftest import DATA, ROOT

fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite (test extra) is not installed")

SYSTEMS = sorted((ROOT / "rules").glob("*.yaml")) + [ROOT / "tests/fuzzy/good_rules/two_inputs.yaml"] + \
    [p for p in sorted(DATA.rglob("*")) if p.suffix in (".fis", ".fcl") and p.stem != "tank"
     and p.parent.name != "real"]   # data/real: test_real_corpus.py


def pyfuzzylite_outputs(spec, x: dict) -> dict:
    engine = fl.FllImporter().from_string(render(spec, ".fll"))
    for v in spec.inputs:
        engine.input_variable(v.name).value = x[v.name]
    engine.process()
    return {o.name: np.asarray(engine.output_variable(o.name).value, dtype=float) for o in spec.outputs}


@pytest.mark.parametrize("path", SYSTEMS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_exported_fll_agrees_with_pyfuzzylite_within_one_output_step(path):
    spec = load_rules(path)
    n = 401 if len(spec.inputs) == 1 else 41
    grids = np.meshgrid(*[np.linspace(*v.universe, n) for v in spec.inputs], indexing="ij")
    x = {v.name: g.ravel() for v, g in zip(spec.inputs, grids)}
    ours = Evaluator(spec)(**x)
    theirs = pyfuzzylite_outputs(spec, x)
    for o in spec.outputs:
        a, b = np.asarray(ours[o.name], dtype=float), theirs[o.name]
        assert np.array_equal(np.isnan(a), np.isnan(b)), f"{o.name}: NaN where no rule fires differs"
        h = (o.universe[1] - o.universe[0]) / (o.points - 1)
        worst = float(np.nanmax(np.abs(a - b)))
        assert worst <= h, f"{path.name} {o.name} ({o.defuzzify}): max |fuzzycloth - pyfuzzylite| = {worst:.3g} > h = {h:.3g}"


def test_the_bound_is_not_vacuous():
    """A changed term moves pyfuzzylite's outputs far beyond the bound (the comparison can fail)."""
    spec = load_rules(DATA / "fuzzylite" / "tipper.fis")
    x = {"service": np.linspace(0, 10, 41), "food": np.full(41, 5.0)}
    text = render(spec, ".fll").replace("term: average Triangle 10 15 20", "term: average Triangle 10 16 20")
    engine = fl.FllImporter().from_string(text)
    for k, v in x.items():
        engine.input_variable(k).value = v
    engine.process()
    d = np.abs(Evaluator(spec)(**x)["tip"] - engine.output_variable("tip").value)
    assert d.max() > 10 * 30 / 1000
