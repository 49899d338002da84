"""The shape of the code that #12 item 5 asks for, checked: scene/ does not import study/ (the paper
job, which runs both, lives above them), one registry of stepping methods feeds the scene schema,
the scene checks and the builder, a study case carries its typed scene with the rule file parsed
into it once, and the kernel backend is not read from the environment on every step."""
import ast
import pickle
from pathlib import Path

import fuzzycloth
from fuzzycloth import methods
from fuzzycloth.schema import load_schema

from study_helpers import DATA

PKG = Path(fuzzycloth.__file__).parent


def _imports(path: Path) -> set:
    """Every module a file imports, absolute (relative imports resolved against its package)."""
    tree = ast.parse(path.read_text())
    pkg = ".".join(path.relative_to(PKG.parent).with_suffix("").parts[:-1])
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = pkg.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    return out


def test_scene_does_not_import_study_or_the_paper_job():
    bad = {}
    for f in sorted((PKG / "scene").glob("*.py")):
        hits = {m for m in _imports(f) if m.startswith("fuzzycloth.study") or m.startswith("fuzzycloth.paper")}
        if hits:
            bad[f.name] = sorted(hits)
    assert not bad, bad
    assert "fuzzycloth.study.executors" in _imports(PKG / "paper.py")   # the paper job runs a study, from above


def test_one_registry_of_stepping_methods():
    enum = load_schema("scene-1")["properties"]["stepper"]["properties"]["method"]["enum"]
    assert tuple(enum) == methods.NAMES
    from fuzzycloth.plant import STEPPERS
    from fuzzycloth.scene import config
    assert config.CONTROLLED == methods.CONTROLLED == ("fuzzy", "linear")
    assert set(methods.PLANT) == set(STEPPERS)   # every uncontrolled method has its plant stepper
    assert set(methods.PAPER) <= set(methods.NAMES)


def test_a_case_carries_its_typed_scene_with_the_rules_parsed_once(monkeypatch):
    from fuzzycloth.fuzzy import rulefile
    from fuzzycloth.scene import build as B
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.study.cases import CaseJob
    calls = []
    real = rulefile.load_rules
    monkeypatch.setattr(rulefile, "load_rules", lambda *a, **k: calls.append(a) or real(*a, **k))
    scene = load_scene(DATA / "tiny.yaml", ["stepper.method=fuzzy", f"stepper.controller.rules={DATA / 'tri3_mom.yaml'}"])
    again = load_scene(DATA / "tiny.yaml", ["stepper.method=fuzzy", f"stepper.controller.rules={DATA / 'tri3_mom.yaml'}",
                                           "stepper.dt=0.02"])
    assert scene.controller.spec is not None and again.controller.spec is scene.controller.spec
    job = pickle.loads(pickle.dumps(CaseJob(scene)))   # what a worker receives
    B.build(job.scene)
    assert len(calls) <= 1   # parsed when first loaded (or found parsed already), never again by build
    assert job.scene == scene and "spec" not in str(scene.as_dict())


def test_the_backend_is_not_read_from_the_environment_on_every_step(monkeypatch):
    from fuzzycloth.plant import kernels as K
    K.backend()
    reads = []

    class Env(dict):
        def get(self, *a):
            reads.append(a)
            return dict.get(self, *a)

    monkeypatch.setattr(K.switch.os, "environ", Env(K.switch.os.environ))
    for _ in range(100):
        K.fast()
    assert reads == []
