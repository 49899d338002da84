"""Runs and overrides found by a new-user review."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
QUICK = ["--quiet", "--set", "reference.method=none", "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]"]


def cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT)


def test_controller_refusal_is_a_recorded_failure(tmp_path):
    (tmp_path / "rules").mkdir()
    (tmp_path / "configs").mkdir()
    text = (ROOT / "rules" / "paper.yaml").read_text().replace(
        "    resolution: 0.01\n", "    resolution: 0.01\n    out_of_range: error\n", 1)
    (tmp_path / "rules" / "paper.yaml").write_text(text)
    shutil.copy(FLAG, tmp_path / "configs" / "paper_flag.yaml")
    out = tmp_path / "out"
    r = cli("run", tmp_path / "configs" / "paper_flag.yaml", "-o", out, *QUICK)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["outcome"] == "diverged"
    assert "outside its universe [-36, 36]" in s["failure"]["reason"]
    assert s["steps"] == s["failure"]["step"] - 1 and (out / "probes.csv").exists()


def test_set_reads_numbers_like_the_file_does(tmp_path):
    out = tmp_path / "o"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.dt=5e-3", "--set", "stepper.duration=2e-2")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["dt"] == 5e-3 and s["steps"] == 4


def test_set_indexes_lists(tmp_path):
    r = cli("check", FLAG)
    assert r.returncode == 0
    out = tmp_path / "o"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.duration=0.03", "--set", "pins.1.release_at=0.01")
    assert r.returncode == 0, r.stderr
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "pins.5.release_at=0.01")
    assert r.returncode == 2 and "pins is a list of 2; index it with 0..1" in r.stderr


def test_zero_scale_is_rejected():
    r = cli("run", FLAG, *QUICK, "--set", "stepper.controller.input_scale=0")
    assert r.returncode == 2 and "stepper/controller/input_scale must be > 0" in r.stderr


def test_calibration_is_reported_and_warned_about(tmp_path):
    r = cli("run", FLAG, "-o", tmp_path / "a", *QUICK, "--set", "stepper.duration=0.05")
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert abs(s["controller_calibration"]["ratio"] - 1.0) < 0.05   # the rule base is calibrated for dt=0.01, m=0.3
    assert "WARNING" not in r.stdout
    r = cli("run", FLAG, "-o", tmp_path / "b", *QUICK, "--set", "stepper.duration=0.01", "--set", "stepper.dt=0.002")
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert s["controller_calibration"]["ratio"] > 20                # (0.01/0.002)^2 = 25 times too far per step
    assert "WARNING: the cloth moves about" in r.stdout
