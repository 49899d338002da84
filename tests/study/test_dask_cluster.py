"""Studies on a real Dask cluster (a `dask scheduler` and `dask worker` processes started in
another folder) that shares no file with the client: the workers cannot open anything in the
study's folder (tests/study/blocked_folder.py), which holds the study, its scene, its rule file
and its output. The client ships each case's typed scene and each reference through Dask; the
results equal the local process pool's. A worker killed mid-study: every case is stored once.
An unreachable scheduler, or one whose workers cannot run fuzzycloth: one message, exit 2,
nothing written."""
import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from fuzzycloth.study.executors import run_study  # noqa: E402
from fuzzycloth.study.spec import load_study  # noqa: E402

from study_helpers import DATA, REPO, cli  # noqa: E402

HERE = Path(__file__).parent
DASK = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
TIMING = {"ms_per_step", "cpu_s", "cpu_s_per_sim_s", "wall_s", "reference", "cost_s_per_step", "cost_s_per_sim_s",
          "cost_spread", "cost_steps", "cost_repeats", "cost_ratio", "cost_ref_s_per_step"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and workers as separate processes, started in `home` (not the study folder)."""

    def __init__(self, home: Path, env: dict):
        self.home, self.env, self.workers = home, env, []
        self.address = f"tcp://127.0.0.1:{_free_port()}"
        self.scheduler = self._spawn([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                      "--port", self.address.rsplit(":", 1)[1], "--no-dashboard"], "scheduler")

    def _spawn(self, cmd, name, env=None):
        log = open(self.home / f"{name}.log", "w")
        return subprocess.Popen(cmd, cwd=self.home, env=env or self.env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)

    def add_worker(self, preload: Path | None = None, env: dict | None = None):
        cmd = [sys.executable, "-m", "distributed.cli.dask_worker", self.address, "--nthreads", "1", "--no-nanny",
               "--no-dashboard", "--local-directory", str(self.home / "dask-scratch")]
        if preload:
            cmd += ["--preload", str(preload)]
        w = self._spawn(cmd, f"worker{len(self.workers)}", env)
        self.workers.append(w)
        return w

    def wait_for(self, n, timeout=180):
        with distributed.Client(self.address, timeout="60s", set_as_default=False) as c:
            c.wait_for_workers(n, timeout=timeout)
            return {addr: pid for addr, pid in c.run(os.getpid).items()}

    def close(self):
        for p in self.workers + [self.scheduler]:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """(study folder the workers cannot see, a running cluster of 2 workers)."""
    root = tmp_path_factory.mktemp("nofs")
    study_dir = root / "study"          # everything of the study: the workers cannot open any of it
    study_dir.mkdir()
    shutil.copy(DATA / "tiny.yaml", study_dir / "tiny.yaml")
    shutil.copy(DATA / "tri3.yaml", study_dir / "tri3.yaml")
    home = root / "elsewhere"           # where the scheduler and workers run
    home.mkdir()
    env = dict(os.environ, FUZZYCLOTH_TEST_BLOCKED=str(study_dir), PYTHONPATH=str(REPO),
               FUZZYCLOTH_CACHE=str(home / "cache"))
    cluster = Cluster(home, env)
    try:
        for _ in range(2):
            cluster.add_worker(HERE / "blocked_folder.py")
        cluster.wait_for(2)
        yield study_dir, cluster
    finally:
        cluster.close()


def _study(folder: Path, body: str):
    path = folder / "s.yaml"
    path.write_text("format: fuzzycloth/study\nversion: 1\nscene: tiny.yaml\n" + body)
    return load_study(path)


def test_workers_that_cannot_see_the_study_folder_give_the_local_results(world):
    study_dir, cluster = world
    with distributed.Client(cluster.address, set_as_default=False) as c:   # the block is real
        with pytest.raises(PermissionError, match="no access to the study folder"):
            c.submit(Path.read_text, study_dir / "tiny.yaml", pure=False).result(timeout=60)
        assert "format" in c.submit(Path.read_text, DATA / "tiny.yaml", pure=False).result(timeout=60)
    study = _study(study_dir, f"""
axes:
  - {{key: stepper.dt, values: [0.01, 0.05]}}
  - name: method
    variants:
      - {{label: se, set: {{stepper.method: symplectic_euler}}}}
      - {{label: fuzzy, set: {{stepper.method: fuzzy, stepper.controller.rules: {study_dir / 'tri3.yaml'}}}}}
      - {{label: fe, set: {{stepper.method: forward_euler, stepper.duration: 3}}}}
""")
    dask = run_study(study, study_dir / "dask", scheduler=cluster.address, progress=False)
    pool = run_study(study, study_dir / "pool", workers=2, progress=False)
    assert len(pool.rows) == len(dask.rows) == 6
    assert {r["outcome"] for r in dask.rows} >= {"ok", "diverged"}, [r["outcome_reason"] for r in dask.rows]
    assert all(r.get("error_rms") is not None for r in dask.rows), [r["outcome_reason"] for r in dask.rows]
    for a, b in zip(pool.rows, dask.rows):
        assert a["key"] == b["key"]
        assert {k: v for k, v in a.items() if k not in TIMING} == {k: v for k, v in b.items() if k not in TIMING}
        assert b["cost_s_per_sim_s"] > 0 and b["cost_spread"] >= 0   # timed in the quiet pass
    # the client stored the references and the records; a rerun on the cluster recomputes nothing
    assert len(list((study_dir / "dask" / "references").glob("*/track.json"))) == 2   # two end times: two physical scenes
    again = run_study(study, study_dir / "dask", scheduler=cluster.address, progress=False)
    assert again.ran == 0 and again.skipped == 6


def _stored_count(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return con.execute("SELECT count(*) FROM cases").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:
        return 0


def test_a_worker_killed_mid_study_every_case_is_stored_once(world):
    study_dir, cluster = world
    n = 8
    study = _study(study_dir, f"""
set: {{stepper.method: implicit_euler, stepper.dt: 0.002, stepper.duration: 0.5, reference.method: none,
       cloth.grid: [5, 5]}}
axes:
  - {{key: forces.damping, linear: {{from: 1, to: {n}, num: {n}}}}}
""")
    before = set(cluster.wait_for(2))
    victim = cluster.add_worker(HERE / "blocked_folder.py")
    pids = cluster.wait_for(3)
    victim_addr = next(a for a, pid in pids.items() if pid == victim.pid)
    out = study_dir / "killed"
    killed = {}

    def kill_when_busy():
        with distributed.Client(cluster.address, set_as_default=False) as c:
            t0 = time.time()
            while time.time() - t0 < 300:
                if c.processing(workers=[victim_addr]).get(victim_addr) and _stored_count(out / "study.sqlite") >= 1:
                    os.kill(victim.pid, signal.SIGKILL)   # mid-case: it has a case running
                    killed["at"] = _stored_count(out / "study.sqlite")
                    return
                time.sleep(0.05)

    t = threading.Thread(target=kill_when_busy)
    t.start()
    res = run_study(study, out, scheduler=cluster.address, progress=False, cost_pass=False)
    t.join()
    assert "at" in killed and killed["at"] < n, "the worker was killed while cases were left"
    assert victim.wait(timeout=30) == -signal.SIGKILL
    con = sqlite3.connect(out / "study.sqlite")
    total, distinct = con.execute("SELECT count(*), count(DISTINCT key) FROM cases").fetchone()
    outcomes = [json.loads(r)["outcome"] for (r,) in con.execute("SELECT result FROM cases")]
    con.close()
    assert total == distinct == n
    assert res.ran == n and outcomes == ["ok"] * n   # the killed worker's case ran again elsewhere
    assert set(cluster.wait_for(2)) == before


def test_unreachable_scheduler_one_message_exit_2_nothing_written(tmp_path):
    address = f"tcp://127.0.0.1:{_free_port()}"   # nothing listens there
    out = tmp_path / "out"
    t0 = time.monotonic()
    code, stdout, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02", "-o", out,
                            "--scheduler", address, "--quiet", cwd=tmp_path, timeout=120)
    took = time.monotonic() - t0
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert address in err and "cannot reach a dask scheduler" in err and "dask scheduler" in err, err
    assert not out.exists() and not list(tmp_path.rglob("study.sqlite"))
    assert took < 60, took   # the connection attempt is bounded (4 s), the rest is start-up


def test_workers_without_fuzzycloth_one_message_exit_2_nothing_written(tmp_path):
    home = tmp_path / "elsewhere"
    home.mkdir()
    cluster = Cluster(home, dict(os.environ, PYTHONPATH=str(REPO)))
    # a worker in an environment where fuzzycloth is not importable: first on its path, a package
    # of that name that refuses to import (so an installed fuzzycloth is shadowed too, as in CI)
    shadow = tmp_path / "shadow" / "fuzzycloth"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text('raise ModuleNotFoundError("No module named \'fuzzycloth\'", name="fuzzycloth")\n')
    try:
        cluster.add_worker(env=dict(os.environ, PYTHONPATH=str(shadow.parent)))
        cluster.wait_for(1)
        out = tmp_path / "out"
        code, stdout, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02", "-o", out,
                                "--scheduler", cluster.address, "--quiet", cwd=tmp_path, timeout=180)
    finally:
        cluster.close()
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert cluster.address in err and "cannot run a fuzzycloth case" in err and "fuzzycloth" in err, err
    assert "No module named 'fuzzycloth'" in err, err
    assert not out.exists()


def test_a_cluster_left_without_workers_stops_the_study_with_a_message(tmp_path, monkeypatch):
    """Every worker gone mid-study: the study does not wait for ever; after NO_WORKERS_S it stops with
    one message naming the scheduler and the remedy, and the cases stored so far are kept."""
    from fuzzycloth.errors import InputError
    from fuzzycloth.study import executors
    monkeypatch.setattr(executors, "NO_WORKERS_S", 3.0)
    home = tmp_path / "elsewhere"
    home.mkdir()
    cluster = Cluster(home, dict(os.environ, PYTHONPATH=str(REPO), FUZZYCLOTH_CACHE=str(home / "cache")))
    shutil.copy(DATA / "tiny.yaml", tmp_path / "tiny.yaml")
    study = _study(tmp_path, f"""
set: {{stepper.method: implicit_euler, stepper.dt: 0.002, stepper.duration: 0.5, reference.method: none,
       cloth.grid: [5, 5]}}
axes:
  - {{key: forces.damping, linear: {{from: 1, to: 6, num: 6}}}}
""")
    out = tmp_path / "out"
    try:
        only = cluster.add_worker()
        cluster.wait_for(1)

        def kill_after_first():
            t0 = time.time()
            while time.time() - t0 < 300 and _stored_count(out / "study.sqlite") < 1:
                time.sleep(0.05)
            os.kill(only.pid, signal.SIGKILL)

        t = threading.Thread(target=kill_after_first)
        t.start()
        t0 = time.monotonic()
        with pytest.raises(InputError) as e:
            run_study(study, out, scheduler=cluster.address, progress=False, cost_pass=False)
        took = time.monotonic() - t0
        t.join()
    finally:
        cluster.close()
    text = str(e.value)
    assert cluster.address in text and "no worker for 3 s" in text and "resume" in text, text
    assert 1 <= _stored_count(out / "study.sqlite") < 6
    assert took < 240
