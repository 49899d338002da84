"""A tuning killed with SIGKILL and run again continues from its stored trials."""
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import optuna

DATA = Path(__file__).parent / "data"


def _finished(db: Path) -> dict:
    """trial number -> (state, value, completion time) of the finished trials in tune.sqlite."""
    if not db.exists():
        return {}
    try:
        con = sqlite3.connect(str(db), timeout=5)
        rows = con.execute("SELECT t.number, t.state, v.value, t.datetime_complete FROM trials t "
                           "LEFT JOIN trial_values v ON v.trial_id = t.trial_id "
                           "WHERE t.state IN ('COMPLETE', 'FAIL')").fetchall()
        con.close()
    except sqlite3.Error:
        return {}
    return {n: (s, v, c) for n, s, v, c in rows}


def _tune(out, trials, **kw):
    cmd = [sys.executable, "-m", "fuzzycloth", "tune", str(DATA / "resume.yaml"), "-o", str(out),
           "--trials", str(trials), "--workers", "1", "--quiet"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)


def test_sigkill_then_rerun_continues_from_the_stored_trials(tmp_path):
    out = tmp_path / "tuning"
    db = out / "tune.sqlite"
    p = _tune(out, 6)
    deadline = time.time() + 300
    while time.time() < deadline and len([v for v in _finished(db).values() if v[0] == "COMPLETE"]) < 2:
        if p.poll() is not None:
            break
        time.sleep(0.2)
    assert p.poll() is None, "the tuning ended before it could be killed: " + p.stderr.read()[-2000:]
    os.killpg(p.pid, signal.SIGKILL)        # the tuning and its worker processes, at once
    p.wait()
    before = _finished(db)
    assert len(before) >= 2

    q = _tune(out, 6)
    stdout, stderr = q.communicate(timeout=600)
    assert q.returncode == 0, stderr[-3000:]
    assert "did not finish" in stderr            # the folder's marker says the last run was killed
    after = _finished(db)
    for n, rec in before.items():                # every trial finished before the kill is kept as it was
        assert after[n] == rec
    study = optuna.load_study(study_name="resume", storage=f"sqlite:///{db}")
    counted = [t for t in study.trials if t.state.is_finished() and not t.user_attrs.get("interrupted")]
    assert len(counted) == 6                     # the budget counts the stored trials: not six new ones
    assert max(before) < max(t.number for t in counted)
    names = set(study.trials[0].params)
    interrupted = [t for t in study.trials if t.user_attrs.get("interrupted") and set(t.params) == names]
    for t in interrupted:                        # a trial the kill cut short was run again with its parameters
        assert any(u.params == t.params and u.state.name == "COMPLETE" for u in counted)
    assert (out / "best.yaml").is_file() and (out / "report.md").is_file()
