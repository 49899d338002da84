"""Words of the tuning report on a study built in memory: scores in trials.csv to significant
digits, a trial cut short said to be interrupted, no importances from too few trials, and a
goal's missing ratio explained."""
import csv
import io
from types import SimpleNamespace

import optuna
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState, create_trial

from fuzzycloth.tune import report


def _tuning():
    o = SimpleNamespace(metric="error_rms", aggregate="median", direction="minimize",
                        describe=lambda: "median of error_rms over the cases (minimize)")
    return SimpleNamespace(objectives=[o])


def _study(n_complete: int, extra=()):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study()
    dist = {"a": FloatDistribution(0.0, 1.0)}
    for k in range(n_complete):
        study.add_trial(create_trial(value=10.000000000000002 + k, params={"a": k / (n_complete + 1)},
                                     distributions=dist))
    for t in extra:
        study.add_trial(t)
    return study


def test_scores_have_significant_digits_and_a_cut_short_trial_says_interrupted():
    cut = create_trial(state=TrialState.FAIL, params={"a": 0.5}, distributions={"a": FloatDistribution(0.0, 1.0)})
    refused = create_trial(state=TrialState.FAIL, params={"a": 0.2}, distributions={"a": FloatDistribution(0.0, 1.0)},
                           user_attrs={"failure": "x.yaml:3:4: bad term"})
    rows = list(csv.DictReader(io.StringIO(report._trials_csv(_tuning(), _study(2, [cut, refused])))))
    assert rows[0]["error_rms_median"] == "10" and rows[1]["error_rms_median"] == "11", rows
    assert rows[2]["state"] == "FAIL" and rows[2]["failure"].startswith("interrupted"), rows[2]
    assert rows[3]["failure"] == "x.yaml:3:4: bad term", rows[3]
    assert report.interrupted(cut) and not report.interrupted(refused)


def test_importances_from_too_few_trials_are_not_given():
    few = report.importances(_tuning(), _study(3))
    assert len(few) == 1 and "too few trials for importances: 3 finished" in few[0], few
    assert f"{report.IMPORTANCE_TRIALS} or more" in few[0]
    enough = report.importances(_tuning(), _study(report.IMPORTANCE_TRIALS))
    assert any(line.startswith("| a | ") for line in enough), enough


def test_a_goal_without_a_ratio_says_why():
    assert report._ratio_text(1.0, 2.0, 0.5) == "x0.5"
    assert "not ok" in report._ratio_text(None, 2.0, None)
    assert "baseline's case has no value" in report._ratio_text(1.0, None, None)
    assert "baseline's value is 0" in report._ratio_text(1.0, 0.0, None)


def test_the_convergence_plot_of_equal_scores_warns_of_nothing(tmp_path):
    """Scores equal up to float noise (10 and 10.000000000000002) made matplotlib warn of
    'identical low and high ylims' on the log axis."""
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    tuning = _tuning()
    tuning.name, tuning.constraint = "t", False
    study = _study(0)
    dist = {"a": FloatDistribution(0.0, 1.0)}
    for v in (10.0, 10.000000000000002):
        study.add_trial(create_trial(value=v, params={"a": 0.3}, distributions=dist))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = report.convergence_plot(tuning, study, tmp_path / "convergence.png")
    assert path.stat().st_size > 0
