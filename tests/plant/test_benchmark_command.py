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
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n## Performance\n\ntext kept\n\n<!-- benchmark-table -->\n```text\nold table\n```\n\n"
                      "## Next\n\nkept too\n")
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--sizes", "6x5,8x8", "--rounds", "2", "--memory-steps", "0",
         "--no-warp", "--json", str(tmp_path / "b.json"), "--readme", str(readme)],
        cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT}, timeout=600)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    for grid in ("## 6x5", "## 8x8"):
        assert grid in text
    for stepper in ("forward", "symplectic", "fuzzy", "implicit"):
        assert f"   {stepper} " in text
    assert "fitted exponent" in text and "JIT:" in text and "cg, median" in text
    assert (tmp_path / "b.json").exists()
    assert "plain numba loop" in text and "plain/ours" in text
    assert "arithmetic floor, one IEEE sqrt and one divide per spring" in text
    # --readme: the block after the marker is the printed table, everything else kept
    doc = readme.read_text()
    block = doc.split("<!-- benchmark-table -->\n```text\n", 1)[1].split("\n```\n", 1)[0]
    assert "old table" not in doc and "## 6x5" in block and "## 8x8" in block and "performance targets (medians side by side" in block
    assert doc.startswith("# x\n\n## Performance\n\ntext kept\n") and doc.endswith("## Next\n\nkept too\n")


@pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")
def test_benchmark_readme_without_marker_is_refused_before_the_run(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# no marker here\n")
    out = subprocess.run([sys.executable, "-m", "benchmarks", "--sizes", "6x5", "--readme", str(readme)],
                         cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ROOT}, timeout=120)
    assert out.returncode != 0 and "no line '<!-- benchmark-table -->'" in out.stderr
    assert "## 6x5" not in out.stdout and readme.read_text() == "# no marker here\n"


@pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba is not installed")
def test_kernels_side_by_side_checks_the_states_and_prints_paired_ratios():
    """benchmarks/kernels_side_by_side.py against this checkout itself (loaded a second time as a
    sibling module): the same state from both, a row per mode; a path with no kernels is refused."""
    script = os.path.join(ROOT, "benchmarks", "kernels_side_by_side.py")
    out = subprocess.run([sys.executable, script, ROOT, "--size", "6", "--steps", "2", "--rounds", "1"], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    for mode in ("symplectic", "linear", "curve"):
        assert f"{mode}: 2 steps, same state as the other checkout: yes" in out.stdout
        assert any(line.startswith(mode) and line.split()[-1].replace(".", "").isdigit()
                   for line in out.stdout.splitlines()[4:])
    bad = subprocess.run([sys.executable, script, os.path.join(ROOT, "no-such-checkout")], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "no such file" in bad.stderr
