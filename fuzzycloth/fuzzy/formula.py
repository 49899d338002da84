"""fuzzylite's Function terms: a formula such as `lt(x, 0.333) * (x - 0) / (0.333 - 0) + eq(x, 0.333)`,
read into a small tree of whitelisted operations and evaluated with numpy.

The text is never evaluated: `ast.parse(mode="eval")` only splits it into a syntax tree, and
`parse` accepts from that tree numbers, the variable names it is given, `+ - * / %`, powers
(`^` and `**`, fuzzylite's right-associative power), unary minus and plus, `and` / `or`, and
calls of fuzzylite's function list (`FUNCTIONS`, each with its arity) with plain arguments;
anything else (attributes, subscripts, keywords, lambdas, strings, other names) is refused
with the column of the offending piece. Length and nesting are bounded (limits.FORMULA_CHARS,
limits.FORMULA_NODES, limits.FORMULA_DEPTH). `evaluate` walks the tree iteratively.
"""
from __future__ import annotations

import ast
import functools
import re
from dataclasses import dataclass

import numpy as np

from .. import limits


def _eq(a, b):
    return np.isclose(a, b, rtol=0, atol=0, equal_nan=True).astype(float)


# fuzzylite's functions (pyfuzzylite's FunctionFactory), name: (arity, numpy function); comparisons
# give 1.0 or 0.0 (fuzzylite's booleans in arithmetic); min/max of two values
FUNCTIONS: dict = {
    "gt": (2, lambda a, b: np.greater(a, b).astype(float)), "ge": (2, lambda a, b: (np.greater_equal(a, b)
                                                                                   | (_eq(a, b) > 0)).astype(float)),
    "eq": (2, _eq), "neq": (2, lambda a, b: 1.0 - _eq(a, b)),
    "le": (2, lambda a, b: (np.less_equal(a, b) | (_eq(a, b) > 0)).astype(float)),
    "lt": (2, lambda a, b: np.less(a, b).astype(float)),
    "min": (2, np.minimum), "max": (2, np.maximum), "pow": (2, np.float_power), "atan2": (2, np.arctan2),
    "fmod": (2, np.fmod),
    "acos": (1, np.arccos), "asin": (1, np.arcsin), "atan": (1, np.arctan), "ceil": (1, np.ceil),
    "cos": (1, np.cos), "cosh": (1, np.cosh), "exp": (1, np.exp), "abs": (1, np.fabs), "fabs": (1, np.fabs),
    "floor": (1, np.floor), "log": (1, np.log), "log10": (1, np.log10), "round": (1, np.round),
    "sin": (1, np.sin), "sinh": (1, np.sinh), "sqrt": (1, np.sqrt), "tan": (1, np.tan), "tanh": (1, np.tanh),
    "log1p": (1, np.log1p), "acosh": (1, np.arccosh), "asinh": (1, np.arcsinh), "atanh": (1, np.arctanh),
    "pi": (0, lambda: np.float64(np.pi)),
}
_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.true_divide,
           ast.Mod: np.remainder, ast.Pow: np.float_power}
_UNARY = {ast.USub: np.negative, ast.UAdd: np.positive, ast.Invert: np.negative}   # fuzzylite's ~ negates
_BOOL = {ast.And: np.logical_and, ast.Or: np.logical_or}
_CHARS = re.compile(r"[A-Za-z0-9_.\s+\-*/%^(),~]*")


class FormulaError(ValueError):
    def __init__(self, message: str, offset: int = 0):
        super().__init__(message)
        self.message, self.offset = message, offset


@dataclass(frozen=True)
class Formula:
    """A parsed formula: its text and its tree of ('num', v) | ('var', name) | ('call', f, args)."""
    text: str
    tree: tuple
    names: frozenset       # the variables it reads

    def evaluate(self, values: dict) -> np.ndarray:
        """The formula at the given variables (arrays broadcast together); iterative."""
        with np.errstate(all="ignore"):
            stack, out = [(self.tree, False)], []
            while stack:
                node, done = stack.pop()
                if node[0] == "num":
                    out.append(np.float64(node[1]))
                elif node[0] == "var":
                    out.append(np.asarray(values[node[1]], dtype=float))
                elif not done:
                    stack.append((node, True))
                    stack.extend((a, False) for a in reversed(node[2]))
                else:
                    k = len(node[2])
                    args = out[len(out) - k:] if k else []
                    del out[len(out) - k:]
                    out.append(np.asarray(node[1](*args), dtype=float))
            return out[0]


@functools.lru_cache(maxsize=256)
def compiled(text: str, names: tuple) -> Formula:
    """`parse`, cached (a term's formula is parsed once, when its file is read, then reused)."""
    return parse(text, names)


def parse(text: str, names) -> Formula:
    """The formula `text` over the variables `names`, or FormulaError (with the 0-based offset
    of the offending piece) for anything outside the whitelist."""
    if len(text) > limits.FORMULA_CHARS.value:
        raise FormulaError(limits.FORMULA_CHARS.exceeded("the formula", len(text)))
    m = _CHARS.fullmatch(text)
    if m is None:
        bad = next(i for i, ch in enumerate(text) if not _CHARS.fullmatch(ch))
        raise FormulaError(f"unexpected character '{text[bad]}'; a formula has numbers, names, + - * / % ^, "
                           "parentheses and commas", bad)
    if not text.strip():
        raise FormulaError("empty formula")
    source = text.replace("^", "**")            # fuzzylite's power; '^' has no other meaning there
    try:
        root = ast.parse(source, mode="eval")
    except (SyntaxError, RecursionError, MemoryError) as e:
        offset = min(len(text), max(0, (getattr(e, "offset", None) or 1) - 1))
        raise FormulaError(f"not a formula ({getattr(e, 'msg', None) or type(e).__name__})", offset) from None
    allowed = set(names)
    used: set = set()
    count = 0
    # an explicit stack (no recursion): (ast node, depth, parent slot)
    built: dict = {}
    stack = [(root.body, 1, False)]
    while stack:
        node, depth, done = stack.pop()
        count += 1 if not done else 0
        if count > limits.FORMULA_NODES.value:
            raise FormulaError(limits.FORMULA_NODES.exceeded("the formula", count))
        if depth > limits.FORMULA_DEPTH.value:
            raise FormulaError(limits.FORMULA_DEPTH.exceeded("the nesting of the formula", depth), _col(node))
        kids = _children(node, allowed)
        if not done and kids:
            stack.append((node, depth, True))
            stack.extend((k, depth + 1, False) for k in kids)
            continue
        built[id(node)] = _build(node, [built[id(k)] for k in kids], used, allowed)
    return Formula(text, built[id(root.body)], frozenset(used))


def _col(node) -> int:
    return max(0, getattr(node, "col_offset", 0))


def _children(node, allowed: set) -> list:
    """The operands of a whitelisted node (FormulaError for any other node)."""
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise FormulaError("a formula's constants are numbers", _col(node))
        return []
    if isinstance(node, ast.Name):
        if node.id not in allowed and node.id != "pi":
            raise FormulaError(f"unknown name '{limits.excerpt(node.id)}'; a formula names "
                               + (f"{', '.join(sorted(allowed))} and " if allowed else "")
                               + "fuzzylite's functions", _col(node))
        return []
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return [node.left, node.right]
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return [node.operand]
    if isinstance(node, ast.BoolOp) and type(node.op) in _BOOL:
        return list(node.values)
    if isinstance(node, ast.Call):
        f = node.func
        if not isinstance(f, ast.Name) or f.id not in FUNCTIONS:
            what = f.id if isinstance(f, ast.Name) else "this"
            raise FormulaError(f"'{limits.excerpt(what)}' is not one of fuzzylite's functions "
                               f"({', '.join(sorted(FUNCTIONS))})", _col(node))
        if node.keywords:
            raise FormulaError("a function takes plain arguments (no name=value)", _col(node))
        arity = FUNCTIONS[f.id][0]
        if len(node.args) != arity:
            raise FormulaError(f"{f.id} takes {arity} argument{'s' if arity != 1 else ''}, got {len(node.args)}",
                               _col(node))
        return list(node.args)
    raise FormulaError(f"'{type(node).__name__}' is not allowed in a formula; it has numbers, names, "
                       "+ - * / % ^, and, or, and fuzzylite's functions", _col(node))


def _build(node, kids: list, used: set, allowed: set) -> tuple:
    if isinstance(node, ast.Constant):
        return ("num", float(node.value))
    if isinstance(node, ast.Name):
        if node.id not in allowed:                 # fuzzylite's pi, written without ()
            return ("num", float(np.pi))
        used.add(node.id)
        return ("var", node.id)
    if isinstance(node, ast.BinOp):
        return ("call", _BINARY[type(node.op)], tuple(kids))
    if isinstance(node, ast.UnaryOp):
        return ("call", _UNARY[type(node.op)], tuple(kids))
    if isinstance(node, ast.BoolOp):
        f = _BOOL[type(node.op)]
        acc = kids[0]
        for k in kids[1:]:
            acc = ("call", lambda a, b, _f=f: _f(a, b).astype(float), (acc, k))
        return acc
    return ("call", FUNCTIONS[node.func.id][1], tuple(kids))
