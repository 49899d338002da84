"""Pictures of a run (matplotlib is imported only here, only when a scene asks for plots)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..figures import pyplot as _pyplot
from ..figures import save_png as _save


def _title(result) -> str:
    import textwrap
    s = result.scene
    t = textwrap.fill(f"{s.name}: {result.built.description}, dt = {s.dt:g}", 95)
    if result.failure:
        t += "\n" + textwrap.fill(f"DIVERGED at step {result.failure['step']}: {result.failure['reason']}", 95)
    return t


def plot_probes(result, path: Path) -> Path:
    plt = _pyplot()
    qs = list(result.probes)
    nodes = result.scene.data["probes"]["nodes"]
    fig, axes = plt.subplots(len(qs), 1, figsize=(8, 2.6 * len(qs)), squeeze=False, sharex=True)
    for ax, q in zip(axes[:, 0], qs):
        arr = result.probes[q]
        for p, (i, j) in enumerate(nodes):
            for c, comp in enumerate("xyz"):
                ax.plot(result.times, arr[:, p, c], lw=1.1, label=f"({i},{j}) {comp}")
        ax.set_ylabel(q)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(_title(result), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def plot_energy(result, path: Path) -> Path:
    """Kinetic energy on its own axis (it is small beside gravity's), then the potentials and the total."""
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.6), sharex=True)
    ax1.plot(result.times, result.energy["kinetic"], lw=1.2, color="tab:red")
    ax1.set_ylabel("kinetic")
    ax1.grid(alpha=0.3)
    total = sum(result.energy.values())
    for k in ("spring", "gravity"):
        ax2.plot(result.times, result.energy[k], lw=1.1, label=f"{k} potential")
    ax2.plot(result.times, total, "k", lw=1.4, label="total mechanical")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("energy")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(_title(result), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def plot_strain(result, path: Path) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(result.times, result.max_strain, lw=1.2)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("max |strain|")
    ax.grid(alpha=0.3)
    ax.set_title(_title(result), fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def draw_cloth(ax, model, x, title=""):
    rows, cols = model.shape
    g = x.reshape(rows, cols, 3)
    ax.plot_wireframe(g[..., 0], g[..., 2], g[..., 1], color="tab:blue", lw=0.6)
    pinned = model.pinned_mask(0.0)
    if pinned.any():
        ax.scatter(x[pinned, 0], x[pinned, 2], x[pinned, 1], color="red", s=14)
    ax.set_xlabel("x")
    ax.set_ylabel("z")
    ax.set_zlabel("y (up)")
    ax.set_title(title, fontsize=9)


def _limits(positions):
    finite = positions[np.isfinite(positions).all(axis=-1)]
    lo, hi = finite.min(axis=0), finite.max(axis=0)
    c, r = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-6)
    return c, r


def _set_limits(ax, c, r):
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[2] - r, c[2] + r)
    ax.set_zlim(c[1] - r, c[1] + r)


def plot_cloth(result, path: Path, times) -> Path:
    plt = _pyplot()
    times = list(times) or [result.times[-1]]
    fig = plt.figure(figsize=(4.2 * len(times), 4.4))
    c, r = _limits(result.positions)
    for k, t in enumerate(times):
        idx = int(np.argmin(np.abs(result.times - t)))
        ax = fig.add_subplot(1, len(times), k + 1, projection="3d")
        draw_cloth(ax, result.built.model, result.positions[idx], f"t = {result.times[idx]:.3g} s")
        _set_limits(ax, c, r)
    fig.suptitle(_title(result), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.9 if result.failure else 0.94))
    return _save(fig, path)


def animate_cloth(result, path: Path, frames: int = 80) -> Path:
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    c, r = _limits(result.positions)
    pick = np.unique(np.linspace(0, len(result.times) - 1, frames).round().astype(int))

    def frame(n):
        ax.cla()
        draw_cloth(ax, result.built.model, result.positions[pick[n]], f"t = {result.times[pick[n]]:.3g} s")
        _set_limits(ax, c, r)

    anim = FuncAnimation(fig, frame, frames=len(pick))
    with atomic_path(path) as tmp:
        anim.save(tmp, writer=PillowWriter(fps=20))
    plt.close(fig)
    return path


def write_plots(result, out: Path, plots, *, animate: bool = False) -> list:
    files = []
    if "probes" in plots and result.probes:
        files.append(plot_probes(result, out / "probes.png"))
    if "energy" in plots and result.energy:
        files.append(plot_energy(result, out / "energy.png"))
    if "strain" in plots:
        files.append(plot_strain(result, out / "strain.png"))
    if "cloth" in plots:
        files.append(plot_cloth(result, out / "cloth.png", result.scene.data["outputs"]["cloth_times"]))
    if animate:
        files.append(animate_cloth(result, out / "cloth.gif"))
    return files
