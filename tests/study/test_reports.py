"""The report kinds through the real CLI on tiny studies, and the Pareto front against a plain check."""
import csv
import pytest
import random

from fuzzycloth.study.report import pareto

from study_helpers import DATA, cli, write_study


def test_pareto_front_is_exactly_the_non_dominated_points():
    rnd = random.Random(3)
    for _ in range(50):
        pts = [(rnd.choice([1, 2, 3, 4, 5]) * 1.0, rnd.random()) for _ in range(12)]
        front = set(pareto(pts))
        plain = {i for i, p in enumerate(pts)
                 if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in pts)}
        # ties: of equal points one is kept
        assert {pts[i] for i in front} == {pts[i] for i in plain}


def test_work_precision_report(tmp_path):
    study = write_study(tmp_path, """
axes:
  - name: method
    variants:
      - {label: symplectic_euler, set: {stepper.method: symplectic_euler}}
      - {label: implicit_euler, set: {stepper.method: implicit_euler}}
      - {label: forward_euler, set: {stepper.method: forward_euler, stepper.duration: 2}}
  - {key: stepper.dt, values: [0.005, 0.01, 0.02]}
metrics: [outcome, dt, error_rms, cpu_s_per_sim_s]
report: {kind: work_precision}
""")
    code, _, err = cli("study", study, "-o", tmp_path / "wp", "--quiet")
    assert code == 0, err
    report = (tmp_path / "wp" / "report.md").read_text()
    assert "![work-precision tiny](work_precision_tiny.png)" in report
    assert "Cheapest ok run reaching each error level" in report and "Largest Δt of the sweep" in report
    assert (tmp_path / "wp" / "work_precision_tiny.png").stat().st_size > 1000
    with open(tmp_path / "wp" / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 9 and {r["method"] for r in rows} == {"symplectic_euler", "implicit_euler", "forward_euler"}


def test_stability_report(tmp_path):
    study = write_study(tmp_path, """
set: {reference.method: none, stepper.duration: 0.5}
axes:
  - name: method
    variants:
      - {label: symplectic_euler, set: {stepper.method: symplectic_euler}}
      - {label: implicit_euler, set: {stepper.method: implicit_euler}}
groups:
  - name: map
    axes:
      - {name: k, key: [springs.structural.stiffness, springs.shear.stiffness], values: [100, 10000]}
      - {key: stepper.dt, values: [0.002, 0.02, 0.1]}
  - name: extremes
    axes:
      - name: case
        variants:
          - {label: baseline}
          - {label: heavy, set: {cloth.heavy_nodes: [{node: [2, 2], mass: 300}]}}
          - {label: stretched, set: {initial.stretch: 2.0}}
      - {key: stepper.dt, values: [0.01, 0.1]}
metrics: [outcome, dt, max_strain, omega_max_rest, omega_max_deformed]
report: {kind: stability}
""")
    code, _, err = cli("study", study, "-o", tmp_path / "st", "--quiet")
    assert code == 0, err
    report = (tmp_path / "st" / "report.md").read_text()
    for text in ("![stability map](stability_map.png)", "![extreme cases](stability_extremes.png)",
                 "predicted(rest)/measured", "| symplectic_euler | 10000 |", "**implicit_euler**"):
        assert text in report, text
    with open(tmp_path / "st" / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 2 * 3 + 2 * 3 * 2
    om = {r["k"]: float(r["omega_max_rest"]) for r in rows if r["group"] == "map"}
    assert om["10000"] / om["100"] == pytest.approx(10, rel=1e-6)  # omega ~ sqrt(k)
    se = {r["stepper.dt"]: r["outcome"] for r in rows if r["group"] == "map" and r["k"] == "10000"
          and r["method"] == "symplectic_euler"}
    assert se["0.002"] == "ok" and se["0.1"] == "diverged"
