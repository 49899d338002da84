"""The `fuzzycloth` command.

    fuzzycloth check FILE...                     validate rule files and scene configs
    fuzzycloth rules show FILE                   variables, terms, rules, coverage, evaluator deviation
    fuzzycloth rules plot FILE -o PNG            membership functions and control surface
    fuzzycloth rules explain FILE --input N=V    rule firing strengths, output set, crisp value
    fuzzycloth rules curve FILE -o CSV           the control curve (one input) or grid (two) as CSV
    fuzzycloth rules convert IN -o OUT           between .yaml, .fis, .fll and .fcl (by extension)
    fuzzycloth rules eval RULES (DATA | --grid N) outputs on a CSV / .fld data set or a grid
    fuzzycloth examples [copy NAME... --to DIR]  the shipped scenes, studies and rule files
    fuzzycloth run SCENE, fuzzycloth paper       (fuzzycloth/scene/commands.py)

A FILE or SCENE is a path, or the name of a shipped example (`paper`, `paper_flag`); a file
of that name in the working folder wins over the example.

Bad input prints `path:line:col: message` lines on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from . import __version__
from .errors import InputError, Location, Problem
from .interop_cli import GRID_TABLE   # the --grid-table help, shared with `rules eval` (imports nothing more)

EXIT_BAD_INPUT = 2


def _document_kind(path: str):
    from .interop_cli import is_foreign
    if is_foreign(path):   # interop (#15): the readers are imported only for such a file
        from .fuzzy.formats import check_document, load_document as load_foreign
        return load_foreign(path), lambda doc: _check_rules_doc(doc, check_document)
    from .yamlsource import load_document
    doc = load_document(path)
    fmt = doc.data.get("format") if isinstance(doc.data, dict) else None
    kinds = _checkers()
    # --- harden (issue 9): a list or mapping as the format name, a long one quoted short
    from .limits import excerpt
    from .schema import document_format
    fmt = document_format(doc)
    # --- end harden
    if fmt not in kinds:
        loc = doc.at(("format",)) if isinstance(doc.data, dict) and "format" in doc.data else doc.at(())
        from .errors import one_of, suggest
        got = f"unknown document format '{excerpt(fmt)}'{suggest(str(fmt)[:200], kinds)}" if fmt is not None else "no 'format' key"
        raise InputError(Problem(loc, f"{got}; "
                                      f"a fuzzycloth file starts with 'format:' one of {one_of(kinds)}"))
    return doc, kinds[fmt]


def _checkers():
    from .scene.config import check_scene_document
    return {"fuzzycloth/rules": _check_rules_doc, "fuzzycloth/scene": check_scene_document,
            "fuzzycloth/study": _check_study_doc, "fuzzycloth/tune": _check_tuning_doc}


def _check_tuning_doc(doc):
    from .tune.spec import load_tuning
    t = load_tuning(doc.path, doc=doc)
    free = len(t.free_terms) + len(t.free_scales)
    val = f", {len(t.validation.cases)} validation case(s)" if t.validation is not None else ""
    return (f"tuning: {free} free group(s) on {Path(t.rules).name}, {len(t.training.cases)} training case(s){val}, "
            f"{t.trials} trial(s)"), []


def _check_study_doc(doc):
    from .schema import check_form
    from .study.spec import check_cases, study_from_document
    form = check_form(doc, "study-1")
    if form:
        raise InputError(form)
    study = study_from_document(doc, ())
    check_cases(study)
    scenes = len({c.scene for c in study.cases})
    return f"study: {len(study.cases)} case(s) over {len(study.axis_names)} axis/axes, {scenes} base scene(s)", []


def _check_rules_doc(doc, check=None):
    from .fuzzy.rulefile import check_rules_document
    report = (check or check_rules_document)(doc)
    s = report.spec
    gaps = f", {len(report.gaps)} no-fire region(s) covered by no_fire" if report.gaps else ""
    summary = f"rules: {len(s.inputs)} input(s), {len(s.outputs)} output(s), {len(s.rules)} rule(s){gaps}"
    return summary, report.warnings


def cmd_check(args) -> int:
    status = 0
    from .examples import resolve
    for path in args.files:
        try:
            found = resolve(path)
            doc, checker = _document_kind(found)
            summary, warnings = checker(doc)
        except InputError as e:
            for p in e.problems:
                print(p, file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        for w in warnings:
            print(w, file=sys.stderr)
        shown = path if found == path else f"{path} ({found})"
        print(f"{shown}: ok ({summary})")
    return status


def _load_evaluator(path: str, progress: bool = True, grid: bool = False, check=None):
    """The rule file's report and its evaluator (`grid`: a two-input rule base on a grid
    table, where its measured bound allows). Building one (the first time for a rule file, up
    to half a minute) shows a progress bar on stderr; a cache hit shows nothing. `check(spec)`,
    if given, runs on the checked rule file before the evaluator is built (it raises to refuse)."""
    from .examples import resolve
    from .fuzzy.evaluator import Evaluator
    from .fuzzy.rulefile import check_rules
    report = check_rules(resolve(path, "rules"))
    if check is not None:
        check(report.spec)
    method = "grid" if grid and len(report.spec.inputs) == 2 else "auto"
    return report, Evaluator(report.spec, method=method, progress=progress)


def _describe_evaluator(ev) -> str:
    info = ev.build_info
    origin = "loaded from the cache" if info.get("cached") else "built now"
    if ev.method == "table":
        points = ", ".join(f"{o}: {n} points" for o, n in info.get("table_points", {}).items())
        return (f"evaluator: skfuzzy's control curve sampled into a table and interpolated ({points}; "
                + (f"{info['exact_evaluations']} exact evaluations, " if "exact_evaluations" in info else
                   f"{info.get('skfuzzy_evaluations', 0)} skfuzzy evaluations, ") + f"{info.get('bisection_rounds', 0)} "
                f"bisection rounds; {origin})")
    if ev.method == "grid":
        g = info.get("grid", {})
        return (f"evaluator: a {' x '.join(map(str, g.get('lines', [])))} grid of the exact vectorised path, "
                f"interpolated bilinearly ({g.get('exact_evaluations', 0)} exact evaluations, {g.get('rounds', 0)} "
                f"refinement rounds; {origin}; the grid {'loaded from the cache' if g.get('cached') else 'built now'})")
    text = f"evaluator: vectorised Mamdani inference on the rule file's grids ({origin})"
    if info.get("grid_refused"):
        text += f"\n  not tabulated: {info['grid_refused']}"
    return text


def _rules_json(report, ev) -> dict:
    from dataclasses import asdict
    s = report.spec

    def var(v):
        d = {"kind": v.kind, "name": v.name, "universe": list(v.universe), "points": v.points,
             "terms": [{"label": t.label, "shape": t.shape, "params": list(t.params)} for t in v.terms]}
        if v.kind == "output":
            d.update(defuzzify=v.defuzzify, no_fire=v.no_fire)
        else:
            d.update(out_of_range=v.out_of_range)
        return d
    return {"name": s.name, "source": s.source, "sha256": s.sha256, "description": s.description,
            "operators": {"and": s.and_op, "or": s.or_op},
            "inputs": [var(v) for v in s.inputs], "outputs": [var(v) for v in s.outputs],
            "rules": [{"text": str(r), "weight": r.weight} for r in s.rules],
            "coverage_gaps": [{"output": g.output, "where": g.describe(), "points": g.points,
                               "intervals": {k: list(v) for k, v in g.intervals.items()}} for g in report.gaps],
            "evaluator": {"method": ev.method, "build": dict(ev.build_info),
                          "deviation": asdict(ev.deviation), "summary": ev.deviation.describe()}}


def cmd_rules_show(args) -> int:
    report, ev = _load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
    s = report.spec
    if args.json:
        import json
        print(json.dumps(_rules_json(report, ev), indent=2, allow_nan=False))
        return 0
    print(f"{s.name} ({s.source}, sha256 {s.sha256[:12]})")
    if s.description:
        print(f"  {s.description.strip()}")
    print(f"operators: and = {s.and_op}, or = {s.or_op}")
    for v in s.inputs + s.outputs:
        extra = ""
        if v.kind == "output":
            extra = f", defuzzify {v.defuzzify}, no_fire {v.no_fire if v.no_fire is not None else 'not set'}"
        else:
            extra = f", out of range: {v.out_of_range}"
        print(f"\n{v.kind} {v.name}: universe [{v.universe[0]:g}, {v.universe[1]:g}], {v.points} points{extra}")
        for t in v.terms:
            print(f"  {t.label:<8} {t.shape:<8} [{', '.join(f'{p:g}' for p in t.params)}]")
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
    print(f"  {ev.deviation.describe()}")
    return 0


def _check_figure_suffix(path: str) -> None:
    """A picture's -o: a name ending in a figure format, in a folder it may be written into."""
    from .figures import FORMATS
    from .outdir import check_output_file
    if Path(path).suffix.lower().lstrip(".") not in FORMATS:
        raise InputError(Problem(Location("-o"), f"'{path}': the picture's name must end in "
                                 + ", ".join(f".{f}" for f in FORMATS)))
    check_output_file(path)


def cmd_rules_plot(args) -> int:
    _check_figure_suffix(args.output)
    report, ev = _load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
    from .fuzzy.plot import plot_system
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
            from .errors import one_of, suggest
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
    from .fuzzy.compile import compile_spec
    from .fuzzy.explain import explain
    from .examples import resolve
    from .fuzzy.rulefile import load_rules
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
        from .fuzzy.plot import plot_explanation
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
        from .outdir import check_output_file
        check_output_file(args.output)
    report, ev = _load_evaluator(args.file, progress=not args.quiet, grid=getattr(args, "grid_table", False))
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
    from .atomic import write_text
    write_text(Path(args.output), text)
    shape = f"{n} points" if len(swept) == 1 else f"a {n} x {n} grid ({n * n} rows)"
    fixed = ", ".join(f"{v.name} = {inputs[v.name][0]:g}" for v in s.inputs[2:])
    print(f"wrote {args.output}: {' x '.join(v.name for v in swept)} -> {', '.join(o.name for o in s.outputs)}, "
          f"{shape}" + (f", held {fixed}" if fixed else ""))
    return 0


def cmd_examples(args) -> int:
    from .examples import examples, root
    found = examples()
    if args.json:
        import json
        print(json.dumps([e.as_dict() for e in found], indent=2))
        return 0
    if not found:
        print("no shipped examples found (a broken install?)", file=sys.stderr)
        return 1
    print(f"shipped examples (in {root()}); give the name to any command, or copy them out for editing:")
    width = max(len(e.name) for e in found)
    pathw = max(28, max(len(e.relpath) for e in found))
    for kind, title in (("scene", "scenes (fuzzycloth run NAME)"), ("study", "studies (fuzzycloth study NAME)"),
                        ("tuning", "tuning files (fuzzycloth tune NAME)"),
                        ("rules", "rule files (fuzzycloth rules show NAME)")):
        group = [e for e in found if e.kind == kind]
        if group:
            print(f"\n{title}:")
            for e in group:
                desc = re.split(r"\.\s+(?=[A-Z])", e.description)[0].rstrip(".")   # its first sentence
                desc = desc if len(desc) <= 80 else desc[:77] + "..."
                print(f"  {e.name:<{width}}  {e.relpath:<{pathw}} {desc}")
    print("\nfuzzycloth examples copy [NAME...] --to DIR   copies them (all without a NAME), keeping configs/ and rules/")
    return 0


def cmd_examples_copy(args) -> int:
    from .examples import copy
    written = copy(args.names or [], Path(args.to), overwrite=args.force)
    for w in written:
        print(f"wrote {w}")
    scenes = [w for w in written if w.parent.name == "configs"]
    tunings = [w for w in written if w.parent.name == "tuning" and w.parent.parent.name == "configs"]
    if tunings and args.names:   # a tuning file asked for by name (all of them: a scene to start with)
        print(f"\ntry: fuzzycloth tune {tunings[0]} --trials 2")
    elif scenes:
        print(f"\ntry: fuzzycloth run {scenes[0]}")
    return 0


class _Help(argparse.RawDescriptionHelpFormatter):
    """Keep the examples in an epilog as written."""


def _command(sub, name: str, help: str, example: str, description: str | None = None):
    return sub.add_parser(name, help=help, description=description or help, epilog="example:\n" + example,
                          formatter_class=_Help)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="fuzzycloth", formatter_class=_Help,
        description="Fuzzy control on a mass-spring cloth: rule files compiled to scikit-fuzzy, a cloth "
                    "plant, and honest comparisons. A FILE or SCENE is a path or the name of a shipped "
                    "example (`fuzzycloth examples`); a file of that name in the working folder wins.",
        epilog="examples:\n  fuzzycloth examples\n  fuzzycloth run paper_flag -o runs/flag\n"
               "  fuzzycloth rules show paper\n  fuzzycloth COMMAND --help")
    p.add_argument("--version", action="version", version=f"fuzzycloth {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    c = _command(sub, "check", "validate rule files and scene configs",
                 "  fuzzycloth check rules/*.yaml configs/*.yaml\n  fuzzycloth check paper paper_flag")
    c.add_argument("files", nargs="+", metavar="FILE",
                   help="rule files and scene configs (paths or shipped example names)")
    c.set_defaults(func=cmd_check)

    r = _command(sub, "rules", "inspect a rule file: show, plot, explain, curve",
                 "  fuzzycloth rules show paper\n  fuzzycloth rules plot rules/tri5.yaml -o tri5.png")
    rs = r.add_subparsers(dest="rules_command", required=True, metavar="ACTION")
    rule_file = "the rule file: a path, or a shipped rule file's name (paper, tri5, ...)"
    quiet = "no progress bar while the evaluator is built (the first time for a rule file)"
    show = _command(rs, "show", "variables, terms, rules, coverage, evaluator deviation",
                    "  fuzzycloth rules show paper\n  fuzzycloth rules show rules/tri5.yaml --json > tri5.json")
    show.add_argument("file", metavar="FILE", help=rule_file)
    show.add_argument("--json", action="store_true", help="print it all as one JSON document instead")
    show.add_argument("--quiet", action="store_true", help=quiet)
    show.add_argument("--grid-table", action="store_true", help=GRID_TABLE)
    show.set_defaults(func=cmd_rules_show)

    plot = _command(rs, "plot", "membership functions and control curve or surface as a picture",
                    "  fuzzycloth rules plot paper -o paper.png")
    plot.add_argument("file", metavar="FILE", help=rule_file)
    plot.add_argument("-o", "--output", required=True, metavar="PNG",
                      help="the picture to write (.png, .pdf or .svg)")
    plot.add_argument("--quiet", action="store_true", help=quiet)
    plot.set_defaults(func=cmd_rules_plot)

    ex = _command(rs, "explain", "firing strengths, aggregated output set, crisp output",
                  "  fuzzycloth rules explain paper --input effective_force=12.5 -o why.png")
    ex.add_argument("file", metavar="FILE", help=rule_file)
    ex.add_argument("--input", action="append", metavar="NAME=VALUE",
                    help="the value of one input; give one --input per input of the rule file")
    ex.add_argument("-o", "--output", metavar="PNG",
                    help="also plot the aggregated output set (.png, .pdf or .svg)")
    ex.set_defaults(func=cmd_rules_explain)

    cv = _command(rs, "curve", "the control curve (one input) or control grid (two inputs) as CSV",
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
    from . import interop_cli; interop_cli.register(rs, _command)  # noqa: E702 - convert, eval (#15)

    e = _command(sub, "examples", "list the shipped scenes, studies and rule files, or copy them out",
                 "  fuzzycloth examples\n  fuzzycloth examples copy paper_flag --to myflag\n"
                 "  fuzzycloth run myflag/configs/paper_flag.yaml")
    e.add_argument("--json", action="store_true", help="list them as JSON (kind, name, path, description)")
    e.set_defaults(func=cmd_examples)
    es = e.add_subparsers(dest="examples_command", metavar="ACTION")
    cp = _command(es, "copy", "copy shipped examples into a folder, to edit them",
                  "  fuzzycloth examples copy paper_flag --to myflag   # myflag/configs/paper_flag.yaml, "
                  "myflag/rules/paper.yaml\n  fuzzycloth examples copy --to all   # every example",
                  description="Copy shipped examples into DIR, keeping their layout (configs/, rules/), so a "
                              "scene's `rules: ../rules/paper.yaml` still finds its rule file; a scene brings "
                              "the rule files it names along. Nothing is overwritten without --force.")
    cp.add_argument("names", nargs="*", metavar="NAME", help="the examples to copy (default: all of them)")
    cp.add_argument("--to", default=".", metavar="DIR", help="the folder to copy into (default: the working folder)")
    cp.add_argument("--force", action="store_true", help="overwrite files that are already there")
    cp.set_defaults(func=cmd_examples_copy)
    _register_plant_commands(sub)
    return p


def _register_plant_commands(sub) -> None:
    from .scene import commands
    commands.register(sub)
    from .study import commands as study_commands; study_commands.register(sub)  # noqa: E702 - study, compare, sweep
    from .commands import paper; paper.register(sub)  # noqa: E702 - paper (runs scenes and a study: above both)
    from .tune import commands as tune_commands; tune_commands.register(sub)  # noqa: E702 - tune (branch tune)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as e:
        for p in e.problems:
            print(p, file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `fuzzycloth ... | head`: the reader left; no traceback
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
