"""The README's lists that are written from the registries, so that adding to a registry is not
also an edit of the README by hand.

Each such list sits between ``<!-- NAME: ... -->`` and ``<!-- /NAME -->`` in README.md and is
`BLOCKS[NAME]()`. ``python -m fuzzycloth.docs [README.md]`` rewrites them in place;
``--check`` exits 1 naming each that differs (tests/study/test_registries.py checks the same).
"""
from __future__ import annotations

import re
import sys
from pathlib import Path


def shapes() -> str:
    """The membership shapes (fuzzy.membership.SHAPES), each with its parameters, what it is, and
    its names in a MATLAB .fis file and in fuzzylite's .fll and FCL."""
    from .fuzzy.membership import SHAPES
    lines = ["Shapes and their parameters (with their names in MATLAB's `.fis` and fuzzylite's `.fll` and FCL, "
             "where those formats hold them):"]
    for s in SHAPES.values():
        names = ([f"`.fis` {s.matlab[0]}"] if s.matlab else []) + ([f"fuzzylite {s.fuzzylite[0]}"] if s.fuzzylite else [])
        lines.append(f"- `{s.name} [{' '.join(s.params)}]`: {s.doc}" + (f" ({', '.join(names)})" if names else ""))
    return "\n".join(lines)


def commands() -> str:
    """Every command and subcommand of the CLI (fuzzycloth.commands' families, in `--help` order),
    each with its one-line help."""
    import argparse

    from .cli import build_parser

    def walk(parser, path):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                helps = {a.dest: a.help for a in action._choices_actions}
                for name, sub in action.choices.items():
                    yield path + (name,), helps.get(name, "")
                    yield from walk(sub, path + (name,))
    return "\n".join(f"- `fuzzycloth {' '.join(path)}`: {text}" for path, text in walk(build_parser(), ()))


BLOCKS = {"shapes": shapes, "commands": commands}


def _pattern(name: str):
    return re.compile(rf"(<!-- {name}: [^\n]*-->\n)(.*?)(\n<!-- /{name} -->)", re.S)


def render(text: str) -> str:
    """`text` with every block written from its registry (a block that is not there is left out)."""
    for name, make in BLOCKS.items():
        text = _pattern(name).sub(lambda m, make=make: m.group(1) + make() + m.group(3), text)
    return text


def stale(text: str) -> list[str]:
    """The blocks of `text` that differ from their registries, and those missing."""
    out = []
    for name, make in BLOCKS.items():
        m = _pattern(name).search(text)
        if m is None:
            out.append(f"{name} (no <!-- {name}: ... --> block)")
        elif m.group(2) != make():
            out.append(name)
    return out


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    check = "--check" in args
    args = [a for a in args if a != "--check"]
    path = Path(args[0] if args else "README.md")
    text = path.read_text(encoding="utf-8")
    if check:
        bad = stale(text)
        for name in bad:
            print(f"{path}: the {name} list is not its registry's; run python -m fuzzycloth.docs {path}", file=sys.stderr)
        return 1 if bad else 0
    new = render(text)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
