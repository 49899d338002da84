"""The `fuzzycloth` command (`fuzzycloth --help` lists its commands).

Each command family is a module of fuzzycloth.commands (listed in commands.FAMILIES); this
module builds the parser from them and runs the chosen command.

A FILE or SCENE is a path, or the name of a shipped example (`paper`, `paper_flag`); a file
of that name in the working folder wins over the example.

Bad input prints `path:line:col: message` lines on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import sys

from . import __version__
from .commands import register_all
from .commands.base import EXIT_BAD_INPUT, Help
from .errors import InputError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="fuzzycloth", formatter_class=Help,
        description="Fuzzy control on a mass-spring cloth: rule files compiled to scikit-fuzzy, a cloth "
                    "plant, and honest comparisons. A FILE or SCENE is a path or the name of a shipped "
                    "example (`fuzzycloth examples`); a file of that name in the working folder wins.",
        epilog="examples:\n  fuzzycloth examples\n  fuzzycloth run paper_flag -o runs/flag\n"
               "  fuzzycloth rules show paper\n  fuzzycloth COMMAND --help")
    p.add_argument("--version", action="version", version=f"fuzzycloth {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    register_all(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as e:
        for p in e.problems:
            print(p, file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `fuzzycloth ... | head`: the reader left; no traceback
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
