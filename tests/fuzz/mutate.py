"""Structure-aware mutations of fuzzycloth files, for the fuzzer (tests/fuzz).

A mutation starts from a shipped file (rules/paper.yaml, configs/paper_flag.yaml, a study file
of configs/studies/, a tuning file of configs/tuning/) read as a YAML tree, changes the tree (delete, duplicate or retype a key, swap two values, a huge,
tiny or tagged number, unicode, deep nesting, a long string), writes it back as YAML, then
may change the text (aliases, tags, indentation, duplicated lines, bytes). Study and tuning
files also get hostile values at the keys they mean something at (`HOSTILE`: scene names and
paths, axis sizes, rule globs, a scheduler, budgets). Every choice is
drawn from a `Chooser`, so the same code runs under hypothesis (which can shrink a failing
input) and under a seeded `random.Random` (the long run, tests/fuzz/long_run.py).
"""
from __future__ import annotations

import copy
import random
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
SOURCES = {"rules": ROOT / "rules" / "paper.yaml", "scene": ROOT / "configs" / "paper_flag.yaml",
           "study": sorted((ROOT / "configs" / "studies").glob("*.yaml")),
           "tune": sorted((ROOT / "configs" / "tuning").glob("*.yaml"))}


class Chooser:
    """Draws from a seeded random.Random."""

    def __init__(self, rng: random.Random):
        self.rng = rng

    def int(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)

    def choice(self, seq):
        seq = list(seq)
        return seq[self.int(0, len(seq) - 1)]


class HypothesisChooser(Chooser):
    """Draws from hypothesis' `data` (st.data()), so failures shrink."""

    def __init__(self, data):
        from hypothesis import strategies as st
        self.data, self.st = data, st

    def int(self, lo: int, hi: int) -> int:
        return self.data.draw(self.st.integers(lo, hi))


WEIRD_SCALARS = [
    "1" * 400, "-" + "9" * 30, "5e-324", "1e309", "-1e308", ".nan", ".inf", "0x1F", "0o17", "1_000",
    "!!bool 0.0", "!!int abc", "!!float x", "!!str 3", "!!binary aGVsbG8=", "!!timestamp 2001-12-14",
    "!!python/object/apply:os.system ['true']", "!!set {a, b}", "~", "null", "''", "yes", "No", "0.0",
    "\"\\u0000\"", "\"\\ud800\"", "ÄÖü", "𝔘𝔫𝔦𝔠𝔬𝔡𝔢", "\u202e", "NB NB", "[]", "{}", "[[[[[]]]]]", "{a: {b: {c: 1}}}",
    "&x [1, *x]", "2001-12-14", "1:20", "-.inf", "+1", "1e-5", "1e5", "-0", "0", "1e15", "1e16",
]


def _paths(tree, prefix=()):
    out = [prefix]
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out += _paths(v, prefix + (i,))
    return out


def _get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


def _set(tree, path, value):
    if not path:
        return value
    _get(tree, path[:-1])[path[-1]] = value
    return tree


def _random_value(c: Chooser, depth: int = 0):
    kind = c.int(0, 11)
    if kind == 0:
        return c.int(-10 ** 6, 10 ** 6)
    if kind == 1:
        return c.choice([0.0, -1.5, 1e-300, 1e300, 3.25, -0.009, 1e15 + 1, 2 ** 70])
    if kind == 2:
        return c.choice(["NB", "ZE", "trimf", "fuzzy", "centroid", "", " ", "x" * c.int(1, 300), "ünï", "if a is b then c is d",
                         "fuzzycloth/rules", "fuzzycloth/scene", "../rules/paper.yaml", "/dev/zero", "/", "a" * 300])
    if kind == 3:
        return c.choice([True, False, None])
    if kind == 4 and depth < 3:
        return [_random_value(c, depth + 1) for _ in range(c.int(0, 4))]
    if kind == 5 and depth < 3:
        return {c.choice(["a", "shape", "params", "universe", "terms", "rules", "if", "then", "x"]): _random_value(c, depth + 1)
                for _ in range(c.int(0, 3))}
    if kind == 6:
        v = 1
        for _ in range(c.int(10, 120)):
            v = [v]
        return v
    if kind == 7:
        return c.choice([[-36, 36], [36, -36], [0, 0], [1, 2, 3], [-1e15, 1e15], [0, 1e-15]])
    if kind == 8:
        return c.int(0, 10 ** 7) * c.choice([1, 10, 1000])
    return c.choice(["a", 1, 2.5, [0, 0], {"k": 1}])


def mutate_tree(tree, c: Chooser):
    tree = copy.deepcopy(tree)
    for _ in range(c.int(1, 3)):
        paths = _paths(tree)
        path = c.choice(paths)
        node = _get(tree, path)
        op = c.int(0, 7)
        if op == 0 and path:                       # delete
            parent = _get(tree, path[:-1])
            if isinstance(parent, dict):
                parent.pop(path[-1])
            else:
                parent.pop(path[-1])
        elif op == 1:                              # retype / replace
            tree = _set(tree, path, _random_value(c))
        elif op == 2 and path:                     # swap with another node
            other = c.choice(paths)
            if other and not _is_prefix(path, other) and not _is_prefix(other, path):
                a, b = copy.deepcopy(_get(tree, path)), copy.deepcopy(_get(tree, other))
                tree = _set(tree, path, b)
                tree = _set(tree, other, a)
        elif op == 3 and isinstance(node, dict):   # add a key (a typo of an existing one, or new)
            keys = list(node) or ["x"]
            k = str(c.choice(keys))
            k = c.choice([k + "s", k[:-1] or "y", k.upper(), k + "_", "extra", k.replace("e", "é")])
            node[k] = _random_value(c)
        elif op == 4 and isinstance(node, list):   # duplicate / drop an item
            if node and c.int(0, 1):
                node.append(copy.deepcopy(c.choice(node)))
            elif node:
                node.pop(c.int(0, len(node) - 1))
        elif op == 5 and isinstance(node, list) and node:  # many copies (work budgets)
            item = c.choice(node)
            node.extend(copy.deepcopy(item) for _ in range(c.int(10, 300)))
        elif op == 6 and isinstance(node, (int, float)) and not isinstance(node, bool):
            tree = _set(tree, path, c.choice([node * 1e6, -node, node * 1e-6, 0, node + 0.5, 10 ** 20, int(1e9)]))
        elif op == 7 and isinstance(node, str):
            tree = _set(tree, path, c.choice([node * c.int(2, 50), node.upper(), node[::-1], node + " and",
                                             node.replace(" ", "  "), "(" * 30 + node, node + " or " + node]))
    return tree


def _is_prefix(a, b):
    return b[:len(a)] == a


def mutate_text(text: str, c: Chooser) -> str:
    lines = text.split("\n")
    for _ in range(c.int(0, 3)):
        op = c.int(0, 9)
        i = c.int(0, max(0, len(lines) - 1))
        line = lines[i] if lines else ""
        if op == 0 and ":" in line:                # a weird scalar after a key
            k = line.index(":")
            lines[i] = line[:k + 1] + " " + c.choice(WEIRD_SCALARS)
        elif op == 1:                              # duplicate a line (duplicate keys)
            lines.insert(i, line)
        elif op == 2:                              # change indentation
            lines[i] = c.choice(["", " ", "  ", "    ", "\t"]) + line.lstrip()
        elif op == 3:                              # delete a line
            if lines:
                lines.pop(i)
        elif op == 4 and ":" in line:              # an anchor here, aliases elsewhere
            k = line.index(":")
            lines[i] = line[:k + 1] + " &A" + line[k + 1:]
            j = c.int(0, len(lines) - 1)
            if ":" in lines[j] and j != i:
                kj = lines[j].index(":")
                lines[j] = lines[j][:kj + 1] + " *A"
        elif op == 5:                              # an alias bomb or self reference
            n = c.int(2, 12)
            bomb = ["lol0: &l0 [x, x, x, x, x, x, x, x, x]"]
            bomb += [f"lol{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 9) + "]" for k in range(1, n)]
            if c.int(0, 1):
                bomb = ["self: &s [*s]"] if c.int(0, 1) else ["self: &s {a: *s}"]
            lines[i:i] = bomb
        elif op == 6:                              # deep flow nesting
            n = c.int(50, 5000)
            lines.insert(i, "deep: " + "[" * n + "]" * n)
        elif op == 7:                              # byte-level change
            s = "\n".join(lines)
            if s:
                p = c.int(0, len(s) - 1)
                s = s[:p] + c.choice(["\x00", "\x1b", "\ufeff", "'", '"', "{", "[", "&", "*", "!", "%", "@", "`",
                                      "|", ">", "-", "\t", "\r", "é", "\ud7ff", ":", "#"]) + s[p + c.int(0, 1):]
            lines = s.split("\n")
        elif op == 8:                              # a long scalar
            lines.insert(i, "long: " + "x" * c.choice([200, 10_000, 200_000]))
        elif op == 9:
            lines[i] = line.replace("-", "- -", 1)
    return "\n".join(lines)


_SCENES = ["\n", "\x00", "", " ", "a" * 300, "/".join(["d"] * 1500) + ".yaml", "../paper_flag.yaml\n", "/etc/passwd",
           "/dev/zero", "/proc/self/environ", "../../../../../../etc/hostname", ".", "..", "paper_flag", "paper",
           "~/x.yaml", "../*.yaml", "../paper_flag.yaml" + "\u202e", "nosuch.yaml", "../paper_flag.fis"]
_GLOBS = ["../../rules/*.yaml", "/**/*.yaml", "../../**", "*" * 300, "", "../../rules/[", "/etc/*", "../../rules/paper.yaml",
          "../../rules/*.fis", "\x00"]
HOSTILE = {   # (key path, values): a key path starting with '*' is applied under a random axis, group or goal
    "study": [
        (("scene",), _SCENES + [["../paper_flag.yaml"] * 10_001, ["../paper_flag.yaml"] * 1000, []]),
        (("scheduler",), ["tcp://127.0.0.1:1", "tcp://[::1]:8786", "inproc://x", "", "x" * 300]),
        (("workers",), [-1, 0, 10 ** 9, 1.5, "all"]),
        (("name",), ["x" * 100_001, "../x", "a/b", "", "x" * 300, "CON"]),
        (("description",), ["x" * 100_001, "\x00", "é" * 1000]),
        (("axes",), [[{"key": "stepper.dt", "log": {"from": 1e-3, "to": 1e-1, "num": 10 ** 12}}],
                     [{"key": "stepper.dt", "linear": {"from": 0.01, "to": 0.02, "num": 10 ** 9}}],
                     [{"key": "stepper.dt", "values": [0.01] * 100_000}],
                     [{"key": "stepper.dt", "log": {"from": -1, "to": 0, "num": 3}}],
                     [{"key": "stepper.dt", "values": [0.01, 0.02]}] * 40,
                     [{"name": "design", "rules": g} for g in _GLOBS[:3]],
                     [{"zip": [{"key": "stepper.dt", "values": [0.01]}, {"key": "stepper.dt", "values": [0.01, 0.02]}]}],
                     [{"key": "x" * 300, "values": [1]}], [{"key": "", "values": [1]}], [{}]]),
        (("*", "rules"), _GLOBS),
        (("*", "values"), [[], [0.0], [1e308], ["\n"], [None], list(range(5000))]),
        (("set",), [{"stepper.dt": 0}, {"": 1}, {"a" * 300: 1}, ["stepper.dt"], ["stepper.dt=\x00"], {"stepper": None},
                    {"cloth.grid": [1000, 1000]}, {"stepper.duration": 1e9}, {"rules": "/etc/passwd"}]),
        (("metrics",), [[], ["nosuch"], ["outcome"] * 1000, "outcome"]),
        (("report",), [{"kind": "nosuch"}, {"kind": "designs", "title": "x" * 100_001}, None]),
    ],
    "tune": [
        (("rules",), _SCENES + ["../../rules/paper.yaml", "../../rules/nosuch.fis"]),
        (("training", "scene"), _SCENES + [["../paper_flag.yaml"] * 10_001]),
        (("validation", "scene"), _SCENES + [["../paper_flag.yaml"] * 10_001]),
        (("training", "axes"), [[{"key": "stepper.dt", "log": {"from": 1e-3, "to": 1e-1, "num": 10 ** 12}}],
                                [{"key": "stepper.dt", "values": [0.01] * 100_000}]]),
        (("free",), [{}, {"terms": [{"variable": "nosuch"}]}, {"scales": [{"variable": "effective_force",
                                                                           "range": [0, 1e308]}]},
                     {"terms": [{"variable": "effective_force", "terms": ["NB"] * 1000}]},
                     {"scales": [{"variable": "effective_force", "with": "effective_force", "range": [1, 2]}]}]),
        (("*", "range"), [[0, 0], [2, 1], [1e-300, 1e300], [1, "x"], [1]]),
        (("*", "points"), [0, 1, 10 ** 12, -1]),
        (("budget",), [{"trials": 0}, {"trials": 10 ** 12}, {"trials": 3, "batch": 10 ** 9}, {"trials": 3, "batch": 0}]),
        (("sampler",), [{"name": "cmaes", "seed": -1}, {"name": "tpe", "startup_trials": 10 ** 12}, {"name": "nosuch"}]),
        (("objective",), [{"metric": "nosuch"}, {"metric": "error_rms", "aggregate": "share_ok", "direction": "maximize"},
                          {"metric": "dt", "aggregate": "max_ok"}]),
        (("goals",), [[{"cases": "validation", "metric": "error_rms", "at_most": "nosuch"}],
                      [{"cases": "training", "where": {"scene": "\n"}, "outcome": "ok"}],
                      [{"cases": "training", "outcome": "ok"}] * 5000]),
        (("non_ok",), [{"penalty": float("nan")}, {"penalty": -1}, {"penalty": 1e308}]),
        (("scheduler",), ["tcp://127.0.0.1:1"]),
        (("name",), ["x" * 100_001, "../x", "a/b", ""]),
    ],
}


def _hostile(kind: str, tree, c: Chooser):
    """One of HOSTILE[kind]'s values put at its key (created if missing)."""
    if not isinstance(tree, dict):
        return tree
    path, values = c.choice(HOSTILE[kind])
    value = copy.deepcopy(c.choice(values))
    if path[0] == "*":   # under a random mapping that holds the key, or any mapping
        holders = [p for p in _paths(tree) if isinstance(_get(tree, p), dict)]
        holding = [p for p in holders if path[1] in _get(tree, p)]
        node = _get(tree, c.choice(holding or holders))
        node[path[1]] = value
        return tree
    node = tree
    for k in path[:-1]:
        if not isinstance(node.get(k), dict):
            node[k] = {}
        node = node[k]
    node[path[-1]] = value
    return tree


def mutant(kind: str, c: Chooser) -> str:
    """One mutated document of `kind` ('rules', 'scene', 'study' or 'tune')."""
    source = SOURCES[kind]
    text = (c.choice(source) if isinstance(source, list) else source).read_text(encoding="utf-8")
    hostile = kind in HOSTILE and c.int(0, 1)
    if hostile:
        tree = yaml.safe_load(text)
        for _ in range(c.int(1, 2)):
            tree = _hostile(kind, tree, c)
        if c.int(0, 1):
            tree = mutate_tree(tree, c)
        text = yaml.safe_dump(tree, sort_keys=False, allow_unicode=bool(c.int(0, 1)), width=10 ** 6)
    elif c.int(0, 3):
        tree = mutate_tree(yaml.safe_load(text), c)
        text = yaml.safe_dump(tree, sort_keys=False, allow_unicode=bool(c.int(0, 1)),
                              default_flow_style=c.choice([False, None]), width=c.choice([80, 10 ** 6]))
    if (c.int(0, 2) == 0) if hostile else c.int(0, 2):   # a hostile value is mostly left to reach the checks
        text = mutate_text(text, c)
    return text


SET_KEYS = ["stepper.dt", "stepper.method", "stepper.duration", "stepper.steps", "stepper.controller",
            "stepper.controller.rules", "cloth.grid", "cloth.grid.0", "cloth.mass", "forces.wind.force",
            "forces.wind.force.5", "pins.0.node", "pins", "probes.nodes.0", "outputs.record_every",
            "reference.method", "a.b.c", "cloth", "format", "", ".", "cloth..grid", "cloth.grid.9999999999999999",
            "cloth.grid." + "9" * 5000, "x" * 300, "stepper.controller.input"]
SET_VALUES = ["0.01", "1e308", "5e-324", "-1", "0", "null", "", "[1, 0, 0]", "[", "{a: 1}", "!!int abc",
              "!!bool 0.0", "&a [*a]", "fuzzy", "linear", "symplectic_euler", "1" * 400, "[100000, 100000]",
              "[18, 16]", "10000000", "1e9", "../rules/paper.yaml", "x" * 100_000, "\x00", "'", "a: b: c",
              "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]",
              "/dev/zero", ".nan", "ünï"]


def set_items(c: Chooser) -> list[str]:
    out = []
    for _ in range(c.int(1, 3)):
        key = c.choice(SET_KEYS)
        value = c.choice(SET_VALUES)
        sep = c.choice(["=", "=", "=", "", "==", " = "])
        out.append(f"{key}{sep}{value}")
    return out
