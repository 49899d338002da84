"""The CLI's commands, one module per command family. Each module defines its commands'
arguments (`register(sub)`, called by fuzzycloth.cli) and imports a command's job only when
the command runs, so building the parser imports none of the numerics. A new command is its
module here and one entry in FAMILIES; nothing below this package imports it or the CLI.
"""
from __future__ import annotations

#: the command families, in the order `fuzzycloth --help` lists their commands
FAMILIES = ("check", "rules", "examples", "run", "study", "paper", "tune")


def register_all(sub) -> None:
    """Register every family's commands on the CLI's subparsers `sub`."""
    from importlib import import_module
    for name in FAMILIES:
        import_module(f"{__name__}.{name}").register(sub)
