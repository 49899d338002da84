"""`rules eval` on rows (through the CLI): rows with an input outside its range are counted and
the first one named, as MATLAB's evalfis does, and refused unless --clip (evaluated at the
range's end, with a note) or --nan-outside (NaN outputs) says what to do; numbers are written
exactly; nothing of a data file whose first line names no column is quoted."""
import math

from .conftest import DATA, run_cli

TIPPER = DATA / "fuzzylite" / "tipper.fis"      # service, food in [0, 10] -> tip


def _rows(text: str) -> list[list[str]]:
    return [line.split(",") for line in text.splitlines() if line and not line.startswith("#")][1:]


def test_rows_outside_the_range_are_counted_and_refused_unless_told(tmp_path):
    data = tmp_path / "rows.csv"
    data.write_text("service,food\n2,3\n11,3\n4,-1\n5,5\n")
    out = tmp_path / "out.csv"
    r = run_cli("rules", "eval", TIPPER, data, "-o", out, "--quiet")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    (msg,) = r.stderr.strip().splitlines()
    assert msg.startswith(f"{data}:3:1: 2 row(s) have an input outside its range, the first at line 3 "
                          "(service = 11.0 outside [0, 10])"), msg
    assert "--clip" in msg and "--nan-outside" in msg
    assert not out.exists()

    r = run_cli("rules", "eval", TIPPER, data, "-o", out, "--quiet", "--clip")
    assert r.returncode == 0, r.stderr
    assert "note:" in r.stderr and "2 row(s) have an input outside its range" in r.stderr and "--clip" in r.stderr
    clipped = _rows(out.read_text())
    data.write_text("service,food\n2,3\n10,3\n4,0\n5,5\n")     # the same rows at the range's ends
    r = run_cli("rules", "eval", TIPPER, data, "-o", tmp_path / "edge.csv", "--quiet")
    assert r.returncode == 0 and "note:" not in r.stderr, r.stderr
    assert [row[2] for row in clipped] == [row[2] for row in _rows((tmp_path / "edge.csv").read_text())]

    data.write_text("service,food\n2,3\n11,3\n4,-1\n5,5\n")
    r = run_cli("rules", "eval", TIPPER, data, "-o", out, "--quiet", "--nan-outside")
    assert r.returncode == 0 and "NaN outputs" in r.stderr, r.stderr
    tips = [row[2] for row in _rows(out.read_text())]
    assert tips[1] == tips[2] == "nan" and tips[0] != "nan" and tips[3] != "nan", tips
    assert tips[0] == clipped[0][2] and tips[3] == clipped[3][2]


def test_numbers_are_written_exactly(tmp_path):
    data = tmp_path / "rows.csv"
    x = 1.2345678901234567    # 17 significant digits: 10 would not read back to it
    data.write_text(f"service,food\n{x!r},0.1\n")
    r = run_cli("rules", "eval", TIPPER, data, "--quiet")
    assert r.returncode == 0, r.stderr
    (row,) = _rows(r.stdout)
    assert float(row[0]) == x and float(row[1]) == 0.1, row


def test_a_file_that_is_not_a_data_file_is_not_quoted(tmp_path):
    secret = tmp_path / "shadow"
    secret.write_text("root:*:20228:0:99999:7:::\ndaemon:*:20228:0:99999:7:::\n")
    environ = tmp_path / "environ"
    environ.write_bytes(b"SECRET_TOKEN=abc123\0HOME=/root\0")
    for f in (secret, environ):
        r = run_cli("rules", "eval", TIPPER, f, "--quiet")
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        (msg,) = r.stderr.strip().splitlines()
        assert "root:" not in msg and "SECRET" not in msg and "abc123" not in msg and "HOME" not in msg, msg
        assert "the first line is not a header of input names" in msg and "'service'" in msg, msg


def test_rules_eval_exact_gives_the_exact_semantics_beside_a_terms_foot(tmp_path):
    """Just past a triangle's foot (0.0001 beyond 4 on a universe sampled every 0.01) the term is 0
    in MATLAB's semantics, so only the other rule fires: `--exact` gives that rule's centroid; the
    sampled evaluator lets the interpolated term fire weakly there, and says how far it is."""
    rules = tmp_path / "r.fis"
    rules.write_text("""[System]
Name='r'
Type='mamdani'
NumInputs=1
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='x'
Range=[0 10.005]
NumMFs=2
MF1='a':'trimf',[0 2 4.00005]
MF2='b':'trimf',[3 7 10]

[Output1]
Name='y'
Range=[0 10]
NumMFs=2
MF1='lo':'trimf',[0 1 2]
MF2='hi':'trimf',[8 9 10]

[Rules]
1, 1 (1) : 1
2, 2 (1) : 1
""")
    data = tmp_path / "d.csv"
    data.write_text("x\n4.0001\n")
    def y(*extra):
        r = run_cli("rules", "eval", rules, data, "--quiet", *extra)
        assert r.returncode == 0, r.stderr
        return float(r.stdout.strip().splitlines()[-1].split(",")[1])
    assert abs(y("--exact") - 9.0) < 1e-9    # only 'b' fires: the centroid of the symmetric 'hi' clipped at mu_b
    assert y() < 9.0 - 0.02                 # sampled (8.972): 'a' still fires a little and pulls it towards 'lo'
