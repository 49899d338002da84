"""Parser of rule conditions: `a is X and (b is not Y or not c is Z)`.

Grammar (``and`` binds tighter than ``or``; both associate to the left)::

    expr   := term ('or' term)*
    term   := factor ('and' factor)*
    factor := 'not' factor | '(' expr ')' | NAME 'is' ['not'] NAME

The parser never evaluates user text; it builds `spec.Is/Not/And/Or` trees.
Errors carry the 0-based offset of the offending token in the string.
"""
from __future__ import annotations

import re

from .spec import And, Expr, Is, Not, Or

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
        if not self.tokens:
            raise ParseError("empty condition; write e.g. 'force is NB'", 0)
        e = self.expr()
        if self.peek() is not None:
            raise ParseError(f"unexpected '{self.peek()}'; expected 'and', 'or' or the end", self.offset())
        return e

    def expr(self) -> Expr:
        e = self.term()
        while self.peek() == "or":
            self.take()
            e = Or(e, self.term())
        return e

    def term(self) -> Expr:
        e = self.factor()
        while self.peek() == "and":
            self.take()
            e = And(e, self.factor())
        return e

    def factor(self) -> Expr:
        tok = self.peek()
        if tok == "not":
            self.take()
            return Not(self.factor())
        if tok == "(":
            self.take()
            e = self.expr()
            if self.peek() != ")":
                raise ParseError("missing ')'", self.offset())
            self.take()
            return e
        return self.atom()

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
        term, _ = self.expect_name(f"a term name after '{var} is'")
        return Is(var, term, negated, self.located(off))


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
    for atom in out:
        if atom.negated:
            raise ParseError("a conclusion cannot be negated ('is not')", 0)
    return out
