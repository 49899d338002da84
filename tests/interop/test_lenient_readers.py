"""What MATLAB and jFuzzyLogic write and read, read with one located note (not a refusal); what
they do not read, still refused where it is wrong."""
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.formats import render
from fuzzycloth.fuzzy.rulefile import check_foreign, check_rules

from .conftest import DATA, canonical, run_cli

REAL = DATA / "real"

FIS = """[System]
Name='lights'
Type='mamdani'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='Light Level'
Range=[0 10]
NumMFs=2
MF1='half-open':'trimf',[0 0 10]
MF2='Jasność':'trimf',[0 10 10]

[Output1]
Name='dV*'
Range=[0 1]
NumMFs=2
MF1='Sıfır':'trimf',[0 0 1]
MF2='high':'trimf',[0 1 1]

[Rules]
1, 1 (1) : 1
2, 2 (1) : 1
"""


def notes(report):
    return [str(w) for w in report.warnings]


def refusal(path, text):
    with pytest.raises(InputError) as e:
        check_foreign(path, text)
    return str(e.value.problems[0])


def test_any_name_is_kept_as_a_title_beside_an_identifier_and_written_back():
    r = check_foreign("n.fis", FIS)
    s = r.spec
    assert [(v.name, v.title) for v in s.inputs + s.outputs] == [("Light_Level", "Light Level"), ("dV_star", "dV*")]
    assert [(t.label, t.title) for t in s.inputs[0].terms] == [("half_open", "half-open"), ("Jasnosc", "Jasność")]
    assert s.outputs[0].terms[0].label == "Sifir"
    # one located note per renamed name, at the name
    assert any(n.startswith("n.fis:15:7: warning: the input 'Light Level' is no identifier") and "'Light_Level'" in n
               for n in notes(r))
    back = render(s, ".fis")
    assert "Name='Light Level'" in back and "MF2='Jasność':'trimf'" in back and "Name='dV*'" in back
    again = check_foreign("again.fis", back).spec
    assert canonical(again) == canonical(s)
    yaml_text = render(s, ".yaml")
    from fuzzycloth.fuzzy.rulefile import load_rules
    assert canonical(load_rules("x.yaml", yaml_text)) == canonical(s)


@pytest.mark.parametrize("suffix", [".fll", ".fcl"])
def test_titles_survive_formats_whose_names_are_identifiers(suffix):
    s = check_foreign("n.fis", FIS).spec
    text = render(s, suffix)
    back = check_foreign("n" + suffix, text).spec
    assert [(v.name, v.title) for v in back.inputs + back.outputs] == [("Light_Level", "Light Level"), ("dV_star", "dV*")]
    assert [t.title for t in back.inputs[0].terms] == ["half-open", "Jasność"]
    assert canonical(back) == canonical(s)


def test_rules_show_names_both_and_input_takes_the_identifier(tmp_path):
    f = tmp_path / "lights.fis"
    f.write_text(FIS, encoding="utf-8")
    r = run_cli("rules", "show", f, "--quiet")
    assert r.returncode == 0, r.stderr
    assert "input Light_Level (in the file: 'Light Level')" in r.stdout
    assert "(in the file: 'half-open')" in r.stdout
    r = run_cli("rules", "explain", f, "--input", "Light_Level=2.5")
    assert r.returncode == 0, r.stderr


def test_float_noise_is_read_as_zero_with_a_note_but_subnormal_numbers_stay_refused():
    noisy = FIS.replace("MF1='half-open':'trimf',[0 0 10]", "MF1='half-open':'trimf',[-1.388e-16 6.939e-18 10]")
    r = check_foreign("n.fis", noisy)
    assert r.spec.inputs[0].terms[0].params == (0.0, 0.0, 10.0)
    assert sum("is read as 0" in n for n in notes(r)) == 2
    assert "n.fis:18:26: " in refusal("n.fis", FIS.replace("[0 0 10]", "[1e-320 0 10]", 1))
    # noise is not noise on a universe where it may mean something
    tiny = noisy.replace("Range=[0 10]", "Range=[0 1e-7]").replace(" 10]", " 1e-7]")
    assert "would be read as 0" in refusal("n.fis", tiny)


def test_extra_parameters_counts_and_case_are_what_matlab_reads():
    text = (FIS.replace("[System]", "[system]").replace("NumRules=2", "NumRules=5").replace("NumMFs=2", "NumMFs=3", 1)
            .replace("MF1='Sıfır':'trimf',[0 0 1]", "MF1='Sıfır':'smf',[0 1 7]").replace("AndMethod", "andmethod"))
    r = check_foreign("n.fis", text)
    assert r.spec.outputs[0].terms[0].params == (0.0, 1.0)
    found = notes(r)
    assert any("smf takes 2 parameters; the 1 after them (7) are ignored" in n for n in found)
    assert any(n.startswith("n.fis:7:10: warning: NumRules=5 but [Rules] has 2 row(s)") for n in found)
    assert any("NumMFs=3 but 'Light Level' has 2 MF line(s)" in n for n in found)


def test_duplicate_term_names_are_resolved_by_index():
    text = FIS.replace("MF2='Jasność'", "MF2='half-open'")
    r = check_foreign("n.fis", text)
    labels = [t.label for t in r.spec.inputs[0].terms]
    assert labels == ["half_open", "half_open_2"]
    assert str(r.spec.rules[1].antecedent) == "Light_Level is half_open_2"
    assert any("is given twice (rules refer to terms by index)" in n for n in notes(r))


def test_a_centre_outside_the_universe_is_a_note_for_a_foreign_file():
    r = check_rules(REAL / "JakubNovak45__fuzzy.fis")
    assert any(":28:24: warning: term 'neglar': trapmf centre -524.2 lies outside the universe" in n for n in notes(r))


@pytest.mark.parametrize("encoding, word", [("cp1250", "Jasność"), ("cp1254", "Sıfır"), ("cp1252", "Größe")])
def test_a_file_in_a_windows_code_page_is_detected_and_said_once(tmp_path, encoding, word):
    text = FIS.replace("Jasność", word).replace("Sıfır", word if encoding != "cp1250" else "zero")
    f = tmp_path / "cp.fis"
    f.write_bytes(text.encode(encoding))
    r = check_rules(f)
    found = [n for n in notes(r) if "code page" in n]
    assert len(found) == 1 and f"read as the Windows code page {encoding}" in found[0]
    assert word in [t.title or t.label for v in r.spec.inputs + r.spec.outputs for t in v.terms]
    assert found[0].startswith(f"{f}:19:")          # the first byte that is not UTF-8


def test_broken_files_stay_refused_at_the_mistake():
    assert "n.fis:18:18: membership function 'tramf' has no scikit-fuzzy equivalent" in \
        refusal("n.fis", FIS.replace("'half-open':'trimf'", "'half-open':'tramf'"))
    assert "no [Rules] section" in refusal("n.fis", FIS.split("[Rules]")[0])
    assert "rules must have at least 1 items" in refusal("n.fis", FIS.split("[Rules]")[0] + "[Rules]\n")


FCL = """FUNCTION_BLOCK f
VAR_INPUT
  x : REAL;
END_VAR
VAR_OUTPUT
  y : REAL;
  z : REAL;
END_VAR
FUZZIFY x
  TERM lo := TRIAN 0 0 10;
  TERM hi := TRAPE 0 10 20 20;
  TERM never := (3, 0) (5, 0);
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0 .. 1);
  TERM a := (0, 1) (1, 0);
  TERM b := (0, 0) (1, 1);
  ACCU:MAX;
  METHOD:COG;
  DEFAULT := 0;
END_DEFUZZIFY
DEFUZZIFY z
  RANGE := (0 .. 1);
  TERM a := (0, 0) (0, 1) (1, 0);
  TERM b := (0, 0) (1, 1) (1, 0);
  METHOD : COG;
  DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK r
  AND:MIN;
  RULE 1 : IF x IS lo THEN y IS a, z IS a;
  RULE 2 : IF x IS hi THEN y IS b , z IS b;
END_RULEBLOCK
END_FUNCTION_BLOCK
"""


def test_fcl_as_jfuzzylogic_writes_it():
    r = check_foreign("f.fcl", FCL)
    s = r.spec
    assert s.inputs[0].universe == (0.0, 20.0)          # no RANGE: from the terms, as jFuzzyLogic
    assert [t.label for t in s.inputs[0].terms] == ["lo", "hi"]
    assert any("f.fcl:12:17: warning: term 'never' of 'x' is 0 at every point" in n for n in notes(r))
    assert [str(c) for c in s.rules[0].consequents] == ["y is a", "z is a"]
    z = {t.label: (t.shape, t.params) for t in s.outputs[1].terms}
    assert z == {"a": ("trimf", (0.0, 0.0, 1.0)), "b": ("trimf", (0.0, 1.0, 1.0))}
    # a rule naming the left-out term is refused, at the rule
    bad = FCL.replace("IF x IS hi THEN", "IF x IS never THEN")
    assert refusal("f.fcl", bad).startswith("f.fcl:32:")


def test_point_terms_are_reduced_to_the_fewest_points():
    from fuzzycloth.fuzzy.formats._common import discrete_term, simplify_points
    assert simplify_points([0, 1, 2, 3, 4], [0, 0, 0.5, 1, 1]) == ([1, 3], [0, 1])
    assert discrete_term([4, 0, 6, 1, 7, 1, 10, 0], (0, 10)) == ("trapmf", [4, 6, 7, 10])
    assert discrete_term([0, 1, 3, 1, 6, 0], (0, 10)) == ("trapmf", [0, 0, 3, 6])
