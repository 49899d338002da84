"""What every command family shares: the exit status of bad input, the help formatter that keeps
examples as written, and `command()`, which adds one (sub)command with its help and example."""
from __future__ import annotations

import argparse

EXIT_BAD_INPUT = 2


class Help(argparse.RawDescriptionHelpFormatter):
    """Keep the examples in an epilog as written."""


def command(sub, name: str, help: str, example: str, description: str | None = None):
    return sub.add_parser(name, help=help, description=description or help, epilog="example:\n" + example,
                          formatter_class=Help)
