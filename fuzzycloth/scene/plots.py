"""Pictures of a run, drawn after it from the files it streamed (probes.csv, energy.csv, the frames
file). matplotlib is imported only here, only when a scene asks for plots. Files longer than
PLOT_ROWS rows are subsampled (every k-th row, the last one always kept)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..figures import new_figure
from ..figures import save_png as _save

PLOT_ROWS = 5000


def read_csv_columns(path: Path, max_rows: int = PLOT_ROWS) -> dict:
    """{column: array} of a numeric CSV, every k-th row so that at most about max_rows are read."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
        total = sum(1 for _ in fh)
    every = max(1, -(-total // max_rows))
    rows = []
    last = None
    with open(path, encoding="utf-8") as fh:
        fh.readline()
        for k, line in enumerate(fh):
            last = line
            if k % every == 0:
                rows.append(line)
    if last is not None and (total - 1) % every != 0:
        rows.append(last)
    data = np.array([[float(v) for v in r.strip().split(",")] for r in rows]) if rows else np.zeros((0, len(header)))
    return {name: data[:, k] for k, name in enumerate(header)}


@dataclass
class RunView:
    """What the plots show, read back from the run's files."""
    scene: object
    model: object
    info: dict
    cols: dict                  # probes.csv columns
    energy: dict                # energy.csv columns
    reference: list             # [(t, (P, 3) positions at the probe nodes)]
    frames: dict                # step -> (t, (N, 3) positions)
    labels: list = field(default_factory=list)

    @classmethod
    def from_files(cls, scene, built, info, out: Path, reference, frames):
        return cls(scene=scene, model=built.model, info=info, cols=read_csv_columns(out / "probes.csv"),
                   energy=read_csv_columns(out / "energy.csv"), reference=reference, frames=frames,
                   labels=[tuple(p) for p in scene.data["probes"]["nodes"]])

    @property
    def failure(self):
        return self.info["failure"]

    @property
    def times(self):
        return self.cols["time"]

    @property
    def failed(self):
        return self.cols["failed"].astype(bool)


def _title(view) -> str:
    s = view.scene
    t = f"{s.name}: {view.info['method_label']}, dt = {s.dt:g}"
    f = view.failure
    if f:
        t += f"\nDIVERGED at step {f['step']} (t = {f['time']:g} s)"
    elif view.info["outcome"] != "ok":
        t += f"  [{view.info['outcome'].upper()}]"
    return t


def _mark_failure(ax, view, y, label=True):
    bad = view.failed
    if bad.any():
        ax.plot(view.times[bad], np.asarray(y)[bad], "x", color="red", ms=8, mew=2,
                label="failing step" if label else None)


def plot_probes(view, path: Path) -> Path:
    qs = [q for q in view.scene.data["probes"]["quantities"]]
    fig = new_figure(figsize=(8, 2.6 * len(qs)))
    axes = fig.subplots(len(qs), 1, squeeze=False, sharex=True)
    colors = {"x": "tab:blue", "y": "tab:orange", "z": "tab:green"}
    styles = ["-", "--", ":", "-."]
    for ax, q in zip(axes[:, 0], qs):
        for p, (i, j) in enumerate(view.labels):
            for c in "xyz":
                y = view.cols[f"{q}_{i}_{j}_{c}"]
                ax.plot(view.times, y, styles[p % 4], color=colors[c], lw=1.1, label=f"({i},{j}) {c}")
                if q == "position" and view.reference:
                    rt = np.array([r[0] for r in view.reference])
                    rx = np.array([r[1][p, "xyz".index(c)] for r in view.reference])
                    ax.plot(rt, rx, color="k", lw=0.8, alpha=0.6, ls=(0, (2, 2)),
                            label="reference" if (p == 0 and c == "x") else None)
                _mark_failure(ax, view, y, label=(p == 0 and c == "x"))
        ax.set_ylabel(q.replace("_", " "))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(_title(view), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def plot_energy(view, path: Path) -> Path:
    """Changes since t = 0: of each energy, the work of wind and damping, and the balance
    E - E0 - W (how far the stepper conserves energy)."""
    e = view.energy
    t = e["time"]
    fig = new_figure(figsize=(8, 5.8))
    ax1, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for key, label in (("kinetic", "ΔE kinetic"), ("spring", "ΔE spring"), ("gravity", "ΔE gravity")):
        ax1.plot(t, e[key] - e[key][0], lw=1.2, label=label)
    for key, label in (("work_wind", "W wind"), ("work_drag", "W drag"), ("work_spring_damping", "W spring damping")):
        if np.any(e[key] != 0):
            ax1.plot(t, e[key], lw=1.1, ls="--", label=label)
    ax1.set_ylabel("energy change since t = 0")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8, ncol=3)
    ax2.plot(t, e["balance"], "k", lw=1.3)
    ax2.set_ylabel("E − E0 − W")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    ax2.set_title("balance: 0 if energy were conserved exactly", fontsize=8)
    fig.suptitle(_title(view), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def plot_strain(view, path: Path) -> Path:
    fig = new_figure(figsize=(8, 3.4))
    ax = fig.subplots()
    y = view.cols["max_strain"]
    ax.plot(view.times, y, lw=1.2, label="largest |strain| of any spring")
    _mark_failure(ax, view, y)
    peak = view.info.get("max_strain")
    if peak is not None and len(y) and peak > np.nanmax(y) * (1 + 1e-9):   # record_every > 1 skipped it
        ax.plot([view.info["max_strain_time"]], [peak], "v", color="tab:purple", label="peak (between recorded rows)")
    limit = view.scene.data["stepper"].get("max_strain")
    if view.failure and limit is not None:
        ax.axhline(float(limit), color="red", lw=0.8, ls=":", label=f"limit {limit:g}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("max |strain|")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(_title(view), fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def draw_cloth(ax, model, x, title=""):
    rows, cols = model.shape
    g = x.reshape(rows, cols, 3)
    stride = max(1, max(rows, cols) // 48)     # a readable wireframe on large grids
    ax.plot_wireframe(g[..., 0], g[..., 2], g[..., 1], color="tab:blue", lw=0.6, rstride=stride, cstride=stride)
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
    return _from_box(lo, hi)


def _from_box(lo, hi):
    c, r = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-6)
    return c, r


def _set_limits(ax, c, r):
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[2] - r, c[2] + r)
    ax.set_zlim(c[1] - r, c[1] + r)


def plot_cloth(view, path: Path) -> Path:
    """One panel per distinct time kept (the cloth_times reached; the failing state last)."""
    items = sorted(view.frames.items())
    fig = new_figure(figsize=(4.2 * len(items), 4.4))
    lo = np.min([x.min(axis=0) for _, (_, x) in items], axis=0)
    hi = np.max([x.max(axis=0) for _, (_, x) in items], axis=0)
    c, r = _from_box(lo, hi)
    f = view.failure
    for k, (step, (t, x)) in enumerate(items):
        ax = fig.add_subplot(1, len(items), k + 1, projection="3d")
        label = f"t = {t:.3g} s"
        if f and step == items[-1][0]:
            label += " (failing step)" if step == f["step"] else " (last finite)"
        draw_cloth(ax, view.model, x, label)
        _set_limits(ax, c, r)
    fig.suptitle(_title(view), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.9 if f else 0.94))
    return _save(fig, path)


def animate_cloth(view, sink, path: Path, *, progress: bool = False) -> Path:
    """cloth.gif from the frames streamed to disk during the run (a progress bar while encoding)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    fig = new_figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    c, r = _from_box(sink.anim_lo, sink.anim_hi)
    index = sink.anim_index
    bar = None
    if progress:
        from ..progress import bar as progress_bar
        bar = progress_bar(total=len(index), desc="cloth.gif", unit="frame")

    def frame(n):
        ax.cla()
        step, t = index[n]
        draw_cloth(ax, view.model, sink.read_frame(n), f"t = {t:.3g} s")
        _set_limits(ax, c, r)
        if bar is not None:
            bar.update(1)

    anim = FuncAnimation(fig, frame, frames=len(index))
    try:
        with atomic_path(path) as tmp:
            anim.save(tmp, writer=PillowWriter(fps=20))
    finally:
        if bar is not None:
            bar.close()
    return path


def write_plots(view, out: Path, plots) -> list:
    files = []
    if "probes" in plots and view.labels:
        files.append(plot_probes(view, out / "probes.png"))
    if "energy" in plots:
        files.append(plot_energy(view, out / "energy.png"))
    if "strain" in plots:
        files.append(plot_strain(view, out / "strain.png"))
    if "cloth" in plots and view.frames:
        files.append(plot_cloth(view, out / "cloth.png"))
    return files
