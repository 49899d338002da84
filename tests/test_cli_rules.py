"""`rules show` (plain text, --json), `rules curve` (CSV), the evaluator's build progress, and
the explanation and system plots, through the real CLI."""
import csv
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "rules" / "paper.yaml"
TWO = ROOT / "tests" / "fuzzy" / "good_rules" / "two_inputs.yaml"


def cli(*args, cwd=ROOT, **env):
    e = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]), **env)
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=e)


def test_show_prints_no_python_dict_and_json_has_it_all(tmp_path):
    r = cli("rules", "show", "paper", cwd=tmp_path)     # by name, from another folder
    assert r.returncode == 0, r.stderr
    assert "{'" not in r.stdout and "': " not in r.stdout   # no repr of a dict
    assert "evaluator: skfuzzy's control curve sampled into a table" in r.stdout
    r = cli("rules", "show", PAPER, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["name"] == "paper" and [v["name"] for v in d["inputs"]] == ["effective_force"]
    assert len(d["rules"]) == 7 and d["outputs"][0]["defuzzify"] == "centroid"
    assert d["evaluator"]["path"] == d["evaluator"]["method"] == "table" and d["evaluator"]["deviation"]["max_rel"]["displacement"] < 1e-6
    assert len(d["coverage_gaps"]) == 2


def test_building_shows_a_bar_and_a_cache_hit_shows_nothing(tmp_path):
    cache = tmp_path / "cache"
    first = cli("rules", "show", TWO, FUZZYCLOTH_CACHE=str(cache))
    assert first.returncode == 0, first.stderr
    assert "building evaluator for two_inputs.yaml" in first.stderr and " evals" in first.stderr
    assert "built now" in first.stdout
    again = cli("rules", "show", TWO, FUZZYCLOTH_CACHE=str(cache))
    assert again.returncode == 0 and again.stderr == ""
    assert "loaded from the cache" in again.stdout
    quiet = cli("rules", "show", TWO, "--quiet", FUZZYCLOTH_CACHE="off")
    assert quiet.returncode == 0 and quiet.stderr == ""


def _rows(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_curve_one_input_is_the_evaluator_curve_and_matches_skfuzzy(tmp_path):
    out = tmp_path / "curve.csv"
    r = cli("rules", "curve", PAPER, "-o", out, "--points", 97)
    assert r.returncode == 0, r.stderr
    header, data = _rows(out.read_text())
    assert header == ["effective_force", "displacement"] and data.shape == (97, 2)
    np.testing.assert_allclose(data[:, 0], np.linspace(-36, 36, 97))
    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.rulefile import load_rules
    spec = load_rules(PAPER)
    inside = np.abs(data[:, 0]) < 36          # where a rule fires (the ends are no_fire)
    ref = compile_spec(spec).compute({"effective_force": data[inside, 0]})["displacement"]
    np.testing.assert_allclose(data[inside, 1], ref, atol=1e-6 * 0.024)
    assert np.all(data[~inside, 1] == 0.0)    # no_fire
    r = cli("rules", "curve", PAPER, "--points", 5)      # to standard output
    assert r.returncode == 0 and r.stdout.splitlines()[0] == "effective_force,displacement"
    assert len(r.stdout.splitlines()) == 6


def test_curve_two_inputs_is_a_grid_matching_skfuzzy(tmp_path):
    out = tmp_path / "grid.csv"
    r = cli("rules", "curve", TWO, "-o", out, "--points", 11)
    assert r.returncode == 0, r.stderr
    assert "a 11 x 11 grid (121 rows)" in r.stdout
    header, data = _rows(out.read_text())
    assert header == ["error", "rate", "action", "gain"] and data.shape == (121, 4)
    ea, ra = np.meshgrid(np.linspace(-1, 1, 11), np.linspace(-2, 2, 11), indexing="ij")
    np.testing.assert_allclose(data[:, 0], ea.ravel())      # first input slowest
    np.testing.assert_allclose(data[:, 1], ra.ravel())
    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.rulefile import load_rules
    ref = compile_spec(load_rules(TWO)).compute({"error": data[:, 0], "rate": data[:, 1]})
    np.testing.assert_allclose(data[:, 2], ref["action"], atol=1e-4 * 20)
    np.testing.assert_allclose(data[:, 3], ref["gain"], atol=1e-4 * 1)


def test_curve_rejects_bad_options_and_writes_nothing(tmp_path):
    out = tmp_path / "c.csv"
    r = cli("rules", "curve", PAPER, "-o", out, "--points", 1)
    assert r.returncode == 2 and "--points: 1" in r.stderr and not out.exists()
    r = cli("rules", "curve", PAPER, "-o", out, "--at", "x=1")
    assert r.returncode == 2 and "--at" in r.stderr and not out.exists()


def _capture(monkeypatch):
    import fuzzycloth.fuzzy.plot as plot
    figs = []

    def keep(fig, path, dpi=100):
        fig.canvas.draw()
        figs.append(fig)
        return Path(path)
    monkeypatch.setattr(plot, "save_png", keep)
    return plot, figs


def _overlap(a, b) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(w, 0) * max(h, 0)


def test_explanation_plot_is_labelled_and_its_legend_covers_nothing(monkeypatch, tmp_path):
    plot, figs = _capture(monkeypatch)
    from fuzzycloth.fuzzy.compile import compile_spec
    from fuzzycloth.fuzzy.explain import explain
    from fuzzycloth.fuzzy.rulefile import load_rules
    for f, inputs in ((PAPER, {"effective_force": 12.5}), (TWO, {"error": 0.3, "rate": 0.5})):
        spec = load_rules(f)
        plot.plot_explanation(spec, explain(compile_spec(spec), inputs), tmp_path / "why.png")
        fig = figs[-1]
        r = fig.canvas.get_renderer()
        for ax in fig.axes:
            assert ax.get_xlabel() and ax.get_ylabel()
            leg = ax.get_legend()
            assert leg is not None
            assert _overlap(leg.get_window_extent(r), ax.get_window_extent(r)) == 0
            assert ax.get_yscale() == "linear" and ax.get_xscale() == "linear"


def test_two_input_surface_is_large(monkeypatch, tmp_path):
    plot, figs = _capture(monkeypatch)
    from fuzzycloth.fuzzy.evaluator import Evaluator
    from fuzzycloth.fuzzy.rulefile import load_rules
    spec = load_rules(TWO)
    plot.plot_system(spec, Evaluator(spec), tmp_path / "two.png")
    fig = figs[-1]
    r = fig.canvas.get_renderer()
    fw, fh = fig.get_size_inches() * fig.dpi
    surfaces = [ax for ax in fig.axes if ax.get_title().startswith("control surface")]
    assert len(surfaces) == 2 * len(spec.outputs)    # a map and a 3-D view per output
    for ax in surfaces:
        box = ax.get_window_extent(r)
        assert box.width >= 0.3 * fw and box.height >= 0.12 * fh
    for ax in fig.axes:
        assert ax.get_yscale() != "log" or ax.get_ylim()[0] > 1e-12


@pytest.mark.parametrize("f", [PAPER, TWO])
def test_plot_and_explain_write_pictures_through_the_cli(f, tmp_path):
    r = cli("rules", "plot", f, "-o", tmp_path / "p.png", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    args = ["--input", "effective_force=12.5"] if f == PAPER else ["--input", "error=0.3", "--input", "rate=0.5"]
    r = cli("rules", "explain", f, *args, "-o", tmp_path / "why.png")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "why.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
