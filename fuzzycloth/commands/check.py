"""`fuzzycloth check FILE...`: validate rule files, scene configs, study and tuning files."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import InputError, Problem
from .base import EXIT_BAD_INPUT, command


def _document_kind(path: str):
    from ..rule_formats import is_foreign
    if is_foreign(path):   # the readers are imported only for such a file
        from ..fuzzy.formats import load_document as load_foreign
        from ..fuzzy.rulefile import check_foreign_document
        return load_foreign(path), lambda doc: _check_rules_doc(doc, check_foreign_document)
    from ..yamlsource import load_document
    doc = load_document(path)
    kinds = CHECKERS
    # a list or mapping as the format name, a long one quoted short
    from ..limits import excerpt
    from ..schema import document_format
    fmt = document_format(doc)
    if fmt not in kinds:
        loc = doc.at(("format",)) if isinstance(doc.data, dict) and "format" in doc.data else doc.at(())
        from ..errors import one_of, suggest
        got = f"unknown document format '{excerpt(fmt)}'{suggest(str(fmt)[:200], kinds)}" if fmt is not None else "no 'format' key"
        raise InputError(Problem(loc, f"{got}; "
                                      f"a fuzzycloth file starts with 'format:' one of {one_of(kinds)}"))
    return doc, kinds[fmt]


def _check_scene_doc(doc):
    from ..scene.config import check_scene_document
    return check_scene_document(doc)


def _check_tuning_doc(doc):
    from ..tune.spec import load_tuning
    t = load_tuning(doc.path, doc=doc)
    free = len(t.free_terms) + len(t.free_scales)
    val = f", {len(t.validation.cases)} validation case(s)" if t.validation is not None else ""
    return (f"tuning: {free} free group(s) on {Path(t.rules).name}, {len(t.training.cases)} training case(s){val}, "
            f"{t.trials} trial(s)"), []


def _check_study_doc(doc):
    from ..schema import check_form
    from ..study.spec import check_cases, study_from_document
    form = check_form(doc, "study-1")
    if form:
        raise InputError(form)
    study = study_from_document(doc, ())
    check_cases(study)
    scenes = len({c.scene for c in study.cases})
    return f"study: {len(study.cases)} case(s) over {len(study.axis_names)} axis/axes, {scenes} base scene(s)", []


def _check_rules_doc(doc, check=None):
    from ..fuzzy.rulefile import check_rules_document
    report = (check or check_rules_document)(doc)
    s = report.spec
    gaps = f", {len(report.gaps)} no-fire region(s) covered by no_fire" if report.gaps else ""
    summary = f"rules: {len(s.inputs)} input(s), {len(s.outputs)} output(s), {len(s.rules)} rule(s){gaps}"
    return summary, report.warnings


#: what `check` does with each kind of document (schema.DOCUMENT_KINDS: a test holds them equal)
CHECKERS = {"fuzzycloth/rules": _check_rules_doc, "fuzzycloth/scene": _check_scene_doc,
            "fuzzycloth/study": _check_study_doc, "fuzzycloth/tune": _check_tuning_doc}


def cmd_check(args) -> int:
    status = 0
    from ..examples import resolve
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


def register(sub) -> None:
    c = command(sub, "check", "validate rule files and scene configs",
                "  fuzzycloth check rules/*.yaml configs/*.yaml\n  fuzzycloth check paper paper_flag")
    c.add_argument("files", nargs="+", metavar="FILE",
                   help="rule files and scene configs (paths or shipped example names)")
    c.set_defaults(func=cmd_check)
