"""Tuning objectives count cases by the ranking rule: a degraded case with an error against a
solved reference counts by its value; an unusable one, or a degraded one with no reference, by
the penalty."""
from fuzzycloth.tune import records as R
from fuzzycloth.tune.spec import Objective

GMEAN = Objective("error_rms", "gmean", "minimize")
MEAN = Objective("error_rms", "mean", "minimize")


def test_a_saturated_case_with_a_reference_counts_by_its_error():
    recs = [{"outcome": "saturated", "error_rms": 0.04, "saturated_share": 0.13}, {"outcome": "ok", "error_rms": 0.5}]
    assert R.aggregate(recs, MEAN, penalty=10.0) == (0.04 + 0.5) / 2
    assert R.penalised(recs) == 0


def test_unusable_cases_and_degraded_ones_without_a_reference_count_as_the_penalty():
    for bad in ({"outcome": "diverged", "error_rms": 0.001}, {"outcome": "unstable", "error_rms": 0.001},
                {"outcome": "failed"}, {"outcome": "frozen", "error_rms": None}):
        recs = [bad, {"outcome": "ok", "error_rms": 1.0}]
        assert R.aggregate(recs, MEAN, penalty=10.0) == (10.0 + 1.0) / 2, bad
        assert R.penalised(recs) == 1
    assert abs(R.aggregate([{"outcome": "wrong_speed", "error_rms": 0.1}], GMEAN, penalty=10.0) - 0.1) < 1e-12
