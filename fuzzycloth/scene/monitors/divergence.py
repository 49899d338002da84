"""Divergence: the run stops at the first step whose state is not finite (a NaN or an infinity
in a position or a velocity), naming the first such node."""
from __future__ import annotations

from .base import EVERY_STEP, Monitor


def node_label(model, k: int) -> str:
    rows, cols = model.shape
    return f"({k // cols},{k % cols})"


class DivergenceMonitor(Monitor):
    name = "divergence"
    every = EVERY_STEP

    def observe(self, ctx, k, prev, new):
        bad = ctx.nodes_at(k, prev, new)[0]      # fused with the energy monitor's pass
        if bad < 0:
            return None
        ctx.finite = False
        return f"non-finite position or velocity at node {node_label(ctx.model, bad)}"
