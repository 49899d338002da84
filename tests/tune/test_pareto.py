"""Two objectives: NSGA-II, the Pareto set written as rule files, none dominated by another trial."""
from pathlib import Path

from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.tune.report import write_report
from fuzzycloth.tune.run import best_trials, run_tuning
from fuzzycloth.tune.spec import load_tuning

DATA = Path(__file__).parent / "data"


def test_two_objectives_give_a_pareto_set(tmp_path):
    tuning = load_tuning(DATA / "pareto.yaml")
    assert tuning.sampler == "nsga2" and [o.direction for o in tuning.objectives] == ["minimize", "maximize"]
    result = run_tuning(tuning, tmp_path, progress=False, workers=1)
    front = best_trials(result.study, tuning)
    done = [t for t in result.study.trials if t.state.name == "COMPLETE"]
    assert len(done) == 5 and front
    for t in front:                      # no finished trial is at least as good on both and better on one
        for o in done:
            assert not (o.values[0] <= t.values[0] and o.values[1] >= t.values[1]
                        and (o.values[0] < t.values[0] or o.values[1] > t.values[1]))
    write_report(tuning, result)
    for t in front:
        assert load_rules(tmp_path / "pareto" / f"trial-{t.number:05d}.yaml").name == "pareto"
    assert "## Pareto set" in (tmp_path / "report.md").read_text()
