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
    assert "Cheapest usable run reaching each error level" in report and "Largest Δt of the sweep" in report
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


# -- report details ---------------------------------------------------------------------
import json
import os
import subprocess
import sys


def _cli_audited(tmp_path, *args):
    """The real CLI with the figure audit on: (exit code, stdout, stderr, {figure name: audit})."""
    log = tmp_path / "audit.jsonl"
    env = dict(os.environ, FUZZYCLOTH_FIGURE_AUDIT=str(log))
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                       env=env, timeout=900)
    audits = {}
    if log.exists():
        for line in log.read_text().splitlines():
            a = json.loads(line)
            audits[os.path.basename(a["file"])] = a
    return p.returncode, p.stdout, p.stderr, audits


def _readable(audit):
    assert audit["min_font_pt"] >= 8, audit
    assert audit["legend_covers"] == [], audit


def _case_table(report):
    part = report.split("## Every case", 1)[1].strip().splitlines()
    header = [c.strip() for c in part[0].strip("|").split("|")]
    body = [[c.strip() for c in row.strip("|").split("|")] for row in part[2:] if row.startswith("|")]
    return header, body


def test_a_dt_sweep_report_shows_the_error_and_draws_error_and_cost_against_dt(tmp_path):
    out = tmp_path / "sw"
    code, _, err, audits = _cli_audited(tmp_path, "sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.005,0.01,0.02",
                                        "--set", "stepper.duration=0.1", "-o", out, "--quiet", "--workers", "2")
    assert code == 0, err
    report = (out / "report.md").read_text()
    header, body = _case_table(report)
    assert header[:4] == ["stepper.dt", "scene", "outcome", "error_rms"], header   # the error right after the outcome
    with open(out / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    got = {b[0]: float(b[3]) for b in body}
    for r in rows:      # the table's error is the run's error (3 significant digits)
        assert got[r["stepper.dt"]] == pytest.approx(float(r["error_rms"]), rel=5e-3)
    errs = [float(r["error_rms"]) for r in sorted(rows, key=lambda r: float(r["stepper.dt"]))]
    assert errs[0] < errs[1] < errs[2]                                    # first order: the error grows with dt
    assert "![error and cost against dt](dt_sweep.png)" in report
    assert (out / "dt_sweep.png").stat().st_size > 1000
    _readable(audits["dt_sweep.png"])


def test_the_case_table_shows_an_accuracy_column_when_the_record_has_one():
    from types import SimpleNamespace
    from fuzzycloth.study.report import _case_table, case_columns
    study = SimpleNamespace(metrics=("outcome", "dt", "steps", "error_rms"), axis_names=("stepper.dt",))
    rows = [{"labels": {"stepper.dt": 0.01}, "scene": "s", "outcome": "ok", "dt": 0.01, "steps": 5,
             "error_rms": 0.25, "accuracy": "coarse"}]
    assert case_columns(study, rows)[:2] == ["error_rms", "accuracy"]
    table = _case_table(study, rows)
    assert "| outcome | error_rms | accuracy |" in table and "| ok | 0.25 | coarse |" in table
    rows[0].pop("accuracy")
    assert "accuracy" not in _case_table(study, rows)           # no column a record cannot fill


def test_compare_says_why_the_first_ranks_first_and_shows_symplectic_euler_for_scale(tmp_path):
    out = tmp_path / "cmp"
    code, _, err, audits = _cli_audited(tmp_path, "compare", DATA / "tiny.yaml", DATA / "tri3.yaml",
                                        DATA / "tri3_mom.yaml", "-o", out, "--set", "stepper.duration=0.1",
                                        "--workers", "2", "--quiet")
    assert code == 0, err
    report = (out / "report.md").read_text()
    with open(out / "results.csv") as fh:
        rows = {r["design"]: r for r in csv.DictReader(fh)}
    assert set(rows) == {"tri3", "tri3_mom", "symplectic_euler", "symplectic_euler_x2"}
    # symplectic Euler is a row of the table for scale, not a ranked design
    se = next(line for line in report.splitlines() if line.startswith("| for scale | symplectic euler (not ranked) |"))
    assert f"| {rows['symplectic_euler']['outcome']} |" in se, se
    x2 = next(line for line in report.splitlines()
              if line.startswith("| for scale | symplectic euler x2 (not ranked) |"))
    assert "(2 steps of Δt/2)" in x2 and "its step is the line" not in x2, x2
    # two substeps are twice as accurate (first order), measured on the same cases
    assert float(rows["symplectic_euler_x2"]["error_rms"]) < 0.7 * float(rows["symplectic_euler"]["error_rms"])
    first = next(line for line in report.splitlines() if line.startswith("| 1 | "))
    winner = first.split("|")[2].strip().strip("`")
    assert winner in ("tri3", "tri3_mom")
    why = next(line for line in report.splitlines() if line.startswith(f"**Why `{winner}` ranks first.**"))
    other = ({"tri3", "tri3_mom"} - {winner}).pop()
    assert f"`{other}`" in why and "For scale, symplectic euler on the same cases" in why
    # the sentence quotes the measured numbers of the table
    assert format(float(rows["symplectic_euler"]["error_rms"]), ".3g") in why
    # the ranking rule: of the usable runs the smaller error ranks first, whatever their flags; a run
    # that cannot be used (here tri3_mom, which gains 53 % of the energy exchanged at this length) is
    # not ranked, and the sentence says so
    unusable = {"diverged", "unstable", "failed"}
    if rows[other]["outcome"] in unusable:
        assert rows[winner]["outcome"] not in unusable and "It is the only ranked design" in why
        assert f"`{other}` ({rows[other]['outcome']})" in why
    else:
        assert float(rows[winner]["error_rms"]) <= float(rows[other]["error_rms"])
        assert format(float(rows[winner]["error_rms"]), ".3g") in why and "is the smallest" in why
    # one dt: no "largest ok dt" column, which could only repeat that dt
    assert ": largest ok Δt |" not in report and "With one Δt in the study" in report
    # control curves: one panel per design, readable, each design in its own colour
    a = audits["control_curves.png"]
    _readable(a)
    assert set(a["colours"]) == {"tri3", "tri3_mom"} and len(set(a["colours"].values())) == 2


def test_every_figure_of_a_report_keeps_one_colour_per_method(tmp_path):
    study = write_study(tmp_path, """
axes:
  - name: method
    variants:
      - {label: symplectic_euler, set: {stepper.method: symplectic_euler}}
      - {label: implicit_euler, set: {stepper.method: implicit_euler}}
  - {key: stepper.dt, values: [0.01, 0.02]}
set: {stepper.duration: 0.1}
metrics: [outcome, dt, error_rms, cpu_s_per_sim_s]
report: {kind: work_precision}
""")
    code, _, err, audits = _cli_audited(tmp_path, "study", study, "-o", tmp_path / "wp", "--quiet", "--workers", "2")
    assert code == 0, err
    a = audits["work_precision_tiny.png"]
    _readable(a)
    from fuzzycloth.figures import colour
    assert a["colours"]["symplectic_euler"] == colour("symplectic_euler")
    assert a["colours"]["implicit_euler"] == colour("implicit_euler")


def test_the_colour_map_gives_each_name_one_colour():
    from fuzzycloth.figures import DESIGN_COLOURS, STEPPER_COLOURS, colour, look
    named = list(STEPPER_COLOURS.values()) + list(DESIGN_COLOURS.values())
    assert len(set(named)) == len(named)                              # no two listed names share a colour
    assert colour("fuzzy") == colour("paper") == colour("fuzzy paper") == colour("rules/paper.yaml")
    assert colour("fuzzy tri5") == colour("tri5") != colour("symplectic_euler")
    assert colour("my_design") == colour("my_design") and look("my_design") == look("fuzzy my_design")


def test_why_first_says_tied_when_the_errors_are_the_same_to_6_digits():
    """Two designs with errors equal to 6 digits and costs within their spread are tied: the paragraph
    said "its rms error is smaller: 0.164 against 0.164 (1x)" (found by a new user comparing a
    rule file with its own .fis export). A real difference is still stated with its ratio."""
    from fuzzycloth.study import ranking as R

    def cand(name, err):
        return R.candidate(name, [{"outcome": "ok", "error_rms": err, "cost_s_per_sim_s": 1.0, "cost_spread": 0.1}])
    text = R.why_first(R.rank([cand("a", 0.1639579301), cand("b", 0.1639579301 * (1 + 1e-9))]))
    assert "`a` = `b` tie for first" in text and "0.163958" in text and "smallest" not in text, text
    text = R.why_first(R.rank([cand("a", 0.10), cand("b", 0.12)]))
    assert "is the smallest: 0.1, against 0.12 for the next, `b` (1.2x)" in text and "tie" not in text, text
