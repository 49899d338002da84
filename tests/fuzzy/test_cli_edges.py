"""CLI behaviour found by a new-user review: each case exits 2 with a located message, or works."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "rules" / "paper.yaml"
TWO = ROOT / "tests" / "fuzzy" / "good_rules" / "two_inputs.yaml"


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def test_control_character_is_located(tmp_path):
    f = tmp_path / "ctl.yaml"
    f.write_bytes(b"format: fuzzycloth/rules\nversion: 1\nname: a\x01b\n")
    r = cli("check", f)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"{f}:3:8: the control character U+0001" in r.stderr


def test_family_terms_get_the_centre_check(tmp_path):
    f = tmp_path / "fam.yaml"
    f.write_text("format: fuzzycloth/rules\nversion: 1\ninputs:\n  x:\n    universe: [-10, 10]\n"
                 "    family: {labels: [N, Z, P], shape: trimf, span: [-20, 20]}\noutputs:\n  y:\n"
                 "    universe: [-1, 1]\n    family: {labels: [N, Z, P], shape: trimf, span: [-1, 1]}\nrules:\n"
                 "  - if x is N then y is N\n  - if x is Z then y is Z\n  - if x is P then y is P\n")
    r = cli("check", f)
    assert r.returncode == 2
    assert f"{f}:6:23: family term 'N' = trimf [-40, -20, 0]: trimf centre -20 lies outside" in r.stderr
    assert f"{f}:6:29: family term 'P'" in r.stderr


def test_wrong_kind_of_file_gives_one_message():
    r = cli("rules", "show", ROOT / "configs" / "paper_flag.yaml")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "this is a scene config, not a rule file" in r.stderr
    r = cli("run", PAPER)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "this is a rule file, not a scene config" in r.stderr


def test_plot_format_follows_the_name(tmp_path):
    r = cli("rules", "plot", PAPER, "-o", tmp_path / "p.xyz")
    assert r.returncode == 2 and "must end in .png, .pdf, .svg" in r.stderr
    assert not (tmp_path / "p.xyz").exists()
    r = cli("rules", "plot", PAPER, "-o", tmp_path / "p.pdf")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.pdf").read_bytes()[:5] == b"%PDF-"


def test_explain_honours_out_of_range_error_and_says_when_it_clips():
    r = cli("rules", "explain", TWO, "--input", "error=0.3", "--input", "rate=5")
    assert r.returncode == 2 and "rate=5 is outside its universe [-2, 2]" in r.stderr
    r = cli("rules", "explain", TWO, "--input", "error=3", "--input", "rate=0.5")
    assert r.returncode == 0 and "error = 1 (clipped from 3)" in r.stdout
    assert "x 0.6 =   0.6000" in r.stdout            # rule 3 has weight 0.6 and fires fully at error = 1
