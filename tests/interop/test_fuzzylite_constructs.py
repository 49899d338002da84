"""fuzzylite's constructs beyond one Mamdani or Sugeno rule base (inputs without terms, duplicate
term names, hedged conclusions, several rule blocks, outputs named in conditions, Function terms,
lock-previous, infinite Tsukamoto values), each on fuzzylite's own example files: evaluated by
fuzzycloth and by pyfuzzylite's engine (GPL: a test dependency only) on the rows of the file's
published .fld outputs, and against those outputs."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy import pointwise as pw
from fuzzycloth.fuzzy.formats.evaldata import evaluate_file
from fuzzycloth.fuzzy.rulefile import check_rules

from .conftest import canonical, fuzzylite_examples

fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite (test extra) is not installed")
EXAMPLES = fuzzylite_examples()
BOUND = 1e-3            # of the output range (where the range is 0: absolute)

CONSTRUCTS = {
    "inputs without terms": ["takagi_sugeno/matlab/slcp1.fll", "takagi_sugeno/matlab/slcpp1.fll",
                             "takagi_sugeno/matlab/sltbu_fl.fll"],
    "duplicate term names": ["takagi_sugeno/matlab/juggler.fll"],
    "hedged conclusions": ["takagi_sugeno/octave/sugeno_tip_calculator.fll"],
    "several rule blocks": ["hybrid/obstacle_avoidance.fll", "hybrid/tipper.fll"],
    "outputs in conditions": ["mamdani/laundry.fll", "mamdani/simple_dimmer_chained.fll",
                              "mamdani/simple_dimmer_inverse.fll"],
    "infinite Tsukamoto values": ["tsukamoto/tsukamoto.fll"],
    "Function terms": ["terms/function.fll"],
    "lock-previous, Takagi-Sugeno Function terms": ["takagi_sugeno/approximation.fll"],
}
FILES = [(c, f) for c, fs in CONSTRUCTS.items() for f in fs]


def rows(path: Path):
    data = np.loadtxt(path.with_suffix(".fld"), skiprows=1, ndmin=2)
    header = path.with_suffix(".fld").read_text().split("\n", 1)[0].split()
    return header, data


def pyfuzzylite_rows(path: Path, x: dict) -> dict:
    """pyfuzzylite's engine on the file itself, rows in order (its state carried from row to row)."""
    engine = fl.FllImporter().from_file(str(path))
    engine.restart()
    for v in engine.input_variables:
        v.value = np.asarray(x[v.name], dtype=float)
    engine.process()
    return {v.name: np.atleast_1d(np.asarray(v.value, dtype=float)) for v in engine.output_variables}


def _same(spec):
    """The spec as compared across formats (NaN no_fire as None: NaN equals nothing)."""
    import dataclasses
    spec = canonical(spec)
    return dataclasses.replace(spec, outputs=tuple(dataclasses.replace(o, no_fire=None) if o.no_fire != o.no_fire
                                                   else o for o in spec.outputs))


def _spread(spec, name) -> float:
    o = spec.variable(name)
    r = o.universe[1] - o.universe[0]
    return r if r > 0 else 1.0


def _agree(a, b, scale, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert np.array_equal(np.isnan(a), np.isnan(b)), f"{what}: NaN at different rows"
    assert np.array_equal(np.isinf(a) & (a > 0), np.isinf(b) & (b > 0)), f"{what}: +inf at different rows"
    assert np.array_equal(np.isinf(a) & (a < 0), np.isinf(b) & (b < 0)), f"{what}: -inf at different rows"
    ok = np.isfinite(a)
    worst = float(np.max(np.abs(a[ok] - b[ok]), initial=0.0)) / scale
    assert worst <= BOUND, f"{what}: max |difference| = {worst:.3g} of the range"


@pytest.mark.parametrize("construct, name", FILES, ids=[f for _, f in FILES])
def test_fuzzylite_example_imports_and_agrees_with_pyfuzzylite_and_its_published_outputs(construct, name):
    path = EXAMPLES / name
    report = check_rules(path)
    spec = report.spec
    header, data = rows(path)
    x = {n: data[:, header.index(n)] for n in spec.input_names}
    ours = pw.evaluate(spec, x, previous={})           # rows in order, as pyfuzzylite takes them
    some = slice(None, None, 37)            # the plain version, one point at a time, on every 37th row
    plain = pw.evaluate_plain(spec, {n: v[some] for n, v in x.items()}, previous={})
    fast = pw.evaluate(spec, {n: v[some] for n, v in x.items()}, previous={})
    theirs = pyfuzzylite_rows(path, x)
    for o in spec.output_names:
        _agree(ours[o], theirs[o], _spread(spec, o), f"{name} {o} vs pyfuzzylite")
        _agree(ours[o], data[:, header.index(o)], _spread(spec, o), f"{name} {o} vs the published .fld")
        _agree(plain[o], fast[o], 1e-9 * _spread(spec, o), f"{name} {o}: plain vs fast")


@pytest.mark.parametrize("construct, name", FILES, ids=[f for _, f in FILES])
def test_the_exported_fll_loads_in_pyfuzzylite_and_agrees(construct, name, tmp_path):
    """fuzzycloth's .fll of the system, read by pyfuzzylite, evaluates as fuzzycloth does; and
    read back by fuzzycloth it is the same system."""
    from fuzzycloth.fuzzy.formats import render
    spec = check_rules(EXAMPLES / name).spec
    out = tmp_path / "exported.fll"
    out.write_text(render(spec, ".fll"))
    header, data = rows(EXAMPLES / name)
    x = {n: data[:, header.index(n)] for n in spec.input_names}
    ours = pw.evaluate(spec, x, previous={})
    theirs = pyfuzzylite_rows(out, x)
    again = pw.evaluate(check_rules(out).spec, x, previous={})
    yaml = tmp_path / "exported.yaml"
    yaml.write_text(render(spec, ".yaml"))
    back = check_rules(yaml).spec
    assert _same(back) == _same(check_rules(out).spec)        # fll -> YAML -> spec: the same system
    assert _same(check_rules(out).spec) == _same(spec)
    for o in spec.output_names:
        _agree(theirs[o], ours[o], _spread(spec, o), f"{name} {o}: pyfuzzylite on the export")
        _agree(again[o], ours[o], 1e-9 * _spread(spec, o), f"{name} {o}: fuzzycloth on the export")


def test_a_repeated_term_label_binds_the_last_term_as_fuzzylite_does():
    report = check_rules(EXAMPLES / "takagi_sugeno/matlab/juggler.fll")
    notes = [w for w in report.warnings if "given again" in w.message]
    assert len(notes) == 1 and notes[0].location.line == 25
    theta = report.spec.variable("theta")
    assert theta.term("out1mf").params == (-0.022, -0.5, 1.256)        # the file's last out1mf
    assert [t.label for t in theta.terms][:2] == ["out1mf_2", "out1mf_3"]


def test_a_conclusions_hedges_carry_on_to_the_next_conclusions_as_in_fuzzylite():
    """fuzzylite's Consequent.modify hedges the degree it passes on: in `then a is extremely L and
    b is very L and c is L`, c gets very(extremely(s)); its published outputs say so."""
    spec = check_rules(EXAMPLES / "takagi_sugeno/octave/sugeno_tip_calculator.fll").spec
    assert spec.rules[0].hedges == (("extremely",), ("very",), ())
    x = {"FoodQuality": np.array([1.0]), "Service": np.array([1.0])}
    (a, ds), = pw._fire(spec, x)[:1]
    from fuzzycloth.fuzzy.membership import hedged
    assert ds[0] == pytest.approx(hedged(a, ("extremely",)))
    assert ds[1] == pytest.approx(hedged(hedged(a, ("extremely",)), ("very",)))
    assert ds[2] == pytest.approx(ds[1])


def test_rule_blocks_keep_their_own_operators_and_outputs_their_own_kind():
    spec = check_rules(EXAMPLES / "hybrid/tipper.fll").spec
    assert [b.name for b in spec.blocks] == ["takagiSugeno"] and spec.rules[-1].block == 1
    assert spec.output_kind(spec.variable("tsTip")) == "sugeno" and spec.kind == "mamdani"
    assert spec.output_aggregation(spec.variable("mTip")) == "max"
    assert spec.output_aggregation(spec.variable("tsTip")) == "sum"      # fuzzylite's none: UnboundedSum
    spec = check_rules(EXAMPLES / "hybrid/obstacle_avoidance.fll").spec
    assert spec.operators(spec.rules[0])[2] == "product" and spec.operators(spec.rules[-1])[2] == "min"


def test_an_output_in_a_condition_reads_the_degree_of_the_rules_before_it():
    spec = check_rules(EXAMPLES / "mamdani/simple_dimmer_chained.fll").spec
    assert spec.chained
    x = {"Ambient": np.linspace(0.01, 0.99, 7)}
    power = {t.label: [] for t in spec.variable("Power").terms}
    degrees = pw.conclusions(spec, x)
    for r, ds in zip(spec.rules[:3], degrees[:3]):
        power[r.consequents[0].term] = ds[0]
    for r, ds in zip(spec.rules[3:], degrees[3:]):      # if Power is LOW then InversePower is HIGH ...
        assert np.array_equal(ds[0], power[r.antecedent.term])


def test_an_input_without_terms_is_noted_and_its_value_reaches_the_linear_terms():
    path = EXAMPLES / "takagi_sugeno/matlab/sltbu_fl.fll"
    report = check_rules(path)
    notes = [w.message for w in report.warnings if "has no terms" in w.message]
    assert len(notes) == 2 and "control1" in notes[0] and "control2" in notes[1]
    assert not [w for w in report.warnings if "control1' is not used" in w.message]     # said once
    spec = report.spec
    base = {"distance": np.array([0.5]), "control1": np.array([0.1]), "control2": np.array([0.2])}
    moved = dict(base, control2=np.array([0.3]))     # near: control = control2
    assert pw.evaluate(spec, base)["control"] != pw.evaluate(spec, moved)["control"]


def test_a_yaml_input_without_terms_is_a_warning_not_an_error(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("format: fuzzycloth/rules\nversion: 1\nkind: sugeno\n"
                 "inputs:\n  a: {universe: [0, 1], terms: {lo: {shape: trimf, params: [0, 0, 1]}, "
                 "hi: {shape: trimf, params: [0, 1, 1]}}}\n  b: {universe: [0, 1], terms: {}}\n"
                 "outputs:\n  y: {universe: [0, 1], terms: {p: {shape: linear, params: [0, 2, 0]}, "
                 "q: {shape: constant, params: [1]}}}\n"
                 "rules: ['if a is lo then y is p', 'if a is hi then y is q']\n")
    report = check_rules(p)
    said = [w for w in report.warnings if "'b'" in w.message]
    assert len(said) == 1 and "input 'b' has no terms" in said[0].message and said[0].location.line == 6
    y = pw.evaluate(report.spec, {"a": np.array([0.0]), "b": np.array([0.25])})["y"]
    assert y[0] == pytest.approx(0.5)


def _scene_check(tmp_path, rules: Path, given: str, output: str):
    """`fuzzycloth check` of the paper's flag scene driven by `rules` (its input and output named):
    refused, exit 2, without a traceback."""
    from .conftest import ROOT, run_cli
    scene = (ROOT / "configs" / "paper_flag.yaml").read_text().replace(
        "rules: ../rules/paper.yaml", f"rules: {rules}").replace(
        "output: displacement", f"output: {output}").replace("input: effective_force", f"input: {given}")
    (tmp_path / "scene.yaml").write_text(scene)
    r = run_cli("check", tmp_path / "scene.yaml")
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    return r


def test_an_infinite_tsukamoto_value_is_a_note_and_a_scene_refuses_it(tmp_path):
    report = check_rules(EXAMPLES / "tsukamoto/tsukamoto.fll")
    assert any("'Sigmoids' is inf at X = -10" in w.message for w in report.warnings)
    y = pw.evaluate(report.spec, {"X": np.array([-10.0, 0.0, 3.0])})["Sigmoids"]
    assert y[0] == np.inf and np.isfinite(y[2])
    r = _scene_check(tmp_path, EXAMPLES / "tsukamoto/tsukamoto.fll", "X", "Sigmoids")
    assert "output 'Sigmoids' is infinite where a rule fires" in r.stderr + r.stdout
    assert "tsukamoto.fll:20:17: output 'Sigmoids' is infinite" in r.stderr


@pytest.mark.parametrize("suffix", [".fis", ".fcl"])
@pytest.mark.parametrize("name", ["hybrid/tipper.fll", "mamdani/laundry.fll",
                                  "takagi_sugeno/octave/sugeno_tip_calculator.fll"])
def test_formats_without_words_for_them_refuse_the_constructs_located(name, suffix):
    from fuzzycloth.fuzzy.formats import render
    spec = check_rules(EXAMPLES / name).spec
    with pytest.raises(InputError) as e:
        render(spec, suffix)
    p = e.value.problems[0]
    assert p.location.path == str(EXAMPLES / name) and p.location.line > 1
    assert "write .fll" in p.message and spec.extended in p.message


def test_a_rule_repeated_in_another_block_is_no_repeat(tmp_path):
    text = (EXAMPLES / "hybrid/obstacle_avoidance.fll").read_text().replace("then tsSteer is right", "then mSteer is right")
    p = tmp_path / "two.fll"
    p.write_text(text)
    report = check_rules(p)
    assert not [w for w in report.warnings if "repeats" in w.message]


# (pyfuzzylite 8 reads no unary '-' (it has '.-' and '~'), fails on min/max of two arrays (np.min(a, b)) and
# adds two of its comparisons as booleans (True + True = True); fuzzycloth reads '-x', takes min/max
# elementwise and its comparisons as 1.0 / 0.0: those are not compared here)
FORMULAS = ["lt(x, 0.333) * (x - 0) / (0.333 - 0) + gt(x, 0.333) * (0.666 - x) / (0.666 - 0.333) + eq(x, 0.333)",
            "2 * x ^ 2 - 1", "x ^ 2 ^ 0.5", "3 * (x - 1) / 2 - x", "sin(x) / x", "pow(x, 3) % 0.7",
            "sqrt(abs(x)) * exp(x)", "atan2(x, 0.5) + fmod(x, 0.3) + pi", "le(x, 0.5) * 2 + 0.5 * ge(x, 0.5)",
            "neq(x, 0.5) * cos(x) + floor(x * 3) - ceil(x) + round(x * 10) / 10", "tanh(x) + log1p(x) + log10(x + 1)",
            "~x + 1", "x and 1 or 0", "1 - x ^ 3 * 2 / 4 + x % 0.3"]


@pytest.mark.parametrize("text", FORMULAS)
def test_formulas_evaluate_as_pyfuzzylites_function_term(text):
    from fuzzycloth.fuzzy.formula import parse
    x = np.linspace(-1.0, 1.0, 401)
    ours = parse(text, ("x",)).evaluate({"x": x})
    with np.errstate(all="ignore"):
        theirs = np.asarray(fl.Function.create("f", text).membership(x), dtype=float)
    assert np.array_equal(np.isnan(ours), np.isnan(theirs)), text
    ok = np.isfinite(theirs)
    assert np.allclose(ours[ok], theirs[ok], rtol=1e-12, atol=1e-12), text


@pytest.mark.parametrize("text, offset, words", [
    ("__import__('os')", 11, "unexpected character"), ("x.real", 0, "'Attribute' is not allowed"),
    ("2 * y + 1", 4, "unknown name 'y'"), ("1 + sin(x, 1)", 4, "sin takes 1 argument, got 2"),
    ("foo(x)", 0, "'foo' is not one of fuzzylite's functions"), ("(lambda: 1)()", 7, "unexpected character ':'"),
    ("sin(x=1)", 5, "unexpected character '='"), ("x[0]", 1, "unexpected character '['"),
    ("x if x else 1", 0, "'IfExp' is not allowed"), ("1 +", None, "not a formula"),
])
def test_formulas_outside_the_whitelist_are_refused_at_the_piece(text, offset, words):
    from fuzzycloth.fuzzy.formula import FormulaError, parse
    with pytest.raises(FormulaError) as e:
        parse(text, ("x",))
    assert words in e.value.message, e.value.message
    assert e.value.offset == offset if offset is not None else 0 <= e.value.offset <= len(text)


def test_a_formula_is_bounded():
    from fuzzycloth.fuzzy.formula import FormulaError, parse
    for text, words in (("x + " * 600 + "x", "formula_chars"), ("~" * 300 + "x", "formula_depth"),
                        ("*".join(["(x+x+x+x+x+x+x+x+x+x)"] * 90), "formula_nodes"), ("(" * 300 + "x" + ")" * 300, "not a formula")):
        with pytest.raises(FormulaError) as e:
            parse(text, ("x",))
        assert words in e.value.message, e.value.message


def test_a_yaml_function_term_is_located_at_its_mistake(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text("format: fuzzycloth/rules\nversion: 1\n"
                 "inputs:\n  a: {universe: [0, 1], terms: {lo: {shape: trimf, params: [0, 0, 1]}}}\n"
                 "outputs:\n  y:\n    universe: [0, 1]\n    no_fire: 0\n    terms:\n"
                 "      p: {shape: function, formula: \"x * z\"}\n"
                 "rules: ['if a is lo then y is p']\n")
    with pytest.raises(InputError) as e:
        check_rules(p)
    loc = e.value.problems[0].location
    assert p.read_text().split("\n")[loc.line - 1][loc.col - 1] == "z", loc
    assert "unknown name 'z'" in e.value.problems[0].message
    p.write_text(p.read_text().replace("x * z", "min(1, 2 * x)"))
    spec = check_rules(p).spec
    assert pw.evaluate(spec, {"a": np.array([0.0])})["y"][0] == pytest.approx(
        pw.evaluate_plain(spec, {"a": np.array([0.0])})["y"][0])


def test_lock_previous_carries_the_rows_before_across_calls_and_a_scene_refuses_it(tmp_path):
    path = EXAMPLES / "takagi_sugeno/approximation.fll"
    spec = check_rules(path).spec
    assert [o.lock_previous for o in spec.outputs] == [True, True, False]
    x = np.linspace(0.0, 10.0, 41)                  # at 10 no rule fires on outputFx: the row before's value
    whole = pw.evaluate(spec, {"inputX": x}, previous={})["outputFx"]
    state: dict = {}
    halves = np.r_[pw.evaluate(spec, {"inputX": x[:30]}, previous=state)["outputFx"],
                   pw.evaluate(spec, {"inputX": x[30:]}, previous=state)["outputFx"]]
    assert np.isfinite(whole[-1]) and whole[-1] == whole[-2] and np.array_equal(halves, whole, equal_nan=True)
    alone = pw.evaluate(spec, {"inputX": x})["outputFx"]                 # no state: each row alone
    assert np.isnan(alone[-1]) and np.array_equal(alone[1:-1], whole[1:-1])
    diff = pw.evaluate(spec, {"inputX": x}, previous={})["diffFx"]      # reads the locked outputFx
    true = pw.evaluate(spec, {"inputX": x}, previous={})["trueFx"]
    assert diff[-1] == pytest.approx(abs(whole[-1] - true[-1]))
    from .conftest import run_cli
    r = run_cli("rules", "eval", path, path.with_suffix(".fld"), "--clip", "-o", tmp_path / "out.csv")
    assert r.returncode == 0, r.stderr
    assert "rows in order (lock-previous)" in (tmp_path / "out.csv").read_text().split("\n")[1]
    r = _scene_check(tmp_path, path, "inputX", "outputFx")
    assert "approximation.fll:15:17: output 'outputFx' keeps the previous value" in r.stderr and "lock-previous" in r.stderr


def test_a_scene_refuses_a_function_term_located_at_it(tmp_path):
    r = _scene_check(tmp_path, EXAMPLES / "terms/function.fll", "obstacle", "steer")
    assert "function.fll:19:9: term 'left' is a Function term" in r.stderr, r.stderr


def test_a_scene_binds_an_input_without_terms_like_any_input(tmp_path):
    """sltbu_fl's control1 and control2 have no terms but enter its linear terms: a scene must say
    what each input observes (it is refused without), as for any file with several inputs."""
    r = _scene_check(tmp_path, EXAMPLES / "takagi_sugeno/matlab/sltbu_fl.fll", "distance", "control")
    assert "'control1'" in r.stderr and "need 'observe'" in r.stderr, r.stderr


@pytest.mark.parametrize("name, given", [("mamdani/simple_dimmer_chained.fll", "Ambient"),
                                         ("terms/function.fll", "obstacle")])
def test_the_built_table_agrees_with_the_pointwise_path_just_past_the_universes_end(name, given, tmp_path,
                                                                                     monkeypatch):
    """A rule firing at 5e-324 gives a set whose area underflows (no value, as in fuzzylite): such a
    point is no table node, so the table gives the pointwise value just beside it (it gave NaN
    from 0 up to the next node), and its claimed bound is a number."""
    from fuzzycloth.fuzzy.evaluator import Evaluator
    monkeypatch.setenv("FUZZYCLOTH_CACHE", "off")
    spec = check_rules(EXAMPLES / name).spec
    ev = Evaluator(spec)
    # (at 1e-300 the chained dimmer's degrees are subnormal and its exact value moves by 2.5e-4 of
    # the range, more than the table's bound: not tabulated, not claimed here)
    x = {given: np.array([1e-12, 1e-9, 1e-6, 0.5, 1 - 1e-12])}
    ours, exact = ev.evaluate(x), pw.evaluate(spec, x)
    for o in spec.outputs:
        assert np.isfinite(ev.deviation.bound[o.name])
        assert np.all(np.abs(ours[o.name] - exact[o.name]) <= ev.deviation.bound[o.name] + 1e-12), (ours, exact)


def test_a_yaml_rule_file_with_an_output_in_a_condition_and_blocks_round_trips(tmp_path):
    p = tmp_path / "chained.yaml"
    p.write_text("format: fuzzycloth/rules\nversion: 1\nblocks: {second: {and: product, implication: product}}\n"
                 "inputs:\n  x:\n    universe: [0, 10]\n    terms:\n      lo: {shape: trimf, params: [-10, 0, 10]}\n"
                 "      hi: {shape: trimf, params: [0, 10, 20]}\noutputs:\n  y:\n    universe: [0, 1]\n    no_fire: 0\n"
                 "    terms:\n      lo: {shape: trimf, params: [-1, 0, 1]}\n      hi: {shape: trimf, params: [0, 1, 2]}\n"
                 "rules:\n  - if x is lo then y is lo\n  - {if: x is hi and y is not lo, then: y is very hi, block: second}\n")
    spec = check_rules(p).spec
    assert spec.chained and spec.rules[1].block == 1 and spec.rules[1].hedges == (("very",),)
    x = {"x": np.linspace(0, 10, 23)}
    lo = np.clip(1 - x["x"] / 10, 0, 1)
    hi = x["x"] / 10
    second = pw.conclusions(spec, x)[1][0]
    assert np.allclose(second, (hi * (1 - lo)) ** 2)          # product and, not y.lo (the degree so far), very
    _agree(pw.evaluate(spec, x)["y"], pw.evaluate_plain(spec, x)["y"], 1e-9, "chained YAML: fast vs plain")
    from fuzzycloth.fuzzy.formats import render
    for suffix in (".yaml", ".fll"):
        out = tmp_path / f"back{suffix}"
        out.write_text(render(spec, suffix))
        assert _same(check_rules(out).spec) == _same(spec), suffix


@pytest.mark.parametrize("name", ["hybrid/tipper.fll", "takagi_sugeno/matlab/tippersg.fll"])
def test_rules_plot_draws_a_two_input_pointwise_system(name, tmp_path):
    """The surface of a two-input system evaluated pointwise (a 121 x 121 grid, 2-d arrays: skfuzzy's
    membership functions take 1-d ones) is drawn, not a traceback (it was, on main, for tippersg)."""
    from .conftest import run_cli
    r = run_cli("rules", "plot", EXAMPLES / name, "-o", tmp_path / "p.png", "--quiet")
    assert r.returncode == 0 and (tmp_path / "p.png").stat().st_size > 0, r.stderr
    spec = check_rules(EXAMPLES / name).spec
    a, b = spec.inputs[:2]
    xa, xb = np.meshgrid(np.linspace(*a.universe, 7), np.linspace(*b.universe, 5))
    grid = pw.evaluate(spec, {a.name: xa, b.name: xb})
    flat = pw.evaluate(spec, {a.name: xa.ravel(), b.name: xb.ravel()})
    for o in spec.output_names:
        assert grid[o].shape == (5, 7)
        assert np.array_equal(grid[o].ravel(), flat[o], equal_nan=True)
