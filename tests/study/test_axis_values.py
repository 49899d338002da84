"""One policy for bad axis values, through the real CLI: a value that a case's scene refuses
refuses the whole sweep or study before anything runs (exit 2, nothing written), located where
it was written: the `--set` option of a sweep, the line:col of a study file's value. A Δt
longer than the run's duration is such a value. What a case's scene ignores is warned about
once, as `run` does."""
from pathlib import Path

from study_helpers import DATA, cli, write_study


def _one_message(code, err):
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_a_bad_sweep_value_is_refused_at_its_option(tmp_path):
    for option, words in (("stepper.dt=0.01,abc", "stepper/dt must be a number"),
                          ("cloth.mass=0.3,-1", "cloth/mass must be > 0"),
                          ("stepper.dt=0.01,0.5", "longer than stepper.duration 0.2 s")):
        out = tmp_path / "out"
        code, _, err = cli("sweep", DATA / "tiny.yaml", "--set", option, "-o", out, "--quiet", cwd=tmp_path)
        msg = _one_message(code, err)
        assert msg.startswith(f"--set {option}: ") and words in msg, msg
        assert not out.exists()


def test_a_dt_longer_than_the_duration_is_refused_by_run(tmp_path):
    code, _, err = cli("run", DATA / "tiny.yaml", "--set", "stepper.duration=5", "--set", "stepper.dt=10",
                       "-o", tmp_path / "out", cwd=tmp_path)
    msg = _one_message(code, err)
    assert msg.startswith("--set stepper.dt=10: ") and "longer than stepper.duration 5 s" in msg, msg
    assert not (tmp_path / "out").exists()


def test_a_bad_value_anywhere_in_a_study_file_axis_is_refused_at_its_line(tmp_path):
    study = write_study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.02]}\n"
                                  "  - {key: cloth.mass, values: [0.3, -1]}\n")
    line = Path(study).read_text().splitlines()[5]
    col = line.index("-1") + 1
    for args in (["check", study], ["study", study, "-o", tmp_path / "out", "--quiet"]):
        code, _, err = cli(*args, cwd=tmp_path)
        msg = _one_message(code, err)
        assert msg.startswith(f"{study}:6:{col}: ") and "cloth/mass must be > 0, got -1" in msg, msg
    assert not (tmp_path / "out").exists()


def test_a_combination_of_two_good_values_that_is_bad_refuses_the_study(tmp_path):
    # each value is fine alone; dt 0.5 with duration 0.2 (the last case) is not
    study = write_study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.5]}\n"
                                  "  - {key: stepper.duration, values: [1, 0.2]}\n")
    line = Path(study).read_text().splitlines()[4]
    out = tmp_path / "out"
    code, _, err = cli("study", study, "-o", out, "--quiet", cwd=tmp_path)
    msg = _one_message(code, err)
    assert msg.startswith(f"{study}:5:{line.index('0.5') + 1}: ") and "longer than stepper.duration 0.2 s" in msg, msg
    assert not out.exists()


def test_a_sweep_warns_once_about_a_controller_its_method_ignores(tmp_path):
    code, _, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.controller.input_scale=2", "--set",
                       "stepper.dt=0.01,0.02", "-o", tmp_path / "out", "--quiet", cwd=tmp_path)
    assert code == 0, err
    notes = [line for line in err.splitlines() if "stepper.controller ignored" in line]
    assert len(notes) == 1, err
    assert notes[0].startswith("--set stepper.controller.input_scale=2: warning: "), notes
    assert "method 'symplectic_euler' takes no controller" in notes[0], notes
