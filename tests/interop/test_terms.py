"""fuzzylite's term classes and hedges: every shape skfuzzy lacks against pyfuzzylite's own term
at its breakpoints, beside them and between; the inverses against its `tsukamoto`; hedges
against its hedges and its rule evaluation; located refusals of bad parameters; round trips."""
import math

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.formats import render
from fuzzycloth.fuzzy.formats._common import fuzzylite_term
from fuzzycloth.fuzzy.membership import HEDGES, SHAPES, hedged
from fuzzycloth.fuzzy.rulefile import check_foreign, load_rules

fl = pytest.importorskip("fuzzylite")

UNIVERSE = (-1.0, 2.0)

# (fuzzylite class, its parameters): edge cases included (reversed order, ends at the universe's
# ends, narrow, a term far outside)
CASES = [
    ("Cosine", [0.5, 1.0]), ("Cosine", [0.0, 0.2]), ("Cosine", [1.9, 3.0]),
    ("Concave", [0.2, 0.8]), ("Concave", [0.85, 0.25]), ("Concave", [0.24, 0.25]), ("Concave", [-0.5, 1.5]),
    ("Spike", [0.5, 1.0]), ("Spike", [0.333, 0.666]), ("Spike", [-0.9, 0.01]),
    ("SemiEllipse", [0.0, 0.666]), ("SemiEllipse", [0.333, 1.0]), ("SemiEllipse", [1.0, 0.333]),
    ("SemiEllipse", [-1.0, 2.0]),
    ("Arc", [0.666, 0.0]), ("Arc", [0.333, 1.0]), ("Arc", [-1.0, 2.0]),
    ("Binary", [0.333, math.inf]), ("Binary", [0.666, -math.inf]), ("Binary", [0.5, 0.7]), ("Binary", [0.5, 0.2]),
    ("Rectangle", [0.2, 0.8]), ("Rectangle", [0.8, 0.2]), ("Rectangle", [-1.0, 0.0]),
    ("Ramp", [0.2, 0.8]), ("Ramp", [0.8, 0.2]), ("Ramp", [-1.0, 2.0]),
    ("Discrete", [0.0, 0.0, 0.25, 1.0, 0.5, 0.5, 0.75, 1.0, 1.0, 0.0]),
    ("Discrete", [0.0, 1.0, 2.0, 0.8, 5.0, 0.0]), ("Discrete", [0.3, 0.2, 0.3, 0.9, 0.6, 0.4]),
    ("Triangle", [0.0, 0.0, 1.0]), ("Triangle", [0.0, 1.0, 1.0]), ("Triangle", [0.5, 0.5, 0.5]),
    ("Triangle", [-math.inf, 0.5, 1.0]), ("Triangle", [0.0, 0.5, math.inf]),
    ("Trapezoid", [0.0, 0.0, 0.5, 1.0]), ("Trapezoid", [0.0, 0.5, 1.0, 1.0]),
    ("Trapezoid", [-math.inf, 0.2, 0.5, 1.0]), ("Trapezoid", [0.0, 0.2, 0.5, math.inf]),
    ("GaussianProduct", [0.5, 0.1, 0.3, 0.3]), ("GaussianProduct", [1.5, 0.05, -0.5, 0.2]),
    ("SigmoidDifference", [0.5, 10.0, 10.0, 0.2]), ("SigmoidDifference", [0.2, 30.0, 5.0, 0.8]),
]


def fl_term(cls, p):
    return getattr(fl, cls)("t", *p) if cls != "Discrete" else fl.Discrete.create("t", p)


def probes(shape, params, universe=UNIVERSE):
    """The breakpoints of our term, the adjacent floats and points 1e-9 beside them, the
    universe's ends, and a dense grid."""
    bp = np.array([b for b in (SHAPES[shape].breakpoints or (lambda _: []))(params) if math.isfinite(b)]
                  + list(universe), dtype=float)
    near = [bp, np.nextafter(bp, -np.inf), np.nextafter(bp, np.inf), bp - 1e-9, bp + 1e-9]
    x = np.concatenate(near + [np.linspace(*universe, 3001)])
    return np.unique(x[(x >= universe[0]) & (x <= universe[1])])


@pytest.mark.parametrize("cls, p", CASES, ids=[f"{c}{p}" for c, p in CASES])
def test_each_term_class_is_fuzzylites_term_on_the_universe(cls, p):
    shape, ours = fuzzylite_term(cls, list(p), UNIVERSE)
    assert not SHAPES[shape].check(ours, (-1e9, 1e9)) or shape == "trapmf"   # valid, centre aside
    x = probes(shape, ours)
    theirs = fl_term(cls, p).membership(x)
    mine = SHAPES[shape].evaluate(x, ours)
    if shape in ("semiellipse", "arc"):
        # fuzzylite's rounding takes the square root of a negative number beside an end: NaN there
        # (see membership.semiellipse); ours is 0, the value of its formula
        theirs = np.where(np.isnan(theirs), 0.0, theirs)
        assert np.allclose(mine, theirs, rtol=0, atol=1e-7)
        exact = (mine == theirs).mean()
        assert exact > 0.999, exact
    else:
        np.testing.assert_array_equal(mine, theirs)


@pytest.mark.parametrize("cls, p", [c for c in CASES if c[0] not in ("Triangle", "Trapezoid")],
                         ids=[f"{c}{p}" for c, p in CASES if c not in ("Triangle", "Trapezoid")])
def test_nan_in_gives_nan_out_as_in_fuzzylite(cls, p):
    shape, ours = fuzzylite_term(cls, list(p), UNIVERSE)
    assert np.isnan(SHAPES[shape].evaluate(np.array([np.nan]), ours)).all()
    assert np.isnan(fl_term(cls, p).membership(np.array([np.nan]))).all()


def test_equal_parameters_give_fuzzylites_values():
    # what fuzzylite gives with equal parameters (our checks refuse these terms; the formula still matches)
    x = np.array([-0.5, 0.5, 0.5 + 1e-12, 1.0])
    for cls, shape in (("Concave", "concave"), ("Arc", "arc"), ("Ramp", "ramp")):
        np.testing.assert_array_equal(SHAPES[shape].evaluate(x, [0.5, 0.5]), fl_term(cls, [0.5, 0.5]).membership(x))


@pytest.mark.parametrize("shape, cls, p", [("ramp", "Ramp", [0.2, 0.8]), ("ramp", "Ramp", [0.8, 0.2]),
                                           ("concave", "Concave", [0.2, 0.8]), ("concave", "Concave", [0.85, 0.25]),
                                           ("arc", "Arc", [0.333, 1.0]), ("arc", "Arc", [0.666, 0.0]),
                                           ("sigmf", "Sigmoid", [0.5, 12.0]), ("sigmf", "Sigmoid", [0.5, -7.0]),
                                           ("smf", "SShape", [0.1, 0.9]), ("zmf", "ZShape", [0.1, 0.9])])
def test_inverses_are_fuzzylites_tsukamoto(shape, cls, p):
    y = np.concatenate([np.linspace(0.001, 1.0, 999), [0.5, np.nextafter(0.5, 0), np.nextafter(0.5, 1)]])
    theirs = getattr(fl, cls)("t", *p).tsukamoto(y)
    np.testing.assert_array_equal(SHAPES[shape].inverse(y, p), theirs)
    # and it inverts our membership
    x = SHAPES[shape].inverse(y[:-3], p)
    assert np.allclose(SHAPES[shape].evaluate(x, p), y[:-3], atol=1e-9)


HEDGE_CLASSES = {"not": fl.Not, "very": fl.Very, "somewhat": fl.Somewhat, "extremely": fl.Extremely,
                 "seldom": fl.Seldom, "any": fl.Any}


def test_every_hedge_is_fuzzylites():
    assert set(HEDGES) == set(HEDGE_CLASSES)
    m = np.unique(np.concatenate([np.linspace(0, 1, 2001), [0.5, np.nextafter(0.5, 0), np.nextafter(0.5, 1)]]))
    for name, cls in HEDGE_CLASSES.items():
        np.testing.assert_array_equal(HEDGES[name](m), cls().hedge(m), err_msg=name)
    chain = ["very", "not", "extremely", "seldom", "somewhat"]
    theirs = m
    for h in reversed(chain):
        theirs = HEDGE_CLASSES[h]().hedge(theirs)
    np.testing.assert_array_equal(hedged(m, chain), theirs)


ALL_TERMS_FLL = """Engine: all_terms
InputVariable: x
  enabled: true
  range: 0.000 1.000
  lock-range: true
  term: cos Cosine 0.500 0.600
  term: con Concave 0.300 0.700
  term: dec Concave 0.700 0.300
  term: spk Spike 0.400 0.500
  term: ell SemiEllipse 0.100 0.900
  term: arc Arc 0.200 0.800
  term: bin Binary 0.400 inf
  term: rect Rectangle 0.250 0.750
  term: up Ramp 0.100 0.900
  term: down Ramp 0.900 0.100
  term: pts Discrete 0.000 0.000 0.200 1.000 0.400 0.300 0.700 0.900 1.000 0.000
  term: gp GaussianProduct 0.600 0.100 0.400 0.200
  term: sd SigmoidDifference 0.500 10.000 10.000 0.200
OutputVariable: z
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 200
  default: 0.500
  lock-previous: false
  term: lo Triangle 0.000 0.000 1.000
  term: hi Triangle 0.000 1.000 1.000
RuleBlock: rules
  enabled: true
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  activation: General
  rule: if x is cos then z is hi
  rule: if x is very very con then z is lo
  rule: if x is not extremely dec then z is hi
  rule: if x is somewhat spk or x is seldom ell then z is lo
  rule: if x is extremely arc and x is not bin then z is hi
  rule: if x is seldom not rect then z is lo
  rule: if x is very up and x is somewhat down then z is hi
  rule: if x is not very pts then z is lo
  rule: if x is very gp then z is hi
  rule: if x is somewhat sd then z is lo
  rule: if x is any then z is lo with 0.5
"""


def test_hedged_rules_are_fuzzylites_rule_activations():
    spec = check_foreign("all.fll", ALL_TERMS_FLL).spec
    engine = fl.FllImporter().from_string(ALL_TERMS_FLL)
    from fuzzycloth.fuzzy.inference import Prepared
    x = probes("discrete", [0.0, 0.0, 0.2, 1.0, 0.4, 0.3, 0.7, 0.9, 1.0, 0.0], (0.0, 1.0))
    xv = spec.variable("x")
    x = np.unique(np.concatenate([x] + [probes(t.shape, t.params, (0.0, 1.0)) for t in xv.own_terms]))
    block = engine.rule_blocks[0]
    theirs = []
    for r in block.rules:
        vals = []
        for v in x:
            engine.input_variable("x").value = v
            vals.append(float(r.antecedent.activation_degree(block.conjunction, block.disjunction)))
        theirs.append(vals)
    ours = [_exact_strength(spec, r.antecedent, x) for r in spec.rules]
    for k, (a, b) in enumerate(zip(ours, theirs)):
        b = np.asarray(b)
        assert np.allclose(a, b, rtol=0, atol=1e-15), (k + 1, np.max(np.abs(a - b)))
    assert Prepared(spec)        # the derived terms are sampled like any other


def _exact_strength(spec, e, x):
    """A rule condition's strength at crisp x, from the terms' exact memberships (min / max / 1 - m)."""
    from fuzzycloth.fuzzy.spec import And, Is, Not, Or
    if isinstance(e, Is):
        m = spec.variable(e.variable).term(e.term).membership(x)
        return 1 - m if e.negated else m
    if isinstance(e, Not):
        return 1 - _exact_strength(spec, e.operand, x)
    a, b = _exact_strength(spec, e.left, x), _exact_strength(spec, e.right, x)
    return np.minimum(a, b) if isinstance(e, And) else np.maximum(a, b)


def test_fll_to_yaml_to_fll_keeps_the_hedged_rule_text(tmp_path):
    spec = check_foreign("all.fll", ALL_TERMS_FLL).spec
    yaml_path = tmp_path / "all.yaml"
    yaml_path.write_text(render(spec, ".yaml"))
    back = load_rules(yaml_path)
    fll = render(back, ".fll")
    rules_in = [ln.strip() for ln in ALL_TERMS_FLL.splitlines() if ln.strip().startswith("rule:")]
    rules_out = [ln.strip() for ln in fll.splitlines() if ln.strip().startswith("rule:")]
    assert rules_out == rules_in
    terms_in = [ln.split()[1:] for ln in ALL_TERMS_FLL.splitlines() if ln.strip().startswith("term:")]
    terms_out = [ln.split()[1:] for ln in fll.splitlines() if ln.strip().startswith("term:")]
    assert [t[:2] for t in terms_out] == [t[:2] for t in terms_in]     # no derived term written
    assert [[float(v) for v in t[2:]] for t in terms_out] == [[float(v) for v in t[2:]] for t in terms_in]


@pytest.mark.parametrize("suffix", [".fll", ".fcl", ".yaml"])
def test_yaml_with_every_new_shape_and_hedge_round_trips_exactly(suffix, tmp_path):
    from .conftest import canonical
    spec = check_foreign("all.fll", ALL_TERMS_FLL).spec
    y = tmp_path / "all.yaml"
    y.write_text(render(spec, ".yaml"))
    spec = load_rules(y)
    out = tmp_path / f"x{suffix}"
    out.write_text(render(spec, suffix))
    back = load_rules(out)
    y2 = tmp_path / "again.yaml"
    y2.write_text(render(back, ".yaml"))
    assert canonical(back) == canonical(spec)
    assert canonical(load_rules(y2)) == canonical(spec)


def test_fis_refuses_a_shape_matlab_lacks_naming_the_formats_that_hold_it():
    spec = check_foreign("all.fll", ALL_TERMS_FLL).spec
    with pytest.raises(InputError) as e:
        render(spec, ".fis")
    msg = str(e.value)
    assert "all.fll:6:" in msg and "cosine" in msg and ".fll or .fcl or fuzzycloth YAML" in msg


def test_fis_writes_fuzzylites_fractional_hedge_codes_and_refuses_others(tmp_path):
    text = (tmp_path / "t.fis")
    from .test_formats import TIPPER_FIS
    text.write_text(TIPPER_FIS.replace("2.000 0.000 , 2.000", "-2.400 0.000 , 2.000"))
    spec = load_rules(text)
    assert any("service is not very very good" == str(r.antecedent) for r in spec.rules)
    fis = render(spec, ".fis")
    assert "-2.4 0, 2 (1) : 1" in fis
    again = tmp_path / "again.fis"
    again.write_text(fis)
    assert [str(r) for r in load_rules(again).rules] == [str(r) for r in spec.rules]
    seldom = tmp_path / "s.yaml"
    seldom.write_text(render(spec, ".yaml").replace("service is not very very good", "service is seldom good"))
    with pytest.raises(InputError) as e:
        render(load_rules(seldom), ".fis")
    assert "'service is seldom good'" in str(e.value) and "fractional codes" in str(e.value)
    assert "s.yaml:" in str(e.value)


YAML_BAD = """format: fuzzycloth/rules
version: 1
inputs:
  x:
    universe: [0, 1]
    terms:
      a: {shape: trimf, params: [0, 0.5, 1]}
      t: {shape: SHAPE, params: PARAMS}
outputs:
  z:
    universe: [0, 1]
    no_fire: 0
    terms:
      lo: {shape: trimf, params: [0, 0, 1]}
rules:
  - if x is a or x is t then z is lo
"""


@pytest.mark.parametrize("shape, params, words", [
    ("cosine", "[0.5, 0]", "cosine parameter width must be > 0"),
    ("cosine", "[0.5]", "cosine takes 2 parameters [centre, width], got 1"),
    ("concave", "[0.5, 0.5]", "concave needs inflection != end"),
    ("spike", "[0.5, -1]", "spike parameter width must be > 0"),
    ("semiellipse", "[0.4, 0.4]", "semiellipse needs start != end"),
    ("arc", "[0.3, 0.3]", "arc needs start != end"),
    ("binary", "[0.5, 2]", "binary side must be 1"),
    ("rectangle", "[0.8, 0.2, 1]", "rectangle takes 2 parameters [start, end], got 3"),
    ("ramp", "[0.3, 0.3]", "ramp needs start != end"),
    ("discrete", "[0, 0, 1]", "discrete takes pairs x1 y1 x2 y2"),
    ("discrete", "[0, 0, 0.6, 1, 0.5, 0]", "non-decreasing x; point 3 has x = 0.5 after 0.6"),
    ("discrete", "[0, 0, 0.5, 1.5, 1, 0]", "memberships y must lie in [0, 1], got 1.5"),
    ("cosine", "[3, 0.5]", "centre 3 lies outside the universe"),
    ("gaussproduct", "[0.5, 0.1, 0.3, 0]", "gaussproduct parameter sigma2 must be > 0"),
    ("gaussproduct", "[0.3, 0.1, 0.5, 0.1]", "gaussproduct with mean1 <= mean2 is gauss2mf"),
    ("absdsigmf", "[0.2, 30, 0.8, 30]", "never differs from dsigmf on the universe; use dsigmf"),
    ("absdsigmf", "[0.2, 0, 0.8, 5]", "absdsigmf parameter c1 must not be 0"),
])
def test_bad_parameters_of_each_shape_get_one_located_message(shape, params, words, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(YAML_BAD.replace("SHAPE", shape).replace("PARAMS", params))
    with pytest.raises(InputError) as e:
        load_rules(p)
    assert len(e.value.problems) == 1, str(e.value)
    prob = e.value.problems[0]
    assert (prob.location.line, words in prob.message) == (8, True), str(e.value)


def test_too_many_discrete_points_is_refused_with_the_limit(tmp_path, monkeypatch):
    monkeypatch.setenv("FUZZYCLOTH_LIMIT_TERM_POINTS", "3")
    p = tmp_path / "bad.yaml"
    p.write_text(YAML_BAD.replace("SHAPE", "discrete").replace("PARAMS", "[0, 0, 0.3, 1, 0.6, 1, 1, 0]"))
    with pytest.raises(InputError, match="term_points"):
        load_rules(p)


def test_a_hedged_label_the_file_already_has_is_refused_at_the_hedge(tmp_path):
    p = tmp_path / "clash.yaml"
    p.write_text(YAML_BAD.replace("SHAPE", "trimf").replace("PARAMS", "[0, 0, 1]").replace(
        "      t: {", "      very_a: {").replace("x is t then", "x is very a or x is very_a then"))
    with pytest.raises(InputError) as e:
        load_rules(p)
    prob = e.value.problems[0]
    assert prob.location.line == 16 and "'very a' is the hedged term 'very_a'" in prob.message


def test_hedged_conclusions_and_terms_called_like_hedges():
    # a hedged conclusion is read (fuzzylite's: the hedge modifies the rule's degree), the term itself unchanged
    spec = check_foreign("c.fll", ALL_TERMS_FLL.replace("then z is lo with 0.5", "then z is very lo")).spec
    hedged = [r for r in spec.rules if r.hedges]
    assert len(hedged) == 1 and hedged[0].hedges == (("very",),) and hedged[0].consequents[0].term == "lo"
    assert str(hedged[0]).endswith("then z is very lo")
    # a hedge word with no term after it is a term's name
    spec = check_foreign("v.fll", ALL_TERMS_FLL.replace("term: cos ", "term: very ").replace(
        "if x is cos then", "if x is very then")).spec
    assert str(spec.rules[0].antecedent) == "x is very"


def test_rules_show_lists_the_hedged_terms_as_the_rules_say_them(tmp_path):
    from .conftest import run_cli
    p = tmp_path / "all.fll"
    p.write_text(ALL_TERMS_FLL)
    r = run_cli("rules", "show", p, "--quiet")
    assert r.returncode == 0, r.stderr
    assert "very_up  = very up (hedged)" in r.stdout and "  any      = any (hedged)" in r.stdout
    assert "up       ramp     [0.1, 0.9]" in r.stdout and "very_up  ramp" not in r.stdout
    assert "input terms are sampled on their universe's points" in r.stdout


def test_what_we_write_loads_in_pyfuzzylite_with_the_same_terms_and_rules():
    # (pyfuzzylite 8 has no FCL importer; the .fcl writer writes the same term and rule text)
    spec = check_foreign("all.fll", ALL_TERMS_FLL).spec
    text = render(spec, ".fll")
    engine = fl.FllImporter().from_string(text)
    xv = spec.variable("x")
    x = np.unique(np.concatenate([probes(t.shape, t.params, (0.0, 1.0)) for t in xv.own_terms]))
    theirs = {t.name: t for t in engine.input_variable("x").terms}
    assert sorted(theirs) == sorted(t.label for t in xv.own_terms)
    for t in xv.own_terms:
        m = theirs[t.label].membership(x)
        if t.shape in ("semiellipse", "arc"):
            m = np.where(np.isnan(m), 0.0, m)
        assert np.allclose(t.membership(x), m, rtol=0, atol=1e-7), t.label
    block = engine.rule_blocks[0]
    written = [ln.split("rule: ")[1] for ln in text.splitlines() if "rule: " in ln]
    assert [r.text.split(" with ")[0] for r in block.rules] == [w.split(" with ")[0] for w in written]
    assert [r.weight for r in block.rules] == [r.weight for r in spec.rules] and len(written) == len(spec.rules)
    assert all(r.is_loaded() for r in block.rules)
    for r, ours in zip(block.rules, spec.rules):      # the hedges fuzzylite parsed are ours
        for v in x[::97]:
            engine.input_variable("x").value = v
            got = float(r.antecedent.activation_degree(block.conjunction, block.disjunction))
            assert abs(got - float(_exact_strength(spec, ours.antecedent, np.array([v]))[0])) < 1e-15
