"""Mutants of real .fis/.fll/.fcl files that gave a traceback or a poorly located message: an
empty FCL term definition (check and convert, through the CLI), a NUL character (located at
it), an unknown .fll property (located at its key) and a .fis rule weight past 1 (said as the
rule's number, at its place in the file)."""
import re

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.rulefile import check_foreign

from .conftest import run_cli
from .test_formats import TIPPER_FCL, TIPPER_FIS, TIPPER_FLL


def _only_problem(path, text):
    with pytest.raises(InputError) as e:
        check_foreign(path, text)
    (p,) = e.value.problems
    return p


@pytest.mark.parametrize("definition", ["", " ", "  "])
def test_an_empty_fcl_term_definition_is_one_located_message_in_check_and_convert(definition, tmp_path):
    old = "TERM poor := Gaussian 0.000 1.500;"
    assert old in TIPPER_FCL
    src = tmp_path / "empty.fcl"
    src.write_text(TIPPER_FCL.replace(old, f"TERM poor :={definition};"))
    line = TIPPER_FCL[:TIPPER_FCL.index(old)].count("\n") + 1
    for args in (("check", src), ("rules", "convert", src, "-o", tmp_path / "out.yaml")):
        r = run_cli(*args)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        (msg,) = r.stderr.strip().splitlines()
        assert re.match(rf"{re.escape(str(src))}:{line}:\d+: term 'poor' of 'service' has no definition", msg), msg
    assert not (tmp_path / "out.yaml").exists()


@pytest.mark.parametrize("suffix, text", [(".fis", TIPPER_FIS), (".fll", TIPPER_FLL), (".fcl", TIPPER_FCL)])
def test_a_nul_character_is_located_at_it(suffix, text):
    lines = text.split("\n")
    lines[4] = lines[4][:3] + "\0" + lines[4][3:]
    p = _only_problem(f"nul{suffix}", "\n".join(lines))
    assert (p.location.line, p.location.col) == (5, 4), str(p)
    assert "NUL" in p.message


@pytest.mark.parametrize("old, new", [("  lock-range: false", "  lock-rang: false"),
                                      ("  lock-previous: false", "  lock-previus: false")])
def test_an_unknown_fll_property_is_located_at_its_key(old, new):
    assert old in TIPPER_FLL
    text = TIPPER_FLL.replace(old, new, 1)
    p = _only_problem("t.fll", text)
    line = text.split("\n")[p.location.line - 1]
    assert line == new and p.location.col == 3, str(p)
    assert "unknown" in p.message and "did you mean" in p.message


def test_a_fis_rule_weight_past_one_names_the_rule_by_its_number():
    rows = TIPPER_FIS.split("[Rules]")[1].strip().split("\n")
    assert "(1" in rows[1]
    text = TIPPER_FIS.replace(rows[1], re.sub(r"\(1(\.0*)?\)", "(1.5)", rows[1]), 1)
    p = _only_problem("t.fis", text)
    assert "the weight of rule 2 must be <= 1, got 1.5" in p.message and "rules/" not in p.message, str(p)
    line = text.split("\n")[p.location.line - 1]
    assert line[p.location.col - 1:].startswith("1.5"), str(p)


@pytest.mark.parametrize("suffix", [".fis", ".fll", ".fcl"])
def test_a_file_that_is_not_of_its_format_is_not_quoted(suffix):
    text = "root:x:0:0:s3cr3t:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n"
    p = _only_problem(f"passwd{suffix}", text)
    assert (p.location.line, p.location.col) == (1, 1), str(p)
    assert "root" not in p.message and "s3cr3t" not in p.message and "daemon" not in p.message, str(p)
