"""The sweep engine: failing cases recorded, resume without recomputation, case keys that follow
the rule file's content, one reference per physical scene, errors equal to a plain computation."""
import shutil

import numpy as np
import pytest

from fuzzycloth.study.executors import run_study
from fuzzycloth.study.spec import load_study
from fuzzycloth.study.store import Store

from study_helpers import DATA, write_study


def _study(tmp_path, body):
    return load_study(write_study(tmp_path, body))


def test_failing_cases_are_recorded_and_the_study_completes(tmp_path):
    strict = tmp_path / "strict.yaml"   # a rule base that refuses inputs outside its universe
    strict.write_text((DATA / "tri3.yaml").read_text().replace(
        "    resolution: 0.5\n", "    resolution: 0.5\n    out_of_range: error\n", 1))
    s = _study(tmp_path, f"""
axes:
  - name: case
    variants:
      - {{label: fine}}
      - {{label: refused, set: {{stepper.dt: -1}}}}
      - {{label: diverges, set: {{stepper.method: forward_euler, stepper.dt: 0.05, stepper.duration: 20}}}}
      - {{label: controller refuses, set: {{stepper.method: fuzzy, stepper.controller.rules: {strict},
                                             stepper.duration: 5}}}}
""")
    out = run_study(s, tmp_path / "out", workers=2, progress=False)
    by = {r["labels"]["case"]: r for r in out.rows}
    assert by["fine"]["outcome"] == "ok"
    assert by["refused"]["outcome"] == "failed" and "refused" in by["refused"]["outcome_reason"]
    assert "stepper/dt must be > 0" in by["refused"]["outcome_reason"]
    line = next(n for n, t in enumerate(open(s.path).read().splitlines(), 1) if "label: refused" in t)
    assert f"{s.path}:{line}:" in by["refused"]["outcome_reason"]   # located at the value in the study file
    assert by["diverges"]["outcome"] == "diverged" and by["diverges"]["failure"]["step"] < 400
    assert by["controller refuses"]["outcome"] == "diverged"
    assert "refused the observation" in by["controller refuses"]["outcome_reason"]
    with Store(tmp_path / "out" / "study.sqlite") as st:
        assert len(st.keys()) == 4


def test_rerun_skips_finished_cases_and_recomputes_nothing(tmp_path):
    s = _study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.02, 0.04]}\n")
    first = run_study(s, tmp_path / "out", workers=2, progress=False)
    assert first.ran == 3 and first.skipped == 0
    with Store(tmp_path / "out" / "study.sqlite") as st:
        before = st.finished_times()
    again = run_study(s, tmp_path / "out", workers=2, progress=False)
    assert again.ran == 0 and again.skipped == 3
    with Store(tmp_path / "out" / "study.sqlite") as st:
        assert st.finished_times() == before
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
    assert strip(first.rows) == strip(again.rows)
    fresh = run_study(s, tmp_path / "out", workers=1, progress=False, fresh=True)
    assert fresh.ran == 3


def test_case_key_follows_the_rule_files_content(tmp_path):
    rules = tmp_path / "r.yaml"
    rules.write_text((DATA / "tri3.yaml").read_text())
    s = _study(tmp_path, f"set: {{stepper.method: fuzzy, stepper.controller.rules: {rules}}}\n"
                         "axes:\n  - {key: stepper.dt, values: [0.01, 0.02]}\n")
    assert run_study(s, tmp_path / "out", workers=1, progress=False).ran == 2
    assert run_study(s, tmp_path / "out", workers=1, progress=False).ran == 0
    rules.write_text(rules.read_text().replace("defuzzify: centroid", "defuzzify: bisector"))
    assert run_study(s, tmp_path / "out", workers=1, progress=False).ran == 2


def test_one_reference_per_physical_scene(tmp_path):
    s = _study(tmp_path, """
axes:
  - {key: forces.damping, values: [1.0, 3.0]}
  - {key: stepper.dt, values: [0.01, 0.02, 0.05]}
  - name: method
    variants:
      - {label: se, set: {stepper.method: symplectic_euler}}
      - {label: ie, set: {stepper.method: implicit_euler}}
""")
    out = run_study(s, tmp_path / "out", workers=2, progress=False)
    refs = sorted((tmp_path / "out" / "references").glob("*/track.json"))
    assert len(refs) == 2 and len(out.references) == 2
    assert np.allclose(np.load(refs[0].parent / "times.npy"), sorted(set(np.round(np.r_[
        np.arange(0, 21) * 0.01, np.arange(0, 11) * 0.02, np.arange(0, 5) * 0.05], 9))))
    assert all(r["error_rms"] is not None and r["error_rms"] > 0 for r in out.rows)


def test_error_equals_a_plain_computation(tmp_path):
    from fuzzycloth.plant import reference_solution
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import simulate
    s = _study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.02]}\n")
    out = run_study(s, tmp_path / "out", workers=1, progress=False)
    for row in out.rows:
        dt = row["labels"]["stepper.dt"]
        scene = load_scene(DATA / "tiny.yaml", [f"stepper.dt={dt}"])
        res = simulate(scene, progress=False)
        b = build(scene)
        ref = reference_solution(b.model, b.state, res.times, rtol=1e-9, atol=1e-11)
        d = np.linalg.norm(res.positions - ref.positions, axis=2)   # every step, t = 0 included
        assert row["error_rms"] == pytest.approx(float(np.sqrt(np.mean(d ** 2))), rel=1e-5)
        assert row["error_max"] == pytest.approx(float(d.max()), rel=1e-5)
        assert row["error_final"] == pytest.approx(float(np.sqrt(np.mean(d[-1] ** 2))), rel=1e-5)
