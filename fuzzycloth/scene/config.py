"""Scene configs: load, apply `--set` overrides, check the form (schema), then the meaning.

Nothing here imports skfuzzy: a fuzzy controller's rule file is validated (and skfuzzy
imported) only when the scene declares `method: fuzzy`.
"""
from __future__ import annotations

import copy
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..errors import InputError, Location, Problem, ProblemList, one_of
from ..schema import check_form, require_kind
from ..yamlsource import Document, load_document, parse_value

FORMAT = "fuzzycloth/scene"
CORNERS = ("top_left", "top_right", "bottom_left", "bottom_right")
DEFAULT_QUANTITIES = ("position", "displacement")


@dataclass(frozen=True)
class Scene:
    """A validated scene. `data` is the config as plain data (after overrides, with defaults)."""
    path: str
    name: str
    data: dict
    steps: int
    dt: float
    pins: tuple                # ((node_index (i, j), release_time), ...)
    rules_path: str | None     # resolved rule file for method: fuzzy
    sha256: str
    overrides: tuple = field(default=())

    @property
    def method(self) -> str:
        return self.data["stepper"]["method"]

    def get(self, dotted: str, default=None):
        node = self.data
        for k in dotted.split("."):
            if not isinstance(node, dict) or k not in node:
                return default
            node = node[k]
        return node


def apply_overrides(doc: Document, overrides: list[str]) -> None:
    """`--set a.b.c=value`: value is read as a YAML scalar or flow list ([1, 0, 0]);
    `--set a.b.c=null` removes the entry."""
    for item in overrides:
        loc = Location(f"--set {item}")
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise InputError(Problem(loc, "an override must read KEY.PATH=VALUE, e.g. stepper.dt=0.03"))
        try:
            value = parse_value(text) if text.strip() else None
        except yaml.YAMLError as e:
            raise InputError(Problem(loc, f"cannot read the value '{text}': {getattr(e, 'problem', e)}")) from None
        parts = tuple(int(k) if k.isdecimal() and len(k) < 10 else k for k in key.split("."))  # harden: bounded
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


def load_scene(path: str | Path, overrides: list[str] = (), text: str | None = None) -> Scene:
    doc = load_document(path, text)
    if not isinstance(doc.data, dict):
        raise InputError(Problem(doc.at(()), "a scene config must be a YAML mapping"))
    apply_overrides(doc, list(overrides))
    return _check(doc, tuple(overrides))


def check_scene_document(doc: Document):
    """For `fuzzycloth check`: (summary line, warnings)."""
    scene = _check(doc, ())
    return (f"scene: {scene.data['cloth']['grid'][0]}x{scene.data['cloth']['grid'][1]} nodes, "
            f"{scene.method}, dt {scene.dt:g}, {scene.steps} steps"), []


def _check(doc: Document, overrides) -> Scene:
    require_kind(doc, FORMAT)
    form = check_form(doc, "scene-1")
    if form:
        raise InputError(form)
    p = ProblemList()
    d = doc.data
    rows, cols = d["cloth"]["grid"]
    st = d["stepper"]
    dt = float(st["dt"])
    if "duration" in st and "steps" in st:
        p.error(doc.at(("stepper", "steps"), key=True), "give either stepper.duration or stepper.steps, not both")
    elif "duration" not in st and "steps" not in st:
        p.error(doc.at(("stepper",), key=True), "give stepper.duration (seconds) or stepper.steps")
    # harden: duration / dt can overflow (1e300 / 1e-15): bounded before it becomes an int
    ratio = st.get("duration", dt) / dt
    steps = int(st["steps"]) if "steps" in st else max(1, int(round(min(ratio, 1e18))))
    # --- harden (issue 9): budgets estimated before any work (fuzzycloth/limits.py)
    from .. import limits
    n_probes = len(d.get("probes", {}).get("nodes", []))
    n_quant = len(d.get("probes", {}).get("quantities", DEFAULT_QUANTITIES))
    for which, msg in limits.scene_budget_problems(rows, cols, steps, d.get("outputs", {}).get("record_every", 1),
                                                   n_probes, n_quant):
        key = {"grid": ("cloth", "grid"), "steps": ("stepper",),
               "frames": ("outputs", "record_every") if "record_every" in d.get("outputs", {}) else
               ("stepper", "steps" if "steps" in st else "duration"), "memory": ("cloth", "grid")}[which]
        p.error(doc.at(key), msg)
    # --- end harden

    def in_grid(idx, keypath, what):
        i, j = idx
        if not (0 <= i < rows and 0 <= j < cols):
            p.error(doc.at(keypath), f"{what} [{i}, {j}] is outside the {rows} x {cols} grid "
                    f"(i in 0..{rows - 1}, j in 0..{cols - 1})")
            return False
        return True

    # orientation
    zero_axis = False
    for name in ("axis_i", "axis_j"):
        a = d["cloth"].get(name)
        if a is not None and math.hypot(*a) == 0:
            p.error(doc.at(("cloth", name)), f"cloth.{name} must be a non-zero direction")
            zero_axis = True
    ai, aj = d["cloth"].get("axis_i", [0, -1, 0]), d["cloth"].get("axis_j", [1, 0, 0])
    cross = (ai[1] * aj[2] - ai[2] * aj[1], ai[2] * aj[0] - ai[0] * aj[2], ai[0] * aj[1] - ai[1] * aj[0])
    if not zero_axis and math.hypot(*cross) < 1e-12 * max(1e-300, math.hypot(*ai) * math.hypot(*aj)):
        p.error(doc.at(("cloth", "axis_j")), "cloth.axis_i and cloth.axis_j must not be parallel")

    # pins
    pins = []
    seen = {}
    corner_index = {"top_left": (0, 0), "top_right": (0, cols - 1),
                    "bottom_left": (rows - 1, 0), "bottom_right": (rows - 1, cols - 1)}
    for k, pin in enumerate(d.get("pins", [])):
        kp = ("pins", k)
        if ("node" in pin) == ("corner" in pin):
            p.error(doc.at(kp), "a pin names either 'node: [i, j]' or 'corner: NAME' "
                    f"({one_of(CORNERS)}), exactly one of them")
            continue
        idx = tuple(pin["node"]) if "node" in pin else corner_index[pin["corner"]]
        if "node" in pin and not in_grid(idx, kp + ("node",), "pinned node"):
            continue
        if idx in seen:
            p.error(doc.at(kp), f"node {list(idx)} is pinned twice (also pins[{seen[idx]}])")
            continue
        seen[idx] = k
        pins.append((idx, float(pin.get("release_at", math.inf))))
    for k, node in enumerate(d.get("probes", {}).get("nodes", [])):
        in_grid(tuple(node), ("probes", "nodes", k), "probe node")

    # controller
    method = st["method"]
    ctl = st.get("controller")
    rules_path = None
    if method in ("fuzzy", "linear"):
        if method == "fuzzy":
            if not ctl or "rules" not in ctl:
                p.error(doc.at(("stepper", "method")), "method 'fuzzy' needs stepper.controller.rules: "
                        "the rule file that maps effective force to displacement")
            else:
                for k in ("gain",):
                    if k in ctl:
                        p.error(doc.at(("stepper", "controller", k), key=True),
                                f"'{k}' belongs to the linear controller; the fuzzy one takes rules, input, "
                                "output, input_scale, output_scale")
                rules_path = str((Path(doc.path).parent / ctl["rules"]))
                from ..yamlsource import path_problem  # harden: an over-long name is an error, not an OSError
                if path_problem(rules_path):
                    p.error(doc.at(("stepper", "controller", "rules")), f"rule file: {path_problem(rules_path)}")
                    rules_path = None
                elif not Path(rules_path).is_file():
                    p.error(doc.at(("stepper", "controller", "rules")),
                            f"rule file '{ctl['rules']}' not found (looked for {rules_path}; the path is relative "
                            "to this config)")
                    rules_path = None
        else:
            for k in ("rules", "input", "output"):
                if ctl and k in ctl:
                    p.error(doc.at(("stepper", "controller", k), key=True),
                            f"'{k}' belongs to the fuzzy controller; the linear one takes gain "
                            "(default dt^2/m), input_scale, output_scale")
    elif ctl is not None:
        p.error(doc.at(("stepper", "controller"), key=True),
                f"stepper.controller applies to methods 'fuzzy' and 'linear', not '{method}'; remove it "
                "(from the command line: --set stepper.controller=null)")

    length_ok = ("duration" in st) != ("steps" in st)
    for k, t in enumerate(d.get("outputs", {}).get("cloth_times", []) if length_ok else []):
        if t > steps * dt + 1e-12:
            p.error(doc.at(("outputs", "cloth_times", k)), f"cloth time {t:g} is after the end of the run "
                    f"({steps * dt:g} s)")
    p.raise_if_errors()
    if rules_path is not None:
        _check_controller_rules(doc, p, rules_path, ctl)
    data = copy.deepcopy(d)
    data.setdefault("forces", {})
    data.setdefault("probes", {"nodes": [], "quantities": list(DEFAULT_QUANTITIES)})
    data["probes"].setdefault("nodes", [])
    data["probes"].setdefault("quantities", list(DEFAULT_QUANTITIES))
    data.setdefault("reference", {"method": "none"})
    data.setdefault("outputs", {})
    data["outputs"].setdefault("plots", [])
    data["outputs"].setdefault("cloth_times", [])
    sha = hashlib.sha256(doc.text.encode() + repr(overrides).encode()).hexdigest()
    return Scene(path=doc.path, name=d.get("name", Path(doc.path).stem), data=data, steps=steps, dt=dt,
                 pins=tuple(pins), rules_path=rules_path, sha256=sha, overrides=overrides)


def _check_controller_rules(doc: Document, p: ProblemList, rules_path: str, ctl: dict) -> None:
    from ..fuzzy.rulefile import load_rules  # imported only for scenes with a fuzzy controller
    spec = load_rules(rules_path)           # its own problems carry the rule file's path:line:col
    for key, names, kind in (("input", spec.input_names, "inputs"), ("output", spec.output_names, "outputs")):
        if key in ctl:
            if ctl[key] not in names:
                p.error(doc.at(("stepper", "controller", key)),
                        f"rule file {rules_path} has no {key} '{ctl[key]}'; its {kind}: {one_of(names)}")
        elif len(names) != 1:
            p.error(doc.at(("stepper", "controller"), key=True),
                    f"rule file {rules_path} has {len(names)} {kind}; say which one the controller uses "
                    f"with controller.{key} ({one_of(names)})")
    if len(spec.input_names) > 1:
        p.error(doc.at(("stepper", "controller", "rules")),
                f"the cloth controller feeds one observation (the effective force); rule file {rules_path} "
                f"has {len(spec.input_names)} inputs")
    p.raise_if_errors()
