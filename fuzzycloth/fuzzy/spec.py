"""The validated, immutable description of a fuzzy system (what a rule file means)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

import numpy as np

from ..errors import Location
from .membership import SHAPES, hedged

FUNCTION = "function"        # fuzzylite's Function term: a formula (fuzzy.formula), not a shape of the registry


def _words(hedges: tuple, base: str | None, label: str) -> str:
    return " ".join(hedges + ((base,) if base else ())) if hedges else label


def formula_names(inputs, outputs, name: str) -> tuple:
    """The inputs, the outputs before `name` and x: what a Takagi-Sugeno Function term may read."""
    outputs = list(outputs)
    return tuple(inputs) + tuple(outputs[:outputs.index(name)]) + ("x",)


def hedged_label(hedges, base: str | None) -> str:
    """The label of the derived term `hedges... base` ('very_cold', 'any')."""
    return "_".join(tuple(hedges) + ((base,) if base else ()))


@dataclass(frozen=True)
class Term:
    label: str
    shape: str
    params: tuple[float, ...]
    location: Location = field(default=Location("<memory>"), compare=False)
    title: str = ""                  # the name as a foreign file spells it, where that is no identifier
    hedges: tuple[str, ...] = ()      # a derived term `very cold`: its hedges (membership.HEDGES) ...
    base: str | None = None           # ... and the term they modify (None for `any`), whose shape it has
    formula: str = ""                 # shape 'function' (fuzzylite's Function term): a formula of x

    @property
    def shown(self) -> str:
        return self.title or self.label

    def membership(self, universe: np.ndarray) -> np.ndarray:
        # a steep sigmoid overflows np.exp to inf, whose membership (0 or 1) is right: no
        # RuntimeWarning may reach the user's terminal among the messages
        with np.errstate(all="ignore"):
            if self.shape == FUNCTION:
                from .formula import compiled
                m = np.broadcast_to(compiled(self.formula, ("x",)).evaluate({"x": universe}), np.shape(universe))
                m = np.asarray(m, dtype=float)
            else:
                m = np.asarray(SHAPES[self.shape].evaluate(universe, self.params), dtype=float)
            return hedged(m, self.hedges) if self.hedges else m

    @property
    def words(self) -> str:
        """How a rule names this term: its label, or `very cold` for a hedged one."""
        return _words(self.hedges, self.base, self.label)


@dataclass(frozen=True)
class Variable:
    name: str
    kind: str                        # "input" or "output"
    universe: tuple[float, float]
    points: int
    terms: tuple[Term, ...]
    defuzzify: str = "centroid"      # outputs only
    no_fire: float | None = None     # outputs only: crisp value when no rule fires
    out_of_range: str = "clip"       # inputs only: "clip" or "error"
    unit: str | None = None          # None: absolute values; else a scale the host supplies (e.g. "force_scale")
    observe: str | None = None       # inputs only: what of each node a cloth controller feeds it (None: its default)
    location: Location = field(default=Location("<memory>"), compare=False)
    title: str = ""                  # the name as a foreign file spells it, where that is no identifier
    inference: str | None = None     # outputs only: this output's kind where it differs from the system's
    aggregation: str | None = None   # outputs only: this output's aggregation where it differs from the system's
    lock_previous: bool = False      # outputs only: where no rule fires, the previous row's value (fuzzylite's)

    @property
    def shown(self) -> str:
        return self.title or self.name

    @property
    def span(self) -> float:
        """The scale an output's deviations are stated against: its range, or 1 (absolute) for a
        Sugeno output whose file gives an empty range (which its evaluation never uses)."""
        width = self.universe[1] - self.universe[0]
        return width if width > 0 else 1.0

    @property
    def grid(self) -> np.ndarray:
        return np.linspace(self.universe[0], self.universe[1], self.points)

    def term(self, label: str) -> Term:
        for t in self.terms:
            if t.label == label:
                return t
        raise KeyError(label)

    @property
    def labels(self) -> list[str]:
        return [t.label for t in self.terms]

    @property
    def own_terms(self) -> tuple[Term, ...]:
        """The terms the file declares (without the hedged ones its rules derive)."""
        return tuple(t for t in self.terms if not t.hedges)


# --- rule expressions -------------------------------------------------------
@dataclass(frozen=True)
class Is:
    variable: str
    term: str
    negated: bool = False
    location: Location = field(default=Location("<memory>"), compare=False)       # of the variable name
    term_location: Location | None = field(default=None, compare=False)         # of the term name
    hedges: tuple[str, ...] = field(default=(), compare=False)   # `x is very cold`: term 'very_cold' ...
    base: str | None = field(default=None, compare=False)        # ... hedges ('very',), base 'cold'

    def __str__(self):
        return f"{self.variable} is {'not ' if self.negated else ''}{self.words}"

    @property
    def words(self) -> str:
        return _words(self.hedges, self.base, self.term)


@dataclass(frozen=True)
class Not:
    operand: "Expr"

    def __str__(self):
        return f"not {_wrap(self.operand)}"


@dataclass(frozen=True)
class And:
    left: "Expr"
    right: "Expr"

    def __str__(self):
        return f"{_wrap(self.left, And)} and {_wrap(self.right, And)}"


@dataclass(frozen=True)
class Or:
    left: "Expr"
    right: "Expr"

    def __str__(self):
        return f"{_wrap(self.left, Or)} or {_wrap(self.right, Or)}"


Expr = Union[Is, Not, And, Or]


def _wrap(e, same=None):
    if isinstance(e, Is) or (same is not None and isinstance(e, same)) or isinstance(e, Not):
        return str(e)
    return f"({e})"


def atoms(e: Expr):
    """Every `var is term` in an expression, left to right (iterative: no recursion limit)."""
    stack = [e]
    while stack:
        e = stack.pop()
        if isinstance(e, Is):
            yield e
        elif isinstance(e, Not):
            stack.append(e.operand)
        else:
            stack.append(e.right)
            stack.append(e.left)


@dataclass(frozen=True)
class Rule:
    antecedent: Expr
    consequents: tuple[Is, ...]
    weight: float = 1.0
    name: str = ""
    location: Location = field(default=Location("<memory>"), compare=False)
    hedges: tuple[tuple[str, ...], ...] = ()   # per conclusion: hedges on its activation (fuzzylite's), or ()
    block: int = 0                             # its rule block: 0 the system's operators, k spec.blocks[k - 1]

    def conclusion_hedges(self, k: int) -> tuple[str, ...]:
        return self.hedges[k] if self.hedges else ()

    def __str__(self):
        then = " and ".join(str(c) for c in self.consequents)
        w = f" (weight {self.weight:g})" if self.weight != 1.0 else ""
        return f"if {self.antecedent} then {then}{w}"


@dataclass(frozen=True)
class Block:
    """A rule block after the first (fuzzylite's RuleBlock): its rules' and/or and implication."""
    name: str
    and_op: str = "min"
    or_op: str = "max"
    implication: str = "min"


@dataclass(frozen=True)
class FuzzySystemSpec:
    name: str
    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    rules: tuple[Rule, ...]
    and_op: str = "min"
    or_op: str = "max"
    description: str = ""
    kind: str = "mamdani"             # fuzzy.operators.KINDS: mamdani, sugeno, tsukamoto
    implication: str = "min"          # Mamdani: the t-norm that cuts each rule's term (fuzzy.operators.T_NORMS)
    aggregation: str = "max"          # the s-norm joining the rules' sets or terms' weights (fuzzy.operators.S_NORMS)
    source: str = "<memory>"
    sha256: str = ""
    blocks: tuple[Block, ...] = ()    # rule blocks after the first (Rule.block 1, 2, ...)

    def operators(self, rule: Rule) -> tuple[str, str, str]:
        """(and, or, implication) of a rule: its block's."""
        if rule.block:
            b = self.blocks[rule.block - 1]
            return b.and_op, b.or_op, b.implication
        return self.and_op, self.or_op, self.implication

    def formula_names(self, v: Variable) -> tuple:
        """The names a Function term of v reads: x (a fuzzy set's point); for a Takagi-Sugeno output
        also the inputs and the outputs before it (fuzzylite's engine values, those outputs already
        computed in this evaluation), x being the term's activation there."""
        if v.kind != "output" or self.output_kind(v) == "mamdani":
            return ("x",)
        return formula_names(self.input_names, self.output_names, v.name)

    def output_kind(self, o: Variable) -> str:
        return o.inference or self.kind

    def output_aggregation(self, o: Variable) -> str:
        return o.aggregation or self.aggregation

    @property
    def chained(self) -> bool:
        """Whether a condition names an output (fuzzylite reads the degree its terms have so far)."""
        outs = set(self.output_names)
        return any(a.variable in outs for r in self.rules for a in atoms(r.antecedent))

    @property
    def extended(self) -> str:
        """What of fuzzylite's beyond one rule base the system uses ('' for none), in a few words."""
        used = [what for what, yes in (
            ("several rule blocks", bool(self.blocks)),
            ("outputs of several kinds or aggregations", any(o.inference or o.aggregation for o in self.outputs)),
            ("lock-previous", any(o.lock_previous for o in self.outputs)),
            ("hedged conclusions", any(r.hedges for r in self.rules)),
            ("outputs named in conditions", self.chained),
            ("Function terms", any(t.shape == FUNCTION for v in self.inputs + self.outputs for t in v.terms)))
            if yes]
        return ", ".join(used)

    def variable(self, name: str) -> Variable:
        for v in self.inputs + self.outputs:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def input_names(self) -> list[str]:
        return [v.name for v in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return [v.name for v in self.outputs]
