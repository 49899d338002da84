"""Tuning files (`format: fuzzycloth/tune`, version 1): load, check the form (schema), then the
meaning, and resolve the training and validation studies.

    format: fuzzycloth/tune
    version: 1
    name: sanity
    rules: ../../rules/paper.yaml            # the starting design (relative to this file)
    free:
      terms:                                  # term parameters; each shape's order kept by construction
        - {variable: displacement, range: [0.5, 2], symmetric: true, points: 241}
      scales:                                 # a factor on a whole variable (universe and terms)
        - {variable: effective_force, with: displacement, range: [0.5, 40]}
      consequents: false                      # rule conclusions free among the output's terms
    training:                                 # a study: scene, set, axes, groups
      scene: ../paper_flag.yaml
      set: {stepper.dt: 0.01, stepper.duration: 2.0}
    validation: {...}                         # held out: never seen by the search
    objective: {metric: error_rms, aggregate: gmean}
    second: {metric: ms_per_step, aggregate: median}   # optional: a Pareto search
    non_ok: {penalty: 10.0, constraint: false}
    sampler: {name: tpe, seed: 1}
    budget: {trials: 60, batch: 2}
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError, Location, Problem, ProblemList, one_of, suggest
from ..schema import check_form
from ..limits import excerpt
from ..yamlsource import Document, load_document, path_problem

FORMAT = "fuzzycloth/tune"
DEFAULT_RANGE = (0.5, 2.0)
DEFAULT_SCALE_RANGE = (0.25, 4.0)
DEFAULT_TRIALS = 50
BASELINES = ("symplectic_euler", "implicit_euler")   # run by default (any of methods.TUNE_BASELINES may be asked for)


@dataclass(frozen=True)
class Sampler:
    """An Optuna sampler a tuning file may name (built in fuzzycloth.tune.run)."""
    name: str
    objectives: tuple          # how many objectives it searches
    constraints: bool          # whether it takes non_ok.constraint


#: the one registry of samplers, read by the tuning schema's enum
SAMPLERS: dict = {s.name: s for s in (
    Sampler("tpe", (1, 2), True), Sampler("cmaes", (1,), False), Sampler("nsga2", (2,), True),
    Sampler("random", (1, 2), False),
)}
STUDY_KEYS = ("scene", "set", "axes", "groups", "description", "name")


@dataclass(frozen=True)
class FreeTerms:
    variable: str
    terms: tuple            # labels
    range: tuple            # factor range of each increment / width
    symmetric: bool
    points: int | None
    location: Location


@dataclass(frozen=True)
class FreeScale:
    variable: str
    also: str | None        # a second variable scaled by the same factor
    range: tuple
    location: Location


@dataclass(frozen=True)
class Objective:
    metric: str
    aggregate: str
    direction: str

    def describe(self) -> str:
        return f"{self.aggregate} of {self.metric} over the cases ({self.direction})"


@dataclass(frozen=True)
class Tuning:
    path: str
    name: str
    description: str
    rules: str                      # absolute path of the starting rule file
    base: object                    # its FuzzySystemSpec
    free_terms: tuple
    free_scales: tuple
    consequents: bool
    training: object                # fuzzycloth.study.spec.Study
    validation: object | None
    objectives: tuple               # one or two Objective
    penalty: float
    constraint: bool
    sampler: str
    seed: int
    startup_trials: int | None
    trials: int
    batch: int | None
    baselines: tuple
    input: str                      # the controller's input and output variables (from the training scene)
    output: str
    goals: tuple = ()               # dicts: checked on the best design, reported met or not
    data: dict = field(default_factory=dict, compare=False)


def load_tuning(path, text=None, doc=None) -> Tuning:
    """The tuning file at `path` (or its `text`, or its already loaded `doc`), checked."""
    doc = doc if doc is not None else load_document(path, text)
    if not isinstance(doc.data, dict):
        raise InputError(Problem(doc.at(()), "a tuning file must be a YAML mapping (format: fuzzycloth/tune)"))
    fmt = doc.data.get("format")
    if isinstance(fmt, str) and fmt != FORMAT and fmt.startswith("fuzzycloth/"):
        raise InputError(Problem(doc.at(("format",)), f"this is a {fmt} file; 'fuzzycloth tune' takes a tuning file "
                                                      f"(format: {FORMAT})"))
    form = check_form(doc, "tune-1")
    for section in ("training", "validation"):
        if isinstance(doc.data.get(section), dict):
            form += _study_form(doc, section)
    if form:
        raise InputError(sorted(form, key=lambda p: (p.location.line, p.location.col)))
    return _meaning(doc)


def _sub_document(doc: Document, section: str) -> Document:
    """The `training` or `validation` section as a study document, located in the tuning file."""
    n = 1
    marks = {k[n:]: v for k, v in doc.value_marks.items() if k[:n] == (section,)}
    keys = {k[n:]: v for k, v in doc.key_marks.items() if k[:n] == (section,)}
    import re
    name = doc.data.get("name")
    name = name if isinstance(name, str) and re.fullmatch(r"[A-Za-z0-9_.-]+", name) else \
        (re.sub(r"[^A-Za-z0-9_.-]", "_", Path(doc.path).stem) or "tuning")
    data = {"format": "fuzzycloth/study", "version": 1, "name": f"{name}-{section}", **doc.data[section]}
    return Document(path=doc.path, data=data, value_marks=marks, key_marks=keys, text=doc.text)


def _study_form(doc: Document, section: str) -> list:
    sub = _sub_document(doc, section)
    problems = []
    from ..schema import load_schema
    refused = load_schema("study-1").get("x-command-line-only", {})
    for k in sub.data:
        if k in refused:
            problems.append(Problem(doc.at((section, k), key=True), refused[k]))
        elif k not in STUDY_KEYS + ("format", "version"):
            problems.append(Problem(doc.at((section, k), key=True),
                                    f"'{k}' is not a key of {section}{suggest(k, STUDY_KEYS)}; a {section} section is a "
                                    f"study without format, metrics or report: {one_of(STUDY_KEYS)}"))
    if problems:
        return problems
    return check_form(sub, "study-1")


def _labels(case) -> str:
    return "(" + ", ".join(f"{k}={v}" for k, v in case.labels.items()) + ")" if case.labels else "(the only one)"


#: what a case's physics, dt and length are read with: its scene as a plant run, so a rule file the
#: scene names (which the tuned design replaces) is never loaded
PHYSICS_ONLY = ("stepper.method=symplectic_euler", "stepper.controller=null", "reference.method=none")


def physics_scenes(cases) -> list:
    """The cases' scenes read for their physics, dt and length only (PHYSICS_ONLY); a scene and
    its overrides are read once per call, however often the case lists repeat them."""
    from ..study.cases import load_case_scene
    read = {}
    for c in cases:
        key = (c.scene, tuple(c.overrides))
        if key not in read:
            read[key] = load_case_scene(c.scene, key[1] + PHYSICS_ONLY)
    return [read[(c.scene, tuple(c.overrides))] for c in cases]


def shared_cases(training, validation) -> list:
    """[(validation case, training case)] that run the same case: the same physics (cloth,
    springs, forces, pins, initial state, end time), dt and number of steps."""
    cases = list(training.cases) + list(validation.cases)
    keys = [(sc.physics_key(), repr(float(sc.dt)), int(sc.steps)) for sc in physics_scenes(cases)]
    seen = {}
    for c, k in zip(training.cases, keys):
        seen.setdefault(k, c)
    return [(c, seen[k]) for c, k in zip(validation.cases, keys[len(training.cases):]) if k in seen]


def _meaning(doc: Document) -> Tuning:
    from ..fuzzy.rulefile import load_rules
    from ..fuzzy.membership import SHAPES
    from ..study.spec import DEFAULT_METRICS, Study, study_from_document
    d = doc.data
    p = ProblemList()
    base_dir = Path(doc.path).resolve().parent
    why = path_problem(str(base_dir / d["rules"]))   # a NUL, a part past 255 bytes, a path past path_chars
    if why:
        raise InputError(Problem(doc.at(("rules",)), f"rule file '{excerpt(d['rules'])}': {why}"))
    rules_path = (base_dir / d["rules"]).resolve()
    if not rules_path.is_file():
        raise InputError(Problem(doc.at(("rules",)), f"rule file '{excerpt(d['rules'])}' not found (looked for "
                                                     f"{excerpt(rules_path, 200)}; the path is relative to this "
                                                     "tuning file)"))
    base = load_rules(rules_path)        # its own problems are located in the rule file
    names = base.input_names + base.output_names
    free = d["free"]
    terms_free, scales_free, seen = [], [], {}
    for k, ft in enumerate(free.get("terms", [])):
        kp = ("free", "terms", k)
        var = ft["variable"]
        if var not in names:
            p.error(doc.at(kp + ("variable",)), f"the rule file has no variable '{var}'{suggest(var, names)}; "
                                               f"its variables: {one_of(names)}")
            continue
        if var in seen:
            p.error(doc.at(kp + ("variable",)), f"'{var}' is already free at line {seen[var].line}; give each "
                                               "variable once")
        seen[var] = doc.at(kp)
        v = base.variable(var)
        labels = tuple(ft.get("terms", v.labels))
        for i, lab in enumerate(labels):
            if lab not in v.labels:
                p.error(doc.at(kp + ("terms", i)), f"'{var}' has no term '{lab}'{suggest(lab, v.labels)}; its terms: "
                                                   f"{', '.join(v.labels)}")
        from ..fuzzy.membership import TUNABLE_SHAPES   # the shapes with tuning roles
        for t in v.terms:
            if t.label in labels and t.shape not in TUNABLE_SHAPES:
                p.error(doc.at(kp + ("variable",)), f"term '{t.label}' of '{var}' is a {t.shape}, whose parameters "
                                                   f"cannot be tuned here; tunable shapes: {one_of(TUNABLE_SHAPES)}")
        rng = tuple(ft.get("range", DEFAULT_RANGE))
        if not rng[0] < rng[1] or not rng[0] <= 1.0 <= rng[1]:
            p.error(doc.at(kp + ("range",)), f"range [{rng[0]:g}, {rng[1]:g}] must have low < high and contain 1 "
                                             "(the starting design)")
        if ft.get("symmetric"):
            from .space import breakpoint_values
            vals = breakpoint_values(v, labels)
            mid = 0.5 * (v.universe[0] + v.universe[1])
            anchor = min(vals, key=lambda x: abs(x - mid)) if vals else mid
            left = sum(1 for x in vals if x < anchor)
            right = sum(1 for x in vals if x > anchor)
            if left != right:
                p.error(doc.at(kp + ("symmetric",)), f"symmetric needs as many breakpoints of '{var}' below "
                        f"{anchor:g} as above it; the starting terms have {left} below and {right} above")
        terms_free.append(FreeTerms(var, labels, rng, bool(ft.get("symmetric", False)), ft.get("points"),
                                    doc.at(kp)))
    scaled = {}
    for k, fs in enumerate(free.get("scales", [])):
        kp = ("free", "scales", k)
        for key in ("variable", "with"):
            var = fs.get(key)
            if var is None:
                continue
            if var not in names:
                p.error(doc.at(kp + (key,)), f"the rule file has no variable '{var}'{suggest(var, names)}; its "
                                             f"variables: {one_of(names)}")
            elif var in scaled:
                p.error(doc.at(kp + (key,)), f"'{var}' already has a free scale (line {scaled[var].line})")
            scaled[var] = doc.at(kp)
        rng = tuple(fs.get("range", DEFAULT_SCALE_RANGE))
        if not rng[0] < rng[1] or not rng[0] <= 1.0 <= rng[1]:
            p.error(doc.at(kp + ("range",)), f"range [{rng[0]:g}, {rng[1]:g}] must have low < high and contain 1 "
                                             "(the starting design)")
        scales_free.append(FreeScale(fs["variable"], fs.get("with"), rng, doc.at(kp)))
    consequents = bool(free.get("consequents", False))
    if consequents:
        for i, r in enumerate(base.rules):
            if len(r.consequents) != 1:
                p.error(doc.at(("free", "consequents")), f"free consequents need one conclusion per rule; rule "
                        f"{i + 1} of the rule file has {len(r.consequents)}")
                break
    if not (terms_free or scales_free or consequents):
        p.error(doc.at(("free",)), "nothing is free: give terms, scales or consequents: true")
    objectives = []
    for key in ("objective", "second"):
        if key not in d:
            continue
        o = d[key]
        agg = o.get("aggregate", "max_ok" if o["metric"] == "dt" else "gmean")
        direction = o.get("direction", "maximize" if agg in ("max_ok", "share_ok") else "minimize")
        objectives.append(Objective(o["metric"], agg, direction))
    sampler = d.get("sampler", {}).get("name", "nsga2" if len(objectives) == 2 else "tpe")
    non_ok = d.get("non_ok", {})
    needs_penalty = any(o.aggregate not in ("max_ok", "share_ok") for o in objectives)
    if needs_penalty and "penalty" not in non_ok:
        p.error(doc.at(("objective",), key=True), "say what a case whose outcome is not ok counts as: "
                "non_ok: {penalty: VALUE} (in the metric's units, e.g. 10 for an rms error in length units)")
    if sampler == "cmaes" and len(objectives) == 2:
        p.error(doc.at(("sampler", "name")), "cmaes searches one objective; for two take nsga2 or tpe")
    if sampler == "cmaes" and non_ok.get("constraint"):
        p.error(doc.at(("non_ok", "constraint")), "cmaes takes no constraints; use a penalty, or sampler tpe / nsga2")
    if sampler == "nsga2" and len(objectives) == 1:
        p.error(doc.at(("sampler", "name")), "nsga2 is for two objectives; add 'second', or take tpe or cmaes")
    goals = []
    for k, g in enumerate(d.get("goals", [])):
        kp = ("goals", k)
        if ("metric" in g) != ("at_most" in g):
            p.error(doc.at(kp), "a goal on a metric names both 'metric' and 'at_most' (the baseline it is compared with)")
        if "metric" not in g and "outcome" not in g:
            p.error(doc.at(kp), "a goal says 'outcome: ok' or compares a 'metric' 'at_most' a baseline")
        if g.get("at_most") and g["at_most"] not in d.get("baselines", BASELINES):
            p.error(doc.at(kp + ("at_most",)), f"'{g['at_most']}' is not among the baselines run "
                                               f"({one_of(d.get('baselines', BASELINES))}); add it to 'baselines'")
        if g["cases"] == "validation" and "validation" not in d:
            p.error(doc.at(kp + ("cases",)), "the tuning has no validation cases")
        goals.append(dict(g))
    p.raise_if_errors()

    metrics = tuple(dict.fromkeys(DEFAULT_METRICS + tuple(o.metric for o in objectives)))

    def study_of(section):
        sub = _sub_document(doc, section)
        s = study_from_document(sub, (), file_kind="tuning file")
        return Study(path=s.path, name=s.name, description=s.description, cases=s.cases, axis_names=s.axis_names,
                     metrics=metrics, want=s.want, report={"kind": "table"}, workers=None, data=s.data,
                     origins=s.origins)

    training = study_of("training")
    validation = study_of("validation") if "validation" in d else None
    # every case as a trial runs it (fuzzy, the starting rule file): a bad value anywhere in the
    # training or validation axes is refused here, located at it, not run as a failed case
    from dataclasses import replace
    from ..study.spec import check_cases

    def as_trial(study):
        return replace(study, cases=tuple(replace(c, overrides=("stepper.method=fuzzy",) + tuple(c.overrides)
                                                  + (f"stepper.controller.rules={rules_path}",))
                                          for c in study.cases))

    scene = check_cases(as_trial(training))    # the first training case's scene
    if validation is not None:
        check_cases(as_trial(validation))
        shared = shared_cases(as_trial(training), as_trial(validation))
        if shared:
            v, t = shared[0]
            raise InputError(Problem(doc.at(("validation",), key=True),
                                     f"validation case {_labels(v)} is training case {_labels(t)} (the same scene, "
                                     f"dt and length): held-out cases must share no case with training"
                                     + (f" ({len(shared)} such cases)" if len(shared) > 1 else "")
                                     + "; change its scene, grid, mass, wind, dt or duration, or leave it out"))
    # the controller's input and output, as the training scene names them
    ctl = scene.controller
    for what, name, pool in (("input", ctl.input, base.input_names), ("output", ctl.output, base.output_names)):
        if name not in pool:
            raise InputError(Problem(doc.at(("training",), key=True),
                                     f"the training scene's controller {what} '{name}' is not an {what} of {d['rules']} "
                                     f"({one_of(pool)}); set stepper.controller.{what} in training.set"))
    budget = d.get("budget", {})
    return Tuning(path=str(doc.path), name=d.get("name", Path(doc.path).stem), description=d.get("description", ""),
                  rules=str(rules_path), base=base, free_terms=tuple(terms_free), free_scales=tuple(scales_free),
                  consequents=consequents, training=training, validation=validation, objectives=tuple(objectives),
                  penalty=float(non_ok.get("penalty", 0.0)), constraint=bool(non_ok.get("constraint", False)),
                  sampler=sampler, seed=int(d.get("sampler", {}).get("seed", 0)),
                  startup_trials=d.get("sampler", {}).get("startup_trials"),
                  trials=int(budget.get("trials", DEFAULT_TRIALS)), batch=budget.get("batch"),
                  baselines=tuple(d.get("baselines", BASELINES)), input=ctl.input, output=ctl.output,
                  goals=tuple(goals), data=d)
