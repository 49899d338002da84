"""The `fuzzycloth` command.

    fuzzycloth check FILE...                     validate rule files and scene configs
    fuzzycloth rules show FILE                   variables, terms, rules, coverage, evaluator deviation
    fuzzycloth rules plot FILE -o PNG            membership functions and control surface
    fuzzycloth rules explain FILE --input N=V    rule firing strengths, output set, crisp value

Bad input prints `path:line:col: message` lines on stderr and exits with status 2.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import InputError, Location, Problem

EXIT_BAD_INPUT = 2


def _document_kind(path: str):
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
    return {"fuzzycloth/rules": _check_rules_doc, "fuzzycloth/scene": check_scene_document}


def _check_rules_doc(doc):
    from .fuzzy.rulefile import check_rules_document
    report = check_rules_document(doc)
    s = report.spec
    gaps = f", {len(report.gaps)} no-fire region(s) covered by no_fire" if report.gaps else ""
    summary = f"rules: {len(s.inputs)} input(s), {len(s.outputs)} output(s), {len(s.rules)} rule(s){gaps}"
    return summary, report.warnings


def cmd_check(args) -> int:
    status = 0
    for path in args.files:
        try:
            doc, checker = _document_kind(path)
            summary, warnings = checker(doc)
        except InputError as e:
            for p in e.problems:
                print(p, file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        for w in warnings:
            print(w, file=sys.stderr)
        print(f"{path}: ok ({summary})")
    return status


def _load_evaluator(path: str, progress: bool = True):
    from .fuzzy.evaluator import Evaluator
    from .fuzzy.rulefile import check_rules
    report = check_rules(path)
    if progress:
        print(f"building evaluator for {path} (cached after the first time) ...", file=sys.stderr)
    return report, Evaluator(report.spec)


def cmd_rules_show(args) -> int:
    report, ev = _load_evaluator(args.file)
    s = report.spec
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
    print(f"\nevaluator: {ev.method}, {ev.build_info}")
    print(f"  {ev.deviation.describe()}")
    return 0


def _check_figure_suffix(path: str) -> None:
    from .figures import FORMATS
    if Path(path).suffix.lower().lstrip(".") not in FORMATS:
        raise InputError(Problem(Location("-o"), f"'{path}': the picture's name must end in "
                                 + ", ".join(f".{f}" for f in FORMATS)))


def cmd_rules_plot(args) -> int:
    _check_figure_suffix(args.output)
    report, ev = _load_evaluator(args.file)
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
    from .fuzzy.rulefile import load_rules
    spec = load_rules(args.file)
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


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fuzzycloth", description="Fuzzy control on a mass-spring cloth.")
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="validate rule files and scene configs")
    c.add_argument("files", nargs="+", metavar="FILE")
    c.set_defaults(func=cmd_check)
    r = sub.add_parser("rules", help="inspect a rule file")
    rs = r.add_subparsers(dest="rules_command", required=True)
    show = rs.add_parser("show", help="variables, terms, rules, coverage, evaluator deviation")
    show.add_argument("file")
    show.set_defaults(func=cmd_rules_show)
    plot = rs.add_parser("plot", help="membership functions and control surface as a PNG")
    plot.add_argument("file")
    plot.add_argument("-o", "--output", required=True, metavar="PNG")
    plot.set_defaults(func=cmd_rules_plot)
    ex = rs.add_parser("explain", help="firing strengths, aggregated output set, crisp output")
    ex.add_argument("file")
    ex.add_argument("--input", action="append", metavar="NAME=VALUE")
    ex.add_argument("-o", "--output", metavar="PNG", help="also plot the aggregated output set")
    ex.set_defaults(func=cmd_rules_explain)
    _register_plant_commands(sub)
    return p


def _register_plant_commands(sub) -> None:
    from .scene import commands
    commands.register(sub)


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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
