"""The evaluator's claimed deviation bound holds where inputs land.

Hypothesis writes rule files (1-3 inputs, every shape with degenerate parameters, every
defuzzifier, coarse and fine universes, and/or/not, weights), the evaluator is built from the
file (every path it can take), and its output is compared with a plain skfuzzy ControlSystem
built in this test from the same numbers (skfuzzy's own membership functions, Antecedent,
Consequent, Rule), one point at a time, at points the evaluator never measured: fresh random
points, the universe bounds and beyond them (clipped), and points just beside every
parameter. It must never miss skfuzzy by more than its claimed bound; where skfuzzy fires no
rule it must give no_fire.
"""
from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
import skfuzzy as fuzz
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from skfuzzy import control as ctrl
from skfuzzy.control.controlsystem import CrispValueCalculator

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy import evaluator as E
from fuzzycloth.fuzzy import tables as T
from fuzzycloth.fuzzy.rulefile import load_rules

SKF = {   # skfuzzy's own functions, by shape name (not fuzzycloth's table of shapes)
    "trimf": lambda x, p: fuzz.trimf(x, list(p)), "trapmf": lambda x, p: fuzz.trapmf(x, list(p)),
    "gaussmf": lambda x, p: fuzz.gaussmf(x, *p), "gauss2mf": lambda x, p: fuzz.gauss2mf(x, *p),
    "gbellmf": lambda x, p: fuzz.gbellmf(x, *p), "sigmf": lambda x, p: fuzz.sigmf(x, *p),
    "dsigmf": lambda x, p: fuzz.dsigmf(x, *p), "psigmf": lambda x, p: fuzz.psigmf(x, *p),
    "pimf": lambda x, p: fuzz.pimf(x, *p), "smf": lambda x, p: fuzz.smf(x, *p),
    "zmf": lambda x, p: fuzz.zmf(x, *p), "piecemf": lambda x, p: fuzz.piecemf(x, list(p)),
}
DEFUZZIFIER_NAMES = ["centroid", "bisector", "mom", "som", "lom"]
POINTS = [3, 4, 5, 11, 51, 201]


def _sorted(draw, n, lo, hi, degenerate):
    """n non-decreasing numbers around [lo, hi]; with `degenerate`, some equal each other."""
    w = hi - lo
    v = sorted(draw(st.floats(lo - 0.3 * w, hi + 0.3 * w, allow_nan=False)) for _ in range(n))
    if degenerate and n > 1:
        i = draw(st.integers(0, n - 2))
        v[i + 1] = v[i]
    return v


@st.composite
def terms(draw, lo, hi, k):
    out = []
    w = hi - lo
    for j in range(k):
        shape = draw(st.sampled_from(sorted(SKF)))
        degenerate = draw(st.booleans())
        c = draw(st.floats(lo, hi))
        if shape in ("trimf", "piecemf"):
            a, b, cc = _sorted(draw, 3, lo, hi, degenerate)
            b = min(max(b, lo), hi)
            p = [min(a, b), b, max(cc, b)]
        elif shape in ("trapmf", "pimf"):
            a, b, cc, d = _sorted(draw, 4, lo, hi, degenerate)
            m = min(max(0.5 * (b + cc), lo), hi)
            b, cc = min(b, m), max(cc, m)
            p = [min(a, b), b, cc, max(d, cc)]
            if shape == "pimf" and len(set(p)) < 4:
                p = [p[0], p[0] + 0.25 * w, p[0] + 0.5 * w, p[0] + 0.75 * w]
                p = [min(max(v, lo - w), hi + w) for v in p]
                m = 0.5 * (p[1] + p[2])
                if not lo <= m <= hi:
                    p = [lo, lo + 0.25 * w, lo + 0.5 * w, lo + 0.75 * w]
        elif shape in ("smf", "zmf"):
            a, b = _sorted(draw, 2, lo, hi, degenerate)
            m = min(max(0.5 * (a + b), lo), hi)
            p = [min(a, m), max(b, m)]
            if p[0] == p[1]:
                p = [p[0], p[0] + 1e-3 * w]   # skfuzzy divides by b - a
        elif shape == "gaussmf":
            p = [c, draw(st.sampled_from([1e-3, 0.05, 0.3, 2.0])) * w]
        elif shape == "gauss2mf":
            c2 = draw(st.floats(c, c + 0.5 * w))
            if 0.5 * (c + c2) > hi:
                c2 = c
            p = [c, draw(st.sampled_from([1e-3, 0.1, 0.5])) * w, c2, draw(st.sampled_from([1e-3, 0.1, 0.5])) * w]
        elif shape == "gbellmf":
            p = [draw(st.sampled_from([1e-3, 0.1, 0.5])) * w, draw(st.sampled_from([0.5, 1.0, 3.0, 20.0])), c]
        elif shape == "sigmf":
            p = [c, draw(st.sampled_from([-200.0, -5.0, 1.0, 10.0, 500.0])) / w]
        else:   # dsigmf, psigmf
            c2 = draw(st.floats(c, c + 0.5 * w))
            if 0.5 * (c + c2) > hi:
                c2 = c
            s1 = draw(st.sampled_from([5.0, 50.0])) / w
            s2 = draw(st.sampled_from([5.0, 50.0])) / w
            p = [c, s1, c2, s2 if shape == "dsigmf" else -s2]
        out.append((f"t{j}", shape, [float(v) for v in p]))
    return out


@st.composite
def rule_files(draw):
    n_in = draw(st.integers(1, 3))
    inputs = []
    for i in range(n_in):
        lo = draw(st.sampled_from([-10.0, -1.0, 0.0, 3.0]))
        w = draw(st.sampled_from([0.5, 2.0, 20.0]))
        inputs.append((f"x{i}", lo, lo + w, draw(st.sampled_from(POINTS[1:] if n_in > 1 else POINTS + [1001])),
                       draw(terms(lo, lo + w, draw(st.integers(1, 3))))))
    olo = draw(st.sampled_from([-1.0, 0.0, 5.0]))
    ow = draw(st.sampled_from([0.01, 1.0, 10.0]))
    out_terms = draw(terms(olo, olo + ow, draw(st.integers(1, 3))))
    defuzzify = draw(st.sampled_from(DEFUZZIFIER_NAMES))
    opoints = draw(st.sampled_from(POINTS + [401]))
    rules = []
    for _ in range(draw(st.integers(1, 4))):
        atoms = []
        for _ in range(draw(st.integers(1, min(2, n_in) if n_in > 1 else 1))):
            name, _, _, _, tt = inputs[draw(st.integers(0, n_in - 1))]
            neg = " not" if draw(st.integers(0, 4)) == 0 else ""
            atoms.append(f"{name} is{neg} {tt[draw(st.integers(0, len(tt) - 1))][0]}")
        op = draw(st.sampled_from([" and ", " or "]))
        weight = draw(st.sampled_from([1.0, 1.0, 0.5]))
        rules.append((op.join(atoms), out_terms[draw(st.integers(0, len(out_terms) - 1))][0], weight))
    # every output term named by some rule (a parked term is another test's)
    for label, _, _ in out_terms:
        if label not in {r[1] for r in rules}:
            name, _, _, _, tt = inputs[draw(st.integers(0, n_in - 1))]
            rules.append((f"{name} is {tt[draw(st.integers(0, len(tt) - 1))][0]}", label, 1.0))
    and_op, or_op = draw(st.sampled_from(["min", "product"])), draw(st.sampled_from(["max", "probsum"]))
    return dict(inputs=inputs, out=("y", olo, olo + ow, opoints, out_terms, defuzzify), rules=rules,
                and_op=and_op, or_op=or_op)


def _text(d) -> str:
    lines = ["format: fuzzycloth/rules", "version: 1", "name: generated",
             f"operators: {{and: {d['and_op']}, or: {d['or_op']}}}", "inputs:"]
    for name, lo, hi, points, tt in d["inputs"]:
        lines += [f"  {name}:", f"    universe: [{lo!r}, {hi!r}]", f"    points: {points}", "    terms:"]
        lines += [f"      {label}: {{shape: {shape}, params: [{', '.join(repr(v) for v in p)}]}}" for label, shape, p in tt]
    name, lo, hi, points, tt, defuzzify = d["out"]
    lines += ["outputs:", f"  {name}:", f"    universe: [{lo!r}, {hi!r}]", f"    points: {points}",
              f"    defuzzify: {defuzzify}", f"    no_fire: {lo + 0.5 * (hi - lo)!r}", "    terms:"]
    lines += [f"      {label}: {{shape: {shape}, params: [{', '.join(repr(v) for v in p)}]}}" for label, shape, p in tt]
    lines.append("rules:")
    for ante, term, weight in d["rules"]:
        w = f", weight: {weight!r}" if weight != 1.0 else ""
        lines.append(f"  - {{if: \"{ante}\", then: \"y is {term}\"{w}}}" if w else f"  - if {ante} then y is {term}")
    return "\n".join(lines) + "\n"


def _plain_skfuzzy(d):
    """The same numbers as a plain skfuzzy ControlSystem, written here (not by compile_spec)."""
    ants = {}
    for name, lo, hi, points, tt in d["inputs"]:
        a = ctrl.Antecedent(np.linspace(lo, hi, points), name)
        for label, shape, p in tt:
            a[label] = SKF[shape](a.universe, p)
        ants[name] = a
    name, lo, hi, points, tt, defuzzify = d["out"]
    c = ctrl.Consequent(np.linspace(lo, hi, points), name, defuzzify_method=defuzzify)
    for label, shape, p in tt:
        c[label] = SKF[shape](c.universe, p)
    and_f = {"min": np.fmin, "product": np.multiply}[d["and_op"]]
    or_f = {"max": np.fmax, "probsum": lambda a, b: a + b - a * b}[d["or_op"]]

    def atom(text):
        var, rest = text.split(" is ")
        if rest.startswith("not "):
            return ~ants[var][rest[4:]]
        return ants[var][rest]

    rules = []
    for ante, term, weight in d["rules"]:
        for op in (" and ", " or "):
            if op in ante:
                left, right = ante.split(op)
                expr = atom(left) & atom(right) if op == " and " else atom(left) | atom(right)
                break
        else:
            expr = atom(ante)
        cons = c[term] % weight if weight != 1.0 else c[term]
        rules.append(ctrl.Rule(expr, cons, and_func=and_f, or_func=or_f))
    return ctrl.ControlSystem(rules), c


def _skfuzzy_at(system, consequent, point: dict):
    """skfuzzy's crisp output at one point, or None where no rule's cut set is non-empty."""
    sim = ctrl.ControlSystemSimulation(system)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        used = {a.label for a in system.antecedents}
        for k, v in point.items():
            if k in used:
                sim.input[k] = float(v)
        try:
            sim.compute()
        except Exception:   # noqa: BLE001 - skfuzzy gives no value here
            return None
        if consequent.label not in sim.output:
            return None
        _, mf, _ = CrispValueCalculator(consequent, sim).find_memberships()
        if not mf.max() > 0:
            return None
        return float(sim.output[consequent.label])


def _probe(d, rng) -> list[dict]:
    pts = []
    for _ in range(12):
        pts.append({name: rng.uniform(lo, hi) for name, lo, hi, _, _ in d["inputs"]})
    for _ in range(8):   # bounds, beyond them, and beside every parameter, the others at random
        p = {}
        for name, lo, hi, _, tt in d["inputs"]:
            span = hi - lo
            params = [v for _, _, pp in tt for v in pp]
            choice = rng.integers(0, 4)
            if choice == 0:
                p[name] = lo if rng.random() < 0.5 else hi
            elif choice == 1:
                p[name] = (lo - span) if rng.random() < 0.5 else (hi + span)
            elif choice == 2 and params:
                p[name] = float(np.clip(rng.choice(params) + rng.choice([-1, 1]) * rng.choice([1e-12, 1e-7, 1e-4])
                                        * span, lo, hi))
            else:
                p[name] = rng.uniform(lo, hi)
        pts.append(p)
    return pts


@pytest.fixture
def small_budget(monkeypatch, tmp_path):
    # a smaller table budget: the claim must hold however the table was cut short
    monkeypatch.setattr(T, "MAX_EVALUATIONS", 3000)
    monkeypatch.setenv("FUZZYCLOTH_CACHE", "off")


# CI: 60 fixed examples; a longer, random campaign: FUZZYCLOTH_CLAIM_EXAMPLES=N
CAMPAIGN = int(os.environ.get("FUZZYCLOTH_CLAIM_EXAMPLES", "0"))


@settings(max_examples=CAMPAIGN or 60, deadline=None, suppress_health_check=list(HealthCheck),
          derandomize=not CAMPAIGN)
@given(d=rule_files(), seed=st.integers(0, 2 ** 32 - 1), mamdani=st.booleans())
def test_deviation_never_exceeds_the_claim(small_budget, d, seed, mamdani):
    text = _text(d)
    try:
        spec = load_rules("generated.yaml", text=text)
    except InputError:
        assume(False)
    # skfuzzy refuses a membership outside [0, 1] (a dsigmf can dip below 0): the check's
    # class, which `check` closes; not this test's
    assume(all(0.0 <= t.membership(v.grid).min() and t.membership(v.grid).max() <= 1.0
               for v in spec.inputs + spec.outputs for t in v.terms))
    ev = E.Evaluator(spec, held_out=150, path="exact" if mamdani else "auto", use_cache=False)
    event(f"{len(spec.inputs)} input(s), {spec.outputs[0].defuzzify}, evaluator {ev.path}")
    system, consequent = _plain_skfuzzy(d)
    rng = np.random.default_rng(seed)
    bound = ev.deviation.bound["y"]
    no_fire = spec.outputs[0].no_fire
    compared = 0
    for p in _probe(d, rng):
        mine = float(ev.evaluate({k: np.array([v]) for k, v in p.items()})["y"][0])
        ref = _skfuzzy_at(system, consequent, p)
        if ref is None:
            assert mine == no_fire, (text, p, mine)
            continue
        compared += 1
        assert abs(mine - ref) <= bound, (text, ev.path, p, mine, ref, ev.deviation)
    if ev.path == "exact":      # the exact path: skfuzzy's own arithmetic, to rounding
        assert ev.deviation.bound_rel["y"] <= 1e-9, ev.deviation
