"""`fuzzycloth rules convert` and `fuzzycloth rules eval` (registered by fuzzycloth.cli)."""
from __future__ import annotations

import sys
from pathlib import Path

from ...errors import InputError, Location, Problem

RULE_FILE = "the rule file: .yaml, .fis (MATLAB), .fll (fuzzylite) or .fcl (IEC 61131-7), or a shipped name"


def cmd_convert(args) -> int:
    from . import ALL, render
    from ...atomic import write_text
    from ...examples import resolve
    from ..rulefile import check_rules
    out = Path(args.output)
    if out.suffix.lower() not in ALL:
        raise InputError(Problem(Location("-o"), f"'{args.output}': the converted file's name must end in "
                                                 f"{', '.join(ALL)} (the format is chosen by it)"))
    report = check_rules(resolve(args.file, "rules"))
    for w in report.warnings:
        print(w, file=sys.stderr)
    text = render(report.spec, out.suffix)      # refusals raise before anything is written
    write_text(out, text)
    s = report.spec
    print(f"wrote {out}: {len(s.inputs)} input(s), {len(s.outputs)} output(s), {len(s.rules)} rule(s) from "
          f"{s.source}")
    return 0


def cmd_eval(args) -> int:
    from .evaldata import evaluate_file, evaluate_grid
    from ...cli import _load_evaluator
    if (args.data is None) == (args.grid is None):
        raise InputError(Problem(Location("rules eval"), "give either a data file (INPUTS.csv or a fuzzylite .fld) "
                                                         "or --grid N, not both"))
    report, ev = _load_evaluator(args.file, progress=not args.quiet)
    for w in report.warnings:
        print(w, file=sys.stderr)
    out = args.output if args.output else "-"
    if args.output:
        from ...yamlsource import check_path
        check_path(args.output)
    if args.grid is not None:
        rows = evaluate_grid(report.spec, args.grid, out, evaluator=ev)
        if args.output:
            print(f"wrote {args.output}: {rows} row(s) on a grid of {args.grid} per input; "
                  f"{ev.deviation.describe()}")
        return 0
    cmp = evaluate_file(report.spec, args.data, out, evaluator=ev)
    stream = sys.stdout if args.output else sys.stderr
    if args.output:
        print(f"wrote {args.output}: {cmp.rows} row(s)", file=stream)
    print(cmp.describe(), file=stream)
    print(f"evaluator: {ev.deviation.describe()}", file=stream)
    return 0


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
                             "and write inputs and outputs as CSV (standard output without -o). The header "
                             "comment states the evaluator's deviation bound. Columns named like outputs (as "
                             "in a .fld file) are compared with ours: the largest difference per output, "
                             "relative to its range, is reported.")
    ev.add_argument("file", metavar="RULES", help=RULE_FILE)
    ev.add_argument("data", nargs="?", metavar="INPUTS", help="a CSV file or a fuzzylite .fld data file")
    ev.add_argument("--grid", type=int, metavar="N", help="evaluate on N evenly spaced points per input instead")
    ev.add_argument("-o", "--output", metavar="CSV", help="the CSV file to write (default: standard output)")
    ev.add_argument("--quiet", action="store_true", help="no progress bar while the evaluator is built")
    ev.set_defaults(func=cmd_eval)
