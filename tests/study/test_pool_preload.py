"""The local pool's workers start with the run level imported: the pool imports it before its
processes fork (cases.preload), so each worker does not import the plant, numba and the
evaluator again. Checked in a fresh interpreter, whose parent has imported none of it before."""
import json
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import json, sys
from fuzzycloth.study.executors import _Pool
WATCHED = ("fuzzycloth.scene.run", "fuzzycloth.plant", "numba", "fuzzycloth.fuzzy.evaluator")

def loaded():
    import sys
    return [m for m in WATCHED if m in sys.modules]

before = loaded()
pool = _Pool(1)
worker = pool.submit(loaded).result()
pool.stop(hard=False)
print(json.dumps({"parent_before": before, "worker": worker}))
"""


@pytest.mark.skipif(multiprocessing.get_start_method() != "fork", reason="workers inherit modules only when forked")
def test_pool_workers_start_with_the_run_level_imported():
    proc = subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout.strip().splitlines()[-1])
    assert seen["parent_before"] == []
    assert seen["worker"] == ["fuzzycloth.scene.run", "fuzzycloth.plant", "numba", "fuzzycloth.fuzzy.evaluator"]
