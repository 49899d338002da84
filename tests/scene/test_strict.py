"""`run --strict` through the real CLI: an ok run whose accuracy is below --min-accuracy fails."""
import subprocess
import sys
from pathlib import Path

TINY = Path(__file__).resolve().parents[1] / "study" / "data" / "tiny.yaml"
# symplectic Euler on the tiny cloth for 0.4 s: at dt 0.04 the outcome is ok with accuracy poor
# (rms error 0.19 of the reference's motion), at dt 0.01 fair (0.044)
BASE = ["run", str(TINY), "--set", "stepper.duration=0.4", "--set", "outputs.plots=[]", "--quiet", "--strict"]


def _run(tmp_path, name, *extra):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *BASE, "-o", str(tmp_path / name), *extra],
                          capture_output=True, text=True, timeout=600)


def test_strict_fails_an_ok_run_below_the_least_accuracy(tmp_path):
    poor = _run(tmp_path, "a", "--set", "stepper.dt=0.04")
    assert "accuracy              poor" in poor.stdout
    assert poor.returncode == 1, poor.stdout + poor.stderr
    assert "--strict: the accuracy is poor" in poor.stderr and "below fair" in poor.stderr
    assert "Traceback" not in poor.stderr
    allowed = _run(tmp_path, "b", "--set", "stepper.dt=0.04", "--min-accuracy", "poor")
    assert allowed.returncode == 0, allowed.stderr
    fair = _run(tmp_path, "c", "--set", "stepper.dt=0.01")
    assert fair.returncode == 0, fair.stderr
    stricter = _run(tmp_path, "d", "--set", "stepper.dt=0.01", "--min-accuracy", "accurate")
    assert stricter.returncode == 1 and "below accurate" in stricter.stderr
    # no reference: nothing speaks for accuracy, the outcome alone decides
    unjudged = _run(tmp_path, "e", "--set", "stepper.dt=0.04", "--set", "reference.method=none")
    assert unjudged.returncode == 0, unjudged.stderr
