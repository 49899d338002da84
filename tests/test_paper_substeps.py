"""`fuzzycloth paper` sweeps symplectic Euler with two substeps per step beside the paper's
steppers, and its step-size verdicts include it (read from the sweep's records)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _sw(dts, x2_rms):
    from fuzzycloth.paper import SWEPT
    sw = {}
    for m in SWEPT:
        for d in dts:
            sw[(m, d)] = {"stable": True, "outcome": "ok", "failure": None, "frozen": 0, "accuracy": "accurate",
                          "rms": {"implicit_euler": 0.0139, "fuzzy": 0.033}.get(m, 0.006), "max": 0.05,
                          "ms": 0.5, "total_s": 1.0}
    sw[("symplectic_euler_x2", 0.03)]["rms"] = x2_rms
    sw["reference"] = "synthetic"
    return sw


def test_the_sweep_runs_the_substep_baseline_and_the_verdicts_name_it(tmp_path, monkeypatch):
    import fuzzycloth.study.executors as ex
    from fuzzycloth.paper import PAPER_SUBSTEPS, _paper_study, _sweep_report
    from fuzzycloth.scene.config import load_scene
    config = ROOT / "configs" / "paper_flag.yaml"
    seen = {}
    monkeypatch.setattr(ex, "run_study", lambda study, store, progress=False: seen.setdefault("study", study))
    _paper_study(config, (0.01, 0.03), 0.1, tmp_path / "no-rules", False, True)   # the study it builds, not run
    cases = [c for c in seen["study"].cases if c.group == "sweep" and c.labels.get("method") == PAPER_SUBSTEPS]
    assert len(cases) == 2 and all("stepper.substeps=2" in c.overrides for c in cases), cases
    base = load_scene(config, ["outputs.plots=[]", "reference.method=none"])
    dts = (0.01, 0.03)
    for x2, says in ((0.0086, "it is more accurate than implicit Euler and the fuzzy step"),
                     (0.02, "more accurate than the fuzzy step")):
        summary = []
        lines = "\n".join(_sweep_report(_sw(dts, x2), tmp_path, dts, 5.0, base, summary))
        verdict = next(t for t in lines.splitlines() if "symplectic Euler with 2 substeps per step of Δt = 0.03" in t)
        assert f"rms error {x2:.3g}" in verdict and says in verdict, verdict
        assert "| symplectic euler x2 |" in lines               # a row of the step-size table
        assert any("2 substeps" in s for s in summary)


def test_the_paper_judges_the_dt003_designs_over_5_10_and_20_s(tmp_path, monkeypatch):
    import fuzzycloth.study.executors as ex
    from fuzzycloth.paper import _long_report, _paper_study
    seen = {}
    monkeypatch.setattr(ex, "run_study", lambda study, store, progress=False: seen.setdefault("study", study))
    _paper_study(ROOT / "configs" / "paper_flag.yaml", (0.01, 0.03), 5.0, ROOT / "rules", False, True)
    long = [c for c in seen["study"].cases if c.group == "long"]
    got = {(c.labels["method"], float(c.labels["stepper.duration"])) for c in long}
    assert got == {(m, d) for m in ("tuned_dt003", "tuned_across_dt", "implicit_euler", "symplectic_euler_x2")
                   for d in (5.0, 10.0, 20.0)}
    assert all("stepper.dt=0.03" in c.overrides for c in long)

    def row(m, d, outcome, rms):
        return {"group": "long", "labels": {"method": m, "stepper.duration": d}, "outcome": outcome, "failure": None,
                "accuracy": "fair", "error_rms": rms, "final_kinetic_energy": 1.0, "final_kinetic_energy_reference": 0.9,
                "jitter_ratio": 1.1}
    rows = [row("implicit_euler", d, "ok", 0.02) for d in (5, 10, 20)]
    rows += [row("symplectic_euler_x2", d, "ok", 0.01) for d in (5, 10, 20)]
    rows += [row("tuned_dt003", 5, "ok", 0.03), row("tuned_dt003", 10, "unstable", 0.1)]
    text = "\n".join(_long_report(rows))
    assert "| symplectic euler x2 | ok (fair) 0.01; KE 1 (ref 0.9); jitter ×1.1 |" in text, text
    assert "**unstable** (fair), 0.1" in text
    assert "more accurate than implicit Euler at every length: `symplectic_euler_x2`." in text
