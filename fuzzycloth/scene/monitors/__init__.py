"""The run engine's monitors, registered in one place.

Each monitor is one file with one job (see base.py for the contract); `REGISTRY` lists them in
the order they observe a step (divergence first: a non-finite state is shown to no other
monitor; recording last: it writes what the others measured), each with the condition under
which a scene selects it. Adding a monitor is one file and one line here; a monitor that measures
a record metric no RunRecord field holds is instead named by that metric's row of
fuzzycloth.scene.record.METRICS (`Metric.monitor`) and watches every run.
"""
from __future__ import annotations

from typing import Callable, NamedTuple

from ..record import METRICS
from .base import AT_END, EVERY_STEP, WHEN_SEEN, Monitor, RunContext, RunEnd, RunOptions
from .divergence import DivergenceMonitor
from .pins import PinMonitor
from .energy import EnergyMonitor
from .recording import RecordingMonitor
from .reference_error import ReferenceErrorMonitor
from .saturation import SaturationMonitor
from .speed import SpeedMonitor
from .stability import StabilityMonitor
from .stillness import StillnessMonitor
from .strain import StrainMonitor


class Registration(NamedTuple):
    name: str
    make: Callable[[], Monitor]
    selected: Callable[[object, object, RunOptions], bool]   # (scene, built, options) -> watch this run?


def _always(scene, built, options):
    return True


def _controlled(scene, built, options):
    return built.controller is not None


def _rule_base(scene, built, options):
    return getattr(built, "watch", None) is not None


def _reference(scene, built, options):
    return options.track is not None or scene.data["reference"]["method"] != "none"


def _recording(scene, built, options):
    return options.sink is not None


def _stability(scene, built, options):
    return "stability" in options.want


REGISTRY: list[Registration] = [
    Registration("divergence", DivergenceMonitor, _always),
    Registration("strain", StrainMonitor, _always),
    Registration("energy", EnergyMonitor, _always),
    Registration("stillness", StillnessMonitor, _controlled),
    Registration("saturation", SaturationMonitor, _rule_base),
    Registration("speed", SpeedMonitor, _controlled),
    Registration("reference", ReferenceErrorMonitor, _reference),
    Registration("stability", StabilityMonitor, _stability),
    Registration("pins", PinMonitor, lambda scene, built, options: bool(built.model.pinned_mask(0.0).any())),
    Registration("recording", RecordingMonitor, _recording),
]


def _metric_monitor(where: str):
    from importlib import import_module
    module, _, name = where.partition(":")
    return getattr(import_module(f"{__name__}.{module}"), name)


REGISTRY[-1:-1] = [Registration(m.name, _metric_monitor(m.monitor), _always) for m in METRICS.values() if m.monitor]


def monitors_for(scene, built, options: RunOptions) -> list[Monitor]:
    """Fresh monitors for one run: those the scene (and the caller's options) select."""
    return [r.make() for r in REGISTRY if r.selected(scene, built, options)]


__all__ = ["AT_END", "EVERY_STEP", "WHEN_SEEN", "Monitor", "REGISTRY", "Registration", "RunContext", "RunEnd", "RunOptions",
           "monitors_for"]
