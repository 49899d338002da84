"""What a scene does not declare is neither built nor computed.

Imports are checked in a fresh interpreter (`python -c`), so sys.modules holds only
what the run itself pulled in; each check has a positive control showing the probe
does see the module when the scene does declare the thing.  Computations are checked
in-process by patching the function to raise (or to count) and running a real scene.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER_RULES = ROOT / "rules" / "paper.yaml"

BASE = """\
format: fuzzycloth/scene
version: 1
name: nd
cloth: {{grid: [5, 4], spacing: 0.1, mass: 0.3}}
springs: {{structural: {{stiffness: 180}}, shear: {{stiffness: 180}}}}
forces: {{gravity: [0, -9.81, 0], damping: 1.0}}
pins: [{{corner: top_left}}, {{corner: top_right}}]
stepper: {{method: {method}, dt: 0.004, steps: {steps}{controller}}}
probes: {{nodes: [[4, 0]], quantities: [{quantities}]}}
reference: {{method: {reference}}}
outputs: {{plots: [{plots}]}}
"""


def scene_text(method="symplectic_euler", steps=20, quantities="position, displacement", reference="none",
               plots="", bend=False, wind=False):
    controller = f", controller: {{rules: {json.dumps(str(PAPER_RULES))}}}" if method == "fuzzy" else ""
    text = BASE.format(method=method, steps=steps, controller=controller, quantities=quantities,
                       reference=reference, plots=plots)
    if bend:
        text = text.replace("shear: {stiffness: 180}}", "shear: {stiffness: 180}, bend: {stiffness: 60}}")
    if wind:
        text = text.replace("damping: 1.0}", "damping: 1.0, wind: {force: [2.0, 0.0, 0.1]}}")
    return text


def write_scene(tmp_path, name="scene.yaml", **kw):
    p = tmp_path / name
    p.write_text(scene_text(**kw), encoding="utf-8")
    return p


# ---------------------------------------------------------------------------
# imports, in a clean interpreter
# ---------------------------------------------------------------------------

PROBE = r"""
import json, sys
how, cfg, out = sys.argv[1:4]
if how == "run_scene":
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_scene
    run_scene(load_scene(cfg), out, progress=False)
elif how == "run_scene_animate":
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_scene
    run_scene(load_scene(cfg), out, progress=False, animate=True)
elif how == "cli_run":
    from fuzzycloth.cli import main
    assert main(["run", cfg, "-o", out, "--quiet"]) == 0
elif how == "cli_run_progress":
    from fuzzycloth.cli import main
    assert main(["run", cfg, "-o", out]) == 0
elif how == "cli_check":
    from fuzzycloth.cli import main
    assert main(["check", cfg]) == 0
else:
    raise SystemExit("unknown probe " + how)
print("MODULES=" + json.dumps(sorted(sys.modules)))
"""


def imported_after(how, cfg, out, cache=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if cache is not None:
        env["FUZZYCLOTH_CACHE"] = str(cache)
    proc = subprocess.run([sys.executable, "-c", PROBE, how, str(cfg), str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    line = next(s for s in proc.stdout.splitlines() if s.startswith("MODULES="))
    return set(json.loads(line[len("MODULES="):]))


def _top(modules, name):
    return any(m == name or m.startswith(name + ".") for m in modules)


HOWS = ["run_scene", "cli_run", "cli_run_progress", "cli_check"]


@pytest.mark.parametrize("method, how", [("symplectic_euler", h) for h in HOWS]
                         + [("linear", "run_scene"), ("linear", "cli_run"), ("implicit_euler", "cli_run")])
def test_scene_without_fuzzy_controller_never_imports_skfuzzy(tmp_path, how, method):
    # everything else declared: plots, reference, force probes, wind, bend
    cfg = write_scene(tmp_path, method=method, plots="probes, energy, strain, cloth", reference="DOP853",
                      quantities="position, velocity, displacement, force, effective_force", bend=True, wind=True)
    mods = imported_after(how, cfg, tmp_path / "out")
    assert not _top(mods, "skfuzzy")
    assert not _top(mods, "fuzzycloth.fuzzy")
    assert not _top(mods, "networkx")                   # nothing in a run builds a spring graph
    if how != "cli_check":
        assert _top(mods, "matplotlib")                 # the plots were drawn in this process
        assert not _top(mods, "matplotlib.pyplot")      # on the Agg canvas, outside pyplot


@pytest.mark.parametrize("how", ["run_scene", "cli_run", "cli_check"])
def test_fuzzy_scene_does_import_skfuzzy(tmp_path, how):
    """Positive control: the probe sees skfuzzy when the scene asks for the fuzzy step and its
    evaluator is built (an empty evaluator cache here: a cached one is read without skfuzzy);
    `check` reads the rule file, fuzzycloth.fuzzy, and evaluates it with skfuzzy's arithmetic
    repeated, not skfuzzy."""
    mods = imported_after(how, write_scene(tmp_path, method="fuzzy"), tmp_path / "out", cache=tmp_path / "cache")
    assert _top(mods, "fuzzycloth.fuzzy")
    if how == "cli_check":
        assert not _top(mods, "skfuzzy")
    else:
        assert _top(mods, "skfuzzy")


@pytest.mark.parametrize("method, how", [("fuzzy", h) for h in HOWS]
                         + [("symplectic_euler", "run_scene"), ("symplectic_euler", "cli_run")])
def test_run_without_plots_never_imports_matplotlib(tmp_path, how, method):
    """With its evaluator in the cache (a cold build imports skfuzzy.control, and skfuzzy's control
    package imports matplotlib for its own plots: the first run of a new rule file pays that)."""
    cfg = write_scene(tmp_path, method=method, plots="", reference="DOP853",
                      quantities="position, force, effective_force")
    cache = tmp_path / "cache"
    if method == "fuzzy":
        imported_after("run_scene", cfg, tmp_path / "warm", cache=cache)     # builds the evaluator once
    mods = imported_after(how, cfg, tmp_path / "out", cache=cache)
    assert not _top(mods, "matplotlib")
    if how != "cli_check":
        assert {p.name for p in (tmp_path / "out").iterdir()} == {"summary.json", "probes.csv", "energy.csv"}


@pytest.mark.parametrize("plots, how", [("strain", "run_scene"), ("", "run_scene_animate")])
def test_plots_or_animation_do_import_matplotlib(tmp_path, plots, how):
    """Positive control: one plot, or --animate alone, is enough to bring matplotlib in."""
    mods = imported_after(how, write_scene(tmp_path, plots=plots, steps=4), tmp_path / "out")
    assert _top(mods, "matplotlib")
    assert not _top(mods, "matplotlib.pyplot")


# ---------------------------------------------------------------------------
# computations, in-process
# ---------------------------------------------------------------------------


def _boom(*args, **kwargs):
    raise AssertionError("computed although the scene does not declare it")


def _load(tmp_path, **kw):
    from fuzzycloth.scene.config import load_scene
    return load_scene(write_scene(tmp_path, **kw))


def _run(scene, tmp_path):
    from fuzzycloth.scene.run import run_scene
    return run_scene(scene, tmp_path / "out", progress=False)


STEPPING_METHODS = ["forward_euler", "symplectic_euler", "implicit_euler", "linear", "fuzzy"]


@pytest.mark.parametrize("method", STEPPING_METHODS)
def test_no_wind_no_wind_work(tmp_path, monkeypatch, method):
    from fuzzycloth.plant import Wind
    from fuzzycloth.scene.build import build_model
    monkeypatch.setattr(Wind, "force", _boom)
    monkeypatch.setattr(Wind, "magnitude_factor", _boom)
    scene = _load(tmp_path, method=method, quantities="position, force")
    assert not build_model(scene).force_terms(Wind)
    s = _run(scene, tmp_path)
    assert s["failure"] is None and s["steps"] == 20
    # the patch is live: the same scene with wind declared does reach Wind.force
    windy = _load(tmp_path, method=method, wind=True)
    assert len(build_model(windy).force_terms(Wind)) == 1
    with pytest.raises(AssertionError, match="does not declare"):
        _run(windy, tmp_path)


def test_only_declared_force_terms_are_built(tmp_path):
    from fuzzycloth.plant import Drag, Gravity, Wind
    from fuzzycloth.scene.build import build_model
    from fuzzycloth.scene.config import load_scene
    text = scene_text().replace("forces: {gravity: [0, -9.81, 0], damping: 1.0}\n", "")
    p = tmp_path / "bare.yaml"
    p.write_text(text)
    assert build_model(load_scene(p)).forces == ()
    p.write_text(text.replace("pins:", "forces: {damping: 0}\npins:"))
    assert build_model(load_scene(p)).forces == ()           # C_d = 0: no drag term
    kinds = [type(f) for f in build_model(_load(tmp_path, wind=True)).forces]
    assert sorted(k.__name__ for k in kinds) == sorted(k.__name__ for k in (Gravity, Drag, Wind))


def test_no_bend_family_no_bend_springs(tmp_path):
    from fuzzycloth.scene.build import build_model
    rows, cols = 5, 4
    structural = rows * (cols - 1) + cols * (rows - 1)
    shear = 2 * (rows - 1) * (cols - 1)
    bend = rows * (cols - 2) + cols * (rows - 2)
    plain = build_model(_load(tmp_path))
    assert "bend" not in plain.family_names and plain.family_count("bend") == 0
    assert all(d["family"] != "bend" for _, _, d in plain.graph.edges(data=True))
    assert plain.family_count("structural") == structural and plain.family_count("shear") == shear
    assert plain.n_springs == structural + shear
    bent = build_model(_load(tmp_path, bend=True))
    assert bent.family_count("bend") == bend and bent.n_springs == structural + shear + bend


@pytest.mark.parametrize("method", ["forward_euler", "symplectic_euler", "linear", "fuzzy"])
def test_steppers_without_jacobian_never_assemble_one(tmp_path, monkeypatch, method):
    from fuzzycloth.plant import forces
    from fuzzycloth.scene.run import simulate
    monkeypatch.setattr(forces, "spring_jacobian", _boom)
    monkeypatch.setattr(forces, "total_jacobian", _boom)
    result = simulate(_load(tmp_path, method=method, plots="energy, strain"), progress=False)
    assert result.failure is None and len(result.step_seconds) == 20
    assert "_jacobian_pattern" not in vars(result.built.model)      # not even its sparsity pattern


@pytest.fixture(params=["numba", "numpy"])
def kernels(request):
    """Run the test on the compiled kernels and on the numpy reference (fuzzycloth.plant.kernels)."""
    from fuzzycloth.plant import kernels as K
    if request.param == "numba" and not K.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    with K.use(request.param):
        yield request.param


def test_implicit_euler_assembles_the_jacobian_once_per_step(tmp_path, monkeypatch, kernels):
    from fuzzycloth.plant import forces
    from fuzzycloth.plant import kernels as K
    from fuzzycloth.scene.run import simulate
    calls = []
    # the numpy step assembles through forces.spring_jacobian, the compiled one in kernels
    module, name = (forces, "spring_jacobian") if kernels == "numpy" else (K, "implicit_system")
    real = getattr(module, name)

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, counting)
    import dataclasses
    from fuzzycloth.scene.build import build
    scene = _load(tmp_path, method="implicit_euler", steps=13)
    built = build(scene)
    steps_taken = []

    def stepper(model, state, dt, _step=built.stepper):
        steps_taken.append(1)
        return _step(model, state, dt)

    result = simulate(scene, progress=False, built=dataclasses.replace(built, stepper=stepper))
    assert result.failure is None
    # the run takes its 13 steps plus one untimed warm-up step (JIT) whose result it drops
    assert len(steps_taken) == 14
    assert len(calls) == len(steps_taken)
    if kernels == "numpy":
        assert "_jacobian_pattern" in vars(result.built.model)


@pytest.mark.parametrize("method", ["symplectic_euler", "fuzzy"])
def test_reference_none_never_integrates_a_reference(tmp_path, monkeypatch, method):
    import fuzzycloth.plant as plant
    import fuzzycloth.plant.reference as reference
    monkeypatch.setattr(plant, "reference_solution", _boom)
    monkeypatch.setattr(reference, "reference_solution", _boom)
    monkeypatch.setattr(reference, "solve_ivp", _boom)
    monkeypatch.setattr(reference, "ReferenceIntegrator", _boom)
    s = _run(_load(tmp_path, method=method, reference="none"), tmp_path)
    assert s["error"] is None
    # the patch is live: a declared reference reaches it
    with pytest.raises(AssertionError, match="does not declare"):
        _run(_load(tmp_path, method=method, reference="DOP853"), tmp_path)


def _count_total_force(monkeypatch, kernels="numpy"):
    """Count every call of plant.forces.total_force, whichever module's name for it is used;
    on the compiled kernels, every force evaluation (fused steps and total_force alike) goes
    through plant.kernels.external once, so that is counted instead."""
    from fuzzycloth.plant import forces
    from fuzzycloth.plant import kernels as K
    calls = []
    if kernels == "numba":
        real_external = K.external

        def counting_external(*args, **kwargs):
            calls.append(1)
            return real_external(*args, **kwargs)

        monkeypatch.setattr(K, "external", counting_external)            # the callers outside the kernels
        monkeypatch.setattr(K.terms, "external", counting_external)      # and the kernels' own
        return calls
    real = forces.total_force

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    patched = []
    for name, module in list(sys.modules.items()):
        if name.startswith("fuzzycloth") and getattr(module, "total_force", None) is real:
            monkeypatch.setattr(module, "total_force", counting)
            patched.append(name)
    assert "fuzzycloth.plant.forces" in patched
    return calls


@pytest.mark.parametrize("method", ["symplectic_euler", "forward_euler", "linear", "fuzzy"])
@pytest.mark.parametrize("quantities, per_step", [
    ("position, velocity, displacement, effective_force", 1),
    ("position, force", 2),          # asking for the force probe costs one more evaluation per step
])
def test_force_evaluations_per_step(tmp_path, monkeypatch, method, quantities, per_step, kernels):
    from fuzzycloth.scene.build import build
    from fuzzycloth.scene.run import simulate
    scene = _load(tmp_path, method=method, quantities=quantities, steps=17, plots="energy, strain")
    built = build(scene)                       # the fuzzy evaluator is built before counting starts
    calls = _count_total_force(monkeypatch, kernels)
    result = simulate(scene, progress=False, built=built)
    assert result.failure is None
    if kernels == "numba":
        # in compiled blocks (fuzzycloth.scene.blocks) the steps evaluate their forces inside the
        # block, which reads the external forces once (and once when the run sets it up), and the
        # force probe is the force the step computed: no evaluation of its own
        assert 1 < len(calls) <= 3
        return
    # per_step in each of the 17 steps, plus the stepper's own one in the untimed warm-up step
    assert len(calls) == per_step * 17 + 1
