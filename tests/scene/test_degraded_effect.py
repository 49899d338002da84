"""What a degraded share cost in accuracy, measured by the run: the rms error of the saturated
(or frozen) nodes against the other free nodes."""
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "study" / "data"


def test_a_saturated_run_measures_the_error_of_its_saturated_nodes_against_the_rest():
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_record
    scene = load_scene(DATA / "tiny.yaml", ["stepper.method=fuzzy", f"stepper.controller.rules={DATA / 'tri3.yaml'}",
                                            "stepper.duration=0.3", "outputs.plots=[]"])
    r = run_record(scene).as_dict()
    assert r["outcome"] == "saturated" and r["saturated_share"] >= 0.1
    sat, rest, total = r["error_rms_saturated"], r["error_rms_not_saturated"], r["error_rms"]
    assert sat > 0 and rest > 0
    # the rms over all nodes (the pinned ones at error 0 included) is no larger than the larger part's
    assert total <= max(sat, rest) * (1 + 1e-9)
    from fuzzycloth.study.ranking import flags
    text = " ".join(flags(r))
    assert f"{sat:.2g} against {rest:.2g}" in text
    assert ("cost accuracy" in text) == (sat > 2 * rest)
