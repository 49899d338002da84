"""YAML syntax errors, indentation above all, read as one plain message per
mistake that says which way to move the line, located where the mistake is, through the real
CLI; and over every one-line re-indentation of the shipped rule file and scene, no message
quotes PyYAML's parser words."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.yamlsource import load_document

ROOT = Path(__file__).resolve().parents[1]
PAPER = (ROOT / "rules" / "paper.yaml").read_text()
FLAG = (ROOT / "configs" / "paper_flag.yaml").read_text()
RAW = ("while parsing", "while scanning", "<block end>", "<block mapping start>", "<block sequence start>",
       "mapping values are not allowed", "expected '<document start>'", "could not find expected",
       "YAML syntax error", "unexpected character")


def check(tmp_path, text, name="f.yaml"):
    path = tmp_path / name
    path.write_text(text)
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "check", name], capture_output=True, text=True,
                       cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    for raw in RAW:
        assert raw not in r.stderr, r.stderr
    return lines


def _lines():
    return PAPER.split("\n")


def _number(lines, startswith):
    return next(i for i, l in enumerate(lines) if l.startswith(startswith))


def test_outputs_indented_under_inputs_is_one_message_saying_indent_it_less(tmp_path):
    lines = _lines()
    i, j = _number(lines, "outputs:"), _number(lines, "rules:")
    text = "\n".join(lines[:i] + ["  " + l if l else l for l in lines[i:j]] + lines[j:])
    got = check(tmp_path, text)
    assert len(got) == 1, got                         # not also "missing required key 'outputs'"
    assert got[0].startswith(f"f.yaml:{i + 1}:3: 'outputs' is indented under 'inputs'"), got
    assert "indent it (and the lines under it) less, to column 1, in line with 'inputs:'" in got[0]


def test_a_term_indented_too_far_says_less_and_where_to(tmp_path):
    lines = _lines()
    k = next(i for i, l in enumerate(lines) if l.strip().startswith("NM:"))
    lines[k] = "   " + lines[k]
    got = check(tmp_path, "\n".join(lines))
    assert got == [f"f.yaml:{k + 1}:10: this line is indented 3 spaces more than `NB:` on the line above (line {k}), "
                   "which already has its value; indent it less, to column 7, in line with `NB:`"]


def test_a_key_between_two_levels_names_both_ways(tmp_path):
    lines = _lines()
    k = next(i for i, l in enumerate(lines) if "resolution" in l)
    lines[k] = lines[k][1:]
    got = check(tmp_path, "\n".join(lines))
    assert len(got) == 1 and got[0].startswith(f"f.yaml:{k + 1}:4: this line is indented 3 spaces"), got
    assert "indent it 1 space more, to column 5 as `universe:`" in got[0]
    assert "or 1 space less, to column 3 as `effective_force:`" in got[0]


def test_an_over_indented_rule_is_an_indentation_message_not_a_rule_syntax_error(tmp_path):
    lines = _lines()
    k = _number(lines, "rules:") + 2                 # the second rule
    lines[k] = "  " + lines[k]
    got = check(tmp_path, "\n".join(lines))
    assert got == [f"f.yaml:{k + 1}:5: this list item is indented 2 spaces more than the item above (line {k}), so "
                   f"YAML reads it as the rest of that item's text; indent it less, to column 3, as the '-' on line {k}"]


def test_a_rule_indented_too_little(tmp_path):
    lines = _lines()
    k = _number(lines, "rules:") + 2
    lines[k] = lines[k][2:]
    got = check(tmp_path, "\n".join(lines))
    assert got == [f"f.yaml:{k + 1}:1: this list item is indented 2 spaces less than the item above (line {k}, "
                   "column 3): the items of one list start in the same column; indent it 2 spaces more, to column 3"]


def test_a_key_indented_less_than_its_neighbours_is_located_at_itself(tmp_path):
    lines = FLAG.split("\n")
    k = next(i for i, l in enumerate(lines) if l.strip().startswith("duration:"))
    lines[k] = lines[k][2:]
    got = check(tmp_path, "\n".join(lines))
    assert got == [f"f.yaml:{k + 1}:1: this line is indented 2 spaces less than the entries on either side of it "
                   f"(line {k} and line {k + 2}, column 3): indent it 2 spaces more, to column 3"]


def test_plain_words_for_the_other_syntax_errors(tmp_path):
    assert check(tmp_path, "format: fuzzycloth/rules\nname: a: b\n") == [
        "f.yaml:2:8: a second ': ' on this line: a value cannot hold 'key: value' on the same line; put the value "
        "in quotes if the colon belongs to it, or move the inner key to its own line, indented under its parent"]
    got = check(tmp_path, "format: fuzzycloth/rules\n\tname: abc\n")
    assert len(got) == 1 and got[0].startswith("f.yaml:2:1: a tab character here: YAML indents with spaces only")
    got = check(tmp_path, 'format: fuzzycloth/rules\nname: "abc\n')
    assert got == ["f.yaml:3:1: the file ends inside a quoted text: close the quote (it opens on line 2, column 7)"]
    got = check(tmp_path, " format: fuzzycloth/rules\nversion: 1\n")
    assert len(got) == 1 and "indent line 1 less, to column 1" in got[0] and got[0].startswith("f.yaml:2:1: ")


def _reindented(text):
    lines = text.split("\n")
    for i, l in enumerate(lines):
        if not l.strip() or l.lstrip().startswith("#"):
            continue
        for d in (-2, -1, 1, 2, 3):
            if d < 0 and len(l) - len(l.lstrip()) < -d:
                continue
            m = list(lines)
            m[i] = l[-d:] if d < 0 else " " * d + l
            yield i + 1, d, "\n".join(m)


@pytest.mark.parametrize("name,text", [("paper.yaml", PAPER), ("paper_flag.yaml", FLAG)])
def test_every_one_line_reindentation_reads_as_plain_words_near_the_line(name, text):
    broken = 0
    for changed, d, mutated in _reindented(text):
        try:
            load_document(name, mutated)
            continue
        except InputError as e:
            problems = e.problems
        broken += 1
        assert len(problems) == 1
        p = problems[0]
        assert not any(raw in p.message for raw in RAW), (changed, d, p.message)
        assert re.search(r"indent|column|quote|':'|key: value", p.message), (changed, d, p.message)
        # located at the changed line or at the first line after it that the change broke
        assert changed <= p.location.line <= changed + 8, (changed, d, str(p))
    assert broken > 100


def test_random_edits_never_leave_parser_words_or_break_the_translation():
    """Lines re-indented, cut, doubled, deleted; characters YAML treats specially inserted: every
    syntax error still reads as plain words (the translation never falls back to PyYAML's)."""
    import random
    import yaml
    from fuzzycloth.yamlsource import syntax_message
    sources = [PAPER, FLAG, (ROOT / "configs" / "studies" / "work_precision.yaml").read_text()]
    rnd = random.Random(16)
    seen = 0
    for _ in range(800):
        t = rnd.choice(sources).split("\n")
        for _ in range(rnd.randint(1, 3)):
            i = rnd.randrange(len(t))
            op = rnd.random()
            if op < .3:
                t[i] = " " * rnd.randint(1, 5) + t[i]
            elif op < .5:
                t[i] = t[i][rnd.randint(1, 4):]
            elif op < .6:
                t.insert(i, t[i])
            elif op < .7:
                del t[i]
            elif op < .85 and t[i]:
                j = rnd.randrange(len(t[i]))
                t[i] = t[i][:j] + rnd.choice(":-[]{}'\"#\t&*!|>%@` ") + t[i][j:]
            else:
                t[i] = t[i].replace(":", "", 1)
        text = "\n".join(t)
        try:
            yaml.SafeLoader(text).get_single_node()
            continue
        except yaml.MarkedYAMLError as e:
            line, col, message = syntax_message(text, e)
        except yaml.YAMLError:
            continue
        seen += 1
        assert 1 <= line <= len(t) + 1 and col >= 1
        assert not any(raw in message for raw in RAW), message
    assert seen > 300
