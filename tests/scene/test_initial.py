"""The `initial` section: a scene that starts stretched, moving, or with nodes displaced.

Positions: the rest grid stretched by s_i along axis_i and s_j along axis_j about the
centroid of the nodes pinned at t = 0 (the grid's centre if none is), then `displace`
added; rest lengths stay those of the unstretched grid. Velocity on every free node.
"""
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.plant import STEPPERS
from fuzzycloth.plant.diagnostics import strain
from fuzzycloth.scene.build import build
from fuzzycloth.scene.config import load_scene

ROOT = Path(__file__).resolve().parents[2]

CLOTH = """\
format: fuzzycloth/scene
version: 1
name: start
cloth: {{grid: [{rows}, {cols}], spacing: 0.1, mass: 0.3, origin: [1, 2, 3], axis_i: [0, -1, 0], axis_j: [1, 0, 0.5]}}
springs: {{{springs}}}
{forces}
{pins}
stepper: {{method: {method}, dt: 0.01, steps: 3}}
probes: {{nodes: [[0, 0], [{last}, 0]], quantities: [position, velocity, displacement, effective_force]}}
initial: {initial}
"""
ALL = "structural: {stiffness: 180}, shear: {stiffness: 180}, bend: {stiffness: 180}"


def scene(tmp_path, initial, *, rows=4, cols=3, springs=ALL, forces="", pins="", method="symplectic_euler",
          overrides=()):
    p = tmp_path / "start.yaml"
    p.write_text(CLOTH.format(rows=rows, cols=cols, springs=springs, forces=forces, pins=pins, method=method,
                              last=rows - 1, initial=initial))
    return load_scene(p, list(overrides))


@pytest.mark.parametrize("s", [2.0, 1.5, 0.5, 1.0])
@pytest.mark.parametrize("shape, springs", [((6, 1), "structural: {stiffness: 180}"), ((4, 3), ALL)])
def test_stretched_free_cloth_starts_with_strain_stretch_minus_one(tmp_path, s, shape, springs):
    sc = scene(tmp_path, f"{{stretch: {s}}}", rows=shape[0], cols=shape[1], springs=springs)
    b = build(sc)
    np.testing.assert_allclose(strain(b.model, b.state.x), s - 1.0, rtol=0, atol=1e-12)
    # rest lengths are those of the unstretched grid; the rest shape itself is unchanged
    np.testing.assert_allclose(strain(b.model, b.model.rest_positions), 0.0, atol=1e-12)
    # free: stretched about the centre of the grid, which stays where it was
    np.testing.assert_allclose(b.state.x.mean(axis=0), b.model.rest_positions.mean(axis=0), atol=1e-12)


def test_per_axis_stretch_about_the_pins(tmp_path):
    """[2, 1] doubles the structural springs along i only; the pinned top edge, whose centroid is
    the centre of the stretch, stays where it was, and the pins are held there."""
    sc = scene(tmp_path, "{stretch: [2, 1]}", pins="pins: [{corner: top_left}, {corner: top_right}]",
               forces="forces: {gravity: [0, -9.81, 0]}")
    b = build(sc)
    m = b.model
    rows, cols = m.shape
    s = strain(m, b.state.x)
    fam = np.array(m.family_names)[m.spring_family]
    di = (m.spring_j - m.spring_i) // cols       # grid steps along i (0 for springs along j)
    along_i = (fam == "structural") & (di == 1)
    along_j = (fam == "structural") & (di == 0)
    np.testing.assert_allclose(s[along_i], 1.0, atol=1e-12)
    np.testing.assert_allclose(s[along_j], 0.0, atol=1e-12)
    np.testing.assert_allclose(s[fam == "shear"], np.sqrt(4 * 1 + 1) / np.sqrt(2) - 1, atol=1e-12)  # axes are orthogonal
    top = np.arange(cols)                          # row i = 0: the pins' row
    np.testing.assert_allclose(b.state.x[top], m.rest_positions[top], atol=1e-12)
    np.testing.assert_allclose(b.state.x[-1] - m.rest_positions[-1], 3 * 0.1 * np.array([0, -1, 0]), atol=1e-12)


def test_uniform_stretch_moves_the_pins_apart_and_they_are_held_there(tmp_path):
    sc = scene(tmp_path, "{stretch: 2.0}", pins="pins: [{corner: top_left}, {corner: top_right}]",
               forces="forces: {gravity: [0, -9.81, 0]}")
    b = build(sc)
    pinned = b.model.pinned_mask(0.0)
    assert not np.allclose(b.state.x[pinned], b.model.rest_positions[pinned])
    np.testing.assert_allclose(b.state.x[pinned].mean(axis=0), b.model.rest_positions[pinned].mean(axis=0), atol=1e-12)
    for method, stepper in STEPPERS.items():
        state = b.state
        for _ in range(5):
            state = stepper(b.model, state, sc.dt)
        assert np.array_equal(state.x[pinned], b.state.x[pinned]), method
        assert not np.allclose(state.x[~pinned], b.state.x[~pinned]), method     # the rest does move


def test_pin_released_at_zero_is_not_a_centre(tmp_path):
    sc = scene(tmp_path, "{stretch: [3, 1]}", pins="pins: [{node: [3, 0], release_at: 0}]")
    b = build(sc)
    # no node is pinned at t = 0: the stretch is about the grid's centre, row 1.5
    np.testing.assert_allclose(b.state.x.mean(axis=0), b.model.rest_positions.mean(axis=0), atol=1e-12)


def test_velocity_on_free_nodes_and_effective_force(tmp_path):
    sc = scene(tmp_path, "{velocity: [10, 0, -2]}", pins="pins: [{corner: top_left}]")
    b = build(sc)
    pinned = b.model.pinned_mask(0.0)
    assert pinned.sum() == 1
    np.testing.assert_array_equal(b.state.v[~pinned], np.tile([10.0, 0.0, -2.0], ((~pinned).sum(), 1)))
    np.testing.assert_array_equal(b.state.v[pinned], 0.0)
    np.testing.assert_array_equal(b.state.x, b.model.rest_positions)
    # the effective force a step would have left behind: dx = f_eff dt^2/m is the motion at v
    np.testing.assert_allclose(b.state.f_eff, 0.3 * b.state.v / 0.01)


@pytest.mark.parametrize("method", sorted(STEPPERS) + ["linear"])
def test_first_step_moves_a_thrown_cloth_by_v_dt(tmp_path, method):
    """A free cloth at rest shape with no force: every stepper moves it by v0 dt in one step
    (for implicit Euler because a rigid translation is in the null space of the stiffness)."""
    v0 = np.array([10.0, -3.0, 0.5])
    sc = scene(tmp_path, "{velocity: [10, -3, 0.5]}", method=method)
    b = build(sc)
    new = b.stepper(b.model, b.state, sc.dt)
    np.testing.assert_allclose(new.x - b.state.x, np.tile(v0 * 0.01, (b.model.n_nodes, 1)), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(new.v, np.tile(v0, (b.model.n_nodes, 1)), rtol=1e-12)


def test_displaced_nodes(tmp_path):
    sc = scene(tmp_path, "{stretch: 1.5, displace: [{node: [2, 1], by: [0, 0, 0.05]}, {node: [0, 0], by: [0.01, 0, 0]}]}")
    b = build(sc)
    plain = build(scene(tmp_path, "{stretch: 1.5}"))
    d = b.state.x - plain.state.x
    expect = np.zeros_like(d)
    expect[2 * 3 + 1] = [0, 0, 0.05]
    expect[0] = [0.01, 0, 0]
    np.testing.assert_allclose(d, expect, atol=1e-15)
    assert sc.initial.displace[0].node == (2, 1) and sc.initial.displace[0].by == (0.0, 0.0, 0.05)


def test_reference_starts_from_the_initial_state(tmp_path):
    """A thrown, stretched cloth with no forces but its springs: the reference solution keeps
    the centre of mass moving at v0 exactly (momentum is conserved), and its springs pull it back."""
    from fuzzycloth.plant import reference_solution
    sc = scene(tmp_path, "{stretch: 1.2, velocity: [1, 0, 0]}")
    b = build(sc)
    ref = reference_solution(b.model, b.state, [0.0, 0.05], rtol=1e-11, atol=1e-13)
    com = ref.positions.mean(axis=1)
    np.testing.assert_allclose(com[1] - com[0], [0.05, 0, 0], atol=1e-9)
    assert strain(b.model, ref.positions[1]).max() < 0.2 - 1e-6       # the springs have started to contract


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_thrown_and_stretched_through_the_cli(tmp_path):
    """'Started stretched to twice its rest length' and 'thrown at 10 m/s' declared with --set;
    the initial velocity is in probes.csv's first row and the first step's displacement."""
    p = tmp_path / "start.yaml"
    p.write_text(CLOTH.format(rows=4, cols=3, springs=ALL, forces="", pins="", method="symplectic_euler", last=3,
                              initial="{}"))
    out = tmp_path / "out"
    r = _cli("run", p, "-o", out, "--quiet", "--set", "initial.stretch=2", "--set", "initial.velocity=[10, 0, 0]",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "probes.csv").open()))
    assert float(rows[0]["velocity_3_0_x"]) == 10.0 and float(rows[0]["displacement_3_0_x"]) == 0.0
    assert float(rows[0]["max_strain"]) == pytest.approx(1.0, abs=1e-12)
    # step 1 is symplectic Euler from that state: dx = (v0 + F/m dt) dt, F the stretched springs' pull
    from fuzzycloth.plant.forces import total_force
    b = build(load_scene(p, ["initial.stretch=2", "initial.velocity=[10, 0, 0]"]))
    f = total_force(b.model, b.state.x, b.state.v, 0.0)[3 * 3]
    assert np.linalg.norm(f) > 1.0
    expect = (np.array([10.0, 0, 0]) + f / 0.3 * 0.01) * 0.01
    got = [float(rows[1][f"displacement_3_0_{c}"]) for c in "xyz"]
    np.testing.assert_allclose(got, expect, rtol=1e-8)
    s = json.loads((out / "summary.json").read_text())
    assert s["overrides"] == ["initial.stretch=2", "initial.velocity=[10, 0, 0]"]


@pytest.mark.parametrize("option, expect", [
    ("initial.stretch=0", "initial/stretch must be > 0, got 0"),
    ("initial.stretch=-1.5", "initial/stretch must be > 0, got -1.5"),
    ("initial.stretch=.nan", "nan is not allowed here; numbers must be finite"),
    ("initial.stretch=[2, -1]", "initial/stretch/1 must be > 0, got -1"),
    ("initial.velocity=[1, .inf, 0]", "inf is not allowed here; numbers must be finite"),
    ("initial.displace=[{node: [4, 0], by: [0, 0, 1]}]", "displaced node [4, 0] is outside the 4 x 3 grid"),
    ("initial.displace.0.node=[0, 3]", "displaced node [0, 3] is outside the 4 x 3 grid"),
    ("initial.spin=1", "unknown key 'spin'"),
])
def test_bad_initial_values_from_the_command_line(tmp_path, option, expect):
    p = tmp_path / "start.yaml"
    p.write_text(CLOTH.format(rows=4, cols=3, springs=ALL, forces="", pins="", method="symplectic_euler", last=3,
                              initial="{displace: [{node: [1, 1], by: [0, 0, 0.01]}]}"))
    out = tmp_path / "out"
    out.mkdir()
    r = _cli("run", p, "-o", out, "--quiet", "--set", option, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"--set {option}: ") and expect in lines[0], lines
    assert list(out.iterdir()) == []
