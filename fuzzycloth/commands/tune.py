"""`fuzzycloth tune FILE [-o DIR] [--trials N] [--workers N] [--scheduler ADDRESS]`."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import Location


def cmd_tune(args) -> int:
    from ..outdir import check_output_dir, claim_output_dir
    from ..tune.report import write_report
    from ..tune.run import OUTPUT_ENTRIES, run_tuning
    from ..tune.spec import load_tuning
    from ..examples import resolve
    tuning = load_tuning(resolve(args.file, "tuning"))
    out = Path(args.output) if args.output else Path("runs") / f"tune-{tuning.name}"
    where = Location(f"-o {out}" if args.output else f"tuning folder {out}")
    check_output_dir(out, where, entries=OUTPUT_ENTRIES)

    def resumed(_msg):
        print(f"note: the last tuning into '{out}' did not finish (killed or interrupted); its finished trials are "
              "kept in tune.sqlite and this run continues from them", file=sys.stderr)

    try:
        with claim_output_dir(out, where, note=resumed, entries=OUTPUT_ENTRIES):
            result = run_tuning(tuning, out, trials=args.trials, workers=args.workers, scheduler=args.scheduler,
                                progress=not args.quiet)
            files, summary = write_report(tuning, result)
    except KeyboardInterrupt:
        print(f"interrupted: the finished trials are stored in {out / 'tune.sqlite'}; run the same command again "
              "to continue", file=sys.stderr)
        return 130
    print(summary)
    print("  files:")
    for f in files:
        print(f"    {f}")
    return 0


def register(sub) -> None:
    from .study import WORKERS_HELP, positive_int
    t = sub.add_parser("tune", help="tune a rule file's terms, scales or consequents on a study's cases (Optuna)",
                       description="Search membership designs: each trial's rule file is validated like a user's, "
                                   "its cases run on the study engine and are stored; the search lives in "
                                   "DIR/tune.sqlite, so a stopped tuning continues where it stopped (open it with "
                                   "optuna-dashboard). Example: fuzzycloth tune configs/tuning/sanity.yaml "
                                   "-o plots/tuning/sanity")
    t.add_argument("file", metavar="FILE", help="a tuning file (format: fuzzycloth/tune)")
    t.add_argument("-o", "--output", metavar="DIR", help="tuning folder: tune.sqlite, study.sqlite, trials/, best.yaml, "
                                                         "report.md (default runs/tune-NAME)")
    t.add_argument("--trials", type=positive_int, metavar="N", help="finished trials to reach (default: the file's budget)")
    t.add_argument("--workers", type=positive_int, metavar="N", help=WORKERS_HELP)
    t.add_argument("--scheduler", metavar="ADDRESS", help="run the cases on a dask.distributed scheduler, e.g. "
                                                           "tcp://host:8786")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=cmd_tune)
