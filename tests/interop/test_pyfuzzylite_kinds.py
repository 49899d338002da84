"""Sugeno, Tsukamoto and other Mamdani operators against pyfuzzylite (an independent engine, GPL:
a test dependency only): fuzzylite's own Takagi-Sugeno and Tsukamoto examples against their
published .fld outputs, and exported systems of every implication, aggregation and weighted
defuzzifier against pyfuzzylite's evaluation of the exported .fll."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy import pointwise as pw
from fuzzycloth.fuzzy.formats.evaldata import evaluate_file
from fuzzycloth.fuzzy.operators import S_NORMS
from fuzzycloth.fuzzy.rulefile import check_rules, load_rules
from fuzzycloth.fuzzy.spec import FuzzySystemSpec, Is, Or, Rule, Term, Variable

from .conftest import ROOT, fuzzylite_examples
from .test_pyfuzzylite import pyfuzzylite_outputs

fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite (test extra) is not installed")
EXAMPLES = fuzzylite_examples()
KIND_FILES = sorted((EXAMPLES / "takagi_sugeno").rglob("*.fll")) + sorted((EXAMPLES / "tsukamoto").rglob("*.fll")) \
    if EXAMPLES else []
PUBLISHED_BOUND = 1e-3      # of the output range


@pytest.mark.parametrize("path", KIND_FILES, ids=lambda p: p.stem)
def test_fuzzylites_sugeno_and_tsukamoto_examples_match_their_published_outputs(path):
    try:
        report = check_rules(path)
    except InputError as e:
        pytest.skip(f"refused: {e.problems[0].message[:100]}")   # counted in the next test
    cmp = evaluate_file(report.spec, path.with_suffix(".fld"), outside="clip")
    assert cmp.rows > 0 and cmp.max_rel
    assert max(cmp.max_rel.values()) <= PUBLISHED_BOUND, cmp.describe()
    assert sum(cmp.nan_mismatch.values()) == 0, cmp.describe()


def test_how_many_sugeno_and_tsukamoto_examples_import():
    """The count of fuzzylite's Takagi-Sugeno and Tsukamoto examples that import (all refused
    before Sugeno systems were read; 17 before inputs without terms, repeated labels, hedged
    conclusions, lock-previous, Sugeno Function terms and infinite Tsukamoto values were): all."""
    imported = []
    for p in KIND_FILES:
        try:
            check_rules(p)
            imported.append(p.stem)
        except InputError:
            pass
    assert len(KIND_FILES) == 22 and len(imported) == 22, sorted(set(p.stem for p in KIND_FILES) - set(imported))


def _tsukamoto() -> FuzzySystemSpec:
    x = Variable("x", "input", (0.0, 10.0), 101, (Term("lo", "trimf", (-10.0, 0.0, 10.0)),
                                                  Term("hi", "trimf", (0.0, 10.0, 20.0)),
                                                  Term("mid", "gaussmf", (5.0, 2.0))))
    y = Variable("y", "output", (0.0, 1.0), 1001, (Term("up", "sigmf", (0.5, 10.0)), Term("s", "smf", (0.1, 0.9)),
                                                   Term("z", "zmf", (0.2, 0.8))), defuzzify="wtaver")
    rules = (Rule(Is("x", "lo"), (Is("y", "z"),)), Rule(Is("x", "hi"), (Is("y", "s"),)),
             Rule(Or(Is("x", "mid"), Is("x", "hi")), (Is("y", "up"),), weight=0.6))
    return FuzzySystemSpec("tsuka", (x,), (y,), rules, kind="tsukamoto", aggregation="sum")


def _variants():
    paper = load_rules(ROOT / "rules" / "paper.yaml")
    sugeno = load_rules(ROOT / "rules" / "paper_sugeno.yaml")
    out = [(f"paper-{imp}-{agg}", replace(paper, implication=imp, aggregation=agg))
           for imp in ("min", "product") for agg in S_NORMS if (imp, agg) != ("min", "max")]
    out += [("paper_sugeno-wtsum", replace(sugeno, outputs=(replace(sugeno.outputs[0], defuzzify="wtsum"),))),
            ("paper_sugeno-max", replace(sugeno, aggregation="max")), ("paper_sugeno", sugeno),
            ("tsukamoto", _tsukamoto())]
    return out


@pytest.mark.parametrize("name, spec", _variants(), ids=lambda v: v if isinstance(v, str) else "")
def test_exported_fll_of_every_operator_agrees_withpyfuzzylite_outputs(name, spec):
    v = spec.inputs[0]
    x = {v.name: np.linspace(*v.universe, 601)[1:-1]}
    ours = pw.evaluate(spec, x)
    theirs = pyfuzzylite_outputs(spec, x)
    for o in spec.outputs:
        a, b = ours[o.name], theirs[o.name]
        ok = np.isfinite(a) & np.isfinite(b)
        assert np.array_equal(np.isfinite(a), np.isfinite(b)), name
        # Mamdani: one output grid step (fuzzylite integrates by the midpoint rule); weighted: rounding
        h = (o.universe[1] - o.universe[0]) * (1.0 / (o.points - 1) if spec.kind == "mamdani" else 1e-12)
        worst = float(np.max(np.abs(a[ok] - b[ok])))
        assert worst <= h, f"{name}: max |fuzzycloth - pyfuzzylite| = {worst:.3g} > {h:.3g}"


def test_the_operator_comparison_is_not_vacuous():
    """Another aggregation moves pyfuzzylite's outputs beyond the bound: the names written are read."""
    spec = replace(load_rules(ROOT / "rules" / "paper.yaml"), implication="product", aggregation="sum")
    x = {"effective_force": np.linspace(-35, 35, 301)}
    ours = pw.evaluate(spec, x)["displacement"]
    theirs = pyfuzzylite_outputs(replace(spec, aggregation="max"), x)["displacement"]
    assert np.max(np.abs(ours - theirs)) > 10 * 0.024 / 2400
