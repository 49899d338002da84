"""Study files (`format: fuzzycloth/study`, version 1): load, check the form (schema), then the
meaning, and expand to cases.

    format: fuzzycloth/study
    version: 1
    name: dt_sweep
    scene: ../paper_flag.yaml          # relative to this file; a list makes an axis 'scene'
    set: {stepper.duration: 2}         # fixed overrides (or a list of KEY=VALUE strings)
    axes:
      - {key: stepper.dt, log: {from: 0.001, to: 0.05, num: 6}}
      - {rules: ../../rules/*.yaml}
    groups: [...]                      # optional parts, each crossed with the top-level axes
    metrics: [outcome, error_rms, cpu_s_per_sim_s]
    report: {kind: work_precision}

A scheduler is never read from a file (`--scheduler` on the command line only): a Dask scheduler
can run code in the client, and a study file may come from anyone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError, Location, Problem, ProblemList, one_of, suggest
from ..limits import STUDY_CASES, excerpt
from ..schema import KINDS, check_form, load_schema
from ..yamlsource import Document, load_document, path_problem
from .axes import Axis, GlobTooWide, axis_name, axis_points, overrides_of, product, rule_files

FORMAT = "fuzzycloth/study"
DEFAULT_METRICS = ("outcome", "outcome_reason", "dt", "steps", "ms_per_step", "cpu_s_per_sim_s", "max_strain",
                   "frozen_components", "saturated_share", "time_scale", "error_rms", "error_final", "error_max")
STABILITY_METRICS = {"omega_max_rest", "omega_max_deformed"}
COST_METRICS = ("cost_s_per_sim_s", "cost_spread")   # the quiet pass (executors._cost_pass)
AXIS_KINDS = ("values", "linear", "log", "rules", "variants", "zip")


@dataclass(frozen=True)
class ReportKind:
    """A study report's `kind:` (its section, written by fuzzycloth.study.report) and the metrics it needs."""
    name: str
    needs: tuple = ()
    about: str = ""


#: the one registry of report kinds, read by the study schema's enum and the report
REPORT_KINDS: dict = {k.name: k for k in (
    ReportKind("table", about="the cases' metrics, one row per case"),
    ReportKind("work_precision", ("error_rms", "cpu_s_per_sim_s"), "error against CPU time per simulated second"),
    ReportKind("stability", about="the outcome per dt x stiffness"),
    ReportKind("designs", ("error_rms", "ms_per_step"), "the rule files ranked by the ranking rule"),
)}


@dataclass(frozen=True)
class Case:
    scene: str              # absolute path of the base scene
    overrides: tuple        # KEY=VALUE strings, applied in order
    labels: dict            # axis name -> value (or label)
    group: str = ""


@dataclass(frozen=True)
class Study:
    path: str
    name: str
    description: str
    cases: tuple
    axis_names: tuple
    metrics: tuple
    want: tuple
    report: dict
    workers: int | None = None
    data: dict = field(default_factory=dict, compare=False)
    # override string -> where it was written (a study file's line:col, a sweep's --set option), so
    # that a refused value is located there and not at a --set the user never typed
    origins: dict = field(default_factory=dict, compare=False)


def load_study(path, overrides=(), text=None) -> Study:
    doc = load_document(path, text)
    if not isinstance(doc.data, dict):
        raise InputError(Problem(doc.at(()), "a study file must be a YAML mapping"))
    fmt = doc.data.get("format")
    if fmt in KINDS and fmt != FORMAT:
        raise InputError(Problem(doc.at(("format",)), f"this is {KINDS[fmt]}; 'fuzzycloth study' takes a study "
                                                      "file (format: fuzzycloth/study)"))
    form = check_form(doc, "study-1")
    if form:
        raise InputError(form)
    return study_from_document(doc, tuple(overrides))


def study_from_data(data: dict, where: str, overrides=(), origins=None) -> Study:
    """A study built in code (the `compare`/`sweep` shortcuts, `fuzzycloth paper`): the same checks,
    located at `where` (a file path relative to which the data's paths are read); `origins` says
    where each of its overrides was typed (e.g. {override: Location('--set KEY=a,b')})."""
    doc = Document(path=str(where), data=data, text="")
    form = check_form(doc, "study-1")
    if form:
        raise InputError(form)
    study = study_from_document(doc, tuple(overrides))
    study.origins.update(origins or {})
    return study


def _origins(doc: Document, base: Path) -> dict:
    """Where each override of the study file's `set`, axes and groups was written: override string
    -> Location (its value's line:col)."""
    from .axes import RULES_KEY, override
    d, out = doc.data, {}

    def of_set(spec, kp):
        items = spec.items() if isinstance(spec, dict) else enumerate(spec or [])
        for k, v in items:
            out[override(k, v) if isinstance(spec, dict) else str(v)] = doc.at(kp + (k,))

    def of_axis(ax, kp):
        if "zip" in ax:
            for i, m in enumerate(ax["zip"]):
                of_axis(m, kp + ("zip", i))
        elif "variants" in ax:
            for i, v in enumerate(ax["variants"]):
                of_set(v.get("set"), kp + ("variants", i, "set"))
                for f in (rule_files(v["rules"], base) if "rules" in v else ()):
                    out[override(RULES_KEY, str(f))] = doc.at(kp + ("variants", i, "rules"))
        elif "values" in ax:
            for i, pt in enumerate(axis_points(ax, base)):
                out.update((o, doc.at(kp + ("values", i))) for o in pt.overrides)
        else:
            kind = next(k for k in ("linear", "log", "rules") if k in ax)
            for pt in axis_points(ax, base):
                out.update((o, doc.at(kp + (kind,))) for o in pt.overrides)

    of_set(d.get("set"), ("set",))
    for k, ax in enumerate(d.get("axes", [])):
        of_axis(ax, ("axes", k))
    for g, grp in enumerate(d.get("groups", [])):
        of_set(grp.get("set"), ("groups", g, "set"))
        for k, ax in enumerate(grp.get("axes", [])):
            of_axis(ax, ("groups", g, "axes", k))
    return out


def _key_problem(key: str) -> str | None:
    """Why `key` is not a key path of a scene (None when it is)."""
    schema = load_schema("scene-1")
    node = schema
    parts = key.split(".")
    for n, part in enumerate(parts):
        while "$ref" in node:
            node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
        if node.get("type") == "array" or "items" in node:
            if not part.isdigit():
                return f"{'.'.join(parts[:n])} is a list: index it with a number"
            node = node.get("items", {})
            continue
        props = node.get("properties")
        if props is None:
            return None if node.get("type") == "object" else (
                f"{'.'.join(parts[:n])} is a single value, not a mapping" if n else None)
        if part not in props:
            where = ".".join(parts[:n]) or "a scene"
            return f"'{part}' is not a key of {where}{suggest(part, props)}; allowed: {one_of(props)}"
        node = props[part]
    return None


def study_from_document(doc: Document, cli_overrides: tuple, file_kind: str = "study file") -> Study:
    """The study `doc` describes (its form already checked); `file_kind` names the file its paths are
    relative to in messages (a tuning file's sections are studies too)."""
    d = doc.data
    base = Path(doc.path).resolve().parent
    p = ProblemList()
    scenes = d["scene"] if isinstance(d["scene"], list) else [d["scene"]]
    scene_paths = []
    for k, s in enumerate(scenes):
        kp = ("scene", k) if isinstance(d["scene"], list) else ("scene",)
        why = path_problem(str(base / s))   # a NUL, a part past 255 bytes, a path past path_chars: said, not raised
        if why:
            p.error(doc.at(kp), f"scene '{excerpt(s)}': {why}")
            scene_paths.append(str(base / "-"))
            continue
        full = (base / s).resolve()
        if not full.is_file():
            p.error(doc.at(kp), f"scene '{excerpt(s)}' not found (looked for {excerpt(full, 200)}; the path is "
                                f"relative to this {file_kind})")
        scene_paths.append(str(full))

    def check_set(spec, kp):
        items = spec.items() if isinstance(spec, dict) else enumerate(spec or [])
        for k, v in items:
            key = k if isinstance(spec, dict) else str(v).partition("=")[0]
            if not isinstance(spec, dict) and "=" not in str(v):
                p.error(doc.at(kp + (k,)), f"'{v}' must read KEY.PATH=VALUE, e.g. stepper.dt=0.01")
                continue
            why = _key_problem(key)
            if why:
                p.error(doc.at(kp + (k,), key=isinstance(spec, dict)), f"{key}: {why}")

    def check_axis(ax, kp):
        kinds = [k for k in AXIS_KINDS if k in ax]
        if len(kinds) != 1:
            p.error(doc.at(kp), "an axis takes exactly one of " + one_of(AXIS_KINDS)
                    + (f"; this one has {one_of(kinds)}" if kinds else ""))
            return 0
        kind = kinds[0]
        keys = ax.get("key")
        keys = [keys] if isinstance(keys, str) else list(keys or [])
        if kind in ("values", "linear", "log") and not keys:
            p.error(doc.at(kp), f"an axis with '{kind}' needs 'key': the scene entry it sets, e.g. stepper.dt")
        if kind in ("variants", "zip") and keys:
            p.error(doc.at(kp + ("key",), key=True), f"an axis with '{kind}' takes no 'key' (its parts name theirs)")
        for i, key in enumerate(keys):
            why = _key_problem(key)
            if why:
                p.error(doc.at(kp + ("key",) + ((i,) if isinstance(ax["key"], list) else ())), f"{key}: {why}")
        if kind == "log":
            r = ax["log"]
            if r["from"] <= 0 or r["to"] <= 0:
                p.error(doc.at(kp + ("log",)), f"a log range needs from > 0 and to > 0, got {r['from']:g}..{r['to']:g}")
        if kind in ("linear", "log"):
            num = ax[kind]["num"]
            if num > STUDY_CASES.value:   # before numpy is asked for the points
                p.error(doc.at(kp + (kind, "num")),
                        STUDY_CASES.exceeded("the axis's point count (each point is a case)", num))
                return 0
            return num
        if kind == "values":
            return len(ax["values"])
        if kind == "rules":
            try:
                files = rule_files(ax["rules"], base)
            except GlobTooWide as e:
                p.error(doc.at(kp + ("rules",)), str(e))
                return 0
            if not files:
                p.error(doc.at(kp + ("rules",)),
                        f"no rule file matches '{excerpt(ax['rules'])}' (relative to this {file_kind})")
            check_rule_files(files, p)
            return len(files)
        if kind == "variants":
            seen, points = {}, 0
            for i, v in enumerate(ax["variants"]):
                check_set(v.get("set"), kp + ("variants", i, "set"))
                points += 1
                if "rules" in v:
                    try:
                        files = rule_files(v["rules"], base)
                    except GlobTooWide as e:
                        p.error(doc.at(kp + ("variants", i, "rules")), str(e))
                        continue
                    if not files:
                        p.error(doc.at(kp + ("variants", i, "rules")),
                                f"no rule file matches '{excerpt(v['rules'])}' (relative to this {file_kind})")
                    check_rule_files(files, p)
                    points += len(files) - 1
                if "rules" not in v and v["label"] in seen:
                    p.error(doc.at(kp + ("variants", i, "label")),
                            f"variant label '{v['label']}' is used twice (also variants[{seen[v['label']]}])")
                seen.setdefault(v["label"], i)
            return points
        lengths = [check_axis(m, kp + ("zip", i)) for i, m in enumerate(ax["zip"])]
        if len(set(lengths)) > 1:
            p.error(doc.at(kp + ("zip",)), "zipped axes must have the same number of points, got "
                    + ", ".join(map(str, lengths)))
        return min(lengths) if lengths else 0

    check_set(d.get("set"), ("set",))
    top = d.get("axes", [])
    top_points = math.prod(check_axis(ax, ("axes", k)) for k, ax in enumerate(top)) * len(scene_paths)
    total = 0
    for g, grp in enumerate(d.get("groups", [])):
        check_set(grp.get("set"), ("groups", g, "set"))
        total += top_points * math.prod(check_axis(ax, ("groups", g, "axes", k))
                                        for k, ax in enumerate(grp.get("axes", [])))
    total = total if d.get("groups") else top_points
    if total > STUDY_CASES.value:   # counted from the axes' lengths: no point or case is made
        p.error(doc.at(("axes",) if top else ("scene",), key=True),
                STUDY_CASES.exceeded("the study's case count (the product of its axes"
                                     + (", summed over its groups" if d.get("groups") else "")
                                     + (f", {len(scene_paths)} scenes" if len(scene_paths) > 1 else "") + ")", total))
    names = [axis_name(ax, k) for k, ax in enumerate(top)]
    for g, grp in enumerate(d.get("groups", [])):
        gn = [axis_name(ax, k) for k, ax in enumerate(grp.get("axes", []))]
        for k, n in enumerate(gn):
            if n in names:
                p.error(doc.at(("groups", g, "axes", k)), f"axis name '{n}' is also a top-level axis; give it "
                        "another name with 'name:'")
    dup = {n for n in names if names.count(n) > 1}
    for k, n in enumerate(names):
        if n in dup:
            p.error(doc.at(("axes", k)), f"two axes are named '{n}'; give one another name with 'name:'")
    metrics = tuple(d.get("metrics", DEFAULT_METRICS))
    if {"cpu_s_per_sim_s", "ms_per_step"} & set(metrics):   # a cost measured in the crowd: its quiet-pass twin too
        metrics += tuple(m for m in COST_METRICS if m not in metrics)
    kind = d.get("report", {}).get("kind", "table")
    need = REPORT_KINDS[kind].needs if kind in REPORT_KINDS else ()
    lacking = [m for m in need if m not in metrics]
    if lacking:
        p.error(doc.at(("metrics",)), f"report kind '{kind}' needs the metric{'s' if len(lacking) > 1 else ''} "
                + ", ".join(f"'{m}'" for m in lacking))
    p.raise_if_errors()

    fixed = overrides_of(d.get("set"))
    top_axes = [Axis(n, tuple(axis_points(ax, base))) for n, ax in zip(names, top)]
    # a list of scenes is the slowest axis, 'scene', labelled by each file's stem
    scene_axis = [(Path(s).stem, s) for s in scene_paths] if len(scene_paths) > 1 else [(None, scene_paths[0])]
    groups = d.get("groups") or [{"name": ""}]
    cases = []
    all_names = (["scene"] if len(scene_paths) > 1 else []) + [a.name for a in top_axes]
    for grp in groups:
        g_axes = [Axis(axis_name(ax, k), tuple(axis_points(ax, base))) for k, ax in enumerate(grp.get("axes", []))]
        all_names += [a.name for a in g_axes if a.name not in all_names]
        g_fixed = overrides_of(grp.get("set"))
        for stem, scene in scene_axis:
            for labels, ovr in product(top_axes + g_axes):
                if stem is not None:
                    labels = {"scene": stem, **labels}
                if grp["name"]:
                    labels = {"group": grp["name"], **labels}
                cases.append(Case(scene, tuple(fixed) + tuple(g_fixed) + ovr + tuple(cli_overrides), labels,
                                  grp["name"]))
    if d.get("groups"):
        all_names.insert(0, "group")
    want = ("stability",) if STABILITY_METRICS & set(metrics) else ()
    return Study(path=str(doc.path), name=d.get("name", Path(doc.path).stem), description=d.get("description", ""),
                 cases=tuple(cases), axis_names=tuple(all_names), metrics=metrics, want=want,
                 report=dict(d.get("report", {})), workers=d.get("workers"), data=d,
                 origins=_origins(doc, base) if doc.text else {})


def check_rule_files(files, p) -> None:
    """Every rule file an axis names is validated before anything runs: its problems (located in
    that file) join the study's, so a malformed one refuses the study instead of becoming a failed
    case (as the README promises for every command that takes a rule file)."""
    from ..scene.config import parsed_rules   # the scenes' own cache: the cases' scenes parse none again
    for f in files:
        try:
            parsed_rules(str(f))
        except InputError as e:
            p.problems.extend(e.problems)


def check_cases(study: Study, notes: list | None = None):
    """Load the cases' scenes until every base scene and every override of the study has been in
    one, so that a bad key or value anywhere in the study (any axis point, not only the first
    case's) is refused before anything runs, located where it was written; at most one load per
    scene and axis point, not one per case. Returns the first case's scene; `notes` (a list)
    receives each distinct warning of those scenes (what a case's scene ignores, and why) once."""
    from .cases import load_case_scene
    if not study.cases:
        raise InputError(Problem(Location(study.path), "the study has no cases (an axis is empty)"))
    seen, problems, first = set(), [], None
    for n, case in enumerate(study.cases):
        parts = (("scene", case.scene),) + tuple(case.overrides)
        if n and all(x in seen for x in parts):
            continue
        seen.update(parts)
        try:
            scene = load_case_scene(case.scene, case.overrides, study.origins)
        except InputError as e:
            problems.extend(e.problems)
            continue
        first = scene if first is None else first
        if notes is not None:
            notes.extend(w for w in scene.notes if w not in notes)
    if problems:
        raise InputError(sorted(problems, key=lambda q: (q.location.path, q.location.line, q.location.col)))
    return first
