"""matplotlib, imported only when a picture is asked for, and PNGs written atomically."""
from __future__ import annotations

from pathlib import Path

from .atomic import atomic_path


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_png(fig, path, dpi: int = 100) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    pyplot().close(fig)
    return path
