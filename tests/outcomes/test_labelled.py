"""Every case of the labelled set (cases.py) gets the label a physicist gives it."""
import pytest

from .cases import CASES
from .labelled import run


def test_the_set_covers_what_it_must():
    labels = {c["label"] for c in CASES}
    assert {"ok", "diverged", "unstable", "frozen", "saturated", "wrong_speed"} <= labels
    assert len(CASES) >= 30
    assert len({c["name"] for c in CASES}) == len(CASES)
    methods = " ".join(" ".join(c["scene"][1]) for c in CASES)
    for m in ("forward_euler", "symplectic_euler", "implicit_euler", "linear"):
        assert f"stepper.method={m}" in methods
    assert any(c["scene"][0] == "flag" and "stepper.method" not in " ".join(c["scene"][1]) for c in CASES)  # fuzzy
    assert all(c["why"] for c in CASES)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_case_is_labelled_as_a_physicist_would(case):
    r = run(case)
    assert r.outcome.value == case["label"], f"{case['name']}: {r.outcome_reason} -- expected because {case['why']}"
    if "accuracy" in case:
        assert r.accuracy is not None and r.accuracy.value == case["accuracy"], (r.error_relative, case["why"])
    d = r.as_dict()
    assert d["outcome"] == case["label"]
