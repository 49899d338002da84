"""`fuzzycloth rules show | plot | explain | curve | convert | eval`: inspect, convert and
evaluate a rule file. Building this family's parser imports no fuzzy code (a scene without a
fuzzy controller never loads it); each action imports what it runs when it runs."""
from __future__ import annotations

import sys
from pathlib import Path

from .. import rule_formats
from ..figures import FORMATS as FIGURE_FORMATS
from ..errors import InputError, Location, Problem
from .base import command

RULE_FILE = f"the rule file: {rule_formats.help_list()}, or a shipped name"
PICTURES = ", ".join(f".{f}" for f in FIGURE_FORMATS[:-1]) + f" or .{FIGURE_FORMATS[-1]}"
GRID_TABLE = ("two inputs: evaluate on a bilinear grid table (built once from the exact path, 13-34 s, "
              "then cached) where its bound measured against skfuzzy is within 2e-3 of the range")


def load_evaluator(path: str, progress: bool = True, grid: bool = False, check=None):
    """The rule file's report and its evaluator (`grid`: a two-input rule base on a grid
    table, where its measured bound allows). Building one (the first time for a rule file, up
    to half a minute) shows a progress bar on stderr; a cache hit shows nothing. `check(spec)`,
    if given, runs on the checked rule file before the evaluator is built (it raises to refuse)."""
    from ..examples import resolve
    from ..fuzzy.evaluator import Evaluator
    from ..fuzzy.rulefile import check_rules
    report = check_rules(resolve(path, "rules"))
    if check is not None:
        check(report.spec)
    path = "grid" if grid and len(report.spec.inputs) == 2 else "auto"
    return report, Evaluator(report.spec, path=path, progress=progress)


def _describe_evaluator(ev) -> str:
    info = ev.build_info
    origin = "loaded from the cache" if info.get("cached") else "built now"
    if ev.path == "table":
        points = ", ".join(f"{o}: {n} points" for o, n in info.get("table_points", {}).items())
        curve = "the pointwise evaluator's" if ev.pointwise else "skfuzzy's"
        return (f"evaluator: {curve} control curve sampled into a table and interpolated ({points}; "
                + (f"{info['exact_evaluations']} exact evaluations, " if "exact_evaluations" in info else
                   f"{info.get('skfuzzy_evaluations', 0)} skfuzzy evaluations, ") + f"{info.get('bisection_rounds', 0)} "
                f"bisection rounds; {origin})")
    if ev.path == "grid":
        g = info.get("grid", {})
        return (f"evaluator: a {' x '.join(map(str, g.get('lines', [])))} grid of the exact vectorised path, "
                f"interpolated bilinearly ({g.get('exact_evaluations', 0)} exact evaluations, {g.get('rounds', 0)} "
                f"refinement rounds; {origin}; the grid {'loaded from the cache' if g.get('cached') else 'built now'})")
    if ev.pointwise:
        return f"evaluator: fuzzycloth's pointwise evaluator, memberships exact at the input ({origin})"
    text = f"evaluator: vectorised Mamdani inference on the rule file's grids ({origin})"
    if info.get("grid_refused"):
        text += f"\n  not tabulated: {info['grid_refused']}"
    return text


def system_kind_line(s) -> str:
    """What kind of system a rule file holds and what evaluates it."""
    from ..fuzzy.operators import skfuzzy_can_hold
    if skfuzzy_can_hold(s):
        return f"{s.kind}, compiled to skfuzzy"
    from ..fuzzy.operators import why_not_skfuzzy
    return f"{s.kind}, not compiled to skfuzzy ({why_not_skfuzzy(s)}): evaluated by fuzzycloth's pointwise evaluator"


def _rules_json(report, ev) -> dict:
    from dataclasses import asdict
    s = report.spec

    def var(v):
        d = {"kind": v.kind, "name": v.name, "title": v.shown, "universe": list(v.universe), "points": v.points,
             "terms": [{"label": t.label, "title": t.shown, "shape": t.shape, "params": list(t.params)}
                       | ({"hedges": list(t.hedges), "base": t.base} if t.hedges else {}) for t in v.terms]}
        if v.kind == "output":
            d.update(defuzzify=v.defuzzify, no_fire=None if v.no_fire is None or v.no_fire != v.no_fire else v.no_fire)
        else:
            d.update(out_of_range=v.out_of_range)
        return d
    return {"name": s.name, "source": s.source, "sha256": s.sha256, "description": s.description,
            "operators": {"and": s.and_op, "or": s.or_op, "implication": s.implication, "aggregation": s.aggregation},
            "kind": s.kind, "system": system_kind_line(s),
            "inputs": [var(v) for v in s.inputs], "outputs": [var(v) for v in s.outputs],
            "rules": [{"text": str(r), "weight": r.weight} for r in s.rules],
            "coverage_gaps": [{"output": g.output, "where": g.describe(), "points": g.points,
                               "intervals": {k: list(v) for k, v in g.intervals.items()}} for g in report.gaps],
            "evaluator": {"path": ev.path, "method": ev.path,   # "method": the old key, kept for readers
                          "build": dict(ev.build_info),
                          "deviation": asdict(ev.deviation), "summary": ev.deviation.describe()}}


def cmd_rules_show(args) -> int:
    report, ev = load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
    s = report.spec
    stability = None
    if getattr(args, "scene", None):
        from ..tune.stability import check_rules_on_scene
        stability = check_rules_on_scene(s.source, args.scene, args.set or [])
    elif getattr(args, "set", None):
        raise InputError(Problem(Location("--set"), "--set overrides a key of --scene's config: give --scene SCENE"))
    if args.json:
        import json
        doc = _rules_json(report, ev)
        if stability is not None:
            doc["stability"] = stability[0]
        print(json.dumps(doc, indent=2, allow_nan=False))
        return 0
    print(f"{s.name} ({s.source}, sha256 {s.sha256[:12]})")
    if s.description:
        print(f"  {s.description.strip()}")
    print(f"operators: and = {s.and_op}, or = {s.or_op}, implication = {s.implication}, aggregation = {s.aggregation}")
    for k, b in enumerate(s.blocks, 1):
        mine = [i for i, r in enumerate(s.rules, 1) if r.block == k]
        print(f"rule block {b.name} (rules {', '.join(map(str, mine))}): and = {b.and_op}, or = {b.or_op}, "
              f"implication = {b.implication}")
    print(f"system: {system_kind_line(s)}")
    for v in s.inputs + s.outputs:
        extra = ""
        if v.kind == "output":
            extra = f", defuzzify {v.defuzzify}, no_fire {v.no_fire if v.no_fire is not None else 'not set'}"
            extra += f", {v.inference} (a hybrid system's)" if v.inference else ""
            extra += f", aggregation {v.aggregation}" if v.aggregation else ""
            extra += (", lock-previous (rules eval, rows in order: the previous row's value where no rule fires; "
                      "a scene refuses it)") if v.lock_previous else ""
        else:
            extra = f", out of range: {v.out_of_range}"
        named = f" (in the file: '{v.title}')" if v.title else ""
        mamdani = v.kind == "output" and s.output_kind(v) == "mamdani"
        points = f"{v.points} points" + (" (MATLAB samples 101)" if mamdani else "")
        if v.kind == "output" and not mamdani:
            points = "its terms are functions of the inputs, not sampled"
        print(f"\n{v.kind} {v.name}{named}: universe [{v.universe[0]:g}, {v.universe[1]:g}], {points}{extra}")
        for t in v.own_terms:
            print(f"  {t.label:<8} {t.shape:<8} [{', '.join(f'{p:g}' for p in t.params)}]"
                  + (f"  (in the file: '{t.title}')" if t.title else ""))
        for t in v.terms:
            if t.hedges:
                print(f"  {t.label:<8} = {t.words} (hedged)")
    print("\nrules:")
    for i, r in enumerate(s.rules, 1):
        print(f"  {i:>3}. {r}")
    print("\ncoverage:")
    if not report.gaps:
        print("  some rule fires everywhere on the input universe(s)")
    for g in report.gaps:
        o = s.variable(g.output)
        print(f"  no rule for '{g.output}' fires where {g.describe()} ({g.points} grid point(s)); "
              f"output there = no_fire = {o.no_fire}")
    print(f"\n{_describe_evaluator(ev)}")
    print(f"  {ev.deviation.describe('the pointwise reference' if ev.pointwise else 'skfuzzy')}")
    if stability is not None:
        print(f"\nsmall-signal stability on {stability[1]}:\n  {stability[2]}")
    return 0


def _check_figure_suffix(path: str) -> None:
    """A picture's -o: a name ending in a figure format, in a folder it may be written into."""
    from ..figures import FORMATS
    from ..outdir import check_output_file
    if Path(path).suffix.lower().lstrip(".") not in FORMATS:
        raise InputError(Problem(Location("-o"), f"'{path}': the picture's name must end in "
                                 + ", ".join(f".{f}" for f in FORMATS)))
    check_output_file(path)


def cmd_rules_plot(args) -> int:
    _check_figure_suffix(args.output)
    report, ev = load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
    from ..fuzzy.plot import plot_system
    out = plot_system(report.spec, ev, args.output)
    print(f"wrote {out}")
    return 0


def _parse_inputs(items, spec) -> dict:
    values = {}
    names = spec.input_names
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise InputError(Problem(Location("--input"), f"'{item}' must be NAME=VALUE, e.g. {names[0]}=3.5"))
        if name not in names:
            from ..errors import one_of, suggest
            raise InputError(Problem(Location("--input"), f"unknown input '{name}'{suggest(name, names)}; "
                                                          f"inputs: {one_of(names)}"))
        try:
            value = float(text)
        except ValueError:
            value = None
        if value is None or value != value or value in (float("inf"), float("-inf")):
            raise InputError(Problem(Location("--input"), f"{name}={text}: the value must be a finite number"))
        values[name] = value
    missing = [n for n in names if n not in values]
    if missing:
        raise InputError(Problem(Location("--input"), f"missing value for input(s) {', '.join(missing)}; "
                                                      f"give --input NAME=VALUE for each of {', '.join(names)}"))
    return values


def cmd_rules_explain(args) -> int:
    from ..fuzzy.compile import compile_spec
    from ..fuzzy.explain import explain
    from ..examples import resolve
    from ..fuzzy.rulefile import load_rules
    spec = load_rules(resolve(args.file, "rules"))
    values = _parse_inputs(args.input or [], spec)
    for v in spec.inputs:
        lo, hi = v.universe
        if v.out_of_range == "error" and not lo <= values[v.name] <= hi:
            raise InputError(Problem(Location("--input"), f"{v.name}={values[v.name]:g} is outside its universe "
                                     f"[{lo:g}, {hi:g}] and {args.file} says out_of_range: error"))
    if args.output:
        _check_figure_suffix(args.output)
    ex = explain(compile_spec(spec), values)
    print(ex.table())
    if args.output:
        from ..fuzzy.plot import plot_explanation
        print(f"\nwrote {plot_explanation(spec, ex, args.output)}")
    return 0


def _parse_at(items, spec) -> dict:
    """--at NAME=VALUE for the inputs held fixed (beyond the first two)."""
    names = spec.input_names
    values = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or name not in names[2:]:
            held = ", ".join(names[2:]) or "none (this rule file has at most two inputs)"
            raise InputError(Problem(Location("--at"), f"'{item}': give NAME=VALUE for an input held fixed; "
                                                       f"held inputs: {held}"))
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        if v != v or v in (float("inf"), float("-inf")):
            raise InputError(Problem(Location("--at"), f"{item}: the value must be a finite number"))
        values[name] = v
    return values


def cmd_rules_curve(args) -> int:
    import numpy as np
    if args.points < 2 or args.points > 100_000:
        raise InputError(Problem(Location("--points"), f"{args.points}: give between 2 and 100000 points per input"))
    if args.output not in (None, "-"):
        from ..outdir import check_output_file
        check_output_file(args.output)
    report, ev = load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
    s = report.spec
    held = _parse_at(args.at or [], s)
    swept = s.inputs[:2]
    n = args.points if len(swept) == 1 else min(args.points, 1001)
    axes = [np.linspace(*v.universe, n) for v in swept]
    grids = np.meshgrid(*axes, indexing="ij")
    inputs = {v.name: g.ravel() for v, g in zip(swept, grids)}
    for v in s.inputs[2:]:
        inputs[v.name] = np.full(grids[0].size, held.get(v.name, 0.5 * sum(v.universe)))
    out = ev(**inputs)
    cols = [v.name for v in s.inputs] + [o.name for o in s.outputs]
    data = np.column_stack([inputs[c] for c in cols[:len(s.inputs)]] + [out[o.name] for o in s.outputs])
    lines = [",".join(cols)] + [",".join(f"{x:.10g}" for x in row) for row in data]
    text = "\n".join(lines) + "\n"
    if args.output in (None, "-"):
        sys.stdout.write(text)
        return 0
    from ..atomic import write_text
    write_text(Path(args.output), text)
    shape = f"{n} points" if len(swept) == 1 else f"a {n} x {n} grid ({n * n} rows)"
    fixed = ", ".join(f"{v.name} = {inputs[v.name][0]:g}" for v in s.inputs[2:])
    print(f"wrote {args.output}: {' x '.join(v.name for v in swept)} -> {', '.join(o.name for o in s.outputs)}, "
          f"{shape}" + (f", held {fixed}" if fixed else ""))
    return 0


def cmd_convert(args) -> int:
    from ..fuzzy.formats import ALL, render
    from ..atomic import write_text
    from ..examples import resolve
    from ..fuzzy.rulefile import check_rules
    out = Path(args.output)
    if out.suffix.lower() not in ALL:
        raise InputError(Problem(Location("-o"), f"'{args.output}': the converted file's name must end in "
                                                 f"{', '.join(ALL)} (the format is chosen by it)"))
    from ..outdir import check_output_file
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
    from ..fuzzy.formats.evaldata import check_grid, evaluate_file, evaluate_grid
    if args.clip and args.nan_outside:
        raise InputError(Problem(Location("--clip"), "give --clip or --nan-outside, not both"))
    if (args.data is None) == (args.grid is None):
        raise InputError(Problem(Location("rules eval"), "give either a data file (INPUTS.csv or a fuzzylite .fld) "
                                                         "or --grid N, not both"))
    if args.output:
        from ..outdir import check_output_file
        from ..yamlsource import check_path
        check_path(args.output)
        if args.output != "-":
            check_output_file(args.output)
    check = None if args.grid is None else (lambda spec: check_grid(spec, args.grid))
    report, ev = load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False),
                                 check=check)
    for w in report.warnings:
        print(w, file=sys.stderr)
    locked = any(o.lock_previous for o in report.spec.outputs)
    if getattr(args, "exact", False) or locked:   # the file's exact semantics (lock-previous: rows in order)
        from ..fuzzy.pointwise import ExactEvaluator
        ev = ExactEvaluator(report.spec)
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
    print(f"evaluator: {ev.deviation.describe('the pointwise reference' if ev.pointwise else 'skfuzzy')}", file=stream)
    return 0


def register(sub) -> None:
    r = command(sub, "rules", "inspect, convert and evaluate a rule file",
                "  fuzzycloth rules show paper\n  fuzzycloth rules plot rules/tri5.yaml -o tri5.png")
    rs = r.add_subparsers(dest="rules_command", required=True, metavar="ACTION")
    rule_file = "the rule file: a path, or a shipped rule file's name (paper, tri5, ...)"
    quiet = "no progress bar while the evaluator is built (the first time for a rule file)"
    show = command(rs, "show", "variables, terms, rules, coverage, evaluator deviation",
                   "  fuzzycloth rules show paper\n  fuzzycloth rules show rules/tri5.yaml --json > tri5.json")
    show.add_argument("file", metavar="FILE", help=rule_file)
    show.add_argument("--json", action="store_true", help="print it all as one JSON document instead")
    show.add_argument("--quiet", action="store_true", help=quiet)
    show.add_argument("--grid-table", action="store_true", help=GRID_TABLE)
    show.add_argument("--scene", metavar="SCENE", help="also the small-signal stability check of the rule file as "
                      "the fuzzy step of this scene (a path or a shipped scene's name): its slope at the operating "
                      "point against the scene's bound at rest and at the loaded equilibrium")
    show.add_argument("--set", action="append", metavar="KEY.PATH=VALUE",
                      help="override a key of --scene's config (e.g. --set stepper.dt=0.03)")
    show.set_defaults(func=cmd_rules_show)

    plot = command(rs, "plot", "membership functions and control curve or surface as a picture",
                   "  fuzzycloth rules plot paper -o paper.png")
    plot.add_argument("file", metavar="FILE", help=rule_file)
    plot.add_argument("-o", "--output", required=True, metavar="PNG",
                      help=f"the picture to write ({PICTURES})")
    plot.add_argument("--quiet", action="store_true", help=quiet)
    plot.set_defaults(func=cmd_rules_plot)

    ex = command(rs, "explain", "firing strengths, aggregated output set, crisp output",
                 "  fuzzycloth rules explain paper --input effective_force=12.5 -o why.png")
    ex.add_argument("file", metavar="FILE", help=rule_file)
    ex.add_argument("--input", action="append", metavar="NAME=VALUE",
                    help="the value of one input; give one --input per input of the rule file")
    ex.add_argument("-o", "--output", metavar="PNG",
                    help=f"also plot the aggregated output set ({PICTURES})")
    ex.set_defaults(func=cmd_rules_explain)

    cv = command(rs, "curve", "the control curve (one input) or control grid (two inputs) as CSV",
                 "  fuzzycloth rules curve paper -o curve.csv\n"
                 "  fuzzycloth rules curve my_two_input_rules.yaml --points 101 -o grid.csv",
                 description="The control curve as CSV: one column per input, then one per output. One "
                             "input: a row per point of its universe. Two inputs: a row per point of the "
                             "grid over both universes (first input slowest). More: the first two are "
                             "swept, the others held (at their universe's centre, or --at).")
    cv.add_argument("file", metavar="FILE", help=rule_file)
    cv.add_argument("-o", "--output", metavar="CSV", help="the CSV file to write (default: standard output)")
    cv.add_argument("--points", type=int, default=1001, metavar="N",
                    help="points per swept input, evenly spaced over its universe (default 1001; "
                         "at most 1001 per input for a grid)")
    cv.add_argument("--at", action="append", metavar="NAME=VALUE",
                    help="hold an input beyond the first two at VALUE (default: its universe's centre)")
    cv.add_argument("--quiet", action="store_true", help=quiet)
    cv.add_argument("--grid-table", action="store_true", help=GRID_TABLE)
    cv.set_defaults(func=cmd_rules_curve)
    _register_rule_files(rs)


def _suffixes(last: str) -> str:
    """The suffixes of the rule file formats one may convert between (rule_formats), for a help text."""
    names = [rule_formats.YAML[0]] + list(rule_formats.FOREIGN)
    return ", ".join(names[:-1]) + last + names[-1]


def _register_rule_files(rs) -> None:
    cv = command(rs, "convert", f"convert a rule file between {_suffixes(' and ')} (by extension)",
                 "  fuzzycloth rules convert tipper.fis -o tipper.yaml\n"
                 "  fuzzycloth rules convert paper -o paper.fis",
                 description=f"Read a rule file ({_suffixes(' or ')}; validated as `check` does) and write "
                             "it in the format the output's extension names. What the target cannot hold is "
                             "refused with its location in the source, exit 2, nothing written. The header "
                             "comments say where the file came from.")
    cv.add_argument("file", metavar="IN", help=RULE_FILE)
    cv.add_argument("-o", "--output", required=True, metavar="OUT",
                    help=f"the file to write: {_suffixes(' or ')} (written atomically)")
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
    ev.add_argument("--exact", action="store_true",
                    help="the file's exact semantics (MATLAB's and fuzzylite's): memberships at the input, no area "
                         "floor, evaluated point by point instead of by the built (faster, sampled) evaluator")
    ev.add_argument("--quiet", action="store_true", help="no progress bar while the evaluator is built")
    ev.add_argument("--grid-table", action="store_true", help=GRID_TABLE)
    ev.set_defaults(func=cmd_eval)
