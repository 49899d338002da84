"""The ranking rule on a labelled set of comparisons whose right order is known, through the
designs report (the ranking of `compare` and of a study's designs report), and every report kind
rendered for every cut of its cases (synthetic records: nothing is simulated)."""
from __future__ import annotations

import os

import pytest

import synthetic as S
from synthetic import record as rec

# Each comparison: the designs' records at Δt = 0.01 (one scene unless a list gives one per scene)
# and the ranking table's (rank, design) rows, best first; "1=" is a tie, "not ranked" an
# unusable run. Costs are equal within their spread unless the case is about cost.
LABELLED = {
    "accurate but saturated beats inaccurate but ok": (
        {"paper": rec("ok", 0.55, accuracy="poor", frozen=3),
         "gauss7": rec("saturated", 0.044, saturated=0.13)},
        [("1", "gauss7"), ("2", "paper")]),
    "accurate but frozen beats inaccurate but ok": (
        {"paper": rec("ok", 0.5, accuracy="poor"), "tri5": rec("frozen", 0.05, frozen=8)},
        [("1", "tri5"), ("2", "paper")]),
    "accurate at the wrong speed beats inaccurate but ok": (
        {"paper": rec("ok", 0.3, accuracy="poor"), "gauss7": rec("wrong_speed", 0.03, speed_factor=2.3)},
        [("1", "gauss7"), ("2", "paper")]),
    "a frozen share under the threshold is a flag, the error decides": (
        {"paper": rec("ok", 0.55, accuracy="poor", frozen=3), "tri5": rec("ok", 0.05)},
        [("1", "tri5"), ("2", "paper")]),
    "the same error and cost within the spread tie": (
        {"paper": rec("ok", 0.02, cost=1.00e-3, spread=0.2), "tri5": rec("ok", 0.02, cost=1.1e-3, spread=0.2)},
        [("1=", "paper"), ("1=", "tri5")]),
    "the same error, one cheaper beyond the spread": (
        {"paper": rec("ok", 0.02, cost=3e-3, spread=0.05), "tri5": rec("ok", 0.02, cost=1e-3, spread=0.05)},
        [("1", "tri5"), ("2", "paper")]),
    "an unstable run is out however small its error": (
        {"paper": rec("unstable", 0.001), "gauss7": rec("saturated", 0.05, saturated=0.2)},
        [("1", "gauss7"), ("not ranked", "paper")]),
    "a diverged run is out however small its error": (
        {"tri5": rec("diverged", 0.001), "paper": rec("ok", 0.5, accuracy="poor")},
        [("1", "paper"), ("not ranked", "tri5")]),
    "three outcomes in the order of their errors": (
        {"paper": rec("frozen", 0.03, frozen=9), "tri5": rec("ok", 0.02), "gauss7": rec("saturated", 0.01, saturated=0.3)},
        [("1", "gauss7"), ("2", "tri5"), ("3", "paper")]),
    "over two scenes the geometric mean of the errors decides": (
        {"paper": [rec("ok", 0.2), rec("ok", 0.2)],
         "gauss7": [rec("ok", 0.01), rec("saturated", 0.4, saturated=0.15)]},
        [("1", "gauss7"), ("2", "paper")]),
    "no reference: by outcome only": (
        {"paper": rec("frozen", None, frozen=9), "tri5": rec("saturated", None, saturated=0.2),
         "gauss7": rec("ok", None)},
        [("1", "gauss7"), ("2", "tri5"), ("3", "paper")]),
    "no reference: the same outcome is a tie": (
        {"paper": rec("ok", None), "tri5": rec("ok", None, cost=5e-3)},
        [("1=", "paper"), ("1=", "tri5")]),
    "every design unusable: none ranked": (
        {"paper": rec("diverged", 0.1), "tri5": rec("failed")},
        [("not ranked", "paper"), ("not ranked", "tri5")]),
}


def _rows(designs):
    rows = []
    for d, r in designs.items():
        per_scene = r if isinstance(r, list) else [r]
        for i, one in enumerate(per_scene):
            rows.append(S.row({"design": d}, dict(one, dt=0.01) if one["outcome"] != "failed" else one,
                              scene=f"scene{i}", rules=S.RULES[d]))
    return rows


def test_the_labelled_set_has_enough_comparisons():
    assert len(LABELLED) >= 12


@pytest.mark.parametrize("name", list(LABELLED))
def test_the_designs_ranking_gives_the_labelled_order(tmp_path, name):
    from fuzzycloth.study.report import write_report
    designs, expected = LABELLED[name]
    rows = _rows(designs)
    write_report(S.study("designs", ["design"]), S.outcome_of(rows, tmp_path), command="test")
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    # the order of the first two columns (rank, design), read as the report shows them
    assert S.ranking_table(report) == expected, report.split("**Ranking rule**", 1)[1][:3000]


def test_the_why_first_sentence_follows_the_rule(tmp_path):
    from fuzzycloth.study.report import write_report
    rows = _rows(LABELLED["accurate but saturated beats inaccurate but ok"][0])
    write_report(S.study("designs", ["design"]), S.outcome_of(rows, tmp_path), command="test")
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    why = report.split("**Why", 1)[1].split("\n", 1)[0]
    assert why.startswith(" `gauss7` ranks first.**")
    assert "0.044" in why and "0.55" in why and "saturated 13 %" in why
    rows = _rows(LABELLED["no reference: by outcome only"][0])
    write_report(S.study("designs", ["design"]), S.outcome_of(rows, tmp_path), command="test")
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "cannot speak for accuracy" in report.split("**Why", 1)[1]


def test_ranking_rule_agrees_with_the_labelled_set_without_a_report():
    from fuzzycloth.study import ranking as R
    for name, (designs, expected) in LABELLED.items():
        cands = [R.candidate(d, [dict(x) for x in (r if isinstance(r, list) else [r])]) for d, r in designs.items()]
        rk = R.rank(cands)
        got = [n for n in rk.order] + [c.name for c in rk.out]
        assert got == [d for _, d in expected], name


@pytest.mark.parametrize("kind", S.KINDS)
def test_every_report_kind_survives_every_cut_of_its_cases(tmp_path, kind, monkeypatch):
    import json
    log = tmp_path / "audit.jsonl"
    monkeypatch.setenv("FUZZYCLOTH_FIGURE_AUDIT", str(log))
    for subset in S.SUBSETS:
        out = tmp_path / subset
        report, files = S.render(kind, subset, out)
        assert report.startswith("# "), (kind, subset)
        for image in S.images(report):          # every figure the report names was drawn
            assert os.path.getsize(out / image) > 1000, (kind, subset, image)
    for line in (log.read_text().splitlines() if log.exists() else []):   # readable, and no legend over the data, in every cut
        a = json.loads(line)
        assert a["min_font_pt"] >= 8 and a["legend_covers"] == [], a
        assert "## Every case" in report
        if kind == "dt_sweep" and subset in ("no_reference", "full", "nan_costs"):
            assert "dt_sweep.png" in S.images(report), subset       # drawn, with whatever it has
        if kind == "designs" and subset == "no_reference":
            assert "cannot speak for accuracy" in report


def test_short_reason_never_says_a_bare_ok_beside_a_bad_accuracy():
    from fuzzycloth.study.report import short_reason
    assert short_reason({"outcome": "ok", "accuracy": "poor"}) == "ok (poor)"
    assert short_reason({"outcome": "ok"}) == "ok"


def test_a_real_compare_ranks_an_accurate_saturated_design_above_less_accurate_ones(tmp_path):
    """The real CLI on the tiny cloth for 0.3 s: tri3 saturates (its operating range ends at ±36)
    and is the most accurate; wide3 and wide3_slow never leave their range, move at the wrong speed
    and are less accurate. The ranking follows the error, whatever the outcomes."""
    import csv
    from study_helpers import DATA, cli
    out = tmp_path / "cmp"
    code, stdout, err = cli("compare", DATA / "tiny.yaml", DATA / "tri3.yaml", DATA / "wide3.yaml",
                            DATA / "wide3_slow.yaml", "--set", "stepper.duration=0.3", "-o", out, "--quiet",
                            "--workers", "2")
    assert code == 0, err
    with open(out / "results.csv") as fh:
        rows = {r["design"]: r for r in csv.DictReader(fh)}
    assert rows["tri3"]["outcome"] == "saturated"                          # the case the rule is about
    assert all(rows[d]["outcome"] not in ("saturated", "diverged", "unstable", "failed") for d in ("wide3", "wide3_slow"))
    by_error = sorted(("tri3", "wide3", "wide3_slow"), key=lambda d: float(rows[d]["error_rms"]))
    assert by_error[0] == "tri3"
    report = (out / "report.md").read_text(encoding="utf-8")
    assert S.ranking_table(report) == [(str(i + 1), d) for i, d in enumerate(by_error)]
    assert "symplectic euler (not ranked)" in report
    assert "pass: " in stdout and "accuracy at least fair" in stdout
