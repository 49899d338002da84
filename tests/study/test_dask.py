"""The same study on a dask.distributed LocalCluster (loopback) gives the process pool's results."""
import pytest

distributed = pytest.importorskip("distributed")

from fuzzycloth.study.executors import run_study  # noqa: E402
from fuzzycloth.study.spec import load_study  # noqa: E402

from study_helpers import DATA, write_study  # noqa: E402

TIMING = {"ms_per_step", "cpu_s", "cpu_s_per_sim_s", "wall_s", "reference", "cost_s_per_step", "cost_s_per_sim_s",
          "cost_spread", "cost_steps", "cost_repeats", "cost_ratio", "cost_ref_s_per_step"}


def test_local_cluster_equals_process_pool(tmp_path):
    study = load_study(write_study(tmp_path, f"""
axes:
  - {{key: stepper.dt, values: [0.01, 0.02, 0.05]}}
  - name: method
    variants:
      - {{label: se, set: {{stepper.method: symplectic_euler}}}}
      - {{label: fe, set: {{stepper.method: forward_euler, stepper.duration: 3}}}}
      - {{label: fuzzy, set: {{stepper.method: fuzzy, stepper.controller.rules: {DATA / 'tri3.yaml'}}}}}
"""))
    pool = run_study(study, tmp_path / "pool", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=2, host="127.0.0.1", protocol="tcp",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        dask = run_study(study, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert len(pool.rows) == len(dask.rows) == 9
    assert {r["outcome"] for r in pool.rows} >= {"ok", "diverged"}
    for a, b in zip(pool.rows, dask.rows):
        assert a["labels"] == b["labels"] and a["key"] == b["key"]
        same = {k: v for k, v in a.items() if k not in TIMING}
        assert same == {k: v for k, v in b.items() if k not in TIMING}
