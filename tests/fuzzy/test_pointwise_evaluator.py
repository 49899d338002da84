"""Systems skfuzzy cannot hold (Sugeno, Tsukamoto, product implication, sum aggregation) in the
Evaluator, the CLI and a scene: tabulated against the pointwise reference with a measured bound,
refused by the skfuzzy compiler with a located message, and able to drive the cloth."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy import pointwise as pw
from fuzzycloth.fuzzy.compile import NotSkfuzzy, compile_spec
from fuzzycloth.fuzzy.evaluator import Evaluator
from fuzzycloth.fuzzy.rulefile import load_rules

ROOT = Path(__file__).resolve().parents[2]
SUGENO = ROOT / "rules" / "paper_sugeno.yaml"
PAPER = ROOT / "rules" / "paper.yaml"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("variant", ["sugeno", "product_sum"])
def test_table_holds_its_bound_against_the_pointwise_reference(variant):
    spec = load_rules(SUGENO) if variant == "sugeno" else replace(load_rules(PAPER), implication="product",
                                                                   aggregation="sum")
    ev = Evaluator(spec, use_cache=False)
    assert ev.pointwise and ev.path == "table"
    o = spec.outputs[0]
    x = np.random.default_rng(5).uniform(*spec.inputs[0].universe, 20000)
    ref = pw.evaluate(spec, {spec.inputs[0].name: x})[o.name]
    err = np.abs(ev(x) - ref)
    assert err.max() <= ev.deviation.bound[o.name], (err.max(), ev.deviation.bound[o.name])
    assert ev.deviation.bound_rel[o.name] < 1e-5


def test_the_skfuzzy_compiler_refuses_a_system_it_cannot_hold():
    with pytest.raises(NotSkfuzzy) as e:
        compile_spec(load_rules(SUGENO))
    assert ("paper_sugeno.yaml: this sugeno system is not compiled to skfuzzy (skfuzzy is Mamdani only, with min "
            "implication and max aggregation)") in str(e.value)
    with pytest.raises(InputError, match="this file asks for implication product"):
        compile_spec(replace(load_rules(PAPER), implication="product"))
    with pytest.raises(ValueError, match="not built with skfuzzy"):
        Evaluator(load_rules(SUGENO), build_with="skfuzzy", use_cache=False)


def test_rules_show_says_it_is_not_compiled_to_skfuzzy():
    r = _cli("rules", "show", SUGENO, "--quiet")
    assert r.returncode == 0, r.stderr
    assert ("system: sugeno, not compiled to skfuzzy (skfuzzy is Mamdani only, with min implication and max "
            "aggregation): evaluated by fuzzycloth's pointwise evaluator") in r.stdout
    assert "max |evaluator - the pointwise reference|" in r.stdout and "claimed bound" in r.stdout
    r = _cli("rules", "explain", SUGENO, "--input", "effective_force=3")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "paper_sugeno.yaml: this sugeno system is not compiled to skfuzzy" in r.stderr


def test_a_sugeno_file_drives_the_cloth():
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_case
    scene = load_scene(ROOT / "configs" / "paper_flag.yaml", [
        "stepper.duration=0.3", "reference.method=none", "outputs.plots=[]", "outputs.cloth_times=[]",
        "forces.wind.force=[0.2,0,0]", f"stepper.controller.rules={SUGENO}"])
    r = run_case(scene)
    assert r["outcome"] == "ok", r["outcome_reason"]
    assert r["time_scale"] == pytest.approx(1.0, rel=0.05)
    assert r["failure"] is None


def test_no_fire_nan_is_refused_where_the_cloth_needs_a_number(tmp_path):
    p = tmp_path / "nan.yaml"
    p.write_text(SUGENO.read_text().replace("no_fire: 0.0 ", "no_fire: nan "))
    r = _cli("run", ROOT / "configs" / "paper_flag.yaml", "--set", f"stepper.controller.rules={p}",
             "--set", "stepper.duration=0.02", "-o", tmp_path / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"{p}:24:3: output 'displacement' says 'no_fire: nan', but a cloth controller needs a number" in r.stderr
    r = _cli("rules", "show", p, "--quiet")     # evaluation accepts it
    assert r.returncode == 0, r.stderr


def test_rules_plot_draws_a_sugeno_file(tmp_path):
    out = tmp_path / "s.png"
    r = _cli("rules", "plot", SUGENO, "-o", out, "--quiet")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
