"""Compile a FuzzySystemSpec to a scikit-fuzzy `ControlSystem`.

The compiled system is plain skfuzzy: users can hand it to skfuzzy's own tools
(`ControlSystemSimulation`, `.view()`, ...). `SkfuzzySystem` keeps the mapping from the
spec's variables and rules to skfuzzy's objects, which `explain` and the evaluator use.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import networkx as nx
import numpy as np
from skfuzzy import control as ctrl

from ..errors import InputError, Location, Problem
from .inference import AND_FUNCS, OR_FUNCS
from .operators import skfuzzy_can_hold, why_not_skfuzzy
from .spec import And, Expr, FuzzySystemSpec, Is, Not, Or


class NotSkfuzzy(InputError):
    """A system skfuzzy's ControlSystem cannot hold."""

    def __init__(self, spec: FuzzySystemSpec):
        super().__init__(Problem(Location(spec.source), f"this {spec.kind} system is not compiled to skfuzzy "
                                 f"({why_not_skfuzzy(spec)}): "
                                 "it is evaluated by fuzzycloth's pointwise evaluator (rules show, rules eval, "
                                 "rules curve, run)"))


@dataclass(frozen=True)
class SkfuzzySystem:
    spec: FuzzySystemSpec
    control_system: ctrl.ControlSystem
    antecedents: dict
    consequents: dict
    rules: tuple  # skfuzzy Rule objects, in the spec's order

    def simulation(self, **kwargs) -> ctrl.ControlSystemSimulation:
        """A fresh skfuzzy simulation (skfuzzy keeps input state per system: use one per thread)."""
        return ctrl.ControlSystemSimulation(self.control_system, **kwargs)

    def compute(self, inputs: dict, outputs: list[str] | None = None) -> dict:
        """Reference evaluation by skfuzzy itself (arrays allowed; nothing may be left unfired)."""
        sim = self.simulation(cache=False)
        # a system compiled with `only_outputs` may not use every input: skfuzzy refuses those
        used = {a.label for a in self.control_system.antecedents}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for name, value in inputs.items():
                if name in used:
                    sim.input[name] = value
            sim.compute()
        names = outputs or self.spec.output_names
        return {n: np.asarray(sim.output[n], dtype=float) for n in names if n in sim.output}


def _expression(e: Expr, antecedents: dict):
    if isinstance(e, Is):
        term = antecedents[e.variable][e.term]
        return ~term if e.negated else term
    if isinstance(e, Not):
        return ~_expression(e.operand, antecedents)
    if isinstance(e, And):
        return _expression(e.left, antecedents) & _expression(e.right, antecedents)
    if isinstance(e, Or):
        return _expression(e.left, antecedents) | _expression(e.right, antecedents)
    raise TypeError(e)  # pragma: no cover


def compile_spec(spec: FuzzySystemSpec, only_outputs: list[str] | None = None) -> SkfuzzySystem:
    """Build the skfuzzy ControlSystem. With `only_outputs`, only the rules that conclude on
    those outputs are kept (skfuzzy evaluates each output independently, so their values are
    unchanged); this lets an output be sampled where another one has no rule firing.
    A system skfuzzy cannot hold (Sugeno, Tsukamoto, another implication or aggregation) is
    refused (NotSkfuzzy, an InputError located at the rule file), never approximated."""
    if not skfuzzy_can_hold(spec):
        raise NotSkfuzzy(spec)
    antecedents = {}
    for v in spec.inputs:
        a = ctrl.Antecedent(v.grid, v.name)
        for t in v.terms:
            a[t.label] = t.membership(a.universe)
        antecedents[v.name] = a
    consequents = {}
    # an output term no rule names (parked: `check` warns) is left out: it would be cut at 0,
    # adding nothing to the output set, and skfuzzy cannot defuzzify a term no rule reached
    named = {(c.variable, c.term) for r in spec.rules for c in r.consequents}
    for v in spec.outputs:
        if only_outputs is not None and v.name not in only_outputs:
            continue
        c = ctrl.Consequent(v.grid, v.name, defuzzify_method=v.defuzzify)
        for t in v.terms:
            if (v.name, t.label) in named:
                c[t.label] = t.membership(c.universe)
        consequents[v.name] = c
    rules = []
    for i, r in enumerate(spec.rules):
        cons = [consequents[c.variable][c.term] for c in r.consequents if c.variable in consequents]
        if not cons:
            continue
        if r.weight != 1.0:
            cons = [c % r.weight for c in cons]
        rules.append(ctrl.Rule(_expression(r.antecedent, antecedents), cons, label=r.name or f"rule{i + 1}",
                               and_func=AND_FUNCS[spec.and_op], or_func=OR_FUNCS[spec.or_op]))
    return SkfuzzySystem(spec, control_system(rules), antecedents, consequents, tuple(rules))


def control_system(rules: list) -> ctrl.ControlSystem:
    """skfuzzy's `ControlSystem(rules)`, its graph composed once. `ControlSystem.addrule` checks a new
    rule's label against `self.rules`, which re-derives the calculation order of every rule added
    so far, and re-copies a second graph kept only for `view_n`: n rules cost about n^3 (measured:
    100 rules 20 s, 196 rules 100 s). The rules' labels are unique here (rule1, rule2, ... or the
    spec's distinct names), so the one composition gives the graph the n additions give; the
    order is derived once, on the first evaluation. tests/interop/test_real_limits.py compares the two."""
    cs = ctrl.ControlSystem()
    if rules:
        cs.graph = nx.compose_all([cs.graph] + [r.graph for r in rules])
    return cs
