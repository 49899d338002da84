"""What a new user meets with `--set`, through the real command line
run from a folder that is not the checkout:

* switching the stepper takes one override: a method that takes no controller ignores the
  section with one located note; `linear` ignores the fuzzy-only keys with one note;
* a path given with --set is relative to the current folder, one inside a file to the file;
* an error in a --set value points at the option, however deep the check that finds it.
"""
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
QUICK = ["--quiet", "--set", "stepper.duration=0.05", "--set", "reference.method=none", "--set", "outputs.plots=[]"]


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})


def _notes(stderr):
    return [line for line in stderr.strip().splitlines() if line]


def _summary(out):
    return json.loads((out / "summary.json").read_text())


# ---------------------------------------------------------------------------
# item 1: one override switches the stepper
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["symplectic_euler", "implicit_euler"])
def test_switching_to_a_method_without_controller_takes_one_override(tmp_path, method):
    out = tmp_path / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", f"stepper.method={method}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    notes = _notes(r.stderr)
    controller = [n for n in notes if "stepper.controller ignored" in n]
    assert len(controller) == 1, notes
    assert controller[0].startswith(f"{FLAG}:") and ": warning: " in controller[0]
    assert f"method '{method}' (set by --set stepper.method={method}) takes no controller" in controller[0]
    s = _summary(out)
    assert s["stepper"] == method and s["steps"] == 5 and s["controller_calibration"] is None


def test_switching_to_linear_uses_its_defaults(tmp_path):
    out = tmp_path / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.method=linear", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ignored = [n for n in _notes(r.stderr) if "ignored: the linear controller" in n]
    assert len(ignored) == 1, r.stderr
    assert ("stepper.controller.rules, stepper.controller.input, stepper.controller.output ignored: the linear "
            "controller (set by --set stepper.method=linear) takes gain (default dt^2/m)") in ignored[0]
    s = _summary(out)
    assert s["stepper"] == "linear" and s["stepper_description"].endswith("(dt^2/m)")
    assert s["controller_calibration"]["ratio"] == pytest.approx(1.0, rel=1e-12)   # gain dt^2/m exactly


def test_shortening_the_run_drops_the_files_later_pictures_with_a_note(tmp_path):
    """paper_flag.yaml asks for cloth pictures at 0.5, 2 and 5 s; --set stepper.duration=0.05
    alone runs, noting that they are ignored."""
    out = tmp_path / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    notes = _notes(r.stderr)
    assert len(notes) == 1 and "cloth time(s) 0.5, 2, 5 s ignored: after the end of the run (0.05 s, set by " \
                               "--set stepper.duration=0.05)" in notes[0], notes


def test_steps_from_the_command_line_replace_the_files_duration(tmp_path):
    out = tmp_path / "out"
    r = cli("run", FLAG, "-o", out, "--quiet", "--set", "reference.method=none", "--set", "outputs.plots=[]",
            "--set", "stepper.steps=3", "--set", "outputs.cloth_times=[]", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    notes = _notes(r.stderr)
    assert len(notes) == 1 and notes[0].startswith(f"{FLAG}:") and notes[0].endswith(
        "warning: stepper.duration ignored: --set stepper.steps=3 gives the length of the run"), notes
    assert _summary(out)["steps"] == 3


def test_a_remaining_error_says_what_to_do(tmp_path):
    small = tmp_path / "small.yaml"
    small.write_text(FLAG.read_text().replace("method: fuzzy", "method: symplectic_euler")
                     .replace("    rules: ../rules/paper.yaml\n", ""))
    r = cli("run", small, *QUICK, "--set", "stepper.method=fuzzy", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = _notes(r.stderr)
    assert len(lines) == 1 and lines[0].startswith("--set stepper.method=fuzzy: method 'fuzzy' needs "
                                                   "stepper.controller.rules"), lines
    assert "e.g. --set stepper.controller.rules=rules/paper.yaml, relative to the current folder" in lines[0]


# ---------------------------------------------------------------------------
# item 2: paths where the user stands; errors at the option
# ---------------------------------------------------------------------------

@pytest.fixture
def workdir(tmp_path):
    """A user's folder with a rules/ of its own (a copy of tri5 under another name)."""
    (tmp_path / "rules").mkdir()
    shutil.copy(ROOT / "rules" / "tri5.yaml", tmp_path / "rules" / "mine.yaml")
    return tmp_path


@pytest.mark.parametrize("option", ["stepper.controller.rules=rules/mine.yaml",
                                    "stepper.controller={rules: rules/mine.yaml}"])
def test_a_rule_file_given_with_set_is_relative_to_the_current_folder(workdir, option):
    out = workdir / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", option, cwd=workdir)
    assert r.returncode == 0, r.stderr
    s = _summary(out)
    assert s["stepper_description"].startswith(f"fuzzy controller {workdir / 'rules' / 'mine.yaml'} (tri5;")


def test_a_rule_file_named_in_a_file_is_relative_to_that_file(workdir):
    out = workdir / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, cwd=workdir)     # ../rules/paper.yaml from configs/, not from here
    assert r.returncode == 0, r.stderr
    assert _summary(out)["stepper_description"].startswith(f"fuzzy controller {ROOT / 'rules' / 'paper.yaml'} (paper;")
    # a config of the user's own, run from the checkout: its path is still relative to it
    (workdir / "configs").mkdir()
    (workdir / "configs" / "flag.yaml").write_text(FLAG.read_text().replace("../rules/paper.yaml", "../rules/mine.yaml"))
    r = cli("run", workdir / "configs" / "flag.yaml", "-o", out, *QUICK, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert _summary(out)["stepper_description"].startswith(f"fuzzy controller {workdir / 'rules' / 'mine.yaml'} (tri5;")


def test_a_missing_rule_file_given_with_set(workdir):
    r = cli("run", FLAG, *QUICK, "--set", "stepper.controller.rules=rules/nope.yaml", cwd=workdir)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = _notes(r.stderr)
    assert len(lines) == 1, lines
    said, _, shipped = lines[0].partition("; or name a shipped rule file by its name alone: ")
    assert said == (f"--set stepper.controller.rules=rules/nope.yaml: rule file 'rules/nope.yaml' not found (looked "
                    f"for {workdir / 'rules' / 'nope.yaml'}; the path is relative to the current folder (a path "
                    "given with --set))"), lines
    assert "paper" in shipped.split(", "), lines   # a shipped name is accepted where a rule path is


@pytest.mark.parametrize("option, expect", [
    ("stepper.duration=1e9", "100000000000 steps is more than the 10000000 allowed"),
    ("stepper.dt=1e-9", "50000000 steps is more than the 10000000 allowed"),
    ("probes.nodes.0=[99, 0]", "probe node [99, 0] is outside the 18 x 16 grid"),
    ("probes.nodes.0.1=16", "probe node [8, 16] is outside the 18 x 16 grid"),
    ("pins.1.node=[0, 0]", "node [0, 0] is pinned twice (also pins[0])"),
    ("pins.0.node=[18, 0]", "pinned node [18, 0] is outside the 18 x 16 grid"),
    ("cloth.axis_i.0=0", "cloth.axis_i must be a non-zero direction"),
    ("cloth.axis_j=[2, 0, 0]", "cloth.axis_i and cloth.axis_j must not be parallel"),
    ("stepper.controller.input=force", "has no input 'force'; its inputs: 'effective_force'"),
    ("stepper.controller.output=dx", "has no output 'dx'; its outputs: 'displacement'"),
    ("initial.displace=[{node: [18, 0], by: [0, 0, 1]}]", "displaced node [18, 0] is outside the 18 x 16 grid"),
    ("initial.displace=[{node: [1, 1], by: [1, 0, 0]}]", "this displacement puts node [1, 1] on node [2, 1]"),
    ("outputs.cloth_times=[0.01, 1]", "cloth time 1 is after the end of the run (0.05 s)"),
    ("stepper.max_strain=-1", "stepper/max_strain must be > 0, got -1"),
])
def test_an_error_in_a_set_value_points_at_the_option(tmp_path, option, expect):
    out = tmp_path / "out"
    out.mkdir()
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", option, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = _notes(r.stderr)
    assert len(lines) == 1 and lines[0].startswith(f"--set {option}: ") and expect in lines[0], lines
    assert list(out.iterdir()) == []


def test_a_grid_set_on_the_command_line_that_leaves_out_the_files_nodes(tmp_path):
    r = cli("run", FLAG, *QUICK, "--set", "cloth.grid=[4, 4]", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = _notes(r.stderr)
    assert len(lines) == 1, lines            # one mistake, one message, at the option
    assert lines[0].startswith("--set cloth.grid=[4, 4]: the 4 x 4 grid (i in 0..3, j in 0..3) has no pinned node "
                               f"[0, 15] (at {FLAG}:"), lines
    assert f"no probe node [8, 7] (at {FLAG}:" in lines[0]


def test_the_same_mistakes_in_the_file_are_located_in_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(FLAG.read_text().replace("  nodes: [[8, 7]]", "  nodes: [[8, 16]]")
                   .replace("../rules/paper.yaml", str(ROOT / "rules" / "paper.yaml")))
    r = cli("run", bad, *QUICK, "--set", "stepper.dt=0.005", cwd=tmp_path)
    lines = _notes(r.stderr)
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"{bad}:"), lines
    assert "probe node [8, 16] is outside the 18 x 16 grid" in lines[0]
