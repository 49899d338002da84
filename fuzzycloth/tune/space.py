"""The search space of a tuning: free parameters -> a rule file.

Term parameters keep the order constraints of their shapes by construction. The location
parameters of the chosen terms of a variable (every trimf/trapmf/pimf/... parameter, the means
of gaussmf/gauss2mf, the centre of gbellmf) are taken together as one sorted list of distinct
breakpoints x_0 < ... < x_n. The breakpoint nearest the universe's middle (the anchor) stays
put; every other one is the previous one plus a positive increment, the starting increment times
a factor exp(z), z free in [ln low, ln high]. Any two parameters that were ordered (within a term
or across terms) stay ordered, and equal ones stay equal. Widths (gaussmf sigma, gbellmf a) are
their starting value times exp(z). With `symmetric`, the increments below the anchor mirror
those above it. The universe keeps its margins beyond the outer breakpoints, scaled with the
outer increments. A free scale multiplies a variable's universe, locations and widths.

`Space.params_of_base()` gives the parameters that reproduce the starting design (every z = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import yaml

from ..fuzzy.membership import SHAPES

# shape -> (location parameter indices, width parameter indices); other parameters stay as they are
# (the shapes registry's tuning roles)
ROLES = {n: (s.locations, s.widths) for n, s in SHAPES.items() if s.locations is not None}


MERGE = 1e-9   # of the universe's width: breakpoints closer than this are one (float noise of a family)


def breakpoint_values(variable, labels) -> list:
    """The distinct location parameters of the chosen terms, sorted (values within MERGE of the
    universe's width of each other count as one)."""
    vals = sorted({float(t.params[i]) for t in variable.terms if t.label in labels for i in ROLES[t.shape][0]})
    tol = MERGE * (variable.universe[1] - variable.universe[0])
    out = []
    for v in vals:
        if not out or v - out[-1] > tol:
            out.append(v)
    return out


@dataclass(frozen=True)
class Param:
    name: str
    kind: str        # "log" (a factor exp(z), z uniform in [lo, hi]) or "choice"
    low: float = 0.0
    high: float = 0.0
    choices: tuple = ()


class _TermsMap:
    def __init__(self, free, variable):
        self.free = free
        self.var = variable
        self.values = breakpoint_values(variable, free.terms)
        mid = 0.5 * (variable.universe[0] + variable.universe[1])
        self.anchor = int(np.argmin([abs(x - mid) for x in self.values])) if self.values else 0
        n = len(self.values)
        self.up = list(range(self.anchor + 1, n))            # increments above the anchor
        self.down = list(range(self.anchor - 1, -1, -1))     # below it
        lo, hi = math.log(free.range[0]), math.log(free.range[1])
        v = variable.name
        self.params = [Param(f"{v}.up{k + 1}", "log", lo, hi) for k in range(len(self.up))]
        if not free.symmetric:
            self.params += [Param(f"{v}.down{k + 1}", "log", lo, hi) for k in range(len(self.down))]
        self.widths = [(t.label, i) for t in variable.terms if t.label in free.terms for i in ROLES[t.shape][1]]
        self.params += [Param(f"{v}.{label}.{SHAPES[self._shape(label)].params[i]}", "log", lo, hi)
                        for label, i in self.widths]

    def _shape(self, label):
        return self.var.term(label).shape

    def apply(self, params: dict):
        """New values of the variable's terms {label: params} and the universe."""
        v = self.var.name
        x = list(self.values)
        new = list(x)
        for k, i in enumerate(self.up):
            new[i] = new[i - 1] + (x[i] - x[i - 1]) * math.exp(params[f"{v}.up{k + 1}"])
        for k, i in enumerate(self.down):
            if self.free.symmetric:
                new[i] = 2 * new[self.anchor] - new[2 * self.anchor - i]
            else:
                new[i] = new[i + 1] - (x[i + 1] - x[i]) * math.exp(params[f"{v}.down{k + 1}"])
        def where(val):
            return new[int(np.argmin([abs(val - q) for q in x]))]
        terms = {}
        for t in self.var.terms:
            p = list(t.params)
            if t.label in self.free.terms:
                for i in ROLES[t.shape][0]:
                    p[i] = where(float(t.params[i]))
                for i in ROLES[t.shape][1]:
                    p[i] = p[i] * math.exp(params[f"{v}.{t.label}.{SHAPES[t.shape].params[i]}"])
            terms[t.label] = p
        lo, hi = self.var.universe
        if x:
            f_lo = (new[1] - new[0]) / (x[1] - x[0]) if len(x) > 1 else 1.0
            f_hi = (new[-1] - new[-2]) / (x[-1] - x[-2]) if len(x) > 1 else 1.0
            lo = new[0] - (x[0] - lo) * f_lo
            hi = new[-1] + (hi - x[-1]) * f_hi
        return terms, (lo, hi)


class Space:
    def __init__(self, tuning):
        self.tuning = tuning
        spec = tuning.base
        self.spec = spec
        self.terms = {ft.variable: _TermsMap(ft, spec.variable(ft.variable)) for ft in tuning.free_terms}
        self.params: list[Param] = [p for m in self.terms.values() for p in m.params]
        self.scale_of = {}
        for fs in tuning.free_scales:
            name = f"scale.{fs.variable}" + (f"+{fs.also}" if fs.also else "")
            self.params.append(Param(name, "log", math.log(fs.range[0]), math.log(fs.range[1])))
            self.scale_of[fs.variable] = name
            if fs.also:
                self.scale_of[fs.also] = name
        self.rule_outputs = []
        if tuning.consequents:
            for i, r in enumerate(spec.rules):
                out = spec.variable(r.consequents[0].variable)
                self.params.append(Param(f"rule{i + 1}.then", "choice", choices=tuple(out.labels)))
                self.rule_outputs.append(out.name)

    def distributions(self) -> dict:
        import optuna
        out = {}
        for p in self.params:
            if p.kind == "log":
                out[p.name] = optuna.distributions.FloatDistribution(p.low, p.high)
            else:
                out[p.name] = optuna.distributions.CategoricalDistribution(list(p.choices))
        return out

    def params_of_base(self) -> dict:
        out = {}
        for p in self.params:
            if p.kind == "log":
                out[p.name] = 0.0
            else:
                i = int(p.name[4:].split(".")[0]) - 1
                out[p.name] = self.spec.rules[i].consequents[0].term
        return out

    # -- the rule file of a point of the space ----------------------------------------------
    def rule_data(self, params: dict, *, name: str, description: str) -> dict:
        """The rule file (as YAML data) of `params`: every variable with explicit terms."""
        spec = self.spec
        data = {"format": "fuzzycloth/rules", "version": 1, "name": name, "description": description}
        if (spec.and_op, spec.or_op) != ("min", "max"):
            data["operators"] = {"and": spec.and_op, "or": spec.or_op}
        for section, variables in (("inputs", spec.inputs), ("outputs", spec.outputs)):
            data[section] = {}
            for v in variables:
                terms = {t.label: list(t.params) for t in v.own_terms}
                universe = v.universe
                points = v.points
                if v.name in self.terms:
                    terms, universe = self.terms[v.name].apply(params)
                    points = self.terms[v.name].free.points or points
                s = math.exp(params[self.scale_of[v.name]]) if v.name in self.scale_of else 1.0
                no_fire = v.no_fire
                if s != 1.0:
                    universe = (universe[0] * s, universe[1] * s)
                    for t in v.own_terms:
                        p = terms[t.label]
                        locs, widths = ROLES.get(t.shape, ((), ()))
                        terms[t.label] = [q * s if (i in locs or i in widths) else q for i, q in enumerate(p)]
                    no_fire = None if no_fire is None else no_fire * s
                entry = {}
                if v.unit:
                    entry["unit"] = v.unit
                if getattr(v, "observe", None):
                    entry["observe"] = v.observe
                entry["universe"] = [_num(universe[0]), _num(universe[1])]
                entry["points"] = int(points)
                if v.kind == "input" and v.out_of_range != "clip":
                    entry["out_of_range"] = v.out_of_range
                if v.kind == "output":
                    entry["defuzzify"] = v.defuzzify
                    if no_fire is not None:
                        entry["no_fire"] = _num(no_fire)
                entry["terms"] = {t.label: _Flow(shape=t.shape, params=[_num(q) for q in terms[t.label]])
                                  for t in v.own_terms}
                data[section][v.name] = entry
        rules = []
        for i, r in enumerate(spec.rules):
            then = [str(c) for c in r.consequents]
            if self.tuning.consequents:
                then = [f"{r.consequents[0].variable} is {params[f'rule{i + 1}.then']}"]
            rule = {"if": str(r.antecedent), "then": then[0] if len(then) == 1 else then}
            if r.weight != 1.0:
                rule["weight"] = r.weight
            rules.append(_Flow(rule))
        data["rules"] = rules
        return data

    def rule_text(self, params: dict, *, name: str, description: str, header: str = "") -> str:
        body = yaml.dump(self.rule_data(params, name=name, description=description), Dumper=_Dumper,
                         sort_keys=False, default_flow_style=False, width=110)
        head = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
        return head + body


class _Flow(dict):
    """A mapping written on one line ({shape: trimf, params: [...]})."""


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(_Flow, lambda d, data: d.represent_mapping("tag:yaml.org,2002:map", data.items(),
                                                                   flow_style=True))
_Dumper.add_representer(list, lambda d, data: d.represent_sequence(
    "tag:yaml.org,2002:seq", data, flow_style=all(isinstance(x, (int, float)) for x in data)))


def _num(x: float) -> float:
    """A float that prints short and reads back to itself (12 significant digits)."""
    return float(f"{float(x):.12g}")
