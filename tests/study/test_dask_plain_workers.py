"""A study on Dask workers without a nanny (`dask worker --no-nanny`), through the real CLI: the
worker that holds the only copy of the scattered reference is killed mid-study, for good, and
another joins. The cases Dask cancels with the lost reference are sent again (the reference
scattered anew) and the study finishes on the new worker, every case stored once. The scheduler and workers listen on 127.0.0.1 only and are killed at the
end."""
import csv
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

from study_helpers import cli, write_study  # noqa: E402
from test_dask_cluster import Cluster, _stored_count  # noqa: E402


def test_killing_the_worker_that_holds_the_reference_does_not_end_the_study(tmp_path):
    home = tmp_path / "elsewhere"
    home.mkdir()
    # the workers run the fuzzycloth the CLI below imports (the same code version)
    where = subprocess.run([sys.executable, "-c", "import fuzzycloth; print(fuzzycloth.__file__)"], cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout.strip()
    code_root = Path(where).resolve().parents[1]
    cluster = Cluster(home, dict(os.environ, PYTHONPATH=str(code_root), FUZZYCLOTH_CACHE=str(home / "cache")))
    n = 10
    # one physical scene (one reference, scattered to one worker), n cases over the damping
    study = write_study(tmp_path, f"""
set: {{stepper.method: implicit_euler, stepper.dt: 0.002, stepper.duration: 0.4, cloth.grid: [5, 5]}}
axes:
  - {{key: stepper.max_strain, linear: {{from: 5, to: 6, num: {n}}}}}
""")
    out = tmp_path / "out"
    killed = {}
    try:
        first = cluster.add_worker()          # the only worker: the reference is scattered to it
        cluster.wait_for(1)

        def kill_then_replace():
            t0 = time.time()
            while time.time() - t0 < 400:
                if _stored_count(out / "study.sqlite") >= 1:
                    os.kill(first.pid, signal.SIGKILL)   # for good (no nanny), with the only copy of the reference
                    killed["at"] = _stored_count(out / "study.sqlite")
                    cluster.add_worker()                  # another worker, which never saw the reference
                    return
                time.sleep(0.05)

        t = threading.Thread(target=kill_then_replace)
        t.start()
        code, stdout, err = cli("study", study, "--scheduler", cluster.address, "-o", out, "--quiet", cwd=tmp_path,
                                timeout=600)
        t.join()
    finally:
        cluster.close()
    assert "at" in killed and killed["at"] < n, ("the worker was not killed mid-study", killed, err)
    assert code == 0 and "Traceback" not in err, err
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and {r["outcome"] for r in rows} <= {"ok", "saturated", "frozen"}, rows
    assert all(r["error_rms"] not in ("", None) for r in rows)          # each ran against the reference
    con = sqlite3.connect(out / "study.sqlite")
    total, distinct = con.execute("SELECT count(*), count(DISTINCT key) FROM cases").fetchone()
    con.close()
    assert total == distinct == n
