"""A spec written back as a fuzzycloth YAML rule file (format version 1)."""
from __future__ import annotations

import json

from ._common import num


def _q(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)   # a JSON string is a YAML double-quoted scalar


def write(spec) -> str:
    from ... import __version__
    out = [f"# fuzzycloth rule file written by fuzzycloth {__version__} from {spec.source}"
           + (f" (sha256 {spec.sha256[:16]})" if spec.sha256 else ""),
           "format: fuzzycloth/rules", "version: 1", f"name: {_q(spec.name)}"]
    if spec.description:
        out.append(f"description: {_q(spec.description)}")
    if spec.kind != "mamdani":
        out.append(f"kind: {spec.kind}")
    out += ["operators:", f"  and: {spec.and_op}", f"  or: {spec.or_op}", f"  implication: {spec.implication}",
            f"  aggregation: {spec.aggregation}"]
    if spec.blocks:
        out.append("blocks:")
        out += [f"  {b.name}: {{and: {b.and_op}, or: {b.or_op}, implication: {b.implication}}}" for b in spec.blocks]
    for section, vs in (("inputs", spec.inputs), ("outputs", spec.outputs)):
        out.append(f"{section}:")
        for v in vs:
            out.append(f"  {v.name}:")
            if v.title:
                out.append(f"    title: {_q(v.title)}")
            out += [f"    universe: [{num(v.universe[0])}, {num(v.universe[1])}]",
                    f"    points: {v.points}"]
            if getattr(v, "unit", None):
                out.append(f"    unit: {v.unit}")
            if getattr(v, "observe", None):
                out.append(f"    observe: {v.observe}")
            if v.kind == "input":
                out.append(f"    out_of_range: {v.out_of_range}")
            else:
                out.append(f"    defuzzify: {v.defuzzify}")
                if v.inference:
                    out.append(f"    kind: {v.inference}")
                if v.aggregation:
                    out.append(f"    aggregation: {v.aggregation}")
                if v.lock_previous:
                    out.append("    lock_previous: true")
                if v.no_fire is not None:
                    out.append(f"    no_fire: {'nan' if v.no_fire != v.no_fire else num(v.no_fire)}")
            out.append("    terms:" if v.own_terms else "    terms: {}")
            for t in v.own_terms:
                title = f"title: {_q(t.title)}, " if t.title else ""
                if t.shape == "function":
                    out.append(f"      {t.label}: {{{title}shape: function, formula: {_q(t.formula)}}}")
                    continue
                out.append(f"      {t.label}: {{{title}shape: {t.shape}, params: [{', '.join(num(p) for p in t.params)}]}}")
    out.append("rules:")
    for r in spec.rules:
        then = " and ".join(f"{c.variable} is {c.words}" for c in r.consequents)
        if r.weight == 1.0 and not r.name and not r.block:
            out.append(f"  - {_q(f'if {r.antecedent} then {then}')}")
        else:
            item = f"  - {{if: {_q(str(r.antecedent))}, then: {_q(then)}"
            if r.weight != 1.0:
                item += f", weight: {num(r.weight)}"
            if r.name:
                item += f", name: {_q(r.name)}"
            if r.block:
                item += f", block: {spec.blocks[r.block - 1].name}"
            out.append(item + "}")
    return "\n".join(out) + "\n"
