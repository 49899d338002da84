"""The sanity tuning at a small budget (CI): the paper's seven terms on the flag at dt = 0.01 must
come within 1.5x of symplectic Euler's rms error, since a design on the line dt^2/m * F is in the
search space. The starting design is far from it (its inputs are clipped), so passing needs the search."""
from pathlib import Path

import pytest

from fuzzycloth.tune import records as R
from fuzzycloth.tune.report import write_report
from fuzzycloth.tune.run import best_trials, run_tuning
from fuzzycloth.tune.spec import load_tuning

DATA = Path(__file__).parent / "data"


def test_small_budget_sanity_tuning_reaches_symplectic_euler(tmp_path):
    tuning = load_tuning(DATA / "sanity_ci.yaml")
    result = run_tuning(tuning, tmp_path, progress=False)
    (best,) = best_trials(result.study, tuning)
    (sym,) = result.baselines["training"]["symplectic_euler"]
    assert R.is_ok(sym)
    target = R.value(sym, "error_rms")
    base = next(t for t in result.study.trials if t.user_attrs.get("role") == "starting design")
    assert base.values[0] > 1.5 * target                      # the starting design is not already there
    assert best.values[0] <= 1.5 * target, (best.values[0], target)
    (row,) = result.training_rows[f"trial {best.number}"]    # the stored case of the best trial agrees
    assert R.is_ok(row) and R.value(row, "error_rms") == pytest.approx(best.values[0], rel=1e-12)
    files, _ = write_report(tuning, result)
    text = (tmp_path / "report.md").read_text()
    assert "symplectic euler" in text and (tmp_path / "best.yaml").is_file() and (tmp_path / "convergence.png").is_file()
    from fuzzycloth.fuzzy.rulefile import load_rules
    assert load_rules(tmp_path / "best.yaml").name == "sanity_ci"   # a valid rule file with its header
