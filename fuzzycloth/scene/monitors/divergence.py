"""Divergence: the run stops at the first step whose state is not finite (a NaN or an infinity
in a position or a velocity), naming the first such node. A non-finite state stays non-finite,
so this monitor does not hold a block stepper back (WHEN_SEEN): stepping one by one it sees
every step; advanced by a stepper's blocks, it names the end of the block where the NaN appeared.
In compiled blocks (fuzzycloth.scene.blocks) a block stops before the step that makes a
non-finite value, which the engine then takes on its own: the first such step is named."""
from __future__ import annotations

from .base import WHEN_SEEN, Monitor


def node_label(model, k: int) -> str:
    rows, cols = model.shape
    return f"({k // cols},{k % cols})"


class DivergenceMonitor(Monitor):
    name = "divergence"
    every = WHEN_SEEN

    def observe(self, ctx, k, prev, new):
        bad = ctx.nodes_at(k, prev, new)[0]      # fused with the energy monitor's pass
        if bad < 0:
            return None
        ctx.finite = False
        return f"non-finite position or velocity at node {node_label(ctx.model, bad)}"
