"""Import and export of .fis / .fll / .fcl: round trips, refusals located in the user's file,
the CLI (check, convert, eval), bounded readers."""
import dataclasses
import re

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.formats import render
from fuzzycloth.fuzzy.rulefile import check_foreign
from fuzzycloth.fuzzy.rulefile import load_rules

from .conftest import DATA, ROOT, canonical, run_cli

SHIPPED = sorted((ROOT / "rules").glob("*.yaml"))
TWO_INPUTS = ROOT / "tests" / "fuzzy" / "good_rules" / "two_inputs.yaml"


def reload(spec, suffix, tmp_path):
    path = tmp_path / f"x{suffix}"
    path.write_text(render(spec, suffix))
    return load_rules(path)


@pytest.mark.parametrize("suffix", [".fis", ".fll", ".fcl", ".yaml"])
@pytest.mark.parametrize("path", SHIPPED + [TWO_INPUTS], ids=lambda p: p.stem)
def test_round_trip_yaml_to_format_to_yaml_gives_the_same_spec(path, suffix, tmp_path):
    spec = load_rules(path)
    if suffix == ".fis" and path == TWO_INPUTS:
        with pytest.raises(InputError, match="mixes 'and' and 'or'"):
            render(spec, suffix)
        return
    back = reload(spec, suffix, tmp_path)
    yaml_again = reload(back, ".yaml", tmp_path)
    assert canonical(back) == canonical(spec)
    assert canonical(yaml_again) == canonical(spec)


def test_header_says_where_the_file_came_from(tmp_path):
    spec = load_rules(ROOT / "rules" / "paper.yaml")
    for suffix, comment in ((".fis", "%"), (".fll", "#"), (".fcl", "//")):
        head = render(spec, suffix).split("\n", 1)[0]
        assert head.startswith(comment) and "paper.yaml" in head and spec.sha256[:16] in head


def test_real_fis_converts_to_each_format_and_back(tmp_path):
    spec = load_rules(DATA / "fuzzylite" / "tipper.fis")
    for suffix in (".fll", ".fcl", ".yaml", ".fis"):
        assert canonical(reload(spec, suffix, tmp_path)) == canonical(spec)


# --- refusals: one located message, exit 2, nothing written ---------------------------------------
TIPPER_FIS = (DATA / "fuzzylite" / "tipper.fis").read_text()
TIPPER_FCL = (DATA / "fuzzylite" / "tipper.fcl").read_text()
TIPPER_FLL = """Engine: tipper
InputVariable: service
  enabled: true
  range: 0.000 10.000
  lock-range: false
  term: poor Gaussian 0.000 1.500
  term: good Gaussian 5.000 1.500
  term: excellent Gaussian 10.000 1.500
OutputVariable: tip
  enabled: true
  range: 0.000 30.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 200
  default: nan
  lock-previous: false
  term: cheap Triangle 0.000 5.000 10.000
  term: average Triangle 10.000 15.000 20.000
  term: generous Triangle 20.000 25.000 30.000
RuleBlock:
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  rule: if service is poor then tip is cheap
  rule: if service is good then tip is average
  rule: if service is excellent then tip is generous
"""

REFUSED = [
    # (suffix, text, old, new, expected line, words in the message)
    (".fis", TIPPER_FIS, "Type='mamdani'", "Type='tsukamoto'", 3, ["Type='mamdani' or Type='sugeno'"]),
    (".fis", TIPPER_FIS, "Type='mamdani'", "Type='sugeno'", 11, ["not a Sugeno defuzzification",
                                                              "wtaver, wtsum"]),
    (".fis", TIPPER_FIS, "ImpMethod='min'", "ImpMethod='bdif'", 9, ["ImpMethod='bdif'", "min, prod"]),
    (".fis", TIPPER_FIS, "AggMethod='max'", "AggMethod='bsum'", 10, ["AggMethod='bsum'", "max, probor, sum"]),
    (".fis", TIPPER_FIS, "'gaussmf',[1.500 5.000]", "'mycustommf',[1.500 5.000]", 18, ["mycustommf", "trimf"]),
    (".fis", TIPPER_FIS, "2.000 0.000 , 2.000", "2.000 0.000 , -2.000", 38, ["NOT on a conclusion"]),
    (".fis", TIPPER_FIS, "1.000 1.000 , 1.000", "1.000 1.500 , 1.000", 37, ["fraction .5 is no FIS hedge"]),
    # a misspelled key was ignored (centroid used for a DefuzMethod='mom'); a misspelled section
    # said only "expected Key=Value" (both found by a new user)
    (".fis", TIPPER_FIS, "DefuzzMethod='centroid'", "DefuzMethod='mom'", 11,
     ["unknown key 'DefuzMethod' in [System]", "did you mean 'DefuzzMethod'", "AggMethod, DefuzzMethod"]),
    (".fis", TIPPER_FIS, "AndMethod='min'", "AndMethd='min'", 7, ["'AndMethd'", "did you mean 'AndMethod'"]),
    (".fis", TIPPER_FIS, "NumMFs=3", "Foo=3", 16, ["unknown key 'Foo' in [Input1]", "Range, NumMFs", "MF1"]),
    (".fis", TIPPER_FIS, "[Rules]", "[Rulez]", 36, ["unknown section '[Rulez]'", "[Rules]"]),
    (".fis", TIPPER_FIS, "[Input1]", "[Inputs1]", 13, ["unknown section '[Inputs1]'", "[Input1]"]),
    (".fll", TIPPER_FLL, "implication: Minimum", "implication: Maximum", 24,
     ["implication Maximum", "Minimum, AlgebraicProduct, BoundedDifference"]),
    (".fll", TIPPER_FLL, "aggregation: Maximum", "aggregation: Minimum", 13, ["aggregation Minimum", "UnboundedSum"]),
    (".fll", TIPPER_FLL, "defuzzifier: Centroid 200", "defuzzifier: WeightedAverage", 17,
     ["tsukamoto system cannot have a trimf term", "'sigmf', 'smf', 'zmf'"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Constant 5.000", 9,
     ["mixes Constant/Linear terms with fuzzy sets"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Cosine 5.000 -10.000", 17,
     ["cosine parameter width must be > 0"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Ramp 5.000 5.000", 17,
     ["ramp needs start != end"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Binary 5.000 5.000", 17,
     ["Binary needs a finite start and a direction other than it"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Discrete 0 0 5 1 4 0", 17,
     ["non-decreasing x", "point 3"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Triangle 0 5 10 0.5", 17,
     ["height 0.5"]),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Triangle 0 inf 10", 17,
     ["infinite foot only on the outside"]),
    # (hedged conclusions and several rule blocks are read: tests/interop/test_fuzzylite_constructs.py)
    # (lock-previous is read: tests/interop/test_fuzzylite_constructs.py)
    (".fll", TIPPER_FLL, "lock-previous: false", "lock-previous: maybe", 16, ["takes true or false, got 'maybe'"]),
    (".fll", TIPPER_FLL, "conjunction: Minimum", "conjunction: UnboundedSum", 22, ["UnboundedSum", "EinsteinProduct"]),
    # a misspelled section header reads as a property of the section above; enabled: maybe was
    # called "a disabled variable" (both found by a new user)
    (".fll", TIPPER_FLL, "RuleBlock:\n", "RuleBlok:\n", 20, ["'RuleBlok'", "did you mean 'RuleBlock'"]),
    (".fll", TIPPER_FLL, "enabled: true", "enabled: maybe", 3, ["enabled takes true or false, got 'maybe'"]),
    (".fcl", TIPPER_FCL, "ACT : MIN;", "ACT : MAX;", 40, ["ACT : MAX", "MIN, PROD, BDIF"]),
    (".fcl", TIPPER_FCL, "METHOD : COG;", "METHOD : COGS;", 29, ["sugeno system cannot have a trimf term",
                                                             "'constant', 'function', 'linear'"]),
    (".fcl", TIPPER_FCL, "ACCU : MAX;", "ACCU : MIN;", 33, ["ACCU : MIN", "MAX, ASUM, SUM, BSUM, NSUM"]),
    (".fcl", TIPPER_FCL, "END_FUZZIFY", "END_FUZIFY", 19, ["'END_FUZIFY' (did you mean 'END_FUZZIFY'?)",
                                                          "it has RANGE, TERM, END_FUZZIFY"]),
    (".fcl", TIPPER_FCL, "METHOD : COG;", "METOD : COG;", 32, ["did you mean 'METHOD'", "ACCU, DEFAULT"]),
    (".fcl", TIPPER_FCL, "END_FUNCTION_BLOCK", "RULEBLOCK second\nEND_RULEBLOCK\nEND_FUNCTION_BLOCK", 46,
     ["several rule blocks"]),
]


# constructs once refused that now convert, and what the rule file says for them
ACCEPTED = [
    (".fis", TIPPER_FIS, "2.000 0.000 , 2.000", "2.200 0.000 , 2.000", "service is very good"),
    (".fis", TIPPER_FIS, "1.000 1.000 , 1.000", "1.000 1.300 , 1.000", "food is extremely rancid"),
    (".fis", TIPPER_FIS, "1.000 1.000 , 1.000", "-1.400 1.000 , 1.000", "service is not very very poor"),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Cosine 5.000 10.000",
     "cheap: {shape: cosine, params: [5, 10]}"),
    (".fll", TIPPER_FLL, "term: cheap Triangle 0.000 5.000 10.000", "term: cheap Triangle -inf 5.000 10.000",
     "cheap: {shape: trapmf, params: [0, 0, 5, 10]}"),
    (".fll", TIPPER_FLL, "if service is good then", "if service is Extremely good then", "service is extremely good"),
    (".fll", TIPPER_FLL, "if service is good then", "if service is seldom not good then", "service is seldom not good"),
    (".fll", TIPPER_FLL, "if service is good then", "if service is any then", "service is any then"),
    (".fcl", TIPPER_FCL, "TERM cheap := Triangle 0.000 5.000 10.000;", "TERM cheap := (0, 0) (5, 1) (7, 0.5) (10, 0);",
     "cheap: {shape: discrete, params: [0, 0, 5, 1, 7, 0.5, 10, 0]}"),
]


@pytest.mark.parametrize("suffix, text, old, new, said", ACCEPTED, ids=[f"{r[0]}:{r[3][:30]}" for r in ACCEPTED])
def test_constructs_fuzzylite_has_convert(suffix, text, old, new, said, tmp_path):
    assert old in text
    src = tmp_path / f"in{suffix}"
    src.write_text(text.replace(old, new, 1))
    out = tmp_path / "out.yaml"
    r = run_cli("rules", "convert", src, "-o", out)
    assert r.returncode == 0, r.stderr
    assert said in out.read_text()


@pytest.mark.parametrize("suffix, text, old, new, line, words", REFUSED,
                         ids=[f"{r[0]}:{r[3][:30]}" for r in REFUSED])
def test_unrepresentable_constructs_are_refused_where_they_are(suffix, text, old, new, line, words, tmp_path):
    assert old in text
    src = tmp_path / f"in{suffix}"
    src.write_text(text.replace(old, new, 1))
    out = tmp_path / "out.yaml"
    r = run_cli("rules", "convert", src, "-o", out)
    assert r.returncode == 2, r.stdout + r.stderr
    assert not out.exists() and not list(tmp_path.glob(".out*"))
    errors = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(errors) == 1 and "Traceback" not in r.stderr, r.stderr
    m = re.match(rf"{re.escape(str(src))}:(\d+):(\d+): (.*)", errors[0])
    assert m and int(m.group(1)) == line, errors[0]
    for w in words:
        assert w in m.group(3), errors[0]


def test_very_and_somewhat_on_a_gaussian_are_exact_terms():
    text = TIPPER_FLL.replace("if service is good then", "if service is very good then") \
                     .replace("if service is poor then", "if service is somewhat poor then")
    spec = check_foreign("t.fll", text).spec
    service = spec.variable("service")
    grid = service.grid
    good, very = service.term("good"), service.term("very_good")
    assert np.allclose(very.membership(grid), good.membership(grid) ** 2, atol=1e-12)
    assert np.allclose(service.term("somewhat_poor").membership(grid), np.sqrt(service.term("poor").membership(grid)),
                       atol=1e-12)


def test_a_rule_naming_a_missing_term_is_located_at_the_term_in_the_fll_file():
    text = TIPPER_FLL.replace("if service is good then tip is average", "if service is goood then tip is average")
    with pytest.raises(InputError) as e:
        check_foreign("t.fll", text)
    (p,) = e.value.problems
    line = text.split("\n")[p.location.line - 1]
    assert p.location.line == 26 and line[p.location.col - 1:].startswith("goood"), str(p)
    assert "did you mean 'good'" in p.message


def test_a_fis_code_beyond_the_terms_is_located_at_the_code():
    text = TIPPER_FIS.replace("3.000 2.000 , 3.000", "3.000 7.000 , 3.000")
    with pytest.raises(InputError) as e:
        check_foreign("t.fis", text)
    (p,) = e.value.problems
    assert (p.location.line, p.location.col) == (39, 7) and "has 2 membership functions" in p.message


def test_a_bad_parameter_is_located_at_the_fcl_term(tmp_path):
    text = TIPPER_FCL.replace("TERM average := Triangle 10.000 15.000 20.000", "TERM average := Triangle 20.000 15.000 10.000")
    with pytest.raises(InputError) as e:
        check_foreign("t.fcl", text)
    assert e.value.problems[0].location.line == 30 and "a <= b <= c" in e.value.problems[0].message


def test_export_refuses_what_the_target_cannot_hold(tmp_path):
    spec = load_rules(TWO_INPUTS)
    out = tmp_path / "x.fis"
    r = run_cli("rules", "convert", TWO_INPUTS, "-o", out)
    assert r.returncode == 2 and not out.exists()
    assert re.match(rf"{re.escape(str(TWO_INPUTS))}:\d+:\d+: this rule mixes 'and' and 'or'", r.stderr), r.stderr


def test_readers_are_bounded_before_work(monkeypatch):
    monkeypatch.setenv("FUZZYCLOTH_LIMIT_TERMS", "4")
    with pytest.raises(InputError, match="limit terms = 4"):
        check_foreign("t.fis", TIPPER_FIS)
    monkeypatch.setenv("FUZZYCLOTH_LIMIT_TERMS", "500")
    monkeypatch.setenv("FUZZYCLOTH_LIMIT_RULES", "2")
    with pytest.raises(InputError, match="limit rules = 2"):
        check_foreign("t.fll", TIPPER_FLL)


# --- CLI: check, the commands that take a rule file, eval ----------------------------------------------
def test_check_and_show_take_foreign_files():
    for f in ("tipper.fis", "tipper.fcl"):
        r = run_cli("check", DATA / "fuzzylite" / f)
        assert r.returncode == 0 and "2 input(s), 1 output(s), 3 rule(s)" in r.stdout, r.stderr
    r = run_cli("rules", "show", DATA / "fuzzylite" / "tipper1.fis", "--quiet")
    assert r.returncode == 0 and "gaussmf" in r.stdout and "no_fire 15" in r.stdout, r.stderr


def test_eval_on_a_grid_and_on_rows_matches_the_evaluator(tmp_path):
    from fuzzycloth.fuzzy.evaluator import Evaluator
    rules = DATA / "fuzzylite" / "tipper.fis"
    out = tmp_path / "grid.csv"
    r = run_cli("rules", "eval", rules, "--grid", 7, "-o", out, "--quiet")
    assert r.returncode == 0, r.stderr
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# fuzzycloth rules eval") and "deviation bound" in lines[1]
    assert lines[2] == "service,food,tip" and len(lines) == 3 + 49
    data = np.loadtxt(out, delimiter=",", comments="#", skiprows=3)
    ev = Evaluator(load_rules(rules))
    assert np.allclose(ev(service=data[:, 0], food=data[:, 1])["tip"], data[:, 2], rtol=0, atol=1e-8)
    rows = tmp_path / "rows.csv"
    rows.write_text("food,service\n1,2\n9.5,7\n")
    r = run_cli("rules", "eval", rules, rows, "--quiet")
    assert r.returncode == 0, r.stderr
    got = np.loadtxt(r.stdout.splitlines()[3:], delimiter=",")
    assert np.allclose(got[:, 2], ev(service=np.array([2, 7.0]), food=np.array([1, 9.5]))["tip"], atol=1e-8)


def test_eval_reports_the_deviation_from_a_published_fld(tmp_path):
    from .conftest import fuzzylite_examples
    root = fuzzylite_examples()
    if root is None:
        pytest.skip("pyfuzzylite (test extra) is not installed")
    r = run_cli("rules", "eval", DATA / "fuzzylite" / "tipper.fcl", root / "mamdani" / "matlab" / "tipper.fld",
                "-o", tmp_path / "out.csv", "--quiet")      # (-o /dev/null is refused: a device is never replaced)
    assert r.returncode == 0, r.stderr
    m = re.search(r"tip: max \|ours - reference\| = (\S+) \((\S+) of its range\)", r.stdout)
    assert m and float(m.group(2)) < 1e-3, r.stdout


def test_eval_bad_data_is_located(tmp_path):
    rows = tmp_path / "rows.csv"
    rows.write_text("service,food\n1,2\n3,x\n")
    r = run_cli("rules", "eval", DATA / "fuzzylite" / "tipper.fis", rows, "-o", tmp_path / "o.csv", "--quiet")
    assert r.returncode == 2 and f"{rows}:3:1: 'x' is not a number" in r.stderr, r.stderr
    assert not (tmp_path / "o.csv").exists()
    rows.write_text("service,fod\n1,2\n")
    r = run_cli("rules", "eval", DATA / "fuzzylite" / "tipper.fis", rows, "--quiet")
    assert r.returncode == 2 and "unknown column 'fod'" in r.stderr


def test_a_scene_runs_a_fis_controller_like_its_yaml(tmp_path):
    """The paper's rule base as .fis drives the flag exactly as the YAML does (controller.rules)."""
    fis = tmp_path / "paper.fis"
    assert run_cli("rules", "convert", "paper", "-o", fis).returncode == 0
    from fuzzycloth.fuzzy.evaluator import Evaluator
    a, b = Evaluator(load_rules(ROOT / "rules" / "paper.yaml")), Evaluator(load_rules(fis))
    x = np.linspace(*a.spec.inputs[0].universe, 501)
    assert np.array_equal(a(x), b(x))
    assert canonical(a.spec) == canonical(b.spec)


def test_the_cli_knows_the_foreign_suffixes_without_importing_the_readers():
    """cli.py decides whether a file is .fis/.fll/.fcl from the one format registry (no fuzzy
    import), which the readers take their list from; every format it names has its reader and writer."""
    from fuzzycloth import rule_formats
    from fuzzycloth.fuzzy import formats
    assert formats.is_foreign is rule_formats.is_foreign and formats.FOREIGN is rule_formats.FOREIGN
    for suffix, f in rule_formats.FORMATS.items():
        module = formats._module(suffix)
        assert callable(module.write) and (not f.foreign or callable(module.read)), suffix
