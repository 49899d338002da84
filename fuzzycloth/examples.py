"""The shipped examples: the scenes (`configs/*.yaml`), studies (`configs/studies/*.yaml`),
tuning files (`configs/tuning/*.yaml`) and rule files (`rules/*.yaml`) that come with
fuzzycloth, found by name from any folder.

They live at the repository's top level (`rules/`, `configs/`). An installed package carries a
copy of both folders in `fuzzycloth/shipped/`, with the same layout (made by setup.py's build
step, so git holds one copy), so a scene's `rules: ../rules/paper.yaml` still points at the
rule file beside it. Running from a checkout, the checkout's own folders are used.

A name is looked up in this order:
 1. a file of that name where the user stands;
 2. in the working folder, the name with `.yaml` added, or the path inside the examples of the
    example the name names (`paper_flag` -> `configs/paper_flag.yaml`, `paper` ->
    `rules/paper.yaml`): so after `fuzzycloth examples copy paper_flag --to myflag`, in
    `myflag/`, `paper_flag` is your edited copy, and a stderr note says so;
 3. the shipped example named by its path inside the examples (`configs/paper_flag.yaml`,
    `rules/paper.yaml`) or by its name, the file's name without `.yaml` (`paper_flag`,
    `paper`), of the kind the command reads (scene, study, tuning or rules) when it says.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from .errors import InputError, Location, Problem, suggest

KINDS = ("scene", "study", "tuning", "rules")
# kind -> folder inside the examples root, in the order they are listed
FOLDERS = {"scene": "configs", "study": "configs/studies", "tuning": "configs/tuning", "rules": "rules"}
_PACKAGE = Path(__file__).resolve().parent
SHIPPED = _PACKAGE / "shipped"            # in an installed package (see setup.py)
CHECKOUT = _PACKAGE.parent                # the repository's top level, running from a checkout


@dataclass(frozen=True)
class Example:
    kind: str           # scene | study | rules
    name: str           # file name without .yaml
    relpath: str        # path inside the examples root, e.g. configs/paper_flag.yaml
    path: Path          # where it is on this machine

    @cached_property
    def description(self) -> str:
        """Read from the file when first asked (finding an example by name parses no YAML)."""
        return _describe(self.path)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "name": self.name, "relpath": self.relpath, "path": str(self.path),
                "description": self.description}


def root(base: Path | None = None) -> Path | None:
    """The folder holding `configs/` and `rules/`: the installed copy if there is one, else
    the checkout's top level; None if neither is there (a broken install)."""
    if base is not None:
        return Path(base)
    for candidate in (SHIPPED, CHECKOUT):
        if (candidate / "rules").is_dir() and (candidate / "configs").is_dir():
            return candidate
    return None


def _describe(path: Path) -> str:
    """The file's `description`, first line; else its first comment line."""
    text = path.read_text(encoding="utf-8", errors="replace")
    try:
        import yaml
        data = yaml.safe_load(text)
    except Exception:  # noqa: BLE001 - a listing never fails on one odd file
        data = None
    if isinstance(data, dict) and isinstance(data.get("description"), str) and data["description"].strip():
        return " ".join(data["description"].split())
    for line in text.splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def examples(base: Path | None = None) -> list[Example]:
    """Every shipped example, scenes first, then studies, tuning files and rule files, each sorted by name."""
    r = root(base)
    if r is None:
        return []
    found = []
    for kind in KINDS:
        folder = r / FOLDERS[kind]
        for f in sorted(folder.glob("*.yaml")):
            found.append(Example(kind, f.stem, f.relative_to(r).as_posix(), f))
    return found


def find(name: str, kind: str | None = None, base: Path | None = None) -> Example | None:
    """The shipped example called `name` (by its path inside the examples, or by its name),
    of `kind` if given; None if there is none."""
    text = str(name).replace("\\", "/")
    stem = text[:-5] if text.endswith(".yaml") else text
    candidates = [e for e in examples(base) if kind is None or e.kind == kind]
    for e in candidates:
        if text == e.relpath:
            return e
    matches = [e for e in candidates if stem == e.name or stem == e.relpath[:-5]]
    if len(matches) == 1 or (matches and kind is not None):
        return matches[0]
    if matches:  # the same name in two kinds and the command did not say which: scenes first
        return matches[0]
    return None


def resolve(name: str, kind: str | None = None, *, where: str = "", base: Path | None = None,
            announce: bool = True) -> str:
    """The file a command should read for `name`, in this order: the file itself if it exists
    where the user stands; `name.yaml` there; the shipped example's path inside the examples
    (`configs/paper_flag.yaml`, `rules/paper.yaml`) there, e.g. after `fuzzycloth examples copy`
    or inside a checkout; else the shipped example itself. Raises InputError naming the examples
    of that kind if none exists. When a file in the working folder wins over a shipped example
    that `name` also names, a note on stderr says which file is used (`announce=False`: silent)."""
    from .yamlsource import check_path
    check_path(str(name))  # an over-long name or a NUL: one message, not an OSError from the file system
    if Path(name).is_file() or (Path(name).exists() and not Path(name).is_dir()):
        return str(name)
    e = find(name, kind, base)
    local = local_copy(name, e)
    if local is not None:
        if announce and e is not None:
            import sys
            print(f"{name}: using {local} in the working folder (it wins over the shipped "
                  f"{_WHAT[e.kind]} {e.relpath})", file=sys.stderr)
        return local
    if Path(name).exists():
        return str(name)
    if e is not None:
        return str(e.path)
    raise InputError(Problem(Location(where or str(name)), not_found(name, kind, base)))


def not_found(name: str, kind: str | None = None, base: Path | None = None) -> str:
    """Why `name` names no file of `kind`: a shipped example of another kind (what it is and the
    command that takes it), else the nearest shipped name of this kind and the list of them."""
    other = find(name, None, base)
    if other is not None and kind is not None and other.kind != kind:
        return (f"no file of that name; '{other.name}' is a shipped {_WHAT[other.kind]} ({other.relpath}), not "
                f"a{'n' if _WHAT[kind][0] in 'aeiou' else ''} {_WHAT[kind]}; `{_COMMAND[other.kind]} {other.name}` "
                "takes it")
    names = [x.name for x in examples(base) if kind is None or x.kind == kind]
    text = str(name).replace("\\", "/")
    stem = Path(text[:-5] if text.endswith(".yaml") else text).name
    near = suggest(stem, names)
    shipped = (f"; shipped {_PLURAL[kind]}: {', '.join(names)} (`fuzzycloth examples` lists them)" if names
               else "")
    return f"file not found, and no shipped {_WHAT[kind]} of that name{near}{shipped}"


_WHAT = {"scene": "scene", "study": "study", "tuning": "tuning file", "rules": "rule file", None: "example"}
_PLURAL = {"scene": "scenes", "study": "studies", "tuning": "tuning files", "rules": "rule files", None: "examples"}
_COMMAND = {"scene": "fuzzycloth run", "study": "fuzzycloth study", "tuning": "fuzzycloth tune",
            "rules": "fuzzycloth rules show"}


def local_copy(name: str, example: Example | None) -> str | None:
    """The working folder's own file for `name` that is not `name` itself: `name.yaml`, or the
    example's path inside the examples (`configs/paper_flag.yaml` for `paper_flag`); None if
    there is none, or if it is the shipped file itself (a checkout's own folders)."""
    text = str(name)
    candidates = [] if text.endswith(".yaml") else [text + ".yaml"]
    if example is not None:
        candidates.append(example.relpath)
    for c in candidates:
        p = Path(c)
        if p.is_file():
            if example is not None and p.resolve() == example.path.resolve():
                return None   # inside a checkout: the shipped file itself, no note needed
            return c
    return None


def copy(names: list[str], dest: Path, *, base: Path | None = None, overwrite: bool = False) -> list[Path]:
    """Copy examples into `dest`, keeping their paths inside the examples (`configs/...`,
    `rules/...`) so a scene's `../rules/x.yaml` still finds its rule file. No names: all.
    A study brings the scenes it names along, a scene the rule files it names. Nothing is overwritten unless
    asked; every name is checked before anything is written, and nothing is written through a
    symbolic link inside `dest` (`outdir.check_entry`)."""
    every = examples(base)
    if not names:
        chosen = list(every)
    else:
        chosen = []
        for n in names:
            e = find(n, None, base)
            if e is None:
                raise InputError(Problem(Location(n), "no shipped example of that name; shipped: "
                                         + ", ".join(x.name for x in every)))
            chosen.append(e)
    by_path = {e.path.resolve(): e for e in every}
    i = 0
    while i < len(chosen):  # a study names scenes, a scene names rule files: bring them all
        if chosen[i].kind != "rules":
            for ref in _referenced_files(chosen[i].path):
                extra = by_path.get(ref)
                if extra is not None and extra not in chosen:
                    chosen.append(extra)
        i += 1
    from .outdir import check_entry
    # nothing is written through a link inside DEST (a planted `DEST/rules` link would send the copies elsewhere)
    targets = [(e, check_entry(dest, e.relpath, Location(f"--to {dest}"))) for e in chosen]
    clash = [str(t) for _, t in targets if t.exists() and not overwrite]
    if clash:
        raise InputError(Problem(Location(str(dest)), f"{', '.join(clash)} already exist(s); nothing copied "
                                 "(give --force to overwrite, or another folder)"))
    from .atomic import write_text
    written = []
    for e, t in targets:
        t.parent.mkdir(parents=True, exist_ok=True)
        write_text(t, e.path.read_text(encoding="utf-8"))
        written.append(t)
    return written


def _referenced_files(path: Path) -> list[Path]:
    """Files a scene or study names by a relative path or pattern (any string value ending in .yaml)."""
    try:
        import yaml
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except Exception:  # noqa: BLE001
        return []
    out = []

    def walk(x):
        if isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        elif isinstance(x, str) and x.endswith(".yaml"):
            if any(c in x for c in "*?["):   # a study's `rules: ../../rules/*.yaml`
                out.extend(p.resolve() for p in sorted(path.parent.glob(x)))
            else:
                out.append((path.parent / x).resolve())
    walk(data)
    return out



def path(name: str, kind: str | None = None) -> Path:
    """The file for `name` (see `resolve`), for Python callers:
    `load_rules(examples.path("paper"))`, `load_scene(examples.path("paper_flag"))`."""
    return Path(resolve(name, kind, announce=False))
