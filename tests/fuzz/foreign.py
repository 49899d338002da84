"""Mutations of MATLAB `.fis`, fuzzylite `.fll` and IEC 61131-7 `.fcl` rule files, for the fuzzer.

The seeds are real files (tests/interop/data/; the `.fll` ones are fuzzylite's tipper and the
`.fis` seeds written as `.fll` by fuzzycloth's own writer). A mutation is structure-aware
(the file split into its sections: `[System]`/`[Input1]`/... of a `.fis`, the unindented
`Engine:`/`InputVariable:`/... blocks of a `.fll`, the `FUZZIFY`/`DEFUZZIFY`/`RULEBLOCK`
blocks of a `.fcl`; a section dropped, duplicated or swapped; a statement's key, name or
number replaced by a hostile one; an empty term definition or name; many copies of a rule
or a term) or byte-level (a byte inserted, replaced or removed; NUL, a lone surrogate
(invalid UTF-8 once written), CR, a BOM; the file cut short). Every choice is drawn from a
`Chooser` (tests/fuzz/mutate.py), so the same code runs under hypothesis and a seeded
random.Random.
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

from .mutate import ROOT, Chooser

DATA = ROOT / "tests" / "interop" / "data"
SUFFIXES = (".fis", ".fll", ".fcl")

NUMBERS = ["nan", "inf", "-inf", "1e400", "-1e308", "1e-320", "5e-324", "0", "-0", "-1", "1.5", "1e15", "1e300",
           "0x10", "1,5", "1..2", "--1", "+", ".", "", "9" * 400, "1e", "١٢"]
NAMES = ["", " ", "x" * 300, "ünï", "a b", "'", "\"", "if", "then", "is", "and", "or", "not", "very", "RULE", "TERM",
         "END_FUZZIFY", "[Rules]", "Name", "\u202e", "𝔘", "0abc", "_", "a-b", "a.b", "NB"]
BYTES = ["\x00", "\x1b", "\ufeff", "\r", "\t", "\udcff", "\ud800", "'", '"', "(", ")", "[", "]", ",", ";", ":", "=",
         "#", "%", "//", "(*", "*)", "..", "\n", " ", "é", "\x7f", "\x0c"]
STRUCTURE = {
    ".fis": ["[System]", "[Input1]", "[Input3]", "[Output1]", "[Output2]", "[Rules]", "NumInputs=1000000",
             "NumMFs=0", "NumMFs=-1", "NumRules=999999999", "Range=[1 0]", "Range=[0 0]", "Range=[]", "Range=[0 1 2]",
             "MF1='a':'trimf',[]", "MF1='a':'trimf',[0 1]", "MF1='':'trimf',[0 1 2]", "MF9='a':'nosuchmf',[0 1 2]",
             "MF1='a':'trimf',[2 1 0]", "MF1='a':'gaussmf',[0 0]", "Type='sugeno'", "Name=", "Name=''",
             "1 1, 1 (1.5) : 1", "9 9, 9 (1) : 1", "1 1, 1 (1) : 3", "-1 -1, -1 (1) : 1", "1 1, 1 (nan) : 1",
             "1 1 1 1 1 1, 1 (1) : 1", "0 0, 0 (1) : 1", "1, 1 (1) : 1", "DefuzzMethod='wtaver'", "AndMethod='prod'"],
    ".fll": ["Engine:", "InputVariable:", "InputVariable: x", "OutputVariable: y", "RuleBlock:", "  range: 1 0",
             "  range: 0 0", "  range:", "  range: nan inf", "  term:", "  term: a", "  term: a Triangle",
             "  term: a Triangle 2 1 0", "  term: a Discrete 0 0 1", "  term: a Discrete", "  term:  Triangle 0 1 2",
             "  term: a Nosuch 0 1 2", "  term: a Gaussian 0 0", "  rule:", "  rule: if", "  rule: if x is a then",
             "  rule: if service is poor then tip is cheap with 1.5", "  rule: if service is not very very poor "
             "then tip is cheap", "  default: nan", "  default:", "  enabled: false", "  lock-range: maybe",
             "  defuzzifier: Centroid 0", "  defuzzifier: Centroid 1000000000", "  defuzzifier:", "  unknown: 1"],
    ".fcl": ["FUNCTION_BLOCK", "END_FUNCTION_BLOCK", "VAR_INPUT", "END_VAR", "FUZZIFY", "END_FUZZIFY", "DEFUZZIFY",
             "END_DEFUZZIFY", "RULEBLOCK", "END_RULEBLOCK", "  RANGE := (1 .. 0);", "  RANGE := ();", "  RANGE :=",
             "  TERM BRIGHT :=;", "  TERM := Triangle 0 1 2;", "  TERM a := ;", "  TERM a := (0,0)(1,1)(0,0);",
             "  TERM a := (0,0);", "  TERM a := Triangle 2 1 0;", "  TERM a := Nosuch 0 1 2;", "  TERM a := (,);",
             "  METHOD : NOSUCH;", "  METHOD :;", "  DEFAULT := ;", "  DEFAULT := NC;", "  ACCU : ;", "  ACT : PROD;",
             "  RULE 1 : if then tip is cheap;", "  RULE : ;", "  RULE 1 : if service is poor then tip is cheap WITH 1.5;",
             "  x: REAL;", "  : REAL;", "  x: INT;", ";", "(* unclosed comment", "  RULE 1 : if service is poor"],
}


@lru_cache(maxsize=None)
def seeds(suffix: str) -> tuple[str, ...]:
    """The real files a mutation of `suffix` starts from."""
    if suffix == ".fis":
        return tuple(p.read_text(encoding="utf-8") for p in sorted((DATA / "fuzzylite").glob("*.fis")))
    if suffix == ".fcl":
        return tuple(p.read_text(encoding="utf-8") for p in sorted(DATA.glob("*/*.fcl")))
    from tests.interop.test_formats import TIPPER_FLL

    from fuzzycloth.errors import InputError
    from fuzzycloth.fuzzy.formats import render
    from fuzzycloth.fuzzy.rulefile import check_foreign
    out = [TIPPER_FLL]
    for name in ("tipper.fis", "shower.fis", "tank.fis", "mam21.fis"):
        path = DATA / "fuzzylite" / name
        try:
            out.append(render(check_foreign(str(path)).spec, ".fll"))
        except InputError:
            pass
    return tuple(out)


def _blocks(suffix: str, lines: list[str]) -> list[tuple[int, int]]:
    """(start, end) line ranges of the file's sections."""
    if suffix == ".fis":
        starts = [i for i, ln in enumerate(lines) if ln.strip().startswith("[")]
    elif suffix == ".fll":
        starts = [i for i, ln in enumerate(lines) if ln and not ln[0].isspace() and ":" in ln]
    else:
        starts = [i for i, ln in enumerate(lines)
                  if re.match(r"\s*(FUZZIFY|DEFUZZIFY|RULEBLOCK|VAR_INPUT|VAR_OUTPUT)\b", ln)]
    starts = starts or [0]
    return [(s, (starts[k + 1] if k + 1 < len(starts) else len(lines))) for k, s in enumerate(starts)]


_TOKEN = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[A-Za-z_][A-Za-z0-9_]*")


def _retoken(line: str, c: Chooser) -> str:
    """A number or a name of `line` replaced by a hostile one."""
    toks = list(_TOKEN.finditer(line))
    if not toks:
        return line + c.choice(NUMBERS + NAMES)
    m = c.choice(toks)
    new = c.choice(NUMBERS) if m.group()[0] in "+-.0123456789" else c.choice(NAMES + NUMBERS[:4])
    return line[:m.start()] + new + line[m.end():]


def mutate_structure(suffix: str, text: str, c: Chooser) -> str:
    lines = text.split("\n")
    for _ in range(c.int(1, 3)):
        blocks = _blocks(suffix, lines)
        s, e = c.choice(blocks)
        op = c.int(0, 8)
        if op == 0:                                  # drop a section
            del lines[s:e]
        elif op == 1:                                # duplicate a section (twice the same variable)
            lines[e:e] = lines[s:e]
        elif op == 2 and len(blocks) > 1:            # swap two sections
            s2, e2 = c.choice(blocks)
            if (s2, e2) != (s, e):
                a, b = lines[s:e], lines[s2:e2]
                if s < s2:
                    lines[s2:e2] = a
                    lines[s:e] = b
                else:
                    lines[s:e] = b
                    lines[s2:e2] = a
        elif op == 3:                                # a hostile statement inside a section
            lines.insert(c.int(s, max(s, e - 1)) + (1 if e > s else 0), c.choice(STRUCTURE[suffix]))
        elif op == 4:                                # a statement replaced by a hostile one
            i = c.int(s, max(s, e - 1))
            if i < len(lines):
                lines[i] = c.choice(STRUCTURE[suffix])
        elif op == 5:                                # a number or name in a statement replaced
            i = c.int(s, max(s, e - 1))
            if i < len(lines):
                lines[i] = _retoken(lines[i], c)
        elif op == 6:                                # many copies of one statement (work budgets)
            i = c.int(s, max(s, e - 1))
            if i < len(lines):
                lines[i:i] = [lines[i]] * c.choice([2, 50, 600, 12_000])
        elif op == 7:                                # a statement's value emptied after its separator
            i = c.int(s, max(s, e - 1))
            if i < len(lines):
                m = re.search(r"(:=|=|:)", lines[i])
                if m:
                    lines[i] = lines[i][:m.end()] + c.choice(["", " ", ";", " ;", " " + "x" * 300, " " + "(" * 200])
        else:                                        # a statement's leading word changed in case or spelling
            i = c.int(s, max(s, e - 1))
            if i < len(lines) and lines[i].strip():
                w = lines[i].strip().split()[0]
                lines[i] = lines[i].replace(w, c.choice([w.lower(), w.upper(), w[:-1], w + w[-1], w[::-1]]), 1)
    return "\n".join(lines)


def mutate_bytes(text: str, c: Chooser) -> str:
    for _ in range(c.int(1, 4)):
        op = c.int(0, 3)
        p = c.int(0, max(0, len(text) - 1))
        if op == 0:                                  # a byte inserted
            text = text[:p] + c.choice(BYTES) + text[p:]
        elif op == 1:                                # a byte replaced
            text = text[:p] + c.choice(BYTES) + text[p + 1:]
        elif op == 2:                                # a byte removed
            text = text[:p] + text[p + 1:]
        else:                                        # the file cut short
            text = text[:p]
    return text


def mutant(suffix: str, c: Chooser) -> str:
    """One mutated file of `suffix` ('.fis', '.fll' or '.fcl')."""
    text = c.choice(seeds(suffix))
    if c.int(0, 3):
        text = mutate_structure(suffix, text, c)
    if c.int(0, 2) == 0:
        text = mutate_bytes(text, c)
    return text
