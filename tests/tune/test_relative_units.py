"""Rule files whose scales follow the scene (`unit: force_scale` on the input, `unit: dt2_over_m` on
the output): one file moves the cloth at its real speed at every dt and mass; a file with fixed
scales keeps meaning what it meant."""
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.scene.build import build
from fuzzycloth.scene.config import load_scene

ROOT = Path(__file__).resolve().parents[2]
FLAG = str(ROOT / "configs" / "paper_flag.yaml")

RELATIVE = """\
format: fuzzycloth/rules
version: 1
name: rel_identity
inputs:
  f:
    universe: [-20, 20]
    points: 401
    unit: force_scale
    family: {labels: [NB, NM, NS, ZE, PS, PM, PB], shape: trimf, span: [-18, 18]}
outputs:
  d:
    universe: [-20, 20]
    points: 401
    unit: dt2_over_m
    family: {labels: [NB, NM, NS, ZE, PS, PM, PB], shape: trimf, span: [-18, 18]}
rules:
  - if f is NB then d is NB
  - if f is NM then d is NM
  - if f is NS then d is NS
  - if f is ZE then d is ZE
  - if f is PS then d is PS
  - if f is PM then d is PM
  - if f is PB then d is PB
"""


@pytest.fixture(scope="module")
def relative(tmp_path_factory):
    p = tmp_path_factory.mktemp("rules") / "rel.yaml"
    p.write_text(RELATIVE)
    return str(p)


def _scene(rules, *more):
    return load_scene(FLAG, [f"stepper.controller.rules={rules}", "stepper.controller.input=f",
                             "stepper.controller.output=d", "reference.method=none", *more])


@pytest.mark.parametrize("dt,mass", [(0.005, 0.3), (0.01, 0.3), (0.03, 0.3), (0.01, 2.0), (0.05, 0.05)])
def test_relative_design_has_the_real_speed_at_every_dt_and_mass(relative, dt, mass):
    b = build(_scene(relative, f"stepper.dt={dt}", f"cloth.mass={mass}"))
    assert b.calibration["ratio"] == pytest.approx(1.0, abs=0.01)


def test_fixed_scale_file_is_unchanged():
    paper = str(ROOT / "rules" / "paper.yaml")
    at = {dt: build(load_scene(FLAG, [f"stepper.dt={dt}", "reference.method=none"])).calibration["ratio"]
          for dt in (0.01, 0.02)}
    assert at[0.01] == pytest.approx(1.0, abs=0.01)          # the paper's slope is dt^2/m at dt 0.01, m 0.3
    assert at[0.02] == pytest.approx(0.25, abs=0.01)         # and a quarter of it at dt 0.02
    assert load_rules(paper).variable("effective_force").unit is None


def test_unequal_masses_scale_each_node_by_its_own_mass(relative):
    b = build(_scene(relative, "stepper.dt=0.01", "cloth.heavy_nodes=[{node: [17, 15], mass: 3.0}]"))
    f = np.zeros((b.model.n_nodes, 3))
    f[:, 0] = 2.0                                     # well inside the linear part of the curve
    dx = b.controller.act(f, 0.01)[:, 0]
    gain = dx / f[:, 0] / (0.01 ** 2 / b.model.mass)  # per node, against that node's dt^2/m
    heavy = int(np.argmax(b.model.mass))
    assert b.model.mass[heavy] == pytest.approx(3.0)
    assert np.ptp(gain) < 1e-9 * gain[0]              # the same curve at every node ...
    assert dx[heavy] == pytest.approx(dx[0] * 0.3 / 3.0)  # ... so the heavy node moves 10x less


def test_unit_on_the_wrong_side_is_refused(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(RELATIVE.replace("unit: force_scale", "unit: dt2_over_m", 1))
    with pytest.raises(InputError) as e:
        load_rules(bad)
    assert "bad.yaml:8:" in str(e.value) and "force_scale" in str(e.value)
