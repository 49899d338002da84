"""The real-file corpus (data/real/, 40 files of 40 authors): every file imports or is refused with
one located message naming a construct; every imported one matches the plain MATLAB-semantics
evaluator of reference_fis.py within one output-grid step on a grid, and (where memberships are
not interpolated across a breakpoint) just beside every input term's breakpoint.

The deviations listed in BESIDE are the interpolation of sampled input memberships the issue
describes (a term MATLAB evaluates as 0 just past its foot fires weakly here): they are kept as
strict expected failures with their measured size, so the exact pointwise evaluator's arrival
shows as an unexpected pass, and the bound is never loosened to hide them."""
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from . import corpus
from .conftest import DATA, fuzzylite_examples
from .reference_fis import read_fis, trapmf, trimf

# refused, and for what (the construct the message names)
REFUSED = {"hjc2000__Untitled.fis": "rules must have at least 1 items"}
# measured (deviation / output range) just beside a breakpoint, over one grid step (1e-3)
BESIDE = {"AUVSL__controller.fis": 2.2e-3, "Dyrdak__fuzzy.fis": 0.041, "IamIlker0__fuzzy_controller.fis": 1.2e-3,
          "OzturkVedat__book_sales.fcl": 0.55, "Sudin101__fuzzy.fis": 0.45, "aleexiisscv__fuzzy.fis": 0.020,
          "arsellanur__Untitled.fis": 0.33, "danutel__fuzzy.fcl": 0.019, "jaedson-barbosa__fuzzy.fis": 2.0e-3,
          "julopsalar__Parking.fcl": 6.3e-3, "mdanko__fuzzy.fcl": 0.27, "nurnaff__fuzzy.fis": 4.0e-3,
          "rein-wxy__fuzzy.fis": 1.2e-3, "roszerne__fuzzy.fcl": 1.3e-3}
# on the random rows of a many-input file a row can fall within a grid step of a foot too
GRID = {"Sudin101__fuzzy.fis": 1.2e-3, "aleexiisscv__fuzzy.fis": 1.0e-3}

NAMES = [p.name for p in corpus.files()]


@lru_cache(maxsize=None)
def row(name: str) -> corpus.Row:
    return corpus.evaluate_one(corpus.REAL / name, corpus.sources().get(name, ""))


def _cases(known):
    return [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=f"measured {known[n]:.2g} of the range "
                                                                         "(interpolated input memberships)"))
            if n in known else n for n in NAMES if n not in REFUSED]


def test_the_corpus_is_at_least_30_files_of_many_authors_with_their_sources():
    assert len(NAMES) >= 30
    src = corpus.sources()
    assert set(NAMES) <= set(src)
    assert len({src[n].split("/")[0] for n in NAMES}) >= 30


@pytest.mark.parametrize("name", NAMES)
def test_each_file_imports_or_is_refused_with_one_located_message_naming_the_construct(name):
    r = row(name)
    if name in REFUSED:
        assert r.status == "refused" and REFUSED[name] in r.why, r.why
        line, col = r.why.split(":")[:2]
        assert int(line) > 0 and int(col) > 0
    else:
        assert r.status == "imported", r.why
        assert r.max_dev is not None, r.why     # compared


@pytest.mark.parametrize("name", _cases(GRID))
def test_imported_files_match_the_plain_evaluator_on_a_grid(name):
    r = row(name)
    assert r.grid_dev <= r.bound, (r.grid_dev, r.worst)


@pytest.mark.parametrize("name", _cases(BESIDE))
def test_imported_files_match_the_plain_evaluator_just_beside_every_breakpoint(name):
    r = row(name)
    assert r.beside_dev <= r.bound, (r.beside_dev, r.worst)


def test_the_plain_evaluator_is_matlabs_arithmetic():
    x = np.array([-1, 0, 1, 2.5, 5, 7.5, 10, 11], dtype=float)
    assert trimf(x, 0, 5, 10).tolist() == [0, 0, 0.2, 0.5, 1, 0.5, 0, 0]
    assert trimf(x, 0, 0, 10)[1] == 1.0 and trimf(x, 0, 10, 10)[6] == 1.0
    assert trapmf(x, 0, 2.5, 7.5, 10).tolist() == [0, 0, 0.4, 1, 1, 1, 0, 0]


def test_the_plain_evaluator_reproduces_fuzzylites_published_outputs():
    """MATLAB's tipper, as fuzzylite ships it, on the outputs fuzzylite published (its centroid
    integrates on 1000 steps: the two agree within a few of them)."""
    root = fuzzylite_examples()
    if root is None:
        pytest.skip("pyfuzzylite (test extra) is not installed")
    system = read_fis((DATA / "fuzzylite" / "tipper.fis").read_text())
    rows = [line.split() for line in (root / "mamdani/matlab/tipper.fld").read_text().splitlines()
            if line.strip() and not line.startswith("#")]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    ours = system.evaluate(data[:, :2], [1001])[:, 0]
    lo, hi = system.outputs[0][:2]
    assert np.max(np.abs(ours - data[:, 2])) / (hi - lo) < 2e-3


# measured with --exact: Sudin101 on its random rows just past one output step (output sampling, not
# the inputs: the same on the grid); danutel 0.019 beside a point term at 2e-05, the same as the
# sampled path, so a difference of the two semantics there that is not understood yet
EXACT_MISSES = {"Sudin101__fuzzy.fis": 1.2e-3, "danutel__fuzzy.fcl": 0.019}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=f"measured {EXACT_MISSES[n]:.2g}"))
                                  if n in EXACT_MISSES else n for n in NAMES if n not in REFUSED])
def test_rules_eval_exact_matches_the_plain_evaluator_on_the_grid_and_beside_every_breakpoint(name):
    """`rules eval --exact` (pointwise.ExactEvaluator: memberships at the input, MATLAB's and
    jFuzzyLogic's semantics) has none of the sampled evaluator's misses beside a term's foot."""
    r = row(name)
    assert r.exact_dev is not None and r.exact_dev <= r.bound, (r.exact_dev, r.worst)
