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
