"""`fuzzycloth run SCENE`: run one scene config and write its outputs."""
from __future__ import annotations

import sys
from pathlib import Path

EXIT_NOT_OK = 1     # --strict: the run finished but its outcome is not ok (2 is bad input)


def cmd_run(args) -> int:
    from ..examples import resolve
    from ..scene.config import load_scene
    scene = load_scene(resolve(args.config, "scene"), args.set or [])  # validate before importing the numerics
    for note in scene.notes:  # what the scene ignores, and why
        print(note, file=sys.stderr)
    from ..scene.run import format_summary, run_scene
    out = Path(args.output) if args.output else Path("runs") / scene.name
    # the output folder is checked before any work, created only now,
    # locked against a second run and marked while this one writes
    from ..errors import Location
    from ..outdir import check_output_dir, claim_output_dir
    where = Location(f"-o {out}" if args.output else f"output folder {out}")
    check_output_dir(out, where)
    with claim_output_dir(out, where):
        s = run_scene(scene, out, progress=not args.quiet, animate=args.animate)
    print(format_summary(s))
    if args.strict:
        from ..scene.outcome import passes
        ok, why = passes(s, args.min_accuracy)
        if not ok:
            print(f"--strict: {why}", file=sys.stderr)
            return EXIT_NOT_OK
    return 0


def not_ok_outcomes() -> list:
    """The outcomes `--strict` rejects, read from the code's own list (scene/record.py, which
    imports no numpy: the parser is built from it), so the help cannot leave one out."""
    from ..scene.record import RUN_OUTCOMES
    return [n for n in RUN_OUTCOMES if n != "ok"]


def add_min_accuracy(parser) -> None:
    """The --min-accuracy option of run, study, compare and sweep (one text, one default)."""
    from ..scene.record import ACCURACY_BOUNDS, ACCURACY_NAMES, DEFAULT_MIN_ACCURACY   # no numpy: the parser is built from it
    bounds = ", ".join(f"{c.value} <= {100 * b:g} %%" for b, c in ACCURACY_BOUNDS)   # %% : argparse formats help
    parser.add_argument("--min-accuracy", choices=ACCURACY_NAMES, default=DEFAULT_MIN_ACCURACY, metavar="CLASS",
                        help=f"the least accuracy class a run with a solved reference passes with (rms error "
                             f"relative to the reference's own motion: {bounds}, else wrong; one of "
                             f"{', '.join(ACCURACY_NAMES)}; default {DEFAULT_MIN_ACCURACY})")


def _or_list(names) -> str:
    names = list(names)
    return ", ".join(names[:-1]) + f" or {names[-1]}" if len(names) > 1 else "".join(names)


def register(sub) -> None:
    import argparse
    fmt = argparse.RawDescriptionHelpFormatter
    r = sub.add_parser("run", help="run a scene config and write its outputs", formatter_class=fmt,
                       description="Run a scene config and write its outputs (summary.json, probes.csv, plots).",
                       epilog="example:\n  fuzzycloth run paper_flag -o runs/flag --set stepper.dt=0.005\n"
                              "  fuzzycloth run configs/paper_flag.yaml --set stepper.dt=0.005 --animate")
    r.add_argument("config", metavar="SCENE",
                   help="the scene config: a path, or a shipped scene's name (paper_flag; see `fuzzycloth examples`)")
    r.add_argument("-o", "--output", metavar="DIR", help="output folder (default runs/SCENE_NAME)")
    r.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                   help="override a config entry, read as YAML (repeatable; KEY.PATH=null removes one)")
    r.add_argument("--animate", action="store_true", help="also write a GIF of the cloth")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--strict", action="store_true",
                   help=f"exit 1 unless the outcome is ok (not {_or_list(not_ok_outcomes())}) and, where a "
                        "reference is solved, the accuracy is at least --min-accuracy")
    add_min_accuracy(r)
    r.set_defaults(func=cmd_run)
