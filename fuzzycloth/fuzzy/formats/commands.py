"""`fuzzycloth rules convert` and `fuzzycloth rules eval` (registered by fuzzycloth.cli)."""
from __future__ import annotations

import sys
from pathlib import Path

from ...errors import InputError, Location, Problem



def cmd_convert(args) -> int:
    from . import ALL, render
    from ...atomic import write_text
    from ...examples import resolve
    from ..rulefile import check_rules
    out = Path(args.output)
    if out.suffix.lower() not in ALL:
        raise InputError(Problem(Location("-o"), f"'{args.output}': the converted file's name must end in "
                                                 f"{', '.join(ALL)} (the format is chosen by it)"))
    from ...outdir import check_output_file
    check_output_file(out)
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
    from .evaldata import check_grid, evaluate_file, evaluate_grid
    from ...cli import _load_evaluator
    if args.clip and args.nan_outside:
        raise InputError(Problem(Location("--clip"), "give --clip or --nan-outside, not both"))
    if (args.data is None) == (args.grid is None):
        raise InputError(Problem(Location("rules eval"), "give either a data file (INPUTS.csv or a fuzzylite .fld) "
                                                         "or --grid N, not both"))
    if args.output:
        from ...outdir import check_output_file
        from ...yamlsource import check_path
        check_path(args.output)
        if args.output != "-":
            check_output_file(args.output)
    check = None if args.grid is None else (lambda spec: check_grid(spec, args.grid))
    report, ev = _load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False),
                                 check=check)
    for w in report.warnings:
        print(w, file=sys.stderr)
    out = args.output if args.output else "-"
    if args.grid is not None:
        rows = evaluate_grid(report.spec, args.grid, out, evaluator=ev)
        if args.output:
            print(f"wrote {args.output}: {rows} row(s) on a grid of {args.grid} per input; "
                  f"{ev.deviation.describe()}")
        return 0
    outside = "clip" if args.clip else "nan" if args.nan_outside else "refuse"
    cmp = evaluate_file(report.spec, args.data, out, evaluator=ev, outside=outside)
    stream = sys.stdout if args.output else sys.stderr
    if cmp.outside:
        done = ("evaluated at the range's end (--clip)" if outside == "clip"
                else "written with NaN outputs (--nan-outside)")
        print(f"note: {args.data}: {cmp.outside_text()}; {done}", file=sys.stderr)
    if args.output:
        print(f"wrote {args.output}: {cmp.rows} row(s)", file=stream)
    print(cmp.describe(), file=stream)
    print(f"evaluator: {ev.deviation.describe()}", file=stream)
    return 0
