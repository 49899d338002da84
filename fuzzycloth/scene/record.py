"""The typed result of one run: `RunRecord` (a dataclass), its outcome an `Outcome` enum.

Every reader of a run's result (summary.json, the study store, the reports, `paper`) reads this
record. `RunRecord.as_dict()` gives the flat, JSON-able dict that summary.json and the study store
have always read (the same keys, the outcome as its string value), plus the new fields, so
consumers can move to the typed fields one at a time.

Fields are filled by the run engine's monitors (fuzzycloth.scene.monitors): each monitor's
`finish` returns some of them by name; `RunRecord.from_fields` checks that every field it is
given is a field of the record (a misspelt key fails loudly instead of vanishing). A new monitor
that measures something the record has no field for returns it under "extras" (a dict merged
into `RunRecord.extras`), so adding a monitor needs no edit here. A record metric a study may list
that no field holds is one row of METRICS naming its monitor (`Metric.monitor`): that monitor
watches every run and its value is kept in `RunRecord.monitored`, flat in `as_dict()`.
"""
from __future__ import annotations

import enum
from dataclasses import asdict, dataclass, field, fields
from typing import Optional


class Outcome(str, enum.Enum):
    """What a run did. The precedence (the first that applies wins) is the order below, from
    diverged to unstable; ok when none applies. `failed` is a case that could not run at all
    (a study's bookkeeping: an exception or a refused input before the first step)."""
    DIVERGED = "diverged"        # non-finite state, a strain past max_strain, or a refused observation
    FROZEN = "frozen"            # >= FROZEN_SHARE of free components stuck for a sustained window
    SATURATED = "saturated"      # >= SATURATED_SHARE of the rule inputs beyond the operating range
    WRONG_SPEED = "wrong_speed"  # a controlled step moving some node outside [0.5, 2] x its real speed
    UNSTABLE = "unstable"        # energy gained beyond a share of the energy exchanged (no NaN needed)
    OK = "ok"
    FAILED = "failed"

    def __str__(self) -> str:     # f"{outcome}" -> "ok"
        return self.value


#: the order in which outcomes are decided (and in which tables sort them, worst last)
PRECEDENCE = (Outcome.DIVERGED, Outcome.UNSTABLE, Outcome.FROZEN, Outcome.SATURATED, Outcome.WRONG_SPEED)
#: every outcome value, as tables list them
OUTCOME_VALUES = tuple(o.value for o in (Outcome.OK, Outcome.DIVERGED, Outcome.UNSTABLE, Outcome.FROZEN,
                                         Outcome.SATURATED, Outcome.WRONG_SPEED, Outcome.FAILED))
#: the outcomes a run can end with: every value but `failed` (a case that did not run)
RUN_OUTCOMES = tuple(o for o in OUTCOME_VALUES if o != Outcome.FAILED.value)


class Accuracy(str, enum.Enum):
    """The rms position error against the reference, relative to the reference's own motion (the
    rms distance of the reference from its start over the compared times and nodes)."""
    ACCURATE = "accurate"     # error <= 1 % of the motion
    FAIR = "fair"             # <= 10 %
    POOR = "poor"             # <= 100 %
    WRONG = "wrong"           # the error is larger than the motion itself

    def __str__(self) -> str:
        return self.value


ACCURACY_BOUNDS = ((0.01, Accuracy.ACCURATE), (0.1, Accuracy.FAIR), (1.0, Accuracy.POOR))


ACCURACY_NAMES = tuple(a.value for a in Accuracy)     # best first
DEFAULT_MIN_ACCURACY = Accuracy.FAIR.value
def accuracy_class(relative_error: Optional[float]) -> Optional[Accuracy]:
    if relative_error is None or relative_error != relative_error:   # None or NaN
        return None
    for bound, cls in ACCURACY_BOUNDS:
        if relative_error <= bound:
            return cls
    return Accuracy.WRONG


@dataclass
class RunRecord:
    # the verdict
    outcome: Outcome
    outcome_reason: str
    failure: Optional[dict]                 # {"step", "time", "reason"} of a diverged run, else None
    # extent and cost
    steps: int
    steps_requested: int
    final_step: int
    dt: float
    sim_time: float
    ms_per_step: Optional[float]
    cpu_s: float
    cpu_s_per_sim_s: Optional[float]
    method: str
    method_label: str
    nodes: int
    springs: int
    # strain
    max_strain: float = 0.0
    max_strain_time: float = 0.0
    final_max_strain: float = 0.0
    max_strain_limit: Optional[float] = None
    # energy and work
    final_kinetic_energy: Optional[float] = None
    final_kinetic_energy_note: Optional[str] = None
    energy_final: dict = field(default_factory=dict)
    energy_gain_share: Optional[float] = None     # (E - E0 - W) / energy exchanged, at the end (judged)
    energy_exchanged: Optional[float] = None      # the energy exchanged over the run
    energy_gain_peak: Optional[float] = None      # the largest (E - E0 - W) / exchanged seen in the run
    energy_gain_peak_time: Optional[float] = None
    energy_dissipative_gain_share: Optional[float] = None   # positive work of drag and damping / exchanged
    # stillness, rule base
    free_components: int = 0
    frozen_components: int = 0                    # stuck for a sustained window at any time, or no rule at the end
    still_components: int = 0                     # of those: stuck for the window under force
    frozen_at_end: int = 0                        # stuck at the last step (the old measure)
    no_fire_components: Optional[int] = None
    clipped_components: Optional[int] = None
    saturated_share: Optional[float] = None
    # speed of a controlled step, per node (each node's own mass)
    time_scale: Optional[float] = None            # median over free nodes of the per-node time scale
    speed_factor: Optional[float] = None          # the free node's time scale farthest from 1 (log scale)
    speed_factor_min: Optional[float] = None
    speed_factor_max: Optional[float] = None
    wrong_speed_nodes: Optional[int] = None       # free nodes outside [SPEED_LOW, SPEED_HIGH]
    # against the reference
    error_rms: Optional[float] = None
    error_final: Optional[float] = None
    error_final_time: Optional[float] = None
    error_max: Optional[float] = None
    error_compared_times: int = 0
    reference: Optional[str] = None
    reference_failure: Optional[str] = None
    reference_motion_rms: Optional[float] = None  # rms distance of the reference from its start
    error_relative: Optional[float] = None        # error_rms / reference_motion_rms
    accuracy: Optional[Accuracy] = None
    # motion the reference says should not be there (monitors/reference_error.py)
    jitter_rms: Optional[float] = None                # frame-to-frame acceleration, rms over nodes and frames
    jitter_reference_rms: Optional[float] = None      # the same of the reference
    jitter_ratio: Optional[float] = None              # the run's over the reference's
    final_kinetic_energy_reference: Optional[float] = None   # the reference's at the last compared time
    # what a degraded share cost: the rms error of its nodes against the other free nodes'
    error_rms_saturated: Optional[float] = None       # free nodes with an input beyond the operating range
    error_rms_not_saturated: Optional[float] = None
    error_rms_frozen: Optional[float] = None          # free nodes with a frozen component
    error_rms_not_frozen: Optional[float] = None
    # stated thresholds, pictures, stability extras
    thresholds: dict = field(default_factory=dict)
    cloth_panels: Optional[list] = None
    omega_max_rest: Optional[float] = None
    omega_max_deformed: Optional[float] = None
    # what a monitor measures beyond these fields (name -> JSON-able value), under "extras"
    extras: dict = field(default_factory=dict)
    # the metrics of METRICS measured by their own monitor (Metric.monitor), flat in as_dict()
    monitored: dict = field(default_factory=dict)

    @classmethod
    def from_fields(cls, values: dict) -> "RunRecord":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise TypeError(f"not fields of RunRecord: {', '.join(unknown)}")
        return cls(**values)

    @property
    def ok(self) -> bool:
        return self.outcome is Outcome.OK

    def as_dict(self) -> dict:
        """The flat dict summary.json and the study store read (enums as their values; the
        stability extras only when measured, as before)."""
        d = asdict(self)
        d.update(d.pop("monitored"))
        d["outcome"] = self.outcome.value
        d["accuracy"] = self.accuracy.value if self.accuracy is not None else None
        for k in ("omega_max_rest", "omega_max_deformed"):
            if d[k] is None:
                del d[k]
        return d


# -- the record metrics ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Metric:
    """A record field a study may list under `metrics` (a column of results.csv and the report),
    with the roles the study report and tuning give it."""
    name: str                  # a RunRecord field, one of STUDY_FIELDS, or what `monitor` measures
    error: bool = False        # an error against the reference: a study report's `error:` may name it
    goal: bool = False         # tuning: a goal may hold it `at_most` a baseline's
    objective: bool = False    # tuning: an objective may minimise or maximise it
    monitor: str | None = None  # "module:Class" (in fuzzycloth.scene.monitors) of the monitor whose finish
    #                             returns it, for a metric no RunRecord field holds; it watches every run


#: what the study measures around a case's run and stores with its record (fuzzycloth.study.cases)
STUDY_FIELDS = ("wall_s",)
#: the one registry of record metrics, read by the study and tuning schemas' enums; a new metric
#: is its monitor's file and one row here naming it (or a RunRecord field a monitor fills)
METRICS: dict[str, Metric] = {m.name: m for m in (
    Metric("outcome"), Metric("outcome_reason"), Metric("steps"), Metric("steps_requested"),
    Metric("dt", objective=True), Metric("sim_time"), Metric("ms_per_step", goal=True, objective=True),
    Metric("cpu_s"), Metric("cpu_s_per_sim_s", goal=True, objective=True), Metric("max_strain", goal=True, objective=True),
    Metric("final_kinetic_energy", objective=True), Metric("free_components"), Metric("no_fire_components"),
    Metric("clipped_components"), Metric("frozen_components", objective=True), Metric("saturated_share", objective=True),
    Metric("error_rms", error=True, goal=True, objective=True), Metric("error_final", error=True, goal=True, objective=True),
    Metric("error_max", error=True, goal=True, objective=True), Metric("omega_max_rest"), Metric("omega_max_deformed"),
    Metric("time_scale", objective=True), Metric("wall_s"), Metric("accuracy"), Metric("error_relative"),
    Metric("speed_factor"), Metric("wrong_speed_nodes"), Metric("energy_gain_share"), Metric("frozen_at_end"),
    Metric("energy_dissipative_gain_share"), Metric("final_kinetic_energy_reference"), Metric("jitter_rms"),
    Metric("jitter_ratio"),
)}
ERROR_METRICS = tuple(n for n, m in METRICS.items() if m.error)
GOAL_METRICS = tuple(n for n, m in METRICS.items() if m.goal)
OBJECTIVE_METRICS = tuple(n for n, m in METRICS.items() if m.objective)
