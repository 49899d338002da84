"""`fuzzycloth compare` takes a tuned rule file (with its header) and a file in the scene's units
like any other rule file."""
import csv
import subprocess
import sys
from pathlib import Path

from fuzzycloth.tune.space import Space
from fuzzycloth.tune.spec import load_tuning

ROOT = Path(__file__).resolve().parents[2]


def test_compare_accepts_tuned_and_scaled_files(tmp_path):
    tuning = load_tuning(ROOT / "configs" / "tuning" / "sanity.yaml")
    space = Space(tuning)
    params = space.params_of_base()
    params["scale.effective_force+displacement"] = 1.0
    tuned = tmp_path / "tuned.yaml"
    tuned.write_text(space.rule_text(params, name="tuned", description="a tuned design",
                                     header="Tuned by fuzzycloth tune (test).\nTrial: 3; score: 0.1"))
    out = tmp_path / "cmp"
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "compare", str(ROOT / "configs" / "paper_flag.yaml"),
                        str(ROOT / "rules" / "paper.yaml"), str(ROOT / "rules" / "paper_scaled.yaml"), str(tuned),
                        "--set", "stepper.duration=0.2", "--set", "reference.method=none", "--set", "outputs.plots=[]",
                        "--set", "outputs.cloth_times=[]", "-o", str(out), "--quiet", "--workers", "1"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    by = {row["design"]: row for row in rows}
    assert set(by) == {"paper", "paper_scaled", "tuned", "symplectic_euler", "symplectic_euler_x2"}   # compare adds them for scale
    assert all(row["outcome"] != "failed" for row in rows), rows
    assert all(int(row["steps"]) == 20 for row in rows)
    assert "tuned" in (out / "report.md").read_text()
