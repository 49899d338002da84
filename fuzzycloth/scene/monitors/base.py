"""What a monitor is, and the context the run engine shares with the monitors of one run.

A monitor has one job (watch the strain, count stuck components, measure the error against the
reference, ...). The engine (fuzzycloth.scene.run.run_monitored) calls, for each monitor:

* ``start(ctx, state)`` once, with the initial state;
* ``observe(ctx, k, prev, new)`` at the steps the monitor asked for: every step
  (``every = EVERY_STEP``), every N steps (``every = N``), never (``every = AT_END``), or every
  state the engine happens to show without asking for any (``every = WHEN_SEEN``: a monitor
  whose measure stays valid when some steps are skipped, such as a NaN, which persists); a monitor
  with irregular needs (the reference's comparison times, the recorded rows) overrides
  ``next_step(k)``. ``prev`` is the state the engine last showed any monitor: step k - 1 when
  every monitor asks for every step, further back when a block stepper advanced several steps
  in one call. A monitor returns a reason (str) to stop the run (a divergence), else None;
* ``stopped(ctx, k, state, finite)`` when the run stops early at step k (``state`` is the
  failing state when it is finite, else the last finite one);
* ``finish(ctx, end)`` at the end: the record fields it fills (a dict, field names of
  fuzzycloth.scene.record.RunRecord; anything else under the key "extras"). A monitor that finds an outcome calls ``ctx.find``; one
  with something to say in an ok run's reason calls ``ctx.note``.

The engine asks every monitor for its next step and advances the stepper to the nearest one in
one call when the stepper offers ``advance(model, state, dt, n)``; otherwise it steps one by one.

Compiled blocks (fuzzycloth.scene.blocks): a monitor that watches every step can instead read
each block's per-step measures (``in_blocks``, ``block_flags``, ``observe_block``), with the same
arithmetic as its ``observe`` step by step, so that a run advances many steps per compiled call and
gives the same record, bit for bit.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..record import Outcome
from . import measure

EVERY_STEP = 1
AT_END = 0
WHEN_SEEN = -1


class Monitor:
    name = "monitor"
    every = EVERY_STEP

    def next_step(self, k: int) -> Optional[int]:
        """The next step after k at which this monitor must see the state (None: none before the end)."""
        if self.every in (AT_END, WHEN_SEEN):
            return None
        return (k // self.every + 1) * self.every

    def start(self, ctx: "RunContext", state) -> None:
        pass

    def observe(self, ctx: "RunContext", k: int, prev, new) -> Optional[str]:
        return None

    def stopped(self, ctx: "RunContext", k: int, state, finite: bool) -> None:
        pass

    # runs advanced in compiled blocks (fuzzycloth.scene.blocks)
    def in_blocks(self, ctx: "RunContext") -> Optional[bool]:
        """How this monitor watches a run advanced in compiled blocks: True, it reads each
        block's per-step measures (``observe_block``; which ones, ``block_flags``) instead of
        ``observe``; False, it needs only the states it asks for (``next_step``), at which the
        engine ends a block; None, it needs every state and has no block form (the run then
        steps one by one)."""
        if self.every == EVERY_STEP and type(self).next_step is Monitor.next_step:
            return None
        return False

    def block_flags(self, ctx: "RunContext", ks: np.ndarray):
        """The measures (monitors.measure.STEP_* bits) this monitor needs at each of the steps ks."""
        return 0

    def block_next(self, k: int) -> Optional[int]:
        """For a monitor in blocks: the next step after k whose state it reads itself in
        observe_block (a block ends there), or None."""
        return None

    def observe_block(self, ctx: "RunContext", blk) -> Optional[str]:
        """Steps blk.k0 + 1 .. blk.k0 + blk.done, measured (fuzzycloth.scene.blocks.StepBlock). A
        block never holds a step that fails: the engine takes that one on its own (``observe``)."""
        return None

    def finish(self, ctx: "RunContext", end: "RunEnd") -> dict:
        return {}


@dataclass
class RunOptions:
    """What the caller asks of a run beyond the scene: a reference track to compare with (or the
    scene's own reference), a sink for the recorded rows, extras ('stability'), cloth frames."""
    track: object = None
    sink: object = None
    want: tuple = ()
    cloth_steps: tuple = ()
    progress: bool = False
    blocks: Optional[int] = None        # compiled blocks of at most this many steps (None: the default; 0: none)


@dataclass
class RunEnd:
    """How the loop ended: the last state kept, the failure (or None), steps done, step times."""
    final: object
    failure: Optional[dict]
    done: int
    step_seconds: np.ndarray
    finite: bool = True


@dataclass
class RunContext:
    scene: object
    built: object
    options: RunOptions
    findings: list = field(default_factory=list)     # (Outcome, reason) from the monitors
    notes: list = field(default_factory=list)        # what an ok run's reason says
    frames: dict = field(default_factory=dict)       # step -> (t, x) cloth frames for the pictures
    failing: Optional[str] = None                    # the reason of the step being observed, if it fails
    thresholds_extra: dict = field(default_factory=dict)   # monitors' own stated settings, into thresholds
    _springs: tuple = (None, None)
    _nodes: tuple = (None, None)

    @property
    def model(self):
        return self.built.model

    @property
    def dt(self) -> float:
        return float(self.scene.dt)

    @property
    def steps(self) -> int:
        return int(self.scene.steps)

    def find(self, outcome: Outcome, reason: str) -> None:
        self.findings.append((outcome, reason))

    def note(self, text: str) -> None:
        self.notes.append(text)

    def monitor(self, name: str):
        """Another monitor of this run by name (None if the scene did not select it)."""
        for m in self.monitors:
            if m.name == name:
                return m
        return None

    # shared measurements of the state at step k, computed once per step whoever asks first
    def springs_at(self, k: int, x) -> tuple:
        """(max |strain|, (i, j) the nodes of that spring, spring energy) of positions x at step k."""
        key, val = self._springs
        if key != k:
            val = measure.model_spring_pass(self.model, x)
            self._springs = (k, val)
        return val

    def nodes_at(self, k: int, prev, new) -> tuple:
        """One fused pass over the nodes of the step prev -> new (new at step k): (first node
        with a non-finite position or velocity or -1, sum of dx (3,), sum prev.v . dx, kinetic
        energy of new, gravity potential energy of new). With prev None (the start): no step."""
        key, val = self._nodes
        if key != k:
            x0, v0 = (new.x, new.v) if prev is None else (prev.x, prev.v)
            val = measure.node_pass(x0, new.x, v0, new.v, self.model.mass, self.gravity)
            self._nodes = (k, val)
        return val

    @property
    def gravity(self) -> np.ndarray:
        g = getattr(self, "_gravity", None)
        if g is None:
            from ...plant.forces import Gravity
            g = np.zeros(3)
            for term in self.model.force_terms(Gravity):
                g = g + np.asarray(term.g, dtype=float)
            self._gravity = g
        return g
