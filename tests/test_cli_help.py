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


# -- help and README say what the code does ------------------------------------
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _flat(text):
    return " ".join(text.split())


def test_run_help_lists_every_outcome_strict_rejects_from_the_codes_list():
    from fuzzycloth.scene import outcome as O
    from fuzzycloth.scene.record import PRECEDENCE, Outcome
    # the list is the one `verdict` draws from: every outcome it can give is in it
    given = {O.verdict({"step": 1, "time": 0.01, "reason": "x"}, [], [])[0], O.verdict(None, [], [])[0]}
    given |= {O.verdict(None, [(o, "why")], [])[0] for o in PRECEDENCE}
    assert given == set(O.OUTCOMES) == {o.value for o in Outcome} - {"failed"}
    r = cli("run", "--help")
    assert r.returncode == 0
    strict = _flat(r.stdout).split("--strict exit 1 unless", 1)[1]   # the option's help, not the usage line
    rejected = [o for o in O.OUTCOMES if o != "ok"]
    assert "wrong_speed" in rejected and "unstable" in rejected
    for o in rejected:
        assert o in strict.split(")")[0], (o, strict[:200])


def test_a_run_without_a_rule_base_prints_no_rule_base_thresholds(tmp_path):
    common = ("--quiet", "--set", "stepper.duration=0.05", "--set", "outputs.plots=[]", "--set",
              "outputs.cloth_times=null", "--set", "reference.method=none")
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", "paper_flag", "-o", tmp_path / "s", *common,
                        "--set", "stepper.method=symplectic_euler", "--set", "stepper.controller=null"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    line = next(l for l in r.stdout.splitlines() if l.strip().startswith("thresholds"))
    assert "frozen >= 5 %" in line
    assert "no rule fires" not in line and "saturated" not in line and "speed outside" not in line, line
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "run", "paper_flag", "-o", tmp_path / "f", *common],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    line = next(l for l in r.stdout.splitlines() if l.strip().startswith("thresholds"))
    assert "no rule fires" in line and "saturated >= 10 %" in line and "speed outside" in line, line


def test_the_readme_says_at_which_times_a_run_is_compared():
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.reference import comparison_times
    tiny = ROOT / "tests" / "study" / "data" / "tiny.yaml"
    short = load_scene(str(tiny), ["stepper.dt=0.01", "stepper.duration=19.99"])
    long = load_scene(str(tiny), ["stepper.dt=0.01", "stepper.duration=20"])
    assert short.steps == 1999 and len(comparison_times(short)) == 2000            # every step time, t = 0 too
    assert long.steps == 2000 and len(comparison_times(long)) == 2000              # 2,000 of its 2,001 times
    readme = _flat((ROOT / "README.md").read_text())
    assert "every step time, t = 0 included, of a run of up to 1,999 steps" in readme
    assert "a 2,000-step run is compared at 2,000 of its 2,001 times" in readme


def _readme_commands():
    text = (ROOT / "README.md").read_text()
    block = text.split("## Commands", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    listed = text.split("<!-- commands:", 1)[1].split("<!-- /commands -->", 1)[0]   # the list fuzzycloth.docs writes
    named = [l.split("`")[1] for l in listed.splitlines() if l.startswith("- `fuzzycloth ")]
    return named + [l.split("#", 1)[0].strip() for l in block.strip().splitlines() if l.startswith("fuzzycloth")]


def test_the_readme_command_list_names_every_command_and_only_options_that_exist():
    walked = {path: parser for path, parser in _commands(build_parser())}
    lines = _readme_commands()
    words = {tuple(w for w in l.split()[1:] if re.fullmatch(r"[a-z]+", w))[:2] for l in lines}
    for path in walked:
        if len(path) == 1:
            assert any(w[:1] == path for w in words), f"fuzzycloth {path[0]} is not in the README's command list"
        if len(path) == 2 and path[0] == "rules":
            assert path in words, f"fuzzycloth {' '.join(path)} is not in the README's command list"
    for line in lines:
        for part in line.split(";"):
            tokens = part.split()
            if len(tokens) < 2 or tokens[0] != "fuzzycloth" or tokens[1].isupper():   # `fuzzycloth COMMAND --help`
                continue
            path = tuple(tokens[1:3]) if tuple(tokens[1:3]) in walked else tuple(tokens[1:2])
            if path not in walked:
                assert tokens[1].startswith("-"), f"README names an unknown command: {part}"
                path = ()
            options = {s for a in walked[path]._actions for s in a.option_strings}
            for opt in re.findall(r"(?<![\w-])(--?[a-zA-Z][\w-]*)", part):
                assert opt in options, f"README: `{part.strip()}` uses {opt}, which `fuzzycloth {' '.join(path)}` lacks"
