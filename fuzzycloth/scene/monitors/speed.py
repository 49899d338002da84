"""Speed of a controlled step, per node, both ways.

A controller with gain g_i (displacement per unit effective force at node i; the scene's
`controller_calibration`, or a linear controller's own per-node gain) makes the controlled step
symplectic Euler at an effective step sqrt(g_i m_i), so node i moves at the time scale

    s_i = sqrt(g_i / (dt^2 / m_i))

of its real speed, with each node's own mass m_i. A run with any free node outside
[SPEED_LOW, SPEED_HIGH] is **wrong_speed** (slow or fast, with the factor and the count). The
record's `time_scale` is the median over free nodes, `speed_factor` the node farthest from 1.
Known before the first step (it is a property of the controller, dt and the masses); reported at
the end.
"""
from __future__ import annotations

import math

import numpy as np

from ..record import Outcome
from .base import AT_END, Monitor

from ..outcome import SPEED_HIGH, SPEED_LOW  # noqa: E402


def node_time_scales(built, dt: float) -> np.ndarray | None:
    """(N,) time scale of each node, or None without a controller."""
    cal = built.calibration
    if not cal:
        return None
    gain = getattr(built, "node_gain", None)
    if gain is None:
        gain = float(cal["gain"])
    ratio = np.asarray(gain, dtype=float) * np.asarray(built.model.mass, dtype=float) / (dt * dt)
    ratio = np.broadcast_to(ratio, (built.model.n_nodes,))
    with np.errstate(invalid="ignore"):
        return np.where(ratio > 0, np.sqrt(np.abs(ratio)), 0.0)


class SpeedMonitor(Monitor):
    name = "speed"
    every = AT_END

    def finish(self, ctx, end):
        s = node_time_scales(ctx.built, ctx.dt)
        if s is None:
            return {}
        m = ctx.model
        free = ~(m.pinned_mask(0.0) & m.pinned_mask(end.final.t))
        s = s[free] if free.any() else s
        if s.size == 0:
            return {}
        median = float(np.median(s))
        logs = np.abs(np.log(np.maximum(s, 1e-300)))
        far = float(s[int(np.argmax(logs))])
        bad = int(np.count_nonzero((s < SPEED_LOW) | (s > SPEED_HIGH)))
        lo, hi = float(s.min()), float(s.max())
        if bad:
            way = "slow" if far < 1 else "fast"
            ctx.find(Outcome.WRONG_SPEED,
                     f"{way}: the controller moves {bad} of {s.size} free nodes outside "
                     f"[{SPEED_LOW:g}, {SPEED_HIGH:g}]x their real speed at this dt, by a factor down to {lo:.3g} "
                     f"and up to {hi:.3g} (gain per node against dt^2/m of its own mass; median {median:.3g}x)")
        else:
            ctx.note(f"moves at {median:.2g}x real speed" + (f" ({lo:.2g}-{hi:.2g}x per node)"
                                                             if not math.isclose(lo, hi, rel_tol=1e-6) else ""))
        return {"time_scale": median, "speed_factor": far, "speed_factor_min": lo, "speed_factor_max": hi,
                "wrong_speed_nodes": bad}
