"""The two-input grid table (fuzzycloth.fuzzy.grid) against plain skfuzzy.

tipper_small.yaml (product / probabilistic sum) is tabulated; tipper_small_mom.yaml (the same
rules, mom) has jumps along curves of the input plane and must keep the exact vectorised path.
Both are compared with the system written here by hand in plain skfuzzy, never through
fuzzycloth code.
"""
from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
from skfuzzy import control as ctrl

from fuzzycloth import limits
from fuzzycloth.fuzzy import grid as G
from fuzzycloth.fuzzy.evaluator import HELD_OUT, Evaluator
from fuzzycloth.fuzzy.evaluator_cache import cache_key
from fuzzycloth.signed_cache import cache_dir, checksum, install_secret
from fuzzycloth.fuzzy.rulefile import load_rules

HERE = Path(__file__).resolve().parent
SMOOTH = HERE / "grid_rules" / "tipper_small.yaml"
MOM = HERE / "grid_rules" / "tipper_small_mom.yaml"
ROOT = HERE.parents[1]


def tipper_skfuzzy(defuzzify: str) -> ctrl.ControlSystem:
    """grid_rules/tipper_small*.yaml by hand in plain skfuzzy."""
    service = ctrl.Antecedent(np.linspace(0, 10, 101), "service")
    food = ctrl.Antecedent(np.linspace(0, 10, 101), "food")
    tip = ctrl.Consequent(np.linspace(0, 30, 301), "tip", defuzzify_method=defuzzify)
    for label, mean in (("poor", 0), ("good", 5), ("excellent", 10)):
        service[label] = fuzz.gaussmf(service.universe, mean, 1.5)
    food["rancid"] = fuzz.trapmf(food.universe, [0, 0, 1, 3])
    food["delicious"] = fuzz.trapmf(food.universe, [7, 9, 10, 10])
    tip["cheap"] = fuzz.trimf(tip.universe, [0, 5, 10])
    tip["average"] = fuzz.trimf(tip.universe, [10, 15, 20])
    tip["generous"] = fuzz.trimf(tip.universe, [20, 25, 30])
    ops = dict(and_func=np.multiply, or_func=lambda a, b: a + b - a * b)
    return ctrl.ControlSystem([
        ctrl.Rule(service["poor"] | food["rancid"], tip["cheap"], **ops),
        ctrl.Rule(service["good"], tip["average"], **ops),
        ctrl.Rule(service["excellent"] | food["delicious"], tip["generous"], **ops),
    ])


@pytest.fixture(scope="module")
def smooth():
    return Evaluator(load_rules(SMOOTH), path="grid")


@pytest.fixture(scope="module")
def mom():
    return Evaluator(load_rules(MOM), path="grid")


def unseen_points(table, n: int, seed: int) -> dict:
    """Points no probe and no node of the grid used: uniform ones, ones at random places inside
    random cells, and the floats adjacent to random grid lines (the other input uniform)."""
    rng = np.random.default_rng(seed)
    xs, ys = table.xs, table.ys
    i = rng.integers(0, len(xs) - 1, n)
    j = rng.integers(0, len(ys) - 1, n)
    fx, fy = rng.uniform(0.05, 0.95, n), rng.uniform(0.05, 0.95, n)
    k = rng.integers(1, len(xs) - 1, n)
    m = rng.integers(1, len(ys) - 1, n)
    sx = np.r_[rng.uniform(0, 10, n), xs[i] + fx * (xs[i + 1] - xs[i]),
               np.nextafter(xs[k], rng.choice([-np.inf, np.inf], n)), rng.uniform(0, 10, n)]
    sy = np.r_[rng.uniform(0, 10, n), ys[j] + fy * (ys[j + 1] - ys[j]),
               rng.uniform(0, 10, n), np.nextafter(ys[m], rng.choice([-np.inf, np.inf], n))]
    return {"service": sx, "food": sy}


# --- lookup ---------------------------------------------------------------------------------
def test_numba_lookup_equals_numpy_lookup():
    rng = np.random.default_rng(5)
    xs = np.r_[-3.0, np.sort(rng.uniform(-3, 4, 60)), 4.0]
    ys = np.r_[0.0, np.sort(rng.uniform(0, 1, 45)), 1.0]
    values = rng.normal(size=(len(xs), len(ys)))
    qx = np.r_[rng.uniform(-3, 4, 5000), xs, np.nextafter(xs[1:-1], np.inf), np.full(len(ys), 4.0)]
    qy = np.r_[rng.uniform(0, 1, 5000), rng.uniform(0, 1, len(xs)), rng.uniform(0, 1, len(xs) - 2), ys]
    fast = G.bilinear_numba(xs, ys, values, qx, qy)
    plain = G.bilinear_numpy(xs, ys, values, qx, qy)
    assert G.HAVE_NUMBA
    np.testing.assert_array_equal(fast, plain)
    # at the nodes both give the node values; a bilinear function is reproduced everywhere
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    np.testing.assert_array_equal(G.bilinear_numba(xs, ys, values, gx.ravel(), gy.ravel()), values.ravel())
    f = lambda x, y: 1.5 - 2.0 * x + 0.25 * y + 3.0 * x * y        # noqa: E731
    got = G.bilinear_numba(xs, ys, f(gx, gy), qx, qy)
    np.testing.assert_allclose(got, f(qx, qy), rtol=0, atol=1e-12)


# --- a tabulated rule base ------------------------------------------------------------------
def test_grid_agrees_with_hand_built_skfuzzy_within_its_claim(smooth, sk):
    ev = smooth
    assert ev.path == "grid", ev.build_info.get("grid_refused")
    bound = ev.deviation.bound["tip"]
    assert ev.deviation.bound_rel["tip"] <= G.GRID_BOUND
    assert ev.deviation.path == "grid" and ev.exact_deviation.path == "exact"
    x = unseen_points(ev.grid_table, 300, seed=4242)
    got = ev(**x)["tip"]
    ref = sk(tipper_skfuzzy("centroid"), x)["tip"]
    err = np.abs(got - ref)
    assert err.max() <= bound, (err.max(), bound, {k: v[np.argmax(err)] for k, v in x.items()})
    # a grid, not the exact path: the comparison above is of an approximation
    assert err.max() > 1e-9 * 30
    # the evaluator's batch goes through the compiled lookup, equal to the plain one
    plain = ev.grid_table.evaluate({k: np.clip(v, 0, 10) for k, v in x.items()}, lookup=G.bilinear_numpy)["tip"]
    np.testing.assert_array_equal(got, plain)


def test_grid_lines_hold_every_breakpoint(smooth):
    xs, ys = smooth.grid_table.xs, smooth.grid_table.ys
    for p in (0.0, 1.0, 3.0, 7.0, 9.0, 10.0):        # the trapmf breakpoints of food
        assert p in ys
    for p in (0.0, 5.0, 10.0):                       # the gaussmf centres of service
        assert p in xs


# --- a refused rule base --------------------------------------------------------------------
def test_mom_two_inputs_is_refused_and_keeps_the_exact_path(mom, sk):
    ev = mom
    assert ev.path == "exact"
    note = ev.build_info["grid_refused"]
    refused = ev.build_info["grid"]["refused_deviation"]
    assert refused["bound_rel"]["tip"] > G.GRID_BOUND and "exact vectorised path is used" in note
    assert f"{refused['max_rel']['tip']:.3g} measured against skfuzzy" in note
    # the exact path answers: skfuzzy's mom to rounding, at points the build never saw
    x = unseen_points(G.GridTable(("service", "food"), np.linspace(0, 10, 41), np.linspace(0, 10, 41), {}), 200, 7)
    got = ev(**x)["tip"]
    ref = sk(tipper_skfuzzy("mom"), x)["tip"]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * 30)
    # and the refusal is right: the refined grid, looked up where the build measured its worst,
    # misses plain skfuzzy there by the recorded figure, more than GRID_BOUND of the range
    where = refused["worst_input"]["tip"]
    xs, ys, V, _, _ = G.refine(ev, ev.exact.ranges, {"tip": G.grid_tolerance("mom")},
                                 int(limits.TABLE_GRID_POINTS.value))
    p = {k: np.array([v]) for k, v in where.items()}
    miss = abs(G.bilinear_numpy(xs, ys, V[0], p["service"], p["food"])[0] - sk(tipper_skfuzzy("mom"), p)["tip"][0])
    assert miss == pytest.approx(refused["max_abs"]["tip"], rel=1e-9)
    assert miss > G.GRID_BOUND * 30


def test_rules_show_says_which_path_and_why(smooth, mom):
    env = dict(os.environ, PYTHONPATH=str(ROOT))

    def show(path):
        r = subprocess.run([sys.executable, "-m", "fuzzycloth", "rules", "show", str(path), "--quiet", "--grid-table"],
                           capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        return r.stdout
    out = show(SMOOTH)
    assert "grid of the exact vectorised path, interpolated bilinearly" in out and "(grid;" in out
    out = show(MOM)
    assert re.search(r"not tabulated: the \d+ x \d+ grid's deviation bound \S+ of the range \('tip': \S+ measured "
                     r"against skfuzzy at service = ", out), out
    assert "(exact;" in out


# --- the cache ----------------------------------------------------------------------------
def _entry(ev) -> Path | None:
    d = cache_dir()
    return None if d is None else d / f"{G.grid_key(cache_key(ev, HELD_OUT))}.npz"


def test_grid_is_cached_signed_and_checked(smooth, tmp_path, monkeypatch):
    src = _entry(smooth)
    if src is None or not src.exists():
        pytest.skip("the evaluator cache is off")
    (tmp_path / "cache").mkdir()
    for name in ("secret.key", f"{cache_key(smooth, HELD_OUT)}.npz", src.name):   # the key and both entries
        shutil.copy2(src.parent / name, tmp_path / "cache" / name)
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path / "cache"))
    again = Evaluator(load_rules(SMOOTH), path="grid")
    assert again.path == "grid" and again.build_info["grid"]["cached"]
    x = unseen_points(smooth.grid_table, 50, seed=1)
    np.testing.assert_array_equal(again(**x)["tip"], smooth(**x)["tip"])
    entry = _entry(again)
    with np.load(entry) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    meta = str(arrays.pop("meta"))
    arrays.pop("checksum")
    arrays["gv_tip"][0, 0] += 0.5                     # an edited corner node
    secret = install_secret(entry.parent, create=False)

    def write(signed_with):
        np.savez(entry, meta=np.array(meta), checksum=np.array(checksum(entry.stem, meta, arrays, signed_with)),
                 **arrays)
    write(b"\0" * 32)                                 # not this install's key: the HMAC fails
    found, rejected = G.load(again, entry.stem)
    assert found is None and "checksum" in rejected
    assert not entry.exists()
    write(secret)                                     # signed with the install's own key: the spot check
    found, rejected = G.load(again, entry.stem)
    assert found is None and "not the exact path's value" in rejected
    assert not entry.exists()


def test_a_refusal_is_cached_too(mom):
    entry = _entry(mom)
    if entry is None or not entry.exists():
        pytest.skip("the evaluator cache is off")
    again = Evaluator(dataclasses.replace(mom.spec), path="grid")
    assert again.path == "exact" and again.build_info["grid"]["cached"]
    assert again.build_info["grid_refused"] == mom.build_info["grid_refused"]


GAPPED = """\
format: fuzzycloth/rules
version: 1
name: gapped
inputs:
  a:
    universe: [0, 1]
    points: 21
    terms: {lo: {shape: trimf, params: [0, 0, 0.4]}, hi: {shape: trimf, params: [0.6, 1, 1]}}
  b:
    universe: [0, 1]
    points: 21
    terms: {mid: {shape: trimf, params: [-1, 0.5, 2]}}
outputs:
  y:
    universe: [0, 1]
    points: 21
    no_fire: 0.5
    terms: {small: {shape: trimf, params: [0, 0, 1]}, big: {shape: trimf, params: [0, 1, 1]}}
rules:
  - if a is lo and b is mid then y is small
  - if a is hi then y is big
"""


def test_a_no_fire_region_keeps_the_exact_path():
    spec = load_rules("gapped.yaml", text=GAPPED)
    ev = Evaluator(spec, path="grid", use_cache=False, held_out=100)
    assert ev.path == "exact"
    assert ev.build_info["grid_refused"].startswith("no rule of 'y' fires where a in [")
    got = ev(a=np.array([0.5, 0.45, 0.2]), b=np.array([0.3, 0.9, 0.5]))["y"]
    assert got[0] == 0.5 and got[1] == 0.5 and got[2] != 0.5        # no_fire inside the gap only


def test_grid_progress_bar_only_moves_forward(monkeypatch):
    """One bar for the grid (after the evaluator's own): its total never grows, its fraction
    never falls, it ends full."""
    from tqdm import tqdm
    seen = []

    class Recording(tqdm):
        def update(self, n=1):
            r = super().update(n)
            seen.append((self.n, self.total))
            return r

        def refresh(self, *a, **k):
            seen.append((self.n, self.total))
            return super().refresh(*a, **k)

    def bar(spec, upper, limit):
        b = Recording(total=upper, file=open(os.devnull, "w"))
        b.limit = limit
        return b
    monkeypatch.setattr(G, "_grid_bar", bar)
    monkeypatch.setenv(limits.TABLE_GRID_POINTS.env, "3000")       # a small grid: a quick build
    ev = Evaluator(load_rules(SMOOTH), path="grid", use_cache=False, held_out=200, progress=True)
    assert ev.build_info["grid"]["points"] <= 3000 and len(seen) >= 3
    totals = [t for _, t in seen]
    fractions = [n / t for n, t in seen]
    assert all(b <= a for a, b in zip(totals, totals[1:])), totals
    assert all(b >= a - 1e-12 for a, b in zip(fractions, fractions[1:])), fractions
    assert seen[-1][0] == seen[-1][1]


def test_a_grid_evaluator_pickles_and_stays_read_only(smooth):
    import pickle
    again = pickle.loads(pickle.dumps(smooth))
    x = unseen_points(smooth.grid_table, 40, seed=3)
    np.testing.assert_array_equal(again(**x)["tip"], smooth(**x)["tip"])
    assert again.path == "grid"
    for a in (again.grid_table.xs, again.grid_table.ys, *again.grid_table.values.values()):
        assert not a.flags.writeable


def test_auto_keeps_two_inputs_on_the_exact_path_unless_a_grid_is_asked_for():
    """A grid costs seconds of the exact path to build: `auto` does not build one for two
    inputs (a small evaluation would wait for it); `path="grid"` and `--grid-table` do."""
    ev = Evaluator(load_rules(SMOOTH), use_cache=False, held_out=50)
    assert ev.path == "exact" and "grid" not in ev.build_info
    with pytest.raises(ValueError, match="two inputs"):
        Evaluator(load_rules(Path(__file__).parents[1] / "fuzz" / "generated_breakers" / "rules" /
                             "claim_excess_lom_wide_input.yaml"), path="grid")
