"""Every panel of control_curves.png carries its own x tick labels, also one with no panel below
it (sharex=True would hide them there)."""
import numpy as np

from fuzzycloth.study import report


def test_every_panel_has_x_tick_labels(tmp_path, monkeypatch):
    kept = {}

    def keep(fig, path):
        fig.canvas.draw()
        kept["axes"] = [ax for ax in fig.axes if ax.get_visible()]
        fig.savefig(path, dpi=60)
        kept["png"] = path
        return path

    monkeypatch.setattr(report, "_save", keep)
    designs = ["a", "b", "c", "d", "e"]           # 2 rows of 3: the third panel of row 1 has none below it
    f = np.linspace(-30, 30, 61)
    curves = {d: (f, f * (1 + k) * 1e-4) for k, d in enumerate(designs)}
    dep = {d: (0.1, 0.0) for d in designs}
    report._control_curves(designs, curves, dep, f, f * 1e-4, 0.01, 0.3, tmp_path / "control_curves.png")
    assert len(kept["axes"]) == 5
    for ax in kept["axes"]:
        labels = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        assert labels, ax.get_title()
        assert ax.get_xlabel() or any(other is not ax and other.get_position().x0 == ax.get_position().x0
                                      and other.get_position().y0 < ax.get_position().y0 for other in kept["axes"])
