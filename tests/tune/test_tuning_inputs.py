"""Bad values in a tuning file's training and validation axes, through the real CLI: refused
before any trial runs (exit 2, nothing written), located at the value's line:col, as a study
file's are; not run as a failed case in every trial."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TINY = ROOT / "tests" / "study" / "data" / "tiny.yaml"


def _cli(*args, cwd):
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                       cwd=cwd, timeout=600)
    return p.returncode, p.stdout, p.stderr


def _tuning(tmp_path, training_axis, validation_axis):
    f = tmp_path / "t.yaml"
    f.write_text(f"""format: fuzzycloth/tune
version: 1
rules: {ROOT}/rules/paper.yaml
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 8]}}
training:
  scene: {TINY}
  axes:
    - {training_axis}
validation:
  scene: {TINY}
  set: {{stepper.duration: 2}}
  axes:
    - {validation_axis}
objective: {{metric: error_rms}}
non_ok: {{penalty: 10.0}}
""")
    return f


def test_a_bad_value_in_a_tuning_files_axes_is_refused_at_its_line(tmp_path):
    for training, validation, line, value, words in (
            ("{key: cloth.mass, values: [0.3, -1]}", "{key: stepper.dt, values: [0.01, 0.02]}", 10, "-1",
             "cloth/mass must be > 0, got -1"),
            ("{key: cloth.mass, values: [0.3, 0.4]}", "{key: stepper.dt, values: [0.01, 5]}", 15, "5]",
             "stepper.dt 5 s is longer than stepper.duration 2 s")):
        f = _tuning(tmp_path, training, validation)
        col = f.read_text().splitlines()[line - 1].index(value) + 1
        for args in (["check", f], ["tune", f, "-o", tmp_path / "out", "--quiet"]):
            code, _, err = _cli(*args, cwd=tmp_path)
            assert code == 2 and "Traceback" not in err, err
            assert len(err.strip().splitlines()) == 1, err
            assert err.startswith(f"{f}:{line}:{col}: ") and words in err, err
        assert not (tmp_path / "out").exists()
