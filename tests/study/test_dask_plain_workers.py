"""A study on Dask workers without a nanny (`dask worker --no-nanny`), through the real CLI: the
worker that holds the scattered reference is killed mid-study, for good. The cases Dask cancels
with it are sent again (the reference scattered anew) and the study finishes on the worker left,
every case stored once. The scheduler and workers listen on 127.0.0.1 only and are killed at the
end."""
import csv
import os
import signal
import sqlite3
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
    import fuzzycloth
    code_root = Path(fuzzycloth.__file__).resolve().parents[1]   # the workers run the client's fuzzycloth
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
        for _ in range(2):
            cluster.add_worker()
        pids = cluster.wait_for(2)

        def kill_the_holder():
            with distributed.Client(cluster.address, timeout="60s", set_as_default=False) as c:
                t0 = time.time()
                while time.time() - t0 < 400:
                    holders = [w for w, keys in c.has_what().items() if any("TrackData" in str(k) for k in keys)]
                    if holders and _stored_count(out / "study.sqlite") >= 1 and c.processing(workers=holders)[holders[0]]:
                        os.kill(pids[holders[0]], signal.SIGKILL)   # for good: no nanny restarts it
                        killed["at"] = _stored_count(out / "study.sqlite")
                        return
                    time.sleep(0.05)

        t = threading.Thread(target=kill_the_holder)
        t.start()
        code, stdout, err = cli("study", study, "--scheduler", cluster.address, "-o", out, "--quiet", cwd=tmp_path,
                                timeout=600)
        t.join()
    finally:
        cluster.close()
    assert "at" in killed and killed["at"] < n, ("the holder of the reference was not killed mid-study", killed, err)
    assert code == 0 and "Traceback" not in err, err
    with open(out / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == n and {r["outcome"] for r in rows} <= {"ok", "saturated", "frozen"}, rows
    assert all(r["error_rms"] not in ("", None) for r in rows)          # each ran against the reference
    con = sqlite3.connect(out / "study.sqlite")
    total, distinct = con.execute("SELECT count(*), count(DISTINCT key) FROM cases").fetchone()
    con.close()
    assert total == distinct == n
