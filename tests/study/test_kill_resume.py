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


def _sigint_as_at_a_terminal():
    """In the child before exec: SIGINT's default action, whatever this process has. A process
    that inherits SIGINT ignored starts Python with Ctrl-C ignored, and the study runs to its end
    (exit 0), which no terminal does; one full `pytest -n 2` run saw that in all three Ctrl-C
    tests (which earlier test left SIGINT ignored was not found)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(study, out, workers=1):
    return subprocess.Popen([sys.executable, "-m", "fuzzycloth", "study", str(study), "-o", str(out),
                             "--workers", str(workers), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_sigint_as_at_a_terminal)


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


# Each reference here takes 10 s on the shared 2-core machine (DOP853's step is bound by the fastest
# mode, omega ~ 1,500 rad/s at this stiffness, over 30 s); at the 8x8 grid and stiffness 180 this
# test first used they took 0.6 s, and a faster CI machine finished one within the 1 s wait.
SLOW = """
set: {stepper.method: symplectic_euler, stepper.dt: 0.0005, stepper.duration: 30, cloth.grid: [16, 16],
      springs.structural.stiffness: 1.8e5, springs.shear.stiffness: 1.8e5, reference.method: DOP853}
axes:
  - {key: forces.damping, values: [1, 2, 3, 4]}
"""


@pytest.mark.parametrize("phase", ["references", "cases"])
def test_ctrl_c_stops_the_study_within_2_s(tmp_path, phase):
    """Ctrl-C at a terminal sends SIGINT to the whole process group (the study and its workers),
    while the workers solve the references or run the cases: the study exits within 2 s (it was
    7.8 s), with status 130, its message and no traceback, and leaves no worker behind."""
    study = write_study(tmp_path, SLOW if phase == "references" else BODY)
    out = tmp_path / "out"
    proc = _start(study, out, workers=2)
    if phase == "cases":
        _wait_for_some(proc, out / "study.sqlite")
    else:   # the references (see SLOW) take far longer than this to solve
        t0 = time.time()
        while not (out / "study.sqlite").exists() and time.time() - t0 < 120:
            time.sleep(0.05)
        time.sleep(1.0)
        assert proc.poll() is None and not list(out.glob("references/*/track.json"))
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    assert took < 2.0, f"the study took {took:.2f} s to stop after Ctrl-C"
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):   # nothing of the group is left running
        os.killpg(proc.pid, 0)


def _sleep_then(x):
    time.sleep(x)
    return x


@pytest.mark.parametrize("round_", range(3))
def test_a_hard_stop_leaves_nothing_for_the_exit_hook_to_race(round_):
    """Ctrl-C's hard stop kills the pool's workers. If it returned while the pool's manager thread
    was still winding down, the interpreter's exit hook (concurrent.futures' `_python_exit`) would
    write to the thread's wake-up pipe as the thread closed it: "OSError: [Errno 9] Bad file
    descriptor" with a traceback after the study's message (one CI run, about 1 in 60 interrupts
    here). After the stop, the manager thread is gone and the pool's wake-up pipe is closed, so the
    hook has nothing to write to; and the stop is quick."""
    import concurrent.futures.process as cfp
    from fuzzycloth.study.executors import _Pool
    pool = _Pool(2)
    futs = [pool.submit(_sleep_then, 30.0) for _ in range(4)]
    time.sleep(0.3 + 0.2 * round_)   # the workers are started and busy
    manager = pool.ex._executor_manager_thread
    assert manager is not None and manager.is_alive()
    t0 = time.monotonic()
    pool.stop(hard=True)
    took = time.monotonic() - t0
    assert not manager.is_alive(), "the pool's manager thread outlived the hard stop"
    wakeup = cfp._threads_wakeups.get(manager)
    assert wakeup is None or wakeup._closed, "the pool's wake-up pipe is left open for the exit hook"
    assert took < 1.5, f"the hard stop took {took:.2f} s"
    assert all(f.done() for f in futs)


_POOL = None   # the pool of the test below, inherited by its forked worker


def _half_a_result_then_hang():
    """In the worker: start writing a 1 MB result message, write 1 kB of it, then wait to be killed."""
    import struct
    _POOL.ex._result_queue._writer._send(struct.pack("!i", 1_000_000) + b"x" * 1000)
    time.sleep(60)


@pytest.mark.skipif(__import__("multiprocessing").get_start_method() != "fork",
                    reason="the worker reaches the result pipe through the forked pool")
def test_a_hard_stop_while_a_worker_writes_its_result_does_not_hang():
    """A worker killed half-way through writing its result (a reference track is megabytes) left
    the pool's manager thread waiting for the rest of the message for ever, and the interpreter's
    exit then waited for that thread (found by review: `python` never exited after Ctrl-C). The hard
    stop closes this process's end of the result pipe once the workers are dead."""
    global _POOL
    from fuzzycloth.study.executors import _Pool
    _POOL = pool = _Pool(1)
    try:
        fut = pool.submit(_half_a_result_then_hang)
        time.sleep(1.0)              # the worker has written its half message and sleeps
        manager = pool.ex._executor_manager_thread
        assert manager.is_alive() and not fut.done()
        t0 = time.monotonic()
        pool.stop(hard=True)
        took = time.monotonic() - t0
        assert not manager.is_alive(), "the manager thread still waits for the half-written result"
        assert took < 1.5, f"the hard stop took {took:.2f} s"
        assert fut.done()
    finally:
        _POOL = None
