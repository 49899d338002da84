"""Progress bars that tell the truth: a remaining time only once it rests on a measured rate (a
first item that paid for a set-up is not in that rate), "at most" on a bar whose total is an upper
bound, and a run's evaluator build shows its bar (it used to be silent)."""
import io
from pathlib import Path

import pytest

from fuzzycloth import progress as P

DATA = Path(__file__).resolve().parent / "study" / "data"


@pytest.fixture
def clock(monkeypatch):
    now = [0.0]
    monkeypatch.setattr("tqdm.std.time", lambda: now[0])     # the clock tqdm gives each bar
    return now


def _bar(**kw):
    return P.Bar(total=100, desc="work", file=io.StringIO(), mininterval=0, miniters=1, **kw)


def test_no_remaining_time_until_the_rate_is_measured_then_the_measured_one(clock):
    b = _bar()
    clock[0] = 600.0
    b.update(1)                  # the first item also paid for a ten-minute set-up
    assert "left" not in str(b) and "measuring the rate" in str(b)
    clock[0] += 1.0
    b.update(1)                  # one item after the first: not yet MEASURED_AFTER
    assert "left" not in str(b)
    for _ in range(3):
        clock[0] += 1.0
        b.update(1)              # then one item a second
    text = str(b)
    assert "01:35 left" in text, text    # 95 items at the measured 1 item/s, not at 5 items in 603 s
    assert "1.00it/s" in text
    b.close()


def test_an_upper_bound_total_says_at_most(clock):
    b = _bar(upper_bound=True)
    for _ in range(4):
        clock[0] += 1.0
        b.update(10)
    assert "40/100 it [00:04, at most 00:06 left" in str(b), str(b)     # 60 left at the measured 10 a second
    b.close()


def test_an_iterated_bar_measures_too(clock):
    out = io.StringIO()
    seen = []
    b = P.Bar(range(10), desc="items", file=out, mininterval=0, miniters=1)
    for i in b:
        clock[0] += 100.0 if i == 0 else 1.0
        seen.append(str(b))
    assert "left" not in seen[0] and "left" in seen[-1]


def test_a_run_shows_the_evaluator_build_bar(monkeypatch):
    """`run` (run_scene, simulate) asks the evaluator build for its bar; run_case in a study worker
    (no progress) does not."""
    from fuzzycloth.scene import build as B
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_case, simulate

    asked = []

    class Stop(Exception):
        pass

    class Recording:
        def __init__(self, spec, **kw):
            asked.append(kw.get("progress", False))
            raise Stop

    monkeypatch.setattr(B, "_evaluator_class", lambda: Recording)
    scene = load_scene(DATA / "tiny.yaml", ["stepper.method=fuzzy", f"stepper.controller.rules={DATA / 'tri3.yaml'}",
                                            "reference.method=none"])
    with pytest.raises(Stop):
        simulate(scene, progress=True)
    with pytest.raises(Stop):
        run_case(scene)
    assert asked == [True, False]


def test_a_finished_bar_shows_its_time_and_no_remaining_time(clock):
    b = _bar()
    for _ in range(10):
        clock[0] += 1.0
        b.update(10)
    assert str(b).endswith("100/100 it [00:10]"), str(b)
    b.close()


def test_a_tuning_shows_its_baseline_phase(monkeypatch, tmp_path):
    """The baselines' cases (a reference solution and a run each) are a phase of their own before
    the first trial: the tuning passes its progress flag to them (they used to run silent)."""
    from fuzzycloth.tune import run as T
    from fuzzycloth.tune.spec import load_tuning

    class Stop(Exception):
        pass

    asked = []

    def evaluate(cases, tuning, out, ex, name, axis_names, progress=False):
        asked.append((name, progress))
        raise Stop

    monkeypatch.setattr(T, "evaluate", evaluate)
    tuning = load_tuning(Path(__file__).resolve().parents[1] / "configs" / "tuning" / "sanity.yaml")
    assert tuning.baselines
    with pytest.raises(Stop):
        T.run_tuning(tuning, tmp_path, trials=1, workers=1, progress=True)
    assert asked == [("sanity-baselines", True)]
