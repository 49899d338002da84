"""Scene configs: load, apply `--set` overrides, check the form (schema), then the meaning.

After validation a scene is a typed, immutable `Scene` (nested frozen dataclasses, tuples
not lists), as a rule file is a `FuzzySystemSpec`. `Scene.as_dict()` is its canonical plain
data (defaults filled, the rule file's path absolute, plus `rules_sha256`), `Scene.data` the
same as a cached read-only view for older callers, and `Scene.physics_key()` the hash of
exactly what fixes the exact ODE solution.

Paths: a rule file named inside a config is relative to that config; one given on the
command line (`--set stepper.controller.rules=...`) is relative to the current folder.
A problem in a value set with `--set` is located at that option, not at the file's line.

Nothing here imports skfuzzy: a fuzzy controller's rule file is validated (and skfuzzy
imported) only when the scene declares `method: fuzzy`.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import yaml

from .. import limits
from ..errors import InputError, Location, Problem, ProblemList, one_of, suggest
from ..schema import check_form, require_kind
from ..yamlsource import Document, load_document, parse_value

FORMAT = "fuzzycloth/scene"
CORNERS = ("top_left", "top_right", "bottom_left", "bottom_right")
DEFAULT_QUANTITIES = ("position", "displacement")
DEFAULT_MAX_STRAIN = 10.0       # 1000 %: far past anything a cloth survives
DEFAULT_RTOL, DEFAULT_ATOL = 1e-10, 1e-12
MAX_STEPS = 10_000_000
from ..methods import CONTROLLED          # the methods that take stepper.controller (the one registry)
SET_ECHO_CHARS = 120                       # most characters of a --set option quoted in its messages
FUZZY_ONLY = ("rules", "input", "output")  # controller keys only the fuzzy controller reads
LINEAR_ONLY = ("gain",)                    # ... only the linear one reads

Vec3 = tuple  # (float, float, float)
Index = tuple  # (int, int): grid index (i, j)


# ---------------------------------------------------------------------------
# the typed scene
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Cloth:
    grid: Index                          # (rows, cols): nodes along i and along j
    spacing: float
    mass: float                          # of each node
    origin: Vec3 = (0.0, 0.0, 0.0)       # rest position of node (0, 0)
    axis_i: Vec3 = (0.0, -1.0, 0.0)
    axis_j: Vec3 = (1.0, 0.0, 0.0)
    heavy_nodes: tuple = ()              # ((i, j), mass) of nodes whose mass is not `mass`

    @property
    def rows(self) -> int:
        return self.grid[0]

    @property
    def cols(self) -> int:
        return self.grid[1]

    def node_id(self, node: Index) -> int:
        """Flat node number of grid index (i, j)."""
        return int(node[0]) * self.cols + int(node[1])


@dataclass(frozen=True)
class SpringFamily:
    stiffness: float
    damping: float = 0.0


@dataclass(frozen=True)
class Springs:
    structural: SpringFamily | None = None
    shear: SpringFamily | None = None
    bend: SpringFamily | None = None

    def families(self) -> dict:
        """{name: SpringFamily} of the declared families only."""
        return {n: f for n in ("structural", "shear", "bend") if (f := getattr(self, n)) is not None}


@dataclass(frozen=True)
class Gust:
    amplitude: float
    frequency: float


@dataclass(frozen=True)
class WindForce:
    force: Vec3
    gust: Gust | None = None


@dataclass(frozen=True)
class Forces:
    gravity: Vec3 | None = None
    damping: float = 0.0                 # C_d of F = -C_d v (0: no drag term)
    wind: WindForce | None = None


class PinSpec(NamedTuple):
    """A pinned node. A tuple ((i, j), release_at), so old code that unpacks
    `for (i, j), release in scene.pins` keeps working."""
    node: Index
    release_at: float = math.inf         # inf: held for the whole run


@dataclass(frozen=True)
class Displacement:
    node: Index
    by: Vec3


@dataclass(frozen=True)
class Initial:
    """Where the run starts. Positions: the rest grid stretched by `stretch` (s_i along
    axis_i, s_j along axis_j) about the centroid of the nodes pinned at t = 0 (the centre
    of the grid when none is), then each `displace` entry added to its node. Rest lengths
    stay those of the unstretched grid, so the springs start stretched by s - 1. Velocity:
    `velocity` on every node that is free at t = 0 (pinned nodes start, and stay, at rest,
    held where the initial shape puts them)."""
    stretch: tuple = (1.0, 1.0)          # (s_i, s_j)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    displace: tuple = ()                 # of Displacement

    @property
    def at_rest(self) -> bool:
        return self.stretch == (1.0, 1.0) and self.velocity == (0.0, 0.0, 0.0) and not self.displace


@dataclass(frozen=True)
class ControllerConfig:
    """stepper.controller of a fuzzy or linear scene, resolved."""
    rules: str | None = None             # fuzzy: absolute path of the rule file
    rules_sha256: str | None = None      # fuzzy: sha256 of the rule file's bytes
    input: str | None = None             # fuzzy: the rule file's input variable used
    output: str | None = None            # fuzzy: its output variable used
    input_scale: float = 1.0             # observation x this -> rule input
    output_scale: float = 1.0            # rule output x this -> displacement
    gain: float | None = None            # linear: None = dt^2/m
    # fuzzy: {rule input: observation} when the rule file binds its inputs to anything but the one
    # effective force (the inputs' `observe`; control.observations); None: the one-input contract
    observes: tuple | None = None        # of (input, observation) pairs, in the rule file's order
    # fuzzy: the rule file as parsed and validated when the scene was loaded (the rule file is
    # parsed once per scene: build uses this, and a study ships it to its workers with the scene)
    spec: object = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class StepperConfig:
    method: str
    dt: float
    steps: int
    max_strain: float = DEFAULT_MAX_STRAIN
    controller: ControllerConfig | None = None  # set for methods 'fuzzy' and 'linear' only
    duration: float | None = None        # as declared (steps is what is run)
    substeps: int = 1                    # plant steps of dt / substeps in each step of dt (plant methods only)

    @property
    def end_time(self) -> float:
        return self.steps * self.dt


@dataclass(frozen=True)
class Probes:
    nodes: tuple = ()                    # of Index
    quantities: tuple = DEFAULT_QUANTITIES


@dataclass(frozen=True)
class ReferenceConfig:
    method: str = "none"
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL


@dataclass(frozen=True)
class Outputs:
    plots: tuple = ()
    cloth_times: tuple = ()
    animate: bool = False
    record_every: int = 1


_NOT_DATA = ("spec",)   # fields that are a parsed form of other data (ControllerConfig.spec: of the rule file)


def _plain(value):
    """Dataclasses and tuples as JSON-able dicts and lists; None-valued entries left out."""
    if hasattr(value, "__dataclass_fields__"):
        return {k: _plain(v) for k, v in ((f, getattr(value, f)) for f in value.__dataclass_fields__
                                          if f not in _NOT_DATA) if v is not None}
    if isinstance(value, PinSpec):
        d = {"node": list(value.node)}
        if math.isfinite(value.release_at):
            d["release_at"] = value.release_at
        return d
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True)
class Scene:
    """A validated scene: typed, immutable. Build it with `load_scene`."""
    path: str
    name: str
    cloth: Cloth
    springs: Springs
    forces: Forces
    pins: tuple                          # of PinSpec ((i, j), release_at)
    initial: Initial
    stepper: StepperConfig
    probes: Probes
    reference: ReferenceConfig
    outputs: Outputs
    description: str = ""
    sha256: str = ""                     # of the config's text and the overrides
    overrides: tuple = ()                # the --set options, as given
    notes: tuple = field(default=(), compare=False)  # warning Problems: what was ignored and why

    # -- compatibility ------------------------------------------------------
    @property
    def steps(self) -> int:
        return self.stepper.steps

    @property
    def dt(self) -> float:
        return self.stepper.dt

    @property
    def method(self) -> str:
        return self.stepper.method

    @property
    def controller(self) -> ControllerConfig | None:
        return self.stepper.controller

    @property
    def rules_path(self) -> str | None:
        """Absolute path of the rule file of a fuzzy scene, else None."""
        c = self.stepper.controller
        return c.rules if c is not None else None

    @cached_property
    def data(self) -> dict:
        """`as_dict()`, computed once: for reading only (do not modify it)."""
        return self.as_dict()

    def get(self, dotted: str, default=None):
        node = self.data
        for k in dotted.split("."):
            if isinstance(node, list) and k.isdigit() and int(k) < len(node):
                node = node[int(k)]
            elif isinstance(node, dict) and k in node:
                node = node[k]
            else:
                return default
        return node

    # -- canonical forms ----------------------------------------------------
    def as_dict(self) -> dict:
        """Canonical resolved plain data (a fresh copy): every section with its defaults,
        the rule file's path absolute, and `rules_sha256` (None without a rule file)."""
        d = {"format": FORMAT, "version": 1, "name": self.name}
        if self.description:
            d["description"] = self.description
        for section in ("cloth", "springs", "forces", "pins", "initial", "stepper", "probes", "reference",
                        "outputs"):
            d[section] = _plain(getattr(self, section))
        d["stepper"].pop("duration", None)   # steps is what is run
        if d["stepper"].get("substeps") == 1:
            del d["stepper"]["substeps"]     # one step per dt: the scene as it always read
        if d["stepper"].get("controller"):
            d["stepper"]["controller"].pop("rules_sha256", None)   # given once, at the top
        d["rules_sha256"] = self.controller.rules_sha256 if self.controller is not None else None
        return d

    def physics_key(self) -> str:
        """sha256 hex of the canonical JSON of exactly what fixes the exact ODE solution:
        cloth, springs, forces, pins, initial and the end time steps*dt (not the method, dt,
        controller, probes, reference or outputs)."""
        d = self.as_dict()
        key = {k: d[k] for k in ("cloth", "springs", "forces", "initial")}
        key["pins"] = sorted(d["pins"], key=lambda p: p["node"])
        key["initial"]["displace"] = sorted(key["initial"]["displace"], key=lambda e: e["node"])
        key["end_time"] = float(f"{self.stepper.end_time:.12g}")
        text = json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------

def apply_overrides(doc: Document, overrides: list[str], origins: dict | None = None) -> None:
    """`--set a.b.c=value`: value is read as a YAML scalar or flow list ([1, 0, 0]);
    `--set a.b.c=null` removes the entry. Each value set is located at its option
    (`doc.origins`), so the meaning checks point there; `origins` maps an override that came
    from elsewhere (a study file's axis value, a sweep's comma list) to where it was written."""
    for item in overrides:
        # the option is quoted back in every message about it: short, on one line
        loc = (origins or {}).get(item) or Location(f"--set {limits.excerpt(item, SET_ECHO_CHARS)}")
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise InputError(Problem(loc, "an override must read KEY.PATH=VALUE, e.g. stepper.dt=0.03"))
        if key.count(".") + 1 > limits.DEPTH.value:
            raise InputError(Problem(loc, limits.DEPTH.exceeded(f"the key ({key.count('.') + 1} dotted parts)",
                                                               key.count(".") + 1)
                                     + "; a scene's keys are a few levels deep (e.g. stepper.controller.rules)"))
        if not text.strip():   # not a removal: a value left out, blamed on the option, not on the file
            raise InputError(Problem(loc, f"no value after '='; give one (e.g. {key}=VALUE, read as YAML), or "
                                          f"{key}=null to remove the entry"))
        try:
            value = parse_value(text)
        except yaml.YAMLError as e:
            raise InputError(Problem(loc, f"cannot read the value '{limits.excerpt(text)}': "
                                          f"{getattr(e, 'problem', e)}")) from None
        parts = tuple(int(k) if k.isdecimal() and len(k) < 10 else k for k in key.split("."))  # bounded
        node = doc.data
        for n, k in enumerate(parts):
            where = ".".join(map(str, parts[:n])) or "the config"
            if isinstance(node, list):
                if not isinstance(k, int) or not 0 <= k < len(node):
                    raise InputError(Problem(loc, f"{where} is a list of {len(node)}; index it with 0..{len(node) - 1} "
                                                  f"(e.g. {where}.0.KEY=VALUE) or set it whole"))
            elif isinstance(node, dict):
                k = str(k)
            else:
                raise InputError(Problem(loc, f"cannot set {key}: {where} is a single value, not a mapping or list"))
            path = parts[:n] + (k,)
            if n < len(parts) - 1:
                if isinstance(node, dict) and k not in node:
                    doc.origins[path] = loc  # a mapping this override creates is located at it
                    node[k] = {}
                node = node[k]
            elif value is None:
                if not isinstance(node, dict):
                    raise InputError(Problem(loc, f"cannot remove item {k} of the list {where}; set the list whole"))
                node.pop(k, None)
            else:
                node[k] = value
                doc.origins[path] = loc
                for old in [p for p in doc.origins if len(p) > len(path) and p[:len(path)] == path]:
                    del doc.origins[old]   # a value set whole replaces what earlier options set inside it


def load_scene(path: str | Path, overrides: list[str] = (), text: str | None = None,
               origins: dict | None = None) -> Scene:
    doc = load_document(path, text)
    if not isinstance(doc.data, dict):
        raise InputError(Problem(doc.at(()), "a scene config must be a YAML mapping"))
    apply_overrides(doc, list(overrides), origins)
    return _check(doc, tuple(overrides))


def check_scene_document(doc: Document):
    """For `fuzzycloth check`: (summary line, warnings)."""
    scene = _check(doc, ())
    return (f"scene: {scene.cloth.rows}x{scene.cloth.cols} nodes, "
            f"{scene.method}, dt {scene.dt:g}, {scene.steps} steps"), list(scene.notes)


# ---------------------------------------------------------------------------
# stage two: the meaning
# ---------------------------------------------------------------------------

def _override(doc: Document, keypath) -> Location | None:
    """The --set option that gave the value at keypath (or a mapping holding it), if any."""
    keypath = tuple(keypath)
    for n in range(len(keypath), 0, -1):
        if keypath[:n] in doc.origins:
            return doc.origins[keypath[:n]]
    return None


def _at(doc: Document, keypath, key: bool = False) -> Location:
    """Location of a value for a check on the whole of it: the --set option that set it, or
    set something inside it (`--set probes.nodes.0.1=9`), else its place in the file."""
    keypath = tuple(keypath)
    loc = _override(doc, keypath)
    if loc is not None:
        return loc
    inside = [o for p, o in doc.origins.items() if len(p) > len(keypath) and p[:len(keypath)] == keypath]
    return inside[-1] if inside else doc.at(keypath, key)


def _num(stretch) -> str:
    return f"{stretch[0]:g}" if stretch[0] == stretch[1] else f"[{stretch[0]:g}, {stretch[1]:g}]"


def _vec(v) -> tuple:
    return tuple(float(x) for x in v)


class _Checks:
    """What the section checks of a scene document share: the document, the problems and notes
    found so far, the grid and which nodes a grid set on the command line left out."""

    def __init__(self, doc: Document):
        self.doc, self.d = doc, doc.data
        self.p, self.notes = ProblemList(), ProblemList()
        self.rows, self.cols = doc.data["cloth"]["grid"]
        self.grid_set = _override(doc, ("cloth", "grid"))
        self.left_out = []   # nodes named in the file that a grid set with --set does not have

    def in_grid(self, idx, keypath, what) -> bool:
        doc, rows, cols = self.doc, self.rows, self.cols
        i, j = idx
        if 0 <= i < rows and 0 <= j < cols:
            return True
        if self.grid_set is not None and _override(doc, keypath) is None:
            self.left_out.append(f"{what} [{i}, {j}] (at {doc.at(keypath)})")
            return False
        self.p.error(_at(doc, keypath), f"{what} [{i}, {j}] is outside the {rows} x {cols} grid "
                     f"(i in 0..{rows - 1}, j in 0..{cols - 1})")
        return False


def _check(doc: Document, overrides) -> Scene:
    require_kind(doc, FORMAT)
    form = check_form(doc, "scene-1")
    if form:
        raise InputError(form)
    ck = _Checks(doc)
    d, p, rows, cols = doc.data, ck.p, ck.rows, ck.cols
    cloth = _check_cloth(ck)
    springs, forces = _springs_and_forces(d)
    pins = _check_pins(ck)
    probe_nodes = _check_probe_nodes(ck)
    initial = _initial(doc, p, d.get("initial", {}), ck.in_grid, cloth, pins)
    if ck.left_out:
        p.error(ck.grid_set, f"the {rows} x {cols} grid (i in 0..{rows - 1}, j in 0..{cols - 1}) has no "
                + ", no ".join(ck.left_out) + "; set those too (e.g. --set probes.nodes=[[0, 0]]) or choose a larger grid")
    st, dt, steps, length_ok, length_key = _check_length(ck)
    max_strain = _check_max_strain(ck, st, initial)
    method, controller = _check_controller(ck, st)
    substeps = _check_substeps(ck, st, method, steps, length_ok)
    out = d.get("outputs", {})
    cloth_times = _check_cloth_times(ck, out, steps, dt, length_ok, length_key)
    notes = ck.notes
    p.raise_if_errors()

    if controller is not None and controller.rules is not None:
        controller = _check_controller_rules(doc, p, controller)
    ref = d.get("reference", {"method": "none"})
    probes = d.get("probes", {})
    sha = hashlib.sha256(doc.text.encode() + repr(overrides).encode()).hexdigest()
    return Scene(
        path=doc.path, name=d.get("name", Path(doc.path).stem), description=d.get("description", ""),
        cloth=cloth, springs=springs, forces=forces, pins=tuple(pins), initial=initial,
        stepper=StepperConfig(method=method, dt=dt, steps=steps,
                        max_strain=max_strain, controller=controller,
                        duration=float(st["duration"]) if "duration" in st else None, substeps=substeps),
        probes=Probes(nodes=tuple(probe_nodes), quantities=tuple(probes.get("quantities", DEFAULT_QUANTITIES))),
        reference=ReferenceConfig(ref["method"], float(ref.get("rtol", DEFAULT_RTOL)), float(ref.get("atol", DEFAULT_ATOL))),
        outputs=Outputs(plots=tuple(out.get("plots", ())), cloth_times=tuple(cloth_times),
                        animate=bool(out.get("animate", False)), record_every=int(out.get("record_every", 1))),
        sha256=sha, overrides=tuple(overrides), notes=tuple(notes.problems))




def _check_cloth(ck: _Checks) -> Cloth:
    doc, p, c = ck.doc, ck.p, ck.d["cloth"]
    rows, cols = c["grid"]
    zero_axis = False
    for name in ("axis_i", "axis_j"):
        a = c.get(name)
        if a is not None and math.hypot(*a) == 0:
            p.error(_at(doc, ("cloth", name)), f"cloth.{name} must be a non-zero direction")
            zero_axis = True
    ai, aj = c.get("axis_i", [0, -1, 0]), c.get("axis_j", [1, 0, 0])
    cross = (ai[1] * aj[2] - ai[2] * aj[1], ai[2] * aj[0] - ai[0] * aj[2], ai[0] * aj[1] - ai[1] * aj[0])
    if not zero_axis and math.hypot(*cross) < 1e-12 * max(1e-300, math.hypot(*ai) * math.hypot(*aj)):
        p.error(_at(doc, ("cloth", "axis_j")), "cloth.axis_i and cloth.axis_j must not be parallel")
    # -- per-node masses (cloth.heavy_nodes: the heavy-node case) --
    heavy, seen_heavy = [], {}
    for k, h in enumerate(c.get("heavy_nodes", [])):
        node = (int(h["node"][0]), int(h["node"][1]))
        if not ck.in_grid(node, ("cloth", "heavy_nodes", k, "node"), "heavy node"):
            continue
        if node in seen_heavy:
            p.error(_at(doc, ("cloth", "heavy_nodes", k, "node")), f"node {list(node)} is given twice in "
                    f"cloth.heavy_nodes (also heavy_nodes[{seen_heavy[node]}])")
            continue
        seen_heavy[node] = k
        heavy.append((node, float(h["mass"])))
    return Cloth(grid=(int(rows), int(cols)), spacing=float(c["spacing"]), mass=float(c["mass"]),
                 origin=_vec(c.get("origin", (0, 0, 0))), axis_i=_vec(ai), axis_j=_vec(aj),
                 heavy_nodes=tuple(heavy))


def _springs_and_forces(d: dict):
    springs = Springs(**{name: SpringFamily(float(f["stiffness"]), float(f.get("damping", 0.0)))
                         for name, f in d["springs"].items()})
    f = d.get("forces", {})
    wind = None
    if "wind" in f:
        g = f["wind"].get("gust")
        wind = WindForce(_vec(f["wind"]["force"]),
                         Gust(float(g["amplitude"]), float(g["frequency"])) if g is not None else None)
    return springs, Forces(gravity=_vec(f["gravity"]) if "gravity" in f else None,
                           damping=float(f.get("damping", 0.0)), wind=wind)


def _check_pins(ck: _Checks) -> list:
    doc, p, d, rows, cols = ck.doc, ck.p, ck.d, ck.rows, ck.cols
    pins = []
    seen = {}
    corner_index = {"top_left": (0, 0), "top_right": (0, cols - 1),
                    "bottom_left": (rows - 1, 0), "bottom_right": (rows - 1, cols - 1)}
    for k, pin in enumerate(d.get("pins", [])):
        kp = ("pins", k)
        if ("node" in pin) == ("corner" in pin):
            p.error(_at(doc, kp), "a pin names either 'node: [i, j]' or 'corner: NAME' "
                    f"({one_of(CORNERS)}), exactly one of them")
            continue
        idx = tuple(pin["node"]) if "node" in pin else corner_index[pin["corner"]]
        if "node" in pin and not ck.in_grid(idx, kp + ("node",), "pinned node"):
            continue
        if idx in seen:
            p.error(_at(doc, kp), f"node {list(idx)} is pinned twice (also pins[{seen[idx]}])")
            continue
        seen[idx] = k
        pins.append(PinSpec((int(idx[0]), int(idx[1])), float(pin.get("release_at", math.inf))))
    return pins


def _check_probe_nodes(ck: _Checks) -> list:
    probe_nodes = []
    for k, node in enumerate(ck.d.get("probes", {}).get("nodes", [])):
        if ck.in_grid(tuple(node), ("probes", "nodes", k), "probe node"):
            probe_nodes.append((int(node[0]), int(node[1])))

    return probe_nodes


def _check_length(ck: _Checks):
    """(the stepper section as it counts, dt, steps, whether the run's length is well given, the
    key that gives it), with the scene's budgets checked against it."""
    doc, p, notes, d, rows, cols = ck.doc, ck.p, ck.notes, ck.d, ck.rows, ck.cols
    st = d["stepper"]
    dt = float(st["dt"])
    length_ok = True
    if "duration" in st and "steps" in st:
        by_cli = {k: _override(doc, ("stepper", k)) for k in ("duration", "steps")}
        if (by_cli["duration"] is None) != (by_cli["steps"] is None):
            given = "duration" if by_cli["duration"] is not None else "steps"
            other = "steps" if given == "duration" else "duration"
            notes.warning(doc.at(("stepper", other), key=True),
                          f"stepper.{other} ignored: {by_cli[given]} gives the length of the run")
            st = {k: v for k, v in st.items() if k != other}
        else:
            p.error(doc.at(("stepper", "steps"), key=True), "give either stepper.duration or stepper.steps, not both "
                    "(from the command line, remove one with --set stepper.steps=null)")
            length_ok = False
    elif "duration" not in st and "steps" not in st:
        p.error(doc.at(("stepper",), key=True), "give stepper.duration (seconds) or stepper.steps")
        length_ok = False
    length_key = ("stepper", "steps" if "steps" in st else "duration")
    # duration / dt can overflow (1e300 / 1e-15): bounded before it becomes an int
    steps = int(st["steps"]) if "steps" in st else max(1, int(round(min(st.get("duration", dt) / dt, 1e18))))
    if length_ok and "steps" not in st and dt > float(st["duration"]):
        p.error(_override(doc, ("stepper", "dt")) or _at(doc, ("stepper", "duration")), f"stepper.dt {dt:g} s is longer than stepper.duration "
                f"{float(st['duration']):g} s (the run would be one step of {dt:g} s); give a dt no longer than the "
                "duration")
    if length_ok:
        # budgets estimated before any work (fuzzycloth/limits.py): grid, steps, frames, memory
        from .. import limits
        outs = d.get("outputs", {})
        for which, msg in limits.scene_budget_problems(rows, cols, steps, outs.get("record_every", 1),
                                                       len(d.get("probes", {}).get("nodes", [])),
                                                       len(d.get("probes", {}).get("quantities", DEFAULT_QUANTITIES)),
                                                       len(outs.get("cloth_times", []))):
            if which == "steps":
                where = _override(doc, ("stepper", "dt")) or _at(doc, length_key)
            elif which == "frames" and "record_every" in outs:
                where = _at(doc, ("outputs", "record_every"))
            elif which == "frames":
                where = _at(doc, length_key)
            else:
                where = _at(doc, ("cloth", "grid"))
            p.error(where, msg)

    return st, dt, steps, length_ok, length_key


def _check_max_strain(ck: _Checks, st: dict, initial) -> float:
    doc, p = ck.doc, ck.p
    max_strain = float(st.get("max_strain", DEFAULT_MAX_STRAIN))
    start = max(abs(v - 1.0) for v in initial.stretch)
    if start >= max_strain:
        p.error(_override(doc, ("stepper", "max_strain")) or _at(doc, ("initial", "stretch")),
                f"initial.stretch {_num(initial.stretch)} starts the springs at strain {start:g}, at or past "
                f"stepper.max_strain {max_strain:g} (where a run counts as diverged); raise stepper.max_strain "
                "or stretch less")
    return max_strain


def _method_set_by(doc: Document) -> str:
    """' (set by --set stepper.method=...)' where a command line chose the method, else ''."""
    method_set = _override(doc, ("stepper", "method"))
    return f" (set by {method_set})" if method_set is not None else ""


def _check_controller(ck: _Checks, st: dict):
    """(stepper.method, its ControllerConfig or None)."""
    doc, p, notes = ck.doc, ck.p, ck.notes
    method = st["method"]
    by = _method_set_by(doc)
    ctl = st.get("controller")
    ctl_kp = ("stepper", "controller")
    controller = None
    if method not in CONTROLLED:
        if ctl is not None:
            notes.warning(_at(doc, ctl_kp, key=True),
                          f"stepper.controller ignored: method '{method}'{by} takes no controller "
                          "(only 'fuzzy' and 'linear' do); remove the section to silence this note")
    else:
        ctl = ctl or {}
        foreign = LINEAR_ONLY if method == "fuzzy" else FUZZY_ONLY
        ignored = [k for k in foreign if k in ctl]
        if ignored:
            uses = ("rules, input, output, input_scale, output_scale" if method == "fuzzy"
                    else "gain (default dt^2/m), input_scale, output_scale")
            keys = ", ".join(f"stepper.controller.{k}" for k in ignored)
            notes.warning(_at(doc, ctl_kp + (ignored[0],), key=True),
                          f"{keys} ignored: the {method} controller{by} takes {uses}")
        scales = dict(input_scale=float(ctl.get("input_scale", 1.0)),
                      output_scale=float(ctl.get("output_scale", 1.0)))
        if method == "linear":
            controller = ControllerConfig(gain=float(ctl["gain"]) if "gain" in ctl else None, **scales)
        elif "rules" not in ctl:
            p.error(_at(doc, ("stepper", "method")),
                    f"method 'fuzzy' needs stepper.controller.rules: the rule file that maps effective force "
                    "to displacement (e.g. --set stepper.controller.rules=rules/paper.yaml, relative to the "
                    "current folder)")
        else:
            rules_set = _override(doc, ctl_kp + ("rules",))
            base = Path.cwd() if rules_set is not None else Path(doc.path).parent
            rules_path = os.path.abspath(base / ctl["rules"])
            from ..yamlsource import path_problem  # an over-long name is an error, not an OSError
            problem = path_problem(rules_path)
            shipped = None
            name = str(ctl["rules"])
            if not problem and not Path(rules_path).is_file() and "/" not in name and not Path(name).suffix:
                from ..examples import find   # no such file, and a bare name: a shipped rule file's, as on the CLI
                shipped = find(name, "rules")
            if problem:
                p.error(_at(doc, ctl_kp + ("rules",)), f"rule file: {problem}")
            elif shipped is not None:
                rules_path = str(shipped.path)
            elif not Path(rules_path).is_file():
                from ..examples import examples
                rel = "the current folder (a path given with --set)" if rules_set is not None else "this config"
                names = [e.name for e in examples() if e.kind == "rules"]
                p.error(_at(doc, ctl_kp + ("rules",)),
                        f"rule file '{ctl['rules']}' not found (looked for {rules_path}; the path is relative to "
                        f"{rel}); or name a shipped rule file by its name alone{suggest(Path(name).stem, names)}: "
                        f"{', '.join(names)}")
            if not problem and Path(rules_path).is_file():
                controller = ControllerConfig(rules=rules_path, input=ctl.get("input"), output=ctl.get("output"),
                                        **scales)
    return method, controller


def _check_substeps(ck: _Checks, st: dict, method: str, steps: int, length_ok: bool) -> int:
    """stepper.substeps: plant steps of dt / substeps per step of dt (plant methods only)."""
    doc, p = ck.doc, ck.p
    substeps = int(st.get("substeps", 1))
    if substeps > 1:
        from ..methods import PLANT
        by = _method_set_by(doc)
        if method in CONTROLLED:
            p.error(_at(doc, ("stepper", "substeps")),
                    f"stepper.substeps {substeps}: method '{method}'{by} takes one step per dt (its controller "
                    f"is designed for that dt); substeps apply to the plant methods {', '.join(PLANT)}")
        elif length_ok and steps * substeps > limits.STEPS.value:
            p.error(_at(doc, ("stepper", "substeps")),
                    f"{steps} steps x {substeps} substeps is {steps * substeps} plant steps, more than the "
                    f"{limits.STEPS.value} allowed (limit steps; to go past it on purpose set {limits.STEPS.env}=N)")
    return substeps


def _check_cloth_times(ck: _Checks, out: dict, steps: int, dt: float, length_ok: bool, length_key) -> list:
    doc, p, notes = ck.doc, ck.p, ck.notes
    length_set = _override(doc, length_key) or _override(doc, ("stepper", "dt"))
    cloth_times, dropped = [], []
    for k, t in enumerate(out.get("cloth_times", []) if length_ok else []):
        kp = ("outputs", "cloth_times", k)
        if t <= steps * dt + 1e-12:
            cloth_times.append(float(t))
        elif length_set is not None and _override(doc, kp) is None:
            dropped.append(f"{t:g}")   # the command line shortened the run the file's pictures were chosen for
        else:
            p.error(_at(doc, kp), f"cloth time {t:g} is after the end of the run ({steps * dt:g} s)")
    if dropped:
        notes.warning(doc.at(("outputs", "cloth_times")),
                      f"cloth time(s) {', '.join(dropped)} s ignored: after the end of the run ({steps * dt:g} s, "
                      f"set by {length_set})")
    return cloth_times


def _initial(doc: Document, p: ProblemList, ini: dict, in_grid, cloth: Cloth, pins) -> Initial:
    """The `initial` section (its form is already checked)."""
    s = ini.get("stretch", 1.0)
    stretch = (float(s), float(s)) if isinstance(s, (int, float)) else (float(s[0]), float(s[1]))
    displace = []
    seen = {}
    for k, item in enumerate(ini.get("displace", [])):
        kp = ("initial", "displace", k)
        node = tuple(item["node"])
        if not in_grid(node, kp + ("node",), "displaced node"):
            continue
        if node in seen:
            p.error(_at(doc, kp), f"node {list(node)} is displaced twice (also initial.displace[{seen[node]}]); "
                    "give one entry per node with the whole displacement")
            continue
        seen[node] = k
        displace.append(Displacement((int(node[0]), int(node[1])), _vec(item["by"])))
    initial = Initial(stretch=stretch, velocity=_vec(ini.get("velocity", (0, 0, 0))), displace=tuple(displace))
    if displace and not p.errors:
        _check_no_coincident_neighbours(doc, p, initial, cloth, pins)
    return initial


def initial_positions(initial: Initial, cloth: Cloth, pins, rest=None):
    """(N, 3) start positions of every node. See `Initial` for the meaning; the centre of the
    stretch is the centroid, in grid coordinates, of the nodes pinned at t = 0 (pins with
    release_at > 0), or the centre of the grid when none is. `rest`: the model's rest
    positions (default: computed here as `build_cloth` does); with stretch 1 they are kept
    bit for bit."""
    import numpy as np
    rows, cols = cloth.grid
    ii, jj = np.divmod(np.arange(rows * cols), cols)
    ai = np.asarray(cloth.axis_i, dtype=float)
    aj = np.asarray(cloth.axis_j, dtype=float)
    ai, aj = ai / np.linalg.norm(ai), aj / np.linalg.norm(aj)
    if rest is None:
        rest = np.asarray(cloth.origin, dtype=float) + cloth.spacing * (ii[:, None] * ai + jj[:, None] * aj)
    x = np.array(rest, dtype=float)
    si, sj = initial.stretch
    if (si, sj) != (1.0, 1.0):
        held = [pin.node for pin in pins if pin.release_at > 0]
        ci, cj = (np.mean([n[0] for n in held]), np.mean([n[1] for n in held])) if held else \
            ((rows - 1) / 2, (cols - 1) / 2)
        x += cloth.spacing * (((si - 1.0) * (ii - ci))[:, None] * ai + ((sj - 1.0) * (jj - cj))[:, None] * aj)
    for dsp in initial.displace:
        x[cloth.node_id(dsp.node)] += dsp.by
    return x


def _check_no_coincident_neighbours(doc, p, initial, cloth, pins) -> None:
    """A displaced node must not land on a node it may share a spring with (within two grid
    steps): the spring would have no direction."""
    x = initial_positions(initial, cloth, pins)
    rows, cols = cloth.grid
    for k, dsp in enumerate(initial.displace):
        i, j = dsp.node
        a = x[cloth.node_id(dsp.node)]
        for di in range(-2, 3):
            for dj in range(-2, 3):
                ni, nj = i + di, j + dj
                if (di or dj) and 0 <= ni < rows and 0 <= nj < cols:
                    b = x[cloth.node_id((ni, nj))]
                    if math.dist(a, b) <= 1e-12 * cloth.spacing:
                        p.error(_at(doc, ("initial", "displace", k, "by")),
                                f"this displacement puts node [{i}, {j}] on node [{ni}, {nj}]; nodes joined by a "
                                "spring must not start at the same place")
                        return


def _check_controller_rules(doc: Document, p: ProblemList, ctl: ControllerConfig) -> ControllerConfig:
    """Load the rule file (its own problems carry its path:line:col), check the input and output
    named, and return the controller with both names and the file's sha256 filled in."""
    from dataclasses import replace

    rules_path = ctl.rules
    try:
        spec, sha = parsed_rules(rules_path)
    except InputError as e:   # located in the rule file; say which line of the scene file named it
        kp = ("stepper", "controller", "rules")
        if _override(doc, kp) is not None:   # given on a command line (or by a study's axis): as it is
            raise
        named = doc.at(kp)
        raise InputError([replace(q, message=f"{q.message} (in the rule file named at {named})")
                          for q in e.problems]) from None
    from ..observations import DEFAULT_OBSERVATION
    chosen = {}
    bound = _observation_binding(doc, p, ctl, spec)
    for key, names, kind in (("input", spec.input_names, "inputs"), ("output", spec.output_names, "outputs")):
        given = getattr(ctl, key)
        if key == "input" and len(names) > 1 and given is None:   # every input is fed its observation;
            # the one named (else the effective force's, else the first) is the one calibrated over
            chosen[key] = next((k for k, o in bound if o == DEFAULT_OBSERVATION), names[0])
            continue
        if given is not None:
            if given not in names:
                p.error(_at(doc, ("stepper", "controller", key)),
                        f"rule file {rules_path} has no {key} '{given}'; its {kind}: {one_of(names)}")
            chosen[key] = given
        elif len(names) != 1:
            p.error(_at(doc, ("stepper", "controller"), key=True),
                    f"rule file {rules_path} has {len(names)} {kind}; say which one the controller uses "
                    f"with controller.{key} ({one_of(names)})")
        else:
            chosen[key] = names[0]
    named_at = _at(doc, ('stepper', 'controller', 'rules'))
    for t in (t for v in spec.inputs + spec.outputs for t in v.terms if t.shape == "function"):
        p.error(t.location, f"term '{t.label}' is a Function term (a formula), which fuzzycloth evaluates in "
                "'rules show' and 'rules eval' but a cloth controller does not take (its scaling reads each "
                f"term's centre; the rule file is named at {named_at}); give the term as a shape")
        break
    for o in spec.outputs:     # the cloth needs a number at every node and step
        if o.name == chosen.get("output") and o.lock_previous:
            p.error(o.location, f"output '{o.name}' keeps the previous value where no rule fires (lock-previous), "
                    "a state over rows that a cloth controller, evaluating every node at once, does not keep (the "
                    f"rule file is named at {named_at}); give lock-previous: false and a no_fire value")
        if o.name == chosen.get("output") and spec.output_kind(o) == "tsukamoto" and _infinite_somewhere(spec, o):
            p.error(o.location, f"output '{o.name}' is infinite where a rule fires at activation 1 on a sigmoid (as "
                    f"fuzzylite gives it), but a cloth controller needs a finite number (the rule file is named at "
                    f"{named_at}); give the output terms that reach 1 inside the range (SShape, ZShape, Ramp)")
        if o.no_fire is not None and o.no_fire != o.no_fire and o.name == chosen.get("output"):
            p.error(o.location, f"output '{o.name}' says 'no_fire: nan', but a cloth controller needs a number "
                    f"where no rule fires (the rule file is named at {_at(doc, ('stepper', 'controller', 'rules'))}); "
                    "give no_fire a value (0: the node does not move there)")
    p.raise_if_errors()
    observes = tuple(bound) if [o for _, o in bound] != [DEFAULT_OBSERVATION] else None   # None: as before
    return replace(ctl, rules_sha256=sha, spec=spec, observes=observes, **chosen)


def _infinite_somewhere(spec, o) -> bool:
    """Whether a Tsukamoto output is infinite at the corners and centre of the inputs' box (the
    rule loader's smoke points) or on 257 points along each input."""
    import numpy as np

    from ..fuzzy.pointwise import evaluate
    from ..fuzzy.rulefile import smoke_points
    x = smoke_points(spec)
    lines = {v.name: np.linspace(*v.universe, 257) for v in spec.inputs}
    mid = {v.name: np.full(257, 0.5 * (v.universe[0] + v.universe[1])) for v in spec.inputs}
    with np.errstate(all="ignore"):
        ys = [evaluate(spec, x)[o.name]] + [evaluate(spec, dict(mid, **{n: g}))[o.name] for n, g in lines.items()]
    return any(np.isinf(y).any() for y in ys)


def _observation_binding(doc: Document, p: ProblemList, ctl: ControllerConfig, spec) -> list:
    """[(input, observation)] of the rule file's inputs (its `observe`; a one-input file's input
    observes the effective force unless it says otherwise). Bad bindings are errors where the
    scene names the rule file, each saying where in the rule file the input is: an input of a
    many-input file that names none, two inputs that name the same, a force-scale unit on an
    observation that is not a force."""
    from ..observations import DEFAULT_OBSERVATION, OBSERVATIONS
    where = _at(doc, ("stepper", "controller", "rules"))
    bound, seen = [], {}
    many = len(spec.inputs) > 1
    missing = [v for v in spec.inputs if many and not v.observe]
    if missing:
        p.error(where, "rule file input" + ("s " if len(missing) > 1 else " ")
                + ", ".join(f"'{v.name}' (at {v.location})" for v in missing)
                + f" need{'' if len(missing) > 1 else 's'} 'observe': a rule file with {len(spec.inputs)} inputs "
                  f"says what of each node the cloth controller feeds each one ({one_of(list(OBSERVATIONS))})")
    for v in spec.inputs:
        name = v.observe or (None if many else DEFAULT_OBSERVATION)
        at = f"rule file input '{v.name}' (at {v.location})"
        if name is None:
            continue
        if name in seen:
            p.error(where, f"{at} observes '{name}', as input '{seen[name]}' does; each input observes "
                           f"something else ({one_of(list(OBSERVATIONS))})")
        seen[name] = v.name
        if v.unit == "force_scale" and not OBSERVATIONS[name].force:
            p.error(where, f"{at} observes '{name}' (in {OBSERVATIONS[name].unit}), which is not a force: "
                           "'unit: force_scale' applies to the force observations only ("
                           + ", ".join(k for k, o in OBSERVATIONS.items() if o.force) + ")")
        bound.append((v.name, name))
    return bound


_PARSED: dict = {}


def parsed_rules(path: str):
    """(spec, sha256 of the text) of the rule file at `path`: read bounded (regular files only,
    utf-8), parsed and validated once per content; InputError located in the file otherwise."""
    from ..yamlsource import read_text
    text = read_text(path, "a rule file")
    sha = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return _parsed_rules(path, sha, text), sha


def _parsed_rules(path: str, sha: str, text: str):
    """The rule file parsed and validated once per content (a study's cases share one rule file)."""
    key = (path, sha)
    if key not in _PARSED:
        from ..fuzzy.rulefile import load_rules  # imported only for scenes with a fuzzy controller
        if len(_PARSED) > 64:
            _PARSED.clear()
        _PARSED[key] = load_rules(path, text)
    return _PARSED[key]
