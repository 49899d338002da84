"""Parser of rule conditions: `a is X and (b is not Y or not c is Z)`.

Grammar (``and`` binds tighter than ``or``; both associate to the left)::

    expr   := term ('or' term)*
    term   := factor ('and' factor)*
    factor := 'not' factor | '(' expr ')' | NAME 'is' ['not'] HEDGE* NAME | NAME 'is' ['not'] HEDGE* 'any'

HEDGE is one of fuzzylite's hedges (membership.HEDGES: not, very, somewhat, extremely, seldom,
any) followed by a name; `x is very cold` names the derived term 'very_cold' (Is.hedges,
Is.base), which the rule loader adds to the variable.

The parser never evaluates user text; it builds `spec.Is/Not/And/Or` trees.
Errors carry the 0-based offset of the offending token in the string.
"""
from __future__ import annotations

import re

from .. import limits
from .membership import HEDGES
from .spec import And, Expr, Is, Not, Or, hedged_label

_PRECEDENCE = {"not": 3, "and": 2, "or": 1}
_LEFT_FOLD = 16   # chains up to this long keep the left-to-right order of a plain parser exactly


class _Chain:
    """a op b op c ... while parsing; becomes a tree of And/Or when it is closed."""
    __slots__ = ("op", "items")

    def __init__(self, op: str, items: list):
        self.op, self.items = op, items


def _close(e):
    """An Expr from a parsed operand: a chain of one operator becomes a left fold (short
    chains) or a balanced tree of left folds (long ones: depth grows as log n, not n)."""
    if not isinstance(e, _Chain):
        return e
    node = And if e.op == "and" else Or
    items = e.items

    def build(lo: int, hi: int):
        if hi - lo <= _LEFT_FOLD:
            acc = items[lo]
            for k in range(lo + 1, hi):
                acc = node(acc, items[k])
            return acc
        mid = (lo + hi) // 2
        return node(build(lo, mid), build(mid, hi))
    return build(0, len(items))


def _reduce(operands: list, op: str) -> None:
    if op == "not":
        operands[-1] = Not(_close(operands[-1]))
        return
    right = _close(operands.pop())
    left = operands[-1]
    if isinstance(left, _Chain) and left.op == op:
        left.items.append(right)
    else:
        operands[-1] = _Chain(op, [_close(left), right])

KEYWORDS = {"is", "not", "and", "or", "if", "then"}
_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<punct>[()])|(?P<bad>\S))")


class ParseError(Exception):
    def __init__(self, message: str, offset: int):
        super().__init__(message)
        self.message = message
        self.offset = offset


def tokenize(text: str) -> list[tuple[str, int]]:
    tokens = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            break
        if m.group("bad") is not None:
            raise ParseError(f"unexpected character '{m.group('bad')}'; conditions use names, "
                             "'is', 'not', 'and', 'or' and parentheses", m.start("bad"))
        tok = m.group("name") or m.group("punct")
        tokens.append((tok, m.start("name") if m.group("name") else m.start("punct")))
        pos = m.end()
    return tokens


class _Parser:
    def __init__(self, text: str, located):
        self.text = text
        self.tokens = tokenize(text)
        self.i = 0
        self.located = located  # offset -> Location

    def peek(self):
        return self.tokens[self.i][0] if self.i < len(self.tokens) else None

    def offset(self):
        return self.tokens[self.i][1] if self.i < len(self.tokens) else len(self.text)

    def take(self):
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect_name(self, what: str) -> tuple[str, int]:
        tok = self.peek()
        if tok is None:
            raise ParseError(f"expected {what} at the end of the condition", self.offset())
        if tok in KEYWORDS or tok in "()":
            raise ParseError(f"expected {what}, got '{tok}'", self.offset())
        return self.take()

    def parse(self) -> Expr:
        """Operator precedence with explicit stacks (no recursion, so a condition of 2,000
        parentheses or 'or's cannot exhaust Python's stack). Atoms and nesting are bounded by
        limits.RULE_ATOMS and RULE_DEPTH; long chains of one operator become balanced trees,
        so every later walk over the tree (skfuzzy's included) stays shallow."""
        if not self.tokens:
            raise ParseError("empty condition; write e.g. 'force is NB'", 0)
        max_atoms, max_depth = int(limits.RULE_ATOMS.value), int(limits.RULE_DEPTH.value)
        operands: list = []          # Expr or _Chain
        ops: list = []               # '(' | 'not' | 'and' | 'or'
        nesting = 0                  # open '(' and pending 'not'
        n_atoms = 0
        expect_operand = True
        while True:
            tok = self.peek()
            if expect_operand:
                if tok in ("not", "("):
                    nesting += 1
                    if nesting > max_depth:
                        raise ParseError(limits.RULE_DEPTH.exceeded("the nesting of this condition", nesting),
                                         self.offset())
                    ops.append(tok)
                    self.take()
                    continue
                operands.append(self.atom())
                n_atoms += 1
                if n_atoms > max_atoms:
                    raise ParseError(limits.RULE_ATOMS.exceeded("this condition", n_atoms), self.offset())
                expect_operand = False
                continue
            if tok in ("and", "or"):
                while ops and ops[-1] != "(" and _PRECEDENCE[ops[-1]] >= _PRECEDENCE[tok]:
                    nesting -= ops[-1] == "not"
                    _reduce(operands, ops.pop())
                ops.append(tok)
                self.take()
                expect_operand = True
                continue
            if tok == ")" and "(" in ops:
                while ops[-1] != "(":
                    nesting -= ops[-1] == "not"
                    _reduce(operands, ops.pop())
                ops.pop()
                nesting -= 1
                operands[-1] = _close(operands[-1])
                self.take()
                continue
            if "(" in ops:
                raise ParseError("missing ')'", self.offset())
            if tok is not None:
                raise ParseError(f"unexpected '{tok}'; expected 'and', 'or' or the end", self.offset())
            while ops:
                _reduce(operands, ops.pop())
            return _close(operands[0])

    def atom(self) -> Is:
        var, off = self.expect_name("a variable name")
        if self.peek() != "is":
            got = f"'{self.peek()}'" if self.peek() else "the end"
            raise ParseError(f"expected 'is' after '{var}', got {got}", self.offset())
        self.take()
        negated = False
        if self.peek() == "not":
            self.take()
            negated = True
        hedges = []
        term_off = self.offset()
        while self.peek() in HEDGES:
            # a hedge word is a hedge when a term (or another hedge) follows; `any` needs no term
            if self.peek() == "any":
                hedges.append(self.take()[0])
                break
            nxt = self.tokens[self.i + 1][0] if self.i + 1 < len(self.tokens) else None
            if nxt is None or nxt in KEYWORDS - {"not"} or nxt in "()":
                break
            hedges.append(self.take()[0])
        if hedges and hedges[-1] == "any":
            return Is(var, hedged_label(hedges, None), negated, self.located(off), self.located(term_off),
                      tuple(hedges), None)
        term, t_off = self.expect_name(f"a term name after '{var} is'")
        if hedges:
            return Is(var, hedged_label(hedges, term), negated, self.located(off), self.located(t_off),
                      tuple(hedges), term)
        return Is(var, term, negated, self.located(off), self.located(t_off))


def parse_condition(text: str, located=lambda off: None) -> Expr:
    return _Parser(text, located).parse()


def parse_consequents(text: str, located=lambda off: None) -> list[Is]:
    """`z is NB` or `z is NB and w is PS` (only plain atoms joined by 'and')."""
    p = _Parser(text, located)
    if not p.tokens:
        raise ParseError("empty conclusion; write e.g. 'displacement is NB'", 0)
    out = [p.atom()]
    while p.peek() == "and":
        p.take()
        out.append(p.atom())
    if p.peek() is not None:
        raise ParseError(f"unexpected '{p.peek()}'; a conclusion is 'var is term' joined by 'and'", p.offset())
    for k, atom in enumerate(out):
        if atom.negated:
            raise ParseError("a conclusion cannot be negated ('is not')", 0)
        if atom.hedges and atom.base is None:
            raise ParseError("a conclusion names a term ('is any' names none)", 0)
        if atom.hedges:      # fuzzylite's: the hedges modify the degree the rule gives the term itself
            out[k] = Is(atom.variable, atom.base, False, atom.location, atom.term_location, atom.hedges, atom.base)
    return out
