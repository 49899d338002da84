"""matplotlib, imported only when a picture is asked for, and PNGs written atomically; and the one
colour map of every figure: each stepper, design and outcome keeps one colour (and a line style
and marker) in every figure of a report.

Names are looked up as the reports label them: a stepper (`symplectic_euler`), a design by its
rule file's name (`paper`, `tri5`), or a study's method label (`fuzzy paper`, `fuzzy {rules}`:
the design's colour; plain `fuzzy` is the paper's design). A name not listed here gets a colour
of its own from the spare palette, chosen from the name itself, so it too is the same in every
figure.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from .atomic import atomic_path


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def new_figure(**kwargs):
    """A Figure on its own Agg canvas (matplotlib.figure.Figure's keyword arguments), outside
    pyplot: no pyplot import, no figure manager, nothing to close; save it with save_png."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


FORMATS = ("png", "pdf", "svg")
MIN_FONT_PT = 8.0          # no text in a figure is smaller than this at the figure's own size

# -- the colour map ------------------------------------------------------------------------------
STEPPER_COLOURS = {
    "symplectic_euler": "#000000",   # black: the scale the fuzzy step is read against
    "forward_euler": "#8c564b",      # brown
    "implicit_euler": "#2ca02c",     # green
    "linear": "#7f7f7f",             # grey
}
DESIGN_COLOURS = {
    "paper": "#1f77b4",              # blue: the paper's design, and the plain fuzzy step
    "tri5": "#ff7f0e",               # orange
    "tri9": "#d62728",               # red
    "gauss7": "#9467bd",             # purple
    "bell7": "#17becf",              # cyan
    "trap7": "#bcbd22",              # olive
    "paper_bisector": "#e377c2",     # pink
    "paper_mom": "#6baed6",          # light blue
}
SPARE_COLOURS = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#e6550d", "#31a354",
                 "#756bb1", "#636363", "#ad494a", "#a55194")
OUTCOME_COLOURS = {"ok": "#4caf50", "diverged": "#e53935", "frozen": "#1e88e5", "saturated": "#fb8c00",
                   "wrong_speed": "#8e24aa", "unstable": "#f06292", "failed": "#9e9e9e"}
_STYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def _key(name) -> str:
    text = str(name).strip()
    if text.startswith("fuzzy "):
        text = text[len("fuzzy "):].strip()
    if text == "fuzzy":
        text = "paper"
    return Path(text).stem if text.endswith(".yaml") else text


def _index(name: str, n: int) -> int:
    return int(hashlib.sha256(name.encode()).hexdigest()[:8], 16) % n


def colour(name) -> str:
    """The colour of a stepper or design in every figure."""
    key = _key(name)
    if key in STEPPER_COLOURS:
        return STEPPER_COLOURS[key]
    if key in DESIGN_COLOURS:
        return DESIGN_COLOURS[key]
    return SPARE_COLOURS[_index(key, len(SPARE_COLOURS))]


def look(name) -> dict:
    """matplotlib keyword arguments (color, linestyle, marker) of a stepper or design: the colour
    of `colour`, and a line style and marker of its own, so that curves lying on each other stay
    told apart."""
    key = _key(name)
    order = list(STEPPER_COLOURS) + list(DESIGN_COLOURS)
    i = order.index(key) if key in order else _index(key, 97)
    return {"color": colour(name), "linestyle": _STYLES[i % len(_STYLES)], "marker": _MARKERS[i % len(_MARKERS)]}


# -- saving, and what a saved figure holds -------------------------------------------------------
def save_png(fig, path, dpi: int = 100) -> Path:
    """Save in the format the name asks for (png, pdf or svg; anything else is png). With
    FUZZYCLOTH_FIGURE_AUDIT=FILE set, one JSON line per figure is appended to FILE saying what it
    holds (see `audit`), for the tests that check figures made by the real command line."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    import matplotlib
    from matplotlib.layout_engine import PlaceHolderLayoutEngine
    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # what fig.tight_layout() leaves behind: it lays out nothing, but savefig would draw the
        # whole figure once more, unrendered, before the real draw (None, whatever matplotlibrc says)
        with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt if fmt in FORMATS else "png")
    log = os.environ.get("FUZZYCLOTH_FIGURE_AUDIT")
    if log:
        with open(log, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"file": str(path), **audit(fig)}) + "\n")
    if getattr(fig.canvas, "manager", None) is not None:     # made by pyplot (new_figure's have none)
        pyplot().close(fig)
    return path


def audit(fig) -> dict:
    """What a drawn figure holds: the smallest font size of any visible text (pt), the legends
    that cover data (a plotted point or an image of an axes) and the colour of each labelled line."""
    from matplotlib.image import AxesImage
    from matplotlib.legend import Legend
    from matplotlib.text import Text
    import numpy as np
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    sizes = [t.get_fontsize() for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    legends = [a for a in fig.findobj(Legend) if a.get_visible()]
    covering = []
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for ax in fig.axes:
            if any(isinstance(im, AxesImage) for im in ax.get_images()) and box.overlaps(ax.get_window_extent(renderer)):
                covering.append("an image")
            for line in ax.get_lines():
                xy = line.get_xydata()
                if not len(xy):
                    continue
                pts = ax.transData.transform(np.asarray(xy, dtype=float))
                inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
                if inside.any():
                    covering.append(line.get_label())
            for coll in ax.collections:
                offs = coll.get_offsets()
                if len(offs):
                    pts = coll.get_offset_transform().transform(np.asarray(offs, dtype=float))
                    if (((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
                         & (pts[:, 1] < box.y1)).any()):
                        covering.append(coll.get_label())
    from matplotlib.colors import to_hex
    colours = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            label = line.get_label()
            if label and not label.startswith("_"):
                colours.setdefault(label, to_hex(line.get_color()))
    return {"min_font_pt": min(sizes) if sizes else None, "legend_covers": covering, "colours": colours,
            "size_in": [float(v) for v in fig.get_size_inches()]}
