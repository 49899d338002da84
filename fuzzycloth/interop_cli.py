"""The argparse side of `fuzzycloth rules convert` and `fuzzycloth rules eval` (issue 15).

It lives outside fuzzycloth.fuzzy so that building the CLI's parser imports no fuzzy code: a
scene without a fuzzy controller never loads it (tests/scene/test_not_declared.py). The commands
themselves are in fuzzycloth.fuzzy.formats.commands, imported when one runs."""
from __future__ import annotations

RULE_FILE = "the rule file: .yaml, .fis (MATLAB), .fll (fuzzylite) or .fcl (IEC 61131-7), or a shipped name"
GRID_TABLE = ("two inputs: evaluate on a bilinear grid table (built once from the exact path, 13-34 s, "
              "then cached) where its bound measured against skfuzzy is within 2e-3 of the range")
FOREIGN_SUFFIXES = (".fis", ".fll", ".fcl")   # = fuzzycloth.fuzzy.formats.FOREIGN (a test checks)


def is_foreign(path) -> bool:
    """Whether a rule file path names a .fis, .fll or .fcl file, without importing the readers."""
    from pathlib import Path
    return Path(str(path)).suffix.lower() in FOREIGN_SUFFIXES


def cmd_convert(args) -> int:
    from .fuzzy.formats.commands import cmd_convert as run
    return run(args)


def cmd_eval(args) -> int:
    from .fuzzy.formats.commands import cmd_eval as run
    return run(args)


def register(rs, command) -> None:
    cv = command(rs, "convert", "convert a rule file between .yaml, .fis, .fll and .fcl (by extension)",
                 "  fuzzycloth rules convert tipper.fis -o tipper.yaml\n"
                 "  fuzzycloth rules convert paper -o paper.fis",
                 description="Read a rule file in any of the four formats (validated as `check` does) and write "
                             "it in the format the output's extension names. What the target cannot hold is "
                             "refused with its location in the source, exit 2, nothing written. The header "
                             "comments say where the file came from.")
    cv.add_argument("file", metavar="IN", help=RULE_FILE)
    cv.add_argument("-o", "--output", required=True, metavar="OUT",
                    help="the file to write: .yaml, .fis, .fll or .fcl (written atomically)")
    cv.set_defaults(func=cmd_convert)

    ev = command(rs, "eval", "evaluate a rule file on rows of a CSV / fuzzylite .fld file, or on a grid",
                 "  fuzzycloth rules eval tipper.fis inputs.csv -o outputs.csv\n"
                 "  fuzzycloth rules eval tipper.fll tipper.fld          # compare with fuzzylite's outputs\n"
                 "  fuzzycloth rules eval paper --grid 101 -o grid.csv",
                 description="Evaluate the rule base on each row of a data file (a header naming the input "
                             "variables; CSV, or a fuzzylite .fld file) or on an N-point-per-input grid, streamed, "
                             "and write inputs and outputs as CSV (standard output without -o), each number "
                             "written exactly (the shortest text that reads back to the same double). The header "
                             "comment states the evaluator's deviation bound. Columns named like outputs (as "
                             "in a .fld file) are compared with ours: the largest difference per output, "
                             "relative to its range, is reported.")
    ev.add_argument("file", metavar="RULES", help=RULE_FILE)
    ev.add_argument("data", nargs="?", metavar="INPUTS", help="a CSV file or a fuzzylite .fld data file")
    ev.add_argument("--grid", type=int, metavar="N", help="evaluate on N evenly spaced points per input instead")
    ev.add_argument("--clip", action="store_true",
                    help="evaluate rows with an input outside its range at the range's end (a note counts "
                         "them); without --clip or --nan-outside such rows are refused, counted, first one named")
    ev.add_argument("--nan-outside", action="store_true",
                    help="write NaN outputs for rows with an input outside its range (a note counts them)")
    ev.add_argument("-o", "--output", metavar="CSV", help="the CSV file to write (default: standard output)")
    ev.add_argument("--quiet", action="store_true", help="no progress bar while the evaluator is built")
    ev.add_argument("--grid-table", action="store_true", help=GRID_TABLE)
    ev.set_defaults(func=cmd_eval)
