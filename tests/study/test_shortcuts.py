"""`fuzzycloth compare` and `fuzzycloth sweep` through the real CLI: the same report and results.csv
as a study."""
import csv

import pytest

from study_helpers import DATA, cli, write_study


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_compare_two_rule_files(tmp_path):
    out = tmp_path / "cmp"
    code, stdout, err = cli("compare", DATA / "tiny.yaml", DATA / "tri3.yaml", DATA / "tri3_mom.yaml",
                            "-o", out, "--set", "stepper.duration=0.1", "--workers", "2", "--quiet")
    assert code == 0, err
    rows = _rows(out / "results.csv")
    assert [r["design"] for r in rows] == ["tri3", "tri3_mom", "symplectic_euler", "symplectic_euler_x2"]   # one-step and two-substep symplectic Euler for scale
    # tri3_mom gains 53 % of the energy exchanged over these 0.1 s (unstable, which outranks its wrong speed)
    assert all(r["outcome"] in ("ok", "frozen", "saturated", "wrong_speed", "unstable") and float(r["error_rms"]) > 0
               for r in rows)
    assert all(r["steps"] == "10" for r in rows)
    report = (out / "report.md").read_text()
    assert "Ranking rule" in report and "![control curves](control_curves.png)" in report
    assert (out / "control_curves.png").stat().st_size > 1000
    assert str(out / "report.md") in stdout and str(out / "results.csv") in stdout


def test_sweep_comma_list_is_an_axis_plain_value_is_fixed(tmp_path):
    out = tmp_path / "sw"
    code, stdout, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02", "--set",
                            "forces.damping=1", "--set", "stepper.method=symplectic_euler,implicit_euler",
                            "-o", out, "--quiet")
    assert code == 0, err
    rows = _rows(out / "results.csv")
    assert [(r["stepper.dt"], r["stepper.method"]) for r in rows] == [
        ("0.01", "symplectic_euler"), ("0.01", "implicit_euler"), ("0.02", "symplectic_euler"),
        ("0.02", "implicit_euler")]
    assert [r["steps"] for r in rows] == ["20", "20", "10", "10"]
    assert "forces.damping" not in rows[0]
    assert "4 cases" in stdout and "4 computed" in stdout
    # rerun: nothing recomputed
    code, stdout, _ = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02", "--set",
                          "forces.damping=1", "--set", "stepper.method=symplectic_euler,implicit_euler",
                          "-o", out, "--quiet")
    assert code == 0 and "0 computed, 4 from the store" in stdout


def test_sweep_without_an_axis_and_with_a_bad_value(tmp_path):
    code, _, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01", "-o", tmp_path / "x", "--quiet")
    assert code == 2 and "needs at least one axis" in err and len(err.strip().splitlines()) == 1
    code, _, err = cli("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,-2", "-o", tmp_path / "x", "--quiet")
    # a bad axis value refuses the sweep before anything runs, located at its option
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith("--set stepper.dt=0.01,-2: ") and "stepper/dt" in err, err
    assert not (tmp_path / "x").exists()


def test_a_second_study_into_a_folder_in_use_refuses_and_an_unusable_folder_is_refused_first(tmp_path):
    from fuzzycloth.outdir import MARKER, claim_output_dir
    out = tmp_path / "busy"
    args = ("sweep", DATA / "tiny.yaml", "--set", "stepper.dt=0.01,0.02", "--quiet", "-o")
    with claim_output_dir(out):          # another study (here: this process) is writing there
        code, _, err = cli(*args, out)
    assert code == 2 and "another run" in err and len(err.strip().splitlines()) == 1
    assert not (out / "results.csv").exists()
    # a killed study leaves its marker: the next one says it resumes, and finishes
    (out / MARKER).write_text('{"pid": 1, "host": "h", "started": 0}\n')
    code, _, err = cli(*args, out)
    assert code == 0 and "resumes" in err and not (out / MARKER).exists()
    # an existing file as the folder: one message, nothing computed
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = cli(*args, f)
    assert code == 2 and "existing file" in err and f.read_text() == "x"


def test_compare_names_designs_by_stem_or_as_typed_when_stems_collide(tmp_path, monkeypatch):
    """A copy of the paper's rule file beside the shipped one (the newcomer's first edit, then a
    comparison with the original): both are `paper`, so each is named as typed, the shipped one
    marked; distinct stems stay short; full paths only when the typed names collide too."""
    from fuzzycloth.examples import resolve
    from fuzzycloth.commands.study import design_labels
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine").mkdir()
    mine = tmp_path / "mine" / "paper.yaml"
    mine.write_text((DATA / "tri3.yaml").read_text())
    typed = ["mine/paper.yaml", "paper", "tri5"]
    resolved = [resolve(t, "rules", announce=False) for t in typed]
    assert design_labels(typed, resolved) == ["mine/paper.yaml", "paper (shipped)", "tri5"]
    assert design_labels(["paper", "tri5"], [resolve(t, "rules", announce=False) for t in ("paper", "tri5")]) == [
        "paper", "tri5"]
    # a rule file named like the baseline (symplectic Euler, added for scale) is named as typed
    (tmp_path / "symplectic_euler.yaml").write_text((DATA / "tri3.yaml").read_text())
    assert design_labels(["symplectic_euler.yaml", "tri5"], ["symplectic_euler.yaml", resolve("tri5", "rules")]) == [
        "symplectic_euler.yaml", "tri5"]
    # the same stem, typed alike in two folders: full paths
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "paper.yaml").write_text((DATA / "tri3.yaml").read_text())
    assert design_labels(["paper", "paper"], [str(mine), str(tmp_path / "other" / "paper.yaml")]) == [
        str(mine.resolve()), str((tmp_path / "other" / "paper.yaml").resolve())]


def test_compare_refuses_a_rule_file_given_twice(tmp_path, monkeypatch):
    """`paper` and `paper.yaml` in a folder holding paper.yaml are one file: one clear message
    naming both spellings, exit 2, nothing run."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper.yaml").write_text((DATA / "tri3.yaml").read_text())
    code, stdout, err = cli("compare", DATA / "tiny.yaml", "paper", "paper.yaml", "-o", tmp_path / "out", "--quiet")
    assert code == 2 and "Traceback" not in err
    assert "paper.yaml: the same rule file as 'paper'" in err and "give each rule file once" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("where", ["compare", "rules axis", "variant"])
def test_a_malformed_rule_file_refuses_the_comparison_before_anything_runs(tmp_path, where):
    """A rule file that does not load is bad input, located in that file, exit 2, nothing written,
    as the README promises for every command that takes a rule file; it was run as a failed case
    (exit 0) in compare and in a study whose axis named it after a good one (found by a new user)."""
    good = tmp_path / "rules" / "a_good.yaml"
    good.parent.mkdir()
    good.write_text((DATA / "tri3.yaml").read_text())
    bad = tmp_path / "rules" / "b_bad.yaml"
    text = (DATA / "tri3.yaml").read_text()
    bad.write_text(text.replace("trimf", "trimff", 1))
    line = next(n for n, t in enumerate(bad.read_text().splitlines(), 1) if "trimff" in t)
    out = tmp_path / "out"
    if where == "compare":
        code, _, err = cli("compare", DATA / "tiny.yaml", good, bad, "-o", out, "--quiet")
    else:
        axis = ("  - {rules: rules/*.yaml}\n" if where == "rules axis" else
                "  - variants:\n      - {label: x, rules: rules/a_good.yaml}\n      - {label: y, rules: rules/b_bad.yaml}\n")
        study = write_study(tmp_path, "set: {stepper.method: fuzzy}\naxes:\n" + axis)
        code, _, err = cli("study", study, "-o", out, "--quiet")
    assert code == 2, err
    assert err.startswith(f"{bad}:{line}:") and "trimff" in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
