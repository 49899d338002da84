"""Pictures of a fuzzy system: membership functions, control surface, an explanation.
matplotlib is imported here only, when a picture is asked for."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..figures import pyplot as _pyplot, save_png
from .evaluator import Evaluator
from .explain import Explanation
from .inference import Prepared
from .spec import FuzzySystemSpec


def _peak(grid: np.ndarray, mf: np.ndarray) -> float:
    top = np.flatnonzero(mf >= mf.max() - 1e-12)
    return float(0.5 * (grid[top[0]] + grid[top[-1]]))


def plot_system(spec: FuzzySystemSpec, evaluator: Evaluator, path: str | Path) -> Path:
    """Membership functions of every variable, and the control surface (a curve for one
    input; for two, a full-width row per output with a map and a 3-D view; for more, the
    surface over the first two at the others' centres)."""
    plt = _pyplot()
    prep = Prepared(spec)
    variables = spec.inputs + spec.outputs
    cols = 2
    one = len(spec.inputs) == 1
    panels = len(variables) + (len(spec.outputs) if one else 0)
    mf_rows = (panels + 1) // 2
    surf_rows = 0 if one else len(spec.outputs)
    heights = [3.4] * mf_rows + [5.6] * surf_rows
    fig = plt.figure(figsize=(6.0 * cols, sum(heights) + 0.6))
    gs = fig.add_gridspec(mf_rows + surf_rows, cols, height_ratios=heights)
    k = 0

    def next_cell():
        nonlocal k
        ax = fig.add_subplot(gs[k // cols, k % cols])
        k += 1
        return ax
    for v in variables:
        ax = next_cell()
        for j, t in enumerate(v.terms):
            if (v.name, t.label) in prep.mfs:
                ax.plot(prep.grids[v.name], prep.mfs[(v.name, t.label)], label=t.label, lw=1.4, color=f"C{j % 10}")
            elif t.shape == "constant":       # a Sugeno singleton: a stem at its value
                ax.vlines(t.params[0], 0.0, 1.0, label=f"{t.label} = {t.params[0]:g}", lw=1.4, color=f"C{j % 10}")
            else:                             # a linear Sugeno term is a function of the inputs, not a set
                ax.plot([], [], label=f"{t.label}: linear [{', '.join(f'{p:g}' for p in t.params)}]")
        extra = f", defuzzify {v.defuzzify}" if v.kind == "output" else ""
        ax.set_title(f"{v.kind} '{v.name}' ({len(v.terms)} terms{extra})", fontsize=10)
        ax.set_ylim(-0.02, 1.08)
        ax.set_xlabel(v.name)
        ax.set_ylabel("membership")
        ax.legend(fontsize=7, ncol=min(len(v.terms), 5), loc="upper center", bbox_to_anchor=(0.5, -0.28))
    held = ", ".join(f"{v.name} = {0.5 * sum(v.universe):g}" for v in spec.inputs[2:])
    for i, o in enumerate(spec.outputs):
        if one:
            ax = next_cell()
            v = spec.inputs[0]
            x = np.linspace(*v.universe, 4001)
            ax.plot(x, evaluator(**{v.name: x})[o.name], lw=1.6, label="fuzzycloth evaluator")
            ax.set_xlabel(v.name)
            ax.set_ylabel(o.name)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            ax.set_title(f"control curve {v.name} -> {o.name}", fontsize=10)
            continue
        row = mf_rows + i
        a, b = spec.inputs[0], spec.inputs[1]
        xa, xb = np.meshgrid(np.linspace(*a.universe, 121), np.linspace(*b.universe, 121))
        others = {v.name: np.full(xa.shape, 0.5 * sum(v.universe)) for v in spec.inputs[2:]}
        z = evaluator(**{a.name: xa, b.name: xb}, **others)[o.name]
        title = f"control surface {a.name}, {b.name} -> {o.name}" + (f" ({held})" if held else "")
        ax = fig.add_subplot(gs[row, 0])
        mesh = ax.pcolormesh(xa, xb, z, cmap="viridis", shading="auto")
        if np.ptp(z[np.isfinite(z)]) > 0 if np.isfinite(z).any() else False:
            cs = ax.contour(xa, xb, z, levels=8, colors="white", linewidths=0.7, alpha=0.8)
            ax.clabel(cs, fontsize=7, fmt="%.3g")
        fig.colorbar(mesh, ax=ax, label=o.name)
        ax.set_xlabel(a.name)
        ax.set_ylabel(b.name)
        ax.set_title(title + ": map", fontsize=10)
        ax3 = fig.add_subplot(gs[row, 1], projection="3d")
        ax3.plot_surface(xa, xb, z, cmap="viridis", linewidth=0, rstride=2, cstride=2)
        from matplotlib.ticker import MaxNLocator
        for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
            axis.set_major_locator(MaxNLocator(5))
        ax3.tick_params(labelsize=8)
        ax3.set_xlabel(a.name, labelpad=8)
        ax3.set_ylabel(b.name, labelpad=8)
        ax3.set_zlabel(o.name, labelpad=8)
        ax3.set_title(title, fontsize=10)
    fig.suptitle(f"{spec.name} ({Path(spec.source).name})", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)


def plot_explanation(spec: FuzzySystemSpec, ex: Explanation, path: str | Path) -> Path:
    """Per output: its terms (grey, named at their peaks), the aggregated output set that
    skfuzzy built for these inputs and the crisp value; the legend sits right of the axes."""
    plt = _pyplot()
    prep = Prepared(spec)
    fig, axes = plt.subplots(len(spec.outputs), 1, figsize=(9, 3.6 * len(spec.outputs)), squeeze=False)
    inputs = ", ".join(f"{k} = {v:g}" for k, v in ex.inputs.items())
    for ax, o in zip(axes[:, 0], spec.outputs):
        for j, t in enumerate(o.terms):
            grid, mf = prep.grids[o.name], prep.mfs[(o.name, t.label)]
            ax.plot(grid, mf, color="0.65", lw=1, label="output terms" if j == 0 else None)
            cut = ex.cuts[o.name].get(t.label, 0.0)
            ax.annotate(t.label + (f"\n{cut:.2f}" if cut > 0 else ""), (_peak(grid, mf), 1.0),
                        xytext=(0, 3), textcoords="offset points", ha="center", va="bottom", fontsize=7,
                        color="black" if cut > 0 else "0.5")
        u, mf = ex.aggregated[o.name]
        ax.fill_between(u, mf, color="tab:blue", alpha=0.5, label="aggregated output set\n(terms cut at their\nactivation)")
        if ex.fired[o.name]:
            ax.axvline(ex.crisp[o.name], color="tab:red", label=f"crisp {o.defuzzify}\n= {ex.crisp[o.name]:.6g}")
        else:
            ax.axvline(o.no_fire, color="tab:red", ls="--", label=f"no rule fires:\nno_fire = {o.no_fire:g}")
        ax.set_title(f"'{o.name}' for {inputs}", fontsize=10)
        ax.set_xlabel(o.name)
        ax.set_ylabel("membership / activation")
        ax.set_ylim(-0.02, 1.22)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.suptitle(f"why: {spec.name} ({Path(spec.source).name})", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)
