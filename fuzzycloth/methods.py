"""The one registry of stepping methods: what `stepper.method` may name, and what each one is.

Everything that needs the list reads it here: the scene schema's enum (fuzzycloth.schema fills
it from `NAMES`), the scene checks (which methods take `stepper.controller`), the builder (which
plant stepper an uncontrolled method runs), `fuzzycloth paper` (the steppers it compares) and
the study reports (which linear step limit applies). A new method is one entry here (and its
stepper in fuzzycloth.plant or fuzzycloth.control).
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

    @property
    def controlled(self) -> bool:
        return self.controller is not None


METHODS: dict[str, Method] = {m.name: m for m in (
    Method("forward_euler", "forward Euler", step_limit="forward"),
    Method("symplectic_euler", "symplectic Euler", step_limit="symplectic"),
    Method("implicit_euler", "implicit Euler", implicit=True),
    Method("fuzzy", "fuzzy step", controller="fuzzy"),
    Method("linear", "linear controller", controller="linear"),
)}
NAMES = tuple(METHODS)
CONTROLLED = tuple(n for n, m in METHODS.items() if m.controlled)
PLANT = tuple(n for n, m in METHODS.items() if not m.controlled)   # run by fuzzycloth.plant.STEPPERS
#: the steppers `fuzzycloth paper` compares (the paper's three integrators and its fuzzy step)
PAPER = ("forward_euler", "symplectic_euler", "implicit_euler", "fuzzy")


def get(name: str) -> Method:
    return METHODS[name]


def plant_stepper(name: str):
    """The plant stepper (model, state, dt) -> state of an uncontrolled method."""
    from .plant import STEPPERS
    if name not in PLANT:
        raise KeyError(f"'{name}' is a controlled method; build its controller (fuzzycloth.scene.build)")
    return STEPPERS[name]
