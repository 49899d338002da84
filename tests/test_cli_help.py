"""Every argument of every command has help text, every command's help has an example, and
--version answers; checked by walking the real parser and through the real CLI."""
import argparse
import subprocess
import sys

from fuzzycloth import __version__
from fuzzycloth.cli import build_parser


def cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True)


def _commands(parser, path=()):
    """(path, parser) for every parser and subparser."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, path + (name,))


def test_every_argument_has_help_text():
    missing = []
    for path, parser in _commands(build_parser()):
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            if not (action.help or "").strip() or action.help == argparse.SUPPRESS:
                missing.append(f"fuzzycloth {' '.join(path)}: {action.option_strings or action.dest}")
    assert not missing, "arguments without help text:\n" + "\n".join(missing)


def test_every_command_help_shows_an_example():
    walked = list(_commands(build_parser()))
    assert len(walked) >= 9     # fuzzycloth, check, rules (show, plot, explain, curve), examples (copy), run, paper
    for path, parser in walked:
        text = " ".join(parser.format_help().split())   # argparse may wrap a description's example
        command = f"fuzzycloth {' '.join(path)}".strip()
        # an example (epilog or description) that is a command line of this very command
        after = text.lower().split("example", 1)
        assert len(after) == 2 and f"{command} " in after[1], f"{command} --help shows no example of it"


def test_help_through_the_cli_lists_examples_and_arguments():
    r = cli("run", "--help")
    assert r.returncode == 0
    assert "example:\n  fuzzycloth run paper_flag" in r.stdout
    assert "shipped scene" in r.stdout            # the positional SCENE is described
    r = cli("rules", "curve", "--help")
    assert r.returncode == 0 and "--points N" in r.stdout and "fuzzycloth rules curve paper" in r.stdout


def test_version():
    r = cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"fuzzycloth {__version__}"
