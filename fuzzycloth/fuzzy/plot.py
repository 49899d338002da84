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


def plot_system(spec: FuzzySystemSpec, evaluator: Evaluator, path: str | Path) -> Path:
    """Membership functions of every variable, and the control surface (a curve for one
    input, a surface for two; for more, the surface over the first two at the others' centres)."""
    plt = _pyplot()
    prep = Prepared(spec)
    variables = spec.inputs + spec.outputs
    n = len(variables) + len(spec.outputs)
    cols = 2
    rows = (n + 1) // 2
    fig = plt.figure(figsize=(6.0 * cols, 3.4 * rows))
    k = 1
    for v in variables:
        ax = fig.add_subplot(rows, cols, k)
        k += 1
        for t in v.terms:
            ax.plot(prep.grids[v.name], prep.mfs[(v.name, t.label)], label=t.label, lw=1.4)
        extra = f", defuzzify {v.defuzzify}" if v.kind == "output" else ""
        ax.set_title(f"{v.kind} '{v.name}' ({len(v.terms)} terms{extra})", fontsize=10)
        ax.set_ylim(-0.02, 1.08)
        ax.set_xlabel(v.name)
        ax.set_ylabel("membership")
        ax.legend(fontsize=7, ncol=min(len(v.terms), 5), loc="upper center", bbox_to_anchor=(0.5, -0.28))
    for o in spec.outputs:
        if len(spec.inputs) == 1:
            ax = fig.add_subplot(rows, cols, k)
            v = spec.inputs[0]
            x = np.linspace(*v.universe, 4001)
            ax.plot(x, evaluator(**{v.name: x})[o.name], lw=1.6, label="fuzzycloth evaluator")
            ax.set_xlabel(v.name)
            ax.set_ylabel(o.name)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            ax.set_title(f"control curve {v.name} -> {o.name}", fontsize=10)
        else:
            ax = fig.add_subplot(rows, cols, k, projection="3d")
            a, b = spec.inputs[0], spec.inputs[1]
            xa, xb = np.meshgrid(np.linspace(*a.universe, 61), np.linspace(*b.universe, 61))
            others = {v.name: np.full(xa.shape, 0.5 * sum(v.universe)) for v in spec.inputs[2:]}
            z = evaluator(**{a.name: xa, b.name: xb}, **others)[o.name]
            ax.plot_surface(xa, xb, z, cmap="viridis", linewidth=0)
            ax.set_xlabel(a.name)
            ax.set_ylabel(b.name)
            ax.set_zlabel(o.name)
            held = ", ".join(f"{v.name} = {0.5 * sum(v.universe):g}" for v in spec.inputs[2:])
            ax.set_title(f"control surface -> {o.name}" + (f" ({held})" if held else ""), fontsize=10)
        k += 1
    fig.suptitle(f"{spec.name}: {spec.source}", fontsize=11)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)


def plot_explanation(spec: FuzzySystemSpec, ex: Explanation, path: str | Path) -> Path:
    plt = _pyplot()
    prep = Prepared(spec)
    fig, axes = plt.subplots(len(spec.outputs), 1, figsize=(7, 3.2 * len(spec.outputs)), squeeze=False)
    for ax, o in zip(axes[:, 0], spec.outputs):
        for t in o.terms:
            ax.plot(prep.grids[o.name], prep.mfs[(o.name, t.label)], color="0.7", lw=1)
        u, mf = ex.aggregated[o.name]
        ax.fill_between(u, mf, color="tab:blue", alpha=0.5, label="aggregated output set")
        if ex.fired[o.name]:
            ax.axvline(ex.crisp[o.name], color="tab:red", label=f"crisp = {ex.crisp[o.name]:.6g}")
        ax.set_title(f"{o.name} for " + ", ".join(f"{k}={v:g}" for k, v in ex.inputs.items()), fontsize=10)
        ax.set_ylim(-0.02, 1.08)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_png(fig, path, dpi=110)
