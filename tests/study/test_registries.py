"""Each kind of thing has one registry, and what lists them reads it: a schema enum that writes a
registry's names out by hand, a `--help` text (or the CLI's own docstring) that lists them in its
source, or a README list that names other than the registry does, fails here. And each registry's
facts agree with the code that uses them."""
import ast
import re
from dataclasses import fields
from importlib import resources
from pathlib import Path

import pytest
import yaml

import fuzzycloth
from fuzzycloth import methods, rule_formats
from fuzzycloth.schema import DOCUMENT_KINDS, load_schema, registry_names

PKG = Path(fuzzycloth.__file__).parent
README = (PKG.parent / "README.md").read_text()


def registries() -> dict:
    from fuzzycloth.figures import FORMATS as FIGURES
    from fuzzycloth.fuzzy.defuzzifiers import DEFUZZIFIERS
    from fuzzycloth.fuzzy.membership import FAMILY_SHAPES, SHAPES, TUNABLE_SHAPES
    from fuzzycloth.scene import record
    from fuzzycloth.study.spec import REPORT_KINDS
    from fuzzycloth.tune.spec import SAMPLERS
    return {"stepping methods": methods.NAMES, "baselines": methods.BASELINES, "shapes": tuple(SHAPES),
            "family shapes": FAMILY_SHAPES, "tunable shapes": TUNABLE_SHAPES, "defuzzifiers": tuple(DEFUZZIFIERS),
            "record metrics": tuple(record.METRICS), "error metrics": record.ERROR_METRICS,
            "goal metrics": record.GOAL_METRICS, "objective metrics": record.OBJECTIVE_METRICS,
            "report kinds": tuple(REPORT_KINDS), "samplers": tuple(SAMPLERS), "document kinds": tuple(DOCUMENT_KINDS),
            "rule file formats": rule_formats.ALL, "figure formats": tuple(f".{f}" for f in FIGURES),
            "accuracy classes": record.ACCURACY_NAMES}


def _enums(node, path=()):
    if isinstance(node, dict):
        if isinstance(node.get("enum"), list):
            yield path, node["enum"], node.get("x-enum-from")
        for k, v in node.items():
            yield from _enums(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _enums(v, path + (i,))


def _copies(names, registry) -> bool:
    """Whether a list of names is drawn from a registry: two or more of them, all its names."""
    names = [str(n) for n in names]
    return len(names) >= 2 and set(names) <= set(registry)


SCHEMAS = sorted(p.stem for p in resources.files("fuzzycloth").joinpath("schemas").iterdir() if p.name.endswith(".yaml"))


@pytest.mark.parametrize("name", SCHEMAS)
def test_no_schema_enum_copies_a_registry_by_hand(name):
    raw = yaml.safe_load(resources.files("fuzzycloth").joinpath("schemas", f"{name}.yaml").read_text())
    bad = [f"{'/'.join(map(str, path))}: {enum} copies the {what}; write {{x-enum-from: MODULE:NAME}}"
           for path, enum, _ in _enums(raw) for what, names in registries().items() if _copies(enum, names)]
    assert not bad, bad
    for path, enum, source in _enums(load_schema(name)):   # and what is filled is the registry, in its order
        if source is not None:
            assert enum == list(registry_names(source)), path


@pytest.mark.parametrize("name", SCHEMAS)
def test_every_schema_is_a_valid_schema_and_reads_as_the_pure_python_loader_reads_it(name):
    import jsonschema
    schema = load_schema(name)
    jsonschema.Draft202012Validator.check_schema(schema)
    text = resources.files("fuzzycloth").joinpath("schemas", f"{name}.yaml").read_text()

    def typed(node):   # values with their types: 1 and 1.0 and True differ
        if isinstance(node, dict):
            return {k: typed(v) for k, v in node.items()}
        if isinstance(node, list):
            return [typed(v) for v in node]
        return (type(node).__name__, node)
    assert typed(yaml.load(text, Loader=yaml.CSafeLoader)) == typed(yaml.safe_load(text))


def _strings(path: Path):
    """(line, text) of every string in a module's source (f-strings: their literal parts together)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            yield node.lineno, node.value
        elif isinstance(node, ast.JoinedStr):
            yield node.lineno, " ".join(v.value for v in node.values if isinstance(v, ast.Constant))


def _named(text: str, names) -> set:
    return {n for n in names if re.search(rf"(?<![\w.]){re.escape(n)}(?!\w)", text)}


HELP_SOURCES = sorted((PKG / "commands").glob("*.py")) + [PKG / "cli.py"]


@pytest.mark.parametrize("path", HELP_SOURCES, ids=lambda p: p.name)
def test_no_help_text_lists_a_registry_by_hand(path):
    bad = []
    for line, text in _strings(path):
        for what, names in registries().items():
            found = _named(text, names)
            if len(found) >= 3 or (len(names) <= 4 and len(found) == len(names) >= 2):
                bad.append(f"{path.name}:{line}: lists {len(found)} {what} by hand ({', '.join(sorted(found))})")
    assert not bad, "\n".join(bad)


def _readme_lists():
    """The `a | b | c` lists of the README (a parenthesised note after an item dropped), with their line."""
    text = re.sub(r"`\s*\n\s*", "` ", README)    # a list broken over two lines
    text = re.sub(r"\|\s*\n\s*", "| ", text)
    for m in re.finditer(r"[\w.]+(?: \([^)|]*\))?(?: \| [\w.]+(?: \([^)|]*\))?)+", text):
        items = [re.sub(r" \(.*\)$", "", i.strip()) for i in m.group(0).split("|")]
        yield README[:m.start()].count("\n") + 1, items


def test_readme_lists_name_exactly_a_registry():
    regs = registries()
    checked, bad = 0, []
    for line, items in _readme_lists():
        drawn = [what for what, names in regs.items() if _copies(items, names)]
        if not drawn:
            continue
        checked += 1
        if not any(set(items) == set(regs[what]) for what in drawn):
            bad.append(f"README.md:{line}: {' | '.join(items)} is not the {' or the '.join(drawn)}")
    assert not bad, bad
    assert checked >= 4        # the family shapes, defuzzifiers, stepping methods and report kinds at least


def test_readme_lists_written_from_registries_are_current():
    """A README list written from a registry (fuzzycloth.docs) is what the registry gives now."""
    from fuzzycloth import docs
    assert not docs.stale(README), "run python -m fuzzycloth.docs README.md"


def test_readme_shape_list_is_the_registry_with_its_parameters():
    from fuzzycloth.fuzzy.membership import SHAPES
    start = README.index("Shapes and their parameters")
    listed = dict(re.findall(r"`(\w+) \[([\w ]+)\]`", README[start:README.index("\n\n", start)]))
    assert listed == {n: " ".join(s.params) for n, s in SHAPES.items()}


def test_every_document_kind_has_its_schema_and_checker():
    from fuzzycloth.commands.check import CHECKERS
    assert set(CHECKERS) == set(DOCUMENT_KINDS)
    for k in DOCUMENT_KINDS.values():
        assert load_schema(k.schema)["properties"]["format"]["const"] == k.format


def test_every_command_module_is_a_registered_family():
    from fuzzycloth import commands
    from fuzzycloth.cli import build_parser
    modules = {p.stem for p in (PKG / "commands").glob("*.py")} - {"__init__", "base"}
    assert modules == set(commands.FAMILIES)
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) >= {"check", "rules", "examples", "run", "study", "compare", "sweep", "paper", "tune"}


def test_every_metric_is_a_record_field():
    from fuzzycloth.scene.monitors import REGISTRY
    from fuzzycloth.scene.record import METRICS, STUDY_FIELDS, RunRecord
    from fuzzycloth.study.spec import DEFAULT_METRICS, REPORT_KINDS
    measured = {n for n, m in METRICS.items() if m.monitor}    # by their own monitor, which watches every run
    assert not measured & {f.name for f in fields(RunRecord)}
    assert measured <= {r.name for r in REGISTRY}
    known = {f.name for f in fields(RunRecord)} | set(STUDY_FIELDS) | measured
    assert set(METRICS) <= known, set(METRICS) - known
    assert set(DEFAULT_METRICS) <= set(METRICS)
    for k in REPORT_KINDS.values():
        assert set(k.needs) <= set(METRICS), k


def test_shape_facts_agree_with_the_format_maps():
    from fuzzycloth.fuzzy.formats._common import MATLAB_MFS, TO_FUZZYLITE, TO_MATLAB
    from fuzzycloth.fuzzy.membership import SHAPES
    for name, s in SHAPES.items():
        p = [float(i + 1) for i in range(len(s.params))]
        if s.matlab:
            mf, to = TO_MATLAB[name]
            count, back, frm = MATLAB_MFS[mf]
            assert (count, back, frm(to(p))) == (len(p), name, p), name     # a .fis round trip keeps the parameters
        if s.fuzzylite:
            assert sorted(s.fuzzylite[1]) == ([] if s.pairs else list(range(len(p))))
            assert TO_FUZZYLITE[name][0] == s.fuzzylite[0]
        if s.locations is not None:
            assert set(s.locations) | set(s.widths) <= set(range(len(p))), name


def test_defuzzifiers_are_the_compiled_and_skfuzzy_ones():
    import numpy as np
    import skfuzzy as fuzz
    from fuzzycloth.fuzzy.defuzz_numba import DEFUZZIFIER_CODES
    from fuzzycloth.fuzzy.defuzzifiers import DEFUZZIFIERS
    assert sorted(DEFUZZIFIER_CODES.values()) == list(range(len(DEFUZZIFIERS)))
    x = np.linspace(0, 1, 11)
    for name in DEFUZZIFIERS:
        fuzz.defuzz(x, np.minimum(1, x + 0.1), name)    # skfuzzy knows each by this name
