"""`python -m benchmarks` runs and prints its table (a smoke test on a tiny grid: no timing
is asserted, only that every requested row and ratio is there)."""
import os
import subprocess
import sys

import pytest

from fuzzycloth.plant import kernels as K

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))


@pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")
def test_benchmark_command_prints_the_table(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--sizes", "6x5,8x8", "--rounds", "2", "--memory-steps", "0",
         "--no-warp", "--json", str(tmp_path / "b.json")],
        cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT}, timeout=600)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    for grid in ("## 6x5", "## 8x8"):
        assert grid in text
    for stepper in ("forward", "symplectic", "fuzzy", "implicit"):
        assert f"   {stepper} " in text
    assert "fitted exponent" in text and "JIT:" in text and "cg, median" in text
    assert (tmp_path / "b.json").exists()
