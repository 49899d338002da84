"""The package's imports, read from its source (every import statement, those inside functions
too): no circle between modules, and no arrow that runs back up the layer order below. A module
imports only from its own layer or a lower one; fuzzycloth.fuzzy and fuzzycloth.plant are
siblings (neither imports the other), the plant does not import skfuzzy, and nothing but the
entry point imports fuzzycloth.cli."""
import ast
import re
from pathlib import Path

import networkx as nx
import pytest

import fuzzycloth

PKG = Path(fuzzycloth.__file__).parent

#: lowest first; a module's layer is the first entry naming it or the package it is in
LAYERS = (
    ("base", {"", "errors", "limits", "atomic", "outdir", "yamlsource", "rule_formats", "signed_cache", "signing",
              "progress", "figures", "examples", "schema", "methods", "observations"}),
    ("plant", {"plant"}),
    ("fuzzy", {"fuzzy"}),
    ("control", {"control"}),
    ("scene", {"scene"}),
    ("study", {"study"}),
    ("tune", {"tune"}),
    ("paper", {"paper"}),
    ("commands", {"commands"}),
    ("cli", {"cli", "__main__"}),
    ("docs", {"docs"}),                # the README lists written from the registries (and the CLI's parser)
)
SIBLINGS = {"plant": "fuzzy", "fuzzy": "plant"}   # the same height: neither imports the other
#: third-party packages a layer must not import
FORBIDDEN = {"plant": {"skfuzzy"}}


def _modules() -> dict:
    out = {}
    for f in PKG.rglob("*.py"):
        parts = f.relative_to(PKG.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The package module an imported name lives in (`fuzzycloth.errors.InputError`: fuzzycloth.errors)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports(module: str) -> list:
    """[(imported name, line)] of every import statement in `module`, relative ones made absolute."""
    f = MODULES[module]
    pkg = module if f.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(f.read_text(), str(f))):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[:len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out += [(f"{mod}.{a.name}", node.lineno) for a in node.names]   # a name, or a module
    return out


def graph() -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(MODULES)
    for m in MODULES:
        for name, line in imports(m):
            target = _resolve(name) if name.startswith("fuzzycloth") else None
            if target and target != m:
                g.add_edge(m, target, line=line)
    return g


def layer(module: str) -> tuple:
    """(rank, layer name) of a package module."""
    rel = module.split(".")[1:]
    for rank, (name, members) in enumerate(LAYERS):
        if (rel[0] if rel else "") in members:
            return rank, name
    raise AssertionError(f"{module} is in no layer: add it to LAYERS")


def test_every_module_has_a_layer():
    for m in MODULES:
        layer(m)


def test_every_imported_package_module_exists():
    """An import of a fuzzycloth module this tree does not have fails (another install of the
    package on the path could otherwise answer it)."""
    missing = []
    for m in MODULES:
        f = MODULES[m]
        pkg = m if f.name == "__init__.py" else m.rpartition(".")[0]
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = pkg.split(".")[:len(pkg.split(".")) - node.level + 1] if node.level else []
                mod = ".".join(base + ([node.module] if node.module else [])) if node.level else (node.module or "")
                names = [mod]
                if not node.module and mod in MODULES:   # from . import x: a module, or a name the package defines
                    init = MODULES[mod].read_text()
                    names += [f"{mod}.{a.name}" for a in node.names if not re.search(rf"\b{a.name}\b", init)]
            else:
                continue
            missing += [f"{m}:{node.lineno}: {n}" for n in names if n.startswith("fuzzycloth") and n not in MODULES]
    assert not missing, missing


def test_no_import_circles():
    circles = [sorted(c) for c in nx.strongly_connected_components(graph()) if len(c) > 1]
    assert not circles, circles


def test_no_arrow_runs_back_up_the_layers():
    g = graph()
    bad = []
    for a, b, data in g.edges(data=True):
        (ra, la), (rb, lb) = layer(a), layer(b)
        if rb > ra or SIBLINGS.get(la) == lb:
            bad.append(f"{a}:{data['line']}: {la} imports {b} ({lb})")
    assert not bad, "\n".join(bad)


def test_layers_do_not_import_what_they_must_not():
    bad = []
    for m in MODULES:
        for name, line in imports(m):
            if name.split(".")[0] in FORBIDDEN.get(layer(m)[1], ()):
                bad.append(f"{m}:{line}: {name}")
    assert not bad, bad


@pytest.mark.parametrize("source, target", [("from ...cli import main", "fuzzycloth.cli"),
                                            ("from ...plant import model", "fuzzycloth.plant.model")])
def test_an_upward_import_inside_a_function_is_seen(source, target, monkeypatch, tmp_path):
    """What the checks exist to catch: a reader of fuzzy/formats importing the CLI or the plant
    inside a function fails them."""
    f = tmp_path / "evaldata.py"
    f.write_text(f"def f():\n    {source}\n")
    monkeypatch.setitem(MODULES, "fuzzycloth.fuzzy.formats.evaldata", f)
    assert graph().has_edge("fuzzycloth.fuzzy.formats.evaldata", target)
    with pytest.raises(AssertionError, match="fuzzy imports"):
        test_no_arrow_runs_back_up_the_layers()


@pytest.mark.parametrize("module", ["fuzzycloth.fuzzy.grid", "fuzzycloth.fuzzy.tables", "fuzzycloth.fuzzy.deviation",
                                    "fuzzycloth.fuzzy.evaluator_cache", "fuzzycloth.control.controllers"])
def test_the_evaluator_is_used_by_its_public_interface(module):
    """What builds, measures, caches or runs an evaluator reads no private attribute of it and
    writes none onto it (`ev._grid = ...` was how the grid attached itself)."""
    bad = []
    for node in ast.walk(ast.parse(MODULES[module].read_text())):
        if isinstance(node, ast.Attribute):
            owner = node.value
            name = owner.id if isinstance(owner, ast.Name) else owner.attr if isinstance(owner, ast.Attribute) else ""
            if name in ("ev", "evaluator", "trial") and node.attr.startswith("_"):
                bad.append(f"line {node.lineno}: {name}.{node.attr}")
            if name in ("ev", "evaluator") and isinstance(node.ctx, ast.Store):
                bad.append(f"line {node.lineno}: writes {name}.{node.attr}")
    assert not bad, bad
