"""Study files and study options as untrusted input, through the real CLI: a file cannot choose
where the study connects (a Dask scheduler can run code in the client), the work a file asks
for is bounded before it starts, user text in a name cannot break a message or a path, and a
bad worker count is one located message. Each: exit 2, no traceback, nothing written."""
import socket
import threading
from pathlib import Path

import pytest

from study_helpers import DATA, cli, write_study


class Listener:
    """A local listening socket that records whether anything connected to it."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(4)
        self.sock.settimeout(0.2)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.connections = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._accept, daemon=True)
        self._thread.start()

    def _accept(self):
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            self.connections += 1
            conn.close()

    def close(self):
        self._stop.set()
        self._thread.join(timeout=5)
        self.sock.close()


@pytest.fixture
def listener():
    lst = Listener()
    yield lst
    lst.close()


def _one_message(code, err):
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("command", ["study", "check"])
def test_a_scheduler_in_a_study_file_is_refused_and_never_contacted(tmp_path, listener, command):
    study = write_study(tmp_path, f"axes:\n  - {{key: stepper.dt, values: [0.01, 0.02]}}\n"
                                  f"scheduler: {listener.address}\n")
    out = tmp_path / "out"
    args = [command, study] + (["-o", out, "--quiet"] if command == "study" else [])
    code, _, err = cli(*args, cwd=tmp_path, timeout=120)
    msg = _one_message(code, err)
    assert msg.startswith(f"{study}:6:1: "), msg      # located at the key
    assert "--scheduler" in msg and "command line" in msg and "run code" in msg, msg
    assert listener.connections == 0
    assert not out.exists()


def test_a_scheduler_in_a_tuning_file_is_refused_and_never_contacted(tmp_path, listener):
    root = Path(__file__).resolve().parents[2]
    for where, text in (("top", f"scheduler: {listener.address}\n"),
                        ("training", "")):
        training = f"  scheduler: {listener.address}\n" if where == "training" else ""
        f = tmp_path / f"{where}.yaml"
        f.write_text(f"""format: fuzzycloth/tune
version: 1
rules: {root}/rules/paper.yaml
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 8]}}
training:
  scene: {DATA / 'tiny.yaml'}
{training}objective: {{metric: error_rms}}
non_ok: {{penalty: 10.0}}
{text}""")
        code, _, err = cli("tune", f, "-o", tmp_path / f"out-{where}", "--quiet", cwd=tmp_path, timeout=120)
        msg = _one_message(code, err)
        line = 9 if where == "training" else 11
        assert msg.startswith(f"{f}:{line}:"), msg
        assert "--scheduler" in msg and "command line" in msg, msg
        assert not (tmp_path / f"out-{where}").exists()
    assert listener.connections == 0


# -- work bounded before it starts ------------------------------------------------------------
def test_a_huge_log_axis_is_refused_at_its_num_before_any_point_is_made(tmp_path):
    study = write_study(tmp_path, "axes:\n  - {key: stepper.dt, log: {from: 0.001, to: 0.05, num: 1000000000000}}\n")
    for args in (["check", study], ["study", study, "-o", tmp_path / "out", "--quiet"]):
        code, _, err = cli(*args, cwd=tmp_path, timeout=300)
        msg = _one_message(code, err)
        assert msg.startswith(f"{study}:5:"), msg
        col = int(msg.split(":")[2])
        assert Path(study).read_text().splitlines()[4][col - 1:].startswith("1000000000000}"), msg  # at num's value
        assert "study_cases" in msg and "FUZZYCLOTH_LIMIT_STUDY_CASES" in msg, msg
    assert not (tmp_path / "out").exists()


def _cli_env(*args, cwd, **env):
    import os
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                       cwd=cwd, env=dict(os.environ, **env), timeout=300)
    return p.returncode, p.stdout, p.stderr


def test_the_case_count_is_bounded_from_the_axes_lengths(tmp_path):
    study = write_study(tmp_path, "axes:\n  - {key: stepper.dt, linear: {from: 0.001, to: 0.05, num: 1000}}\n"
                                  "  - {key: forces.damping, linear: {from: 1, to: 5, num: 1000}}\n")
    code, _, err = cli("check", study, cwd=tmp_path, timeout=300)
    msg = _one_message(code, err)
    assert msg.startswith(f"{study}:4:1: ") and "case count" in msg and " 1000000 cases" in msg, msg
    assert "FUZZYCLOTH_LIMIT_STUDY_CASES" in msg, msg
    # the limit in force is the environment's, counted over the groups too
    study = write_study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.02]}\n"
                                  "groups:\n  - {name: a, axes: [{key: forces.damping, values: [1, 2, 3]}]}\n"
                                  "  - {name: b}\n")
    code, _, err = _cli_env("check", study, cwd=tmp_path, FUZZYCLOTH_LIMIT_STUDY_CASES="7")
    msg = _one_message(code, err)
    assert " 8 cases" in msg and "summed over its groups" in msg, msg
    code, out, err = _cli_env("check", study, cwd=tmp_path, FUZZYCLOTH_LIMIT_STUDY_CASES="8")
    assert code == 0 and "8 case(s)" in out, err


def test_one_scene_listed_a_thousand_times_is_checked_in_linear_time(tmp_path):
    scenes = ", ".join([str(DATA / "tiny.yaml")] * 1000)
    study = tmp_path / "s.yaml"
    study.write_text(f"format: fuzzycloth/study\nversion: 1\nscene: [{scenes}]\n"
                     "axes:\n  - {key: stepper.dt, linear: {from: 0.001, to: 0.05, num: 60}}\n")
    # the subprocess timeout is a hang guard only (the quadratic lookup took minutes here)
    code, out, err = cli("check", study, cwd=tmp_path, timeout=240)
    assert code == 0, err
    assert "60000 case(s)" in out, out


def test_rules_eval_grid_too_large_is_refused_before_the_evaluator_is_built(tmp_path):
    import os
    import subprocess
    import sys
    cache = tmp_path / "cache"
    env = dict(os.environ, FUZZYCLOTH_CACHE=str(cache))
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", "rules", "eval", str(DATA / "tri3.yaml"), "--grid",
                        "1000000000", "-o", str(tmp_path / "g.csv"), "--quiet"], capture_output=True, text=True,
                       env=env, cwd=tmp_path, timeout=300)
    msg = _one_message(p.returncode, p.stderr)
    assert msg.startswith("--grid: ") and "at most" in msg, msg
    assert not cache.exists() or not any(f.is_file() for f in cache.rglob("*")), list(cache.rglob("*"))
    assert not (tmp_path / "g.csv").exists()
    # the same rule file with a grid it allows builds (and caches) its evaluator: the check above can fail
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", "rules", "eval", str(DATA / "tri3.yaml"), "--grid",
                        "3", "-o", str(tmp_path / "g.csv"), "--quiet"], capture_output=True, text=True,
                       env=env, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr
    assert any(f.is_file() for f in cache.rglob("*"))


@pytest.mark.parametrize("workers", ["0", "-1"])
@pytest.mark.parametrize("command", ["study", "sweep", "compare", "tune"])
def test_a_worker_count_below_one_is_refused_at_the_option(tmp_path, command, workers):
    root = Path(__file__).resolve().parents[2]
    target = {"study": [write_study(tmp_path, "axes:\n  - {key: stepper.dt, values: [0.01, 0.02]}\n")],
              "sweep": [DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02"],
              "compare": [DATA / "tiny.yaml", DATA / "tri3.yaml"],
              "tune": [root / "tests" / "tune" / "data" / "sanity_ci.yaml"]}[command]
    code, _, err = cli(command, *target, "-o", tmp_path / "out", f"--workers={workers}", "--quiet", cwd=tmp_path,
                       timeout=300)
    assert code == 2, err
    assert "Traceback" not in err, err
    assert f"argument --workers: must be a whole number >= 1, got '{workers}'" in err, err
    assert not (tmp_path / "out").exists()


# -- user text in names: one located line, no OS error, nothing written elsewhere ---------------
@pytest.mark.parametrize("scene,words", [
    ('"\\n"', "scene '\\n' not found"),
    ('"a\\tb\\rc"', "scene 'a\\tb\\rc' not found"),
    ('"\\x00"', "NUL character"),
    ("a" * 300 + ".yaml", "longer than 255 bytes"),
    ("d/" * 2100 + "x.yaml", "path_chars"),
])
def test_a_scene_name_that_cannot_be_a_file_is_one_located_line(tmp_path, scene, words):
    study = tmp_path / "s.yaml"
    study.write_text(f"format: fuzzycloth/study\nversion: 1\nscene: {scene}\n")
    for args in (["check", study], ["study", study, "-o", tmp_path / "out", "--quiet"]):
        code, _, err = cli(*args, cwd=tmp_path, timeout=300)
        msg = _one_message(code, err)
        assert msg.startswith(f"{study}:3:8: ") and words in msg, msg
        assert len(msg) < 600, msg                     # the name is quoted as an excerpt
    assert not (tmp_path / "out").exists()


def test_a_tuning_file_names_itself_in_its_messages_and_refuses_unusable_paths(tmp_path):
    root = Path(__file__).resolve().parents[2]

    def tuning(rules, scene):
        f = tmp_path / "t.yaml"
        f.write_text(f"""format: fuzzycloth/tune
version: 1
rules: {rules}
free:
  scales:
    - {{variable: effective_force, with: displacement, range: [0.5, 8]}}
training:
  scene: {scene}
objective: {{metric: error_rms}}
non_ok: {{penalty: 10.0}}
""")
        code, _, err = cli("check", f, cwd=tmp_path, timeout=300)
        return f, _one_message(code, err)

    f, msg = tuning(root / "rules" / "paper.yaml", "nosuch.yaml")
    assert msg.startswith(f"{f}:8:10: ") and "relative to this tuning file" in msg and "study" not in msg, msg
    f, msg = tuning('"\\x00"', DATA / "tiny.yaml")
    assert msg.startswith(f"{f}:3:8: ") and "NUL character" in msg, msg


@pytest.mark.parametrize("name", ["..", "."])
def test_a_study_name_of_dots_is_refused_and_nothing_is_written_outside_runs(tmp_path, name):
    study = write_study(tmp_path, f"name: '{name}'\nset: {{reference.method: none, stepper.duration: 0.05}}\n")
    work = tmp_path / "work"
    work.mkdir()
    code, _, err = cli("study", study, "--quiet", cwd=work, timeout=300)
    msg = _one_message(code, err)
    assert msg.startswith(f"{study}:4:7: ") and "not only dots" in msg, msg
    assert list(work.iterdir()) == []
