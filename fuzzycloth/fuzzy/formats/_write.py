"""What the writers share: rules as fuzzylite text (negations pushed onto the terms), and the
located refusals of what a target format cannot hold."""
from __future__ import annotations

import dataclasses

from ...errors import InputError, Location, Problem
from ..spec import And, Is, Not, Or

DUALS = {("min", "max"), ("product", "probsum")}


def system_location(spec):
    """Where a refusal of the whole system (its kind, its operators) points: the first output's
    name in the source file, whose terms and defuzzifier the format could not hold."""
    return spec.outputs[0].location if spec.outputs else Location(spec.source)


def refuse_at(location: Location, message: str):
    raise InputError(Problem(location, message))


def refuse_extended(spec, target: str) -> None:
    """Refuse, located at the file, fuzzylite's constructs beyond one rule base (several rule
    blocks, outputs of several kinds, outputs in conditions, hedged conclusions, lock-previous),
    which the target format has no words for."""
    if spec.extended:
        refuse_at(system_location(spec), f"this system uses {spec.extended}, which {target} cannot say: write .fll "
                                         "(fuzzylite's own format) or fuzzycloth YAML")


def refuse_operators(spec, and_names: dict, or_names: dict, what: str) -> None:
    """Refuse, located at the file, an and/or operator the target format has no name for."""
    for key, name, table in (("and", spec.and_op, and_names), ("or", spec.or_op, or_names)):
        if name not in table:
            refuse_at(system_location(spec), f"'{key}: {name}' has no {what} ({', '.join(table.values())}): "
                                             "write .fll")


def refuse_term(spec, v, t, target: str):
    from ._common import TO_FUZZYLITE, TO_MATLAB
    holders = (["MATLAB .fis"] if t.shape in TO_MATLAB else []) + \
        ([".fll", ".fcl"] if t.shape in TO_FUZZYLITE else []) + ["fuzzycloth YAML"]
    refuse_at(t.location, f"term '{t.label}' of '{v.name}' is a {t.shape}, which {target} has no term for; "
                          f"write {' or '.join(holders)}, which hold it, or use trimf or trapmf (the same points)")


def push_not(e, negate: bool, rule, spec):
    """The expression with every `not (...)` moved onto the terms (De Morgan), exact when the
    system's and/or are duals (min/max or product/probsum)."""
    if isinstance(e, Is):
        return dataclasses.replace(e, negated=e.negated != negate) if negate else e
    if isinstance(e, Not):
        return push_not(e.operand, not negate, rule, spec)
    if negate and (spec.and_op, spec.or_op) not in DUALS:
        refuse_at(rule.location, f"this rule negates a compound condition, which the target format can only write "
                                 f"by De Morgan's law; with and = {spec.and_op}, or = {spec.or_op} that would change "
                                 "its meaning; negate single terms ('x is not T') instead")
    left, right = push_not(e.left, negate, rule, spec), push_not(e.right, negate, rule, spec)
    flip = isinstance(e, And) == negate
    return Or(left, right) if flip else And(left, right)


def expression_text(e) -> str:
    if isinstance(e, Is):
        return f"{e.variable} is {'not ' if e.negated else ''}{e.words}"
    if isinstance(e, And):
        return f"{_wrap(e.left, And)} and {_wrap(e.right, And)}"
    return f"{_wrap(e.left, Or)} or {_wrap(e.right, Or)}"


def _wrap(e, same):
    if isinstance(e, (Is, same)):
        return expression_text(e)
    return f"({expression_text(e)})"


def rule_texts(spec, keyword_case=str.lower) -> list[str]:
    out = []
    for r in spec.rules:
        cond = expression_text(push_not(r.antecedent, False, r, spec))
        then = " and ".join(f"{c.variable} is {c.words}" for c in r.consequents)
        text = f"if {cond} then {then}"
        if r.weight != 1.0:
            from ._common import num
            text += f" with {num(r.weight)}"
        out.append(text)
    return out
