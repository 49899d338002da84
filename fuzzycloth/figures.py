"""matplotlib, imported only when a picture is asked for, and PNGs written atomically."""
from __future__ import annotations

from pathlib import Path

from .atomic import atomic_path


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


FORMATS = ("png", "pdf", "svg")


def save_png(fig, path, dpi: int = 100) -> Path:
    """Save in the format the name asks for (png, pdf or svg; anything else is png)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt if fmt in FORMATS else "png")
    pyplot().close(fig)
    return path
