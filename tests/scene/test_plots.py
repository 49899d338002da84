"""The pictures of a run: drawn on the Agg canvas without pyplot, each rendered once, and the same
pixels as the plain pyplot figure saved with savefig."""
from pathlib import Path

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

ROOT = Path(__file__).resolve().parents[2]


def _pixels(path):
    from PIL import Image
    return np.asarray(Image.open(path).convert("RGBA"))


def _draw(fig):
    """A figure like a run's: two 2-D panels sharing x (legend, suptitle) and a 3-D one."""
    t = np.linspace(0.0, 1.0, 50)
    ax1 = fig.add_subplot(3, 1, 1)
    ax2 = fig.add_subplot(3, 1, 2, sharex=ax1)
    ax1.plot(t, np.sin(7 * t), label="(8,7) x")
    ax1.plot(t, np.cos(7 * t), ls=(0, (2, 2)), label="reference")
    ax1.legend(fontsize=7, ncol=4, loc="best")
    ax2.plot(t, 1e-3 * t ** 2, "x", color="red", label="failing step")
    ax2.set_ylabel("displacement")
    ax3 = fig.add_subplot(3, 1, 3, projection="3d")
    g = np.meshgrid(np.arange(4.0), np.arange(3.0))
    ax3.plot_wireframe(g[0], g[1], np.sin(g[0] + g[1]), lw=0.6)
    ax3.set_title("t = 0.5 s", fontsize=9)
    fig.suptitle("paper_flag: fuzzy (paper.yaml), dt = 0.01", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return fig


def test_new_figure_saved_by_save_png_has_the_pixels_of_the_pyplot_figure(tmp_path):
    """The plain way (a pyplot figure, tight_layout, savefig) against ours (new_figure, tight_layout,
    save_png, which drops the layout placeholder tight_layout leaves)."""
    from fuzzycloth.figures import new_figure, pyplot, save_png
    plt = pyplot()
    plain = _draw(plt.figure(figsize=(6, 8)))
    plain.savefig(tmp_path / "plain.png", dpi=100, format="png")
    plt.close(plain)
    ours = _draw(new_figure(figsize=(6, 8)))
    assert ours.canvas.manager is None                  # not a pyplot figure: nothing to close
    save_png(ours, tmp_path / "ours.png")
    a, b = _pixels(tmp_path / "plain.png"), _pixels(tmp_path / "ours.png")
    assert a.shape == b.shape == (800, 600, 4)
    assert np.array_equal(a, b)


def test_save_png_renders_a_tight_figure_once(tmp_path, monkeypatch):
    """savefig of a figure left with tight_layout's placeholder engine draws it twice (once without
    rendering); save_png draws it once, and a pyplot figure is still closed afterwards."""
    from matplotlib.figure import Figure
    from fuzzycloth.figures import pyplot, save_png
    draws = []
    real = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, renderer: (draws.append(1), real(self, renderer))[1])
    plt = pyplot()
    fig = _draw(plt.figure(figsize=(6, 8)))
    assert fig.get_layout_engine() is not None          # what tight_layout leaves behind
    save_png(fig, tmp_path / "a.png")
    assert len(draws) == 1
    assert not plt.fignum_exists(fig.number)


def test_a_run_renders_each_of_its_figures_once(tmp_path, monkeypatch):
    """probes, energy, strain and cloth: four PNGs, four draws (none done twice)."""
    from matplotlib.figure import Figure
    from fuzzycloth.scene.config import load_scene
    from fuzzycloth.scene.run import run_scene
    draws = []
    real = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, renderer: (draws.append(1), real(self, renderer))[1])
    scene = load_scene(str(ROOT / "configs" / "paper_flag.yaml"),
                       ["stepper.method=symplectic_euler", "stepper.controller=null", "stepper.duration=0.1",
                        "outputs.cloth_times=[0.05, 0.1]", "outputs.plots=[probes, energy, strain, cloth]"])
    s = run_scene(scene, tmp_path / "out", progress=False)
    pngs = sorted(Path(f).name for f in s["files"] if f.endswith(".png"))
    assert pngs == ["cloth.png", "energy.png", "probes.png", "strain.png"]
    assert len(draws) == 4
