"""The one registry of stepping methods: what `stepper.method` may name, and what each one is.

Everything that needs the list reads it here: the scene schema's enum (fuzzycloth.schema fills
it from `NAMES`), the scene checks (which methods take `stepper.controller`), the builder (which
plant stepper an uncontrolled method runs), `fuzzycloth paper` (the steppers it compares) and
the study reports (which linear step limit applies) and tuning (which it may run as baselines).
A new method is one entry here (and its stepper in fuzzycloth.plant or fuzzycloth.control).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    name: str                        # as written in a scene: stepper.method
    label: str                       # for tables and legends
    controller: str | None = None    # 'fuzzy' or 'linear': takes stepper.controller; None: a plant stepper
    step_limit: str | None = None    # the linear stability limit that applies: 'forward', 'symplectic' or None
    implicit: bool = False
    baseline: bool = True            # tuning may run it on the same cases, for comparison (tune `baselines`)

    @property
    def controlled(self) -> bool:
        return self.controller is not None


METHODS: dict[str, Method] = {m.name: m for m in (
    Method("forward_euler", "forward Euler", step_limit="forward"),
    Method("symplectic_euler", "symplectic Euler", step_limit="symplectic"),
    Method("implicit_euler", "implicit Euler", implicit=True),
    Method("fuzzy", "fuzzy step", controller="fuzzy", baseline=False),
    Method("linear", "linear controller", controller="linear"),
)}
NAMES = tuple(METHODS)
CONTROLLED = tuple(n for n, m in METHODS.items() if m.controlled)
PLANT = tuple(n for n, m in METHODS.items() if not m.controlled)   # run by fuzzycloth.plant.STEPPERS
BASELINES = tuple(n for n, m in METHODS.items() if m.baseline)
#: the steppers `fuzzycloth paper` compares (the paper's three integrators and its fuzzy step)
PAPER = ("forward_euler", "symplectic_euler", "implicit_euler", "fuzzy")
#: the label of the symplectic Euler case `compare` adds for scale
BASELINE_LABEL = "symplectic_euler"
#: ... and of symplectic Euler with two substeps per step, the baseline a user at a coarse dt would pick
SUBSTEPS_BASELINE = 2
SUBSTEPS_BASELINE_LABEL = f"symplectic_euler_x{SUBSTEPS_BASELINE}"
BASELINE_LABELS = (BASELINE_LABEL, SUBSTEPS_BASELINE_LABEL)
#: what a tuning file's `baselines` may name: every baseline method, and symplectic Euler with substeps
TUNE_BASELINES = BASELINES + (SUBSTEPS_BASELINE_LABEL,)


def baseline_overrides(name: str) -> tuple[str, ...]:
    """The `--set` overrides that run baseline `name` (one of TUNE_BASELINES) on a case."""
    if name == SUBSTEPS_BASELINE_LABEL:
        return ("stepper.method=symplectic_euler", f"stepper.substeps={SUBSTEPS_BASELINE}")
    return (f"stepper.method={name}",)


def get(name: str) -> Method:
    return METHODS[name]

