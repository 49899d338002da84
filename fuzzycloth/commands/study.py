"""`fuzzycloth study`, `fuzzycloth compare` and `fuzzycloth sweep`."""
from __future__ import annotations

import shlex
import sys
from pathlib import Path

from ..errors import InputError, Location, Problem


def _run(study, out, args, command: str) -> int:
    from ..study.executors import OUTPUT_ENTRIES, run_study
    from ..study.report import write_report
    from ..study.spec import check_cases
    from ..outdir import check_output_dir, claim_output_dir
    notes = []
    check_cases(study, notes)  # a bad key or value in the study: one located message before anything runs
    for note in notes:         # what the cases' scenes ignore, and why: each said once, as `run` says it
        print(note, file=sys.stderr)
    where = Location(f"-o {out}" if args.output else f"study folder {out}")
    check_output_dir(out, where, entries=OUTPUT_ENTRIES)  # an unusable folder is refused before any work

    def resumed(_msg):
        then = ("--fresh: they are forgotten and every case runs again" if getattr(args, "fresh", False)
                else "they are kept in the store and this run resumes from them")
        print(f"note: the last study into '{out}' did not finish (killed or interrupted); its finished cases: "
              f"{then}", file=sys.stderr)

    try:
        # one study at a time per folder (a second one refuses); marked in progress while it runs
        with claim_output_dir(out, where, note=resumed, entries=OUTPUT_ENTRIES):
            # a refused case refuses the study, before anything runs (the same for --set and a file)
            outcome = run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                                progress=not args.quiet, fresh=getattr(args, "fresh", False),
                                refuse_bad_cases=True)
            files = write_report(study, outcome, command=command, min_accuracy=getattr(args, "min_accuracy", None))
    except KeyboardInterrupt:
        print(f"interrupted: the finished cases are stored in {Path(out) / 'study.sqlite'}; run the same command "
              "again to resume", file=sys.stderr)
        return 130
    counts = {}
    for r in outcome.rows:
        counts[r.get("outcome", "failed")] = counts.get(r.get("outcome", "failed"), 0) + 1
    from ..errors import counted
    print(f"{study.name}: {counted(len(outcome.rows), 'case')} (" + ", ".join(f"{n} {o}" for o, n in sorted(counts.items()))
          + f"); {outcome.ran} computed, {outcome.skipped} from the store, {outcome.seconds:.1f} s"
          + (f" (of which {outcome.cost_seconds:.1f} s timing each case's steps alone)" if outcome.cost_seconds >= 0.05
             else ""))
    print(_pass_line(outcome.rows, args))
    print("  files:")
    for f in files + [Path(out) / "study.sqlite"]:
        print(f"    {f}")
    return 0


def _pass_line(rows, args) -> str:
    """How many cases pass: outcome ok and, where a reference is solved, accuracy at least --min-accuracy."""
    from ..study.ranking import accuracy_bound, pass_count
    n, least = pass_count(rows, getattr(args, "min_accuracy", None))
    return (f"  pass: {n} of {len(rows)} cases (outcome ok and, where a reference is solved, accuracy at least "
            f"{least}: {accuracy_bound(least)})")


def _command_line(argv_name: str, args) -> str:
    return "fuzzycloth " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else argv_name


def cmd_study(args) -> int:
    from ..examples import resolve
    from ..study.spec import load_study
    study = load_study(resolve(args.file, "study"), args.set or [])
    out = Path(args.output) if args.output else Path("runs") / study.name
    return _run(study, out, args, _command_line("fuzzycloth study", args))


def _scene_stem(path: str) -> str:
    return Path(path).stem


from ..methods import BASELINE_LABEL, BASELINE_LABELS, SUBSTEPS_BASELINE, SUBSTEPS_BASELINE_LABEL  # noqa: E402


def design_labels(typed: list, resolved: list) -> list:
    """The names `compare` gives its rule files (distinct files: cmd_compare refuses one given
    twice): each file's stem; files that share one (a copy of `paper.yaml` beside the shipped
    `paper`), or whose stem is the baseline's label, as the user typed them, a shipped example's
    name marked "(shipped)"; full paths for all only when even those collide."""
    from ..examples import CHECKOUT, SHIPPED
    stems = [Path(r).stem for r in resolved]
    if len(set(stems)) == len(stems) and not set(BASELINE_LABELS) & set(stems):
        return stems

    def typed_label(t, r):
        if Path(t).is_file():
            return str(t)
        where = Path(r).resolve()
        shipped = any(root in where.parents for root in (SHIPPED, CHECKOUT / "rules"))
        return f"{t} (shipped)" if shipped else str(r)

    labels = [typed_label(str(t), r) if stems.count(st) > 1 or st in BASELINE_LABELS else st
              for t, r, st in zip(typed, resolved, stems)]
    if len(set(labels)) == len(labels) and not set(BASELINE_LABELS) & set(labels):
        return labels
    return [str(Path(r).resolve()) for r in resolved]


def cmd_compare(args) -> int:
    from ..examples import resolve
    from ..scene.config import load_scene
    from ..study.spec import study_from_data
    args.scene = resolve(args.scene, "scene")
    typed = list(args.rules)
    args.rules = [resolve(r, "rules") for r in typed]
    fixed = list(args.set or [])
    base = load_scene(args.scene, fixed)  # validate the scene first (located at the file or --set)
    missing = [r for r in args.rules if not Path(r).is_file()]
    if missing:
        raise InputError(Problem(Location(missing[0]), "rule file not found"))
    from ..study.spec import check_rule_files
    from ..errors import ProblemList
    problems = ProblemList()
    check_rule_files([str(Path(r).resolve()) for r in args.rules], problems)  # refused here, not run as a failed case
    problems.raise_if_errors()
    seen = {}
    for t, r in zip(typed, args.rules):
        key = Path(r).resolve()
        if key in seen:
            raise InputError(Problem(Location(str(t)), f"the same rule file as {seen[key]!r} ({key}): give each "
                                                       "rule file once"))
        seen[key] = str(t)
    if base.method != "fuzzy":
        fixed = ["stepper.method=fuzzy"] + fixed
    variants = [{"label": label, "set": {"stepper.controller.rules": str(Path(r).resolve())}}
                for label, r in zip(design_labels(typed, args.rules), args.rules)]
    # symplectic Euler on the same cases, for scale (not ranked)
    variants.append({"label": BASELINE_LABEL, "set": {"stepper.method": "symplectic_euler", "stepper.controller": None}})
    variants.append({"label": SUBSTEPS_BASELINE_LABEL, "set": {"stepper.method": "symplectic_euler", "stepper.controller": None,
                                                               "stepper.substeps": SUBSTEPS_BASELINE}})
    data = {"format": "fuzzycloth/study", "version": 1, "name": f"compare-{_scene_stem(args.scene)}",
            "scene": str(Path(args.scene).resolve()), "set": fixed,
            "axes": [{"name": "design", "variants": variants}],
            "metrics": ["outcome", "outcome_reason", "dt", "steps", "ms_per_step", "cpu_s_per_sim_s", "max_strain",
                        "frozen_components", "saturated_share", "error_rms", "error_final", "error_max"],
            "report": {"kind": "designs", "title": f"{len(args.rules)} rule files compared on {Path(args.scene).name}"}}
    study = study_from_data(data, args.scene)
    out = Path(args.output) if args.output else Path("runs") / study.name
    return _run(study, out, args, _command_line("fuzzycloth compare", args))


def _split_axis(item: str):
    """'key=a,b,c' -> (key, ['a', 'b', 'c']) when the value has a comma outside brackets; else None."""
    key, sep, text = item.partition("=")
    if not sep:
        return None
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    return (key, parts) if len(parts) > 1 else None


def cmd_sweep(args) -> int:
    import yaml
    from ..examples import resolve
    args.scene = resolve(args.scene, "scene")
    from ..scene.config import load_scene
    from ..yamlsource import parse_value
    from ..study.spec import study_from_data
    from ..limits import excerpt
    from ..scene.config import SET_ECHO_CHARS
    from ..study.axes import override
    fixed, axes, origins = [], [], {}
    for item in args.set or []:
        ax = _split_axis(item)
        if ax is None:
            fixed.append(item)
            continue
        key, texts = ax
        values = []
        where = Location(f"--set {excerpt(item, SET_ECHO_CHARS)}")
        for t in texts:
            try:
                values.append(parse_value(t.strip()))
            except yaml.YAMLError as e:
                raise InputError(Problem(where, f"cannot read the value '{excerpt(t)}': "
                                                f"{getattr(e, 'problem', e)}")) from None
            origins[override(key, values[-1])] = where   # a refused value is located at this option
        axes.append({"key": key, "values": values})
    if not axes:
        raise InputError(Problem(Location("--set"), "a sweep needs at least one axis: a --set whose value is a "
                                                     "comma list, e.g. --set stepper.dt=0.005,0.01,0.02"))
    load_scene(args.scene, fixed)  # validate the scene and the fixed overrides first
    data = {"format": "fuzzycloth/study", "version": 1, "name": f"sweep-{_scene_stem(args.scene)}",
            "scene": str(Path(args.scene).resolve()), "set": fixed, "axes": axes,
            "report": {"kind": "table", "title": f"Sweep of {Path(args.scene).name} over "
                                                 + " × ".join(a["key"] for a in axes)}}
    study = study_from_data(data, args.scene, origins=origins)
    out = Path(args.output) if args.output else Path("runs") / study.name
    return _run(study, out, args, _command_line("fuzzycloth sweep", args))


def positive_int(text: str) -> int:
    """An option's whole number >= 1 (argparse type): anything else is one message at the option,
    exit 2 (0 is not 'all cores': leave the option out for that)."""
    import argparse
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got '{text}'")
    return n


WORKERS_HELP = "worker processes, a whole number >= 1 (default: leave it out for all cores)"


def _common(p, set_help):
    p.add_argument("-o", "--output", metavar="DIR", help="study folder: report.md, results.csv, the store "
                                                          "(default runs/NAME)")
    p.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help=set_help)
    p.add_argument("--workers", type=positive_int, metavar="N", help=WORKERS_HELP)
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on a dask.distributed scheduler, e.g. tcp://host:8786 "
                                                           "(its workers need fuzzycloth, not the study folder)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    from .run import add_min_accuracy
    add_min_accuracy(p)


def register(sub) -> None:
    s = sub.add_parser("study", help="run a study file (axes over any scene key) into report.md and results.csv",
                       description="Run a study: every case in worker processes (or on --scheduler), each stored "
                                   "as it finishes; a rerun resumes. Example: fuzzycloth study "
                                   "configs/studies/designs.yaml -o plots/studies/designs")
    s.add_argument("file", metavar="FILE", help="a study file (format: fuzzycloth/study): a path, or a shipped "
                                                "study's name (see `fuzzycloth examples`)")
    _common(s, "override an entry of every case's scene (applied last)")
    s.add_argument("--fresh", action="store_true", help="forget the stored cases and references and run all again")
    s.set_defaults(func=cmd_study)
    c = sub.add_parser("compare", help="run a scene with each of several rule files and compare them",
                       description="Example: fuzzycloth compare configs/paper_flag.yaml rules/paper.yaml rules/tri9.yaml")
    c.add_argument("scene", metavar="SCENE", help="the scene config: a path or a shipped scene's name")
    c.add_argument("rules", nargs="+", metavar="RULES",
                   help="rule files to compare: paths or shipped names (paper, tri5, ...)")
    _common(c, "override a scene entry for every case")
    c.set_defaults(func=cmd_compare)
    w = sub.add_parser("sweep", help="run a scene over the values of one or more --set axes",
                       description="A --set whose value is a comma list is an axis; a plain value is a fixed override. "
                                   "Example: fuzzycloth sweep configs/paper_flag.yaml --set stepper.dt=0.005,0.01,0.02")
    w.add_argument("scene", metavar="SCENE", help="the scene config: a path or a shipped scene's name")
    _common(w, "KEY=a,b,c sweeps KEY over a, b, c; KEY=VALUE fixes it")
    w.set_defaults(func=cmd_sweep)
