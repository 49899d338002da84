"""Study files: form and meaning checked, one located message per mistake, through the real CLI;
axes expand as documented."""
import re

import pytest

from fuzzycloth.study.spec import load_study

from study_helpers import DATA, cli, write_study

LOCATED = re.compile(r"^(?P<path>[^:]+\.yaml):(?P<line>\d+):(?P<col>\d+): (?P<msg>.+)$")

BAD = {
    "unknown top-level key": ("axes: []\nmetricz: [outcome]\n", 5, "unknown key 'metricz' (did you mean 'metrics'?)"),
    "two kinds in one axis": ("axes:\n  - {key: stepper.dt, values: [0.01], log: {from: 0.01, to: 0.1, num: 2}}\n",
                              5, "exactly one of"),
    "log range through zero": ("axes:\n  - {key: stepper.dt, log: {from: 0, to: 0.1, num: 3}}\n", 5, "from > 0"),
    # numpy's RuntimeWarning from log10 was printed before the message (found by a new user)
    "log range below zero": ("axes:\n  - {key: stepper.dt, log: {from: -0.001, to: 0.05, num: 4}}\n", 5, "from > 0"),
    "glob matching nothing": ("axes:\n  - {rules: no_such_dir/*.yaml}\n", 5, "no rule file matches"),
    "typo in an axis key": ("axes:\n  - {key: stepper.dtt, values: [0.01]}\n", 5, "did you mean 'dt'"),
    "zip of unequal lengths": ("axes:\n  - zip:\n      - {key: stepper.dt, values: [0.01, 0.02]}\n"
                               "      - {key: forces.damping, values: [1]}\n", 6, "same number of points"),
    "value of the wrong type": ("axes:\n  - {key: stepper.dt, linear: {from: 0.01, to: 0.02, num: two}}\n", 5,
                                "must be a whole number"),
    "variant label used twice": ("axes:\n  - variants:\n      - {label: a}\n      - {label: a}\n", 7, "used twice"),
    "bad override in set": ("set: [stepper.dt]\n", 4, "must read KEY.PATH=VALUE"),
    "metric needed by the report": ("metrics: [outcome]\nreport: {kind: work_precision}\n", 4, "needs the metric"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_malformed_study_gives_one_located_message(tmp_path, name):
    body, line, text = BAD[name]
    path = write_study(tmp_path, body)
    code, out, err = cli("study", path, "-o", tmp_path / "out", "--quiet")
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    m = LOCATED.match(lines[0])
    assert m, lines[0]
    assert m["path"] == str(path) and int(m["line"]) == line, lines[0]
    assert text in m["msg"], lines[0]
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing written


def test_missing_scene_is_located_at_the_scene_entry(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("format: fuzzycloth/study\nversion: 1\nscene: nowhere.yaml\n")
    code, _, err = cli("study", path, "--quiet")
    assert code == 2
    assert err.strip() == f"{path}:3:8: scene 'nowhere.yaml' not found (looked for {tmp_path / 'nowhere.yaml'}; " \
                          "the path is relative to this study file)"


def test_a_scene_given_as_a_study_says_what_it_is(tmp_path):
    code, _, err = cli("study", DATA / "tiny.yaml", "--quiet")
    assert code == 2
    assert "this is a scene config, not a rule file" in err and len(err.strip().splitlines()) == 1


def test_bad_value_in_an_axis_is_reported_before_anything_runs(tmp_path):
    path = write_study(tmp_path, "axes:\n  - {key: stepper.method, values: [leapfrog]}\n")
    code, _, err = cli("study", path, "-o", tmp_path / "out", "--quiet")
    assert code == 2 and "leapfrog" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "results.csv").exists()


def test_axes_expand_as_documented(tmp_path):
    (tmp_path / "r").mkdir()
    for f in ("a.yaml", "b.yaml"):
        (tmp_path / "r" / f).write_text((DATA / "tri3.yaml").read_text())
    path = write_study(tmp_path, """
axes:
  - {key: stepper.dt, linear: {from: 0.01, to: 0.03, num: 3}}
  - {name: d, key: [forces.damping, springs.shear.stiffness], log: {from: 1, to: 100, num: 3}}
  - zip:
      - {key: stepper.duration, values: [0.1, 0.2]}
      - {key: cloth.mass, values: [0.3, 0.6]}
  - {rules: "r/*.yaml"}
""")
    s = load_study(path)
    assert len(s.cases) == 3 * 3 * 2 * 2
    assert s.axis_names == ("stepper.dt", "d", "stepper.duration / cloth.mass", "rules")
    first = s.cases[0]
    assert first.labels == {"stepper.dt": 0.01, "d": 1, "stepper.duration / cloth.mass": "0.1 / 0.3", "rules": "a"}
    assert "stepper.dt=0.01" in first.overrides
    assert "forces.damping=1" in first.overrides and "springs.shear.stiffness=1" in first.overrides
    assert f'stepper.controller.rules="{(tmp_path / "r" / "a.yaml").resolve()}"' in first.overrides
    assert sorted({c.labels["stepper.dt"] for c in s.cases}) == [0.01, 0.02, 0.03]
    assert sorted({c.labels["d"] for c in s.cases}) == [1, 10, 100]


def test_groups_are_crossed_with_the_top_axes(tmp_path):
    path = write_study(tmp_path, """
axes:
  - {key: stepper.dt, values: [0.01, 0.02]}
groups:
  - {name: g1, axes: [{key: forces.damping, values: [1, 2, 3]}]}
  - {name: g2, set: {forces.damping: 0}}
""")
    s = load_study(path)
    assert [c.group for c in s.cases].count("g1") == 6 and [c.group for c in s.cases].count("g2") == 2
    assert all("forces.damping=0" in c.overrides for c in s.cases if c.group == "g2")
