"""The three readers on hostile input: structure-aware mutations of real files give a loaded
spec or an InputError at a location inside the file, never another exception, and no input
makes a reader work past its budgets."""
import os
import string

from hypothesis import HealthCheck, given, settings, strategies as st

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.rulefile import check_foreign

from .conftest import DATA
from .test_formats import TIPPER_FLL
from .test_terms import ALL_TERMS_FLL

SEEDS = {".fis": (DATA / "fuzzylite" / "shower.fis").read_text(), ".fll": TIPPER_FLL, ".fll2": ALL_TERMS_FLL,
         ".fcl": (DATA / "fuzzylite" / "shower.fcl").read_text(),
         ".fcl2": (DATA / "jfuzzylogic" / "tipper.fcl").read_text(),
         ".fll3": TIPPER_FLL.replace("term: cheap Triangle 0.000 5.000 10.000",
                                     "term: cheap Function lt(x, 5) * x / 5 + ge(x, 5) * max(0, (10 - x) / 5)")}
TOKENS = ["nan", "inf", "-inf", "1e400", "1e-320", "0", "-1", "(", ")", ",", ":", ";", "=", "[", "]", "'", "\0",
          "not", "very", "any", "with", "and", "or", "is", "if", "then", "RULE", "TERM", "END_FUZZIFY",
          "RuleBlock:", "[Rules]", "[Input1]", "MF1=", "Triangle", "Discrete", "\n", " " * 3, "x" * 300,
          "somewhat", "extremely", "seldom", "Cosine", "Concave", "Spike", "SemiEllipse", "Arc", "Binary",
          "Rectangle", "Ramp", "Trapezoid", "1.2", "-2.4", "0.3", "0.333 inf", "-inf 0",
          "Function", "x", "^", "**", "__import__", "lambda", "sin(", "pow(x, ", "(" * 60, "x.y", "'a'", "eq(x,1)"]


@st.composite
def mutated(draw):
    kind = draw(st.sampled_from(sorted(SEEDS)))
    lines = SEEDS[kind].split("\n")
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["token", "drop", "dup", "chars", "swap"]))
        line = lines[i]
        if op == "token":
            pos = draw(st.integers(0, len(line)))
            lines[i] = line[:pos] + draw(st.sampled_from(TOKENS)) + line[pos:]
        elif op == "drop":
            del lines[i]
            if not lines:
                lines = [""]
        elif op == "dup":
            lines[i:i] = [line] * draw(st.integers(1, 50))
        elif op == "chars":
            lines[i] = draw(st.text(string.printable, max_size=40))
        else:
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
    return kind[:4], "\n".join(lines)


@settings(max_examples=int(os.environ.get("FUZZYCLOTH_FUZZ_EXAMPLES", 120)), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_readers_never_crash(case):
    suffix, text = case
    path = f"fuzzed{suffix}"
    try:
        check_foreign(path, text)
    except InputError as e:
        n_lines = text.count("\n") + 1
        for p in e.problems:
            assert p.location.path == path
            assert 0 <= p.location.line <= n_lines, str(p)


# inputs the fuzzer broke, kept as regressions
FOUND = [
    (".fcl", SEEDS[".fcl"].replace("\nVAR_INPUT", "\n;\nVAR_INPUT", 1)),                       # an empty statement
    (".fcl", SEEDS[".fcl2"].replace("\nEND_FUZZIFY\n\nDEFUZZIFY", "\nRULEBLOCK No1\nEND_FUZZIFY\n\nDEFUZZIFY", 1)),
]


def test_inputs_the_fuzzer_broke():
    for suffix, text in FOUND:
        try:
            check_foreign(f"found{suffix}", text)
        except InputError as e:
            assert e.problems[0].location.line > 0


FORMULA_TOKENS = ["x", "1", "0.5", "-", "+", "*", "/", "%", "^", "**", "(", ")", ",", "sin", "lt", "pow", "pi",
                  "and", "or", "~", "__class__", ".", "lambda", "y", "[", "]", "'", "=", "exp", "1e308", " "]


@settings(max_examples=int(os.environ.get("FUZZYCLOTH_FUZZ_EXAMPLES", 300)), deadline=None)
@given(st.lists(st.sampled_from(FORMULA_TOKENS), max_size=40))
def test_the_formula_reader_accepts_or_locates_and_never_runs_code(tokens):
    """Any text gives a Formula whose evaluation is a float array, or one FormulaError with an
    offset inside the text; nothing but the whitelist is reached (no name lookup, no call of
    anything outside fuzzylite's function list)."""
    import numpy as np
    from fuzzycloth.fuzzy.formula import FUNCTIONS, FormulaError, parse
    text = " ".join(tokens)
    try:
        f = parse(text, ("x",))
    except FormulaError as e:
        assert 0 <= e.offset <= len(text), (text, e.offset)
        return
    assert f.names <= {"x"}
    y = f.evaluate({"x": np.linspace(-2, 2, 5)})
    assert np.asarray(y).dtype == float
    called = set()
    stack = [f.tree]
    while stack:
        node = stack.pop()
        if node[0] == "call":
            called.add(node[1])
            stack.extend(node[2])
    known = {fn for _, fn in FUNCTIONS.values()}
    import fuzzycloth.fuzzy.formula as formula
    known |= set(formula._BINARY.values()) | set(formula._UNARY.values())
    assert all(c in known or getattr(c, "__name__", "") == "<lambda>" for c in called)
