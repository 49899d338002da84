"""A study killed mid-run (SIGKILL of the whole study, SIGINT of its main process) loses at most the
cases in flight; the rerun ends with every case stored exactly once and recomputes none of the
cases stored before the kill."""
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from study_helpers import cli, write_study

N = 10
BODY = f"""
set: {{stepper.method: implicit_euler, stepper.dt: 0.002, stepper.duration: 0.6, reference.method: none,
       cloth.grid: [5, 5]}}
axes:
  - {{key: forces.damping, linear: {{from: 1, to: {N}, num: {N}}}}}
"""


def _stored(db):
    if not db.exists():
        return {}
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return dict(con.execute("SELECT key, finished FROM cases"))
        finally:
            con.close()
    except sqlite3.OperationalError:
        return {}


def _start(study, out):
    return subprocess.Popen([sys.executable, "-m", "fuzzycloth", "study", str(study), "-o", str(out),
                             "--workers", "1", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _wait_for_some(proc, db, timeout=300):
    t0 = time.time()
    while time.time() - t0 < timeout:
        n = len(_stored(db))
        if 2 <= n:
            return n
        if proc.poll() is not None:
            pytest.fail(f"the study ended before it could be killed: {proc.communicate()}")
        time.sleep(0.05)
    pytest.fail("the study stored nothing in time")


def _check_resumed(study, out, before):
    code, stdout, err = cli("study", study, "-o", out, "--workers", "1", "--quiet")
    assert code == 0, err
    con = sqlite3.connect(out / "study.sqlite")
    total, distinct = con.execute("SELECT count(*), count(DISTINCT key) FROM cases").fetchone()
    after = dict(con.execute("SELECT key, finished FROM cases"))
    con.close()
    assert total == distinct == N
    for key, t in before.items():
        assert after[key] == t, "a case stored before the kill was recomputed"
    assert f"{N - len(before)} computed, {len(before)} from the store" in stdout
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == N + 1


def test_sigkill_mid_run_then_resume(tmp_path):
    study = write_study(tmp_path, BODY)
    out = tmp_path / "out"
    proc = _start(study, out)
    _wait_for_some(proc, out / "study.sqlite")
    os.killpg(proc.pid, signal.SIGKILL)  # the study and its workers, at once
    proc.wait(timeout=60)
    before = _stored(out / "study.sqlite")
    assert 2 <= len(before) < N, "kill the study while some but not all cases are stored"
    _check_resumed(study, out, before)


def test_sigint_mid_run_then_resume(tmp_path):
    study = write_study(tmp_path, BODY)
    out = tmp_path / "out"
    proc = _start(study, out)
    _wait_for_some(proc, out / "study.sqlite")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err and "Traceback" not in err
    before = _stored(out / "study.sqlite")
    assert 2 <= len(before) < N
    _check_resumed(study, out, before)
